# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Test the occlusion package (mmdff_ros.occlusion).

Target depth model, state machine, depth-aided scale, re-detection and their façade.
"""
import math
from types import SimpleNamespace

from mmdff_ros.ccot.ccot import Detection
from mmdff_ros.frame import box_center, Frame, InputError, Intrinsics, LOST, OCCLUDED, TRACKING
from mmdff_ros.occlusion import Decision, depth_noise_std, depth_scale_factor, DepthAssessment, \
    DepthScale, OcclusionHandler, OcclusionStateMachine, ReDetector, segment_depth, \
    TargetDepthModel
from mmdff_ros.params import load_params
import numpy as np
import pytest
from visp import castel_depth_files, read_visp_depth

H, W = 240, 320
BOX = (100, 60, 100, 120)          # x, y, w, h


@pytest.fixture(scope='module')
def params():
    return load_params()


def scene(target=2.0, background=4.0, bg_fraction=0.4, noise=0.005, seed=0):
    """Background everywhere; the target fills the left (1 - bg_fraction) of BOX (+ margin)."""
    rng = np.random.default_rng(seed)
    d = np.full((H, W), background, np.float32)
    x, y, w, h = BOX
    xt = x + int(round(w * (1 - bg_fraction)))
    d[y - 10:y + h + 10, x - 10:xt] = target
    return d + rng.normal(0, noise, d.shape).astype(np.float32)


def occlude(d, depth=1.0, fraction=0.6, from_left=True):
    """Return ``d`` with a near panel over ``fraction`` of BOX's width (full height, wide)."""
    d = d.copy()
    x, y, w, h = BOX
    cut = int(round(w * fraction))
    cols = slice(0, x + cut) if from_left else slice(x + w - cut, W)
    d[y - 20:y + h + 20, cols] = depth
    return d


def frame_of(depth, stamp=0.0):
    """Return a frame with this depth image (the handler reads depth and stamp only)."""
    h, w = depth.shape
    return Frame(np.zeros((h, w, 3), np.uint8), depth.astype(np.float32),
                 Intrinsics.default_for(w, h), stamp)


def step(handler, frame, box, score, scale=1.0):
    """
    Run one frame through the façade as the tracker drives it.

    Plan with the tracker at ``box``, then judge a detection (a single candidate) at ``box``
    with ``score``.
    """
    handler.plan(frame, SimpleNamespace(pos=box_center(box), scale=scale,
                                        target_size=(float(box[2]), float(box[3]))))
    det = Detection(center=box_center(box), size=(float(box[2]), float(box[3])), scale=scale,
                    score=score, response=np.zeros((1, 1)))
    chosen, decision = handler.judge(frame, det)
    assert chosen is det
    return decision


def test_noise_model_matches_ds_kcf_formula():
    # sigma(2000 mm) = 2.3 + 1.1 + 9.4 mm
    assert depth_noise_std(2.0, [2.3, 0.00055, 2.35e-6]) == pytest.approx(0.0128)
    # float32 in, float32 out (the generator's noise); the default model is the yaml's
    z = np.array([1.0, 3.0], np.float32)
    sigma = depth_noise_std(z, load_params().occlusion.noise_model)
    assert sigma.dtype == np.float32
    assert sigma[1] == pytest.approx((2.3 + 0.00055 * 3000 + 2.35e-6 * 3000 ** 2) / 1000)


def test_segmentation_separates_two_surfaces():
    rng = np.random.default_rng(1)
    z = np.concatenate([rng.normal(2.0, 0.01, 600), rng.normal(4.0, 0.02, 400)])
    c = segment_depth(z, 0.05, 0.02, 3)
    order = np.argsort(c.centres)
    assert c.centres[order] == pytest.approx([2.0, 4.0], abs=0.01)
    assert c.masses[order] == pytest.approx([600, 400], abs=5)
    assert c.stds[order] == pytest.approx([0.01, 0.02], rel=0.2)


def test_target_is_the_nearest_cluster_despite_background(params):
    m = TargetDepthModel(params)
    a = m.initialize(scene(bg_fraction=0.4), BOX)
    assert a.evidence and a.target_found and m.has_depth
    assert m.depth == pytest.approx(2.0, abs=0.02)
    assert a.occluder_fraction == pytest.approx(0.0, abs=0.01)
    assert a.target_fraction == pytest.approx(0.6, abs=0.06)


def test_initial_target_must_be_in_the_box_centre(params):
    # a nearer table edge fills the bottom 20% of the box: DS-KCF's nearest cluster would take it
    d = scene(bg_fraction=0.0)
    x, y, w, h = BOX
    d[y + int(0.8 * h):, :] = 1.5
    assert TargetDepthModel(params).initialize(d, BOX).target_depth == pytest.approx(2.0, abs=0.02)
    ds_kcf = TargetDepthModel(params.with_overrides({'occlusion.init_centre_fraction': 0.0}))
    assert ds_kcf.initialize(d, BOX).target_depth == pytest.approx(1.5, abs=0.02)


@pytest.mark.parametrize('fraction', [0.6, 0.2])
def test_occluder_fraction(params, fraction):
    m = TargetDepthModel(params)
    m.initialize(scene(), BOX)
    a = m.assess(occlude(scene(seed=1), 1.0, fraction, from_left=False), BOX)
    assert a.occluder_fraction == pytest.approx(fraction, abs=0.05)
    # the target (2 m) is still partly visible behind the occluder: found, but not the nearest
    assert a.target_found and not a.consistent
    assert a.target_depth == pytest.approx(2.0, abs=0.02)
    assert m.update(a) is False and m.depth == pytest.approx(2.0, abs=0.02)


def test_full_occlusion_p_near_one_and_target_not_found(params):
    m = TargetDepthModel(params)
    m.initialize(scene(), BOX)
    a = m.assess(occlude(scene(), 1.0, 1.0), BOX)
    assert a.occluder_fraction > 0.95 and not a.target_found
    assert a.target_depth == pytest.approx(m.depth)       # stored depth kept


