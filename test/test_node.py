# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The tracker node through real rclpy, in one process, launch-free.

A test node (``Driver``) publishes colour + depth + camera_info and listens to the outputs; both
spin on one executor (``ros_executor`` in conftest.py). Plumbing tests use ``IdentityTracker``
(a got-10k style stand-in, injected with ``tracker_factory``); the tracking tests use the real
tracker on generated sequences with exact ground truth.
"""
import os
from pathlib import Path
import selectors
import signal
import subprocess
import sys
import threading
import time
from types import SimpleNamespace

import cv2
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PolygonStamped
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.frame import Frame, IDLE, Intrinsics, TRACKING, TrackResult
from mmdff_ros.params import load_params
from mmdff_ros.ros.image_conversion import image_to_numpy, intrinsics_to_camera_info, \
    numpy_to_image
from mmdff_ros.ros.input_qos import CHECK_PERIOD
from mmdff_ros.ros.node import _plain, TrackerNode
import numpy as np
import pytest
from rclpy.event_handler import QoSSubscriptionEventType
from rclpy.impl.rcutils_logger import RcutilsLogger
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image, RegionOfInterest
from std_msgs.msg import Header
from std_srvs.srv import Trigger
import torch
import yaml

W, H = 64, 48
INTRINSICS = Intrinsics(60.0, 60.0, 31.5, 23.5)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT = qos_profile_sensor_data
WAIT = 15.0  # s: upper bound for anything expected to arrive (the machine may be busy)


class IdentityTracker:
    """Stand-in: reports the initial box on every frame (got-10k IdentityTracker)."""

    def __init__(self, params=None):
        self.params = params
        self.box = None
        self.debug = False
        self.debug_calls = []
        self.tracked = 0

    def _result(self, score):
        self.debug_calls.append(self.debug)
        debug = None
        if self.debug:
            debug = {'features': np.full((8, 8, 3), 100, np.uint8),
                     'response': np.linspace(0, 1, 64, dtype=np.float32).reshape(8, 8)}
        return TrackResult(self.box, score, TRACKING, timings={'total': 0.5}, debug=debug)

    def update_params(self, params):
        self.params = params

    def initialize(self, frame, box):
        self.box = tuple(box)
        return self._result(1.0)

    def track(self, frame):
        self.tracked += 1
        return self._result(0.9)

    def reset(self):
        self.box = None


def synthetic_frame(depth_m=2.0, width=W, height=H, seed=0):
    rng = np.random.default_rng(seed)
    color = rng.integers(0, 256, (height, width, 3), dtype=np.uint8)
    depth = np.full((height, width), depth_m, np.float32)
    return Frame(color, depth, INTRINSICS)


def make_header(stamp_ns, frame_id='camera_color_optical_frame'):
    header = Header(frame_id=frame_id)
    header.stamp.sec, header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return header


def header_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def color_msg(frame, stamp_ns, encoding='rgb8'):
    rgb = frame.color
    pixels = {'rgb8': rgb, 'bgr8': rgb[..., ::-1],
              'mono8': rgb.mean(axis=2).astype(np.uint8)}[encoding]
    return numpy_to_image(pixels, encoding, make_header(stamp_ns))


def depth_msg(frame, stamp_ns, encoding='16UC1'):
    d = frame.depth
    if encoding == '16UC1':
        pixels = np.where(np.isfinite(d), np.round(d * 1000), 0).astype(np.uint16)
    else:
        pixels = d.astype(np.float32)
    return numpy_to_image(pixels, encoding, make_header(stamp_ns))


class Driver(Node):
    """Publishes the camera topics and records everything the tracker node outputs."""

    def __init__(self, context, qos=BEST_EFFORT, tracker='/tracker'):
        super().__init__('test_driver', context=context)
        self.pub_color = self.create_publisher(Image, 'color/image_raw', qos)
        self.pub_depth = self.create_publisher(Image, 'depth/image_raw', qos)
        self.pub_info = self.create_publisher(CameraInfo, 'color/camera_info', qos)
        self.pub_roi = self.create_publisher(RegionOfInterest, f'{tracker}/init_roi', RELIABLE)
        self.reset_client = self.create_client(Trigger, f'{tracker}/reset')
        self.bbox, self.target, self.status, self.diagnostics, self.debug = [], [], [], [], []
        self.create_subscription(PolygonStamped, f'{tracker}/bbox', self.bbox.append, RELIABLE)
        self.create_subscription(PointStamped, f'{tracker}/target', self.target.append, RELIABLE)
        self.create_subscription(DiagnosticArray, f'{tracker}/status', self.status.append,
                                 RELIABLE)
        self.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append,
                                 RELIABLE)
        self._debug_sub = None

    def subscribe_debug(self):
        self._debug_sub = self.create_subscription(Image, '/tracker/debug_image',
                                                   self.debug.append, QoSProfile(depth=1))

    def publish_camera_info(self, stamp_ns=0, intrinsics=INTRINSICS, width=W, height=H):
        self.pub_info.publish(intrinsics_to_camera_info(intrinsics, width, height,
                                                        make_header(stamp_ns)))

    def publish_frame(self, frame, stamp_ns, color_encoding='rgb8', depth_encoding='16UC1',
                      info=True):
        if info:
            self.publish_camera_info(stamp_ns, frame.intrinsics, frame.width, frame.height)
        self.pub_depth.publish(depth_msg(frame, stamp_ns, depth_encoding))
        self.pub_color.publish(color_msg(frame, stamp_ns, color_encoding))

    def send_roi(self, box):
        x, y, w, h = (int(v) for v in box)
        self.pub_roi.publish(RegionOfInterest(x_offset=x, y_offset=y, width=w, height=h))

    def status_for(self, stamp_ns):
        return [s for s in self.status if header_ns(s.header) == stamp_ns]


def status_values(array):
    return {kv.key: kv.value for kv in array.status[0].values}


def polygon_box(poly):
    pts = poly.polygon.points
    if not pts:
        return None
    xs, ys = [p.x for p in pts], [p.y for p in pts]
    return (min(xs), min(ys), max(xs) - min(xs), max(ys) - min(ys))


def iou(a, b):
    ax, ay, aw, ah = a
    bx, by, bw, bh = b
    iw = max(0.0, min(ax + aw, bx + bw) - max(ax, bx))
    ih = max(0.0, min(ay + ah, by + bh) - max(ay, by))
    inter = iw * ih
    return inter / (aw * ah + bw * bh - inter)


class Harness:
    """
    The tracker node + a driver on one executor, ready to exchange messages.

    ``driver_qos=None``: no driver yet (``start_driver`` adds it).
    """

    def __init__(self, ros_context, ros_executor, spin_until, tracker_factory=IdentityTracker,
                 driver_qos=BEST_EFFORT, **params):
        params.setdefault('diagnostics_period', 0.2)
        params.setdefault('log_throttle', 0.0)
        self.node = TrackerNode(
            tracker_factory=tracker_factory, context=ros_context,
            parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
        self.tracker = self.node.tracker
        self.logs = []
        original = self.node.problems.log

        def record(line):
            self.logs.append(line)
            original(line)
        self.node.problems.log = record
        self.context, self.executor = ros_context, ros_executor
        ros_executor.add_node(self.node)
        if driver_qos is not None:
            self.start_driver(driver_qos)
        self.spin_until = spin_until
        self.stamp = time.time_ns()

    def start_driver(self, qos):
        """Create the driver, its publishers offering ``qos``."""
        self.driver = Driver(self.context, qos=qos)
        self.executor.add_node(self.driver)

    def connected(self, inputs=True):
        d, n = self.driver, self.node.outputs
        pubs = [d.pub_color, d.pub_depth, d.pub_info] if inputs else []
        outs = [n.pub_bbox, n.pub_status, n.pub_target, n.pub_diagnostics]
        return (all(p.get_subscription_count() > 0 for p in pubs)
                and all(p.get_subscription_count() > 0 for p in outs)
                and d.pub_roi.get_subscription_count() > 0)

    def wait_connected(self, inputs=True):
        assert self.spin_until(lambda: self.connected(inputs), WAIT), 'discovery failed'

    def handled(self, what, publish):
        """Call ``publish()`` and spin until the node's ``what`` callback has run."""
        before = self.node.stats.rates[what].total
        publish()
        assert self.spin_until(lambda: self.node.stats.rates[what].total > before, WAIT), what

    def send_camera_info(self, info=None):
        """camera_info first, so that frames never race it (the node keeps the latest)."""
        info = info or intrinsics_to_camera_info(INTRINSICS, W, H, make_header(self.stamp))
        self.handled('camera_info', lambda: self.driver.pub_info.publish(info))

    def send_roi(self, box):
        self.handled('init_roi', lambda: self.driver.send_roi(box))

    def next_stamp(self):
        self.stamp = max(self.stamp + 1000, time.time_ns())  # increasing, ~wall time
        return self.stamp

    def send(self, frame=None, timeout=WAIT, expect=True, stamp=None, **kwargs):
        """Publish one frame (a fresh stamp by default), wait for its status; returns the stamp."""
        stamp = self.next_stamp() if stamp is None else stamp
        frame = frame or synthetic_frame()
        if expect:
            self.send_camera_info(intrinsics_to_camera_info(frame.intrinsics, frame.width,
                                                            frame.height, make_header(stamp)))
        self.driver.publish_frame(frame, stamp, info=not expect, **kwargs)
        got = self.spin_until(lambda: self.driver.status_for(stamp), timeout if expect else 0.5)
        assert got == expect, f'status for the frame: expected {expect}, got {got}'
        return stamp

    def bbox_for(self, stamp):
        self.spin_until(lambda: any(header_ns(b.header) == stamp for b in self.driver.bbox), WAIT)
        return [b for b in self.driver.bbox if header_ns(b.header) == stamp][-1]

    def diagnostics(self, predicate=lambda v: True, timeout=WAIT):
        """Values of the next /diagnostics message that satisfies ``predicate``."""
        start = len(self.driver.diagnostics)

        def found():
            return any(predicate(status_values(m)) for m in self.driver.diagnostics[start:])
        assert self.spin_until(found, timeout), 'no matching /diagnostics message'
        return [status_values(m) for m in self.driver.diagnostics[start:]
                if predicate(status_values(m))][-1]

    def reset(self):
        client = self.driver.reset_client
        assert self.spin_until(client.service_is_ready, WAIT)
        future = client.call_async(Trigger.Request())
        assert self.spin_until(future.done, WAIT)
        return future.result()


