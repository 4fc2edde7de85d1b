# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""compressed / compressedDepth codecs: hand-built payloads, a direct RVL port, round trips."""
import struct
from types import SimpleNamespace

import cv2
from mmdff_ros.compressed import compressed_depth_to_metres, compressed_depth_to_numpy, \
    compressed_to_rgb, CONFIG_HEADER, depth_to_compressed_depth, rgb_to_compressed, rvl_decode, \
    rvl_encode
from mmdff_ros.image_encodings import ImageConversionError
import numpy as np
import pytest


def _msg(fmt, data):
    return SimpleNamespace(format=fmt, data=data)


def _smooth_rgb(h=48, w=64):
    y, x = np.mgrid[0:h, 0:w]
    return np.stack([x * 255 // w, y * 255 // h, np.full_like(x, 200)], -1).astype(np.uint8)


def _png(img):
    return cv2.imencode('.png', img)[1].tobytes()


# ----------------------------------------------------------------------------- colour

def test_colour_formats_as_compressed_image_transport_writes_them():
    rgb = np.zeros((8, 10, 3), np.uint8)
    rgb[..., 0] = 250  # pure red: a swapped channel order would show as blue
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    jpeg_bgr = cv2.imencode('.jpg', bgr)[1].tobytes()
    for fmt in ('rgb8; jpeg compressed bgr8', 'bgr8; jpeg compressed bgr8',
                'bgra8; jpeg compressed bgr8', 'jpeg'):
        out = compressed_to_rgb(_msg(fmt, jpeg_bgr))
        assert out.shape == (8, 10, 3) and out.dtype == np.uint8, fmt
        assert out[..., 0].min() > 230 and out[..., 2].max() < 25, fmt
    assert np.array_equal(compressed_to_rgb(_msg('rgb8; png compressed bgr8', _png(bgr))), rgb)
    assert np.array_equal(compressed_to_rgb(_msg('png', _png(bgr))), rgb)
    gray = np.arange(80, dtype=np.uint8).reshape(8, 10)
    for fmt in ('mono8; png compressed ', 'mono8; png compressed mono8', 'png'):
        out = compressed_to_rgb(_msg(fmt, _png(gray)))
        assert np.array_equal(out, np.repeat(gray[..., None], 3, -1)), fmt


def test_colour_round_trip_jpeg_and_png():
    rgb = _smooth_rgb()
    fmt, data = rgb_to_compressed(rgb, 'jpeg')
    assert fmt == 'rgb8; jpeg compressed bgr8'
    out = compressed_to_rgb(_msg(fmt, data))
    assert np.abs(out.astype(int) - rgb).mean() < 2.0  # JPEG quality 95 on a smooth image
    fmt, data = rgb_to_compressed(rgb, 'png')
    assert fmt == 'rgb8; png compressed bgr8'
    assert np.array_equal(compressed_to_rgb(_msg(fmt, np.frombuffer(data, np.uint8))), rgb)


@pytest.mark.parametrize('fmt, data, problem', [
    ('rgb8; jpeg compressed bgr8', b'\xff\xd8not a jpeg', 'decode'),
    ('rgb8; jpeg compressed bgr8', b'', 'data_size'),
    ('rgb16; png compressed bgr16', b'x', 'encoding'),
    ('16UC1; compressedDepth png', b'x', 'encoding'),
    ('rgb8; theora', b'x', 'format'),
])
def test_bad_colour_data_raises_conversion_errors(fmt, data, problem):
    with pytest.raises(ImageConversionError) as err:
        compressed_to_rgb(_msg(fmt, data))
    assert err.value.problem == problem


def test_sixteen_bit_png_colour_is_refused():
    img = np.zeros((4, 4, 3), np.uint16)
    with pytest.raises(ImageConversionError, match='8-bit'):
        compressed_to_rgb(_msg('png', _png(img)))


# ----------------------------------------------------------------------------- depth

def test_16uc1_compressed_depth_hand_built():
    mm = np.array([[0, 500, 1000], [65535, 1234, 0]], np.uint16)
    data = struct.pack('<iff', 0, 0.0, 0.0) + _png(mm)
    for fmt in ('16UC1; compressedDepth png', '16UC1; compressedDepth', '16UC1'):
        encoding, pixels = compressed_depth_to_numpy(_msg(fmt, data))
        assert encoding == '16UC1' and np.array_equal(pixels, mm), fmt
    metres = compressed_depth_to_metres(_msg('16UC1; compressedDepth png', data))
    assert np.isnan(metres[0, 0]) and np.isnan(metres[1, 2])
    assert metres[0, 1] == pytest.approx(0.5) and metres[1, 1] == pytest.approx(1.234)


def test_32fc1_inverse_depth_hand_built():
    """Decode as compressed_depth_image_transport does: d = A / (q - B), q = 0 invalid."""
    a, b = 10100.0, -1009.0  # A = z0 (z0 + 1), B = 1 - A / depth_max for z0 = 100, max 10 m
    q = np.array([[0, 2000, 11109], [3029, 0, 65535]], np.uint16)
    data = CONFIG_HEADER.pack(0, a, b) + _png(q)
    depth = compressed_depth_to_metres(_msg('32FC1; compressedDepth png', data))
    for (r, c), code in np.ndenumerate(q):
        if code == 0:
            assert np.isnan(depth[r, c])
        else:
            assert depth[r, c] == pytest.approx(a / (int(code) - b), rel=1e-6)
    assert depth[0, 2] == pytest.approx(0.833, abs=1e-3)  # 10100 / 12118


def test_32fc1_round_trip_within_the_quantisation_step():
    rng = np.random.default_rng(3)
    d = rng.uniform(0.3, 9.9, (30, 40)).astype(np.float32)
    d[0, :5] = np.nan
    d[1, :5] = 12.0  # beyond depth_max: invalid
    d[2, :5] = 0.0
    for codec in ('png', 'rvl'):
        fmt, data = depth_to_compressed_depth(d, '32FC1', codec)
        assert fmt == f'32FC1; compressedDepth {codec}'
        out = compressed_depth_to_metres(_msg(fmt, data))
        invalid = ~np.isfinite(d) | (d >= 10.0) | (d <= 0)
        assert np.array_equal(np.isnan(out), invalid), codec
        # One code step at depth d is d^2 / A (A = 10100); truncation loses at most one.
        step = d[~invalid] ** 2 / 10100.0
        assert np.all(np.abs(out[~invalid] - d[~invalid]) <= step * 1.001 + 1e-6), codec


def test_16uc1_round_trip_and_depth_max():
    rng = np.random.default_rng(4)
    mm = rng.integers(0, 12000, (20, 30)).astype(np.uint16)
    mm[rng.random(mm.shape) < 0.3] = 0
    for codec in ('png', 'rvl'):
        fmt, data = depth_to_compressed_depth(mm, '16UC1', codec)
        assert fmt == f'16UC1; compressedDepth {codec}'
        assert CONFIG_HEADER.unpack_from(data)[0] == 0
        _, out = compressed_depth_to_numpy(_msg(fmt, data))
        assert np.array_equal(out, np.where(mm > 10000, 0, mm)), codec  # depth_max 10 m


@pytest.mark.parametrize('fmt, data, problem', [
    ('16UC1; compressedDepth png', b'\0' * 12, 'data_size'),
    ('16UC1; compressedDepth png', b'\0' * 12 + b'garbage', 'decode'),
    ('16UC1; compressedDepth zstd', b'\0' * 20, 'format'),
    ('8UC3; compressedDepth png', b'\0' * 20, 'encoding'),
    ('32FC1; compressedDepth png', CONFIG_HEADER.pack(5, 1.0, 0.0)
     + _png(np.ones((2, 2), np.uint16)), 'config_header'),
    ('16UC1; compressedDepth png', b'\0' * 12 + _png(np.ones((2, 2), np.uint8)), 'shape'),
    ('16UC1; compressedDepth rvl', b'\0' * 12 + struct.pack('<II', 10**5, 10**5) + b'\0' * 8,
     'rvl'),
])
def test_bad_depth_data_raises_conversion_errors(fmt, data, problem):
    with pytest.raises(ImageConversionError) as err:
        compressed_depth_to_metres(_msg(fmt, data))
    assert err.value.problem == problem


# ----------------------------------------------------------------------------- RVL

def _rvl_reference(img: np.ndarray) -> bytes:
    """Direct port of compressed_depth_image_transport's RvlCodec::CompressRVL (slow)."""
    words, state = [], {'word': 0, 'n': 0}

    def vle(value):
        while True:
            nibble = value & 0x7
            value >>= 3
            if value:
                nibble |= 0x8
            state['word'] = ((state['word'] << 4) | nibble) & 0xFFFFFFFF
            state['n'] += 1
            if state['n'] == 8:
                words.append(state['word'])
                state['word'], state['n'] = 0, 0
            if not value:
                break

    pixels = [int(v) for v in img.reshape(-1)]
    i, previous = 0, 0
    while i < len(pixels):
        zeros = 0
        while i < len(pixels) and pixels[i] == 0:
            i, zeros = i + 1, zeros + 1
        vle(zeros)
        nonzeros = 0
        while i + nonzeros < len(pixels) and pixels[i + nonzeros]:
            nonzeros += 1
        vle(nonzeros)
        for _ in range(nonzeros):
            delta = pixels[i] - previous
            vle(((delta << 1) ^ (delta >> 31)) & 0xFFFFFFFF)
            previous = pixels[i]
            i += 1
    if state['n']:
        words.append((state['word'] << 4 * (8 - state['n'])) & 0xFFFFFFFF)
    return struct.pack('<II', img.shape[1], img.shape[0]) + struct.pack(f'<{len(words)}I', *words)


@pytest.mark.parametrize('case', ['random', 'all_zero', 'starts_nonzero', 'ends_zero', 'big'])
def test_rvl_matches_the_reference_codec(case):
    rng = np.random.default_rng(5)
    img = rng.integers(1, 65536, (9, 13)).astype(np.uint16)
    img[rng.random(img.shape) < 0.4] = 0
    if case == 'all_zero':
        img[:] = 0
    elif case == 'starts_nonzero':
        img[0, 0] = 7
    elif case == 'ends_zero':
        img[-1, -3:] = 0
    elif case == 'big':  # a large jump both ways: the widest zig-zag values
        img[0, :4] = [65535, 1, 65535, 0]
    reference = _rvl_reference(img)
    assert rvl_encode(img) == reference
    assert np.array_equal(rvl_decode(reference), img)


def test_rvl_round_trip_of_a_depth_like_image():
    y, x = np.mgrid[0:120, 0:160]
    img = (800 + 3 * x + 2 * y).astype(np.uint16)
    img[40:60, 50:90] = 0  # a hole
    data = rvl_encode(img)
    assert len(data) < img.nbytes / 2  # smooth depth compresses
    assert np.array_equal(rvl_decode(data), img)
    with pytest.raises(ImageConversionError, match='RVL'):
        rvl_decode(data[:len(data) // 2])  # truncated
