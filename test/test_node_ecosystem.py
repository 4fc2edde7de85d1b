# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The node in a ROS graph, through real rclpy.

Compressed transports, ~/detections, run-time parameters (SetParameters, as ``ros2 param set``
calls it) and qos_overrides.
"""
import math

from built_interfaces import require  # noqa: I100
from fakes import FakeFeatures
from mmdff_ros.compressed import depth_to_compressed_depth, rgb_to_compressed
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.frame import IDLE, TRACKING
from mmdff_ros.ros import detections
from mmdff_ros.ros.node import TrackerNode
from mmdff_ros.tracker import MMDFFTracker
import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import ReliabilityPolicy
from sensor_msgs.msg import CompressedImage
from test_node import BEST_EFFORT, Harness, header_ns, IdentityTracker, input_reliability, \
    make_header, polygon_box, RELIABLE, status_values, synthetic_frame, WAIT

require('vision_msgs')
from vision_msgs.msg import Detection2DArray  # noqa: E402, I100

BOX = [10, 12, 20, 16]


class Recorder(IdentityTracker):
    """IdentityTracker that keeps every frame it is given (to compare the decoded pixels)."""

    def __init__(self, params=None):
        super().__init__(params)
        self.frames = []

    def initialize(self, frame, box):
        self.frames.append(frame)
        return super().initialize(frame, box)

    def track(self, frame):
        self.frames.append(frame)
        return super().track(frame)


def compressed_pair(frame, stamp_ns, codec='png', depth_codec='png'):
    """Encode the frame as compressed_image_transport / compressed_depth_image_transport do."""
    color = CompressedImage(header=make_header(stamp_ns))
    color.format, color.data = rgb_to_compressed(frame.color, codec)
    mm = np.where(np.isfinite(frame.depth), np.round(frame.depth * 1000), 0).astype(np.uint16)
    depth = CompressedImage(header=make_header(stamp_ns))
    depth.format, depth.data = depth_to_compressed_depth(mm, '16UC1', depth_codec)
    return color, depth


class CompressedHarness(Harness):
    """The Harness with the camera's colour and depth published compressed on ``topics``."""

    def __init__(self, ros_context, ros_executor, spin_until, topics, remaps=(), **params):
        self._topics, self._remaps = topics, list(remaps)
        super().__init__(ros_context, ros_executor, spin_until, image_transport='compressed',
                         depth_image_transport='compressedDepth', **params)
        d = self.driver
        d.pub_color = d.create_publisher(CompressedImage, topics[0], BEST_EFFORT)
        d.pub_depth = d.create_publisher(CompressedImage, topics[1], BEST_EFFORT)
        d.publish_frame = self._publish_compressed

    def _publish_compressed(self, frame, stamp_ns, info=True, **codecs):
        if info:
            self.driver.publish_camera_info(stamp_ns, frame.intrinsics, frame.width,
                                            frame.height)
        color, depth = compressed_pair(frame, stamp_ns, **codecs)
        self.driver.pub_depth.publish(depth)
        self.driver.pub_color.publish(color)


@pytest.fixture
def compressed(ros_context, ros_executor, spin_until, monkeypatch):
    def make(topics=('/color/image_raw/compressed', '/depth/image_raw/compressedDepth'),
             remaps=(), **params):
        if remaps:  # TrackerNode(cli_args=...): the remapping rules a launch file would give
            init = TrackerNode.__init__
            args = ['--ros-args'] + [a for rule in remaps for a in ('-r', rule)]
            monkeypatch.setattr(TrackerNode, '__init__',
                                lambda self, *a, **k: init(self, *a, cli_args=args, **k))
        h = CompressedHarness(ros_context, ros_executor, spin_until, topics, **params)
        h.wait_connected()
        h.send_camera_info()
        return h
    return make


def _subscribe(h, msg_type, topic, qos=RELIABLE):
    received = []
    h.driver.create_subscription(msg_type, topic, received.append, qos)
    assert h.spin_until(lambda: h.driver.count_publishers(topic) > 0, WAIT)
    return received


# ---------------------------------------------------------------------- compressed transports


