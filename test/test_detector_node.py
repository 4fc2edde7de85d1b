# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
~/detections_in through real rclpy: a detector stand-in node next to the tracker node.

The stand-in (mmdff_ros.eval.detector_standin) publishes what a YOLO node would for the
generated sequence: vision_msgs Detection2DArray on the image's stamp, with noisy boxes of the
target (only while it is at least 70 % visible) and of its look-alike, 20 % of the sets late
(after the tracker has processed their frame: dropped and counted), 20 % missing.
"""
from fakes import FakeFeatures
from mmdff_ros.eval.detector_standin import DetectorStandIn
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.tracker import MMDFFTracker
import numpy as np
import pytest
from rclpy.node import Node
from test_node import Harness, header_ns, IdentityTracker, iou, make_header, polygon_box, \
    RELIABLE, WAIT

from built_interfaces import require  # noqa: I100

require('vision_msgs')
from vision_msgs.msg import Detection2D, Detection2DArray, \
    ObjectHypothesisWithPose  # noqa: E402, I100

pytestmark = pytest.mark.usefixtures('one_torch_thread')
SIZE = (160, 120)


def detection(box, class_id, score):
    x, y, w, h = box
    det = Detection2D()
    det.bbox.center.position.x, det.bbox.center.position.y = x + w / 2, y + h / 2
    det.bbox.size_x, det.bbox.size_y = float(w), float(h)
    hyp = ObjectHypothesisWithPose()
    hyp.hypothesis.class_id, hyp.hypothesis.score = class_id, float(score)
    det.results.append(hyp)
    return det


class Detector(Node):
    """Publishes the stand-in's sets as vision_msgs, as a YOLO node would."""

    def __init__(self, context, seq):
        super().__init__('detector_stand_in', context=context)
        self.stand_in = DetectorStandIn(seq)
        self.pub = self.create_publisher(Detection2DArray, '/tracker/detections_in', RELIABLE)

    def message(self, i, stamp):
        msg = Detection2DArray(header=make_header(stamp))
        msg.detections += [detection(d.box, d.class_id, d.score)
                           for d in self.stand_in.detections(i)]
        return msg


class DetectorHarness(Harness):
    """The tracker node, the camera driver and the detector stand-in on one executor."""

    def __init__(self, ros_context, ros_executor, spin_until, seq, **kwargs):
        super().__init__(ros_context, ros_executor, spin_until, **kwargs)
        self.seq = seq
        self.detector = Detector(ros_context, seq)
        ros_executor.add_node(self.detector)
        self.outputs = []
        self.driver.create_subscription(Detection2DArray, '/tracker/detections',
                                        self.outputs.append, RELIABLE)
        assert spin_until(lambda: self.detector.pub.get_subscription_count() > 0, WAIT)
        self.wait_connected()
        self.send_camera_info()

    def publish_detections(self, msg):
        self.handled('detections_in', lambda: self.detector.pub.publish(msg))

    def run(self, frames):
        """Send ``frames`` indices lock-step with their detections; returns {i: (stamp, box)}."""
        out = {}
        for i in frames:
            frame = self.seq.frames[i]
            stamp = 10**12 + round(frame.stamp * 1e9)
            when = self.detector.stand_in.when()
            if when == 'on time':
                self.publish_detections(self.detector.message(i, stamp))
            self.send(frame, stamp=stamp)
            if when == 'late':  # after its frame: never used, counted
                self.publish_detections(self.detector.message(i, stamp))
            out[i] = stamp, polygon_box(self.bbox_for(stamp))
        return out

    def output_for(self, stamp):
        assert self.spin_until(lambda: any(header_ns(m.header) == stamp for m in self.outputs),
                               WAIT)
        return [m for m in self.outputs if header_ns(m.header) == stamp][-1]


@pytest.fixture(scope='module')
def long_occlusion():
    return generate_sequence('long_occlusion', n_frames=150, size=SIZE)


@pytest.fixture
def detector_harness(ros_context, ros_executor, spin_until):
    # an external detector on ~/detections_in (the default source is the people detector)
    return lambda seq, **kw: DetectorHarness(ros_context, ros_executor, spin_until, seq,
                                             **{'detector.source': 'topic', **kw})