@pytest.fixture
def harness(ros_context, ros_executor, spin_until):
    def make(camera_info=True, **kwargs):
        h = Harness(ros_context, ros_executor, spin_until, **kwargs)
        h.wait_connected()
        if camera_info:
            h.send_camera_info()
        return h
    return make


# ---------------------------------------------------------------------- parameters


def _yaml_entries(mapping, prefix=''):
    """tracker.yaml's nested entries as {dotted name: value}, read without mmdff_ros.params."""
    flat = {}
    for key, value in mapping.items():
        if isinstance(value, dict):
            flat.update(_yaml_entries(value, f'{prefix}{key}.'))
        else:
            flat[f'{prefix}{key}'] = value
    return flat


def test_every_yaml_parameter_is_declared_and_overrides_reach_the_tracker(harness):
    overrides = {'slop': 0.05, 'ccot.search_area_scale': 3.5}
    h = harness(**overrides)
    yaml_file = Path(__file__).resolve().parents[1] / 'config' / 'tracker.yaml'
    expected = _yaml_entries(yaml.safe_load(yaml_file.read_text())['/**']['ros__parameters'])
    # The harness's own overrides, as well as the test's.
    expected.update(overrides, diagnostics_period=0.2, log_throttle=0.0)
    ros_own = ('use_sim_time', 'start_type_description_service', 'qos_overrides.')
    names = [n for n in h.node.list_parameters([], 0).names if not n.startswith(ros_own)]
    assert {name: _plain(h.node.get_parameter(name).value) for name in names} == expected
    assert h.tracker.params.slop == 0.05 and h.tracker.params.ccot.search_area_scale == 3.5
    assert h.tracker.params.features.modalities == load_params().features.modalities
    assert h.node.sync.slop_ns == 50_000_000
    queue = h.node.describe_parameter('queue_size')  # the yaml comment, and when it applies
    assert queue.read_only and 'ApproximateTime' in queue.description
    assert 'read-only: needs a restart' in queue.description
    slop = h.node.describe_parameter('slop')
    assert not slop.read_only and 'applies from the next frame' in slop.description


