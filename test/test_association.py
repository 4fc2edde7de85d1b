# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""Re-acquisition at large motion (mmdff_ros.association, FrameDetections.associate), ROS-free."""
import math

from mmdff_ros.association import TargetMotion
from mmdff_ros.controller import box_point, TrackingController
from mmdff_ros.detector import Detected, FrameDetections
from mmdff_ros.frame import Frame, Intrinsics, TRACKING, TrackResult
from mmdff_ros.params import load_params
import numpy as np
import pytest

W, H = 320, 240
K = Intrinsics(300.0, 300.0, 159.5, 119.5)


def test_prediction_is_constant_velocity_from_the_last_two_confirmations_capped_in_speed():
    m = TargetMotion()
    assert m.predict(0.0, 1.5) is None and not m.known
    m.confirm(0.0, (0.0, 0.0, 2.0))
    assert np.allclose(m.predict(5.0, 1.5), (0.0, 0.0, 2.0))   # one point: it stays
    m.confirm(0.5, (0.5, 0.0, 2.0))                            # 1 m/s along x
    assert np.allclose(m.predict(1.0, 1.5), (1.0, 0.0, 2.0))
    assert np.allclose(m.predict(1.0, 0.5), (0.75, 0.0, 2.0))  # capped at 0.5 m/s
    assert m.radius(1.0, 1.5, 0.3) == pytest.approx(0.3 + 1.5 * 0.5)
    m.confirm(0.7, (math.nan, 0.0, 2.0))                       # no depth: nothing learnt
    assert np.allclose(m.predict(1.0, 1.5), (1.0, 0.0, 2.0))
    m.reset()
    assert m.predict(1.0, 1.5) is None


def test_nearest_takes_the_closest_point_within_reach_and_none_beyond():
    m = TargetMotion()
    m.confirm(0.0, (0.0, 0.0, 2.0))
    points = [(2.0, 0.0, 2.0), None, (0.5, 0.0, 2.4), (0.3, 0.0, 2.0)]
    assert m.nearest(0.5, points, 1.5, 0.3) is None   # no detection ever found this target
    m.confirm(0.0, (0.0, 0.0, 2.0), detected=True)
    i, d = m.nearest(0.5, points, 1.5, 0.3)          # reach 0.3 + 0.75 m
    assert i == 3 and d == pytest.approx(0.3)
    assert m.nearest(0.5, points[:2], 1.5, 0.3) is None   # 2 m away: out of reach
    assert m.nearest(2.5, points, 1.5, 0.3) is None   # no detection for over FRESH_S


def _frame(stamp, people):
    """Render a floor-less scene: background at 5 m, each person (box, depth) a flat slab."""
    depth = np.full((H, W), 5.0, np.float32)
    for (x, y, w, h), z in people:
        depth[y:y + h, x:x + w] = z
    return Frame(np.zeros((H, W, 3), np.uint8), depth, K, stamp=stamp)


def _detections(boxes, **overrides):
    p = load_params({'detector.mode': 'assist', **{f'detector.{k}': v
                                                   for k, v in overrides.items()}})
    return FrameDetections([Detected(b, 'person', 0.9) for b in boxes], p.detector, 'det',
                           lambda *a: None)


def test_a_detection_on_the_tracked_box_confirms_it_and_one_elsewhere_is_the_target():
    target, far = (100, 60, 40, 120), (260, 60, 40, 120)
    f = _frame(0.0, [(target, 2.0), (far, 2.0)])
    m = TargetMotion()
    m.confirm(0.0, box_point(f, target))   # the initial box, not yet found by the detector
    assert _detections([far]).associate(f, (102, 62, 40, 120), m,
                                        lambda b: box_point(f, b)) is None
    dets = _detections([target, far])
    assert dets.associate(f, (102, 62, 40, 120), m, lambda b: box_point(f, b)) is None
    assert np.allclose(m.predict(0.0, 1.5), box_point(f, target))   # the detection's point
    # half a second later the tracker is left behind; the target walked 0.5 m to the right
    moved = (150, 60, 40, 120)
    g = _frame(0.5, [(moved, 2.0), (far, 2.0)])
    found = _detections([moved, far]).associate(g, (102, 62, 40, 120), m,
                                                lambda b: box_point(g, b))
    assert found is not None and found[0].box == moved and 'predicted' in found[1]
    # a look-alike 1.3 m away only: out of reach (0.3 + 1.5 x 0.5 m)
    assert _detections([far]).associate(g, (102, 62, 40, 120), m,
                                        lambda b: box_point(g, b)) is None
    # a tracked box inside the detection, half its size (IoU 0.5): the track goes on from it
    refined = _detections([target], refine_iou=0.6).associate(f, (100, 60, 24, 100), m,
                                                              lambda b: box_point(f, b))
    assert refined is not None and refined[0].box == target and 'IoU 0.50' in refined[1]
    # other modes never associate
    init = _detections([moved], mode='init')
    assert init.associate(g, (102, 62, 40, 120), m, lambda b: box_point(g, b)) is None