def test_model_follows_a_slowly_moving_target_only(params):
    m = TargetDepthModel(params)
    m.initialize(scene(target=2.0), BOX)
    a = m.assess(scene(target=2.05, seed=2), BOX)           # within 3 std: a movement
    assert a.consistent and m.update(a) and m.depth == pytest.approx(2.05, abs=0.02)
    jump = m.assess(scene(target=3.0, background=4.0, seed=3), BOX)
    assert not jump.consistent and not jump.target_found
    assert not m.update(jump) and m.depth == pytest.approx(2.05, abs=0.02)


def test_a_block_in_front_within_the_tolerance_is_not_the_target(params):
    # visp_castel_tower: a block 0.08 m in front of the tower fills 25 % of the box. It lies
    # within the 0.1 m floor tolerance, but the tower's own cluster is at the stored depth.
    m = TargetDepthModel(params)
    m.initialize(scene(target=0.43, background=0.8, bg_fraction=0.0), BOX)
    d = scene(target=0.43, background=0.8, bg_fraction=0.0, seed=1)
    x, y, w, h = BOX
    d[y + int(0.75 * h):y + h + 10, x - 10:x + w + 10] = 0.35
    a = m.assess(d, BOX)
    assert a.nearest_depth == pytest.approx(0.35, abs=0.01)
    assert a.consistent and a.target_found and a.target_depth == pytest.approx(0.43, abs=0.01)
    assert a.occluder_fraction == pytest.approx(0.25, abs=0.05)
    assert m.update(a) and m.depth == pytest.approx(0.43, abs=0.01)


def test_sparse_far_samples_do_not_inflate_the_target_std(params):
    # 2% far-wall pixels sit below the peak threshold and join the target cluster: a mean/std
    # cluster would get std ~0.3 m, widen the next bins and merge target and occluder
    d = scene(bg_fraction=0.0)
    rng = np.random.default_rng(5)
    x, y, w, h = BOX
    far = rng.random((h, w)) < 0.015
    d[y:y + h, x:x + w][far] = 4.2
    m = TargetDepthModel(params)
    m.initialize(d, BOX)
    assert m.depth == pytest.approx(2.0, abs=0.01) and m.std < 0.05
    a = m.assess(occlude(d, 1.5, 0.3, from_left=False), BOX)
    assert a.target_found and a.occluder_fraction == pytest.approx(0.3, abs=0.05)


def test_fast_depth_change_is_followed_by_constant_velocity_prediction(params):
    m = TargetDepthModel(params)
    m.begin(0.0)
    m.initialize(scene(target=1.5), BOX)
    steps = [0.03, 0.06, 0.09, 0.12] + [0.15] * 6                # 0.15 m per frame > tolerance
    for i, z in enumerate(1.5 + np.cumsum(steps)):
        m.begin((i + 1) / 30)
        a = m.assess(scene(target=float(z), seed=i), BOX)
        assert a.consistent, z
        m.update(a)
    assert m.depth == pytest.approx(1.5 + sum(steps), abs=0.03)
    assert not m.assess(scene(target=m.depth - 0.3), BOX).consistent   # a jump is still a jump


def test_depth_prediction_runs_on_the_stamps_over_skipped_frames(params):
    """A target receding at 1.2 m/s seen on irregular 30 Hz frames (the node skipped others)."""
    m = TargetDepthModel(params)
    m.begin(0.0)
    m.initialize(scene(target=1.5), BOX)
    for k, n in enumerate([1, 2, 3, 4, 8, 9, 13, 14, 15, 19, 20]):   # 4-frame gaps: 0.16 m
        t = n / 30
        m.begin(t)
        a = m.assess(scene(target=1.5 + 1.2 * t, seed=k), BOX)
        assert a.consistent, n
        m.update(a)
    assert m.velocity == pytest.approx(1.2, rel=0.15)   # m/s
    m.begin(20 / 30 + 10.0)   # ten seconds on: the prediction looks depth_prediction_max ahead
    ahead = m.depth + m.velocity * params.occlusion.depth_prediction_max
    assert m.assess(scene(target=ahead), BOX).consistent
    assert not m.assess(scene(target=m.depth + m.velocity * 2.0), BOX).consistent


def test_nan_holes_and_zero_depth_are_ignored(params):
    d = scene()
    rng = np.random.default_rng(4)
    d[rng.random(d.shape) < 0.3] = np.nan          # 30% holes
    d[BOX[1]:BOX[1] + 10, :] = 0.0                  # zeros = no data
    m = TargetDepthModel(params)
    a = m.initialize(d, BOX)
    assert a.evidence and m.depth == pytest.approx(2.0, abs=0.02)
    assert 0.5 < a.valid_fraction < 0.75
    assert a.occluder_fraction < 0.02


def test_all_nan_box_is_no_evidence(params):
    m = TargetDepthModel(params)
    nan = np.full((H, W), np.nan, np.float32)
    a = m.initialize(nan, BOX)
    assert not a.evidence and not m.has_depth and math.isnan(a.target_depth)
    m.initialize(scene(), BOX)
    a = m.assess(nan, BOX)
    assert not a.evidence and a.occluder_fraction == 0.0 and not a.target_found
    assert a.hole_fraction == pytest.approx(1.0)    # all the depth seen at the update vanished


def test_box_outside_image_and_bad_input(params):
    m = TargetDepthModel(params)
    m.initialize(scene(), BOX)
    a = m.assess(scene(), (W - 20, 50, 80, 80))
    assert a.inside_fraction == pytest.approx(0.25)
    assert not m.assess(scene(), (W + 10, 50, 80, 80)).evidence
    with pytest.raises(InputError):
        m.assess(scene()[None], BOX)
    with pytest.raises(InputError):
        m.assess(scene().astype(np.uint16), BOX)
    with pytest.raises(InputError):
        m.assess(scene(), (0, 0, 0, 10))
    with pytest.raises(InputError):
        m.assess(scene(), (0, 0, float('nan'), 10))


