# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
sensor_msgs/CompressedImage <-> numpy, ROS-free (image_transport compressed, compressedDepth).

Works on any object with the CompressedImage fields (``format``, ``data``): rclpy messages in
the node, rosbags messages in ``eval.datasets``. The formats are those of
ros-perception/image_transport_plugins (Jazzy):

- **compressed** (compressed_image_transport): ``format`` is ``"<encoding>; <jpeg|png>
  compressed <target>"``, e.g. ``"rgb8; jpeg compressed bgr8"``; colour images are compressed as
  BGR, mono as mono8. A bare ``"jpeg"`` / ``"png"`` (older publishers, cameras that publish JPEG
  directly) is decoded by its channel count: 3 = BGR, 1 = mono.
- **compressedDepth** (compressed_depth_image_transport): ``format`` is ``"<encoding>;
  compressedDepth <png|rvl>"`` (``"<encoding>; compressedDepth"`` alone, or no ``;``, means png);
  ``data`` is a 12-byte ConfigHeader (int32 format = 0 INV_DEPTH, float32 depthQuantA,
  depthQuantB; little-endian) followed by the image. 16UC1: the millimetre image itself (PNG or
  RVL). 32FC1: quantised inverse depth q = A / d + B as uint16 with 0 = invalid, decoded
  d = A / (q - B); A = z0 (z0 + 1) and B = 1 - A / depth_max, z0 = depth_quantization.

