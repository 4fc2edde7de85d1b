# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
MMDFFFeatures: the four streams, their batching, the correlated-stream design and fusion.

HHA and motion images come from small stand-ins recorded here (the real encoders are tested in
their own modules), so these tests check the CNN side: each output equals the streams computed
one region and one modality at a time with an independently loaded backbone, fused by eq. (1)-(2).
"""
import functools

import cv2
from mmdff_ros.features.fusion import fuse
from mmdff_ros.features.sampling import sample_patch
from mmdff_ros.features.streams import check_modalities, create_feature_model, \
    FeatureConfigError, MMDFFFeatures
from mmdff_ros.features.weights import fetch, load_backbone
from mmdff_ros.frame import Frame, InputError, Intrinsics
from mmdff_ros.params import load_params
import numpy as np
import pytest
import torch
from visp import visp_path

SOLVAY = 'Solvay/Solvay_conference_1927_Version2_640x440.png'  # visp-images-data (test/visp.py)
ALL = ['rgb', 'depth', 'correlated', 'motion']


@pytest.fixture(scope='module', autouse=True)
def weights():
    cache = load_params().features.weights_cache
    for name in ('mobilenet_v2', 'vgg16'):
        fetch(name, cache, log=lambda *_: None)


class FakeHHA:
    """Depth crop -> 3 distinct uint8 channels; records its calls."""

    def __init__(self):
        self.calls, self.resets = [], 0

    def encode(self, frame, depth_crop, crop_intrinsics):
        self.calls.append((depth_crop.copy(), crop_intrinsics))
        d = np.nan_to_num(depth_crop, nan=0.0)
        return np.dstack([d * 60, 255 - d * 40, (d * 97) % 256]).clip(0, 255).astype(np.uint8)

    def reset(self):
        self.resets += 1


class FakeMotion:
    """|current - previous| as a stand-in motion image (128 without a previous crop)."""

    def __init__(self):
        self.calls = []

    def compute(self, prev, cur):
        self.calls.append((None if prev is None else prev.copy(), cur.copy()))
        if prev is None:
            return np.full_like(cur, 128)
        return (128 + (cur.astype(np.int16) - prev) // 2).clip(0, 255).astype(np.uint8)


class Forbidden:

    def encode(self, *a):
        raise AssertionError('disabled modality was computed')

    compute = encode

    def reset(self):
        pass


def frames():
    rgb = np.ascontiguousarray(cv2.imread(str(visp_path(SOLVAY)))[:, :, ::-1])
    h, w = rgb.shape[:2]
    ys, xs = np.mgrid[0:h, 0:w]
    depth = (1.5 + 0.002 * xs + 0.001 * ys).astype(np.float32)
    depth[100:140, 300:360] = np.nan
    K = Intrinsics.default_for(w, h)
    prev = Frame(np.roll(rgb, (3, -2), axis=(0, 1)).copy(), depth, K, 0.0)
    return prev, Frame(rgb, depth.copy(), K, 1 / 30)


def model(modalities=ALL, backbone='mobilenet_v2', hha=None, motion=None, engine=None):
    p = load_params({'features.modalities': list(modalities), 'features.backbone': backbone,
                     'device': 'cpu', **({'features.engine': engine} if engine else {})})
    return MMDFFFeatures(p, hha or FakeHHA(), motion or FakeMotion())


@functools.lru_cache
def reference_backbone(name):
    net, pre, _ = load_backbone(name, cache=load_params().features.weights_cache)
    return net.to(memory_format=torch.channels_last), pre


def reference(m, frame, prev, region, n, modalities):
    """Streams of one region computed one modality at a time, unbatched, unfolded BatchNorm."""
    net, pre = reference_backbone(m.backbone)

    def inp(img):
        x = pre.apply(torch.from_numpy(np.ascontiguousarray(img)).permute(2, 0, 1)[None])
        return x.contiguous(memory_format=torch.channels_last)   # NCHW depthwise convs are slow

    rgb = sample_patch(frame.color, region, n)
    hha = FakeHHA().encode(frame, sample_patch(frame.depth, region, n, 'nearest'), None)
    prev_rgb = None if prev is None else sample_patch(prev.color, region, n)
    motion = FakeMotion().compute(prev_rgb, rgb)
    with torch.inference_mode():
        trunks = {'rgb': net.trunk(inp(rgb)), 'depth': net.trunk(inp(hha)),
                  'motion': net.trunk(inp(motion))}
        trunks['correlated'] = (trunks['rgb'] + trunks['depth']) / 2
        per_mod = [net.rest(trunks[mod]) for mod in modalities]
    return [fuse([taps[level] for taps in per_mod]) for level in range(2)]


# ------------------------------------------------------------------ configuration

@pytest.mark.parametrize('mods', [['rgb'], ['rgb', 'depth'], ['rgb', 'depth', 'correlated'], ALL,
                                  ['motion', 'rgb']])
def test_valid_modalities(mods):
    assert set(check_modalities(mods)) == set(mods)


@pytest.mark.parametrize('mods', [['rgb', 'correlated'], ['depth', 'correlated'], [],
                                  ['rgb', 'rgb'], ['rgb', 'flow']])
def test_invalid_modalities_rejected(mods):
    with pytest.raises(FeatureConfigError):
        check_modalities(mods)
    with pytest.raises(FeatureConfigError):
        model(mods)


def test_bad_device_rejected():
    p = load_params({'device': 'tpu'})
    with pytest.raises(FeatureConfigError, match='device'):
        MMDFFFeatures(p, FakeHHA(), FakeMotion())


# ------------------------------------------------------------------ outputs

@pytest.mark.parametrize('mods, engine', [(['rgb'], None), (['rgb', 'depth'], None),
                                          (['rgb', 'depth', 'correlated'], None),
                                          (ALL, 'torch'), (ALL, 'onnxruntime')])
def test_matches_stream_by_stream_reference(mods, engine):
    """The configured engine (default) and both engines explicitly, against torch unbatched."""
    prev, frame = frames()
    m = model(mods, engine=engine)
    regions = [(320.0, 220.0, 210.0), (150.5, 300.25, 120.0)]
    n = 64
    out = m.extract(frame, prev, regions, n)
    assert all(hasattr(m, a) for a in ('strides', 'channels', 'device', 'map_sizes', 'extract',
                                       'reset'))   # FeatureModel (not runtime_checkable)
    assert m.strides == (8, 16) and m.channels == (32, 96)
    assert [tuple(b.shape) for b in out.blocks] == [(2, c, *hw) for c, hw in
                                                    zip(m.channels, m.map_sizes(n))]
    assert all(b.dtype == torch.float32 and b.is_contiguous() for b in out.blocks)
    assert not any(b.is_inference() for b in out.blocks)   # C-COT may update them in place
    for s, region in enumerate(regions):
        want = reference(m, frame, prev, region, n, check_modalities(mods))
        for got, ref in zip(out.blocks, want):
            torch.testing.assert_close(got[s], ref[0], rtol=1e-3, atol=1e-3)
    assert set(out.timings) == {'flow', 'hha', 'streams', 'fusion'}
    assert all(v >= 0 for v in out.timings.values())


def test_vgg16_shapes_and_finest_first():
    prev, frame = frames()
    m = model(['rgb', 'depth', 'correlated'], backbone='vgg16')
    assert m.strides == (4, 16) and m.channels == (256, 512)
    out = m.extract(frame, None, [(320.0, 220.0, 100.0)], 64)
    assert [tuple(b.shape[2:]) for b in out.blocks] == m.map_sizes(64) == [(16, 16), (4, 4)]
    assert all(torch.isfinite(b).all() for b in out.blocks)


def test_disabled_modalities_cost_nothing():
    prev, frame = frames()
    m = model(['rgb'], hha=Forbidden(), motion=Forbidden())
    out = m.extract(frame, prev, [(320.0, 220.0, 200.0)], 64)
    assert out.timings['hha'] == 0 and out.timings['flow'] == 0
    m = create_feature_model(load_params({'features.modalities': ['rgb'], 'device': 'cpu'}))
    assert m.hha is None and m.motion is None
    m = model(['depth'], motion=Forbidden())           # depth alone: no colour crop, no flow
    out = m.extract(frame, prev, [(320.0, 220.0, 200.0)], 64)
    assert set(m.last_inputs) == {'depth'} and out.timings['flow'] == 0


def test_stream_inputs_come_from_the_same_region():
    prev, frame = frames()
    hha, motion = FakeHHA(), FakeMotion()
    m = model(ALL, hha=hha, motion=motion)
    region, n = (200.0, 150.0, 100.0), 50
    m.extract(frame, prev, [region], n)
    depth_crop, K = hha.calls[-1]
    np.testing.assert_array_equal(depth_crop, sample_patch(frame.depth, region, n, 'nearest'))
    prev_crop, cur_crop = motion.calls[-1]
    np.testing.assert_array_equal(prev_crop, sample_patch(prev.color, region, n))
    np.testing.assert_array_equal(cur_crop, sample_patch(frame.color, region, n))
    # Crop intrinsics: a point that projects to image pixel (x, y) lands on crop pixel
    # u = (x - cx) * n / side + (n - 1) / 2 (base.py's convention, inverted).
    X, Y, Z = 0.3, -0.2, 2.0
    x = frame.intrinsics.fx * X / Z + frame.intrinsics.cx
    u = K.fx * X / Z + K.cx
    assert u == pytest.approx((x - region[0]) * n / region[2] + (n - 1) / 2)
    assert K.fx == pytest.approx(frame.intrinsics.fx * n / region[2])
    y = frame.intrinsics.fy * Y / Z + frame.intrinsics.cy
    assert K.fy * Y / Z + K.cy == pytest.approx((y - region[1]) * n / region[2] + (n - 1) / 2)
    # No previous frame: the motion image is computed without one.
    m.extract(frame, None, [region], n)
    assert motion.calls[-1][0] is None
    m.reset()
    assert hha.resets == 1


def test_bad_inputs_raise_input_error():
    prev, frame = frames()
    m = model(['rgb'])
    with pytest.raises(InputError):
        m.extract(frame, prev, [], 64)
    with pytest.raises(InputError):
        m.extract(frame, prev, [(10.0, 10.0, 50.0)], 8)
    with pytest.raises(InputError):
        m.extract(frame, prev, [(10.0, 10.0, -5.0)], 64)
    small = Frame(frame.color[:100, :100].copy(), frame.depth[:100, :100].copy(), frame.intrinsics)
    with pytest.raises(InputError, match='same size'):
        m.extract(frame, small, [(10.0, 10.0, 50.0)], 64)
    with pytest.raises(InputError):
        m.extract('not a frame', None, [(10.0, 10.0, 50.0)], 64)


def test_real_hha_and_motion_end_to_end():
    prev, frame = frames()
    m = create_feature_model(load_params({'device': 'cpu', 'features.modalities': ALL}))
    assert m.modalities == tuple(ALL)
    out = m.extract(frame, prev, [(320.0, 220.0, 200.0)], 80)
    assert all(torch.isfinite(b).all() and b.std() > 0 for b in out.blocks)
    assert out.timings['flow'] > 0 and out.timings['hha'] > 0