def test_unknown_parameter_names_are_reported(harness):
    h = harness(slopp=0.05)  # a typo: rclpy alone would ignore it silently
    assert h.node.problems.snapshot() == {'parameters: unknown': 1}


# ---------------------------------------------------------------------- outputs and control


def test_initial_bbox_goes_with_the_first_frame_when_camera_info_follows_its_images(harness):
    """
    realsense2_camera publishes each frame's camera_info after its images.

    The first pair, formed before any camera_info, waits for it instead of being dropped, and
    the initial box applies to that first frame, not to a later one.
    """
    h = harness(initial_bbox=[10, 12, 20, 16], camera_info=False, camera_info_wait=WAIT)
    stamps = []
    for k in range(4):
        stamp = h.next_stamp()
        frame = synthetic_frame(seed=k)

        def images():
            h.driver.pub_depth.publish(depth_msg(frame, stamp))
            h.driver.pub_color.publish(color_msg(frame, stamp))
        h.handled('synced', images)  # the pair is formed: its camera_info comes only now
        stamps.append(stamp)
        if k == 0:
            continue  # frame 0's camera_info is late: two pairs wait for it, taken in order
        h.driver.publish_camera_info(stamp)
        assert h.spin_until(lambda: h.driver.status_for(stamp), WAIT), f'frame {k}: no result'
    assert all(h.driver.status_for(stamp) for stamp in stamps)
    assert status_values(h.driver.status_for(stamps[0])[0])['state'] == TRACKING
    assert polygon_box(h.bbox_for(stamps[0])) == (10, 12, 20, 16)
    assert not h.logs  # nothing dropped, nothing missed