Decoded colour is H x W x 3 uint8 RGB and depth float32 metres with NaN where invalid, as
``image_encodings`` gives for raw images; bad data raises the same ``ImageConversionError``.
"""
from __future__ import annotations

import struct

import cv2
import numpy as np

from .image_encodings import COLOR_ENCODINGS, DEPTH_ENCODINGS, ImageConversionError, \
    millimetres_to_metres

CONFIG_HEADER = struct.Struct('<iff')  # compressionFormat (enum, int32), depthParam[2]
INV_DEPTH = 0  # the only compressionFormat compressed_depth_image_transport writes
# compressed_depth_image_transport's publisher defaults.
DEPTH_MAX = 10.0           # m: farther (or invalid) pixels are stored as 0
DEPTH_QUANTIZATION = 100.0  # z0 of the 32FC1 inverse-depth quantisation
PNG_LEVEL = 9
JPEG_QUALITY = 95          # compressed_image_transport's default
COLOR_CODECS = ('jpeg', 'png')
DEPTH_CODECS = ('png', 'rvl')
MAX_RVL_PIXELS = 2 ** 25   # 33 Mpx, an 8K frame
_EXTENSIONS = {'jpeg': '.jpg', 'png': '.png'}


def _imdecode(data, what: str) -> np.ndarray:
    buf = np.frombuffer(data, dtype=np.uint8)
    if buf.size == 0:
        raise ImageConversionError(f'{what}: no data', 'data_size')
    try:
        img = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
    except cv2.error as exc:
        raise ImageConversionError(f'{what}: cannot decode: {exc}', 'decode') from None
    if img is None or img.size == 0:
        raise ImageConversionError(f'{what}: cannot decode {buf.size} bytes (corrupt or not '
                                   'an image OpenCV reads)', 'decode')
    return img


# ----------------------------------------------------------------------------- colour

def compressed_to_rgb(msg) -> np.ndarray:
    """Decode a compressed colour image (see module docstring) to H x W x 3 uint8 RGB."""
    fmt = str(msg.format)
    encoding, sep, rest = fmt.partition(';')
    encoding, rest = encoding.strip(), rest.strip()
    if sep:
        if encoding not in COLOR_ENCODINGS:
            raise ImageConversionError(f'compressed colour image has encoding {encoding!r} '
                                       f'(format {fmt!r}); expected one of '
                                       f'{", ".join(COLOR_ENCODINGS)}', 'encoding')
        if 'compressedDepth' in rest or not any(f'{c} compressed' in rest for c in COLOR_CODECS):
            raise ImageConversionError(f'format {fmt!r} is not a compressed colour image '
                                       "('<encoding>; jpeg|png compressed <target>')", 'format')
    img = _imdecode(msg.data, f'compressed image ({fmt!r})')
    if img.dtype != np.uint8:
        raise ImageConversionError(f'compressed colour image decodes to {img.dtype}; only '
                                   '8-bit colour is supported', 'encoding')
    channels = 1 if img.ndim == 2 else img.shape[2]
    # What the decoded pixels are: the publisher compressed colour as BGR ("compressed bgr8")
    # unless the format says otherwise; OpenCV decodes into that same order.
    bgr = not sep or 'compressed bgr' in rest
    codes = {1: cv2.COLOR_GRAY2RGB,
             3: cv2.COLOR_BGR2RGB if bgr else None,
             4: cv2.COLOR_BGRA2RGB if bgr else cv2.COLOR_RGBA2RGB}
    if channels not in codes:
        raise ImageConversionError(f'compressed colour image decodes to {channels} channels',
                                   'shape')
    if channels == 1:
        img = img.reshape(img.shape[:2])
    code = codes[channels]
    return np.ascontiguousarray(img) if code is None else cv2.cvtColor(img, code)


def rgb_to_compressed(rgb: np.ndarray, codec: str = 'jpeg', *,
                      jpeg_quality: int = JPEG_QUALITY, png_level: int = PNG_LEVEL
                      ) -> tuple[str, bytes]:
    """
    Encode H x W x 3 uint8 RGB as compressed_image_transport publishes an rgb8 image.

    Returns (format, data): ``"rgb8; jpeg compressed bgr8"`` (or png) and the BGR-order file.
    """
    if codec not in COLOR_CODECS:
        raise ImageConversionError(f'colour codec must be one of {COLOR_CODECS}, got '
                                   f'{codec!r}', 'format')
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3 or 0 in rgb.shape:
        raise ImageConversionError(f'expected an H x W x 3 uint8 RGB array, got {rgb.shape} '
                                   f'{rgb.dtype}', 'shape')
    params = ([cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)] if codec == 'jpeg'
              else [cv2.IMWRITE_PNG_COMPRESSION, int(png_level)])
    ok, buf = cv2.imencode(_EXTENSIONS[codec], cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), params)
    if not ok:
        raise ImageConversionError(f'cv2.imencode ({codec}) failed', 'decode')
    return f'rgb8; {codec} compressed bgr8', buf.tobytes()


# ----------------------------------------------------------------------------- depth

def _depth_format(fmt: str) -> tuple[str, str]:
    """Split a compressedDepth format string into (encoding, 'png' | 'rvl')."""
    encoding, sep, rest = fmt.partition(';')
    encoding = encoding.strip()
    if not sep:
        codec = 'png'  # older compressed_depth_image_transport: png only
    elif 'compressedDepth png' in rest:
        codec = 'png'
    elif 'compressedDepth rvl' in rest:
        codec = 'rvl'
    elif 'compressedDepth' in rest and 'compressedDepth ' not in rest:
        codec = 'png'
    else:
        raise ImageConversionError(f'format {fmt!r} is not compressedDepth '
                                   "('<encoding>; compressedDepth png|rvl')", 'format')
    if encoding not in DEPTH_ENCODINGS:
        raise ImageConversionError(f'compressedDepth image has encoding {encoding!r} '
                                   f'(format {fmt!r}); expected 16UC1 or 32FC1', 'encoding')
    return encoding, codec


def compressed_depth_to_numpy(msg) -> tuple[str, np.ndarray]:
    """
    Decode a compressedDepth image to (encoding, pixels) as the raw Image held them.

    Pixels are uint16 mm (16UC1, 0 invalid) or float32 m (32FC1, NaN invalid).
    """
    encoding, codec = _depth_format(str(msg.format))
    data = bytes(msg.data)  # bytes, array('B') (rclpy) or a uint8 ndarray (rosbags)
    if len(data) <= CONFIG_HEADER.size:
        raise ImageConversionError(f'compressedDepth data has {len(data)} bytes: not more '
                                   f'than its {CONFIG_HEADER.size}-byte ConfigHeader',
                                   'data_size')
    kind, quant_a, quant_b = CONFIG_HEADER.unpack_from(data)
    payload = memoryview(data)[CONFIG_HEADER.size:]
    if codec == 'png':
        q = _imdecode(payload, f'compressedDepth PNG ({msg.format!r})')
        if q.dtype != np.uint16 or q.ndim != 2:
            raise ImageConversionError(f'compressedDepth PNG decodes to {q.dtype} with shape '
                                       f'{q.shape}; expected single-channel 16-bit', 'shape')
    else:
        q = rvl_decode(payload)
    if encoding == '16UC1':
        return encoding, q
    if kind != INV_DEPTH or not (np.isfinite(quant_a) and np.isfinite(quant_b)) \
            or quant_a <= 0:
        raise ImageConversionError(f'compressedDepth 32FC1 ConfigHeader is unusable (format '
                                   f'{kind}, A {quant_a}, B {quant_b})', 'config_header')
    depth = np.full(q.shape, np.nan, dtype=np.float32)
    valid = q != 0
    depth[valid] = np.float32(quant_a) / (q[valid].astype(np.float32) - np.float32(quant_b))
    return encoding, depth


def compressed_depth_to_metres(msg) -> np.ndarray:
    """Decode a compressedDepth image to H x W float32 metres, NaN where invalid (REP 118)."""
    encoding, pixels = compressed_depth_to_numpy(msg)
    if encoding == '16UC1':
        return millimetres_to_metres(pixels)
    with np.errstate(invalid='ignore'):
        pixels[~(np.isfinite(pixels) & (pixels > 0))] = np.nan
    return pixels


def depth_to_compressed_depth(pixels: np.ndarray, encoding: str = '16UC1',
                              codec: str = 'png', *, depth_max: float = DEPTH_MAX,
                              depth_quantization: float = DEPTH_QUANTIZATION,
                              png_level: int = PNG_LEVEL) -> tuple[str, bytes]:
    """
    Encode depth as compressed_depth_image_transport publishes it; returns (format, data).

    ``pixels``: uint16 mm for 16UC1 (values above depth_max become 0, as the publisher does),
    float32 m for 32FC1 (NaN, <= 0 and >= depth_max become 0 = invalid; depths too near for a
    uint16 code, d < A / (65535 - B), also become invalid rather than wrapping around).
    """
    if codec not in DEPTH_CODECS:
        raise ImageConversionError(f'depth codec must be one of {DEPTH_CODECS}, got '
                                   f'{codec!r}', 'format')
    pixels = np.asarray(pixels)
    want = {'16UC1': np.uint16, '32FC1': np.float32}.get(encoding)
    if want is None:
        raise ImageConversionError(f'compressedDepth needs 16UC1 or 32FC1, got {encoding!r}',
                                   'encoding')
    if pixels.dtype != want or pixels.ndim != 2 or 0 in pixels.shape:
        raise ImageConversionError(f'{encoding} needs an H x W {np.dtype(want)} array, got '
                                   f'{pixels.shape} {pixels.dtype}', 'shape')
    quant_a = quant_b = 0.0
    if encoding == '16UC1':
        q = pixels.copy()
        q[q > np.uint16(depth_max * 1000.0)] = 0
    else:
        quant_a = np.float32(depth_quantization * (depth_quantization + 1.0))
        quant_b = np.float32(1.0 - quant_a / np.float32(depth_max))
        with np.errstate(invalid='ignore', divide='ignore'):
            code = quant_a / pixels + quant_b  # float32, as the publisher computes it
            valid = np.isfinite(pixels) & (pixels > 0) & (pixels < depth_max) & (code < 65536)
        q = np.zeros(pixels.shape, dtype=np.uint16)
        q[valid] = code[valid].astype(np.uint16)  # truncation, like the C++ float -> ushort
    if codec == 'png':
        ok, buf = cv2.imencode('.png', q, [cv2.IMWRITE_PNG_COMPRESSION, int(png_level)])
        if not ok:
            raise ImageConversionError('cv2.imencode (png) failed', 'decode')
        payload = buf.tobytes()
    else:
        payload = rvl_encode(q)
    header = CONFIG_HEADER.pack(INV_DEPTH, float(quant_a), float(quant_b))
    return f'{encoding}; compressedDepth {codec}', header + payload


# ----------------------------------------------------------------------------- RVL

# RVL (Wilson 2017, "Fast lossless depth image compression"), as compressed_depth_image_transport
# stores it: uint32 width, uint32 height, then 32-bit little-endian words of 4-bit nibbles, most
# significant nibble first. The value stream alternates (run of zeros, run of non-zeros, one
# zig-zag delta per non-zero pixel against the previous non-zero pixel); each value is
# variable-length coded in 3-bit groups, low group first, bit 3 set when more groups follow.

def _vle_nibbles(values: np.ndarray) -> np.ndarray:
    values = values.astype(np.int64)
    groups = np.ones(values.shape, dtype=np.int64)  # 3-bit groups per value (>= 1)
    rest = values >> 3
    while rest.any():
        groups += rest > 0
        rest >>= 3
    starts = np.cumsum(groups) - groups
    k = np.arange(int(groups.sum())) - np.repeat(starts, groups)  # group index in its value
    owner = np.repeat(values, groups)
    nibbles = (owner >> (3 * k)) & 0x7
    more = k < np.repeat(groups, groups) - 1
    return (nibbles | (more << 3)).astype(np.uint32)


def rvl_encode(depth: np.ndarray) -> bytes:
    """RVL-compress an H x W uint16 image (width, height, then the coded words)."""
    depth = np.ascontiguousarray(depth, dtype=np.uint16)
    flat = depth.reshape(-1).astype(np.int64)
    nonzero = flat != 0
    # Runs: boundaries where the zero/non-zero state changes; the stream starts with a zero run.
    change = np.flatnonzero(np.diff(nonzero.astype(np.int8))) + 1
    bounds = np.concatenate(([0], change, [flat.size]))
    lengths = np.diff(bounds)
    if nonzero[0]:
        lengths = np.concatenate(([0], lengths))
    if lengths.size % 2:
        lengths = np.concatenate((lengths, [0]))  # the last zero run has no non-zero run
    values = flat[nonzero]
    delta = np.diff(np.concatenate(([0], values)))
    zigzag = (delta << 1) ^ (delta >> 63)  # (delta << 1) ^ (delta >> 31) on int32 in C++
    # Interleave: zeros_i, nonzeros_i, then the nonzeros_i deltas of that run.
    stream = []
    pos = 0
    for zeros, count in zip(lengths[0::2], lengths[1::2]):
        stream.append(np.array([zeros, count], dtype=np.int64))
        stream.append(zigzag[pos:pos + count])
        pos += count
    nibbles = _vle_nibbles(np.concatenate(stream))
    pad = (-nibbles.size) % 8
    words = np.concatenate((nibbles, np.zeros(pad, np.uint32))).reshape(-1, 8)
    shifts = np.arange(28, -1, -4, dtype=np.uint32)
    packed = np.bitwise_or.reduce(words << shifts, axis=1).astype('<u4')
    return struct.pack('<II', depth.shape[1], depth.shape[0]) + packed.tobytes()


def rvl_decode(data) -> np.ndarray:
    """Decode RVL data (width, height, words) into an H x W uint16 image."""
    data = bytes(data)
    if len(data) < 8:
        raise ImageConversionError(f'RVL data has {len(data)} bytes: no width/height',
                                   'data_size')
    width, height = struct.unpack_from('<II', data)
    n = width * height
    words = np.frombuffer(data, dtype='<u4', count=(len(data) - 8) // 4, offset=8)
    # A zero run of any length is one value, so the size is not bounded by the data's length
    # (an all-zero frame is 12 bytes); the bound only keeps garbage from allocating gigabytes.
    if n == 0 or n > MAX_RVL_PIXELS:
        raise ImageConversionError(f'malformed RVL image: it reports {width}x{height} pixels '
                                   f'in {len(data)} bytes', 'rvl')
    shifts = np.arange(28, -1, -4, dtype=np.uint32)
    nibbles = ((words[:, None] >> shifts) & 0xF).reshape(-1).astype(np.int64)
    ends = np.flatnonzero((nibbles & 0x8) == 0)  # each value ends at a nibble without bit 3
    if ends.size == 0:
        raise ImageConversionError('malformed RVL image: no complete value', 'rvl')
    nibbles = nibbles[:ends[-1] + 1]  # trailing nibbles pad the last word
    starts = np.concatenate(([0], ends[:-1] + 1))
    k = np.arange(nibbles.size) - np.repeat(starts, ends - starts + 1)  # group in its value
    values = np.add.reduceat((nibbles & 0x7) << (3 * k), starts)
    out = np.zeros(n, dtype=np.int64)
    mask = np.zeros(n, dtype=bool)
    deltas = []
    i = pos = 0
    while pos < n:
        if i + 1 >= values.size:
            raise ImageConversionError(f'malformed RVL image: data ends at pixel {pos} of {n}',
                                       'rvl')
        zeros, count = int(values[i]), int(values[i + 1])
        pos += zeros
        if pos + count > n or i + 2 + count > values.size:  # pos > n is caught here too
            raise ImageConversionError(f'malformed RVL image: a run goes past pixel {n} or past '
                                       'the end of the data', 'rvl')
        mask[pos:pos + count] = True
        deltas.append(values[i + 2:i + 2 + count])
        pos += count
        i += 2 + count
    positive = np.concatenate(deltas) if deltas else np.zeros(0, np.int64)
    delta = (positive >> 1) ^ -(positive & 1)
    out[mask] = np.cumsum(delta) & 0xFFFF  # unsigned short arithmetic wraps
    return out.astype(np.uint16).reshape(height, width)