def test_unchanged_fraction_counts_depth_within_the_noise_of_the_last_frame(params):
    """
    Check the fraction of the box whose depth did not move, against a direct count.

    With every pixel sampled (max_samples above the window's size) it is the share of the
    enlarged box's pixels valid in both frames whose depth changed by at most
    still_noise_factor x sigma(z); a patch moved by 10 sigma is the rest.
    """
    m = TargetDepthModel(params.with_overrides({'occlusion.max_samples': 10 ** 6}))
    before = scene(seed=1)
    now = scene(seed=2)                            # 5 mm noise: well within 3 sigma at 2-4 m
    x, y, w, h = BOX
    now[y:y + 30, x:x + 50] += 10 * depth_noise_std(2.0, m.noise_model)
    now[y + 60:y + 70, x:x + w] = np.nan           # not valid now: left out
    ex, ey = 0.5 * m.box_enlarge * w, 0.5 * m.box_enlarge * h
    window = (slice(int(math.floor(y - ey)), int(math.ceil(y + h + ey))),
              slice(int(math.floor(x - ex)), int(math.ceil(x + w + ex))))
    a, b = now[window].astype(np.float64), before[window].astype(np.float64)
    valid = np.isfinite(a) & np.isfinite(b)
    same = np.abs(a - b) <= m.still_noise_factor * depth_noise_std(a, m.noise_model)
    expected = np.count_nonzero(same & valid) / np.count_nonzero(valid)
    assert 0.8 < expected < 0.95
    assert m.unchanged_fraction(now, before, BOX) == pytest.approx(expected)
    assert m.unchanged_fraction(before, before, BOX) == 1.0
    assert m.unchanged_fraction(scene(seed=3), before, BOX) == 1.0    # noise alone
    assert m.unchanged_fraction(scene(target=2.5, seed=3), before, BOX) < 0.5   # it moved
    nan = np.full((H, W), np.nan, np.float32)
    assert m.unchanged_fraction(now, nan, BOX) == 0.0           # no evidence that it is still
    assert m.unchanged_fraction(now, before[:, :-1], BOX) == 0.0  # another frame size
    assert m.unchanged_fraction(now, before, (W + 10, 50, 80, 80)) == 0.0


# ----------------------------------------------------------------------- state machine

def A(p=0.0, found=True, evidence=True, depth=2.0, nearest=None, hole=0.0, inside=1.0):
    """Return a scripted assessment of the candidate box."""
    nearest = depth if nearest is None else nearest
    return DepthAssessment(
        evidence=evidence, target_depth=depth, target_std=0.05,
        target_found=found and evidence, consistent=found and evidence,
        target_fraction=0.6 if found else 0.0, occluder_fraction=p,
        valid_fraction=1.0 if evidence else 0.0, hole_fraction=hole, inside_fraction=inside,
        nearest_depth=nearest if evidence else float('nan'), nearest_std=0.05)


def run(machine, script):
    return [machine.step(s, a) for s, a in script]


def test_occlusion_cycle(params):
    m = OcclusionStateMachine(params)
    n_lost = params.occlusion.lost_after_frames
    track = run(m, [(0.6, A())] * 20)
    assert all(d.state == TRACKING and d.report_box and d.update_model and not d.redetect
               for d in track)
    assert track[-1].reference_score == pytest.approx(0.6)
    # partial occlusion (20%) with a dip in score: still tracking, box reported
    d = m.step(0.35, A(p=0.2))
    assert d.state == TRACKING and d.report_box
    # full occlusion: absent, frozen, enlarged search
    occ = run(m, [(0.1, A(p=0.97, found=False))] * n_lost)
    assert all(d.state == OCCLUDED and not d.report_box and not d.update_model
               and not d.commit and d.redetect and d.search_factor > 1 for d in occ)
    d = m.step(0.1, A(p=0.97, found=False))
    assert d.state == LOST and not d.report_box and not d.update_model and d.redetect
    # good appearance but the candidate is not at the target depth: stay lost
    assert m.step(0.6, A(found=False, depth=2.0, nearest=3.5)).state == LOST
    # depth agrees but appearance poor: stay lost
    assert m.step(0.2, A()).state == LOST
    # both agree: tracking again, committed, but no training on the first frame back
    d = m.step(0.55, A())
    assert d.state == TRACKING and d.report_box and d.commit and not d.update_model
    d = m.step(0.6, A())
    assert d.state == TRACKING and d.update_model
    # the score reference did not absorb occlusion-time scores
    assert d.reference_score == pytest.approx(0.6)


def test_partially_visible_target_is_reported_while_occluded(params):
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    d = m.step(0.2, A(p=0.6, found=True))       # 60% covered, the rest still seen
    assert d.state == OCCLUDED and d.report_box and not d.update_model
    d = m.step(0.05, A(p=1.0, found=False))
    assert d.state == OCCLUDED and not d.report_box
    d = m.step(0.5, A(p=0.1))                   # uncovered
    assert d.state == TRACKING and not d.update_model


def test_occluder_with_good_score_does_not_occlude_but_freezes(params):
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    d = m.step(0.5, A(p=0.5))
    assert d.state == TRACKING and d.report_box and not d.update_model


def test_distractor_at_other_depth_is_rejected_during_reacquisition(params):
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    m.step(0.1, A(p=1.0, found=False))
    for _ in range(params.occlusion.reacquire_frames - 1):   # fewer than the appearance-only limit
        d = m.step(0.9, A(found=False, nearest=3.0))
        assert d.state == OCCLUDED and not d.report_box and not d.commit


