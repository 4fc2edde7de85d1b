# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""The target as a TF frame (tf.*): /tf through real rclpy, against formulas and the 3-D GT."""
import math
import sys
import types

from mmdff_ros.controller import target_point
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.frame import TRACKING, TrackResult
from mmdff_ros.params import load_params
from mmdff_ros.ros.tf_broadcast import target_transform, TargetFrame, TF_QOS, TF_TOPIC
import pytest
from std_msgs.msg import Header
from test_node import Harness, header_ns, IdentityTracker, INTRINSICS, make_header, \
    synthetic_frame

from built_interfaces import require  # noqa: I100

require('tf2_msgs')
from tf2_msgs.msg import TFMessage  # noqa: E402, I100

BOX = [20, 10, 16, 12]
PARAMS = load_params()


def test_target_transform_fields():
    header = make_header(5_000_000_123, frame_id='cam_optical')
    t = target_transform(header, (0.1, -0.2, 1.5), 'tracked_target')
    assert (t.header.stamp.sec, t.header.stamp.nanosec) == (5, 123)
    assert (t.header.frame_id, t.child_frame_id) == ('cam_optical', 'tracked_target')
    v = t.transform.translation
    assert (v.x, v.y, v.z) == pytest.approx((0.1, -0.2, 1.5))
    q = t.transform.rotation
    assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)
    assert target_transform(Header(frame_id=''), (0, 0, 1), 'a', 'renamed').header.frame_id == \
        'renamed'


class FakeBroadcaster:
    """Stands in for tf2_ros.TransformBroadcaster (not a wheel)."""

    sent = []

    def __init__(self, node, qos):
        self.qos = qos

    def sendTransform(self, t):  # noqa: N802 (tf2_ros's name)
        self.sent.append(t)


def test_tf2_ros_broadcaster_is_preferred_and_without_tf_a_notice_is_given(monkeypatch):
    lines = []
    monkeypatch.setitem(sys.modules, 'tf2_ros',
                        types.SimpleNamespace(TransformBroadcaster=FakeBroadcaster))
    frame = TargetFrame(node=None, info=lines.append)
    assert frame.send(PARAMS, make_header(1), (0.0, 0.0, 1.0))
    assert FakeBroadcaster.sent[-1].transform.translation.z == 1.0
    assert lines == ['TF: tracked_target sent with tf2_ros TransformBroadcaster']
    monkeypatch.setitem(sys.modules, 'tf2_ros', None)   # neither importable
    monkeypatch.setitem(sys.modules, 'tf2_msgs.msg', None)
    frame = TargetFrame(node=None, info=lines.append)
    assert not frame.send(PARAMS, make_header(1), (0.0, 0.0, 1.0))
    assert not frame.send(PARAMS, make_header(2), (0.0, 0.0, 1.0))
    assert len(lines) == 2 and lines[1].startswith('TF: neither tf2_ros nor tf2_msgs')


class TfHarness(Harness):
    """The node + driver, the driver also listening to /tf as a tf2 listener does."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.tf = []
        self.tf_sub = self.driver.create_subscription(TFMessage, TF_TOPIC, self.tf.append,
                                                      TF_QOS)
        self.wait_connected()
        self.send_camera_info()

    def transforms_for(self, stamp):
        self.spin_until(lambda: any(header_ns(t.header) == stamp
                                    for m in self.tf for t in m.transforms), 1.0)
        return [t for m in self.tf for t in m.transforms if header_ns(t.header) == stamp]


@pytest.fixture
def tf_harness(ros_context, ros_executor, spin_until):
    return lambda **kw: TfHarness(ros_context, ros_executor, spin_until, **kw)


def test_target_frame_at_every_frame_while_present_and_none_while_absent(tf_harness):
    h = tf_harness(initial_bbox=BOX)
    stamps = [h.send(synthetic_frame(depth_m=2.0)) for _ in range(3)]
    expected = target_point(BOX, 2.0, INTRINSICS)
    for stamp in stamps:
        (t,) = h.transforms_for(stamp)
        assert (t.header.frame_id, t.child_frame_id) == ('camera_color_optical_frame',
                                                         'tracked_target')
        v = t.transform.translation
        assert (v.x, v.y, v.z) == pytest.approx(expected, abs=1e-6)
        assert t.transform.rotation.w == 1.0
    h.reset()  # no target: frames are processed, no transform is sent
    for _ in range(2):
        stamp = h.send()
        assert h.transforms_for(stamp) == []


class Hiding(IdentityTracker):
    """Reports the box, then the target absent (occluded) from the third frame on."""

    def track(self, frame):
        self.tracked += 1
        if self.tracked >= 2:
            return TrackResult(None, 0.1, 'OCCLUDED', timings={'total': 0.5})
        return self._result(0.9)


def test_no_stale_transform_while_occluded_and_frame_names_are_parameters(tf_harness):
    h = tf_harness(tracker_factory=Hiding, initial_bbox=BOX,
                   **{'tf.child_frame': 'cup', 'tf.parent_frame': 'head_camera'})
    first, second, hidden = (h.send() for _ in range(3))
    assert [t.child_frame_id for t in h.transforms_for(first) + h.transforms_for(second)] == \
        ['cup', 'cup']
    assert {t.header.frame_id for t in h.transforms_for(first)} == {'head_camera'}
    assert h.transforms_for(hidden) == []


def test_tf_disabled_sends_nothing(tf_harness):
    h = tf_harness(initial_bbox=BOX, **{'tf.enabled': False})
    stamp = h.send()
    assert h.transforms_for(stamp) == []
    assert h.node.target_frame._send is None  # not even created


class GroundTruth(IdentityTracker):
    """Reports the generated ground-truth box of each frame (an oracle: isolates the 3-D point)."""

    def __init__(self, params=None):
        super().__init__(params)
        self.boxes = {}

    def _at(self, frame):
        box = self.boxes[round(frame.stamp * 1e3)]  # by ms: the stamp went through a float
        return TrackResult(box, 1.0, TRACKING if box else 'OCCLUDED', timings={'total': 0.1})

    def initialize(self, frame, box):
        return self._at(frame)

    def track(self, frame):
        return self._at(frame)


def test_tf_translation_matches_the_generated_3d_ground_truth(tf_harness):
    """
    The TF point of the true box, against the visible surface's 3-D centroid: 3 cm at 1-3 m.

    scale_change moves the target between 1.3 and 3.8 m; 320 x 240 keeps it quick.
    """
    seq = generate_sequence('scale_change', n_frames=24, size=(320, 240))
    h = tf_harness(tracker_factory=GroundTruth)
    errors = []
    base = 1_000_000_000_000
    for i, (frame, box, point) in enumerate(zip(seq.frames, seq.boxes, seq.points)):
        stamp = base + round(frame.stamp * 1e9)
        h.tracker.boxes[round(stamp / 1e6)] = box
        if i == 0:
            h.node.controller.request_init(list(box), 'test')
        h.send(frame, stamp=stamp)
        got = h.transforms_for(stamp)
        if box is None or not 1.0 <= point[2] <= 3.0:
            continue
        (t,) = got
        v = t.transform.translation
        errors.append(math.dist((v.x, v.y, v.z), point))
    assert len(errors) >= 12
    assert max(errors) < 0.03, errors
