# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Cross-modal distillation of the depth/motion trunks (train_streams) and loading its output.

Uses the real ImageNet MobileNetV2 (fetched once, as in test_weights) and the weight file shipped
in mmdff_ros/data/.
"""
import shutil

from mmdff_ros.eval import distill as D
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.features import weights as W
from mmdff_ros.features.streams import FeatureConfigError, MMDFFFeatures
from mmdff_ros.params import load_params
import numpy as np
import pytest
import torch


@pytest.fixture(scope='module')
def teacher():
    W.fetch('mobilenet_v2', load_params().features.weights_cache, log=lambda *_: None)
    net, preprocess, _ = W.load_backbone('mobilenet_v2')
    return net, preprocess


@pytest.fixture(scope='module')
def pairs():
    return D.make_pairs(['translation', 'fast_motion'], [1], 3, (160, 120), 32, 2, seed=5,
                        progress=False)


def test_pairs_are_deterministic_and_paired(pairs):
    again = D.make_pairs(['translation', 'fast_motion'], [1], 3, (160, 120), 32, 2, seed=5,
                         workers=2, progress=False)   # the same with parallel rendering
    assert set(pairs) == {'rgb', 'hha', 'motion', 'motion_target'}
    for key, value in pairs.items():
        assert value.shape == (8, 32, 32, 3) and value.dtype == np.uint8
        np.testing.assert_array_equal(value, again[key])
    # The motion target keeps the colour crop on the target only (mean colour elsewhere).
    target = pairs['motion_target']
    kept = np.all(target == pairs['rgb'], axis=-1)
    grey = np.all(target == np.uint8(D.MEAN_RGB), axis=-1)
    assert np.all(kept | grey) and kept.any() and grey.any()


@pytest.mark.parametrize('stream, student, target', [('depth', 'hha', 'rgb'),
                                                     ('motion', 'motion', 'motion_target')])
def test_distillation_loss_decreases_on_a_fixed_batch(teacher, pairs, stream, student, target):
    net, preprocess = teacher
    runs = []
    for _ in range(2):
        torch.manual_seed(0)
        d = D.Distiller(net, preprocess, lr=1e-3)
        goal = d.targets(pairs[target])
        scales = [float(t.var()) for t in goal]
        with torch.no_grad():
            before = float(d.loss(pairs[student], goal, scales))
        losses = [d.step(pairs[student], goal, scales) for _ in range(20)]
        with torch.no_grad():
            after = float(d.loss(pairs[student], goal, scales))
        runs.append(losses)
        assert after < 0.8 * before, (stream, before, after)
        assert losses[-1] < losses[0]
    assert runs[0] == runs[1]    # deterministic
    # The teacher is frozen: distilling never touches the RGB stream's weights.
    assert all(not p.requires_grad for p in net.parameters())


def test_packaged_trunks_reproduce_the_training_runs_final_check(teacher):
    net, preprocess = teacher
    obj = W.read_distilled('mobilenet_v2')
    assert sorted(obj['streams']) == ['depth', 'motion']
    imagenet = D.fingerprint(net, None, preprocess)
    for stream, nets in W.stream_backbones(net, ['depth', 'motion']).items():
        got = D.fingerprint(nets, None, preprocess)
        np.testing.assert_allclose(got, obj['fingerprint'][stream], rtol=1e-4, atol=1e-4)
        assert not np.allclose(got, imagenet, rtol=1e-2)   # the trunk really was replaced
    # Loaded into the feature model (BN folded, channels-last): the same trunk features.
    params = load_params({'features.distilled_streams': ['depth', 'motion'], 'device': 'cpu',
                          'features.modalities': ['rgb', 'depth', 'correlated', 'motion']})
    model = MMDFFFeatures(params)
    x = preprocess.apply(torch.from_numpy(D.probe_image()).permute(0, 3, 1, 2))
    for stream in ('depth', 'motion'):
        with torch.no_grad():
            trunk = model.stream_nets[stream].trunk(x.contiguous(
                memory_format=torch.channels_last)).double().flatten()
        expected = obj['fingerprint'][stream][:2]
        np.testing.assert_allclose([float(trunk.sum()), float((trunk * trunk).sum())], expected,
                                   rtol=1e-3)


def _blocks(modalities, distilled):
    params = load_params({'features.modalities': modalities, 'device': 'cpu',
                          'features.distilled_streams': distilled})
    model = MMDFFFeatures(params)
    seq = generate_sequence('translation', 2, 0, (160, 120))
    region = (80.0, 60.0, 90.0)
    return model.extract(seq.frames[1], seq.frames[0], [region], 64).blocks


def test_distilled_trunks_change_only_their_streams(teacher):
    for a, b in zip(_blocks(['rgb'], []), _blocks(['rgb'], ['depth', 'motion'])):
        torch.testing.assert_close(a, b)          # the RGB stream is untouched
    for mods in (['rgb', 'depth'], ['rgb', 'motion'], ['rgb', 'depth', 'correlated', 'motion']):
        plain, distilled = _blocks(mods, []), _blocks(mods, ['depth', 'motion'])
        assert all(p.shape == d.shape for p, d in zip(plain, distilled))
        assert not all(torch.allclose(p, d, rtol=1e-2) for p, d in zip(plain, distilled)), mods


def test_corrupted_or_unverifiable_copy_is_refused(teacher, tmp_path):
    src = W.packaged_distilled_path('mobilenet_v2')
    copy = tmp_path / src.name
    shutil.copy(src, copy)
    shutil.copy(src.with_name(src.name + '.sha256'), tmp_path)
    assert W.read_distilled('mobilenet_v2', copy)['backbone'] == 'mobilenet_v2'
    data = bytearray(copy.read_bytes())
    data[len(data) // 2] ^= 0xFF
    copy.write_bytes(bytes(data))
    with pytest.raises(W.ChecksumError, match='sha256'):
        W.read_distilled('mobilenet_v2', copy)
    params = load_params({'features.distilled_streams': ['depth'], 'device': 'cpu',
                          'features.modalities': ['rgb', 'depth'],
                          'features.distilled_path': str(copy)})
    with pytest.raises(W.ChecksumError):
        MMDFFFeatures(params)
    (tmp_path / (src.name + '.sha256')).unlink()
    with pytest.raises(W.ChecksumError, match='checksum file'):
        W.read_distilled('mobilenet_v2', copy)
    with pytest.raises(W.WeightsNotFoundError, match='train_streams'):
        W.read_distilled('mobilenet_v2', tmp_path / 'absent.pt')


def test_distilled_streams_parameter_is_checked(teacher):
    with pytest.raises(FeatureConfigError, match='distilled_streams'):
        MMDFFFeatures(load_params({'features.distilled_streams': ['rgb'], 'device': 'cpu'}))
