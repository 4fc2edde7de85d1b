# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Square patch sampling in the region convention of :mod:`mmdff_ros.features.base`.

Output pixel u of an n-pixel patch sees image coordinate ``cx + (u - (n - 1) / 2) * side / n``
(same for rows with cy). One ``cv2.warpAffine`` does crop + resize in one pass with replicated
borders, as C-COT's ``sample_patch.m`` (crop with replicated borders, bilinear resize without
antialiasing).
"""
from __future__ import annotations

import math

import cv2
import numpy as np

from ..frame import InputError

# Colour: bilinear, no antialiasing (C-COT). Depth: nearest, so NaN (invalid) never smears.
INTERPOLATIONS = {'linear': cv2.INTER_LINEAR, 'nearest': cv2.INTER_NEAREST}


def sample_patch(image: np.ndarray, region, out_size: int,
                 interpolation: str = 'linear', outside: float | None = None) -> np.ndarray:
    """
    Resample the square ``region = (cx, cy, side)`` of ``image`` to ``out_size`` x ``out_size``.

    image: H x W or H x W x C (uint8 or float32). interpolation: 'linear' (colour) or 'nearest'
    (depth). outside: value for pixels beyond the image (None: replicate the border, as C-COT;
    NaN for depth, so no fake geometry is invented there). Returns an array of the image's
    dtype, (out_size, out_size[, C]).
    """
    if not isinstance(image, np.ndarray) or image.ndim not in (2, 3) or image.size == 0:
        raise InputError(f'sample_patch: expected a non-empty H x W [x C] array, got '
                         f'{getattr(image, "shape", type(image))}')
    if interpolation not in INTERPOLATIONS:
        raise InputError(f'sample_patch: interpolation must be one of {sorted(INTERPOLATIONS)}, '
                         f'got {interpolation!r}')
    try:
        cx, cy, side = (float(v) for v in region)
    except (TypeError, ValueError):
        raise InputError(f'region must be (cx, cy, side), got {region!r}') from None
    if not (math.isfinite(cx) and math.isfinite(cy) and math.isfinite(side)) or side <= 0:
        raise InputError(f'region {region!r}: centre must be finite and side > 0')
    if isinstance(out_size, bool) or not isinstance(out_size, (int, np.integer)) or out_size < 1:
        raise InputError(f'sample_patch: out_size must be a positive int, got {out_size!r}')
    n = int(out_size)
    step = side / n  # image pixels per output pixel
    # Inverse map (output -> image): x = step * u + cx - step * (n - 1) / 2.
    m = np.array([[step, 0.0, cx - step * (n - 1) / 2.0],
                  [0.0, step, cy - step * (n - 1) / 2.0]])
    flags = INTERPOLATIONS[interpolation] | cv2.WARP_INVERSE_MAP
    if outside is None:
        return cv2.warpAffine(image, m, (n, n), flags=flags, borderMode=cv2.BORDER_REPLICATE)
    return cv2.warpAffine(image, m, (n, n), flags=flags, borderMode=cv2.BORDER_CONSTANT,
                          borderValue=float(outside))
