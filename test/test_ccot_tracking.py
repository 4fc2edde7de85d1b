# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""C-COT tracking with the fake features on sequences with exact ground truth."""
import math
from pathlib import Path

import cv2
from fakes import FakeFeatures
from mmdff_ros.ccot.ccot import CCOT, CCOTError
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.eval.metrics import centre_errors, overlaps
from mmdff_ros.features.base import inside_image
from mmdff_ros.frame import Frame, InputError, Intrinsics
from mmdff_ros.params import load_params, read_params_file
import numpy as np
import pytest
import torch

pytestmark = pytest.mark.usefixtures('one_torch_thread')


def smooth_noise(rng, shape, sigma, lo, hi):
    x = cv2.GaussianBlur(rng.standard_normal(shape).astype(np.float32), (0, 0), sigma)
    return cv2.normalize(x, None, lo, hi, cv2.NORM_MINMAX).astype(np.uint8)


def render_patch_sequence(path, sizes, seed=0, image=(320, 240)):
    """
    Render a textured patch over a textured background: centres ``path``, sizes (w, h) per frame.

    Exact ground truth in the (x, y, w, h) convention with pixel i spanning [i - 0.5, i + 0.5]
    around centre (cx, cy): x = cx - (w - 1) / 2.
    """
    rng = np.random.default_rng(seed)
    width, height = image
    background = smooth_noise(rng, (height, width, 3), 6, 40, 200)
    texture = smooth_noise(rng, (96, 96, 3), 5, 0, 255)
    intrinsics = Intrinsics.default_for(width, height)
    depth = np.full((height, width), 2.0, np.float32)
    frames, boxes = [], []
    for (cx, cy), (w, h) in zip(path, sizes):
        sx, sy = w / texture.shape[1], h / texture.shape[0]
        m = np.array([[sx, 0, cx - sx * (texture.shape[1] - 1) / 2],
                      [0, sy, cy - sy * (texture.shape[0] - 1) / 2]])
        warped = cv2.warpAffine(texture, m, (width, height), flags=cv2.INTER_LINEAR)
        mask = cv2.warpAffine(np.ones(texture.shape[:2], np.float32), m, (width, height),
                              flags=cv2.INTER_LINEAR)
        img = (background * (1 - mask[..., None]) + warped * mask[..., None]).astype(np.uint8)
        frames.append(Frame(img, depth, intrinsics))
        boxes.append((cx - (w - 1) / 2, cy - (h - 1) / 2, w, h))
    return frames, boxes


def run(frames, boxes, overrides=None, scale_factors=None):
    params = load_params(overrides or {})
    tracker = CCOT(params, FakeFeatures())
    tracker.initialize(frames[0], boxes[0])
    out = [tracker.box]
    scores = []
    for i in range(1, len(frames)):
        det = tracker.detect(frames[i], frames[i - 1], scale_factors)
        tracker.commit(det)
        tracker.update(frames[i], frames[i - 1], det)
        out.append(tracker.box)
        scores.append(det.score)
    return out, scores, tracker


def assert_tracked(pred, gt):
    iou = overlaps(pred, gt)
    err = centre_errors(pred, gt)
    assert iou.mean() > 0.6, f'mean IoU {iou.mean():.2f}'
    assert err[-1] < 10.0, f'final centre error {err[-1]:.1f} px'
    # A tracker that stays still fails the same thresholds.
    still = [gt[0]] * len(gt)
    assert overlaps(still, gt).mean() <= 0.6 or centre_errors(still, gt)[-1] >= 10.0


def test_translation_rendered_patch():
    n = 40
    path = [(100 + 3.1 * i, 90 + 1.7 * i + 10 * math.sin(i / 6)) for i in range(n)]
    frames, gt = render_patch_sequence(path, [(40, 48)] * n)
    pred, scores, _ = run(frames, gt, scale_factors=[1.0])
    assert_tracked(pred, gt)
    assert min(scores) > 0.3


@pytest.mark.parametrize('reuse', [True, False])
def test_fast_motion_rendered_patch(reuse):
    n = 30
    # up to 30 px/frame
    path = [(160 + 90 * math.sin(i / 3.0), 120 + 50 * math.cos(i / 4.0)) for i in range(n)]
    frames, gt = render_patch_sequence(path, [(44, 40)] * n, seed=1)
    pred, _, _ = run(frames, gt, {'ccot.reuse_detection_sample': reuse})
    assert_tracked(pred, gt)


def test_scale_change_rendered_patch():
    n = 50
    sizes = [(40 * 1.01 ** i, 46 * 1.01 ** i) for i in range(n)]    # 1.64x over the sequence
    path = [(150 + i, 115 + 0.5 * i) for i in range(n)]
    frames, gt = render_patch_sequence(path, sizes, seed=2)
    pred, _, tracker = run(frames, gt)
    assert_tracked(pred, gt)
    w, h = pred[-1][2:]
    assert abs(w / gt[-1][2] - 1) < 0.15 and abs(h / gt[-1][3] - 1) < 0.15
    assert tracker.scale == pytest.approx(w / gt[0][2], rel=1e-6)


