# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Scoring a person detector alone: recall and precision at an IoU (ROS-free).

Per frame, detections (best first) are matched greedily to the labelled people at IoU >=
``min_iou`` (each person and each detection used once). Only people whose feet are in view
count (the detector needs them standing on a visible floor): a label where the data has one,
else :func:`feet_in_view` (the box ends above the image's bottom border). A detection matched
to a person who does not count, or overlapping one by ``min_iou``, is neither a true nor a
false positive; a second detection of a person is false.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Sequence

from .metrics import iou

FEET_MARGIN_PX = 2.0   # a box ending this close to the bottom border has its feet cut off


@dataclass
class Counts:
    """True and false positives and misses, summed over frames."""

    tp: int = 0
    fp: int = 0
    fn: int = 0
    ious: list = field(default_factory=list)   # IoU of each true positive

    def add(self, other: 'Counts') -> None:
        self.tp, self.fp, self.fn = self.tp + other.tp, self.fp + other.fp, self.fn + other.fn
        self.ious += other.ious

    @property
    def recall(self) -> Optional[float]:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else None

    @property
    def precision(self) -> Optional[float]:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else None


def feet_in_view(box, image_height: int) -> bool:
    """Tell whether a labelled box (x, y, w, h) ends above the image's bottom border."""
    return box[1] + box[3] < image_height - FEET_MARGIN_PX


def match_frame(detected: Sequence, people: Sequence, counted: Sequence[bool],
                min_iou: float = 0.5) -> Counts:
    """
    Count one frame: ``detected`` boxes (best first) against the labelled ``people`` boxes.

    ``counted[k]``: person k's feet are in view (a label, or :func:`feet_in_view`). The others
    are matched too (so that their detections are not false positives) but are neither hits
    nor misses.
    """
    counts = Counts()
    free = list(range(len(people)))
    for box in detected:
        best = max(free, key=lambda k: iou(box, people[k]), default=None)
        if best is not None and iou(box, people[best]) >= min_iou:
            free.remove(best)
            if counted[best]:
                counts.tp += 1
                counts.ious.append(iou(box, people[best]))
        elif not any(iou(box, p) >= min_iou for p, c in zip(people, counted) if not c):
            counts.fp += 1   # nobody there, or a second box on someone already found
    counts.fn = sum(bool(counted[k]) for k in free)
    return counts


def score_recording(labels: dict, detected: dict, complete) -> dict[str, Counts]:
    """
    Count a recording whose people are labelled in several sequences, per sequence.

    ``labels``: row -> {sequence: (box or None, feet in view)} for every sequence holding that
    row (None: that person is absent there); ``detected``: row -> boxes, best first;
    ``complete``: the rows where every person in view is labelled, the only ones whose false
    positives count. A sequence's counts are those of its rows, every labelled person in them.
    """
    out: dict[str, Counts] = {}
    for row, people in sorted(labels.items()):
        present = [(box, feet) for box, feet in people.values() if box is not None]
        counts = match_frame(detected.get(row, []), [b for b, _ in present],
                             [f for _, f in present])
        if row not in complete:
            counts.fp = 0   # someone unlabelled may be in view
        for name in people:
            out.setdefault(name, Counts()).add(counts)
    return out