class StuckTracker:
    """A tracker whose box stays where it was initialised (left on the background)."""

    debug = None

    def __init__(self):
        self.inits = []

    def initialize(self, frame, box):
        self.inits.append(tuple(box))
        self.box = tuple(box)
        return TrackResult(self.box, 1.0, TRACKING)

    def track(self, frame):
        return TrackResult(self.box, 0.8, TRACKING)

    def reset(self):
        self.inits.clear()


@pytest.mark.parametrize('mode, expected', [('assist', True), ('init', False)])
def test_controller_follows_a_walker_the_tracker_left_behind_only_in_assist(mode, expected):
    """A person walking away at 2 fps (up to 0.36 m per frame), a look-alike standing 2 m away."""
    tracker = StuckTracker()
    lines = []
    c = TrackingController(tracker, info=lines.append)
    c.request_init((40, 60, 40, 120), 'test')
    look_alike = ((250, 60, 40, 120), 2.0)
    steps = []
    for i, x in enumerate((40, 50, 80, 110, 140)):   # frame 1 overlaps the tracked box
        walker = ((x, 60, 40, 120), 2.0 + 0.3 * max(i - 1, 0))
        f = _frame(0.5 * i, [walker, look_alike])
        dets = _detections([walker[0], look_alike[0]], mode=mode) if i else None
        steps.append(c.step(f, detections=dets))
    reacquired = [s.reacquired for s in steps[1:]]
    if expected:
        assert reacquired == [False, True, True, True]
        assert steps[-1].result.box == (140, 60, 40, 120)
        assert all(box[0] < 200 for box in tracker.inits)   # never on the look-alike
        assert any('m from where the target was predicted' in line for line in lines)
    else:
        assert not any(reacquired) and steps[-1].result.box == (40, 60, 40, 120)


def test_a_target_no_detection_ever_overlapped_is_never_moved_to_one():
    """A chair among people: the people detector's boxes are elsewhere from the start."""
    tracker = StuckTracker()
    c = TrackingController(tracker)
    c.request_init((40, 140, 60, 60), 'test')
    for i in range(6):
        person = ((120 + 5 * i, 40, 40, 150), 2.2)
        f = _frame(0.5 * i, [((40, 140, 60, 60), 2.0), person])
        step = c.step(f, detections=_detections([person[0]]) if i else None)
        assert not step.reacquired and step.result.box == (40, 140, 60, 60)


def test_a_box_inside_a_detection_is_found_and_grows_to_it_only_when_cut_by_the_border():
    person = (270, 40, 50, 180)
    f = _frame(0.0, [(person, 2.0)])
    m = TargetMotion()
    head = (280, 40, 30, 40)            # a seated person's head and shoulders: kept as it is
    assert _detections([person]).associate(f, head, m, lambda b: box_point(f, b)) is None
    assert m.nearest(0.0, [(0.0, 0.0, 9.0)], 1.5, 0.3) is None   # found, but 9 m is far
    edge = (300, 40, 20, 100)           # an arm and shoulder at the right border: entering
    found = _detections([person]).associate(f, edge, m, lambda b: box_point(f, b))
    assert found is not None and found[0].box == person and 'entering' in found[1]
    apart = (100, 40, 20, 150)          # nowhere near the detection: not a part of it
    assert TargetMotion().known is False
    fresh = TargetMotion()
    assert _detections([person]).associate(f, apart, fresh, lambda b: box_point(f, b)) is None
    assert fresh.nearest(0.0, [box_point(f, person)], 1.5, 5.0) is None   # never found


def test_a_box_partly_inside_a_detection_is_confirmed_not_moved_unless_started_cut():
    """piv2_cam1_seated: the student's head box 0.79 inside a body detection was moved to it."""
    person = (150, 60, 60, 150)
    f, g = _frame(0.0, [(person, 2.0)]), _frame(0.3, [(person, 2.0)])

    def associate(box, started_cut=False):
        m = TargetMotion()
        m.confirm(0.0, box_point(f, person), detected=True)   # the detector found it before
        assert m.nearest(0.3, [box_point(g, person)], 1.5, 0.3) is not None   # within reach
        return _detections([person]).associate(g, box, m, lambda b: box_point(g, b),
                                               started_cut=started_cut)
    head = (190, 50, 30, 40)            # 0.67 of it inside the detection, IoU 0.09
    assert associate(head) is None
    # a partial view (started at the border) grows to the person it lies in
    found = associate((160, 50, 30, 40), started_cut=True)   # 0.75 inside
    assert found is not None and found[0].box == person and 'entering' in found[1]
    # a box only a third inside is no part of it: the detection where the target was
    # predicted is taken, as for one away from the box
    found = associate((200, 120, 30, 40), started_cut=True)
    assert found is not None and found[0].box == person and 'predicted' in found[1]