def test_initial_bbox_outputs_carry_the_colour_header(harness):
    h = harness(initial_bbox=[10, 12, 20, 16])
    frame = synthetic_frame(depth_m=2.0)
    stamps = [h.send(frame) for _ in range(3)]
    for stamp in stamps:
        poly = h.bbox_for(stamp)
        assert poly.header.frame_id == 'camera_color_optical_frame'
        assert [(p.x, p.y) for p in poly.polygon.points] == [(10, 12), (30, 12), (30, 28),
                                                             (10, 28)]
        values = status_values(h.driver.status_for(stamp)[0])
        assert values['state'] == TRACKING
        assert float(values['target_depth_m']) == pytest.approx(2.0)
        assert float(values['end_to_end_latency_ms']) >= 0
        assert {'latency_total_ms', 'latency_tracker_ms', 'latency_queue_wait_ms'} <= set(values)
    assert h.spin_until(lambda: len(h.driver.target) >= 3, WAIT)
    target = h.driver.target[-1]
    assert header_ns(target.header) == stamps[-1]
    # centre pixel (19.5, 19.5) back-projected at 2 m with fx = fy = 60, cx = 31.5, cy = 23.5
    assert (target.point.x, target.point.y, target.point.z) == pytest.approx(
        ((19.5 - 31.5) * 2 / 60, (19.5 - 23.5) * 2 / 60, 2.0))


def test_waits_for_init_roi_then_reset_then_reinitialises(harness):
    h = harness()
    stamp = h.send()
    assert polygon_box(h.bbox_for(stamp)) is None
    assert status_values(h.driver.status_for(stamp)[0])['state'] == IDLE
    h.send_roi((4, 5, 10, 12))
    stamp = h.send()
    assert polygon_box(h.bbox_for(stamp)) == (4, 5, 10, 12)
    response = h.reset()
    assert response.success and 'init_roi' in response.message
    stamp = h.send()
    assert polygon_box(h.bbox_for(stamp)) is None
    assert status_values(h.driver.status_for(stamp)[0])['state'] == IDLE
    assert not h.driver.target or header_ns(h.driver.target[-1].header) != stamp
    h.send_roi((20, 6, 8, 8))  # re-init while idle ...
    assert polygon_box(h.bbox_for(h.send())) == (20, 6, 8, 8)
    h.send_roi((30, 20, 12, 10))  # ... and while tracking
    assert polygon_box(h.bbox_for(h.send())) == (30, 20, 12, 10)


def test_colour_encodings_and_32fc1_depth_are_accepted(harness):
    h = harness(initial_bbox=[10, 10, 20, 20])
    for color, depth in (('bgr8', '32FC1'), ('mono8', '16UC1')):
        stamp = h.send(color_encoding=color, depth_encoding=depth)
        assert polygon_box(h.bbox_for(stamp)) == (10, 10, 20, 20)
    assert not h.logs


