# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
HHA depth encoding (Gupta et al., ECCV 2014; s-gupta/rcnn-depth ``saveHHA.m``).

Three uint8 channels, in this order: horizontal disparity, height above the floor, angle between
the surface normal and gravity. The affine maps are the reference's fixed ones (not per-image
min-max): disparity = 31000 / Z_cm with Z clamped to >= 100 cm, height in cm, angle in degrees
+ 38; rounded and saturated to [0, 255].

Geometry follows ``processDepthImage.m`` / ``computeNormalsSquareSupport.m`` / ``getYDir.m``:
least-squares planes in a (2R+1)^2 window, gravity refined iteratively from the normals.
The camera frame is x right, y down, z forward; 0-based pixels with a 0-based principal point.

Differences from the reference, all deliberate:

* Holes (NaN, inf, <= 0 depth) are masked out of the window sums, so a normal uses only valid
  neighbours, and no normal is computed at a hole; pixels further than R from any hole are
  exactly as without it. A normal also needs a quarter of its window valid and non-collinear
  neighbours. Channels that are undefined (holes; the angle without a normal) are encoded as the
  neutral value 128, not the reference's 255 ("very near") disparity / 218 angle.
* The plane fit is written in pixel offsets from the window centre (the same least-squares
  solution; its moments are exact small integers, so float32 suffices and a 176 px crop costs
  ~1 ms). The normal is oriented so that N . P >= 0, as the reference's final flip.
* Gravity is estimated on a nearest-neighbour subsampled full frame (``work_width``) with the
  reference's R = 10 px at 640 px scaled to that width; the crop is encoded with the gravity and
  floor of the full frame. Height is -P . g directly (the reference's Rodrigues rotation of the
  point cloud gives the same value).
* getYDir.m takes an arbitrary eigenvector when the smallest eigenvalue is repeated (e.g. a
  single fronto-parallel wall); we take the previous y projected onto that eigenspace.
* The iteration may start from a configured camera pitch instead of image-down
  (``features.hha_gravity_prior_pitch``, default 0 = the reference): getYDir.m only converges
  for a camera tilted less than ~45 deg from that start (measured: 43 deg fine, 45 deg 90 deg off).