def test_lost_target_reacquired_on_appearance_at_a_steady_new_depth(params):
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    run(m, [(0.05, A(p=1.0, found=False))] * (params.occlusion.lost_after_frames + 1))
    assert m.state == LOST
    n = params.occlusion.reacquire_frames
    ds = run(m, [(0.6, A(found=False, nearest=3.0))] * n)
    assert all(d.state == LOST for d in ds[:-1])
    assert ds[-1].state == TRACKING and ds[-1].reseed_depth


def test_no_depth_evidence(params):
    m = OcclusionStateMachine(params.with_overrides({'occlusion.holes_as_occluder': False}))
    run(m, [(0.6, A())] * 10)
    # all-NaN box: no occlusion from depth; a good score keeps tracking
    d = m.step(0.55, A(evidence=False))
    assert d.state == TRACKING and d.report_box
    # a low score without depth evidence is not an occlusion (it becomes LOST only if it lasts)
    d = m.step(0.15, A(evidence=False))
    assert d.state == TRACKING and not d.update_model
    ds = run(m, [(0.1, A(evidence=False))] * params.occlusion.lost_low_score_frames)
    assert ds[-1].state == LOST
    # re-detection on appearance alone needs the stricter ratio
    assert m.step(0.35, A(evidence=False)).state == LOST
    assert m.step(0.45, A(evidence=False)).state == TRACKING


def test_vanished_depth_counts_as_near_occluder(params):
    m = OcclusionStateMachine(params)       # holes_as_occluder: true
    run(m, [(0.6, A())] * 10)
    assert m.step(0.6, A(evidence=False, hole=0.9)).state == TRACKING   # good score: not occluded
    assert m.step(0.1, A(evidence=False, hole=0.9)).state == OCCLUDED


def test_target_leaving_the_image_is_lost(params):
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    assert m.step(0.5, A(inside=0.5)).state == TRACKING
    # half out of view, weak score, but its depth is still in the box: reported at the border
    d = m.step(0.2, A(inside=0.45))
    assert d.state == TRACKING and d.report_box
    d = m.step(0.1, A(inside=0.45, found=False, nearest=3.5))   # gone: only background there
    assert d.state == LOST and not d.report_box
    # the filter held inside the image (a target cut by the border has flat padding): a box
    # barely across the border with no target depth in it and a weak score is left too
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    d = m.step(0.1, A(inside=0.9, found=False, nearest=3.5))
    assert d.state == LOST and not d.report_box
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    assert m.step(0.1, A(found=False, nearest=3.5)).state == TRACKING   # inside: held, not left


def test_depth_conflict_freezes_then_reseeds(params):
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    n = params.occlusion.depth_reseed_frames
    ds = run(m, [(0.6, A(found=False, nearest=3.0))] * n)
    assert all(d.state == TRACKING and not d.update_model for d in ds)
    assert not any(d.reseed_depth for d in ds[:-1]) and ds[-1].reseed_depth


def test_confident_score_on_still_content_at_another_depth_is_no_target(params):
    """
    Check a filter confident on a box whose depth stood still, at a depth not the target's.

    Real piv2_cam2_walker (static camera, 2 fps): the filter, trained on two frames with the
    man's head at the bottom border, stayed confident on the empty corner he walked away from.
    Still content neither re-seeds the depth there nor holds the box against target_gone_s;
    LOST, it does not re-acquire at that depth; once the content moves it does. At 30 Hz the
    same confident score on moving content re-seeds (test_depth_conflict_freezes_then_reseeds).
    """
    o = params.occlusion
    gone_s, dt = o.target_gone_s, 0.5
    still = o.still_fraction
    m = OcclusionStateMachine(params)
    m.reset(stamp=0.0)
    for i in range(1, 4):
        assert m.step(0.6, A(), stamp=i * dt, unchanged=0.2).update_model
    seen, k = 3 * dt, 1
    corner = A(found=False, nearest=3.0)
    while k * dt < gone_s:
        d = m.step(0.6, corner, stamp=seen + k * dt, unchanged=still)
        assert d.state == TRACKING and not d.reseed_depth and not d.update_model
        k += 1
    d = m.step(0.6, corner, stamp=seen + k * dt, unchanged=still)
    assert d.state == LOST and d.reason == 'target depth gone from the box'
    for j in range(1, 2 * o.reacquire_frames):
        assert m.step(0.6, corner, stamp=seen + (k + j) * dt, unchanged=1.0).state == LOST
    ds = [m.step(0.6, corner, stamp=100.0 + j * dt, unchanged=0.5)
          for j in range(o.reacquire_frames)]
    assert all(d.state == LOST for d in ds[:-1])
    assert ds[-1].state == TRACKING and ds[-1].reseed_depth    # it moved: the target, re-seeded
    # slightly less of the box still than still_fraction: followed, re-seeded as before
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    ds = [m.step(0.6, corner, unchanged=0.99 * still) for _ in range(o.depth_reseed_frames)]
    assert all(d.state == TRACKING for d in ds) and ds[-1].reseed_depth


def test_weak_peak_at_another_depth_holds_position(params):
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    d = m.step(0.2, A(found=False, nearest=3.8))      # drifted onto the background
    assert d.state == TRACKING and d.report_box and not d.commit and not d.update_model
    d = m.step(0.2, A())                               # weak but on the target: follow it
    assert d.commit


