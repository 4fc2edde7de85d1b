# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""~/detections messages: vision_msgs/Detection2DArray built for a track, through real rclpy."""
import math

from geometry_msgs.msg import Point
from mmdff_ros.ros import detections
from mmdff_ros.ros.detections import DetectionBuilder, hypothesis_score
import pytest
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Header

from built_interfaces import require  # noqa: I100

require('vision_msgs')
from vision_msgs import msg as vision_msgs  # noqa: E402, I100


def _header(sec=12, nanosec=345, frame_id='camera_color_optical_frame'):
    header = Header(frame_id=frame_id)
    header.stamp.sec, header.stamp.nanosec = sec, nanosec
    return header


def _roundtrip(msg):
    return deserialize_message(serialize_message(msg), vision_msgs.Detection2DArray)


def test_hypothesis_score_maps_the_ccot_peak_into_0_1():
    assert hypothesis_score(1.0) == 1.0  # initialize's score
    assert hypothesis_score(0.37) == pytest.approx(0.37)
    assert hypothesis_score(1.6) == 1.0
    assert hypothesis_score(-0.2) == 0.0
    assert hypothesis_score(float('nan')) == 0.0


def test_detection_fields_survive_serialisation():
    builder = DetectionBuilder()
    assert builder.track_id is None
    builder.new_target()
    header = _header()
    msg = _roundtrip(builder.build(header, (10.0, 20.0, 30.0, 40.0), 0.62,
                                   Point(x=0.1, y=-0.2, z=1.5)))
    assert msg.header.stamp.sec == 12 and msg.header.stamp.nanosec == 345
    assert msg.header.frame_id == 'camera_color_optical_frame'
    (det,) = msg.detections
    assert det.header == msg.header
    assert det.id == '1'
    # centre and size in pixels: box [10, 20, 30, 40] -> centre (25, 40)
    assert (det.bbox.center.position.x, det.bbox.center.position.y) == (25.0, 40.0)
    assert (det.bbox.size_x, det.bbox.size_y, det.bbox.center.theta) == (30.0, 40.0, 0.0)
    (hyp,) = det.results
    assert hyp.hypothesis.class_id == detections.CLASS_ID
    assert hyp.hypothesis.score == pytest.approx(0.62)
    p = hyp.pose.pose.position
    assert (p.x, p.y, p.z) == pytest.approx((0.1, -0.2, 1.5))
    assert hyp.pose.pose.orientation.w == 1.0


def test_id_is_stable_per_target_and_new_after_each_init():
    builder = DetectionBuilder()
    first = builder.new_target()
    ids = [_roundtrip(builder.build(_header(), (0, 0, 5, 5), 0.5)).detections[0].id
           for _ in range(3)]
    assert ids == [first] * 3
    second = builder.new_target()
    assert second != first
    assert _roundtrip(builder.build(_header(), (0, 0, 5, 5), 0.5)).detections[0].id == second


def test_absent_target_gives_an_empty_array_and_unknown_depth_nan():
    builder = DetectionBuilder()
    empty = _roundtrip(builder.build(_header(), None, 0.0))  # before init, and while absent
    assert empty.detections == [] and empty.header.stamp.sec == 12
    builder.new_target()
    assert _roundtrip(builder.build(_header(), None, 0.1)).detections == []
    msg = _roundtrip(builder.build(_header(), (1, 2, 3, 4), 0.9, point=None))
    p = msg.detections[0].results[0].pose.pose.position
    assert all(math.isnan(v) for v in (p.x, p.y, p.z))
    with pytest.raises(ValueError, match='new_target'):
        DetectionBuilder().build(_header(), (1, 2, 3, 4), 0.9)


def test_published_and_received_over_rclpy(ros_context, ros_executor, spin_until):
    """The built message type works end to end on a topic (type support, not only CDR)."""
    pub_node = Node('detections_pub', context=ros_context)
    sub_node = Node('detections_sub', context=ros_context)
    got = []
    sub_node.create_subscription(vision_msgs.Detection2DArray, '/tracker/detections',
                                 got.append, QoSProfile(depth=10))
    pub = pub_node.create_publisher(vision_msgs.Detection2DArray, '/tracker/detections',
                                    QoSProfile(depth=10))
    ros_executor.add_node(pub_node)
    ros_executor.add_node(sub_node)
    assert spin_until(lambda: pub.get_subscription_count() > 0)
    builder = DetectionBuilder()
    builder.new_target()
    pub.publish(builder.build(_header(), (4, 6, 8, 10), 0.8, Point(x=0.0, y=0.0, z=2.0)))
    assert spin_until(lambda: got)
    det = got[0].detections[0]
    assert (det.bbox.center.position.x, det.bbox.center.position.y) == (8.0, 11.0)
    assert det.results[0].pose.pose.position.z == 2.0
