# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""DetectorInput alone: ~/detections_in sets by stamp, each for its own frame (no node)."""
from built_interfaces import require
from mmdff_ros.frame import Frame, IDLE, Intrinsics
from mmdff_ros.params import load_params
from mmdff_ros.ros import detections
from mmdff_ros.ros.detector_input import DETECTIONS_IN_TOPIC, DetectorInput
import numpy as np
from std_msgs.msg import Header

require('vision_msgs')
from vision_msgs.msg import Detection2D, Detection2DArray, \
    ObjectHypothesisWithPose  # noqa: E402, I100

FRAME = Frame(np.zeros((48, 64, 3), np.uint8), np.full((48, 64), 2.0, np.float32),
              Intrinsics(60.0, 60.0, 31.5, 23.5))


def message(stamp_ns, box=(10, 8, 20, 16), score=0.9):
    msg = Detection2DArray(header=Header())
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    det = Detection2D()
    x, y, w, h = box
    det.bbox.center.position.x, det.bbox.center.position.y = x + w / 2, y + h / 2
    det.bbox.size_x, det.bbox.size_y = float(w), float(h)
    hyp = ObjectHypothesisWithPose()
    hyp.hypothesis.class_id, hyp.hypothesis.score = 'target', score
    det.results.append(hyp)
    msg.detections.append(det)
    return msg


class Rig:
    """
    A DetectorInput reading ``self.params`` (replaceable, as the node's are).

    Its detections come from ~/detections_in (``detector.source: topic``; the default is the
    people detector), detector.mode off unless given.
    """

    def __init__(self, **overrides):
        self.params = load_params().with_overrides(
            {'detector.source': 'topic', 'detector.mode': 'off', **overrides})
        self.reports = []
        self.input = DetectorInput(lambda: self.params, lambda *a: self.reports.append(a))


def test_a_set_is_used_for_the_frame_of_its_stamp_only():
    rig = Rig(**{'detector.mode': 'init'})
    (msg_type, topic, callback), = rig.input.topics()
    assert (msg_type, topic) == (detections.Detection2DArray, DETECTIONS_IN_TOPIC)
    callback(message(1_000_000_000))
    assert rig.input.frame_detections(5_000_000_000 + 1, FRAME, IDLE) is None   # not its frame
    assert rig.input.dropped == 1   # older than that frame: it can never be used
    callback(message(6_000_000_000))
    found = rig.input.frame_detections(6_000_000_000, FRAME, IDLE)
    assert found.source == DETECTIONS_IN_TOPIC
    assert [(d.box, d.class_id) for d in found.detections] == [((10.0, 8.0, 20.0, 16.0),
                                                                'target')]
    assert rig.input.frame_detections(6_000_000_000, FRAME, IDLE) is None   # taken once


def test_with_detector_mode_off_sets_are_ignored_and_a_bad_detection_is_reported():
    rig = Rig()
    rig.input.on_detections(message(1))
    assert rig.input.frame_detections(1, FRAME, IDLE) is None and rig.input.dropped == 0
    rig.params = rig.params.with_overrides({'detector.mode': 'init'})   # a run-time change
    rig.input.on_detections(message(2, score=float('nan')))
    (topic, kind, _, action), = rig.reports
    assert (topic, kind, action) == (DETECTIONS_IN_TOPIC, 'bad_detection', 'detection ignored')
    assert rig.input.frame_detections(2, FRAME, IDLE).detections == []   # the set, emptied


def test_a_parameter_change_reaches_the_people_source():
    rig = Rig(**{'detector.mode': 'init'})
    rig.params = rig.params.with_overrides({'detector.mode': 'init', 'detector.source': 'both'})
    rig.input.frame_detections(1, FRAME, IDLE)
    assert rig.input.people.params is rig.params and rig.input.people.detector is not None


def test_without_vision_msgs_nothing_is_subscribed_and_a_mode_that_needs_it_warns(monkeypatch):
    rig = Rig(**{'detector.mode': 'assist'})
    assert rig.input.missing() is None
    monkeypatch.setattr(detections, 'AVAILABLE', False)
    assert rig.input.topics() == []
    assert rig.input.missing() == (
        'vision_msgs is not installed, so ~/detections_in is not subscribed and detector.mode '
        'assist does nothing (install ros-jazzy-vision-msgs).')
    rig.params = rig.params.with_overrides({'detector.source': 'people'})
    assert rig.input.missing() is None
    rig.params = rig.params.with_overrides({'detector.mode': 'off', 'detector.source': 'topic'})
    assert rig.input.missing() is None
