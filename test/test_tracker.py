# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""The tracker API (initialize / track) on generated sequences with exact ground truth."""
from fakes import FakeFeatures
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.eval.metrics import iou
from mmdff_ros.frame import clip_box, Frame, IDLE, InputError, LOST, OCCLUDED, Tracker, TRACKING
from mmdff_ros.params import load_params
from mmdff_ros.tracker import MMDFFTracker, TrackerError
import numpy as np
import pytest

SIZE = (320, 240)


def run(tracker, seq, until=None):
    """Initialise on the first box, track the frames after it (up to frame ``until``)."""
    first = next(i for i, b in enumerate(seq.boxes) if b is not None)
    tracker.initialize(seq.frames[first], seq.boxes[first])
    return first, [tracker.track(f) for f in seq.frames[first + 1:until]]


def success_rate(results, seq):
    """Return the success rate (IoU > 0.5) of ``run``'s results on ``seq`` (first box at 0)."""
    return np.mean([r.box is not None and g is not None and iou(r.box, g) > 0.5
                    for r, g in zip(results, seq.boxes[1:])])


def fake_tracker(**overrides):
    return MMDFFTracker(load_params(overrides), feature_model=FakeFeatures())


@pytest.fixture(scope='module')
def translation():
    return generate_sequence('translation', n_frames=40, seed=1, size=SIZE)


@pytest.fixture(scope='module')
def occlusion():
    return generate_sequence('full_occlusion', n_frames=100, seed=0, size=SIZE)


def test_follows_a_moving_target(translation):
    first, results = run(fake_tracker(), translation)
    gt = translation.boxes[first + 1:]
    ious = [iou(r.box, g) if r.box is not None and g is not None else 0.0
            for r, g in zip(results, gt)]
    assert np.mean(ious) > 0.6
    # A tracker that stays put fails this: the target moves far more than its size.
    still = [iou(translation.boxes[first], g) for g in gt if g is not None]
    assert np.mean(still) < 0.5
    assert all(r.state == TRACKING for r in results[:10])
    assert {'ccot_detect', 'ccot_update', 'total'} <= set(results[-1].timings)


def test_reports_absent_while_fully_occluded_and_recovers(occlusion):
    first, results = run(fake_tracker(), occlusion)
    gt = occlusion.boxes[first + 1:]
    hidden = [i for i, g in enumerate(gt) if g is None]
    assert hidden, 'the generated sequence must contain a full occlusion'
    absent = [results[i].box is None for i in hidden]
    assert np.mean(absent) >= 0.6
    assert any(results[i].state in (OCCLUDED, LOST) for i in hidden)
    after = [i for i in range(hidden[-1] + 1, len(gt)) if gt[i] is not None]
    recovered = [results[i].box is not None and iou(results[i].box, gt[i]) > 0.5 for i in after]
    assert len(after) >= 10 and np.mean(recovered[-10:]) >= 0.7


def test_segmented_box_is_the_filter_box_while_occluded(occlusion):
    """
    Check that an occluded target is reported with C-COT's box, not the segment's shape.

    The occluder narrows the segment while it slides over the target: that shape, carried on,
    stayed narrow after the occlusion (distractor_crossing: 81 % SR instead of 89 %).
    """
    tracker = fake_tracker(**{'segmentation.enabled': True})
    tracker.initialize(occlusion.frames[0], occlusion.boxes[0])
    hidden = 0
    for frame in occlusion.frames[1:]:
        result = tracker.track(frame)
        if result.state != TRACKING and result.box is not None:
            hidden += 1
            assert result.box == clip_box(tracker.ccot.box, frame.width, frame.height)
    assert hidden >= 3


def test_plain_ccot_without_occlusion_handling_never_reports_absent(occlusion):
    _, results = run(fake_tracker(**{'occlusion.enabled': False}), occlusion)
    assert all(r.box is not None and r.state == TRACKING for r in results)


