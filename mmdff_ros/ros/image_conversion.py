# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
sensor_msgs/Image and CameraInfo <-> numpy, without cv_bridge (no Jazzy wheel exists).

Decoding is ROS-free and lives in ``mmdff_ros.image_encodings`` (re-exported here); this module
adds what needs the message classes: encoding an array as an Image, and CameraInfo <-> Intrinsics.
"""
from __future__ import annotations

import array

from mmdff_ros.frame import InputError, Intrinsics
from mmdff_ros.image_encodings import COLOR_ENCODINGS, color_to_rgb, DEPTH_ENCODINGS, \
    depth_to_metres, ENCODINGS, HOST_BIG_ENDIAN, image_to_numpy, ImageConversionError
import numpy as np
from sensor_msgs.msg import CameraInfo, Image

__all__ = ['camera_info_to_intrinsics', 'color_to_rgb', 'COLOR_ENCODINGS', 'depth_to_metres',
           'DEPTH_ENCODINGS', 'ENCODINGS', 'image_to_numpy', 'ImageConversionError',
           'intrinsics_to_camera_info', 'numpy_to_image']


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
    msg.is_bigendian = HOST_BIG_ENDIAN and pixels.itemsize > 1
    data = array.array('B')
    data.frombytes(memoryview(pixels).cast('B'))  # one copy; array('B') skips the per-byte check
    msg.data = data
    msg.step = len(data) // msg.height
    return msg


def camera_info_to_intrinsics(msg: CameraInfo) -> Intrinsics:
    """Read the pinhole model of a CameraInfo (K row-major: fx 0 cx / 0 fy cy / 0 0 1)."""
    if not any(msg.k):
        raise ImageConversionError('camera_info K is all zero (uncalibrated camera or an '
                                   'empty message)', 'all_zero')
    try:
        return Intrinsics.from_k(msg.k)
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
