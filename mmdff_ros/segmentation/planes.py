# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Support planes around the target (ROS-free): a table top, a shelf board, the wall just behind.

Planes fitted by RANSAC (Fischler and Bolles 1981) to the border ring of the searched region,
outside the predicted box (:func:`support_planes`), refined by least squares, and followed from
frame to frame (:class:`SupportPlanes`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np


@dataclass(frozen=True)
class SupportPlanes:
    """
    The support planes of one frame, in the camera frame, for the next frames to follow.

    planes: (centre, unit normal) of each plane found, in the order found (supports or not);
    exhausted: the search stopped there because the next plane lacked the support (not at
    ``count`` planes, nor for too few cells left).
    """

    planes: tuple[tuple[np.ndarray, np.ndarray], ...]
    exhausted: bool


def support_planes(points: np.ndarray, margin: np.ndarray, ring: np.ndarray, inner: np.ndarray,
                   count: int, min_support: float, max_inside: float, min_facing: float,
                   iterations: int = 64, follow: Optional[SupportPlanes] = None
                   ) -> tuple[np.ndarray, SupportPlanes]:
    """
    Return the cells on support planes (planes fitted to ``ring``'s cells, not to ``inner``'s).

    points: (rows, cols, 3) camera-frame points of the work grid (z = 0: no depth); margin:
    per-cell inlier distance (m); ring / inner: bool masks of the cells outside / inside the
    predicted box. Up to ``count`` planes are found in turn by RANSAC on the ring's remaining
    cells (fixed-seed samples: deterministic), each refined by least squares on its inliers;
    ``follow`` (a previous frame's planes): each is refined on its inliers here instead (RANSAC
    only where one lost the support), and none is searched beyond an exhausted search. A plane
    is a support only if at least ``min_support`` of the ring's valid cells lie on it and at
    most ``max_inside`` of the box's valid cells lie on it or behind it (seen from the camera:
    a support is seen behind or below the target; a plane through the target's front face and
    its neighbours' has the target's top behind it), and only if it faces the camera: |cos| of
    its normal to the ray to its centre >= ``min_facing`` (a plane seen edge-on is a band of
    image rows at any depth, no surface). Also returns this frame's planes.
    """
    valid = points[..., 2] > 0
    ring, inner = ring & valid, inner & valid
    n_ring, n_inner = int(np.count_nonzero(ring)), int(np.count_nonzero(inner))
    removed, found = np.zeros(valid.shape, bool), []
    if count < 1 or n_ring < 30:
        return removed, SupportPlanes((), False)
    rng = np.random.default_rng(0)
    flat, tol = points.reshape(-1, 3), margin.reshape(-1)
    left = np.flatnonzero(ring.reshape(-1))
    shifted = np.empty_like(flat)   # the points relative to a plane's centre, reused

    def cells(fitted):   # the signed distances to a plane and the cells on it, if it holds
        signed = (np.subtract(flat, fitted[0], out=shifted) @ fitted[1]).reshape(valid.shape)
        plane = valid & (np.abs(signed) < margin)
        return signed, plane, np.count_nonzero(plane & ring) >= min_support * n_ring
    known, exhausted = (list(follow.planes) if follow is not None else []), False
    for _ in range(count):
        if left.size < max(30, min_support * n_ring):
            break
        fitted = _refit_plane(flat, tol, left, *known.pop(0)) if known else None
        held = fitted is not None and cells(fitted)
        if not (held and held[2]):
            if follow is not None and follow.exhausted and not follow.planes[len(found):]:
                exhausted = True   # nothing more was found last time: not searched again
                break
            sample = left[rng.integers(0, left.size, min(left.size, 1500))]
            fitted = _ransac_plane(flat[sample].astype(np.float64), tol[sample], rng, iterations)
            held = fitted is not None and cells(fitted)
            if not (held and held[2]):
                exhausted = fitted is not None
                break
        signed, plane, _ = held
        found.append(fitted)
        centre, normal = fitted
        facing = -float(centre @ normal) / max(float(np.linalg.norm(centre)), 1e-9)
        if facing >= min_facing \
                and np.count_nonzero(inner & (signed < margin)) <= max_inside * max(n_inner, 1):
            removed |= plane
        left = left[~plane.reshape(-1)[left]]
    return removed, SupportPlanes(tuple(found), exhausted)


def _least_squares_plane(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the centre and unit normal (facing the camera at the origin) fitted to ``P``."""
    centre = P.mean(axis=0)
    # the normal is the direction of least spread of the points
    normal = np.linalg.svd(P - centre, full_matrices=False)[2][-1]
    return centre, (-normal if centre @ normal > 0 else normal)


def _refit_plane(points: np.ndarray, tol: np.ndarray, cells: np.ndarray, centre: np.ndarray,
                 normal: np.ndarray) -> Optional[tuple[np.ndarray, np.ndarray]]:
    """
    Refit a known plane by least squares on its inliers among ``points[cells]`` (within ``tol``).

    Every k-th cell, about 1500 as RANSAC samples: the plane moves little between frames.
    """
    cells = cells[::max(1, cells.size // 1500)]
    P = points[cells]
    on = np.abs((P - centre) @ normal) < tol[cells]
    return _least_squares_plane(P[on].astype(np.float64)) if np.count_nonzero(on) >= 3 else None


def _ransac_plane(P: np.ndarray, tol: np.ndarray, rng: np.random.Generator,
                  iterations: int) -> Optional[tuple[np.ndarray, np.ndarray]]:
    """
    Fit a plane to the points ``P`` (n x 3): the best of ``iterations`` random triples.

    Best: most points within their ``tol``; then refined by least squares on its inliers.
    Returns its centre and unit normal, the normal facing the camera at the origin
    (``centre @ normal <= 0``); None when every triple is degenerate.
    """
    tri = P[rng.integers(0, len(P), (iterations, 3))]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(normal, axis=1)
    good = norm > 1e-9
    if not good.any():
        return None
    normal = normal[good] / norm[good, None]
    offset = np.einsum('ij,ij->i', normal, tri[good, 0])
    # in place: a fresh (points x iterations) array per step costs its page faults (5x)
    distance = P @ normal.T
    distance -= offset
    votes = np.count_nonzero(np.abs(distance, out=distance) < tol[:, None], axis=0)
    best = int(np.argmax(votes))
    on = np.abs(P @ normal[best] - offset[best]) < tol
    return _least_squares_plane(P[on])
