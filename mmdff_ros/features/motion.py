# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Motion image (Gkioxari & Malik, CVPR 2015; gkioxari/ActionTubes ``compute_OF/compute_flow.m``).

Optical flow from the previous to the current colour crop of the same region, on grey images,
encoded as three uint8 channels: x-flow, y-flow and magnitude, each 16 v + 128 clipped to
[0, 255] (max_flow 8 px maps to the range). The reference's flow is a variational method (mex_OF);
here it is OpenCV's DIS (default, fast) or Farneback, selected by ``features.flow_method``.
"""
from __future__ import annotations

import time
from typing import Optional

import cv2
import numpy as np

from ..frame import InputError
from ..params import params_or_default

MAX_FLOW = 8.0                 # compute_flow.m: max_flow = 8 px
FLOW_SCALE = 128.0 / MAX_FLOW  # = 16
FLOW_OFFSET = 128.0            # zero flow; also the motion network's mean on every channel
DIS_PRESETS = {'ultrafast': cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST,
               'fast': cv2.DISOPTICAL_FLOW_PRESET_FAST,
               'medium': cv2.DISOPTICAL_FLOW_PRESET_MEDIUM}
FLOW_METHODS = ('dis', 'farneback')
# Farneback (selectable alternative): pyr_scale, levels, winsize, iterations, poly_n, poly_sigma,
# flags: the values of OpenCV's optical-flow tutorial.
FARNEBACK_ARGS = (0.5, 3, 15, 3, 5, 1.2, 0)
DIS_MIN_SIDE = 12              # OpenCV's DIS needs width or height >= 12 px


def encode_flow(flow: np.ndarray) -> np.ndarray:
    """
    (H, W, 2) flow in pixels -> (H, W, 3) uint8 motion image (compute_flow.m).

    Channels: 16 u + 128, 16 v + 128, 16 sqrt(u^2 + v^2) + 128, clipped to [0, 255], rounded
    (MATLAB uint8). Non-finite flow counts as zero.
    """
    if (not isinstance(flow, np.ndarray) or flow.ndim != 3 or flow.shape[2] != 2
            or not np.issubdtype(flow.dtype, np.floating)):
        raise InputError(f'flow must be an H x W x 2 float array, got '
                         f'{getattr(flow, "shape", None)} {getattr(flow, "dtype", type(flow))}')
    flow = flow.astype(np.float32, copy=False)
    if not np.isfinite(flow).all():   # DIS/Farneback give finite flow: skip the copy then
        flow = np.nan_to_num(flow, nan=0.0, posinf=0.0, neginf=0.0)
    u, v = cv2.split(flow)
    motion = cv2.merge([u, v, cv2.magnitude(u, v)])
    # One saturating pass: uint8(16 x + 128), rounded half to even like np.rint (half the cost
    # of the numpy scale / rint / clip / astype chain on a 208 px crop).
    return cv2.addWeighted(motion, FLOW_SCALE, motion, 0.0, FLOW_OFFSET, dtype=cv2.CV_8U)


def _check_crop(image, name: str) -> np.ndarray:
    if (not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.ndim != 3
            or image.shape[2] != 3 or image.size == 0):
        raise InputError(f'{name} must be a non-empty H x W x 3 uint8 RGB array, got '
                         f'{getattr(image, "shape", None)} {getattr(image, "dtype", type(image))}')
    return image


class MotionImage:
    """Motion images of consecutive crops; one DIS instance is reused for the whole sequence."""

    def __init__(self, params=None):
        params = params_or_default(params)
        f = params.features
        self.method = str(f.flow_method)
        if self.method not in FLOW_METHODS:
            raise InputError(f'features.flow_method must be one of {FLOW_METHODS}, '
                             f'got {self.method!r}')
        self._dis = None
        if self.method == 'dis':
            preset = str(f.dis_preset)
            if preset not in DIS_PRESETS:
                raise InputError(f'features.dis_preset must be one of {sorted(DIS_PRESETS)}, '
                                 f'got {preset!r}')
            self._dis = cv2.DISOpticalFlow_create(DIS_PRESETS[preset])
        self.flow_ms = 0.0  # cost of the last flow computation

    def flow(self, prev_rgb_crop: Optional[np.ndarray], rgb_crop: np.ndarray) -> np.ndarray:
        """Return (H, W, 2) float32 optical flow in px, previous to current crop; 0 if None."""
        cur = _check_crop(rgb_crop, 'colour crop')
        h, w = cur.shape[:2]
        if prev_rgb_crop is None:
            self.flow_ms = 0.0
            return np.zeros((h, w, 2), np.float32)
        prev = _check_crop(prev_rgb_crop, 'previous colour crop')
        if prev.shape != cur.shape:
            raise InputError(f'previous crop {prev.shape[1]}x{prev.shape[0]} and current crop '
                             f'{w}x{h} differ: the motion image needs two crops of one region')
        if self._dis is not None and max(h, w) < DIS_MIN_SIDE:
            raise InputError(f'crop {w}x{h} too small for DIS flow '
                             f'(needs a side >= {DIS_MIN_SIDE})')
        t0 = time.perf_counter()
        grey0 = cv2.cvtColor(prev, cv2.COLOR_RGB2GRAY)
        grey1 = cv2.cvtColor(cur, cv2.COLOR_RGB2GRAY)
        if self._dis is not None:
            flow = self._dis.calc(grey0, grey1, None)
        else:
            flow = cv2.calcOpticalFlowFarneback(grey0, grey1, None, *FARNEBACK_ARGS)
        self.flow_ms = 1e3 * (time.perf_counter() - t0)
        return flow

    def compute(self, prev_rgb_crop: Optional[np.ndarray], rgb_crop: np.ndarray) -> np.ndarray:
        """Motion image (H, W, 3) uint8 of two RGB crops of the same region (prev may be None)."""
        return encode_flow(self.flow(prev_rgb_crop, rgb_crop))


def _timing() -> None:
    """Print the cost of a 176 x 176 motion image for each method and DIS preset."""
    from ..params import load_params
    rng = np.random.default_rng(0)
    tex = cv2.GaussianBlur(rng.integers(0, 256, (240, 240, 3), dtype=np.uint8), (0, 0), 2)
    prev, cur = tex[20:196, 20:196], tex[18:194, 23:199]
    configs = [{'features.flow_method': 'dis', 'features.dis_preset': p} for p in DIS_PRESETS]
    configs.append({'features.flow_method': 'farneback'})
    for overrides in configs:
        motion = MotionImage(load_params(overrides))
        motion.compute(prev, cur)
        times = []
        for _ in range(30):
            t0 = time.perf_counter()
            motion.compute(prev, cur)
            times.append(1e3 * (time.perf_counter() - t0))
        print(f'{overrides}: median {np.median(times):.2f} ms, min {np.min(times):.2f} ms')


if __name__ == '__main__':  # python -m mmdff_ros.features.motion
    _timing()
