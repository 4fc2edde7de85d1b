# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""sensor_msgs/Image <-> numpy against hand-built messages (padding, byte order, bad input)."""
from mmdff_ros.frame import InputError, Intrinsics
from mmdff_ros.ros.image_conversion import camera_info_to_intrinsics, color_to_rgb, \
    depth_to_metres, image_to_numpy, ImageConversionError, intrinsics_to_camera_info, \
    numpy_to_image
import numpy as np
import pytest
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

RNG = np.random.default_rng(0)


def _msg(pixels: np.ndarray, encoding: str, pad: int = 0, big: bool = False) -> Image:
    """Build an Image byte by byte, independent of numpy_to_image: ``pad`` bytes per row."""
    h, w = pixels.shape[:2]
    arr = pixels.astype(pixels.dtype.newbyteorder('>' if big else '<'))
    rows = [arr[r].tobytes() + b'\xee' * pad for r in range(h)]
    msg = Image(height=h, width=w, encoding=encoding, is_bigendian=big)
    msg.step = len(rows[0])
    msg.data = b''.join(rows)
    return msg


@pytest.fixture
def rgb():
    return RNG.integers(0, 256, (5, 7, 3), dtype=np.uint8)


@pytest.mark.parametrize('encoding,make', [
    ('rgb8', lambda c: c),
    ('bgr8', lambda c: c[..., ::-1]),
    ('rgba8', lambda c: np.dstack([c, np.full(c.shape[:2], 9, np.uint8)])),
    ('bgra8', lambda c: np.dstack([c[..., ::-1], np.full(c.shape[:2], 9, np.uint8)])),
])
@pytest.mark.parametrize('pad', [0, 3])
def test_colour_encodings_to_rgb(rgb, encoding, make, pad):
    out = color_to_rgb(_msg(np.ascontiguousarray(make(rgb)), encoding, pad=pad))
    assert out.dtype == np.uint8 and out.shape == (5, 7, 3) and out.flags.c_contiguous
    np.testing.assert_array_equal(out, rgb)


def test_mono8_becomes_grey_rgb():
    grey = RNG.integers(0, 256, (4, 6), dtype=np.uint8)
    out = color_to_rgb(_msg(grey, 'mono8', pad=2))
    assert out.shape == (4, 6, 3)
    for ch in range(3):
        np.testing.assert_array_equal(out[..., ch], grey)


def test_rgb8_without_padding_is_zero_copy(rgb):
    msg = _msg(rgb, 'rgb8')
    out = image_to_numpy(msg)
    assert np.shares_memory(out, np.frombuffer(msg.data, np.uint8))


@pytest.mark.parametrize('big', [False, True])
@pytest.mark.parametrize('pad', [0, 2])
def test_16uc1_millimetres_zero_invalid(big, pad):
    mm = np.array([[0, 1000, 65535], [1, 250, 0]], np.uint16)
    out = depth_to_metres(_msg(mm, '16UC1', pad=pad, big=big))
    assert out.dtype == np.float32 and out.shape == (2, 3)
    expected = np.array([[np.nan, 1.0, 65.535], [0.001, 0.25, np.nan]], np.float32)
    np.testing.assert_allclose(out, expected, rtol=1e-6)
    assert np.isnan(out[0, 0]) and np.isnan(out[1, 2])


@pytest.mark.parametrize('big', [False, True])
def test_32fc1_metres_non_finite_invalid(big):
    m = np.array([[1.5, np.nan, np.inf], [-np.inf, 0.0, 2.25]], np.float32)
    msg = _msg(m, '32FC1', pad=4, big=big)
    out = depth_to_metres(msg)
    assert out.dtype == np.float32 and out.dtype.isnative
    np.testing.assert_array_equal(np.isnan(out), [[False, True, True], [True, True, False]])
    assert out[0, 0] == 1.5 and out[1, 2] == 2.25
    out[0, 0] = 7  # an own copy: the message is untouched
    assert image_to_numpy(msg)[0, 0] == 1.5


