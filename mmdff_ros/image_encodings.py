# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
sensor_msgs/Image pixels -> numpy, ROS-free (used by the node and by the bag loader).

Works on any object with the Image fields (encoding, height, width, step, is_bigendian, data):
rclpy messages in the node, rosbags messages in ``eval.datasets``. Follows the numpy path of
cv_bridge (ros-perception/vision_opencv ``core.py``): the dtype comes from the encoding, the byte
order from ``is_bigendian``; rows are read through ``step`` so padded rows work; the result is a
zero-copy view of ``data`` when no padding, byte swap or channel change is needed. Depth follows
REP 118: 16UC1 millimetres with 0 = invalid, 32FC1 metres with non-finite = invalid; both become
float32 metres with NaN where invalid (the `Frame` convention).
"""
from __future__ import annotations

import sys

import cv2
import numpy as np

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

HOST_BIG_ENDIAN = sys.byteorder == 'big'


class ImageConversionError(ValueError):
    """
    A message that cannot be converted; the text says what is wrong with it.

    ``problem`` is a short machine-readable kind (a /diagnostics counter name): encoding,
    zero_size, step, data_size, shape, dtype (arrays), all_zero, invalid_k (camera_info);
    format, decode, config_header, rvl (CompressedImage, ``mmdff_ros.compressed``).
    """

    def __init__(self, message: str, problem: str):
        super().__init__(message)
        self.problem = problem


def check_layout(msg, encodings=ENCODINGS) -> int:
    """
    Check an Image's header against its data, without touching a pixel; returns row bytes.

    Raises ImageConversionError for an encoding outside ``encodings``, a zero size, a step
    shorter than a row, or data that is not step x height bytes. The node checks each message
    so on arrival, before it can take a queue place (``mmdff_ros.sync``) from a good one.
    """
    if msg.encoding not in encodings:
        raise ImageConversionError(f'unsupported encoding {msg.encoding!r} '
                                   f'(supported: {", ".join(encodings)})', 'encoding')
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    if height == 0 or width == 0:
        raise ImageConversionError(f'zero-size image ({width}x{height})', 'zero_size')
    dtype, channels = ENCODINGS[msg.encoding]
    itemsize = np.dtype(dtype).itemsize
    row_bytes = width * channels * itemsize
    if step < row_bytes:
        raise ImageConversionError(f'step {step} is smaller than width {width} x '
                                   f'{channels * itemsize} bytes per pixel = {row_bytes}', 'step')
    size = len(msg.data)
    if size != step * height:
        what = 'truncated data' if size < step * height else 'data longer than step x height'
        raise ImageConversionError(f'{what}: {size} bytes, expected step {step} x height '
                                   f'{height} = {step * height}', 'data_size')
    return row_bytes


def image_to_numpy(msg) -> np.ndarray:
    """
    Decode an Image to (H, W) or (H, W, C) in host byte order; a view of msg.data if possible.

    ``msg``: an rclpy or rosbags message, or any object with the Image fields.
    """
    return _pixels(msg, check_layout(msg))


def _pixels(msg, row_bytes: int) -> np.ndarray:
    """Read an Image whose layout ``check_layout`` passed (``row_bytes``: its return)."""
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    dtype, channels = ENCODINGS[msg.encoding]
    itemsize = np.dtype(dtype).itemsize
    raw = np.frombuffer(msg.data, dtype=np.uint8).reshape(height, step)
    if step != row_bytes:
        raw = raw[:, :row_bytes]  # drop the row padding (still a view)
    order = '>' if msg.is_bigendian else '<'
    pixels = raw.view(np.dtype(dtype).newbyteorder(order))
    if itemsize > 1 and bool(msg.is_bigendian) != HOST_BIG_ENDIAN:
        pixels = pixels.astype(np.dtype(dtype))  # byte swap into host order (copies)
    shape = (height, width) if channels == 1 else (height, width, channels)
    return np.ascontiguousarray(pixels).reshape(shape)


def check_color(msg) -> int:
    """Check a colour Image's encoding and layout (no pixel work); returns its row bytes."""
    if msg.encoding not in COLOR_ENCODINGS:
        raise ImageConversionError(f'colour image has encoding {msg.encoding!r}; expected one of '
                                   f'{", ".join(COLOR_ENCODINGS)}', 'encoding')
    return check_layout(msg)


def check_depth(msg) -> int:
    """Check a depth Image's encoding and layout (no pixel work); returns its row bytes."""
    if msg.encoding not in DEPTH_ENCODINGS:
        raise ImageConversionError(f'depth image has encoding {msg.encoding!r}; expected 16UC1 '
                                   '(mm, 0 = invalid) or 32FC1 (m, NaN = invalid)', 'encoding')
    return check_layout(msg)


def color_to_rgb(msg) -> np.ndarray:
    """Convert a colour Image (rgb8, bgr8, rgba8, bgra8, mono8) to H x W x 3 uint8 RGB."""
    pixels = _pixels(msg, check_color(msg))
    code = _TO_RGB[msg.encoding]
    return pixels if code is None else cv2.cvtColor(pixels, code)


def depth_to_metres(msg) -> np.ndarray:
    """
    Convert a depth Image (REP 118) to H x W float32 metres, NaN where invalid.

    16UC1: millimetres, 0 = invalid. 32FC1: metres, non-finite = invalid; values <= 0 are also
    treated as invalid (no sensor measures a zero or negative distance, and some drivers use 0).
    """
    raw = _pixels(msg, check_depth(msg))
    if raw.dtype == np.uint16:
        depth = millimetres_to_metres(raw)
    else:
        depth = np.array(raw, dtype=np.float32)  # own copy: the caller may keep it
        with np.errstate(invalid='ignore'):
            depth[~(np.isfinite(depth) & (depth > 0))] = np.nan
    return depth


def millimetres_to_metres(mm: np.ndarray) -> np.ndarray:
    """uint16 millimetres (0 = invalid) as float32 metres with NaN (REP 118 16UC1)."""
    depth = mm.astype(np.float32) * np.float32(0.001)
    depth[mm == 0] = np.nan
    return depth
