# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Whether the target is rigid (ROS-free): a segment only changes the box of a non-rigid target.

While the segment's extent stays steady relative to the filter's box, as a rigid object's does,
the filter's box is kept (its aspect ratio is the initial box's), so a rigid target is tracked
exactly as with the segmentation off; only a segment whose width or height changes against it
(a person turning, walking, entering the view) makes the target non-rigid.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np


class Rigidity:
    """
    Whether the target is rigid: its segment's extent steady relative to the filter's box.

    Each plausible segment gives log(segment width / filter width) and log(segment height /
    filter height), kept over the last ``frames`` segments. The target is non-rigid as soon as
    either spans more than 2 x ``tolerance`` (a person entering at the border, turning: decided
    within a few frames); after ``frames`` segments it is rigid if both stayed within
    ``tolerance`` (their 20th to 80th percentile range: a frame or two of a segment joining a
    neighbour do not count), else non-rigid. Rigid is revoked when that range exceeds 2 x
    ``tolerance`` (a person walking side-on keeps its shape until it meets another); non-rigid
    is final. None while undecided; ``frames`` 0: every target is non-rigid.
    """

    def __init__(self, frames: int, tolerance: float):
        self.frames, self.tolerance = int(frames), float(tolerance)
        self.rigid: Optional[bool] = False if self.frames == 0 else None
        self._ratios: list[tuple[float, float]] = []

    def observe(self, segment_box, filter_box) -> Optional[bool]:
        """Take one plausible segment's box and the filter's box; return the decision."""
        if self.rigid is not False:
            self._ratios.append((math.log(segment_box[2] / filter_box[2]),
                                 math.log(segment_box[3] / filter_box[3])))
            del self._ratios[:-self.frames]   # the last ``frames`` segments
            ratios = np.asarray(self._ratios)
            lo, hi = np.percentile(ratios, (20, 80), axis=0)
            if self.rigid:   # revoked only by a lasting change (most of the window)
                self.rigid = bool(np.all(hi - lo <= 2 * self.tolerance))
            elif np.any(ratios.max(axis=0) - ratios.min(axis=0) > 2 * self.tolerance):
                self.rigid = False
            elif len(ratios) >= self.frames:
                self.rigid = bool(np.all(hi - lo <= self.tolerance))
        return self.rigid