def test_one_frame_plans_then_judges(occlusion):
    """
    Check that track() asks the occlusion package exactly twice per frame.

    It plans then judges, also while the target is hidden.
    """
    tracker = fake_tracker()
    handler, calls = tracker.occlusion, []

    class Recorder:

        def __getattr__(self, name):
            calls.append(name)
            return getattr(handler, name)
    tracker.initialize(occlusion.frames[0], occlusion.boxes[0])
    tracker.occlusion = Recorder()
    states = []
    for frame in occlusion.frames[1:]:
        calls.clear()
        states.append(tracker.track(frame).state)
        assert calls == ['plan', 'judge']
    assert OCCLUDED in states or LOST in states


def test_the_early_result_comes_before_the_update_and_equals_the_returned_one(occlusion):
    tracker, plain = fake_tracker(), fake_tracker()
    for t in (tracker, plain):
        t.initialize(occlusion.frames[0], occlusion.boxes[0])
    update, order = tracker.ccot.update, []

    def recorded(*args):
        order.append('update')
        return update(*args)
    tracker.ccot.update = recorded
    updates = 0
    for frame in occlusion.frames[1:]:
        order.clear()
        result = tracker.track(frame, early=order.append)
        same = plain.track(frame)   # the same frames without ``early``
        early, after = order[0], order[1:]
        assert after in ([], ['update'])   # the result first, then (if any) the update
        updates += len(after)
        assert (early.box, early.score, early.state) == (result.box, result.score, result.state)
        assert (result.box, result.score, result.state) == (same.box, same.score, same.state)
        assert 'ccot_update' not in early.timings
        assert ('ccot_update' in result.timings) == bool(after)
    assert updates > 50   # trained on most frames (not while the target was hidden)


def test_api_order_and_bad_input(translation):
    tracker = fake_tracker()
    frame = translation.frames[0]
    assert tracker.state == IDLE
    with pytest.raises(TrackerError):
        tracker.track(frame)
    for bad in ([0, 0, 1, 1], [-5, 0, 20, 20], [300, 200, 50, 50], [np.nan, 0, 10, 10], 'box'):
        with pytest.raises(InputError):
            tracker.initialize(frame, bad)
    tracker.initialize(frame, translation.boxes[0])
    small = Frame(frame.color[:100, :100].copy(), frame.depth[:100, :100].copy(), frame.intrinsics)
    with pytest.raises(InputError, match='differs'):
        tracker.track(small)
    assert tracker.track(translation.frames[1]).box is not None  # still usable after a bad frame
    tracker.reset()
    assert tracker.state == IDLE


def test_debug_panels_only_on_request(translation):
    tracker = fake_tracker()
    tracker.initialize(translation.frames[0], translation.boxes[0])
    assert tracker.track(translation.frames[1]).debug is None
    tracker.debug = True
    debug = tracker.track(translation.frames[2]).debug
    assert debug['response'].ndim == 2 and debug['features'].dtype == np.uint8


def test_real_mmdff_features_track_the_target(translation):
    """The default tracker (MMDFF four-stream features, real weights) on a short sequence."""
    tracker = MMDFFTracker(load_params())
    assert isinstance(tracker, Tracker)
    first, results = run(tracker, translation)
    gt = translation.boxes[first + 1:]
    ious = [iou(r.box, g) if r.box is not None and g is not None else 0.0
            for r, g in zip(results, gt)]
    assert np.mean(ious) > 0.6
    assert {'flow', 'hha', 'streams', 'fusion', 'ccot_detect'} <= set(results[-1].timings)


def test_redetection_search_follows_the_last_motion(translation):
    """While re-detecting, samples cover the last position and where the last velocity leads."""
    tracker = fake_tracker(**{'redetection.motion_prediction_frames': 3})
    first, results = run(tracker, translation)
    redetector = tracker.occlusion.redetector
    vx, vy = redetector.velocity   # px/s
    gt = translation.boxes[-11:]
    dt = translation.frames[1].stamp - translation.frames[0].stamp
    recent_v = (gt[-1][0] + gt[-1][2] / 2 - gt[0][0] - gt[0][2] / 2) / (10 * dt)  # GT px/s
    assert abs(recent_v) * dt > 0.5 and vx * recent_v > 0
    assert abs(recent_v) / 3 < abs(vx) < 3 * abs(recent_v)
    redetector.search_factor, redetector.hidden_frames = 2.0, 10
    x, y = tracker.ccot.pos
    last = translation.frames[-1]
    later = Frame(last.color, last.depth, last.intrinsics, last.stamp + dt)
    redetector.center_stamp = last.stamp - 9 * dt   # the position is ten frames old
    plan = tracker.occlusion.plan(later, tracker.ccot)
    centers = plan.centers
    w, h = last.width, last.height
    predicted = (min(max(x + 3 * dt * vx, 0), w - 1), min(max(y + 3 * dt * vy, 0), h - 1))
    assert centers[0] == (x, y) and centers[1] == pytest.approx(predicted)  # capped at 3 frames
    assert len(centers) == 2 + tracker.params.redetection.tiles_per_frame


