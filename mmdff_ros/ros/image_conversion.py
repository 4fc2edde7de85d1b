"""sensor_msgs/Image and CameraInfo <-> numpy, without cv_bridge (no Jazzy wheel exists).

Follows the numpy path of cv_bridge (ros-perception/vision_opencv ``core.py``): the dtype comes
from the encoding, the byte order from ``is_bigendian``; rows are read through ``step`` so padded
rows work; the result is a zero-copy view of ``msg.data`` when no padding, byte swap or channel
change is needed. Depth follows REP 118: 16UC1 millimetres with 0 = invalid, 32FC1 metres with
non-finite = invalid; both become float32 metres with NaN where invalid (the `Frame` convention).
"""
from __future__ import annotations

import array
import sys

import cv2
import numpy as np
from sensor_msgs.msg import CameraInfo, Image

from mmdff_ros.frame import InputError, Intrinsics

# encoding -> (dtype, channels). The five colour encodings depth_image_proc accepts, the two
# REP 118 depth encodings, and mono16 for completeness of the debug/IR path.
ENCODINGS = {
    'rgb8': (np.uint8, 3),
    'bgr8': (np.uint8, 3),
    'rgba8': (np.uint8, 4),
    'bgra8': (np.uint8, 4),
    'mono8': (np.uint8, 1),
    'mono16': (np.uint16, 1),
    '16UC1': (np.uint16, 1),
    '32FC1': (np.float32, 1),
}
COLOR_ENCODINGS = ('rgb8', 'bgr8', 'rgba8', 'bgra8', 'mono8')
DEPTH_ENCODINGS = ('16UC1', '32FC1')

# cv2 conversion to RGB for each colour encoding (None: already RGB).
_TO_RGB = {
    'rgb8': None,
    'bgr8': cv2.COLOR_BGR2RGB,
    'rgba8': cv2.COLOR_RGBA2RGB,
    'bgra8': cv2.COLOR_BGRA2RGB,
    'mono8': cv2.COLOR_GRAY2RGB,
}

_HOST_BIG_ENDIAN = sys.byteorder == 'big'


class ImageConversionError(ValueError):
    """A message that cannot be converted; the text says what is wrong with it.

    ``problem`` is a short machine-readable kind (a /diagnostics counter name): encoding,
    zero_size, step, data_size, shape, dtype (arrays), all_zero, invalid_k (camera_info).
    """

    def __init__(self, message: str, problem: str):
        super().__init__(message)
        self.problem = problem


def image_to_numpy(msg: Image) -> np.ndarray:
    """Decode an Image to (H, W) or (H, W, C), host byte order; a view of msg.data if possible."""
    encoding = msg.encoding
    if encoding not in ENCODINGS:
        raise ImageConversionError(f'unsupported encoding {encoding!r} '
                                   f'(supported: {", ".join(ENCODINGS)})', 'encoding')
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    if height == 0 or width == 0:
        raise ImageConversionError(f'zero-size image ({width}x{height})', 'zero_size')
    dtype, channels = ENCODINGS[encoding]
    itemsize = np.dtype(dtype).itemsize
    row_bytes = width * channels * itemsize
    if step < row_bytes:
        raise ImageConversionError(f'step {step} is smaller than width {width} x '
                                   f'{channels * itemsize} bytes per pixel = {row_bytes}', 'step')
    data = msg.data
    size = len(data)
    if size != step * height:
        what = 'truncated data' if size < step * height else 'data longer than step x height'
        raise ImageConversionError(f'{what}: {size} bytes, expected step {step} x height '
                                   f'{height} = {step * height}', 'data_size')
    raw = np.frombuffer(data, dtype=np.uint8).reshape(height, step)
    if step != row_bytes:
        raw = raw[:, :row_bytes]  # drop the row padding (still a view)
    order = '>' if msg.is_bigendian else '<'
    pixels = raw.view(np.dtype(dtype).newbyteorder(order))
    if itemsize > 1 and bool(msg.is_bigendian) != _HOST_BIG_ENDIAN:
        pixels = pixels.astype(np.dtype(dtype))  # byte swap into host order (copies)
    shape = (height, width) if channels == 1 else (height, width, channels)
    return np.ascontiguousarray(pixels).reshape(shape)