* The floor (the reference's y_min = min h) may be a low percentile of h instead of the raw
  minimum, so one flying pixel cannot move the floor; 0 reproduces the reference.
"""
from __future__ import annotations

from dataclasses import dataclass
import math
import time
from typing import Optional

import cv2
import numpy as np

from ..frame import check_depth, Frame, InputError, Intrinsics
from ..params import params_or_default

# saveHHA.m constants.
DISPARITY_NUMERATOR = 31000.0  # cm: disparity = 31000 / Z_cm
DISPARITY_MIN_Z_CM = 100.0     # Z clamped to >= 100 cm before the division
ANGLE_OFFSET_DEG = 38.0        # angle channel = degrees + 38 (128 - 90)
# processDepthImage.m: if y_min > -90 cm, the floor is assumed 130 cm below the camera.
FLOOR_MISSING_ABOVE_M = -0.90
FLOOR_DEFAULT_M = -1.30
# getYDir.m: start at image-down; stages of (threshold deg, iterations).
GRAVITY_Y0 = (0.0, 1.0, 0.0)
GRAVITY_STAGES = ((45.0, 5), (15.0, 5))
GRAVITY_RADIUS_AT_640 = 10     # processDepthImage.m: R = 10 for the gravity normals (640 px wide)

HOLE_VALUE = 128               # neutral encoding of an undefined channel (our choice, see above)
MIN_VALID_FRACTION = 0.25      # a normal needs this fraction of its (2R+1)^2 window valid
_MIN_RELATIVE_DET = 1e-6       # below: window points (nearly) collinear, no plane
_EIGEN_TIE = 1e-3              # eigenvalues this close (relative) count as one eigenspace
MIN_GRAVITY_NORMALS = 200      # HHAEncoder keeps its previous gravity if a frame gives fewer


@dataclass(frozen=True)
class GravityEstimate:
    """
    direction: unit gravity vector (pointing down) in the camera frame.

    floor: the height (metres, on the axis h = -P . direction) of the floor: the reference's y_min.
    normals: how many surface normals the direction was estimated from (0: the initial direction).
    """

    direction: np.ndarray
    floor: float
    normals: int = 0


def _check_intrinsics(intrinsics) -> Intrinsics:
    if not isinstance(intrinsics, Intrinsics):
        raise InputError(f'intrinsics must be an Intrinsics, got {type(intrinsics).__name__}')
    return intrinsics


def _valid(depth: np.ndarray) -> np.ndarray:
    with np.errstate(invalid='ignore'):
        return np.isfinite(depth) & (depth > 0)


def _rays(shape, intrinsics: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """X/Z and Y/Z of each pixel's ray (row vector, column vector; broadcast them)."""
    h, w = shape
    x, y = intrinsics.rays(np.arange(w), np.arange(h))
    return x[None, :], y[:, None]


def compute_normals(depth_m: np.ndarray, intrinsics: Intrinsics, radius: int) -> np.ndarray:
    """Return unit normals (H, W, 3) float32, NaN where undefined (see :func:`_normal_planes`)."""
    return cv2.merge(_normal_planes(depth_m, intrinsics, radius))


def _normal_planes(depth_m: np.ndarray, intrinsics: Intrinsics, radius: int):
    """
    Return normal components (nx, ny, nz) as float32 planes, NaN where undefined.

    As computeNormalsSquareSupport.m.

    Per pixel, the least-squares plane 1/Z = a X/Z + b Y/Z + c over the valid pixels of the
    (2R+1)^2 window (zero-padded at the image border, as the reference); the normal is (a, b, c)
    normalised, oriented so that N . P >= 0. The fit is done in pixel offsets (i, j) from the
    window centre, whose moments are separable filters of the validity mask (exact integers) and
    of 1/Z; the 3x3 system is solved with its adjugate.
    """
    depth = check_depth(depth_m)
    intrinsics = _check_intrinsics(intrinsics)
    if isinstance(radius, bool) or not isinstance(radius, (int, np.integer)) or radius < 1:
        raise InputError(f'normal radius must be an int >= 1, got {radius!r}')
    valid = _valid(depth)
    m = valid.astype(np.float32)
    w = np.divide(1.0, depth, out=np.zeros(depth.shape, np.float32), where=valid,
                  dtype=np.float32)  # inverse depth, 0 where masked out
    r = int(radius)
    k = 2 * r + 1
    ones = np.ones(k, np.float32)
    offs = np.arange(-r, r + 1, dtype=np.float32)

    def window_sum(plane, kx, ky):  # sum over the window of plane * kx[i] * ky[j]
        return cv2.sepFilter2D(plane, -1, kx, ky, borderType=cv2.BORDER_CONSTANT)

    s = window_sum(m, ones, ones)
    si, sj = window_sum(m, offs, ones), window_sum(m, ones, offs)
    sii, sij, sjj = (window_sum(m, offs * offs, ones), window_sum(m, offs, offs),
                     window_sum(m, ones, offs * offs))
    sw, swi, swj = window_sum(w, ones, ones), window_sum(w, offs, ones), window_sum(w, ones, offs)
    # Adjugate of the symmetric [[sii, sij, si], [sij, sjj, sj], [si, sj, s]].
    a00 = sjj * s - sj * sj
    a01 = si * sj - sij * s
    a02 = sij * sj - si * sjj
    a11 = sii * s - si * si
    a12 = sij * si - sii * sj
    a22 = sii * sjj - sij * sij
    det = sii * a00 + sij * a01 + si * a02
    # 1/Z = alpha i + beta j + gamma; det >= 0 (Gram matrix) and only the direction matters, so
    # (alpha, beta, gamma) * det = adj @ rhs.
    alpha = a00 * swi + a01 * swj + a02 * sw
    beta = a01 * swi + a11 * swj + a12 * sw
    gamma = a02 * swi + a12 * swj + a22 * sw  # det x (fitted 1/Z at the centre pixel)
    # Back to ray coordinates (i = fx (X/Z - x_c)):
    # a = alpha fx, b = beta fy, c = gamma - a x_c - b y_c.
    x, y = _rays(depth.shape, intrinsics)
    na = alpha * np.float32(intrinsics.fx)
    nb = beta * np.float32(intrinsics.fy)
    nc = gamma - na * x.astype(np.float32) - nb * y.astype(np.float32)
    with np.errstate(invalid='ignore', divide='ignore', over='ignore'):
        well_posed = (valid & (det > _MIN_RELATIVE_DET * sii * sjj * s)
                      & (s >= MIN_VALID_FRACTION * k * k))
        # N . P has the sign of the fitted 1/Z at the centre (gamma): flip so that N . P >= 0.
        inv = np.where(well_posed, np.copysign(1.0, gamma) / np.sqrt(na * na + nb * nb + nc * nc),
                       np.nan).astype(np.float32)
    return na * inv, nb * inv, nc * inv


def _ray_dot(shape, intrinsics: Intrinsics, v) -> np.ndarray:
    """(X/Z, Y/Z, 1) . v per pixel (float32), so that P . v = Z * _ray_dot."""
    x, y = _rays(shape, intrinsics)
    return (float(v[0]) * x + float(v[1]) * y + float(v[2])).astype(np.float32)


def _gravity_from_normals(normals: np.ndarray, initial: np.ndarray) -> np.ndarray:
    """getYDir.m: y <- smallest-eigenvalue eigenvector of sum_W nn^T - sum_F nn^T, sign-aligned."""
    y = initial
    if len(normals) == 0:
        return y
    for thresh_deg, iterations in GRAVITY_STAGES:
        t = math.radians(thresh_deg)
        for _ in range(iterations):
            sim = np.abs(normals @ y)
            # +1 for "wall" normals (perpendicular to y), -1 for "floor" normals (parallel).
            weight = (sim < math.sin(t)).astype(np.float64) - (sim > math.cos(t))
            a = normals.T @ (normals * weight[:, None])
            values, vectors = np.linalg.eigh(a)
            # A repeated smallest eigenvalue (one wall only, or no normal in F or W) leaves the
            # direction free in that eigenspace: take the old y projected onto it.
            tol = _EIGEN_TIE * max(float(np.abs(values).max()), 1e-12)
            basis = vectors[:, values <= values[0] + tol]
            new = basis @ (basis.T @ y)
            if np.linalg.norm(new) < 1e-6:  # old y orthogonal to the eigenspace
                new = vectors[:, 0]
            new /= np.linalg.norm(new)
            y = new if new @ y >= 0 else -new
    return y


def gravity_prior(pitch_deg: float) -> np.ndarray:
    """Return initial gravity, camera pitched down ``pitch_deg`` (0: image-down, the reference)."""
    p = math.radians(pitch_deg)
    return np.array([0.0, math.cos(p), math.sin(p)])


def estimate_gravity(depth_m: np.ndarray, intrinsics: Intrinsics, *,
                     work_width: Optional[int] = None, floor_percentile: float = 0.0,
                     initial=GRAVITY_Y0) -> GravityEstimate:
    """
    Gravity direction and floor height of a full frame (getYDir.m, processDepthImage.m).

    work_width: subsample the frame (nearest neighbour, integer step) to at most about this many
    columns first; None uses it as given. floor_percentile: percentile of h = -P . g taken as the
    floor (0 = the reference's minimum). initial: starting direction of the iteration (reference:
    image-down); the first stage only captures a gravity within ~45 deg of it, so a camera tilted
    more than that needs a prior (:func:`gravity_prior`). The defaults are the reference's
    behaviour; HHAEncoder passes ``features.hha_gravity_width``, ``hha_floor_percentile`` and
    ``hha_gravity_prior_pitch``.
    """
    depth = check_depth(depth_m)
    intrinsics = _check_intrinsics(intrinsics)
    if not 0.0 <= floor_percentile <= 100.0:
        raise InputError(f'floor_percentile must be in [0, 100], got {floor_percentile!r}')
    if work_width is not None and work_width < 1:
        raise InputError(f'work_width must be >= 1, got {work_width!r}')
    initial = np.asarray(initial, dtype=np.float64)
    if initial.shape != (3,) or not np.isfinite(initial).all() or np.linalg.norm(initial) == 0:
        raise InputError(f'initial gravity must be a non-zero 3-vector, got {initial!r}')
    initial = initial / np.linalg.norm(initial)
    step = 1 if work_width is None else max(1, math.ceil(depth.shape[1] / work_width))
    if step > 1:
        depth = depth[::step, ::step]
        intrinsics = intrinsics.crop_resize(0.0, 0.0, 1.0 / step)
    radius = max(1, math.ceil(GRAVITY_RADIUS_AT_640 * depth.shape[1] / 640))
    normals = np.stack(_normal_planes(depth, intrinsics, radius), axis=-1).reshape(-1, 3)
    normals = normals.astype(np.float64)
    normals = normals[np.isfinite(normals[:, 0])]
    direction = _gravity_from_normals(normals, initial)
    valid = _valid(depth)
    heights = -(depth * _ray_dot(depth.shape, intrinsics, direction))[valid]  # h = -P . g
    floor = float(np.percentile(heights, floor_percentile)) if heights.size else FLOOR_DEFAULT_M
    if floor > FLOOR_MISSING_ABOVE_M:
        floor = FLOOR_DEFAULT_M
    return GravityEstimate(direction=direction, floor=floor, normals=len(normals))


def _to_uint8(channels: np.ndarray) -> np.ndarray:
    """Round and saturate to uint8 (MATLAB uint8()); undefined values become HOLE_VALUE."""
    out = np.nan_to_num(channels, nan=HOLE_VALUE, posinf=255.0, neginf=0.0)
    return np.clip(np.rint(out, out=out), 0, 255, out=out).astype(np.uint8)


def encode_hha(depth_m: np.ndarray, intrinsics: Intrinsics, gravity: GravityEstimate,
               radius: int) -> np.ndarray:
    """HHA image (H, W, 3) uint8 of a depth image with a given gravity/floor (saveHHA.m)."""
    depth = check_depth(depth_m)
    if not isinstance(gravity, GravityEstimate):
        raise InputError(f'gravity must be a GravityEstimate, got {type(gravity).__name__}')
    nx, ny, nz = _normal_planes(depth, intrinsics, radius)
    g = np.asarray(gravity.direction, dtype=np.float32)
    z_cm = np.where(_valid(depth), np.float32(100) * depth, np.float32(np.nan)).astype(np.float32)
    disparity = np.float32(DISPARITY_NUMERATOR) / np.maximum(z_cm, np.float32(DISPARITY_MIN_Z_CM))
    height = -(z_cm * _ray_dot(depth.shape, intrinsics, g) + np.float32(100 * gravity.floor))  # cm
    cos_angle = np.clip(nx * g[0] + ny * g[1] + nz * g[2], -1.0, 1.0)
    angle = np.degrees(np.arccos(cos_angle)) + np.float32(ANGLE_OFFSET_DEG)
    return _to_uint8(cv2.merge([disparity, height, angle]))


class HHAEncoder:
    """
    HHA of search-region crops, with gravity and floor from the full frame.

    Gravity is re-estimated on the first frame after :meth:`reset` and then every
    ``features.hha_gravity_interval`` frames (0: first frame only); a frame with fewer than
    MIN_GRAVITY_NORMALS normals (depth dropout) keeps the previous estimate. Several crops of the
    same frame (e.g. scales) share one estimate: frames are counted by identity of the Frame
    object.
    """

    def __init__(self, params=None):
        params = params_or_default(params)
        f = params.features
        self.radius = int(f.hha_normal_radius)
        self.gravity_interval = int(f.hha_gravity_interval)
        self.gravity_width = int(f.hha_gravity_width)
        self.floor_percentile = float(f.hha_floor_percentile)
        self.gravity_prior = gravity_prior(float(f.hha_gravity_prior_pitch))
        if self.radius < 1 or self.gravity_interval < 0 or self.gravity_width < 1:
            raise InputError(f'features.hha_*: need hha_normal_radius >= 1, hha_gravity_interval '
                             f'>= 0, hha_gravity_width >= 1; got {self.radius}, '
                             f'{self.gravity_interval}, {self.gravity_width}')
        self.reset()

    def reset(self) -> None:
        """Forget the gravity estimate (new sequence)."""
        self.gravity: Optional[GravityEstimate] = None
        self.gravity_ms = 0.0  # cost of the last gravity estimate
        self._frame: Optional[Frame] = None
        self._frames_since_gravity = 0

    def _update_gravity(self, frame: Frame) -> None:
        if frame is self._frame:
            return
        self._frame = frame
        due = (self.gravity_interval > 0 and self._frames_since_gravity >= self.gravity_interval)
        if self.gravity is None or due:
            t0 = time.perf_counter()
            estimate = estimate_gravity(frame.depth, frame.intrinsics,
                                        work_width=self.gravity_width,
                                        floor_percentile=self.floor_percentile,
                                        initial=self.gravity_prior)
            self.gravity_ms = 1e3 * (time.perf_counter() - t0)
            # A frame with (almost) no depth keeps the previous estimate instead of a default.
            if self.gravity is None or estimate.normals >= MIN_GRAVITY_NORMALS:
                self.gravity = estimate
            self._frames_since_gravity = 0
        self._frames_since_gravity += 1

    def encode(self, frame: Frame, depth_crop_m: np.ndarray,
               crop_intrinsics: Intrinsics) -> np.ndarray:
        """
        HHA (n, n, 3) uint8 (disparity, height, angle) of a depth crop of ``frame``.

        depth_crop_m: the search region resampled (nearest) to network input size; crop_intrinsics:
        ``frame.intrinsics.crop_resize(...)`` of that resampling.
        """
        if not isinstance(frame, Frame):
            raise InputError(f'frame must be a Frame, got {type(frame).__name__}')
        check_depth(depth_crop_m, 'depth crop')
        _check_intrinsics(crop_intrinsics)
        self._update_gravity(frame)
        return encode_hha(depth_crop_m, crop_intrinsics, self.gravity, self.radius)


def _timing() -> None:
    """Print encode / gravity costs on a generated 640x480 floor-and-wall frame."""
    from ..params import load_params
    rng = np.random.default_rng(0)
    h, w = 480, 640
    k = Intrinsics.default_for(w, h)
    v = np.arange(h, dtype=np.float64)[:, None] - k.cy
    floor = np.where(v > 1, 1.2 * k.fy / np.maximum(v, 1), np.inf)  # camera 1.2 m above the floor
    depth = np.broadcast_to(np.minimum(floor, 3.0), (h, w)) + rng.normal(0, 0.003, (h, w))
    depth = depth.astype(np.float32)
    depth[rng.random((h, w)) < 0.02] = np.nan
    enc = HHAEncoder(load_params())
    n = 176
    crop = np.ascontiguousarray(depth[152:152 + 2 * n:2, 232:232 + 2 * n:2])
    crop_k = k.crop_resize(232, 152, 0.5)
    gravity = estimate_gravity(depth, k, work_width=enc.gravity_width)
    runs = {f'estimate_gravity (640x480 -> {enc.gravity_width} px wide)':
            lambda: estimate_gravity(depth, k, work_width=enc.gravity_width,
                                     floor_percentile=enc.floor_percentile),
            f'encode_hha {n}x{n} crop': lambda: encode_hha(crop, crop_k, gravity, enc.radius)}
    for name, fn in runs.items():
        times = []
        for _ in range(30):
            t0 = time.perf_counter()
            fn()
            times.append(1e3 * (time.perf_counter() - t0))
        print(f'{name}: median {np.median(times):.2f} ms, min {np.min(times):.2f} ms')


if __name__ == '__main__':  # python -m mmdff_ros.features.hha
    _timing()