def test_real_sr300_frames_hold_the_target():
    """
    Check that the tracker holds the target on real SR300 frames.

    Real RealSense SR300 frames (ViSP castel, slowly moving camera): the tracker stays on the
    round plate of the tower, whose centre in image_0029 is at (520, 152) (checked by eye).
    """
    from visp import castel_frames
    frames = castel_frames()
    tracker = MMDFFTracker()
    tracker.initialize(frames[0], (460, 110, 90, 90))
    results = [tracker.track(f) for f in frames[1:]]
    assert all(r.box is not None and r.state == TRACKING for r in results)
    x, y, w, h = results[-1].box
    assert abs(x + w / 2 - 520) < 8 and abs(y + h / 2 - 152) < 8
    assert abs(460 + 90 / 2 - 520) > 8  # a tracker that stays put fails
    # The box stays square (the object is rigid): with the segmentation (on by default) the
    # plate's sparse SR300 depth (7-25 % of the box measured) gives no segment; a segment of
    # the few measured pixels narrowed the box to 36 x 103.
    assert tracker.segmenter is not None
    assert all(80 <= r.box[2] <= 100 and 80 <= r.box[3] <= 100 for r in results)


@pytest.fixture(scope='module')
def table_tops():
    return {seed: generate_sequence('table_top', n_frames=30, seed=seed, size=SIZE)
            for seed in (0, 1, 2)}


def test_a_rigid_object_on_a_table_keeps_the_filter_box(table_tops):
    """
    Check that a box standing on a table among others is reported with the filter's box.

    Hand-held camera looking down at 35-45 deg: the table top surrounds the box's base at its
    depth, neighbours stand 3-6 cm away, a notebook lies in front. The target is decided rigid
    and its reported box is exactly the one of the segmentation off, on every frame. The
    control: taken for non-rigid (rigid_tolerance 0) the same tracker reports the segment's
    box, which differs on most frames, so the equality is the rigidity decision's doing. The
    box follows the target (the camera's sway moves it some 30 px and scales it ~15 %): mean
    IoU above 0.85, which a box standing still does not reach. Measured (seeds 0, 1, 2): mean
    IoU 0.934, 0.936, 0.943; a still box 0.697, 0.778, 0.575; non-rigid boxes differ on 28,
    28, 28 of 29 frames. Without the support planes the boxes are the same (still decided
    rigid): the planes' cut is shown in test_segmentation's table-top test, not here.
    """
    def mean_iou(boxes, seq):
        return np.mean([iou(b, g) for b, g in zip(boxes, seq.boxes[1:])])

    for seed, seq in table_tops.items():
        boxes = [r.box for r in run(fake_tracker(), seq)[1]]
        off = [r.box for r in run(fake_tracker(**{'segmentation.enabled': False}), seq)[1]]
        nonrigid = run(fake_tracker(**{'segmentation.rigid_tolerance': 0.0}), seq)[1]
        assert boxes == off, seed
        assert sum(a != r.box for a, r in zip(boxes, nonrigid)) > len(boxes) / 2, seed
        still = [seq.boxes[0]] * len(boxes)
        assert mean_iou(boxes, seq) > 0.85 > mean_iou(still, seq), seed