def test_box_without_target_depth_is_lost_after_target_gone_s(params):
    """
    Check that a box showing only background for target_gone_s seconds is reported lost.

    At 4 Hz (stamps exact in binary) the target is seen for 10 frames, then only the background
    is in the box with a weak score: held and reported until ``target_gone_s`` after the last
    frame the target was seen, then LOST. A confident score at the other depth is no absence:
    it stays TRACKING (and re-seeds after depth_reseed_frames). Without a clock it never ages.
    """
    gone_s, dt = params.occlusion.target_gone_s, 0.25
    n = int(gone_s / dt)
    for score, lost in ((0.2, True), (0.6, False)):
        m = OcclusionStateMachine(params)
        for i in range(10):
            assert m.step(0.6, A(), stamp=i * dt).update_model
        ds = [m.step(score, A(found=False, nearest=3.8), stamp=(9 + k) * dt)
              for k in range(1, n + 1)]
        assert all(d.state == TRACKING and d.report_box for d in ds[:-1])
        if lost:
            assert ds[-1].state == LOST and not ds[-1].report_box
            assert ds[-1].reason == 'target depth gone from the box'
        else:
            assert ds[-1].state == TRACKING and ds[-1].report_box
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    assert all(d.state == TRACKING for d in run(m, [(0.2, A(found=False, nearest=3.8))] * 3 * n))


def test_target_never_confirmed_is_lost_and_not_reacquired_on_its_own_score(params):
    """
    Check a track whose box never showed the target after the first frame (no reference).

    Before any trained frame a score is its own reference (ratio 1): that is no confidence. The
    box held on the background at 2 fps is LOST after target_gone_s (real piv2_cam1_walker: the
    man left through a door), and the same score does not re-acquire it, at any depth.
    """
    gone_s, dt = params.occlusion.target_gone_s, 0.5
    m = OcclusionStateMachine(params)
    m.reset(stamp=10.0)
    k = 1
    while k * dt < gone_s:
        d = m.step(0.13, A(found=False, nearest=2.8), stamp=10.0 + k * dt)
        assert d.state == TRACKING and not d.update_model and not d.reseed_depth
        k += 1
    d = m.step(0.13, A(found=False, nearest=2.8), stamp=10.0 + k * dt)
    assert d.state == LOST and not d.report_box
    for j in range(2 * params.occlusion.reacquire_frames):
        d = m.step(0.13, A(found=False, nearest=2.8), stamp=10.0 + (k + 1 + j) * dt)
        assert d.state == LOST and not d.report_box
    assert m.step(0.13, A(evidence=False), stamp=100.0).state == LOST  # no depth: no resume
    assert m.step(0.13, A(), stamp=100.5).state == TRACKING          # its depth is back


def test_lost_target_with_changed_appearance_reacquired_at_its_depth(params):
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    run(m, [(0.05, A(p=1.0, found=False))] * (params.occlusion.lost_after_frames + 1))
    n = params.occlusion.reacquire_frames
    # weak score (the target turned while hidden) but its own depth is the nearest surface
    ds = run(m, [(0.2, A())] * n)
    assert all(d.state == LOST for d in ds[:-1])
    assert ds[-1].state == TRACKING and not ds[-1].reseed_depth
    # the same weak score on a candidate behind an occluder does not count
    m.reset()
    run(m, [(0.6, A())] * 10)
    run(m, [(0.05, A(p=1.0, found=False))] * (params.occlusion.lost_after_frames + 1))
    assert all(d.state == LOST for d in run(m, [(0.2, A(p=0.5))] * (2 * n)))


def test_non_finite_score_is_treated_as_zero(params):
    m = OcclusionStateMachine(params)
    run(m, [(0.6, A())] * 10)
    d = m.step(float('nan'), A(p=1.0, found=False))
    assert d.state == OCCLUDED


# ----------------------------------------------------------------------- depth-aided scale

def test_depth_scale_factor_is_inverse_depth():
    for z in (1.0, 1.5, 3.0, 4.0):
        assert depth_scale_factor(2.0, z) == pytest.approx(2.0 / z)
    assert depth_scale_factor(2.0, 20.0, min_factor=0.4) == 0.4
    assert depth_scale_factor(2.0, 0.5, max_factor=2.2) == 2.2
    assert depth_scale_factor(2.0, float('nan')) is None
    assert depth_scale_factor(2.0, 0.0) is None


def test_depth_scale_smoothing_converges_and_damps_noise():
    # geometric convergence in log space: after n steps log-error is (1 - a)^n of the start
    s = 1.0
    for _ in range(10):
        s = depth_scale_factor(2.0, 1.0, s, smoothing=0.5)
    assert s == pytest.approx(2.0, rel=1e-3)
    rng = np.random.default_rng(0)
    zs = 2.0 * np.exp(rng.normal(0, 0.05, 400))
    raw = [depth_scale_factor(2.0, z) for z in zs]
    s, smooth = 1.0, []
    for z in zs:
        s = depth_scale_factor(2.0, z, s, smoothing=0.3)
        smooth.append(s)
    assert np.std(np.log(smooth)) < 0.6 * np.std(np.log(raw))


def _depth_scale(params, mode, factor=1.2, n=3):
    ds = DepthScale(params.with_overrides({'depth_scale.mode': mode, 'ccot.scale_step': 1.02,
                                           'ccot.number_of_scales': n}))
    ds.set_reference(2.0, 1.0)
    ds.factor = factor
    return ds


def test_depth_scale_search_factors(params):
    unseeded = DepthScale(params.with_overrides({'depth_scale.mode': 'combine'}))
    assert unseeded.search_factors(1.0) is None          # no depth yet: C-COT's own scales
    assert _depth_scale(params, 'off').search_factors(1.0) is None
    assert _depth_scale(params, 'replace').search_factors(0.8) == [pytest.approx(1.5)]
    f = _depth_scale(params, 'combine').search_factors(1.0)
    assert f == pytest.approx([1.2 / 1.02, 1.2, 1.2 * 1.02])
    # an even number of scales: C-COT's pyramid (the extra factor above), re-centred
    f = _depth_scale(params, 'combine', n=4).search_factors(1.0)
    assert f == pytest.approx([1.2 / 1.02, 1.2, 1.2 * 1.02, 1.2 * 1.02 ** 2])