def test_debug_image_only_while_subscribed(harness):
    h = harness(initial_bbox=[10, 10, 20, 20])
    h.send()
    assert not any(h.tracker.debug_calls) and not h.driver.debug
    h.driver.subscribe_debug()
    assert h.spin_until(lambda: h.node.outputs.pub_debug.get_subscription_count() > 0, WAIT)
    stamp = h.send()
    assert h.spin_until(lambda: h.driver.debug, WAIT)
    image = h.driver.debug[-1]
    assert image.encoding == 'bgr8' and header_ns(image.header) == stamp
    assert (image.width, image.height) == (W + H // 2, H)  # frame + a column of two panels
    pixels = image_to_numpy(image)
    # The panels show the tracker's debug arrays, nearest-resized from 8 x 8 to side x side;
    # their bottom rows lie below the label band (a black 'n/a' panel has only its label).
    side, rows = H // 2, slice(H // 2 - 4, H // 2)
    features, response = pixels[:side, W:], pixels[side:, W:]
    assert (features[rows] == 100).all()  # the uniform grey features (BGR = RGB)
    cells = np.arange(side) * 8 // side  # panel pixel -> array cell
    levels = (np.arange(64) * 255 // 63).astype(np.uint8).reshape(8, 8)  # min-max to 0..255
    jet = cv2.applyColorMap(levels, cv2.COLORMAP_JET)[np.ix_(cells, cells)]
    assert np.abs(response[rows].astype(int) - jet[rows]).max() <= 8  # one JET level
    assert h.tracker.debug_calls[-1] is True


INPUTS = ('/color/image_raw', '/depth/image_raw', '/color/camera_info')


def input_reliability(h):
    """
    List the reliability of the node's subscription to each of INPUTS, from the graph.

    None: not subscribed.
    """
    def of(topic):
        infos = [i for i in h.node.get_subscriptions_info_by_topic(topic)
                 if i.node_name == h.node.get_name()]
        assert len(infos) <= 1, infos
        return infos[0].qos_profile.reliability if infos else None
    return [of(topic) for topic in INPUTS]


@pytest.fixture
def input_qos_lines(monkeypatch):
    """
    Record the tracker's info messages that say which reliability an input uses.

    Recorded at the logger, not read back from stderr: the capture of rcutils' output missed one
    line in about 20 runs.
    """
    lines, original = [], RcutilsLogger.info

    def info(self, message, **kwargs):
        if self.name == 'tracker' and message.startswith('/') and 'input_qos' in message:
            lines.append(message)
        return original(self, message, **kwargs)
    monkeypatch.setattr(RcutilsLogger, 'info', info)
    return lines


@pytest.mark.parametrize('driver_qos,input_qos,expect', [
    (BEST_EFFORT, 'best_effort', True),   # sensor-data driver
    (RELIABLE, 'best_effort', True),      # reliable driver -> best-effort subscription works
    (RELIABLE, 'reliable', True),
    (BEST_EFFORT, 'reliable', False),     # the pitfall auto avoids: reliable gets nothing
])
def test_explicit_input_qos(ros_context, ros_executor, spin_until, input_qos_lines, driver_qos,
                            input_qos, expect):
    h = Harness(ros_context, ros_executor, spin_until, driver_qos=driver_qos,
                input_qos=input_qos, initial_bbox=[10, 10, 20, 20])
    h.wait_connected(inputs=expect)
    want = {'reliable': ReliabilityPolicy.RELIABLE, 'best_effort': ReliabilityPolicy.BEST_EFFORT}
    assert spin_until(lambda: input_reliability(h) == [want[input_qos]] * 3, WAIT), \
        input_reliability(h)
    if not expect:  # the subscription exists, yet the incompatible publisher never matches
        assert spin_until(lambda: any(
            line.startswith('color/image_raw: a publisher offers incompatible QoS (policy '
                            'RELIABILITY)') and 'set input_qos to auto or best_effort' in line
            for line in h.logs), WAIT), h.logs
        assert h.driver.pub_color.get_subscription_count() == 0
    h.send(expect=expect)
    assert input_qos_lines == [
        f'{topic}: {want[input_qos].name} (input_qos {input_qos})' for topic in INPUTS]


@pytest.mark.parametrize('driver_qos', [RELIABLE, BEST_EFFORT], ids=['reliable', 'best_effort'])
def test_auto_input_qos_follows_the_publishers(ros_context, ros_executor, spin_until,
                                               input_qos_lines, driver_qos):
    h = Harness(ros_context, ros_executor, spin_until, driver_qos=driver_qos,
                initial_bbox=[10, 10, 20, 20])  # input_qos: auto, the default
    h.wait_connected()
    assert input_reliability(h) == [driver_qos.reliability] * 3
    for _ in range(3):
        h.send()
    assert not h.logs
    why = ('every publisher (1) offers RELIABLE' if driver_qos is RELIABLE else
           '1 of 1 publishers offer BEST_EFFORT, which a reliable subscription would not receive')
    assert input_qos_lines == [  # once each: subscribed once
        f'{topic}: {driver_qos.reliability.name} (input_qos auto: {why})' for topic in INPUTS]


def test_auto_input_qos_subscribes_when_a_publisher_appears(ros_context, ros_executor,
                                                            spin_until):
    h = Harness(ros_context, ros_executor, spin_until, driver_qos=None,
                initial_bbox=[10, 10, 20, 20])
    spin_until(lambda: False, 3 * CHECK_PERIOD)  # a few checks, no publisher to follow yet
    assert input_reliability(h) == [None] * 3
    h.start_driver(RELIABLE)
    h.wait_connected()
    assert input_reliability(h) == [ReliabilityPolicy.RELIABLE] * 3
    h.send()


def test_auto_input_qos_follows_a_changing_publisher_set(ros_context, ros_executor, spin_until,
                                                         input_qos_lines):
    """
    Re-subscribe when the verdict of the publishers changes, keeping qos_overrides.

    A best-effort publisher joins a reliable one: best effort (both are received); it leaves:
    reliable again. A qos_overrides depth survives the re-subscriptions.
    """
    h = Harness(ros_context, ros_executor, spin_until, driver_qos=RELIABLE,
                initial_bbox=[10, 10, 20, 20],
                **{'qos_overrides./color/image_raw.subscription.depth': 2})
    reliable, best_effort = ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT
    h.wait_connected()
    assert input_reliability(h) == [reliable] * 3
    other = Node('other_camera', context=ros_context)
    ros_executor.add_node(other)
    extra = other.create_publisher(Image, 'color/image_raw', BEST_EFFORT)
    assert spin_until(lambda: input_reliability(h) == [best_effort, reliable, reliable], WAIT)
    assert spin_until(lambda: extra.get_subscription_count() == 1
                      and h.driver.pub_color.get_subscription_count() == 1, WAIT)
    h.send()  # from the reliable driver
    frame, stamp = synthetic_frame(seed=1), h.next_stamp()
    h.driver.pub_depth.publish(depth_msg(frame, stamp))
    extra.publish(color_msg(frame, stamp))  # from the best-effort one
    assert spin_until(lambda: h.driver.status_for(stamp), WAIT)
    other.destroy_publisher(extra)
    assert spin_until(lambda: input_reliability(h) == [reliable] * 3, WAIT)
    h.wait_connected()
    h.send()
    color = h.node._input_subscriptions[0]
    assert color.subscription.qos_profile.depth == 2
    assert 'qos_overrides./color/image_raw.subscription.reliability' not in [
        p.name for p in h.node.get_parameters_by_prefix('qos_overrides').values()]
    assert input_qos_lines[-2:] == [
        '/color/image_raw: BEST_EFFORT (input_qos auto: 1 of 2 publishers offer BEST_EFFORT, '
        'which a reliable subscription would not receive); re-subscribed',
        '/color/image_raw: RELIABLE (input_qos auto: every publisher (1) offers RELIABLE); '
        're-subscribed']


# ---------------------------------------------------------------------- real-time behaviour


class BlockingTracker(IdentityTracker):
    """
    Stand-in whose ``track`` waits until the test sets ``release``.

    A tracker slower than the camera with no clock involved, so the drops are exact.
    """

    def __init__(self, params=None):
        super().__init__(params)
        self.busy, self.release = threading.Event(), threading.Event()

    def track(self, frame):
        self.busy.set()
        if not self.release.wait(WAIT):
            raise RuntimeError('BlockingTracker was never released')
        return super().track(frame)


def _flood_a_busy_tracker(h, n_busy=11):
    """
    Initialise, let the tracker block on the next frame, publish ``n_busy`` frames meanwhile.

    Returns every stamp sent. Each frame is published once the previous one was synchronized
    (nothing is lost in the middleware), all of them while the tracker is blocked: the slot
    takes the first and each later one replaces (drops) the one before.
    """
    synced = h.node.stats.rates['synced']
    stamps = [h.send()]  # initialise (initialize does not block)

    def publish():
        before = synced.total
        stamps.append(h.next_stamp())
        h.driver.publish_frame(synthetic_frame(), stamps[-1])
        assert h.spin_until(lambda: synced.total > before, WAIT), 'pair not synchronized'
    publish()
    assert h.spin_until(h.tracker.busy.is_set, WAIT)
    for _ in range(n_busy):
        publish()
    assert not h.driver.status_for(stamps[1])  # the callbacks never waited on the worker
    h.tracker.release.set()
    assert h.spin_until(lambda: h.driver.status_for(stamps[-1]), WAIT)  # newest pair processed
    return stamps


def test_slow_tracker_processes_the_newest_pair_and_counts_drops(harness):
    h = harness(tracker_factory=BlockingTracker, initial_bbox=[10, 10, 20, 20])
    stamps = _flood_a_busy_tracker(h, n_busy=11)
    assert h.node.stats.rates['color'].total == len(stamps)
    processed = [s for s in stamps if h.driver.status_for(s)]
    assert processed == [stamps[0], stamps[1], stamps[-1]]  # init, the blocked one, the newest
    assert h.tracker.tracked == 2
    values = h.diagnostics(lambda v: v['processed'] == '3')
    assert values['dropped_pairs'] == '10'  # 11 offered while busy, one kept


class SlowInitTracker(IdentityTracker):
    """
    Stand-in whose ``initialize`` waits until the test sets ``release`` (C-COT's training).

    Its first ``track`` waits for ``release_track`` (set at once unless a test clears it).
    """

    def __init__(self, params=None):
        super().__init__(params)
        self.busy, self.release = threading.Event(), threading.Event()
        self.tracking, self.release_track = threading.Event(), threading.Event()
        self.release_track.set()

    def initialize(self, frame, box):
        self.busy.set()
        if not self.release.wait(WAIT):
            raise RuntimeError('SlowInitTracker was never released')
        return super().initialize(frame, box)

    def track(self, frame):
        self.tracking.set()
        if not self.release_track.wait(WAIT):
            raise RuntimeError('SlowInitTracker.track was never released')
        return super().track(frame)


def test_pairs_that_came_during_the_initialisation_are_caught_up_in_order(harness):
    """
    catch_up_frames of them in order, then the newest: no jump right after the first box.

    A camera_info arriving during the catch-up (one per frame, as drivers send them) does not
    end it.
    """
    h = harness(tracker_factory=SlowInitTracker, initial_bbox=[10, 10, 20, 20],
                catch_up_frames=4)
    h.tracker.release_track.clear()
    synced = h.node.stats.rates['synced']
    stamps = [h.next_stamp()]
    h.driver.publish_frame(synthetic_frame(), stamps[0])
    assert h.spin_until(h.tracker.busy.is_set, WAIT)
    for _ in range(9):   # while initialising
        before = synced.total
        stamps.append(h.next_stamp())
        h.driver.publish_frame(synthetic_frame(), stamps[-1])
        assert h.spin_until(lambda: synced.total > before, WAIT), 'pair not synchronized'
    h.tracker.release.set()
    assert h.spin_until(h.tracker.tracking.is_set, WAIT)  # the first caught-up pair
    h.send_camera_info()
    h.tracker.release_track.set()
    assert h.spin_until(lambda: h.driver.status_for(stamps[-1]), WAIT)
    processed = [s for s in stamps if h.driver.status_for(s)]
    assert processed == stamps[:5] + [stamps[-1]]   # init, 4 in order, the newest
    assert h.tracker.tracked == 5
    values = h.diagnostics(lambda v: v['processed'] == '6')
    assert values['dropped_pairs'] == '4'


def test_only_the_pairs_the_worker_takes_are_decoded(harness, monkeypatch):
    from mmdff_ros.ros import inputs
    decoded = {'color': [], 'depth': []}

    def counting(key, decode):
        def wrapper(msg):
            decoded[key].append(header_ns(msg.header))
            return decode(msg)
        return wrapper
    monkeypatch.setattr(inputs, 'decode_color', counting('color', inputs.decode_color))
    monkeypatch.setattr(inputs, 'decode_depth', counting('depth', inputs.decode_depth))
    h = harness(tracker_factory=BlockingTracker, initial_bbox=[10, 10, 20, 20])
    stamps = _flood_a_busy_tracker(h, n_busy=11)
    processed = [s for s in stamps if h.driver.status_for(s)]
    assert len(processed) < len(stamps)  # pairs were dropped ...
    assert decoded['color'] == decoded['depth'] == processed  # ... and never decoded


def test_diagnostics_report_rates_device_and_model(harness):
    h = harness(initial_bbox=[10, 10, 20, 20])
    for _ in range(3):
        h.send()
    values = h.diagnostics(lambda v: v['processed'] == '3')
    assert values['model'].startswith(load_params().features.backbone)
    for key in ('color_rate_hz', 'depth_rate_hz', 'synced_rate_hz', 'processed_rate_hz',
                'dropped_pairs', 'sync_unmatched_color', 'errors_total', 'latency_mean_ms'):
        assert key in values
    assert values['errors_total'] == '0'


def test_messages_the_middleware_reports_lost_are_counted_per_topic(harness):
    """
    A message_lost event of an input (DDS dropped samples) shows in /diagnostics per topic.

    The event is raised through the handler rclpy registered on the node's own subscription (a
    real loss cannot be provoked deterministically in one process).
    """
    h = harness(initial_bbox=[10, 10, 20, 20], log_throttle=60.0)
    sub = next(s for s in h.node._input_subscriptions if s.topic.endswith('color/image_raw'))
    lost = [e for e in sub.subscription.event_handlers
            if e.event_type == QoSSubscriptionEventType.RCL_SUBSCRIPTION_MESSAGE_LOST]
    assert len(lost) == 1
    lost[0].callback(SimpleNamespace(total_count=3, total_count_change=3))
    lost[0].callback(SimpleNamespace(total_count=5, total_count_change=2))
    values = h.diagnostics(lambda v: v.get('lost color/image_raw') == '5')
    assert values['lost depth/image_raw'] == '0' and values['errors_total'] == '0'
    warned = [line for line in h.logs if 'middleware lost' in line]
    assert len(warned) == 1, warned   # the second loss within log_throttle is not logged
    assert 'lost 3 message(s)' in warned[0] and 'fastdds_large_frames.xml' in warned[0]


def test_diagnostics_name_the_device_the_weights_are_on(harness):
    """``device`` is the real one (tracker.yaml says ``auto``), read from the model's weights."""
    h = harness(tracker_factory=None)
    weights = next(h.tracker.features.net.parameters()).device
    values = h.diagnostics()
    device = torch.device(values['device'])  # raises for 'auto'
    if device.type == 'cuda' and device.index is None:
        device = torch.device('cuda', torch.cuda.current_device())
    assert device == weights, (values['device'], weights)
    assert h.driver.diagnostics[-1].status[0].hardware_id == values['device']


def _run_main(*ros_args, until=None, timeout=60.0, stop=signal.SIGINT):
    """Run the ``tracker`` entry point in a subprocess; send ``stop`` once ``until`` printed."""
    # PYTHONFAULTHANDLER: a crash prints the Python stacks of all threads into the output
    env = dict(os.environ, PYTHONUNBUFFERED='1', RCUTILS_LOGGING_BUFFERED_STREAM='0',
               PYTHONFAULTHANDLER='1')
    proc = subprocess.Popen([sys.executable, '-m', 'mmdff_ros.ros.node', '--ros-args',
                             *ros_args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=env)
    out = []
    try:
        if until is not None:
            deadline = time.monotonic() + timeout
            with selectors.DefaultSelector() as sel:
                sel.register(proc.stdout, selectors.EVENT_READ)
                while time.monotonic() < deadline and not any(until in line for line in out):
                    if sel.select(timeout=1.0):
                        line = proc.stdout.readline()
                        if not line:
                            break
                        out.append(line)
            assert any(until in line for line in out), ''.join(out)
            proc.send_signal(stop)
        rest, _ = proc.communicate(timeout=timeout)
    finally:  # never leave a node running behind a failed test
        proc.kill()
    return proc.returncode, ''.join(out) + rest


@pytest.mark.parametrize('stop', [signal.SIGINT, signal.SIGTERM], ids=['ctrl_c', 'sigterm'])
def test_main_runs_until_ctrl_c_and_exits_cleanly(stop):
    """Ctrl-C and ros2 launch's SIGTERM end the node with status 0 and no traceback."""
    rc, out = _run_main('-r', '__node:=tracker_main', until='tracking on', stop=stop)
    assert rc == 0 and 'Traceback' not in out and 'Fatal Python error' not in out, out


def test_main_rejects_a_bad_parameter_with_a_clear_message():
    rc, out = _run_main('-p', 'queue_size:=0', '-r', '__node:=tracker_bad')
    assert rc == 1 and 'queue_size must be >= 1, got 0' in out and 'Traceback' not in out, out


def test_destroy_stops_the_worker(ros_context):
    node = TrackerNode(tracker_factory=IdentityTracker, context=ros_context)
    assert node._worker.is_alive()
    node.destroy_node()
    assert not node._worker.is_alive()


# ---------------------------------------------------------------------- the real tracker


def _track(h, frames):
    """
    Publish each frame and wait for its result (lock-step: no drops).

    Returns (stamp, box from ~/bbox, ~/status values) per frame; ``bbox_for(stamp)`` only
    accepts outputs whose header carries that frame's stamp.
    """
    out = []
    for frame in frames:
        stamp = h.send(frame, timeout=60.0)
        out.append((stamp, polygon_box(h.bbox_for(stamp)),
                    status_values(h.driver.status_for(stamp)[0])))
    return out


def _real_harness(harness, first_box):
    return harness(tracker_factory=None, initial_bbox=[int(round(v)) for v in first_box])


def test_real_tracker_follows_a_generated_sequence(harness):
    seq = generate_sequence('translation', n_frames=40, size=(160, 120))
    frames, truth = seq.frames[::4], seq.boxes[::4]  # ~2.5 px per frame
    h = _real_harness(harness, truth[0])
    h.driver.subscribe_debug()
    assert h.spin_until(lambda: h.node.outputs.pub_debug.get_subscription_count() > 0, WAIT)
    results = _track(h, frames)
    ious = [iou(box, gt) if box else 0.0 for (_, box, _), gt in zip(results, truth)]
    static = [iou(truth[0], gt) for gt in truth]  # a tracker that never moves
    assert sum(i > 0.5 for i in static) <= 0.3 * len(truth)
    assert sum(i > 0.5 for i in ious) >= 0.8 * len(truth), ious
    assert all(v['state'] == TRACKING for _, _, v in results)
    assert h.spin_until(lambda: len(h.driver.target) >= len(frames) - 1, WAIT)
    z = [t.point.z for t in h.driver.target]
    assert 1.5 < np.median(z) < 3.0  # the target moves at 1.95-2.45 m
    assert h.spin_until(lambda: h.driver.debug, WAIT)
    debug = image_to_numpy(h.driver.debug[-1])
    side = 120 // 2
    features, response = debug[20:side, 160:], debug[side + 20:2 * side, 160:]  # below labels
    assert (features.max(axis=2) > 0).mean() > 0.3  # a real panel, not the black 'n/a' one
    assert (response.max(axis=2) > 0).mean() > 0.9  # JET colour map: no black pixels
    latencies = [float(v['end_to_end_latency_ms']) for _, _, v in results[1:]]
    print(f'\nnode end-to-end latency, {seq.name} 160x120 lock-step: median '
          f'{np.median(latencies):.0f} ms, max {max(latencies):.0f} ms')


def test_real_tracker_reports_absent_target_while_occluded(harness):
    seq = generate_sequence('full_occlusion', n_frames=20, size=(160, 120))
    h = _real_harness(harness, seq.boxes[0])
    results = _track(h, seq.frames)
    hidden = [i for i, gt in enumerate(seq.boxes) if gt is None]
    before = range(1, hidden[0] - 1)
    assert len(hidden) >= 3 and len(before) >= 4
    assert sum(results[i][1] is not None and iou(results[i][1], seq.boxes[i]) > 0.5
               for i in before) >= 0.75 * len(before)
    empty = [results[i][1] is None for i in hidden]
    assert sum(empty) >= 0.5 * len(hidden), empty
    assert all(results[i][2]['state'] != TRACKING for i in hidden if results[i][1] is None)
    after = range(hidden[-1] + 3, len(seq.frames))  # re-detected once visible again
    assert sum(results[i][1] is not None and iou(results[i][1], seq.boxes[i]) > 0.5
               for i in after) >= 0.5 * len(after)
    print('\nstates:', ' '.join(v['state'] for _, _, v in results))
