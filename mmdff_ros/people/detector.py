# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
People from the depth image alone, no learned weights (``people.*``; ROS-free).

The pipeline of Munaro and Menegatti, "Fast RGB-D people tracking for service robots"
(Autonomous Robots 2014), as PCL's people module implements it, without its HOG + SVM colour
classifier: floor plane, the points above it voxelised and clustered, head-based
sub-clustering (:mod:`.ground`, :mod:`.clusters`), then per candidate the filters (head height
within ``people.height``, width across the line of sight at least ``people.width`` min, at
least ``people.min_voxels`` occupied voxels, the head in the image and seen against the
background) and a geometric score in [0, 1]. The box is the projection of the candidate's
points into the colour image (the pixels they were seen at), down to the floor under its
lowest ones. docs/design.md ("People detector") states the model.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
import time
from typing import Optional

import numpy as np

from .clusters import assign_to_heads, cluster_labels, find_heads, height_map, make_grid
from .ground import above_floor, GroundPoints, to_camera
from ..detector import Detected
from ..frame import clip_box, elapsed_ms, Frame
from ..params import ParamError, params_or_default
from ..segmentation import estimate_floor, FloorPlane

CLASS_ID = 'person'
HEAD_BAND = 0.2      # m below the top: the head (~0.2 m wide; shoulders ~0.45 m, ~0.28 m down)
EXTENT_FROM = 0.3    # m above the floor: the width and extent skip what lies lower (floor noise)
MARGIN_M = 0.25      # m: the height score reaches 1 this far inside people.height
SHOULDER_BAND = 0.6  # m below the top: the shoulders, below the head band
CROWN = 0.12         # m below the top: the crown, which must be seen against the background
BACKGROUND_ROWS = 4  # work-grid rows searched above a head for the background behind it
FRAGMENT_M = 0.1     # m: a head's sub-cluster may reach this above the head's cell
SEEN, CUT, HIDDEN = 'seen', 'cut', 'hidden'   # how the head is seen (_head_view)


@dataclass(frozen=True)
class Person:
    """One detected person: image box (x, y, w, h px), score, metric height and width (m)."""

    box: tuple[float, float, float, float]
    score: float
    height: float
    width: float
    voxels: int
    ground: tuple[float, float]   # the head's position on the floor (lateral, forward m)

    def detected(self) -> Detected:
        """Return it as the detector policy's :class:`~mmdff_ros.detector.Detected`."""
        return Detected(self.box, CLASS_ID, self.score)