def test_depth_scale_mode_is_checked(params):
    with pytest.raises(ValueError, match='mode'):
        DepthScale(params.with_overrides({'depth_scale.mode': 'sometimes'}))


# ----------------------------------------------------------------------- re-detection

def test_hidden_time_slack_is_capped(params):
    r = ReDetector(params)
    assert r.depth_slack(1.0) == pytest.approx(params.occlusion.depth_drift_speed)
    assert r.depth_slack(1e6) == pytest.approx(params.occlusion.depth_drift_max)
    assert r.depth_slack(-3.0) == 0.0        # a stamp that jumped back: no slack


def test_redetection_tiles_cover_the_enlarged_area_in_turn(params):
    """
    Check that the re-detection tiles cover the enlarged area in turn.

    While hidden, every frame searches the last position, the predicted one and the next
    tiles_per_frame tiles; after enough frames every tile of the enlarged area was searched.
    """
    h = OcclusionHandler(params)
    h.initialize(frame_of(scene()), BOX)
    for i in range(5):
        step(h, frame_of(scene(seed=i), i / 30), BOX, 0.6)
    d = step(h, frame_of(occlude(scene(), 1.0, 1.0), 5 / 30), BOX, 0.05)
    assert d.state == OCCLUDED and d.search_factor == params.occlusion.occluded_search_factor
    ccot = SimpleNamespace(pos=box_center(BOX), scale=1.0, target_size=(100.0, 120.0))
    tiles = h.redetector.tiles(W, H, ccot.target_size, ccot.pos)
    k = params.redetection.tiles_per_frame
    seen = set()
    for i in range(math.ceil(len(tiles) / k)):
        plan = h.plan(frame_of(occlude(scene(), 1.0, 1.0), (6 + i) / 30), ccot)
        assert plan.centers[0] == ccot.pos and len(plan.centers) <= 2 + k
        assert plan.peaks == params.occlusion.peaks
        assert plan.scale_factors is None or len(plan.scale_factors) == 1   # one scale per tile
        seen.update(plan.centers[1:])
    assert set(tiles) <= seen
    step(h, frame_of(scene(), 1.0), BOX, 0.6)       # back: the normal search again
    assert h.plan(frame_of(scene(), 1.1), ccot).centers is None


@pytest.mark.parametrize('fps', [15.0, 20.0, 30.0])
def test_search_centre_is_predicted_every_frame_in_px_per_second(params, fps):
    """
    Check that the search centre is predicted every frame, in px/s.

    A target moving at a steady 600 px/s: the velocity is measured in px/s whatever the
    frame rate, the search centre of the next frame is its constant-velocity prediction, and
    extra samples along the motion appear once the predicted displacement is large against the
    search region (at most speed_search_max).
    """
    r = ReDetector(params)
    r.reset(0.0)
    tracked = Decision(state=TRACKING, report_box=True, commit=True, update_model=True,
                       redetect=False, search_factor=1.0, reference_score=1.0, reason='')
    speed, pos, size = 600.0, (20.0, 100.0), (40.0, 40.0)
    for i in range(1, 40):
        r.begin(i / fps, pos)
        new = (20.0 + speed * i / fps, 100.0)
        r.observe(tracked, new, i / fps)
        pos = new
    assert r.velocity[0] == pytest.approx(speed, rel=1e-3) and r.velocity[1] == 0.0
    r.begin(40 / fps, pos)
    centers = r.centers(10**5, 480, size)
    assert centers[0] == pytest.approx((pos[0] + speed / fps, pos[1]), abs=0.1)
    side = math.sqrt(size[0] * size[1]) * params.ccot.search_area_scale
    extra = min(int(2 * params.redetection.speed_search_gain * speed / fps
                    / (params.redetection.tile_spacing * side)),
                params.redetection.speed_search_max)
    assert len(centers) == 1 + extra
    if extra:
        assert centers[1][0] > centers[0][0] and centers[1][1] == centers[0][1]   # ahead first
    fast = ReDetector(params.with_overrides({'redetection.speed_search_gain': 100.0}))
    fast.reset(0.0)
    fast.velocity, fast.center_stamp = (speed, 0.0), 0.0
    fast.begin(1 / fps, (300.0, 100.0))
    assert len(fast.centers(640, 480, size)) == 1 + params.redetection.speed_search_max
    still = ReDetector(params.with_overrides({'redetection.predict_every_frame': False}))
    still.reset(0.0)
    still.velocity = (speed, 0.0)
    still.begin(1 / fps, pos)
    assert still.centers(640, 480, size) is None


# ----------------------------------------------------------------------- handler

def test_handler_tracks_depth_scale_and_freezes_on_occlusion(params):
    h = OcclusionHandler(params.with_overrides({'depth_scale.smoothing': 1.0,
                                                'depth_scale.mode': 'combine'}))
    h.initialize(frame_of(scene(target=2.0)), BOX, scale=1.0)
    for i, z in enumerate(np.linspace(2.0, 1.6, 9)):        # approaching: 50 mm per frame
        d = step(h, frame_of(scene(target=float(z), seed=i)), BOX, 0.6)
        assert d.state == TRACKING and d.update_model
    assert d.depth_scale == pytest.approx(2.0 / 1.6, rel=0.02)
    assert d.target_depth == pytest.approx(1.6, abs=0.02)
    plan = h.plan(frame_of(scene(target=1.6)), SimpleNamespace(pos=box_center(BOX), scale=1.0,
                                                               target_size=(100.0, 120.0)))
    assert plan.scale_factors == pytest.approx([1.25 / 1.02, 1.25, 1.25 * 1.02], rel=0.02)
    assert plan.centers is None
    d = step(h, frame_of(occlude(scene(target=1.6), 0.8, 1.0)), BOX, 0.1)
    assert d.state == OCCLUDED and not d.report_box and d.target_depth is None
    assert h.depth_model.depth == pytest.approx(1.6, abs=0.02)   # not learned from the occluder