def test_a_rigid_targets_segmentation_waits_until_its_result_is_out(table_tops):
    """
    Check that a rigid target's segment is searched after ``early`` (before while undecided).

    Once the target is decided rigid its reported box is C-COT's: its segment then only teaches
    the colours and the rigidity.
    """
    seq = table_tops[0]
    tracker = fake_tracker()
    tracker.initialize(seq.frames[0], seq.boxes[0])
    segment, order = tracker.segmenter.segment, []

    def recorded(*args, **kwargs):
        order.append('segment')
        return segment(*args, **kwargs)
    tracker.segmenter.segment = recorded
    after = before = 0
    for frame in seq.frames[1:]:
        order.clear()
        rigid = tracker._rigidity is not None and tracker._rigidity.rigid
        tracker.track(frame, early=lambda result: order.append('early'))
        assert 'segment' in order, order   # the target's depth is found on every frame
        if rigid:
            assert order[0] == 'early', order
            after += 1
        else:
            assert order[-1] == 'early', order
            before += 1
    assert after >= 15 and before >= 5, (after, before)   # rigid_frames: 10


def test_clip_box_keeps_the_part_inside_the_image():
    assert clip_box((10, 20, 30, 40), 320, 240) == (10, 20, 30, 40)
    assert clip_box((300, -10, 40, 30), 320, 240) == (300, 0, 20, 20)
    assert clip_box((319.5, 0, 40, 30), 320, 240) is None   # under a pixel inside
    assert clip_box((-50, -50, 20, 20), 320, 240) is None


def test_a_side_carried_on_the_border_without_a_segment_follows_the_filter_off_it():
    """
    Check the carried shape's border pin against the filter's distance from the border.

    A 100 x 200 px box on the right border of a 640 x 480 image. Carried as it is, that side
    stays at the border however far the filter moves (a person cut by it); with a border reach
    of 0.3 it stays only while the filter's box lies within 30 px of it, beyond which the box
    keeps its own size and follows the filter. The other sides never stick.
    """
    from types import SimpleNamespace
    from mmdff_ros.tracker import _BoxShape
    ccot = SimpleNamespace(pos=(590.0, 200.0), scale=1.0, image_size=(480, 640))
    shape = _BoxShape.of((540.0, 100.0, 100.0, 200.0), ccot)
    assert shape.border == (False, False, True, False)
    ccot.pos = (560.0, 200.0)                      # 30 px off the border: still cut by it
    assert shape.carried(ccot, border_reach=0.3) == (510.0, 100.0, 130.0, 200.0)
    ccot.pos = (500.0, 220.0)                      # 90 px off: the filter left the border
    assert shape.carried(ccot, border_reach=0.3) == (450.0, 120.0, 100.0, 200.0)
    assert shape.carried(ccot) == (450.0, 120.0, 190.0, 200.0)
    bottom = _BoxShape.of((100.0, 300.0, 100.0, 180.0), SimpleNamespace(
        pos=(150.0, 390.0), scale=2.0, image_size=(480, 640)))
    ccot = SimpleNamespace(pos=(150.0, 370.0), scale=2.0, image_size=(480, 640))
    assert bottom.carried(ccot, border_reach=0.3) == (100.0, 280.0, 100.0, 200.0)
    ccot.pos = (150.0, 300.0)                      # 70 px above the border: more than 0.3 x 180
    assert bottom.carried(ccot, border_reach=0.3) == (100.0, 210.0, 100.0, 180.0)


@pytest.mark.parametrize('pos, expected', [
    ((700.0, 199.5), (639.0, 100.0, 1.0, 200.0)),    # right side pinned, the filter beyond it
    ((-60.0, 199.5), (0.0, 100.0, 1.0, 200.0)),      # left side pinned, the filter beyond it
])
def test_a_box_carried_past_the_border_it_is_pinned_to_keeps_a_pixel_in_view(pos, expected):
    """A target leaving the view: its box, pinned to the border, never gets a negative width."""
    from types import SimpleNamespace
    from mmdff_ros.tracker import _BoxShape
    x = 540.0 if pos[0] > 320 else 0.0
    ccot = SimpleNamespace(pos=(x + 49.5, 199.5), scale=1.0, image_size=(480, 640))
    shape = _BoxShape.of((x, 100.0, 100.0, 200.0), ccot)
    ccot.pos = pos
    box = shape.carried(ccot)
    assert box == pytest.approx(expected)
    assert box[2] > 0 and box[3] > 0


