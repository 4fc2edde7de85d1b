# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Depth-aided scale (beyond the MMDFF paper): target size proportional to 1/z.

The scale relative to a reference frame follows the target's depth, smoothed in the log domain
(a continuous variant of DS-KCF ``getScaleFactorStruct.m``); it replaces C-COT's scale search or
re-centres C-COT's scale pyramid (``depth_scale.mode``).
"""
from __future__ import annotations

import math
from typing import Optional

from ..frame import scale_pyramid
from ..params import Params, params_or_default


def depth_scale_factor(reference_depth: float, current_depth: float,
                       previous: Optional[float] = None, smoothing: float = 1.0,
                       min_factor: float = 0.0, max_factor: float = math.inf) -> Optional[float]:
    """
    Scale of the target relative to the reference frame, s = z_ref / z (pinhole: size ∝ 1/z).

    With ``previous`` the factor is smoothed in the log domain:
    log s = (1 - smoothing) log previous + smoothing log(z_ref / z). Clamped to
    [min_factor, max_factor]. None when either depth is not a positive finite number.
    """
    if not (math.isfinite(reference_depth) and math.isfinite(current_depth)
            and reference_depth > 0 and current_depth > 0):
        return None
    log_s = math.log(reference_depth / current_depth)
    if previous is not None and previous > 0:
        log_s = (1.0 - smoothing) * math.log(previous) + smoothing * log_s
    return min(max(math.exp(log_s), min_factor), max_factor)


class DepthScale:
    """Depth-aided scale state: reference (depth, scale) and the smoothed factor."""

    def __init__(self, params: Optional[Params] = None):
        self.update_params(params_or_default(params))
        self.reset()

    def update_params(self, params: Params) -> None:
        """Take new settings (``depth_scale.*``) between frames; reference and factor stay."""
        p = params.depth_scale
        if p.mode not in ('off', 'replace', 'combine'):
            raise ValueError(f'depth_scale.mode must be off, replace or combine, got {p.mode!r}')
        self.mode = p.mode
        self.smoothing = float(p.smoothing)
        self.min_factor, self.max_factor = float(p.min_factor), float(p.max_factor)
        # combine: C-COT's own scale pyramid (ccot.scale_step, ccot.number_of_scales), re-centred
        self.combine = scale_pyramid(int(params.ccot.number_of_scales),
                                     float(params.ccot.scale_step))

    def reset(self) -> None:
        self.reference_depth: Optional[float] = None
        self.reference_scale = 1.0
        self.factor: Optional[float] = None

    def set_reference(self, depth: float, scale: float) -> None:
        self.reference_depth, self.reference_scale, self.factor = depth, float(scale), 1.0

    def observe(self, depth: float) -> None:
        """Store a new trusted target depth (m)."""
        if self.reference_depth is None:
            return
        f = depth_scale_factor(self.reference_depth, depth, self.factor, self.smoothing,
                               self.min_factor, self.max_factor)
        if f is not None:
            self.factor = f

    @property
    def scale(self) -> Optional[float]:
        """Predict the target scale by depth (reference_scale * factor); None if unknown or off."""
        if self.mode == 'off' or self.factor is None:
            return None
        return self.reference_scale * self.factor

    def search_factors(self, current_scale: float) -> Optional[list[float]]:
        """
        Relative scale factors for ccot.detect (multipliers of ``current_scale``).

        replace: the one factor that moves the scale to the depth prediction; combine: C-COT's
        scale pyramid re-centred on the depth prediction; None (C-COT's own scale set) when the
        mode is off or there is no depth prediction.
        """
        predicted = self.scale
        if predicted is None or current_scale <= 0:
            return None
        centre = predicted / current_scale
        if self.mode == 'replace':
            return [centre]
        return [centre * f for f in self.combine]