def test_round_trip_all_encodings():
    cases = {
        'rgb8': RNG.integers(0, 256, (3, 4, 3), dtype=np.uint8),
        'bgra8': RNG.integers(0, 256, (3, 4, 4), dtype=np.uint8),
        'mono8': RNG.integers(0, 256, (3, 4), dtype=np.uint8),
        '16UC1': RNG.integers(0, 65536, (3, 4), dtype=np.uint16),
        '32FC1': RNG.random((3, 4), dtype=np.float32),
    }
    header = Header(frame_id='cam')
    header.stamp.sec = 12
    for encoding, pixels in cases.items():
        msg = numpy_to_image(pixels, encoding, header=header)
        assert msg.encoding == encoding and msg.header.frame_id == 'cam'
        assert msg.header.stamp.sec == 12
        assert msg.step * msg.height == len(msg.data)
        np.testing.assert_array_equal(image_to_numpy(msg), pixels)


def test_numpy_to_image_rejects_mismatched_arrays():
    with pytest.raises(ImageConversionError, match='dtype'):
        numpy_to_image(np.zeros((2, 2, 3), np.float32), 'rgb8')
    with pytest.raises(ImageConversionError, match='channel'):
        numpy_to_image(np.zeros((2, 2), np.uint8), 'bgr8')
    with pytest.raises(ImageConversionError, match='unsupported'):
        numpy_to_image(np.zeros((2, 2), np.uint8), 'yuv422')


def test_bad_messages_raise_clear_errors(rgb):
    bad = _msg(rgb, 'rgb8')
    bad.encoding = 'yuv422'
    with pytest.raises(ImageConversionError, match='unsupported encoding'):
        image_to_numpy(bad)
    with pytest.raises(ImageConversionError, match='colour image has encoding'):
        color_to_rgb(_msg(np.zeros((2, 2), np.uint16), '16UC1'))
    with pytest.raises(ImageConversionError, match='depth image has encoding'):
        depth_to_metres(_msg(rgb, 'rgb8'))
    with pytest.raises(ImageConversionError, match='zero-size'):
        image_to_numpy(Image(height=0, width=4, step=12, encoding='rgb8'))
    short = _msg(rgb, 'rgb8')
    short.step = 20  # < 7 * 3
    with pytest.raises(ImageConversionError, match='step 20 is smaller') as err:
        image_to_numpy(short)
    assert err.value.problem == 'step'
    truncated = _msg(rgb, 'rgb8')
    truncated.data = bytes(truncated.data)[:-5]
    with pytest.raises(ImageConversionError, match='truncated'):
        image_to_numpy(truncated)
    long_ = _msg(rgb, 'rgb8')
    long_.height = 4  # data holds 5 rows
    with pytest.raises(ImageConversionError, match='longer') as err:
        image_to_numpy(long_)
    assert err.value.problem == 'data_size'  # the /diagnostics counter name


def test_camera_info_round_trip_and_rejects_zero_k():
    intr = Intrinsics(500.0, 510.0, 319.5, 239.5)
    info = intrinsics_to_camera_info(intr, 640, 480)
    assert (info.width, info.height) == (640, 480)
    assert camera_info_to_intrinsics(info) == intr
    with pytest.raises(ImageConversionError, match='all zero'):
        camera_info_to_intrinsics(CameraInfo())
    neg = intrinsics_to_camera_info(intr, 640, 480)
    neg.k[0] = -1.0
    with pytest.raises(ImageConversionError, match='unusable'):
        camera_info_to_intrinsics(neg)


def test_intrinsics_from_k_reads_3x3_or_row_major_and_rejects_the_rest():
    k = [500.0, 0.0, 320.5, 0.0, 510.0, 240.5, 0.0, 0.0, 1.0]
    assert Intrinsics.from_k(k) == Intrinsics(500.0, 510.0, 320.5, 240.5)
    assert Intrinsics.from_k(np.reshape(k, (3, 3))) == Intrinsics.from_k(k)
    for bad in ([1.0, 2.0], 'K', [[1.0, 0.0, 2.0]]):
        with pytest.raises(InputError, match='3x3'):
            Intrinsics.from_k(bad)
    with pytest.raises(InputError, match='focal lengths'):
        Intrinsics.from_k([float('nan')] + k[1:])
