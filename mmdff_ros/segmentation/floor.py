# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The floor plane of a full frame (ROS-free).

Gravity as HHA estimates it (``features.hha``), the floor height refined to the mode of the low
heights: what the segmentation removes under a standing target, and the people detector's
ground.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional

import numpy as np

from ..features.hha import _ray_dot, estimate_gravity, gravity_prior, GravityEstimate
from ..frame import Intrinsics
from ..params import params_or_default


@dataclass(frozen=True)
class FloorPlane:
    """
    The floor in the camera frame: points P with -P .

    gravity == height (m) (HHA's axis; ``hha.GravityEstimate``); support: fraction of valid depth
    pixels on it.
    """

    gravity: np.ndarray
    height: float
    support: float


def estimate_floor(depth_m: np.ndarray, intrinsics: Intrinsics, params=None,
                   gravity: Optional[GravityEstimate] = None) -> Optional[FloorPlane]:
    """
    Floor plane of a full frame, None when too little of the view lies on one.

    Gravity comes from HHA's estimate (getYDir.m, with ``features.hha_*`` settings): ``gravity``
    when the caller has this frame's (the HHA encoder's), else estimated here. The floor
    height is then refined to the mode of the low heights (the percentile HHA uses sits a few
    noise sigmas below a far, noisy floor), and its support counted within
    ``segmentation.floor_margin``.
    """
    params = params_or_default(params)
    f, s = params.features, params.segmentation
    est = gravity if gravity is not None else estimate_gravity(
        depth_m, intrinsics, work_width=int(f.hha_gravity_width),
        floor_percentile=float(f.hha_floor_percentile),
        initial=gravity_prior(float(f.hha_gravity_prior_pitch)))
    step = max(1, math.ceil(depth_m.shape[1] / int(f.hha_gravity_width)))
    z = depth_m[::step, ::step]
    K = intrinsics.crop_resize(0.0, 0.0, 1.0 / step)
    with np.errstate(invalid='ignore'):
        valid = np.isfinite(z) & (z > 0)
    heights = -(z * _ray_dot(z.shape, K, est.direction))[valid]
    if heights.size == 0:
        return None
    bin_m = 0.02
    low = heights[(heights >= est.floor - 0.1) & (heights < est.floor + 0.5)]
    if low.size == 0:
        return None
    hist = np.bincount(((low - low.min()) / bin_m).astype(np.int64))
    mode = low.min() + (np.argmax(hist) + 0.5) * bin_m
    near = low[np.abs(low - mode) < 2 * bin_m]
    floor = float(np.median(near))
    support = float(np.count_nonzero(np.abs(heights - floor) < float(s.floor_margin))
                    / heights.size)
    if support < float(s.min_floor_support):
        return None
    return FloorPlane(np.asarray(est.direction, float), floor, support)
