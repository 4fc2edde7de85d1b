# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Motion image.

encode_flow against the compute_flow.m formula; flow of known shifts (DIS and Farneback),
clipping, no previous crop, bad input.
"""
import cv2
from mmdff_ros.features.motion import encode_flow, MotionImage
from mmdff_ros.frame import InputError
from mmdff_ros.params import load_params
import numpy as np
import pytest

PARAMS = load_params()
N = 176
MARGIN = 24  # interior: away from the border, where the shifted-in content has no match


def texture(seed=0, size=260):
    rng = np.random.default_rng(seed)
    return cv2.GaussianBlur(rng.integers(0, 256, (size, size, 3), dtype=np.uint8), (0, 0), 2)


def shifted_pair(dx, dy, seed=0):
    """Crops of one region in two frames between which the scene moved by (+dx, +dy) px."""
    tex = texture(seed)
    x0 = y0 = 40
    prev = tex[y0:y0 + N, x0:x0 + N]
    cur = tex[y0 - dy:y0 - dy + N, x0 - dx:x0 - dx + N]  # cur(x) = prev(x - d)
    return prev, cur


def interior(image):
    return image[MARGIN:-MARGIN, MARGIN:-MARGIN].reshape(-1, image.shape[2]).astype(float)


def test_encode_flow_matches_the_formula():
    rng = np.random.default_rng(3)
    flow = rng.uniform(-12, 12, (30, 40, 2)).astype(np.float32)
    flow[0, 0] = (0, 0)
    flow[0, 1] = (8, -8)    # exactly the saturation points: 255 and 0
    flow[0, 2] = (7.96, -7.99)
    out = encode_flow(flow)
    assert out.dtype == np.uint8 and out.shape == (30, 40, 3)
    u, v = flow[..., 0].astype(float), flow[..., 1].astype(float)
    expect = np.stack([16 * u + 128, 16 * v + 128, 16 * np.hypot(u, v) + 128], axis=-1)
    expect = np.clip(np.rint(expect), 0, 255)
    tie = np.abs(np.abs(expect - (np.stack([16 * u, 16 * v, 16 * np.hypot(u, v)], -1) + 128))
                 - 0.5) < 1e-3
    np.testing.assert_array_equal(out[~tie], expect[~tie])
    np.testing.assert_array_equal(out[0, 0], [128, 128, 128])
    np.testing.assert_array_equal(out[0, 1], [255, 0, 255])
    np.testing.assert_array_equal(out[0, 2], [255, 0, 255])
    assert (out[..., 2] >= 128).all()
    big = encode_flow(np.full((2, 2, 2), -30.0))  # clipping on both sides
    np.testing.assert_array_equal(big[0, 0], [0, 0, 255])
    nan = encode_flow(np.full((2, 2, 2), np.nan, np.float32))
    assert (nan == 128).all()
    with pytest.raises(InputError):
        encode_flow(np.zeros((4, 4, 3), np.float32))
    with pytest.raises(InputError):
        encode_flow(np.zeros((4, 4, 2), np.int32))


@pytest.mark.parametrize('method', ['dis', 'farneback'])
@pytest.mark.parametrize('dx, dy', [(3, -2), (-1, 4), (0, 0)])
def test_known_shift(method, dx, dy):
    motion = MotionImage(PARAMS.with_overrides({'features.flow_method': method}))
    prev, cur = shifted_pair(dx, dy)
    out = motion.compute(prev, cur)
    assert out.shape == (N, N, 3) and out.dtype == np.uint8
    mean = interior(out).mean(axis=0)
    assert abs(mean[0] - (16 * dx + 128)) < 4  # 4 levels = 0.25 px
    assert abs(mean[1] - (16 * dy + 128)) < 4
    assert abs(mean[2] - (16 * np.hypot(dx, dy) + 128)) < 5
    flow = motion.flow(prev, cur)
    np.testing.assert_array_equal(encode_flow(flow), out)


def test_dis_presets_and_subpixel_shift():
    tex = texture(1).astype(np.float32)
    m = np.float32([[1, 0, 1.5], [0, 1, -0.5]])  # scene moves by (1.5, -0.5) px
    moved = cv2.warpAffine(tex, m, tex.shape[1::-1], flags=cv2.INTER_CUBIC)
    prev = np.clip(tex[40:40 + N, 40:40 + N], 0, 255).astype(np.uint8)
    cur = np.clip(moved[40:40 + N, 40:40 + N], 0, 255).astype(np.uint8)
    for preset in ('ultrafast', 'fast', 'medium'):
        motion = MotionImage(PARAMS.with_overrides({'features.dis_preset': preset}))
        mean = interior(motion.compute(prev, cur)).mean(axis=0)
        assert abs(mean[0] - (16 * 1.5 + 128)) < 4 and abs(mean[1] - (16 * -0.5 + 128)) < 4


def test_fast_motion_saturates():
    motion = MotionImage(PARAMS)
    prev, cur = shifted_pair(10, 0)  # 10 px > max_flow 8: x channel and magnitude clip at 255
    x, y, mag = interior(motion.compute(prev, cur)).T
    assert np.mean(x == 255) > 0.9 and np.mean(mag == 255) > 0.9
    assert abs(np.median(y) - 128) <= 2


def test_no_previous_crop_gives_zero_flow():
    motion = MotionImage(PARAMS)
    _, cur = shifted_pair(2, 2)
    out = motion.compute(None, cur)
    assert out.shape == (N, N, 3) and (out == 128).all()


def test_reuses_one_dis_instance():
    motion = MotionImage(PARAMS)
    dis = motion._dis
    prev, cur = shifted_pair(2, 1)
    first = motion.compute(prev, cur)
    second = motion.compute(prev, cur)
    assert motion._dis is dis
    np.testing.assert_array_equal(first, second)  # no state carried between calls


def test_bad_input():
    motion = MotionImage(PARAMS)
    prev, cur = shifted_pair(1, 1)
    with pytest.raises(InputError):
        motion.compute(prev[:-1], cur)  # different sizes
    with pytest.raises(InputError):
        motion.compute(prev, cur.astype(np.float32))
    with pytest.raises(InputError):
        motion.compute(prev[..., 0], cur[..., 0])
    with pytest.raises(InputError):
        motion.compute(prev[:8, :8], cur[:8, :8])  # too small for DIS
    with pytest.raises(InputError):
        MotionImage(PARAMS.with_overrides({'features.flow_method': 'brox'}))
    with pytest.raises(InputError):
        MotionImage(PARAMS.with_overrides({'features.dis_preset': 'slow'}))
    # Farneback has no size limit.
    farneback = MotionImage(PARAMS.with_overrides({'features.flow_method': 'farneback'}))
    assert farneback.compute(prev[:8, :8], cur[:8, :8]).shape == (8, 8, 3)