def test_compressed_colour_and_depth_in_tracking_out(compressed):
    h = compressed(tracker_factory=Recorder, initial_bbox=BOX)
    frame = synthetic_frame(depth_m=2.0)
    stamps = [h.send(frame) for _ in range(3)]
    for stamp in stamps:
        assert polygon_box(h.bbox_for(stamp)) == tuple(BOX)
        values = status_values(h.driver.status_for(stamp)[0])
        assert values['state'] == TRACKING
        assert float(values['target_depth_m']) == pytest.approx(2.0)
    got = h.tracker.frames[-1]
    np.testing.assert_array_equal(got.color, frame.color)  # PNG: lossless, RGB order kept
    np.testing.assert_allclose(got.depth, frame.depth, rtol=1e-6)
    assert h.node.problems.snapshot() == {}


def test_jpeg_colour_and_rvl_depth_are_decoded(compressed):
    h = compressed(tracker_factory=Recorder, initial_bbox=BOX)
    frame = synthetic_frame(depth_m=1.5)
    ys, xs = np.mgrid[0:frame.height, 0:frame.width]
    frame.color[...] = np.stack([xs * 4, ys * 5, np.full_like(xs, 60)], axis=2)  # smooth: JPEG
    h.send(frame, codec='jpeg', depth_codec='rvl')
    got = h.tracker.frames[-1]
    np.testing.assert_allclose(got.depth, frame.depth, rtol=1e-6)  # mm * 0.001 in float32
    # JPEG is lossy; swapped red and blue would be off by ~70 on average
    assert np.abs(got.color.astype(int) - frame.color).mean() < 5


def test_suffix_follows_the_remapped_base_name(compressed):
    h = compressed(topics=('/cam/color/image_raw/compressed',
                           '/cam/aligned_depth_to_color/image_raw/compressedDepth'),
                   remaps=('color/image_raw:=/cam/color/image_raw',
                           'depth/image_raw:=/cam/aligned_depth_to_color/image_raw'),
                   tracker_factory=Recorder, initial_bbox=BOX)
    topics = {name for name, _ in h.node.get_topic_names_and_types()}
    assert {'/cam/color/image_raw/compressed',
            '/cam/aligned_depth_to_color/image_raw/compressedDepth'} <= topics
    stamp = h.send(synthetic_frame())
    assert polygon_box(h.bbox_for(stamp)) == tuple(BOX)


def test_corrupt_compressed_data_is_reported_and_the_node_goes_on(compressed):
    h = compressed(tracker_factory=Recorder, initial_bbox=BOX)
    h.send()
    stamp = h.next_stamp()
    color, depth = compressed_pair(synthetic_frame(), stamp)
    color.data = bytes(color.data[:40]) + b'\x00' * 200  # a truncated, garbled PNG
    h.send_camera_info()
    h.driver.pub_depth.publish(depth)
    h.driver.pub_color.publish(color)
    key = 'color/image_raw/compressed: decode'
    assert h.spin_until(lambda: h.node.problems.snapshot().get(key) == 1, WAIT), \
        h.node.problems.snapshot()
    assert any(line.startswith('color/image_raw/compressed: ') and 'frame dropped' in line
               for line in h.logs), h.logs
    h.diagnostics(lambda v: v.get(f'error {key}') == '1')
    good = h.send()
    assert polygon_box(h.bbox_for(good)) == tuple(BOX)
    assert not h.driver.status_for(stamp)


def test_unknown_transport_is_refused_at_start_up(ros_context):
    with pytest.raises(ValueError, match='image_transport must be one of raw | compressed'):
        TrackerNode(tracker_factory=IdentityTracker, context=ros_context,
                    parameter_overrides=[Parameter('image_transport', value='theora')])


# ---------------------------------------------------------------------- ~/detections