def test_partly_visible_report_only_near_the_prediction(params):
    """
    Check that while OCCLUDED only a candidate near the prediction counts as partly visible.

    The target at BOX is fully covered; a surface at the target's depth elsewhere (a wall, the
    floor) that the weakened filter scores must not be reported as the target (the box then
    wandered off with it), while the same evidence at the target's place is. The score (1/3 of
    the reference) is above visible_score_ratio, below resume_score_ratio.
    """
    h = OcclusionHandler(params)
    h.initialize(frame_of(scene(target=2.0)), BOX, scale=1.0)
    for i in range(10):
        step(h, frame_of(scene(target=2.0, seed=i), (i + 1) / 30), BOX, 0.6)
    hidden = occlude(scene(target=2.0), 1.0, 1.0)
    assert step(h, frame_of(hidden, 11 / 30), BOX, 0.1).state == OCCLUDED
    far = (180, 10, 100, 120)                     # one target side right of and above BOX
    look_alike = hidden.copy()
    look_alike[far[1]:far[1] + far[3], far[0]:far[0] + far[2]] = 2.0
    tracker_at = SimpleNamespace(pos=box_center(BOX), scale=1.0, target_size=(100.0, 120.0))

    def judge_at(box, depth, stamp):
        h.plan(frame_of(depth, stamp), tracker_at)
        det = Detection(center=box_center(box), size=(100.0, 120.0), scale=1.0, score=0.2,
                        response=np.zeros((1, 1)))
        return h.judge(frame_of(depth, stamp), det)[1]
    d = judge_at(far, look_alike, 12 / 30)
    assert d.assessment.target_found                  # the depth alone would accept it
    assert d.state == OCCLUDED and not d.report_box and not d.commit
    partly = occlude(scene(target=2.0), 1.0, 0.5)     # half of the target uncovered at BOX
    d = judge_at(BOX, partly, 13 / 30)
    assert d.state == OCCLUDED and d.report_box and d.commit


@pytest.mark.parametrize('hidden_s', [1 / 30, 1.5])
def test_target_back_at_another_depth_after_a_gap(params, hidden_s):
    """
    Check that a target hidden for a while may come back at another depth.

    Hidden for a while, the target may come back 0.3 m farther: the depth match widens with
    the time since it was last seen and, once re-detected, the model adopts the new depth; a
    frame later it would not be recognised at the new depth.
    """
    h = OcclusionHandler(params)
    h.initialize(frame_of(scene(target=2.0)), BOX, scale=1.0)
    for i in range(10):
        step(h, frame_of(scene(target=2.0, seed=i), (i + 1) / 30), BOX, 0.6)
    seen = 10 / 30
    d = step(h, frame_of(occlude(scene(target=2.0), 0.8, 1.0), seen + 1 / 30), BOX, 0.1)
    assert d.state == OCCLUDED
    d = step(h, frame_of(scene(target=2.25, seed=11), seen + hidden_s), BOX, 0.6)
    if hidden_s < 0.1:
        assert d.state == OCCLUDED and not d.report_box
        assert h.depth_model.depth == pytest.approx(2.0, abs=0.02)
        return
    assert d.state == TRACKING and d.target_depth == pytest.approx(2.25, abs=0.03)
    assert h.depth_model.depth == pytest.approx(2.25, abs=0.03) and h.depth_model.velocity == 0
    d = step(h, frame_of(scene(target=2.25, seed=12), seen + hidden_s + 1 / 30), BOX, 0.6)
    assert h.redetector.slack == 0.0                 # seen again: no slack
    assert d.state == TRACKING and d.update_model and d.assessment.consistent


def test_handler_reports_a_target_gone_on_the_frames_stamps(params):
    """Check that the frames' stamps, not their count, time a box left on the background."""
    gone_s = params.occlusion.target_gone_s
    h = OcclusionHandler(params)
    h.initialize(frame_of(scene(target=2.0), stamp=5.0), BOX, scale=1.0)
    assert step(h, frame_of(scene(target=2.0, seed=1), 5.5), BOX, 0.6).update_model
    background = scene(target=4.0, seed=2)            # the target walked out of the box
    d = step(h, frame_of(background, 5.5 + gone_s / 2), BOX, 0.2)
    assert d.state == TRACKING and d.report_box and not d.update_model
    d = step(h, frame_of(background, 5.5 + gone_s), BOX, 0.2)
    assert d.state == LOST and not d.report_box


@pytest.mark.parametrize('moving', [False, True])
def test_handler_tells_still_background_from_a_target_at_a_new_depth(params, moving):
    """
    Check the handler on a box at another depth with a confident score, at 4 Hz.

    The same background frame after frame (a static camera on the emptied box): LOST
    target_gone_s after the frame the target left the box. A surface whose depth changes from
    frame to frame by more than the noise (a target walking away in the box): followed and
    re-seeded after depth_reseed_frames.
    """
    o = params.occlusion
    dt = 0.25
    h = OcclusionHandler(params)
    h.initialize(frame_of(scene(target=2.0), stamp=0.0), BOX, scale=1.0)
    for i in range(1, 4):
        assert step(h, frame_of(scene(target=2.0, seed=i), i * dt), BOX, 0.6).update_model
    ds = []
    for k in range(1, o.depth_reseed_frames + 1):
        z = 3.0 + (0.2 * k if moving else 0.0)
        ds.append(step(h, frame_of(scene(target=z, seed=10 + k), (3 + k) * dt), BOX, 0.6))
    if moving:
        assert all(d.state == TRACKING and d.report_box for d in ds)
        assert ds[-1].reseed_depth
    else:
        # the target was last seen leaving the box (its depth moved there on the first frame)
        n = int(o.target_gone_s / dt)
        assert all(d.state == TRACKING and not d.reseed_depth for d in ds[:n])
        assert ds[n].state == LOST and not ds[n].report_box


