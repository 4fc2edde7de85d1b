# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The target's connected depth region and the reported box it gives (ROS-free).

:meth:`DepthSegmenter.segment` (the depth band, the discontinuities, the floor and support
planes, the colour trim and the cut: the package doc) returns a :class:`Segment`;
:meth:`DepthSegmenter.blend` mixes its extent into the filter's box.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional

import cv2
import numpy as np

from .colour import ColourModel, trim_by_colour
from .floor import FloorPlane
from .planes import support_planes, SupportPlanes
from .rigidity import Rigidity
from ..features.hha import _ray_dot
from ..frame import InputError, Intrinsics
from ..occlusion.depth import depth_noise_std
from ..params import params_or_default

Box = tuple[float, float, float, float]


@dataclass(frozen=True)
class Segment:
    """
    The target's depth segment in one frame.

    mask: bool array over the region of interest subsampled by ``step`` (``origin``: its
      full-frame pixel (x, y) of cell (0, 0)); None when there was no segment.
    box: the mask's extent (full-frame (x, y, w, h)), extended down to the floor contact when
      the region stands on the floor; None with mask None.
    depth: median depth of the mask (m). depth_agreement: exp(-d^2 / 2 s^2) of the distance d of
      the model depth to the mask's 10th-90th percentile depth range (0 inside it),
      s = max(model std, segmentation.min_std). width_agreement /
      height_agreement: 1-D IoU of the box's x / y interval with the reference box's.
    confidence: depth_agreement x sqrt(width_agreement x height_agreement).
    plausible: confidence >= segmentation.min_confidence and the mask has enough pixels.
    split: the component was trimmed by colour or cut where it outgrew the predicted box (a
      touching neighbour).
    reason: why there is no plausible segment ('' when there is).
    planes: the support planes fitted (None: none were), for the next frame to follow.
    """

    mask: Optional[np.ndarray]
    origin: tuple[int, int]
    step: int
    box: Optional[Box]
    depth: float
    depth_agreement: float
    width_agreement: float
    height_agreement: float
    confidence: float
    plausible: bool
    split: bool
    reason: str = ''
    planes: Optional[SupportPlanes] = None


def _interval_iou(a0: float, a1: float, b0: float, b1: float) -> float:
    inter = max(0.0, min(a1, b1) - max(a0, b0))
    union = max(a1, b1) - min(a0, b0)
    return inter / union if union > 0 else 0.0


def cut_to_box(mask: np.ndarray, lo: float, hi: float, axis: int, growth: float,
               closeness: float) -> bool:
    """
    Cut ``mask`` (in place) where it extends beyond [lo, hi) by more than ``growth`` cells.

    Cell units along ``axis`` (1 = columns, 0 = rows). The cut is at the weakest line (fewest
    mask cells) within ``growth`` of the box edge, ties broken towards the edge by
    ``closeness`` (cost per box length of distance). Returns True if it cut.
    """
    profile = mask.sum(axis=1 - axis).astype(np.float64)
    idx = np.flatnonzero(profile)
    if idx.size == 0:
        return False
    length = max(hi - lo, 1.0)
    inside = profile[max(int(lo), 0):max(int(math.ceil(hi)), int(lo) + 1)]
    scale = max(float(np.median(inside)) if inside.size else 1.0, 1.0)
    cut = False
    for edge, sign in ((hi, 1), (lo, -1)):
        beyond = (idx[-1] + 1 - edge) if sign > 0 else (edge - idx[0])
        if beyond <= growth:
            continue
        a = int(max(math.floor(edge - growth), 0))
        b = int(min(math.ceil(edge + growth), len(profile) - 1))
        k = np.arange(a, b + 1)
        cost = profile[k] / scale + closeness * np.abs(k - edge) / length
        c = int(k[np.argmin(cost)])
        sl = [slice(None), slice(None)]
        sl[axis] = slice(c, None) if sign > 0 else slice(0, c + 1)
        mask[tuple(sl)] = False
        cut = True
    return cut