def test_detections_per_frame_with_a_new_id_after_each_init(ros_context, ros_executor,
                                                            spin_until):
    h = Harness(ros_context, ros_executor, spin_until, initial_bbox=BOX)
    h.wait_connected()
    h.send_camera_info()
    dets = _subscribe(h, Detection2DArray, '/tracker/detections')

    def for_stamp(stamp):
        assert h.spin_until(lambda: any(header_ns(d.header) == stamp for d in dets), WAIT)
        return [d for d in dets if header_ns(d.header) == stamp][-1]

    first, second = h.send(synthetic_frame(depth_m=2.0)), h.send(synthetic_frame(depth_m=2.0))
    for stamp, score in ((first, 1.0), (second, 0.9)):  # IdentityTracker: 1 at init, then 0.9
        msg = for_stamp(stamp)
        assert msg.header.frame_id == 'camera_color_optical_frame'
        (det,) = msg.detections
        assert det.id == '1'
        assert (det.bbox.center.position.x, det.bbox.center.position.y) == (20.0, 20.0)
        assert (det.bbox.size_x, det.bbox.size_y) == (20.0, 16.0)
        (hyp,) = det.results
        assert hyp.hypothesis.score == pytest.approx(score)
        assert hyp.pose.pose.position.z == pytest.approx(2.0)  # the 3-D target point
    target = [t for t in h.driver.target if header_ns(t.header) == second][-1].point
    assert (hyp.pose.pose.position.x, hyp.pose.pose.position.y) == pytest.approx(
        (target.x, target.y))
    h.send_roi([30, 20, 10, 10])
    (det,) = for_stamp(h.send()).detections
    assert det.id == '2' and det.bbox.size_x == 10.0
    h.reset()
    idle = for_stamp(h.send())
    assert idle.detections == []
    assert status_values(h.driver.status_for(header_ns(idle.header))[0])['state'] == IDLE


def test_without_vision_msgs_the_node_says_so_once(ros_context, ros_executor, spin_until,
                                                   monkeypatch, capfd):
    monkeypatch.setattr(detections, 'AVAILABLE', False)
    h = Harness(ros_context, ros_executor, spin_until, initial_bbox=BOX)
    h.wait_connected()
    h.send_camera_info()
    assert h.node.outputs.pub_detections is None
    names = {name for name, _ in h.node.get_topic_names_and_types()}
    assert '/tracker/detections' not in names and '/tracker/bbox' in names
    for _ in range(3):   # results go on without ~/detections, and without a line per result
        h.bbox_for(h.send())
    said = [line for line in capfd.readouterr().err.splitlines()
            if 'vision_msgs is not installed' in line]
    assert len(said) == 1 and '~/detections is not published' in said[0], said
    assert 'ros-jazzy-vision-msgs' in said[0]


# ---------------------------------------------------------------------- run-time parameters


def _set(h, **values):
    """Call SetParameters on /tracker as ``ros2 param set`` does; return the results."""
    client = AsyncParameterClient(h.driver, '/tracker')
    assert h.spin_until(lambda: client.services_are_ready(), WAIT)
    future = client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
    assert h.spin_until(future.done, WAIT)
    return future.result().results


def test_a_writable_tracker_setting_changes_tracking_on_the_next_frame(ros_context, ros_executor,
                                                                       spin_until):
    """segmentation.enabled false at run time: the next frame is tracked without the segment."""
    seq = generate_sequence('translation', n_frames=12, size=(160, 120))
    h = Harness(ros_context, ros_executor, spin_until,
                tracker_factory=lambda p: MMDFFTracker(p, FakeFeatures()),
                initial_bbox=[int(round(v)) for v in seq.boxes[0]])
    h.wait_connected()
    h.send_camera_info()

    def track(frame):
        stamp = h.send(frame, timeout=60.0)
        return polygon_box(h.bbox_for(stamp)), status_values(h.driver.status_for(stamp)[0])

    before = [track(frame) for frame in seq.frames[:4]]
    assert all(box is not None and v['state'] == TRACKING for box, v in before), before
    assert all('latency_segmentation_ms' in v for _, v in before[1:]), before
    (result,) = _set(h, **{'segmentation.enabled': False})
    assert result.successful, result.reason
    box, values = track(seq.frames[4])
    assert box is not None and values['state'] == TRACKING, values
    assert 'latency_segmentation_ms' not in values, values
    # a tuning constant is no ROS parameter: ros2 param set refuses it, nothing changes
    (result,) = _set(h, **{'occlusion.lost_score_ratio': 10.0})
    assert not result.successful
    assert h.node.params.occlusion.lost_score_ratio == 0.3