def _lookalike_frames():
    """
    Frame 0: a textured target at 2.0 m on a 3.0 m background.

    Frame 1: the target (changed) 35 px left of where it was, and an exact copy of its first
    appearance 35 px right at 1.4 m: the copy scores higher, only its depth tells it apart.
    """
    rng = np.random.default_rng(3)
    h, w = 240, 320

    def background():   # faint, a new one each frame: only the target's own texture matches
        blocks = (100 + rng.random((h // 8, w // 8, 3)) * 30).astype(np.uint8)
        return np.ascontiguousarray(np.kron(blocks, np.ones((8, 8, 1), np.uint8)))
    texture = np.kron((rng.random((5, 5, 3)) * 255).astype(np.uint8), np.ones((8, 8, 1), np.uint8))
    depth = np.full((h, w), 3.0, np.float32)
    first = background()
    first[100:140, 100:140] = texture
    d0 = depth.copy()
    d0[100:140, 100:140] = 2.0
    second = background()
    changed = np.clip(texture.astype(int) + rng.normal(0, 40, texture.shape), 0, 255)
    second[100:140, 65:105] = changed.astype(np.uint8)
    second[100:140, 135:175] = texture
    d1 = depth.copy()
    d1[100:140, 65:105] = 2.0
    d1[100:140, 135:175] = 1.4
    K = generate_sequence('translation', n_frames=1, size=(w, h)).frames[0].intrinsics
    return Frame(first, d0, K, 0.0), Frame(second, d1, K, 1 / 30), (100, 100, 40, 40)


@pytest.mark.parametrize('peaks', [1, 3])
def test_response_peaks_are_ranked_by_depth(peaks):
    """
    Check that response peaks are ranked by depth.

    With several peaks per response the tracker takes the lower one at the target's depth
    over a look-alike's higher one at another depth; with the maximum alone it takes the copy.
    """
    first, second, box = _lookalike_frames()
    tracker = fake_tracker(**{'occlusion.peaks': peaks})
    tracker.initialize(first, box)
    result = tracker.track(second)
    on = (65, 100, 40, 40) if peaks > 1 else (135, 100, 40, 40)
    assert result.box is not None and iou(result.box, on) > 0.7, result
    if peaks > 1:
        assert result.target_depth == pytest.approx(2.0, abs=0.05)


# ----------------------------------------------------------------------- depth segmentation

def test_segmentation_off_reports_the_filter_box_and_never_moves_the_filter(translation):
    """
    Check that the segmentation changes only the reported box, never the filter.

    Frame by frame, side by side: with segmentation.enabled false the reported box is C-COT's
    (clipped), as without the segmentation; switched on, it changes only the reported box:
    C-COT's position, scale, score and the state are the same on every frame (the target taken
    for non-rigid: a rigid one's reported box is C-COT's too).
    """
    off = fake_tracker(**{'segmentation.enabled': False})
    on = fake_tracker(**{'segmentation.enabled': True, 'segmentation.rigid_tolerance': 0.0})
    for t in (off, on):
        t.initialize(translation.frames[0], translation.boxes[0])
    differs = 0
    for frame in translation.frames[1:]:
        a, b = off.track(frame), on.track(frame)
        assert a.box == clip_box(off.ccot.box, frame.width, frame.height)
        assert 'segmentation' not in a.timings and 'segmentation' in b.timings
        assert on.ccot.pos == off.ccot.pos and on.ccot.scale == off.ccot.scale
        assert (a.score, a.state, a.target_depth) == (b.score, b.state, b.target_depth)
        differs += a.box != b.box
    assert differs > 0   # the segmentation did act on the reported box


# The people scenes are random (paths, clothes, build): the segmentation is judged on several.
PEOPLE_SEEDS = (0, 1, 2)


@pytest.fixture(scope='module')
def turning():
    return [generate_sequence('person_turning', n_frames=40, seed=s, size=SIZE)
            for s in PEOPLE_SEEDS]


def test_depth_segmented_box_follows_a_turning_person(turning):
    """
    Check that the depth-segmented box follows a turning person, on each of the seeds.

    A person turning and walking under the high camera: the box's aspect ratio changes by
    far more than a uniform-scale box can follow. With the segmentation the reported box
    follows it (mean IoU over the aspect-changing frames); the filter's box alone does not.
    Measured (seeds 0, 1, 2): segmented 0.80, 0.83, 0.80; uniform 0.54, 0.57, 0.56.
    """
    for seed, seq in zip(PEOPLE_SEEDS, turning):
        gt = seq.boxes
        ar0 = gt[0][2] / gt[0][3]
        changing = [i for i, g in enumerate(gt[1:], 1)
                    if g is not None and max(g[2] / g[3] / ar0, ar0 * g[3] / g[2]) > 1.3]
        assert len(changing) >= 5, f'seed {seed}: the scene must change the aspect ratio'

        def aspect_iou(tracker):
            _, results = run(tracker, seq, until=changing[-1] + 1)
            return np.mean([iou(results[i - 1].box, gt[i]) if results[i - 1].box is not None
                            else 0.0 for i in changing])
        uniform = aspect_iou(fake_tracker(**{'segmentation.enabled': False}))
        segmented = aspect_iou(fake_tracker(**{'segmentation.enabled': True}))
        assert segmented > 0.7 > uniform, (seed, segmented, uniform)


def test_people_near_a_high_camera_are_followed_by_their_segment():
    """
    Check that the segmented box follows people near a high camera at 6 fps (three seeds).

    Entering at the bottom-left edge seen from behind, walking away, across, back and away
    among others in the same dark clothes; box centres move 40-80 px per frame. The filter's
    uniform box (segmentation off) keeps the head-and-shoulders shape of the first frame and
    fails on every seed; the segmented box follows the person (success rate).
    """
    def sr(tracker, seq):
        return success_rate(run(tracker, seq)[1], seq)
    segmented, uniform = [], []
    for seed in (0, 1, 2):
        seq = generate_sequence('people_near_camera', n_frames=40, seed=seed, size=SIZE)
        segmented.append(sr(fake_tracker(), seq))
        uniform.append(sr(fake_tracker(**{'segmentation.enabled': False}), seq))
    # measured: 0.87, 0.95, 0.92 against 0.03, 0.03, 0.03
    assert min(segmented) >= 0.8 and max(uniform) < 0.1, (segmented, uniform)


@pytest.mark.parametrize('seed', [
    1, 17,
    pytest.param(9, marks=pytest.mark.xfail(strict=True, reason=(
        'measured SR 0.769 < 0.8 (replicate 0.179): the default misses frames 2-3 and '
        '14-20'))),
    pytest.param(14, marks=pytest.mark.xfail(strict=True, reason=(
        'measured SR 0.769 < 0.8 (replicate 0.026): the default misses frames 2-3 and '
        '11-17'))),
])
def test_a_person_entering_cut_by_the_border_is_not_lost_to_it(seed):
    """
    Check that a person entering cut by the image border is followed (the shipped tracker).

    people_near_camera at 640x480 (the size of ``real-failures``, where the change was
    measured): the first box touches the left border. With C-COT's replicated border
    (``ccot.outside_features: replicate``) the filter learns the streaks beyond it and slides
    into the corner; with ``mean_if_cut`` (the default) the cells beyond the border take the
    sample's mean while the box crosses it. Seeds 1, 9, 14, 17: the ones replicate lost when
    the change was made. Followed: success rate >= 0.8, the people test's bound; the control
    (replicate) fails it. Measured, default / replicate: seed 1 0.872 / 0.026, 9 0.769 /
    0.179, 14 0.769 / 0.026, 17 0.949 / 0.795 (one frame under the bound: replicate no longer
    slides into the corner on 17). At 320x240 the control hardly slides (1: 0.872 / 0.744).
    """
    seq = generate_sequence('people_near_camera', n_frames=40, seed=seed, size=(640, 480))
    assert seq.boxes[0][0] == 0.0   # enters cut by the left border
    flat = success_rate(run(MMDFFTracker(load_params()), seq)[1], seq)
    replicated = success_rate(run(MMDFFTracker(load_params(
        {'ccot.outside_features': 'replicate'})), seq)[1], seq)
    assert flat >= 0.8 > replicated, (seed, flat, replicated)


class _RelearntShape(MMDFFTracker):
    """The tracker before the fix: a resumed track's shape relearnt from C-COT's box."""

    _clean_shape = property(lambda self: None, lambda self, shape: None)


def _resumed(results):
    """Return the indices of the results tracked again after a frame not tracked."""
    lost = np.cumsum([r.state != TRACKING for r in results]) > 0
    return [i for i, r in enumerate(results) if lost[i] and r.state == TRACKING]


@pytest.mark.parametrize('seed, size', [(18, (640, 480)), (19, (640, 480)), (9, SIZE)])
def test_a_person_tracked_again_after_a_loss_gets_back_its_shape(seed, size):
    """
    Check that a person's box regains the person's shape once it is tracked again.

    people_near_camera, the shipped tracker: the person is lost for a few frames behind
    another. While hidden the box is C-COT's, sized on the first frame's head and shoulders;
    relearnt from that box, the segment was cut at the neck, frame after frame. Now the
    person's last unoccluded shape is taken back when the track resumes: the frames tracked
    after the loss are followed (success rate >= 0.8, the people tests' bound), which the
    control, the tracker relearning from C-COT's box, fails. The seeds on which it loses the
    person within 40 frames (of 0-19: 18 and 19 at 640x480, 9 at 320x240). Measured, resumed
    frames: seed 18 (lost 13-19) 0.95, relearnt 0.0; seed 19 (lost 13, 18) 0.92, relearnt
    0.0; seed 9 (lost 27-28) 1.0, relearnt 0.0.
    """
    seq = generate_sequence('people_near_camera', n_frames=40, seed=seed, size=size)

    def resumed_sr(tracker):
        results = run(tracker, seq)[1]
        after = _resumed(results)
        assert after, (seed, 'the person must be lost and tracked again')
        return np.mean([results[i].box is not None and seq.boxes[i + 1] is not None
                        and iou(results[i].box, seq.boxes[i + 1]) > 0.5 for i in after])
    shape, relearnt = resumed_sr(MMDFFTracker(load_params())), \
        resumed_sr(_RelearntShape(load_params()))
    assert shape >= 0.8 > relearnt, (seed, shape, relearnt)


@pytest.mark.parametrize('seed', [
    0, 2,
    pytest.param(1, marks=pytest.mark.xfail(strict=True, reason=(
        'measured SR 0.444 < 0.8 over the touching frames (uniform 0.222, no colour trim '
        '0.333)'))),
    pytest.param(3, marks=pytest.mark.xfail(strict=True, reason=(
        'measured SR 0.389 < 0.8 over the touching frames (uniform 0.222, no colour trim '
        '0.389)'))),
])
def test_depth_segmented_box_stays_on_a_person_touching_another(seed):
    """
    Check that the reported box stays on the target while it stands touching another person.

    Two people walk up to each other at the same depth and stand touching (sequence fractions
    0.3 - 0.6). The uniform-scale box spans both; the depth segment alone merges them; with the
    colour trim the box stays on the target: success rate over those frames >= 0.8 on each
    seed (the bound this test had on seed 0). A box that drifts onto both people has IoU < 0.5
    with the target's; the controls, the segmentation off and without the colour trim, fail
    the bound. Measured (seeds 0, 1, 2, 3): segmented 1.0, 0.444, 0.889, 0.389; uniform 0.333,
    0.222, 0.278, 0.222; without the colour trim 0.333, 0.333, 0.500, 0.389.
    """
    seq = generate_sequence('people_touching', n_frames=60, seed=seed, size=SIZE)
    frames = range(int(0.3 * len(seq.boxes)), int(0.6 * len(seq.boxes)))

    def touching_sr(overrides):
        _, results = run(fake_tracker(**overrides), seq, until=frames[-1] + 1)
        return np.mean([results[i - 1].box is not None and iou(results[i - 1].box,
                                                               seq.boxes[i]) > 0.5
                        for i in frames])
    segmented = touching_sr({'segmentation.enabled': True})
    uniform = touching_sr({'segmentation.enabled': False})
    no_colour = touching_sr({'segmentation.enabled': True, 'segmentation.colour_threshold': 0.0})
    assert segmented >= 0.8 > max(uniform, no_colour), (seed, segmented, uniform, no_colour)