def test_depth_followed_across_frames_a_busy_node_skipped(params):
    """
    A target receding with acceleration, then a 0.4 s gap (the node dropped frames).

    The constant-velocity prediction falls short of the accelerating target; the tolerance
    widens with the time since the stored depth (depth_drift_speed), so it is still the target.
    """
    h = OcclusionHandler(params)
    h.initialize(frame_of(scene(target=2.0)), BOX, scale=1.0)
    z = lambda t: 2.0 + 0.8 * t * t   # noqa: E731  (m; 1.6 m/s^2)
    for i in range(1, 11):
        d = step(h, frame_of(scene(target=z(i / 30), seed=i), i / 30), BOX, 0.6)
        assert d.state == TRACKING and d.update_model
    t = 10 / 30 + 0.4
    d = step(h, frame_of(scene(target=z(t), seed=11), t), BOX, 0.6)
    assert d.state == TRACKING and d.assessment.consistent
    assert h.depth_model.depth == pytest.approx(z(t), abs=0.03)


def test_handler_seeds_depth_late_and_disabled_mode(params):
    h = OcclusionHandler(params)
    h.initialize(frame_of(np.full((H, W), np.nan, np.float32)), BOX, scale=1.0)
    assert not h.depth_model.has_depth
    d = step(h, frame_of(scene()), BOX, 0.6, scale=1.3)
    assert h.depth_model.depth == pytest.approx(2.0, abs=0.02)
    assert d.depth_scale == pytest.approx(1.3)          # reference taken at the seeding frame
    off = OcclusionHandler(params.with_overrides({'occlusion.enabled': False,
                                                  'depth_scale.mode': 'off'}))
    off.initialize(frame_of(scene()), BOX)
    d = step(off, frame_of(occlude(scene(), 1.0, 1.0)), BOX, 0.01)
    assert d.state == TRACKING and d.report_box and d.update_model and d.assessment is None


def test_generated_full_occlusion_is_flagged(params):
    """
    Depth model + state machine on the generator's exact boxes and Kinect-like depth.

    The candidate box is the ground truth while visible and the last visible box while the
    target is hidden (the tracker holds its position); the score proxy is proportional to the
    visible part of the target.
    """
    from mmdff_ros.eval.generator import generate_sequence
    seq = generate_sequence('full_occlusion', n_frames=40, seed=0, size=(256, 192))
    h = OcclusionHandler(params)
    box = seq.boxes[0]
    h.initialize(seq.frames[0], box)
    decisions = []
    for frame, gt, vis in zip(seq.frames[1:], seq.boxes[1:], seq.visible_fraction[1:]):
        box = gt if gt is not None else box
        decisions.append(step(h, frame, box, 0.6 * vis))
    gts = seq.boxes[1:]
    absent = [gt is None for gt in gts]
    assert sum(absent) >= 6
    # every fully occluded frame: no box, no training, state OCCLUDED (or LOST)
    assert all(not d.report_box and not d.update_model and d.state != TRACKING
               for d, a in zip(decisions, absent) if a)
    # visible frames are reported, apart from at most 2 frames with the target barely visible
    missed = [i for i, (d, a) in enumerate(zip(decisions, absent)) if not a and not d.report_box]
    assert len(missed) <= 2
    assert decisions[-1].state == TRACKING and decisions[-1].update_model
    # the stored depth never followed the occluder (panel at 1.4 m, target at ~2.2 m)
    assert all(d.assessment.target_depth > 1.9 for d in decisions)


def test_generated_partial_occlusion_keeps_reporting_the_target(params):
    """A similar box crossing in front covers up to ~64% of the target: never reported absent."""
    from mmdff_ros.eval.generator import generate_sequence
    seq = generate_sequence('partial_occlusion', n_frames=40, seed=0, size=(160, 120))
    assert all(b is not None for b in seq.boxes) and min(seq.visible_fraction) < 0.5
    h = OcclusionHandler(params)
    h.initialize(seq.frames[0], seq.boxes[0])
    decisions = [step(h, f, b, 0.6 * v) for f, b, v
                 in zip(seq.frames[1:], seq.boxes[1:], seq.visible_fraction[1:])]
    assert all(d.report_box for d in decisions)
    # training is frozen while the crossing box covers much of the target
    covered = [d for d, v in zip(decisions, seq.visible_fraction[1:]) if v < 0.5]
    assert covered and not any(d.update_model for d in covered)
    assert decisions[-1].state == TRACKING and decisions[-1].update_model


def test_real_sr300_depth_stable_then_synthetic_occluder(params):
    """
    Check real SR300 depth: no false occlusion, then a synthetic occluder is detected.

    Real RealSense SR300 frames (holes, edge noise, a moving gantry camera), fixed box on the
    castle tower: no false occlusion; a pasted near occluder over 60% of it is detected.
    """
    files = castel_depth_files()
    box = (250, 100, 120, 140)
    h = OcclusionHandler(params)
    h.initialize(frame_of(read_visp_depth(files[0])), box)
    assert h.depth_model.depth == pytest.approx(0.25, abs=0.02)
    for f in files[1:]:
        d = step(h, frame_of(read_visp_depth(f)), box, 0.6)
        assert d.state == TRACKING and d.update_model and d.assessment.occluder_fraction < 0.1
    depth = read_visp_depth(files[-1])
    x, y, w, hh = box
    depth[:, :x + int(0.6 * w)] = 0.15 + np.random.default_rng(0).normal(
        0, 0.002, (480, x + int(0.6 * w)))
    d = step(h, frame_of(depth), box, 0.1)
    assert d.assessment.occluder_fraction == pytest.approx(0.6, abs=0.08)
    assert d.state == OCCLUDED and not d.update_model