def test_read_only_and_bad_values_are_refused_with_a_reason(ros_context, ros_executor,
                                                            spin_until):
    h = Harness(ros_context, ros_executor, spin_until,
                tracker_factory=lambda p: MMDFFTracker(p, FakeFeatures()))
    h.wait_connected()
    (result,) = _set(h, **{'features.backbone': 'vgg16'})
    assert not result.successful and 'read-only' in result.reason
    assert 'needs a restart' in h.node.describe_parameter('features.backbone').description
    for name, value, reason in (
            ('occlusion.depth_max', -1.0, 'occlusion.depth_max must be >= 0'),
            ('detector.min_score', float('inf'), 'detector.min_score must be finite'),
            ('diagnostics_period', 0.0, 'diagnostics_period must be > 0'),
            ('depth_scale.mode', 'sideways', 'depth_scale.mode must be off, replace or combine')):
        (result,) = _set(h, **{name: value})
        assert not result.successful and reason in result.reason, (name, result.reason)
        assert h.node.get_parameter(name).value != value
    assert h.node.params.occlusion.depth_max == 10.0  # nothing reached the node
    assert h.node.params.depth_scale.mode == 'replace'


def test_node_settings_apply_at_once(ros_context, ros_executor, spin_until):
    h = Harness(ros_context, ros_executor, spin_until, initial_bbox=BOX)
    h.wait_connected()
    results = _set(h, log_throttle=7.5, slop=0.04, debug_image=False, diagnostics_period=0.5)
    assert all(r.successful for r in results), [r.reason for r in results]
    assert h.node.problems.throttle_s == 7.5
    assert h.node.sync.slop_ns == 40_000_000
    assert h.node._diagnostics_timer.timer_period_ns == 500_000_000
    assert h.node.params.debug_image is False
    h.send_camera_info()
    h.send()
    assert h.tracker.params.slop == 0.04  # the tracker got the new Params at the frame


def test_qos_overrides_of_the_inputs_work_and_others_are_unknown(ros_context, ros_executor,
                                                                 spin_until):
    """
    Apply input qos_overrides: an explicit reliability override wins over input_qos auto.

    auto would follow the reliable driver, as the other inputs do.
    """
    h = Harness(ros_context, ros_executor, spin_until, driver_qos=RELIABLE, **{
        'qos_overrides./color/image_raw.subscription.reliability': 'best_effort',
        'qos_overrides./nowhere.subscription.depth': 3})
    h.wait_connected()
    assert input_reliability(h) == [ReliabilityPolicy.BEST_EFFORT, ReliabilityPolicy.RELIABLE,
                                    ReliabilityPolicy.RELIABLE]
    h.send_camera_info()
    h.send()
    assert h.node.problems.snapshot() == {'parameters: unknown': 1}  # ./nowhere
    desc = h.node.describe_parameter('qos_overrides./color/image_raw.subscription.reliability')
    assert desc.read_only and desc.type == ParameterType.PARAMETER_STRING


def test_writable_parameters_keep_the_tracker_state():
    """
    Replace the settings of a tracking MMDFF tracker, keep its state (ROS-free).

    The controller's seam: the occlusion state machine and the depth model carry on.
    """
    from mmdff_ros.controller import TrackingController
    from mmdff_ros.params import load_params
    seq = generate_sequence('translation', n_frames=4, size=(160, 120))

    def tracking(new_params=None):
        """Track the 4 frames (``new_params`` before the last); the tracker, earlier scores."""
        tracker = MMDFFTracker(load_params(), FakeFeatures())
        controller = TrackingController(tracker)
        controller.request_init(seq.boxes[0], 'test')
        for frame in seq.frames[:3]:
            controller.step(frame)
        scores = list(tracker.occlusion.machine._scores)
        assert scores and math.isfinite(tracker.occlusion.depth_model.depth)
        if new_params is not None:
            controller.update_params(new_params)
        controller.step(seq.frames[3])
        return tracker, scores

    tracker, scores = tracking(load_params({'occlusion.occluder_threshold': 0.6,
                                            'depth_scale.smoothing': 0.4}))
    occ = tracker.occlusion
    assert occ.machine.occluder_threshold == 0.6
    assert occ.depth_scale.smoothing == 0.4 and tracker.params.occlusion.occluder_threshold == 0.6
    assert occ.machine.state == TRACKING and len(occ.machine._scores) >= len(scores)
    # The depth model's settings did not change: its state goes on as if nothing had been set.
    # The depth's velocity (the running average of its changes) tells a kept model from one
    # re-seeded on frame 4, which has the same depth but no velocity yet.
    unchanged = tracking()[0].occlusion.depth_model
    assert unchanged.velocity != 0.0
    assert (occ.depth_model.depth, occ.depth_model.velocity) == (unchanged.depth,
                                                                 unchanged.velocity)