@pytest.mark.parametrize('appearance, size, moved', [
    (0.9, 1.05, False), (0.9, 0.85, False), (0.9, 1.5, True), (0.9, 0.6, True),
    (0.9, math.nan, True), (0.3, 1.5, False), (0.3, math.nan, False)])
def test_a_detection_overlapping_the_box_moves_it_only_at_its_look_and_another_size(
        appearance, size, moved):
    """
    detector.refine_iou 0.6 (default: off).

    bonn_crowd_p1: a detection widened by a table beside the man (IoU 0.59, size 1.07);
    generated fast_motion: a cube on a shelf detected as a person (IoU 0.31, appearance 0.26).
    """
    from mmdff_ros.detector import Evidence
    target = (100, 60, 40, 120)
    f = _frame(0.0, [(target, 2.0)])
    evidence = []
    found = _detections([target], refine_iou=0.6).associate(
        f, (112, 60, 40, 120), TargetMotion(), lambda b: box_point(f, b),
        lambda b: evidence.append(b) or Evidence(appearance, size, 0.0, 0.0))
    assert evidence == [target]
    assert (found is not None) == moved
    if moved:
        assert found[0].box == target and 'IoU 0.54' in found[1]
    assert _detections([target]).associate(         # the default: confirmed only
        f, (112, 60, 40, 120), TargetMotion(), lambda b: box_point(f, b),
        lambda b: Evidence(0.9, 1.5, 0.0, 0.0)) is None


@pytest.mark.parametrize('appearance, size, moved', [(0.9, 1.1, True), (0.3, 1.0, False),
                                                     (0.9, 1.4, False), (0.9, math.nan, False)])
def test_a_detection_away_from_the_box_is_the_target_only_with_its_look_and_size(
        appearance, size, moved):
    """Generated fast_motion, people_near_camera: other objects where the target could be."""
    from mmdff_ros.detector import Evidence
    target, moved_to = (100, 60, 40, 120), (150, 60, 40, 120)
    f, g = _frame(0.0, [(target, 2.0)]), _frame(0.5, [(moved_to, 2.0)])
    m = TargetMotion()
    m.confirm(0.0, box_point(f, target), detected=True)
    found = _detections([moved_to]).associate(
        g, (102, 62, 40, 120), m, lambda b: box_point(g, b),
        lambda b: Evidence(appearance, size, 0.0, 0.0))
    assert (found is not None) == moved


class DriftingTracker(StuckTracker):
    """A tracker whose box drifts 20 px right per frame; its evidence says ``size``."""

    size = 1.0

    def track(self, frame):
        x, y, w, h = self.box
        self.box = (x + 20, y, w, h)
        return TrackResult(self.box, 0.8, TRACKING)

    def evidence(self, frame, box):
        from mmdff_ros.detector import Evidence
        return Evidence(0.9, self.size, 0.0, 0.0)


@pytest.mark.parametrize('start_x, grows', [(0, True), (10, False)])
def test_controller_grows_a_target_started_at_the_border_to_the_person_in_it(start_x, grows):
    """bonn_crowd_p3: started on a leg at the left border, tracked away from it (0.68 inside)."""
    tracker = DriftingTracker()
    lines = []
    c = TrackingController(tracker, info=lines.append)
    c.request_init((start_x, 60, 30, 60), 'test')
    person = ((start_x + 30, 20, 60, 160), 2.0)
    c.step(_frame(0.0, [person]))
    step = c.step(_frame(0.5, [person]), detections=_detections([person[0]]))
    assert step.reacquired == grows
    assert (step.result.box == person[0]) == grows
    assert any('entering' in line for line in lines) == grows


@pytest.mark.parametrize('size, refined', [(1.0, False), (1.6, True)])
def test_controller_refines_the_box_only_where_the_trackers_metric_size_differs(size, refined):
    tracker = DriftingTracker()
    tracker.size = size
    c = TrackingController(tracker)
    c.request_init((80, 60, 40, 120), 'test')
    c.step(_frame(0.0, [((80, 60, 40, 120), 2.0)]))
    person = (112, 60, 40, 120)         # the tracked box drifted to 100: IoU 0.54
    step = c.step(_frame(0.5, [(person, 2.0)]),
                  detections=_detections([person], refine_iou=0.6))
    assert step.reacquired == refined
