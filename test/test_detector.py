# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""A detector's detections (mmdff_ros.detector) and the tracker's evidence for them, ROS-free."""
from dataclasses import replace
import math
from types import SimpleNamespace

from fakes import FakeFeatures
from mmdff_ros.controller import TrackingController
from mmdff_ros.detector import clip_to_image, Detected, detection_box, DetectionBuffer, \
    Evidence, FrameDetections
from mmdff_ros.eval.generator import ATTRIBUTES, EXTRA_ATTRIBUTES, generate_sequence
from mmdff_ros.frame import Frame, InputError, Intrinsics, LOST, OCCLUDED
from mmdff_ros.params import load_params
from mmdff_ros.tracker import MMDFFTracker
import numpy as np
import pytest
from test_node import iou

pytestmark = pytest.mark.usefixtures('one_torch_thread')
FRAME = Frame(np.zeros((120, 160, 3), np.uint8), np.full((120, 160), 2.0, np.float32),
              Intrinsics(140.0, 140.0, 79.5, 59.5))


def _policy(**overrides):
    values = {'mode': 'assist', 'class_id': '', 'min_score': 0.5, 'near': [],
              'min_appearance': 0.5, 'size_tolerance': 0.25, 'depth_speed': 1.5,
              'depth_margin': 0.15, **overrides}
    return SimpleNamespace(**values)


def _frame_detections(detections, reports=None, **overrides):
    return FrameDetections(detections, _policy(**overrides), '~/detections_in',
                           lambda *a: reports.append(a) if reports is not None else None)


def test_detection_box_from_centre_and_size_and_bad_ones():
    assert detection_box(25.0, 40.0, 30.0, 40.0) == (10.0, 20.0, 30.0, 40.0)
    with pytest.raises(InputError, match='not finite'):
        detection_box(math.nan, 40.0, 30.0, 40.0)
    with pytest.raises(InputError, match='empty'):
        detection_box(25.0, 40.0, 0.0, 40.0)


def test_boxes_are_clipped_to_the_image_and_outside_ones_refused():
    assert clip_to_image((-10.0, 100.0, 30.0, 40.0), 160, 120) == (0.0, 100.0, 20.0, 20.0)
    with pytest.raises(InputError, match='outside the 160x120 image'):
        clip_to_image((170.0, 10.0, 20.0, 20.0), 160, 120)


def test_buffer_gives_each_frame_its_own_set_and_drops_older_ones():
    buffer = DetectionBuffer(capacity=3)
    ms = 1_000_000
    a, b, c = ([Detected((0, 0, 5, 5), 'x', s)] for s in (0.1, 0.2, 0.3))
    buffer.add(100 * ms, a)
    buffer.add(133 * ms, b)   # early: for a frame not processed yet
    assert buffer.take(50 * ms, 0.005) is None   # no set of this frame; nothing is older
    assert buffer.dropped == 0
    assert buffer.take(102 * ms, 0.005) is a     # within the tolerance
    assert buffer.take(102 * ms, 0.005) is None  # used once
    buffer.add(110 * ms, c)   # late: its frame is gone once a newer frame is taken
    assert buffer.take(133 * ms, 0.005) is b
    assert buffer.dropped == 1
    for k in range(5):
        buffer.add((200 + k) * ms, a)
    assert buffer.dropped == 3   # capacity 3: the two oldest went


def test_initial_takes_the_best_detection_of_the_class_above_min_score():
    cup, person, weak = (Detected((10, 10, 20, 20), 'cup', 0.7),
                         Detected((60, 10, 30, 60), 'person', 0.9),
                         Detected((100, 50, 20, 20), 'cup', 0.4))
    dets = [weak, cup, person]
    assert _frame_detections(dets).initial(FRAME) == person
    assert _frame_detections(dets, class_id='cup').initial(FRAME) == cup
    assert _frame_detections(dets, class_id='cup', min_score=0.8).initial(FRAME) is None
    assert _frame_detections(dets, min_score=0.3, near=[105, 55]).initial(FRAME) == weak
    assert _frame_detections(dets, mode='off').initial(FRAME) is None


def test_outside_detections_are_reported_and_ignored():
    reports = []
    dets = [Detected((200, 10, 20, 20), 'cup', 0.9), Detected((10, 10, 20, 20), 'cup', 0.6)]
    chosen = _frame_detections(dets, reports).initial(FRAME)
    assert chosen.box == (10, 10, 20, 20)
    ((source, kind, detail, action),) = reports
    assert (source, kind) == ('~/detections_in', 'outside_image') and '160x120' in detail


def test_reacquire_needs_appearance_metric_size_and_a_plausible_depth_change():
    good, look_alike, other_size = (Detected((10, 10, 20, 20), 'cup', 0.7),
                                    Detected((60, 10, 20, 20), 'cup', 0.9),
                                    Detected((100, 50, 20, 20), 'cup', 0.8))
    evidence = {good.box: Evidence(0.8, 1.1, -0.5, 1.0),
                look_alike.box: Evidence(0.3, 1.0, 0.0, 1.0),
                other_size.box: Evidence(0.9, 1.4, 0.1, 1.0)}
    dets = [good, look_alike, other_size]

    def look(frame, box):
        return evidence[box]
    found, why = _frame_detections(dets).reacquire(look, FRAME)
    assert found == good and 'appearance 0.80' in why and 'metric size 1.10' in why
    assert 'depth -0.50 m after 1.0 s hidden' in why
    assert _frame_detections(dets, size_tolerance=0.5).reacquire(look, FRAME)[0] == other_size
    assert _frame_detections(dets, min_appearance=0.85).reacquire(look, FRAME) is None
    assert _frame_detections(dets, mode='init').reacquire(look, FRAME) is None
    # 0.5 m nearer: plausible after 1 s hidden (1.5 m/s x 1 s + 0.15), not after 0.2 s
    evidence[good.box] = Evidence(0.8, 1.1, -0.5, 0.2)
    assert _frame_detections([good]).reacquire(look, FRAME) is None
    assert _frame_detections([good], depth_margin=0.3).reacquire(look, FRAME)[0] == good
    evidence[good.box] = Evidence(0.8, math.nan, math.nan, 1.0)   # depth unknown
    assert _frame_detections([good]).reacquire(look, FRAME) is None