# The paper's C-COT (no ECO efficiency options) and ECO's projection to fewer channels than the
# fake features have (the default compressed_dim exceeds them: P is then a learned rotation).
CCOT_PAPER = read_params_file(Path(__file__).resolve().parents[1] / 'config' / 'ccot_paper.yaml')
COMPRESSED = {'ccot.compressed_dim': [3, 4]}


@pytest.mark.parametrize('config', [{}, CCOT_PAPER, COMPRESSED], ids=['eco', 'ccot', 'compressed'])
@pytest.mark.parametrize('attribute', ['translation', 'fast_motion'])
def test_generated_sequences(attribute, config):
    seq = generate_sequence(attribute, n_frames=40, seed=0, size=(320, 240))
    pred, _, tracker = run(seq.frames, seq.boxes, config)
    assert_tracked(pred, seq.boxes)
    if config is COMPRESSED:
        assert [h.shape[0] for h in tracker.hf] == [3, 4]
        assert [tuple(q.shape) for q in tracker.projection] == [(5, 3), (6, 4)]


def test_sparse_updates_train_every_n_s_frames_and_remember_every_frame():
    n = 14
    path = [(100 + 2.0 * i, 90 + 1.0 * i) for i in range(n)]
    frames, gt = render_patch_sequence(path, [(40, 48)] * n)
    params = load_params({'ccot.train_skipping': 3, 'ccot.skip_after_frame': 4})
    tracker = CCOT(params, FakeFeatures())
    tracker.initialize(frames[0], gt[0])
    trained = []
    for i in range(1, n):
        before = [h.clone() for h in tracker.hf]
        det = tracker.detect(frames[i], frames[i - 1])
        tracker.commit(det)
        tracker.update(frames[i], frames[i - 1], det)
        trained.append(any(not torch.equal(a, b) for a, b in zip(before, tracker.hf)))
        assert tracker.memory.count == i + 1
    # frames 2, 3 (before skip_after_frame 4), then every third update: frames 6, 9, 12
    assert trained == [i in (2, 3, 6, 9, 12) for i in range(2, n + 1)]


def test_detect_is_pure_and_batches_regions():
    n = 3
    frames, gt = render_patch_sequence([(120 + 4 * i, 100) for i in range(n)], [(40, 40)] * n)
    features = FakeFeatures()
    tracker = CCOT(load_params(), features)
    with pytest.raises(CCOTError):
        tracker.detect(frames[1], frames[0])
    with pytest.raises(InputError):
        tracker.initialize(frames[0], (300, 10, 40, 40))
    timings = tracker.initialize(frames[0], gt[0])
    assert 'ccot_update' in timings and 'streams' in timings
    box, scale = tracker.box, tracker.scale
    np.testing.assert_allclose(box, gt[0])
    calls = features.extract_calls
    det = tracker.detect(frames[1], frames[0], scale_factors=[0.98, 1.0, 1.02],
                         centers=[(200.0, 180.0), tracker.pos])
    assert features.extract_calls == calls + 1                    # one batched extract
    assert tracker.box == box and tracker.scale == scale          # no state change
    assert det.center[0] == pytest.approx(124.0, abs=1.5)
    assert det.center[1] == pytest.approx(100.0, abs=1.5)
    assert det.response.ndim == 2 and det.response.shape[0] == det.response.shape[1]
    peak = np.unravel_index(np.argmax(det.response), det.response.shape)
    assert peak[1] > det.response.shape[1] // 2  # moved right: peak right of the centre
    assert 'ccot_detect' in det.timings and 'streams' in det.timings
    tracker.commit(det)
    assert tracker.pos == det.center
    assert 'ccot_update' in tracker.update(frames[1], frames[0], det)
    tracker.set_scale(1.1)
    assert tracker.scale == pytest.approx(1.1)
    w, h = tracker.target_size
    assert w == pytest.approx(44.0) and h == pytest.approx(44.0)
    for bad in ([], [0.0], [float('nan')]):
        with pytest.raises(CCOTError):
            tracker.detect(frames[2], frames[1], scale_factors=bad)
    with pytest.raises(CCOTError):
        tracker.set_scale(-1.0)


def test_redetection_centres_find_a_jumped_target():
    """After a jump far outside the search region, a candidate centre near it finds the target."""
    path = [(90.0, 80.0)] * 3 + [(230.0, 160.0)]
    frames, gt = render_patch_sequence(path, [(40, 44)] * 4, seed=3)
    tracker = CCOT(load_params(), FakeFeatures())
    tracker.initialize(frames[0], gt[0])
    for i in (1, 2):
        det = tracker.detect(frames[i], frames[i - 1])
        tracker.commit(det)
        tracker.update(frames[i], frames[i - 1], det)
    local = tracker.detect(frames[3], frames[2], [1.0])
    found = tracker.detect(frames[3], frames[2], [1.0],
                           centers=[tracker.pos, (200.0, 150.0), (90.0, 200.0)])
    assert found.score > 2 * local.score
    assert math.hypot(found.center[0] - 230.0, found.center[1] - 160.0) < 3.0