@pytest.mark.parametrize('mode', ['assist', 'off'])
def test_long_occlusion_is_reacquired_only_with_assist(detector_harness, long_occlusion, mode):
    """
    The target is hidden for frames 22-99 (longer than occlusion.lost_after_frames, 60).

    It comes out at another depth and place; with assist the tracker is back on it from a
    detection, with the same track id; without, its own re-detection does not find it.
    """
    seq = long_occlusion
    h = detector_harness(seq, initial_bbox=[round(v) for v in seq.boxes[0]],
                         tracker_factory=lambda p: MMDFFTracker(p, FakeFeatures()),
                         driver_qos=RELIABLE,
                         **{'detector.mode': mode, 'input_qos': 'reliable'})
    got = h.run(range(len(seq.frames)))
    back = [i for i in range(100, len(seq.frames)) if iou(got[i][1] or (0, 0, 1, 1),
                                                          seq.boxes[i]) >= 0.5]
    if mode == 'off':
        assert back == []
        return
    assert back and back[0] <= 120, back
    after = range(back[0], len(seq.frames))
    assert np.mean([i in back for i in after]) >= 0.7
    before = h.output_for(got[10][0]).detections[0]
    again = h.output_for(got[back[0] + 5][0]).detections[0]
    assert again.id == before.id   # the same track
    assert (before.results[0].hypothesis.class_id,
            again.results[0].hypothesis.class_id) == ('target', 'cube')
    values = h.diagnostics(lambda v: int(v.get('stale_detections', 0)) > 0)
    assert int(values['stale_detections']) > 10   # the late sets (~20 %)


def test_init_starts_on_the_best_detection_of_the_class(detector_harness, long_occlusion):
    seq = long_occlusion
    h = detector_harness(seq, tracker_factory=IdentityTracker,
                         **{'detector.mode': 'init', 'detector.class_id': 'cube'})
    i = 0
    stamp = 10**12
    msg = h.detector.message(i, stamp)
    msg.detections.append(detection((0, 0, 60, 100), 'person', 0.95))  # another class
    h.publish_detections(msg)
    h.send(seq.frames[i], stamp=stamp)
    assert iou(polygon_box(h.bbox_for(stamp)), seq.boxes[i]) >= 0.7
    (out,) = h.output_for(stamp).detections
    assert out.results[0].hypothesis.class_id == 'cube'


def test_init_near_a_point_takes_the_nearest_detection(detector_harness, long_occlusion):
    seq = long_occlusion
    x, y, w, h_ = seq.others[0][0]
    h = detector_harness(seq, tracker_factory=IdentityTracker,
                         **{'detector.mode': 'init', 'detector.near': [x + w / 2, y + h_ / 2]})
    stamp = 10**12
    h.publish_detections(h.detector.message(0, stamp))
    h.send(seq.frames[0], stamp=stamp)
    assert iou(polygon_box(h.bbox_for(stamp)), seq.others[0][0]) >= 0.5


@pytest.mark.parametrize('mode', ['init', 'off'])
def test_bad_detections_are_reported_and_the_node_runs_on(detector_harness, long_occlusion,
                                                          mode):
    seq = long_occlusion
    h = detector_harness(seq, tracker_factory=IdentityTracker, **{'detector.mode': mode})
    stamp = 10**12
    msg = Detection2DArray(header=make_header(stamp))
    msg.detections += [detection((float('nan'), 10, 20, 20), 'cube', 0.9),
                       detection((10, 10, 0, 20), 'cube', 0.9),
                       detection((500, 10, 20, 20), 'cube', 0.9), Detection2D()]
    h.publish_detections(msg)
    h.send(seq.frames[0], stamp=stamp)
    assert polygon_box(h.bbox_for(stamp)) is None   # nothing usable: no target
    h.send(seq.frames[1])                           # and the node goes on
    reports = [line for line in h.logs if line.startswith('~/detections_in:')]
    if mode == 'off':  # off changes nothing: the message is not even read
        assert reports == []
        return
    for words in ('not finite', 'empty', 'outside the 160x120 image', 'no hypothesis'):
        assert any(words in line and 'detection ignored' in line for line in reports), words


def test_source_people_starts_on_a_person_without_any_detector(detector_harness):
    """detector.source people: the node's own people detector gives mode init its box."""
    seq = generate_sequence('person_walk_in', n_frames=12, size=SIZE)
    h = detector_harness(seq, tracker_factory=IdentityTracker,
                         **{'detector.mode': 'init', 'detector.source': 'people'})
    stamp = h.send(seq.frames[4])      # the target alone, feet in view; nothing on the topic
    assert iou(polygon_box(h.bbox_for(stamp)), seq.boxes[4]) >= 0.7