@pytest.fixture(scope='module')
def long_occlusion():
    return generate_sequence('long_occlusion', n_frames=150, size=(160, 120))


def test_long_occlusion_outlasts_lost_after_frames_and_brings_the_target_out_nearer(
        long_occlusion):
    seq = long_occlusion
    hidden = [i for i, b in enumerate(seq.boxes) if b is None]
    assert hidden == list(range(hidden[0], hidden[-1] + 1))   # one full occlusion
    assert len(hidden) > load_params().occlusion.lost_after_frames + 10
    before, after = seq.points[hidden[0] - 1], seq.points[hidden[-1] + 1]
    assert before[2] > 2.2 and after[2] < 1.5                   # out at another depth
    assert all(others[0] is not None for others in seq.others)  # the look-alike stays in view
    assert 'long_occlusion' in EXTRA_ATTRIBUTES and 'long_occlusion' not in ATTRIBUTES


def _tracked_to_frame_6(seq):
    """Track ``seq``'s frames 0-5 (colour-only test features); return it, frame 6, its box."""
    tracker = MMDFFTracker(load_params(), FakeFeatures())
    tracker.initialize(seq.frames[0], seq.boxes[0])
    for frame in seq.frames[1:6]:
        tracker.track(frame)
    return tracker, seq.frames[6], seq.boxes[6]


def test_tracker_evidence_scores_the_target_high_and_a_wrong_size_off(long_occlusion):
    seq = long_occlusion
    tracker, frame, box = _tracked_to_frame_6(seq)
    on_target = tracker.evidence(frame, box)
    assert on_target.score_ratio >= 0.5 and on_target.size_ratio == pytest.approx(1.0, abs=0.2)
    x, y, w, h = box
    halved = tracker.evidence(frame, (x + w / 4, y + h / 4, w / 2, h / 2))  # its depth, half
    assert halved.size_ratio == pytest.approx(0.5, abs=0.1)
    look_alike = tracker.evidence(frame, seq.others[6][0])
    assert look_alike.score_ratio < on_target.score_ratio
    assert abs(math.log(look_alike.size_ratio)) > math.log1p(0.2)   # 0.75 x the target
    assert look_alike.depth_change > 0.4
    assert on_target.depth_change == pytest.approx(0.0, abs=0.1)
    assert look_alike.hidden_s == pytest.approx(1 / 30)   # seen on the frame before
    assert tracker.state != LOST   # read-only: the track goes on


def test_evidence_sizes_a_box_at_the_targets_depth_past_an_occluder_at_its_edge(long_occlusion):
    """
    A detector's box of a target coming out from behind an occluder still holds the occluder.

    Its metric size and depth change come from the target's cluster where the depth model
    finds it in the box, not from the nearest cluster (generated full_occlusion seed 0 with the
    true box every 5th frame: the nearest, 0.73 m nearer, made it 0.67 x the target's size and
    the re-acquisition was refused). A box covered all over keeps the nearest depth.
    """
    seq = long_occlusion
    tracker, frame, box = _tracked_to_frame_6(seq)
    x, y, w, h = (int(round(v)) for v in box)
    depth = frame.depth.copy()
    z = tracker.occlusion.depth_model.depth
    depth[y:y + h, x:x + w // 3] = z - 0.7   # an occluder over the box's left third
    occluded = replace(frame, depth=depth)
    e = tracker.evidence(occluded, box)
    assert e.size_ratio == pytest.approx(1.0, abs=0.2) and abs(e.depth_change) < 0.1, e
    covered = frame.depth.copy()
    covered[max(y - h, 0):y + 2 * h, max(x - w, 0):x + 2 * w] = z - 0.7   # the whole box
    on_occluder = tracker.evidence(replace(frame, depth=covered), box)
    assert on_occluder.depth_change == pytest.approx(-0.7, abs=0.1), on_occluder


def test_controller_reacquires_the_hidden_target_on_a_detection(long_occlusion):
    """The whole long_occlusion scene through the controller: hidden, LOST, back on a detection."""
    seq = long_occlusion
    p = load_params({'detector.mode': 'assist'})
    lines = []
    c = TrackingController(MMDFFTracker(p, FakeFeatures()), info=lines.append)
    c.request_init(seq.boxes[0], 'test')
    states = []
    for i, frame in enumerate(seq.frames):
        seen = seq.visible_fraction[i] >= 0.7
        dets = [Detected(seq.others[i][0], 'cube', 0.7)]
        dets += [Detected(seq.boxes[i], 'cube', 0.8)] if seen else []
        step = c.step(frame, detections=FrameDetections(dets, p.detector, 'det',
                                                        lambda *a: None))
        states.append(step.result.state)
        if step.reacquired:
            assert step.label == 'cube' and step.initialized
            assert OCCLUDED in states and LOST in states[:-1]
            break
    else:
        pytest.fail(f'not re-acquired; states {states}')
    assert iou(step.result.box, seq.boxes[i]) >= 0.7
    assert any(line.startswith('det: re-acquired the target on cube 0.80') for line in lines)
