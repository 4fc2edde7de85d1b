# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
A detector stand-in for generated sequences (ROS-free): what a YOLO node would report.

Per frame, noisy boxes of the target, only while at least ``min_visible`` of it is visible (a
detector misses a mostly hidden object), and of the other moving objects listed as look-alikes,
with jittered scores; whole sets go missing or come late at the given rates.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .generator import GeneratedSequence
from ..detector import Detected

CLASS_ID = 'cube'


class DetectorStandIn:
    """
    Noisy detections of ``seq``: the target (score ~``target_score``) and ``others[k]``.

    ``look_alikes``: indices into ``seq.others[i]`` reported as the same class (score
    ~``other_score``). Box noise: ``noise`` x the box side per coordinate (Gaussian); score
    noise 0.05. Deterministic for ``seed``.
    """

    def __init__(self, seq: GeneratedSequence, seed: int = 0, look_alikes: Sequence[int] = (0,),
                 noise: float = 0.05, min_visible: float = 0.7, target_score: float = 0.8,
                 other_score: float = 0.65, missing: float = 0.2, late: float = 0.2):
        self.seq, self.rng = seq, np.random.default_rng(seed)
        self.look_alikes, self.noise, self.min_visible = list(look_alikes), noise, min_visible
        self.target_score, self.other_score = target_score, other_score
        self.missing, self.late = missing, late

    def detections(self, i: int) -> list[Detected]:
        """Return the set of frame ``i``."""
        objects = [(self.seq.others[i][k], self.other_score) for k in self.look_alikes]
        if self.seq.visible_fraction[i] >= self.min_visible:
            objects.append((self.seq.boxes[i], self.target_score))
        out = []
        for box, score in objects:
            if box is None:
                continue
            x, y, w, h = box
            n = self.rng.normal(0.0, self.noise * np.sqrt(w * h), 4)
            out.append(Detected((x + n[0], y + n[1], w + n[2], h + n[3]), CLASS_ID,
                                float(np.clip(score + self.rng.normal(0.0, 0.05), 0.0, 1.0))))
        return out

    def when(self) -> str:
        """Return 'missing', 'late' (after its frame was processed) or 'on time'."""
        r = self.rng.random()
        return 'missing' if r < self.missing else 'late' if r < self.missing + self.late \
            else 'on time'