class DepthSegmenter:
    """
    Segment the target from the depth image (see the package doc).

    Parameters in ``segmentation.*``. Stateless: the tracker passes the prediction, depth model
    and floor.
    """

    def __init__(self, params=None):
        self.update_params(params_or_default(params))

    def update_params(self, params) -> None:
        """Take new settings (``segmentation.*``, the valid depth range) between frames."""
        p = params.segmentation
        # checked before any is taken: refused settings leave the current ones whole
        if int(p.work_pixels) < 100 or float(p.roi_margin) < 0 \
                or not 0 <= float(p.blend_weight) <= 1 or not 1 <= int(p.colour_bins) <= 64 \
                or not 0 <= float(p.colour_rate) <= 1 or int(p.rigid_frames) < 0 \
                or float(p.rigid_tolerance) < 0 or int(p.support_planes) < 0:
            raise InputError('segmentation: need work_pixels >= 100, roi_margin >= 0, '
                             '0 <= blend_weight <= 1, 1 <= colour_bins <= 64, '
                             '0 <= colour_rate <= 1, rigid_frames >= 0, rigid_tolerance >= 0 '
                             f'and support_planes >= 0; got {int(p.work_pixels)}, '
                             f'{float(p.roi_margin)}, {float(p.blend_weight)}, '
                             f'{int(p.colour_bins)}, {float(p.colour_rate)}, '
                             f'{int(p.rigid_frames)}, {float(p.rigid_tolerance)}, '
                             f'{int(p.support_planes)}')
        self.roi_margin = float(p.roi_margin)
        self.work_pixels = int(p.work_pixels)
        self.band_std = float(p.band_std)
        self.band_min = float(p.band_min)
        self.jump_relative = float(p.jump_relative)
        self.jump_min = float(p.jump_min)
        self.jump_noise = float(p.jump_noise_factor)
        self.floor_margin = float(p.floor_margin)
        self.growth = float(p.growth)
        self.cut_closeness = float(p.cut_closeness)
        self.min_std = float(p.min_std)
        self.min_confidence = float(p.min_confidence)
        self.min_fill = float(p.min_fill)
        self.blend_weight = float(p.blend_weight)
        self.min_measured = float(p.min_measured_fraction)
        self.colour_bins = int(p.colour_bins)
        self.colour_rate = float(p.colour_rate)
        self.colour_threshold = float(p.colour_threshold)
        self.rigid_frames = int(p.rigid_frames)
        self.rigid_tolerance = float(p.rigid_tolerance)
        self.support_planes = int(p.support_planes)
        self.plane_margin = float(p.plane_margin)
        self.plane_noise = float(p.plane_noise_factor)
        self.plane_min_support = float(p.plane_min_support)
        self.plane_max_inside = float(p.plane_max_inside)
        self.plane_min_facing = float(p.plane_min_facing)
        self.plane_refit_interval = int(p.plane_refit_interval)
        self.noise_model = tuple(float(v) for v in params.occlusion.noise_model)
        self.depth_min = float(params.occlusion.depth_min)
        self.depth_max = float(params.occlusion.depth_max)

    def colour_model(self) -> ColourModel:
        """Return an empty colour model with the current ``colour_bins`` and ``colour_rate``."""
        return ColourModel(self.colour_bins, self.colour_rate)

    def rigidity(self) -> Rigidity:
        """Return an undecided rigidity test with the current ``rigid_*`` settings."""
        return Rigidity(self.rigid_frames, self.rigid_tolerance)

    def learn_colours(self, colours: ColourModel, color: np.ndarray, segment: Segment) -> None:
        """Learn the target's colours from a plausible ``segment`` of the colour image."""
        if segment.mask is None or not segment.plausible:
            return
        (x0, y0), step, (rows, cols) = segment.origin, segment.step, segment.mask.shape
        cells = color[y0::step, x0::step][:rows, :cols]
        colours.learn(cells, segment.mask)

    def _none(self, origin, step, reason: str, planes=None) -> Segment:
        nan = float('nan')
        return Segment(None, origin, step, None, nan, 0.0, 0.0, 0.0, 0.0, False, False, reason,
                       planes)

    def segment(self, depth_m: np.ndarray, intrinsics: Intrinsics, box,
                target_depth: float, target_std: float,
                floor: Optional[FloorPlane] = None, reference=None,
                color: Optional[np.ndarray] = None,
                colours: Optional[ColourModel] = None,
                planes: Optional[SupportPlanes] = None) -> Segment:
        """
        Find the target's connected depth region around ``box`` (the predicted / filter box).

        target_depth, target_std (m): the depth model (NaN std: band_min alone).
        floor: the floor plane (None: no floor removal). reference: the box the extent should
        agree with (the previous reported box; default ``box``). color (H x W x 3 RGB) and
        colours: the target's colour model, which trims other regions' colours off the mask
        and finds no segment where the region is, on average, of its surroundings' colours (a
        neighbour the filter jumped onto); none before it has learnt anything. planes: a
        previous frame's support planes to follow (:func:`support_planes`; None: search them).
        """
        if not isinstance(depth_m, np.ndarray) or depth_m.ndim != 2 or depth_m.size == 0:
            raise InputError('depth must be a non-empty H x W array in metres')
        x, y, w, h = (float(v) for v in box)
        if not all(map(math.isfinite, (x, y, w, h))) or w <= 0 or h <= 0:
            raise InputError(f'box {box!r} must be finite with positive width and height')
        x0, y0, x1, y1, step = self._roi(x, y, w, h, depth_m.shape)
        if x1 - x0 < 2 or y1 - y0 < 2:
            return self._none((x0, y0), 1, 'outside the image')
        if not math.isfinite(target_depth):
            return self._none((x0, y0), step, 'no target depth')
        z, holes = self._work_depth(depth_m[y0:y1:step, x0:x1:step])
        # The predicted box in cells of the work grid, and the cells it covers.
        cells = ((x - x0) / step, (y - y0) / step, (x + w - x0) / step, (y + h - y0) / step)
        in_box = (slice(max(int(cells[1]), 0), int(math.ceil(cells[3]))),
                  slice(max(int(cells[0]), 0), int(math.ceil(cells[2]))))
        inner = ~holes[in_box]
        if inner.size == 0 or np.count_nonzero(inner) < self.min_measured * inner.size:
            return self._none((x0, y0), step, 'too little measured depth in the box')
        std = target_std if math.isfinite(target_std) else 0.0
        work_k = intrinsics.crop_resize(x0, y0, 1.0 / step)
        # Median-filtered depth for the floor and support-plane tests (noise would eat the feet).
        smooth = cv2.medianBlur(z, 5) if floor is not None or self.support_planes > 0 else None
        candidate, edge = self._candidates(z, smooth, target_depth, std, floor, work_k)
        fitted = None
        if self.support_planes > 0:
            removed, fitted = self._support(z, smooth, work_k, in_box, planes)
            candidate &= ~removed
        likely = (colours.likelihood(color[y0:y1:step, x0:x1:step])
                  if colours is not None and color is not None else None)
        mask, split = self._target_region(candidate, edge, holes, likely, cells,
                                          (self.growth * w / step, self.growth * h / step))
        if mask is None:
            return self._none((x0, y0), step, 'no region at the target depth', fitted)
        if np.count_nonzero(mask) < self.min_fill * (w / step) * (h / step):
            return self._none((x0, y0), step, 'region too small', fitted)
        if likely is not None and float(likely[mask].mean()) < self.colour_threshold:
            return self._none((x0, y0), step, 'colours of the surroundings, not the target',
                              fitted)
        return self._measure(z, holes, mask, split, (x0, y0, x1, y1, step), intrinsics, floor,
                             target_depth, std, reference if reference is not None else box,
                             depth_m.shape[0], fitted)

    def _roi(self, x, y, w, h, shape) -> tuple[int, int, int, int, int]:
        """Return the searched region (x0, y0, x1, y1) clipped to the image, and its step."""
        H, W = shape
        mx, my = self.roi_margin * w, self.roi_margin * h
        x0, y0 = max(0, int(math.floor(x - mx))), max(0, int(math.floor(y - my)))
        x1, y1 = min(W, int(math.ceil(x + w + mx))), min(H, int(math.ceil(y + h + my)))
        step = max(1, int(math.ceil(math.sqrt(max(x1 - x0, 1) * max(y1 - y0, 1)
                                              / self.work_pixels))))
        return x0, y0, x1, y1, step

    def _measure(self, z, holes, mask, split, roi, intrinsics, floor, target_depth, std,
                 reference, height: int, planes: Optional[SupportPlanes]) -> Segment:
        """Return the Segment of ``mask`` (image ``height``): its box and model agreement."""
        x0, y0, x1, y1, step = roi
        rows = np.flatnonzero(mask.any(axis=1))
        cols = np.flatnonzero(mask.any(axis=0))
        sx0, sx1 = x0 + cols[0] * step, min(x0 + (cols[-1] + 1) * step, x1)
        sy0, sy1 = y0 + rows[0] * step, min(y0 + (rows[-1] + 1) * step, y1)
        if floor is not None:
            sy1 = self._floor_contact(z, mask, rows[-1], x0, y0, step, intrinsics, floor, sy1,
                                      height)
        seg_box = (float(sx0), float(sy0), float(sx1 - sx0), float(sy1 - sy0))
        a_d, d = self._depth_agreement(z[mask & ~holes], target_depth, std)
        rx, ry, rw, rh = (float(v) for v in reference)
        a_w = _interval_iou(sx0, sx1, rx, rx + rw)
        a_h = _interval_iou(sy0, sy1, ry, ry + rh)
        conf = a_d * math.sqrt(a_w * a_h)
        plausible = conf >= self.min_confidence
        return Segment(mask, (x0, y0), step, seg_box, d, a_d, a_w, a_h, conf, plausible, split,
                       '' if plausible else 'disagrees with the depth model or the box', planes)

    def _work_depth(self, sub: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        Return the subsampled depth with 0 where invalid and small holes filled, and the holes.

        Structured-light holes along edges (also inside the target: an arm in front of the
        torso) would cut the region: small holes take their farthest valid neighbour.
        """
        z = np.asarray(sub, np.float32)
        with np.errstate(invalid='ignore'):
            valid = np.isfinite(z) & (z >= self.depth_min) & (z <= self.depth_max)
        z = np.where(valid, z, np.float32(0))
        holes = ~valid
        return np.where(holes, cv2.dilate(z, np.ones((5, 5), np.uint8)), z), holes

    def _candidates(self, z: np.ndarray, smooth: Optional[np.ndarray], target_depth: float,
                    std: float, floor: Optional[FloorPlane],
                    K: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
        """
        Return the cells in the depth band off the floor, and the depth discontinuities.

        smooth: ``z`` median-filtered (needed with a floor); K: the work grid's intrinsics.
        """
        valid = z > 0
        band = max(self.band_std * std, self.band_min)
        candidate = valid & (np.abs(z - np.float32(target_depth)) <= band)
        # Depth discontinuities: the depth range over the 4-neighbourhood exceeds the jump.
        cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
        spread = cv2.dilate(z, cross) - cv2.erode(z, cross)
        jump = np.maximum(np.float32(self.jump_relative) * z, np.float32(self.jump_min))
        if self.jump_noise > 0:   # steps beyond the sensor's noise at that depth
            jump = np.maximum(jump, self.jump_noise * depth_noise_std(z, self.noise_model))
        edge = spread > jump
        if floor is not None:
            height = -smooth * _ray_dot(z.shape, K, floor.gravity) - np.float32(floor.height)
            candidate &= ~((smooth > 0) & (height < self.floor_margin))
        return candidate, edge

    def _support(self, z: np.ndarray, smooth: np.ndarray, K: Intrinsics, in_box,
                 follow: Optional[SupportPlanes]) -> tuple[np.ndarray, SupportPlanes]:
        """
        Return the work-grid cells on support planes around the box, and the planes.

        :func:`support_planes`, following ``follow`` (a previous frame's planes) if given.
        smooth: ``z`` median-filtered, whose points the planes are fitted to (as the floor
        test's); K: the work grid's intrinsics; in_box: the (row, column) slices of the predicted
        box. Inliers lie within max(plane_margin, plane_noise_factor x sigma(z)) of a plane (the
        depth noise model of a single pixel).
        """
        rows, cols = z.shape
        v, u = np.mgrid[0:rows, 0:cols].astype(np.float32)
        points = np.stack(K.back_project(u, v, smooth), axis=2)
        margin = np.maximum(self.plane_noise * depth_noise_std(z, self.noise_model),
                            np.float32(self.plane_margin))
        inner = np.zeros(z.shape, bool)
        inner[in_box] = True
        return support_planes(points, margin, ~inner, inner, self.support_planes,
                              self.plane_min_support, self.plane_max_inside,
                              self.plane_min_facing, follow=follow)

    def _target_region(self, candidate: np.ndarray, edge: np.ndarray, holes: np.ndarray,
                       likely: Optional[np.ndarray], cells: tuple[float, float, float, float],
                       growth: tuple[float, float]) -> tuple[Optional[np.ndarray], bool]:
        """
        Return the target's component (None if there is none) and whether it was cut.

        likely: P(target | colour) per cell (None: no colour model yet); cells: the predicted
        box (x0, y0, x1, y1) in work-grid cells; growth: the cut margins (cells) along x and y
        (:func:`cut_to_box`).
        """
        bx0, by0, bx1, by1 = cells
        n, labels = cv2.connectedComponents((candidate & ~edge).astype(np.uint8), connectivity=4)
        # The component with the most cells inside the predicted box is the target.
        inner = labels[max(int(by0), 0):int(math.ceil(by1)), max(int(bx0), 0):int(math.ceil(bx1))]
        counts = np.bincount(inner.ravel(), minlength=n)
        counts[0] = 0
        if n < 2 or counts.max() == 0:
            return None, False
        mask = labels == int(np.argmax(counts))
        split = False
        if likely is not None:   # appearance first: a touching region of other colours
            split = trim_by_colour(mask, likely, 1, self.colour_threshold)
            split |= trim_by_colour(mask, likely, 0, self.colour_threshold)
        split |= cut_to_box(mask, bx0, bx1, 1, growth[0], self.cut_closeness)
        split |= cut_to_box(mask, by0, by1, 0, growth[1], self.cut_closeness)
        # Give back the ring of edge cells the discontinuity test took off (and holes there).
        ring = cv2.dilate(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
        mask |= ring & ((edge & candidate) | holes)
        return mask, split

    def _depth_agreement(self, measured: np.ndarray, target_depth: float,
                         std: float) -> tuple[float, float]:
        """
        Return the depth agreement of the mask's measured depths and their median (m).

        The depth model is the nearest part of the target (a person's head and shoulders under
        a high camera, 0.5 m nearer than the median of the whole body): the distance is to the
        mask's central depth range (10th-90th percentile), 0 inside it.
        """
        nan = float('nan')
        lo, d, hi = np.percentile(measured, (10, 50, 90)) if measured.size else (nan, nan, nan)
        gap = max(lo - target_depth, target_depth - hi, 0.0)
        s = max(std, self.min_std)
        a_d = math.exp(-0.5 * (gap / s) ** 2) if math.isfinite(d) else 0.0
        return a_d, float(d)

    def _floor_contact(self, z, mask, last_row, x0, y0, step, intrinsics, floor, bottom, H):
        """
        Move the box bottom down over what the floor test removed.

        A target standing on the floor loses its lowest floor_margin, so its lowest cells, if
        they are within 2 x floor_margin of the floor, are lowered by up to floor_margin and
        projected.
        """
        cols = np.flatnonzero(mask[last_row] & (z[last_row] > 0))
        if cols.size == 0:
            return bottom
        u = x0 + cols * step          # the cells are the full-frame pixels sampled
        v = y0 + last_row * step
        d = z[last_row, cols].astype(np.float64)
        P = np.stack(intrinsics.back_project(u, v, d), axis=1)
        g = floor.gravity
        above = -(P @ g) - floor.height
        if float(np.median(above)) > 2 * self.floor_margin:
            return bottom
        low = P + np.clip(above, 0.0, self.floor_margin)[:, None] * g[None, :]
        _, v_floor = intrinsics.project(low[:, 0], low[:, 1], low[:, 2])
        return min(max(bottom, float(np.median(v_floor)) + 0.5), float(H))

    def blend(self, filter_box, segment: Segment) -> Box:
        """
        Return the reported box: the filter box blended towards the segment.

        Each of the x and y intervals is the filter's moved towards the segment's by
        blend_weight x depth agreement x that interval's agreement; the filter box itself when
        the segment is implausible or missing.
        """
        fx, fy, fw, fh = (float(v) for v in filter_box)
        if segment.box is None or not segment.plausible:
            return fx, fy, fw, fh
        sx, sy, sw, sh = segment.box
        aw = self.blend_weight * segment.depth_agreement * segment.width_agreement
        ah = self.blend_weight * segment.depth_agreement * segment.height_agreement
        x0 = (1 - aw) * fx + aw * sx
        x1 = (1 - aw) * (fx + fw) + aw * (sx + sw)
        y0 = (1 - ah) * fy + ah * sy
        y1 = (1 - ah) * (fy + fh) + ah * (sy + sh)
        return x0, y0, x1 - x0, y1 - y0
