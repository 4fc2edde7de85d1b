# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""A frame whose depth is (almost) all invalid is a frame without depth: it bends nothing."""
from dataclasses import replace

from fakes import FakeFeatures
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.eval.metrics import iou
from mmdff_ros.frame import has_depth, TRACKING, without_depth
from mmdff_ros.params import load_params
from mmdff_ros.tracker import MMDFFTracker
import numpy as np
import pytest

SIZE = (320, 240)
SEEDS = (0, 1, 2)


def dropped(i: int) -> bool:
    """Every third frame after the first loses its depth (issue 31's fault)."""
    return i > 0 and i % 3 == 2


def blank(frame):
    """``frame`` as an emitter switched off sends it: depth all zero (invalid, NaN in metres)."""
    return replace(frame, depth=np.full_like(frame.depth, np.nan))


def track(seq, faulty: bool, **overrides):
    """Track ``seq`` from its first box; return the tracker's results and per-frame snapshots."""
    tracker = MMDFFTracker(load_params(overrides), feature_model=FakeFeatures())
    tracker.initialize(seq.frames[0], seq.boxes[0])
    results, snapshots = [], []
    for i, frame in enumerate(seq.frames[1:], start=1):
        before = _snapshot(tracker)
        results.append(tracker.track(blank(frame) if faulty and dropped(i) else frame))
        snapshots.append((before, _snapshot(tracker)))
    return results, snapshots


def _snapshot(tracker):
    """Return what depth evidence may move: depth model, state machine, floor, box shape."""
    m, shape = tracker.occlusion.depth_model, tracker._shape
    return (m.depth, m.std, m.reference_valid_fraction, tracker.occlusion.state,
            tracker.occlusion.depth_scale.scale, id(tracker._floor),
            None if shape is None else (shape.offset, shape.size, shape.border))


def success(results, seq) -> float:
    return float(np.mean([r.box is not None and g is not None and iou(r.box, g) > 0.5
                          for r, g in zip(results, seq.boxes[1:])]))


@pytest.fixture(scope='module')
def scenes():
    return {(scene, seed): generate_sequence(scene, n_frames=40, seed=seed, size=SIZE)
            for scene in ('translation', 'table_top') for seed in SEEDS}


def test_has_depth_counts_valid_pixels():
    frame = generate_sequence('translation', n_frames=1, size=SIZE).frames[0]
    assert has_depth(frame, 0.05)
    assert not has_depth(blank(frame), 0.05) and not has_depth(blank(frame), 0.0)
    sparse = frame.depth.copy()
    sparse[:, 8:] = np.nan   # 8 of 320 columns left: 2.5 % of the pixels
    assert not has_depth(replace(frame, depth=sparse), 0.05)
    assert has_depth(replace(frame, depth=sparse), 0.02)
    gone = without_depth(frame)
    assert not np.isfinite(gone.depth).any() and gone.color is frame.color
    assert gone.stamp == frame.stamp


def test_depth_dropouts_leave_the_track_as_good_as_clean(scenes):
    """
    Every third depth frame all invalid: success within 0.02 of the clean run on every scene.

    Before issue 31 the vanished depth counted as an occluder and C-COT was not trained on the
    hidden frames: translation seed 1 fell from SR 1.00 clean to 0.69 (the others held 1.00).
    On each dropped frame the depth model, the state, the floor and the box shape stay put.
    """
    for (scene, seed), seq in scenes.items():
        clean, _ = track(seq, False)
        faulty, snaps = track(seq, True)
        sr_clean, sr_faulty = success(clean, seq), success(faulty, seq)
        assert sr_faulty >= sr_clean - 0.02, (scene, seed, sr_clean, sr_faulty)
        for i, (r, (before, after)) in enumerate(zip(faulty, snaps), start=1):
            assert r.depth is not dropped(i)
            if dropped(i):
                # no depth evidence: nothing depth-driven moved, and no depth reported
                assert before == after, (scene, seed, i)
                assert r.target_depth is None


class DepthSeeingFeatures(FakeFeatures):
    """The colour fake declared as a model with a depth stream (as MMDFF's default)."""

    modalities = ('rgb', 'depth')


@pytest.mark.parametrize('features, trains', [(FakeFeatures, True), (DepthSeeingFeatures, False)])
def test_a_frame_without_depth_is_tracked_on_colour_and_trained_only_on_colour_features(
        scenes, features, trains):
    """A depthless frame follows C-COT's peak; trains it only if the features see no depth."""
    seq = scenes[('translation', 0)]
    tracker = MMDFFTracker(load_params({}), feature_model=features())
    tracker.initialize(seq.frames[0], seq.boxes[0])
    for frame in seq.frames[1:5]:
        tracker.track(frame)
    updates, pos = tracker.ccot._frame, tracker.ccot.pos
    result = tracker.track(blank(seq.frames[5]))
    assert result.state == TRACKING and result.box is not None and not result.depth
    assert iou(result.box, seq.boxes[5]) > 0.5
    assert tracker.ccot.pos != pos   # the target moves: colour alone followed it
    assert tracker.ccot._frame == updates + trains   # update() only without a depth stream
    assert tracker.track(seq.frames[6]).depth and tracker.ccot._frame == updates + trains + 1


@pytest.mark.parametrize('hold_ratio', [0.0, None])
def test_a_weak_peak_on_a_frame_without_depth_holds_the_box_or_reports_it_absent(scenes,
                                                                                 hold_ratio):
    """
    No depth and a colour peak too weak to stand alone: the target does not move.

    A flat grey frame makes every peak weak (below lost_score_ratio x the reference). Down to
    occlusion.hold_score_ratio x the reference the held box is reported (a frame without depth
    is no evidence that the target left: ratio 0 here), below it the frame reports the target
    absent (the default ratio: the grey frame's peak is far below it). Either way the track
    stays TRACKING, unconfirmed (no TF, no target point), and C-COT is neither moved nor trained.
    """
    overrides = {} if hold_ratio is None else {'occlusion.hold_score_ratio': hold_ratio}
    for seed in SEEDS:
        seq = scenes[('translation', seed)]
        tracker = MMDFFTracker(load_params(overrides), feature_model=FakeFeatures())
        tracker.initialize(seq.frames[0], seq.boxes[0])
        for frame in seq.frames[1:5]:
            tracker.track(frame)
        pos, updates, box = tracker.ccot.pos, tracker.ccot._frame, tracker.ccot.box
        ref = tracker.occlusion.machine.reference_score(0.0)
        grey = np.full_like(seq.frames[5].color, 128)
        result = tracker.track(replace(blank(seq.frames[5]), color=grey))
        rel = result.score / ref
        assert rel < tracker.params.occlusion.lost_score_ratio, rel
        assert result.state == TRACKING and not result.confirmed
        assert result.target_depth is None
        if hold_ratio is None:
            assert rel < tracker.params.occlusion.hold_score_ratio and result.box is None, rel
        else:
            assert result.box is not None and np.allclose(result.box, box, atol=1.0), seed
        assert tracker.ccot.pos == pos and tracker.ccot._frame == updates
        assert iou(tracker.track(seq.frames[6]).box, seq.boxes[6]) > 0.5, seed