def _lateral(ground: np.ndarray, head: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates across and along the line of sight from the camera (the ground origin)."""
    along = head / max(float(np.linalg.norm(head)), 1e-6)
    across = np.array([along[1], -along[0]])
    return ground @ across, ground @ along


def check_params(params) -> None:
    """Raise ParamError for ``people.*`` values the detector cannot use."""
    p = params.people
    for name in ('height', 'width'):
        pair = list(p[name])
        if len(pair) != 2 or not 0 <= pair[0] < pair[1]:
            raise ParamError(f'people.{name} must be [min, max] with 0 <= min < max, got {pair}')
    if not p.voxel > 0 or p.work_width < 1:
        raise ParamError(f'people.voxel must be > 0 and people.work_width >= 1, got '
                         f'{p.voxel}, {p.work_width}')


class PeopleDetector:
    """People in one frame: ``detect(frame)`` -> list of :class:`Person`, best first."""

    def __init__(self, params=None):
        self.update_params(params)
        self.last_ms: Optional[float] = None
        self.floor: Optional[FloorPlane] = None

    def update_params(self, params) -> None:
        self.params = params_or_default(params)
        check_params(self.params)
        p = self.params.people
        self.heights = tuple(float(v) for v in p.height)
        self.widths = tuple(float(v) for v in p.width)
        self.voxel, self.min_voxels = float(p.voxel), int(p.min_voxels)

    def detect(self, frame: Frame, floor: Optional[FloorPlane] = None) -> list[Person]:
        """
        Return the people in ``frame``, best first ([] when no floor is in view).

        ``floor``: the frame's floor when the caller has estimated it already (same params).
        """
        t0 = time.perf_counter()
        self.floor = floor if floor is not None else estimate_floor(
            frame.depth, frame.intrinsics, self.params)
        found = [] if self.floor is None else self._people(frame, self.floor)
        self.last_ms = elapsed_ms(t0)
        return sorted(found, key=lambda person: -person.score)

    def detections(self, frame: Frame) -> list[Detected]:
        """Return the people of ``frame`` as :class:`Detected` (class 'person')."""
        return [person.detected() for person in self.detect(frame)]

    def _people(self, frame: Frame, floor: FloorPlane) -> list[Person]:
        work_width = int(self.params.people.work_width)
        self.first_row = max(1, math.ceil(frame.width / max(work_width, 1)))  # sampled row 1
        pts = above_floor(frame.depth, frame.intrinsics, floor, work_width,
                          float(self.params.segmentation.floor_margin),
                          self.params.occlusion.noise_model)
        if len(pts.height) == 0:
            return []
        self.fov_top = self._fov_top(frame.depth)
        grid = make_grid(pts.ground, self.voxel)
        # A cell holding anything higher than a person is structure (a wall, a shelf): dropped
        # whole, so people standing near walls are not joined to them.
        low = height_map(grid, pts.height) <= self.heights[1]
        keep = low[grid.cells[:, 0], grid.cells[:, 1]]
        pts = GroundPoints(pts.ground[keep], pts.height[keep], pts.pixels[keep])
        grid = grid.subset(keep)
        cell_labels, labels = cluster_labels(grid)
        hm = height_map(grid, pts.height)
        heads = find_heads(hm, cell_labels, self.heights, self.voxel)
        owner = assign_to_heads(grid, labels, heads, self.widths[1] / 2.0)
        # A maximum lower than points it gathers is a fragment (an arm beside the head): its
        # points go to the other heads.
        tops = np.full(len(heads), -np.inf)
        np.maximum.at(tops, owner[owner >= 0], pts.height[owner >= 0])
        whole = [k for k, (_, r, c) in enumerate(heads) if tops[k] <= hm[r, c] + FRAGMENT_M]
        if len(whole) < len(heads):
            heads = [heads[k] for k in whole]
            owner = assign_to_heads(grid, labels, heads, self.widths[1] / 2.0)
        out = []
        for k, (_, r, c) in enumerate(heads):
            head = grid.origin + (np.array([c, r]) + 0.5) * self.voxel
            person = self._candidate(frame, floor, pts, owner == k, head)
            if person is not None:
                out.append(person)
        return out

    def _candidate(self, frame: Frame, floor: FloorPlane, pts: GroundPoints,
                   member: np.ndarray, head: np.ndarray) -> Optional[Person]:
        """Filter one head's sub-cluster and score it; None when it is no person."""
        h, ground = pts.height[member], pts.ground[member]
        body = h >= EXTENT_FROM
        if np.count_nonzero(body) < 3:
            return None
        top = float(np.percentile(h, 99))
        in_head = h >= top - HEAD_BAND
        u = pts.pixels[member][in_head, 0]
        view = self._head_view(frame, pts.pixels[member][h >= top - CROWN])
        if (not self.heights[0] <= top <= self.heights[1] or u.min() < self.first_row
                or u.max() >= frame.width - self.first_row or view == HIDDEN):
            return None   # too short or tall, or the head hidden or cut off at a side
        if view == CUT and (np.count_nonzero(~body) < 3
                            or not self._sides_open(frame, pts.pixels[member][in_head])):
            # cut by the top, and on no floor or not standing out at its sides: a wall or a
            # shelf the view cuts, seen above a desk or between two people; a hanging coat
            return None
        across, along = _lateral(ground[body], head)
        a0, a1 = np.percentile(across, (2, 98))
        width = float(a1 - a0)
        if not self.widths[0] <= width <= self.widths[1]:
            return None
        voxels = self._voxel_count(ground, h)
        if voxels < self.min_voxels:
            return None
        box = self._box(frame, floor, pts.pixels[member], ground[~body])
        if box is None:
            return None
        head_width = self._band_width(ground[in_head], head)
        shoulders = self._band_width(ground[(h < top - HEAD_BAND) & (h >= top - SHOULDER_BAND)],
                                     head)
        score = self._score(top, width, head_width / max(shoulders, 1e-6), voxels)
        return Person(box, score, top, width, voxels, (float(head[0]), float(head[1])))

    @staticmethod
    def _fov_top(depth: np.ndarray) -> int:
        """
        Return the top row of the depth's field of view (a registered depth starts lower).

        The 5th percentile over the columns of each one's first valid row: a column showing
        only a far corridor or a window at the top does not lower it.
        """
        valid = np.isfinite(depth) & (depth > 0)
        first = np.argmax(valid, axis=0)[valid.any(axis=0)]
        return int(np.percentile(first, 5)) if first.size else 0

    def _head_view(self, frame: Frame, head_pixels: np.ndarray) -> str:
        """
        Tell how the head is seen: SEEN whole, CUT by the top of the view, or HIDDEN.

        Above the topmost head pixel of a sampled column, the first valid depth within
        BACKGROUND_ROWS samples must lie HEAD_BAND farther (background behind the head), or
        there is none: then the head is seen whole where the depth's field of view
        (``fov_top``) reaches higher, else cut by it. SEEN or CUT in most columns; else the
        depth above is as near as the head (a bump on a surface, a wall under a shelf): HIDDEN.
        """
        step = self.first_row
        cols = np.unique(head_pixels[:, 0]).astype(int)
        seen = cut = 0
        for col in cols:
            v_top = int(head_pixels[head_pixels[:, 0] == col, 1].min())
            lo = v_top - BACKGROUND_ROWS * step
            above = frame.depth[max(lo, 0):v_top:step, col][::-1]
            above = above[np.isfinite(above) & (above > 0)]
            if above.size:
                seen += bool(above[0] > frame.depth[v_top, col] + HEAD_BAND)
            elif lo >= self.fov_top:
                seen += 1
            else:
                cut += 1
        if seen * 2 > len(cols):
            return SEEN
        return CUT if (seen + cut) * 2 > len(cols) else HIDDEN

    def _sides_open(self, frame: Frame, head_pixels: np.ndarray) -> bool:
        """
        Tell whether a head stands out at both sides: no surface continues it left or right.

        In each row of the head band, the first valid depth within BACKGROUND_ROWS samples
        beyond its leftmost and its rightmost pixel must lie HEAD_BAND farther or nearer (the
        background, or someone in front), or there is none; so in most rows. A wall or a shelf
        cut by the top of the view goes on at the same depth beside the piece a head took.
        """
        step = self.first_row
        rows = np.unique(head_pixels[:, 1]).astype(int)
        ok = 0
        for row in rows:
            cols = head_pixels[head_pixels[:, 1] == row, 0].astype(int)
            open_sides = 0
            for edge, direction in ((cols.min(), -1), (cols.max(), 1)):
                probe = edge + direction * step * np.arange(1, BACKGROUND_ROWS + 1)
                side = frame.depth[row, probe[(probe >= 0) & (probe < frame.width)]]
                side = side[np.isfinite(side) & (side > 0)]
                open_sides += bool(side.size == 0
                                   or abs(side[0] - frame.depth[row, edge]) > HEAD_BAND)
            ok += open_sides == 2
        return ok * 2 > len(rows)

    def _voxel_count(self, ground: np.ndarray, height: np.ndarray) -> int:
        """Return how many voxels of side people.voxel the points occupy."""
        idx = np.floor(np.column_stack([ground, height]) / self.voxel).astype(np.int64)
        idx -= idx.min(axis=0)
        span = idx.max(axis=0) + 1
        return int(np.unique((idx[:, 0] * span[1] + idx[:, 1]) * span[2] + idx[:, 2]).size)

    @staticmethod
    def _band_width(ground: np.ndarray, head: np.ndarray) -> float:
        """Return the width across the line of sight of a band's points (0: none)."""
        across, _ = _lateral(ground, head)
        return float(np.ptp(across)) if across.size else 0.0

    def _box(self, frame: Frame, floor: FloorPlane, pixels: np.ndarray,
             low: np.ndarray) -> Optional[tuple[float, float, float, float]]:
        """
        Return the image box of the candidate's points, down to the floor under them; clipped.

        ``pixels``: where its points were seen; ``low``: the ground positions of those below
        EXTENT_FROM, whose floor contact (the feet, hidden by the floor margin) ends the box.
        Each sample stands for ``first_row`` pixels around it.
        """
        half = self.first_row / 2.0
        u, v = pixels[:, 0], pixels[:, 1]
        bottom = float(v.max())
        if len(low):
            P = to_camera(low, np.zeros(len(low)), floor)
            if np.all(P[:, 2] > 0.05):
                _, v_floor = frame.intrinsics.project(P[:, 0], P[:, 1], P[:, 2])
                bottom = max(bottom, float(np.percentile(v_floor, 95)))
        # Pixel centres (the convention of K) to box coordinates: pixel i spans [i, i + 1).
        x0, y0 = float(u.min()) - half + 0.5, float(v.min()) - half + 0.5
        x1, y1 = float(u.max()) + half + 0.5, bottom + half + 0.5
        return clip_box((x0, y0, x1 - x0, y1 - y0), frame.width, frame.height)

    def _score(self, top: float, width: float, head_ratio: float, voxels: int) -> float:
        """
        Return the geometric mean of three scores in [0, 1]: height, head shape and density.

        Height: 1 from MARGIN_M inside ``people.height``, falling to 0 at its ends. Head: the
        top HEAD_BAND is narrower than the shoulders below it (``head_ratio`` of their widths:
        1 up to 0.6, 0 from 0.9: a box or a wall is as wide at the top). Density: the occupied
        voxels against half of the front surface's (height x width / voxel^2).
        """
        lo, hi = self.heights
        s_height = min(1.0, max(0.0, min(top - lo, hi - top) / MARGIN_M))
        s_head = min(1.0, max(0.0, (0.9 - head_ratio) / 0.3))
        s_density = min(1.0, voxels / max(0.5 * top * width / self.voxel ** 2, 1.0))
        return float(math.prod((s_height, s_head, s_density)) ** (1.0 / 3.0))