def color_to_rgb(msg: Image) -> np.ndarray:
    """Convert a colour Image (rgb8, bgr8, rgba8, bgra8, mono8) to H x W x 3 uint8 RGB."""
    if msg.encoding not in COLOR_ENCODINGS:
        raise ImageConversionError(f'colour image has encoding {msg.encoding!r}; expected one of '
                                   f'{", ".join(COLOR_ENCODINGS)}', 'encoding')
    pixels = image_to_numpy(msg)
    code = _TO_RGB[msg.encoding]
    return pixels if code is None else cv2.cvtColor(pixels, code)


def depth_to_metres(msg: Image) -> np.ndarray:
    """Convert a depth Image (REP 118) to H x W float32 metres, NaN where invalid.

    16UC1: millimetres, 0 = invalid. 32FC1: metres, non-finite = invalid; values <= 0 are also
    treated as invalid (no sensor measures a zero or negative distance, and some drivers use 0).
    """
    if msg.encoding not in DEPTH_ENCODINGS:
        raise ImageConversionError(f'depth image has encoding {msg.encoding!r}; expected 16UC1 '
                                   '(mm, 0 = invalid) or 32FC1 (m, NaN = invalid)', 'encoding')
    raw = image_to_numpy(msg)
    if raw.dtype == np.uint16:
        depth = raw.astype(np.float32) * np.float32(0.001)
        depth[raw == 0] = np.nan
    else:
        depth = np.array(raw, dtype=np.float32)  # own copy: the caller may keep it
        with np.errstate(invalid='ignore'):
            depth[~(np.isfinite(depth) & (depth > 0))] = np.nan
    return depth


def numpy_to_image(array_: np.ndarray, encoding: str, header=None) -> Image:
    """Encode an array as an Image (host byte order, no padding; step = len(data) / height)."""
    if encoding not in ENCODINGS:
        raise ImageConversionError(f'unsupported encoding {encoding!r} '
                                   f'(supported: {", ".join(ENCODINGS)})', 'encoding')
    dtype, channels = ENCODINGS[encoding]
    pixels = np.asarray(array_)
    expected_ndim = 2 if channels == 1 else 3
    if (pixels.ndim == 3 and channels == 1 and pixels.shape[2] == 1):
        pixels = pixels[:, :, 0]
    if pixels.ndim != expected_ndim or (channels > 1 and pixels.shape[2] != channels):
        raise ImageConversionError(f'array of shape {pixels.shape} does not fit {encoding} '
                                   f'({channels} channel(s))', 'shape')
    if pixels.dtype != np.dtype(dtype):
        raise ImageConversionError(f'array dtype {pixels.dtype} does not fit {encoding} '
                                   f'(needs {np.dtype(dtype)})', 'dtype')
    if pixels.shape[0] == 0 or pixels.shape[1] == 0:
        raise ImageConversionError(f'zero-size array {pixels.shape}', 'zero_size')
    pixels = np.ascontiguousarray(pixels)
    msg = Image()
    if header is not None:
        msg.header = header
    msg.height, msg.width = int(pixels.shape[0]), int(pixels.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = _HOST_BIG_ENDIAN and pixels.itemsize > 1
    data = array.array('B')
    data.frombytes(memoryview(pixels).cast('B'))  # one copy; array('B') skips the per-byte check
    msg.data = data
    msg.step = len(data) // msg.height
    return msg


def camera_info_to_intrinsics(msg: CameraInfo) -> Intrinsics:
    """Read the pinhole model of a CameraInfo (K row-major: fx 0 cx / 0 fy cy / 0 0 1)."""
    k = [float(v) for v in msg.k]
    if not any(k):
        raise ImageConversionError('camera_info K is all zero (uncalibrated camera or an '
                                   'empty message)', 'all_zero')
    try:
        return Intrinsics(fx=k[0], fy=k[4], cx=k[2], cy=k[5])
    except InputError as exc:
        raise ImageConversionError(f'camera_info K unusable: {exc}', 'invalid_k') from None


def intrinsics_to_camera_info(intrinsics: Intrinsics, width: int, height: int,
                              header=None) -> CameraInfo:
    """Build a distortion-free CameraInfo (plumb_bob, D = 0) for a pinhole model and size."""
    msg = CameraInfo()
    if header is not None:
        msg.header = header
    msg.width, msg.height = int(width), int(height)
    fx, fy, cx, cy = intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy
    msg.distortion_model = 'plumb_bob'
    msg.d = [0.0] * 5
    msg.k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
    msg.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.p = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg
