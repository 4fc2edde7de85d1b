# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""The generated sequences' ground truth (ROS-free; its definition: the package doc)."""
from __future__ import annotations

from typing import Optional, Sequence

import cv2
import numpy as np

from .scene import Box, MIN_VISIBLE_FRACTION
from ...frame import Intrinsics


def ground_truth(silhouette: Optional[np.ndarray], visible_px: int, width: int,
                 height: int) -> tuple[Optional[Box], float]:
    """GT box (see module doc) and the visible fraction of the silhouette."""
    if silhouette is None:
        return None, 0.0
    hull = cv2.convexHull(silhouette.astype(np.float32))
    area = float(cv2.contourArea(hull))
    fraction = min(visible_px / area, 1.0) if area > 0 else 0.0
    if fraction < MIN_VISIBLE_FRACTION:
        return None, fraction
    # Pixel-centre coordinates -> top-left box convention (+0.5), clipped to the image.
    x0 = max(silhouette[:, 0].min() + 0.5, 0.0)
    y0 = max(silhouette[:, 1].min() + 0.5, 0.0)
    x1 = min(silhouette[:, 0].max() + 0.5, float(width))
    y1 = min(silhouette[:, 1].max() + 0.5, float(height))
    if x1 - x0 < 1 or y1 - y0 < 1:
        return None, fraction
    return (float(x0), float(y0), float(x1 - x0), float(y1 - y0)), fraction


def visible_extent(target: np.ndarray, silhouettes: Sequence[Optional[np.ndarray]],
                   width: int, height: int) -> tuple[Optional[Box], float]:
    """
    Return the people scenes' ground truth.

    The box of the target's visible pixels (``target``, H x W bool) and the visible fraction of
    its full silhouette (union of the parts' projected hulls, also outside the image); None
    below MIN_VISIBLE_FRACTION.
    """
    hulls = [cv2.convexHull(s.astype(np.float32)) for s in silhouettes if s is not None]
    if not hulls:
        return None, 0.0
    pts = np.concatenate(hulls)[:, 0]
    lo = np.floor(pts.min(axis=0)).astype(int)
    size = np.ceil(pts.max(axis=0)).astype(int) - lo + 1
    canvas = np.zeros((size[1], size[0]), np.uint8)
    for hull in hulls:
        cv2.fillConvexPoly(canvas, np.round(hull[:, 0] - lo).astype(np.int32), 1)
    area = int(np.count_nonzero(canvas))
    ys, xs = np.nonzero(target)
    fraction = min(len(xs) / area, 1.0) if area else 0.0
    if fraction < MIN_VISIBLE_FRACTION or len(xs) == 0:
        return None, fraction
    x0, y0 = int(xs.min()), int(ys.min())
    return (float(x0), float(y0), float(xs.max() + 1 - x0), float(ys.max() + 1 - y0)), fraction


def _surface_centroid(depth: np.ndarray, target: np.ndarray,
                      K: Intrinsics) -> tuple[float, float, float]:
    """Mean 3-D point (camera frame) of the exact depth over the target's visible pixels."""
    v, u = np.nonzero(target)
    return tuple(float(np.mean(c)) for c in K.back_project(u, v, depth[v, u]))
