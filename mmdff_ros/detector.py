# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
An object detector's detections, for the tracker (ROS-free; ``detector.*``).

A detector (a YOLO node, Isaac ROS, ...) reports boxes every few frames, late, sometimes not at
all. :class:`DetectionBuffer` keeps the sets by stamp and gives each frame only the set of its
own stamp (within ``detector.stamp_tolerance``); older sets are dropped and counted.
:class:`FrameDetections` is one frame's set with the policy of ``detector.mode``:

- ``init``: with no target, start on the best detection of ``detector.class_id`` ('' = any)
  scoring at least ``detector.min_score``, or the one nearest ``detector.near`` ([u, v]).
- ``assist``: also, while the target is OCCLUDED or LOST, re-acquire it on a detection that
  agrees with it: C-COT's score at the detection relative to the reference score
  (``detector.min_appearance``), its metric size, box side x depth, within
  ``detector.size_tolerance`` of the target's, and its depth within ``detector.depth_speed`` x
  the time hidden + ``detector.depth_margin`` of the depth model's (a look-alike of another
  size, or at another depth soon after the target was last seen, fails). While the target is
  tracked, a detection overlapping its box (``detector.match_iou``) confirms its 3-D position
  (and below ``detector.refine_iou`` the track goes on from the detection's box if its metric
  size differs from the target's: a size the tracker missed); when none
  does, the detection nearest the position predicted from those confirmations, within the
  distance it can have walked (:mod:`mmdff_ros.association`), is the target: a large motion
  the search window missed, or a box left on the background. Same target: the track id stays.

Boxes are (x, y, w, h), colour pixels, top-left corner.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
import threading
from typing import Any, Callable, Optional, Sequence

from .association import Point, TargetMotion
from .frame import box_borders, box_inside, box_iou, clip_box, Frame, InputError

# the tracked box lying this much inside a detection is a part of what it detected (a seated
# person's head and shoulders, a leg or an arm at the border): the target is one the detector
# finds; its box is left as it is, unless the target is a partial view, cut by the image
# border now or when it was started (a person entering the view, whose box grows).
# piv2_cam1_seated: the student's box 0.79 inside a partial-body detection (0.8 took it for a
# detection away from the box and moved the track there); bonn_crowd_p3: a leg started at the
# border, 0.68 inside its person
INSIDE = 0.5

MODES = ('off', 'init', 'assist')
Box = tuple[float, float, float, float]


@dataclass(frozen=True)
class Detected:
    """One detection: box (x, y, w, h px), its best hypothesis' class and score."""

    box: Box
    class_id: str
    score: float

    def describe(self) -> str:
        return (f'{self.class_id or "(no class)"} {self.score:.2f} at '
                f'[{", ".join(f"{v:.0f}" for v in self.box)}]')


def detection_box(cx: float, cy: float, w: float, h: float) -> Box:
    """Return the box of a detection centred at (cx, cy) (vision_msgs' bbox), checked."""
    values = (cx, cy, w, h)
    if not all(math.isfinite(float(v)) for v in values):
        raise InputError(f'detection box centre ({cx}, {cy}) size {w} x {h} is not finite')
    if w <= 0 or h <= 0:
        raise InputError(f'detection box is empty ({w} x {h} px)')
    return float(cx) - w / 2.0, float(cy) - h / 2.0, float(w), float(h)


def clip_to_image(box: Box, width: int, height: int) -> Box:
    """Return the part of ``box`` inside the image; InputError when under 2 px of it is."""
    inside = clip_box(box, width, height)
    if inside is None or inside[2] < 2 or inside[3] < 2:
        x, y, w, h = box
        raise InputError(f'detection box [{x:.0f}, {y:.0f}, {w:.0f}, {h:.0f}] is outside the '
                         f'{width}x{height} image')
    return inside


class DetectionBuffer:
    """
    Detection sets by stamp (ns), each used only against the frame of its own stamp.

    :meth:`take` returns the set nearest the frame's stamp within the tolerance; sets older than
    the frame (minus the tolerance) can never be used any more: dropped and counted
    (``dropped``). Newer sets wait for their frame; at most ``capacity`` are kept. Thread-safe.
    """

    def __init__(self, capacity: int = 30):
        self.capacity = capacity
        self.dropped = 0
        self._sets: dict[int, list[Detected]] = {}
        self._lock = threading.Lock()

    def add(self, stamp_ns: int, detections: list[Detected]) -> None:
        with self._lock:
            self._sets[int(stamp_ns)] = detections
            while len(self._sets) > self.capacity:
                del self._sets[min(self._sets)]
                self.dropped += 1

    def take(self, stamp_ns: int, tolerance_s: float) -> Optional[list[Detected]]:
        """Return (and remove) the set of the frame stamped ``stamp_ns``; None when none."""
        tolerance = int(round(tolerance_s * 1e9))
        with self._lock:
            near = [s for s in self._sets if abs(s - stamp_ns) <= tolerance]
            best = min(near, key=lambda s: abs(s - stamp_ns)) if near else None
            found = self._sets.pop(best) if best is not None else None
            stale = [s for s in self._sets if s < stamp_ns - tolerance]
            for s in stale:
                del self._sets[s]
            self.dropped += len(stale)
            return found


@dataclass(frozen=True)
class Evidence:
    """How a box agrees with the tracked target (a tracker's ``evidence(frame, box)``)."""

    score_ratio: float   # C-COT's score at the box / the reference score
    size_ratio: float    # the box's metric size / the target's (NaN: depth unknown)
    depth_change: float  # m: the box's depth - the target's depth model (NaN: unknown)
    hidden_s: float      # s since the target was last seen


class FrameDetections:
    """
    One frame's detections with the ``detector.*`` policy (``params``: its Params view).

    ``report(source, kind, detail, action)``: bad detections (outside the image).
    """

    def __init__(self, detections: Sequence[Detected], params: Any, source: str,
                 report: Callable[[str, str, str, str], Any]):
        self.detections, self.p, self.source, self.report = list(detections), params, source, \
            report

    def _candidates(self, frame: Frame) -> list[Detected]:
        """Return the wanted class and score, clipped to the image (bad boxes reported)."""
        out = []
        for d in self.detections:
            if (self.p.class_id and d.class_id != self.p.class_id) or d.score < self.p.min_score:
                continue
            try:
                out.append(Detected(clip_to_image(d.box, frame.width, frame.height), d.class_id,
                                    d.score))
            except InputError as exc:
                self.report(self.source, 'outside_image', str(exc), 'detection ignored')
        return out

    def initial(self, frame: Frame) -> Optional[Detected]:
        """Return the detection to start on (mode init or assist), None when there is none."""
        if self.p.mode == 'off':
            return None
        candidates = self._candidates(frame)
        if not candidates:
            return None
        if len(self.p.near) == 2:
            u, v = (float(c) for c in self.p.near)
            return min(candidates, key=lambda d: math.hypot(d.box[0] + d.box[2] / 2 - u,
                                                            d.box[1] + d.box[3] / 2 - v))
        return max(candidates, key=lambda d: d.score)

    def reacquire(self, evidence: Callable[[Frame, Box], Evidence],
                  frame: Frame) -> Optional[tuple[Detected, str]]:
        """
        Return the detection that is the hidden target (mode assist) and why; None if none is.

        ``evidence``: the tracker's ``evidence(frame, box)``. Of the detections that agree, the
        one of the highest relative score.
        """
        if self.p.mode != 'assist':
            return None
        best = None
        for d in self._candidates(frame):
            e = evidence(frame, d.box)
            if self._agrees(e) and (best is None or e.score_ratio > best[1].score_ratio):
                best = (d, e)
        if best is None:
            return None
        d, e = best
        return d, (f'{d.describe()}: appearance {e.score_ratio:.2f} x the reference, metric '
                   f"size {e.size_ratio:.2f} x the target's, depth {e.depth_change:+.2f} m "
                   f'after {e.hidden_s:.1f} s hidden')

    def associate(self, frame: Frame, box, motion: TargetMotion,
                  point: Callable[[Box], Optional[Point]],
                  evidence: Optional[Callable[[Box], Evidence]] = None,
                  started_cut: bool = False) -> Optional[tuple[Detected, str]]:
        """
        Confirm the tracker's ``box`` on a detection, or return the detection it should move to.

        Mode assist. The detection overlapping ``box`` most, by ``detector.match_iou`` at
        least, confirms the target at its 3-D ``point`` (``motion`` learns it; None returned);
        below ``detector.refine_iou`` the track moves to it when it has the target's
        appearance and its metric size differs from the target's (``evidence(box)``, the
        tracker's: ``detector.min_appearance``, ``detector.size_tolerance``; without it, as if
        both held): a size the tracker missed, not a box only placed otherwise nor another
        object the target stands by. A ``box`` lying ``INSIDE`` a detection confirms it too,
        and grows to it while cut by the image border or ``started_cut`` (the target was
        started on a box at the border: a partial view). Else the detection nearest
        ``motion``'s prediction within its reach is the target if it has the target's
        appearance and metric size, and why (a large motion the tracker's search window
        missed, or a box left on the background).
        """
        if self.p.mode != 'assist':
            return None
        candidates = self._candidates(frame)
        if box is not None and candidates:
            overlaps = [(box_iou(d.box, box), d) for d in candidates]
            overlap, best = max(overlaps, key=lambda pair: pair[0])
            if overlap >= self.p.match_iou:
                motion.confirm(frame.stamp, point(best.box), detected=True)
                e = None if overlap >= self.p.refine_iou or evidence is None else \
                    evidence(best.box)
                if overlap >= self.p.refine_iou or (e is not None and (
                        e.score_ratio < self.p.min_appearance or self._size_agrees(e.size_ratio))):
                    return None
                return best, (f'{best.describe()}: the tracked box overlaps it by IoU '
                              f'{overlap:.2f} only (a size the tracker missed)')
            around = [pair for pair in overlaps if box_inside(box, pair[1].box) >= INSIDE]
            if around:   # a part of a detected person: found
                motion.confirm(frame.stamp, point(box), detected=True)
                if not (started_cut or any(box_borders(box, frame.width, frame.height))):
                    return None
                d = max(around, key=lambda pair: pair[0])[1]   # entering the view
                return d, (f'{d.describe()}: the tracked box, a view cut by the image border, '
                           'lies inside it (a person entering the view)')
        points = [point(d.box) for d in candidates]
        found = motion.nearest(frame.stamp, points, self.p.depth_speed, self.p.position_margin)
        if found is None:
            return None
        d = candidates[found[0]]
        e = None if evidence is None else evidence(d.box)
        if e is not None and (e.score_ratio < self.p.min_appearance
                              or not self._size_agrees(e.size_ratio)):
            return None   # another object where the target could have walked to
        return d, (f'{d.describe()}: {found[1]:.2f} m from where the target was predicted, '
                   f'away from the tracked box')

    def _size_agrees(self, size_ratio: float) -> bool:
        """Whether a metric size ratio is within ``detector.size_tolerance`` (NaN: no)."""
        return size_ratio > 0 and abs(math.log(size_ratio)) <= math.log1p(
            float(self.p.size_tolerance))

    def _agrees(self, e: Evidence) -> bool:
        """
        Apply the appearance and depth-model tests to one detection's evidence.

        The metric size must match (a look-alike of another size), and the depth may have
        changed only as fast as a target moves (a look-alike at another depth just after the
        target was last seen).
        """
        p = self.p
        return (e.score_ratio >= p.min_appearance and self._size_agrees(e.size_ratio)
                and abs(e.depth_change) <= p.depth_speed * e.hidden_s + p.depth_margin)