def test_non_finite_features_do_not_poison_the_filter():
    class NaNFeatures(FakeFeatures):

        def extract(self, frame, prev_frame, regions, input_size):
            sample = super().extract(frame, prev_frame, regions, input_size)
            for b in sample.blocks:
                b[..., :3, :3] = float('nan')
            return sample
    frames, gt = render_patch_sequence([(120 + 3 * i, 100.0) for i in range(4)], [(40, 40)] * 4)
    tracker = CCOT(load_params(), NaNFeatures())
    tracker.initialize(frames[0], gt[0])
    for i in range(1, 4):
        det = tracker.detect(frames[i], frames[i - 1])
        tracker.commit(det)
        tracker.update(frames[i], frames[i - 1], det)
        assert math.isfinite(det.score) and all(math.isfinite(v) for v in tracker.box)
    assert abs(tracker.pos[0] - 129.0) < 3.0


def raw_blocks(features, tracker, det, frame, prev):
    """Return the feature model's own blocks over ``det``'s sample region (no padding rule)."""
    region = (*det.sample_center, det.sample_scale * tracker.support)
    return features.extract(frame, prev, [region], tracker.input_size).blocks


def test_a_target_cut_by_the_border_sees_no_replicated_border():
    """
    Check the samples of a target whose initial box touches the image border.

    Each feature cell beyond the image holds its sample's per-channel mean over the cells inside
    (``ccot.outside_features: mean_if_cut``), in detection and so in training; a target inside
    the image, and ``replicate``, keep the feature model's replicated border.
    """
    frames, _ = render_patch_sequence([(40.0, 200.0)] * 2, [(60, 60)] * 2)
    cut, inside = (0.0, 170.0, 60.0, 60.0), (20.0, 150.0, 60.0, 60.0)

    def detection(box, mode):
        features = FakeFeatures()
        tracker = CCOT(load_params({'ccot.outside_features': mode}), features)
        tracker.initialize(frames[0], box)
        det = tracker.detect(frames[1], frames[0], [1.0])
        return det, raw_blocks(features, tracker, det, frames[1], frames[0]), tracker
    det, raw, tracker = detection(cut, 'mean_if_cut')
    region = (*det.sample_center, det.sample_scale * tracker.support)
    for block, extracted in zip(raw, det.sample_blocks):
        inside_cells = inside_image([region], block.shape[-2:], tracker.image_size)[0, 0] > 0
        assert 0 < inside_cells.sum() < inside_cells.numel()    # the region crosses the border
        torch.testing.assert_close(extracted[:, inside_cells], block[0][:, inside_cells])
        mean = block[0][:, inside_cells].mean(dim=1)
        outside = extracted[:, ~inside_cells]
        torch.testing.assert_close(outside, mean[:, None].expand_as(outside))
        assert not torch.allclose(block[0][:, ~inside_cells], outside)  # replicated: not flat
    for box, mode in ((inside, 'mean_if_cut'), (cut, 'replicate')):
        det, raw, _ = detection(box, mode)
        for block, extracted in zip(raw, det.sample_blocks):
            torch.testing.assert_close(extracted, block[0])
    with pytest.raises(CCOTError, match='outside_features'):
        CCOT(load_params({'ccot.outside_features': 'zero'}), FakeFeatures())


def test_the_padding_is_flat_only_while_an_entering_target_crosses_the_border():
    """
    Check that the flat padding stops once the entering target is inside the image.

    A patch enters at the left border (its first box cut by it) and moves in 6 px per frame:
    its samples are mean-filled beyond the image exactly while C-COT's box crosses the border,
    then they are the feature model's own (replicated border) again; the patch is followed.
    """
    n = 20
    path = [(20.0 + 6.0 * i, 150.0) for i in range(n)]
    frames, gt = render_patch_sequence(path, [(50, 50)] * n)
    x, y, w, h = gt[0]
    features = FakeFeatures()
    tracker = CCOT(load_params({}), features)
    tracker.initialize(frames[0], (0.0, y, x + w, h))     # clipped to the image: cut by it
    flat = []
    for i in range(1, n):
        crossing = tracker.box[0] <= 0.5
        det = tracker.detect(frames[i], frames[i - 1], [1.0])
        raw = raw_blocks(features, tracker, det, frames[i], frames[i - 1])
        flat.append(not all(torch.equal(a, b[0]) for a, b in zip(det.sample_blocks, raw)))
        assert flat[-1] == crossing, i
        tracker.commit(det)
        tracker.update(frames[i], frames[i - 1], det)
    assert flat[0] and not any(flat[-5:])
    assert overlaps([tracker.box], [gt[-1]])[0] > 0.6
