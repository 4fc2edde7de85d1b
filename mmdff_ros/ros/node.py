"""The ``tracker`` node: synchronized RGB-D in, MMDFF tracking results out.

Topics (relative, remap per driver; see the README):
  in   color/image_raw (rgb8 | bgr8 | rgba8 | bgra8 | mono8), depth/image_raw (16UC1 mm or 32FC1 m,
       registered to colour), color/camera_info (latest kept), ~/init_roi (RegionOfInterest)
  out  ~/bbox (PolygonStamped), ~/target (PointStamped), ~/status (DiagnosticArray per frame),
       ~/debug_image (bgr8, only while subscribed), /diagnostics (every diagnostics_period s)
  srv  ~/reset (std_srvs/Trigger)

Callbacks only convert and check messages and feed the synchronizer; a worker thread tracks the
newest synchronized pair (a size-1 slot: older unprocessed pairs are dropped and counted), so the
executor stays responsive when tracking is slower than the camera (the camera_calibration design).
Every parameter of config/tracker.yaml is declared here; the tracker gets them through
``mmdff_ros.params``.
"""
from __future__ import annotations

import array
from dataclasses import dataclass
import math
from pathlib import Path
import sys
import threading
import time
import traceback
from typing import Any, Callable, Optional

import cv2
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, Point32, PointStamped, PolygonStamped
import numpy as np
from rcl_interfaces.msg import ParameterDescriptor
import rclpy
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSPolicyKind, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image, RegionOfInterest
from std_msgs.msg import Header
from std_srvs.srv import Trigger

from mmdff_ros.frame import (Frame, IDLE, InputError, LOST, OCCLUDED, TRACKING, TrackResult,
                             validate_box)
from mmdff_ros.params import load_params, parameter_descriptions, Params
from mmdff_ros.ros.diagnostics import (ERROR, make_array, make_status, OK, ProblemLog, RateMeter,
                                       WARN)
from mmdff_ros.ros.image_conversion import (camera_info_to_intrinsics, color_to_rgb,
                                            depth_to_metres, ImageConversionError,
                                            numpy_to_image)
from mmdff_ros.ros.sync import ApproximateTimeSync

COLOR_TOPIC = 'color/image_raw'
DEPTH_TOPIC = 'depth/image_raw'
INFO_TOPIC = 'color/camera_info'
ROI_TOPIC = '~/init_roi'
PAIR = f'{COLOR_TOPIC} + {DEPTH_TOPIC}'
OUTPUT_QOS = QoSProfile(depth=10)  # reliable: results must not be lost


class NodeConfigError(ValueError):
    """A node parameter with an unusable value (the message names it)."""


def stamp_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _plain(value: Any) -> Any:
    """Convert rclpy's array.array / tuple parameter values to the lists params expects."""
    return list(value) if isinstance(value, (array.array, tuple, list)) else value


def declare_all_parameters(node: Node) -> Params:
    """Declare every entry of tracker.yaml (defaults from the yaml only) and read them back."""
    defaults = load_params().flat()
    comments = parameter_descriptions()
    for name, value in defaults.items():
        descriptor = ParameterDescriptor(
            description=comments.get(name, '') + ' (tracker.yaml; read once at start-up)',
            read_only=True, dynamic_typing=isinstance(value, list) and not value)
        node.declare_parameter(name, value, descriptor)
    return load_params({name: _plain(node.get_parameter(name).value) for name in defaults})


def _check_node_params(p: Params) -> None:
    if p.queue_size < 1:
        raise NodeConfigError(f'queue_size must be >= 1, got {p.queue_size}')
    if not p.slop >= 0:
        raise NodeConfigError(f'slop must be >= 0 s, got {p.slop}')
    if not p.diagnostics_period > 0:
        raise NodeConfigError(f'diagnostics_period must be > 0 s, got {p.diagnostics_period}')
    if not p.log_throttle >= 0:
        raise NodeConfigError(f'log_throttle must be >= 0 s, got {p.log_throttle}')
    if len(p.initial_bbox) != 4:
        raise NodeConfigError(f'initial_bbox must be [x, y, w, h], got {p.initial_bbox}')


def box_corners(box) -> list[Point32]:
    x, y, w, h = box
    return [Point32(x=float(px), y=float(py), z=0.0)
            for px, py in ((x, y), (x + w, y), (x + w, y + h), (x, y + h))]


def target_point(box, depth_m: float, intrinsics) -> Point:
    """Back-project the box centre at ``depth_m`` into the colour optical frame (metres).

    Pixel i spans [i, i+1) in box coordinates and has its centre at i in the camera model (the
    OpenCV/ROS convention of K), hence the 0.5 shift.
    """
    x, y, w, h = box
    u, v = x + w / 2.0 - 0.5, y + h / 2.0 - 0.5
    return Point(x=(u - intrinsics.cx) * depth_m / intrinsics.fx,
                 y=(v - intrinsics.cy) * depth_m / intrinsics.fy, z=float(depth_m))


def median_depth(depth: np.ndarray, box) -> Optional[float]:
    """Median of the valid depth inside the box, None when none is valid."""
    x, y, w, h = box
    crop = depth[max(int(y), 0):max(int(math.ceil(y + h)), 0),
                 max(int(x), 0):max(int(math.ceil(x + w)), 0)]
    valid = crop[np.isfinite(crop)]
    return float(np.median(valid)) if valid.size else None


STATE_COLOURS = {TRACKING: (0, 200, 0), OCCLUDED: (0, 160, 255), LOST: (0, 0, 255),
                 IDLE: (200, 200, 200)}  # BGR


def _panel(image: Optional[np.ndarray], side: int, label: str) -> np.ndarray:
    """Draw a side x side BGR panel of a uint8 image (grey, RGB) or a float map (min-max, JET)."""
    if image is None or not isinstance(image, np.ndarray) or image.ndim not in (2, 3) \
            or image.size == 0:
        panel = np.zeros((side, side, 3), np.uint8)
        label += ': n/a'
    else:
        if image.dtype != np.uint8:
            img = np.nan_to_num(image.astype(np.float32), nan=0.0, posinf=0.0, neginf=0.0)
            span = float(img.max() - img.min())
            img = ((img - img.min()) * (255.0 / span if span > 0 else 0.0)).astype(np.uint8)
            img = cv2.applyColorMap(img if img.ndim == 2 else img[..., 0], cv2.COLORMAP_JET)
        elif image.ndim == 2:
            img = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        else:
            img = cv2.cvtColor(np.ascontiguousarray(image[..., :3]), cv2.COLOR_RGB2BGR)
        panel = cv2.resize(img, (side, side), interpolation=cv2.INTER_NEAREST)
    (tw, th), _ = cv2.getTextSize(label, cv2.FONT_HERSHEY_SIMPLEX, 0.4, 1)
    cv2.rectangle(panel, (0, 0), (tw + 8, th + 8), (0, 0, 0), -1)  # legible on any panel
    cv2.putText(panel, label, (4, th + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1,
                cv2.LINE_AA)
    return panel


def render_debug(rgb: np.ndarray, result: TrackResult) -> np.ndarray:
    """Draw the debug image: the frame (BGR) with box, state and score, then two panels.

    To the right: the fused-feature and response-map panels from ``result.debug`` (n/a when
    the tracker gave none).
    """
    frame = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    colour = STATE_COLOURS.get(result.state, (255, 255, 255))
    if result.box is not None:
        x, y, w, h = result.box
        cv2.rectangle(frame, (int(round(x)), int(round(y))),
                      (int(round(x + w)) - 1, int(round(y + h)) - 1), colour, 2)
    cv2.putText(frame, f'{result.state} score {result.score:.2f}', (8, 22),
                cv2.FONT_HERSHEY_SIMPLEX, 0.6, colour, 2, cv2.LINE_AA)
    height = frame.shape[0]
    side = max(height // 2, 1)
    debug = result.debug if isinstance(result.debug, dict) else {}
    column = np.vstack([_panel(debug.get('features'), side, 'fused features (eq. 1-2)'),
                        _panel(debug.get('response'), side, 'response')])
    if column.shape[0] < height:
        column = np.vstack([column, np.zeros((height - column.shape[0], side, 3), np.uint8)])
    return np.hstack([frame, column[:height]])


@dataclass
class _Pair:
    header: Header
    rgb: np.ndarray
    depth_header: Header
    depth: np.ndarray
    synced_at: float  # time.perf_counter() when the pair was formed


class TrackerNode(Node):
    """RGB-D single-object tracker node (see the module docstring for the interface)."""

    def __init__(self, tracker_factory: Optional[Callable[[Params], Any]] = None,
                 node_name: str = 'tracker', **node_kwargs):
        super().__init__(node_name, **node_kwargs)
        self.params = declare_all_parameters(self)
        p = self.params
        _check_node_params(p)
        self.problems = ProblemLog(self.get_logger().warning, p.log_throttle)
        # rclpy silently ignores overrides of undeclared names: a typo would go unnoticed.
        for name in sorted(set(getattr(self, '_parameter_overrides', {})) - set(p.flat())):
            if name != 'use_sim_time' and not name.startswith('qos_overrides.'):
                self.problems.report('parameters', 'unknown', f'{name!r} is not a parameter '
                                     'of this node (see config/tracker.yaml)', 'ignored')
        if tracker_factory is None:
            from mmdff_ros.tracker import MMDFFTracker as tracker_factory
        self.tracker = tracker_factory(p)
        # Build the feature model now (the MMDFF tracker does it lazily): loading weights takes
        # seconds that would otherwise delay the first frame, and bad settings surface here.
        features = getattr(self.tracker, 'features', None)
        self.device = str(getattr(features, 'device', getattr(self.tracker, 'device', p.device)))
        self.model = f'{p.features.backbone} [{", ".join(p.features.modalities)}]'

        # State shared between callbacks and the worker (guarded by _cond).
        self._cond = threading.Condition()
        self._slot: Optional[_Pair] = None
        self._stopping = False
        self._pending_reset = False
        self._pending_box: Optional[tuple[tuple, str]] = self._initial_box_request()
        self._epoch = 0  # bumped by every command: results of older commands are discarded
        self._camera_info = None  # (Intrinsics, width, height)
        self._last_color_stamp: Optional[int] = None
        self._image_size: Optional[tuple[int, int]] = None  # (width, height) of the last frame
        self.state = IDLE
        self.counts = {'dropped_pairs': 0, 'discarded_results': 0, 'processed': 0,
                       f'lost {COLOR_TOPIC}': 0, f'lost {DEPTH_TOPIC}': 0,
                       f'lost {INFO_TOPIC}': 0}  # lost: reported missing by the middleware
        self._latencies: list[float] = []
        self._processing: list[float] = []
        self.rates = {k: RateMeter() for k in ('color', 'depth', 'camera_info', 'init_roi',
                                               'synced', 'processed')}

        self.sync = ApproximateTimeSync(2, p.queue_size, p.slop, self._on_pair)
        in_qos = (QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE) if p.reliable_qos
                  else qos_profile_sensor_data)
        for msg_type, topic, callback in ((Image, COLOR_TOPIC, self._on_color),
                                          (Image, DEPTH_TOPIC, self._on_depth),
                                          (CameraInfo, INFO_TOPIC, self._on_camera_info)):
            self.create_subscription(msg_type, topic, callback, in_qos,
                                     event_callbacks=self._input_events(topic))
        self.create_subscription(RegionOfInterest, ROI_TOPIC, self._on_init_roi, OUTPUT_QOS)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.pub_bbox = self.create_publisher(PolygonStamped, '~/bbox', OUTPUT_QOS)
        self.pub_target = self.create_publisher(PointStamped, '~/target', OUTPUT_QOS)
        self.pub_status = self.create_publisher(DiagnosticArray, '~/status', OUTPUT_QOS)
        self.pub_debug = self.create_publisher(Image, '~/debug_image', QoSProfile(depth=1))
        self.pub_diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', OUTPUT_QOS)
        self.create_timer(p.diagnostics_period, self._publish_diagnostics)

        self._worker = threading.Thread(target=self._work, name='mmdff_tracker', daemon=True)
        self._worker.start()
        self.get_logger().info(
            f'tracking on {self.device}, model {self.model}; inputs '
            f'{"reliable" if p.reliable_qos else "best-effort (sensor data)"} QoS, sync '
            f'queue {p.queue_size}, slop {p.slop} s; '
            + ('initial box ' + str(list(p.initial_bbox)) if self._pending_box
               else 'waiting for a box on ' + self.resolve_topic_name(ROI_TOPIC)))

    # ------------------------------------------------------------------ input callbacks
    def _initial_box_request(self):
        box = list(self.params.initial_bbox)
        return None if box[2] == 0 or box[3] == 0 else (tuple(box), 'initial_bbox')

    def _input_events(self, topic: str) -> SubscriptionEventCallbacks:
        def lost(info) -> None:
            with self._cond:
                self.counts[f'lost {topic}'] += int(info.total_count_change)

        def incompatible(info) -> None:
            policy = QoSPolicyKind(info.last_policy_kind).name
            hint = ('the node subscribes RELIABLE (reliable_qos: true) and the publisher is '
                    'best-effort: set reliable_qos to false' if self.params.reliable_qos
                    else "check the publisher's QoS")
            self.problems.report(topic, 'incompatible_qos', f'a publisher offers incompatible '
                                 f'QoS (policy {policy}); {hint}', 'no messages from it')
        return SubscriptionEventCallbacks(message_lost=lost, incompatible_qos=incompatible)

    def _on_color(self, msg: Image) -> None:
        self.rates['color'].tick()
        stamp = stamp_ns(msg.header.stamp)
        if stamp == 0:
            self.problems.report(COLOR_TOPIC, 'zero_stamp', 'header stamp is zero, so it cannot '
                                 'be matched with depth (driver bug?)', 'frame kept')
        else:
            last, self._last_color_stamp = self._last_color_stamp, stamp
            if last is not None and stamp < last:
                self.problems.report(COLOR_TOPIC, 'stamp_backwards',
                                     f'stamp jumped back by {(last - stamp) / 1e9:.3f} s (bag '
                                     'loop or restarted source)',
                                     'synchronizer and tracker reset')
                self.sync.reset()
                self._command(reset=True, box=self._initial_box_request())
        try:
            rgb = color_to_rgb(msg)
        except ImageConversionError as exc:
            self.problems.report(COLOR_TOPIC, exc.problem, str(exc), 'frame dropped')
            return
        self.sync.add(0, stamp, (msg.header, rgb))

    def _on_depth(self, msg: Image) -> None:
        self.rates['depth'].tick()
        try:
            depth = depth_to_metres(msg)
        except ImageConversionError as exc:
            self.problems.report(DEPTH_TOPIC, exc.problem, str(exc), 'frame dropped')
            return
        if not np.isfinite(depth).any():
            self.problems.report(DEPTH_TOPIC, 'all_invalid', 'every depth pixel is invalid '
                                 '(0, NaN or inf)', 'frame dropped')
            return
        self.sync.add(1, stamp_ns(msg.header.stamp), (msg.header, depth))

    def _on_camera_info(self, msg: CameraInfo) -> None:
        self.rates['camera_info'].tick()
        try:
            intrinsics = camera_info_to_intrinsics(msg)
        except ImageConversionError as exc:
            self.problems.report(INFO_TOPIC, exc.problem, str(exc),
                                 'message ignored (the last valid camera_info stays in use)')
            return
        with self._cond:
            self._camera_info = (intrinsics, int(msg.width), int(msg.height))

    def _on_pair(self, color, depth) -> None:
        self.rates['synced'].tick()
        pair = _Pair(color[0], color[1], depth[0], depth[1], time.perf_counter())
        with self._cond:
            if self._slot is not None:
                self.counts['dropped_pairs'] += 1  # the worker is busy: keep only the newest
            self._slot = pair
            self._cond.notify()

    # ------------------------------------------------------------------ control
    def _command(self, reset: bool = False, box=None) -> None:
        with self._cond:
            if reset:
                self._pending_reset = True
                self._pending_box = None
            if box is not None:
                self._pending_box = box
            self._epoch += 1

    def _on_init_roi(self, msg: RegionOfInterest) -> None:
        self.rates['init_roi'].tick()
        box = (int(msg.x_offset), int(msg.y_offset), int(msg.width), int(msg.height))
        if self._image_size is not None:  # reject at once when the image size is known
            try:
                validate_box(box, *self._image_size)
            except InputError as exc:
                self.problems.report(ROI_TOPIC, 'bad_box', str(exc), 'request rejected')
                return
        self._command(box=(box, ROI_TOPIC))
        self.get_logger().info(f'{ROI_TOPIC}: box {list(box)} applies to the next frame')

    def _on_reset(self, request, response):
        self._command(reset=True)
        self.get_logger().info('~/reset: target forgotten; waiting for ~/init_roi')
        response.success = True
        response.message = 'target forgotten; send a box on ~/init_roi to track again'
        return response

    # ------------------------------------------------------------------ worker
    def _work(self) -> None:
        while True:
            with self._cond:
                while self._slot is None and not self._stopping:
                    self._cond.wait()
                if self._stopping:
                    return
                pair, self._slot = self._slot, None
                reset, self._pending_reset = self._pending_reset, False
                box, self._pending_box = self._pending_box, None
                epoch = self._epoch
                camera_info = self._camera_info
            try:
                self._process(pair, camera_info, reset, box, epoch)
            except Exception as exc:  # the node must survive anything the tracker raises
                where = traceback.extract_tb(exc.__traceback__)[-1]
                self.problems.report('tracker', 'exception', f'{type(exc).__name__}: {exc} (at '
                                     f'{Path(where.filename).name}:{where.lineno} in '
                                     f'{where.name})', 'frame dropped')

    def _frame(self, pair: _Pair, camera_info) -> Optional[Frame]:
        """Build the Frame of a synchronized pair; None (reported) when it is unusable."""
        h, w = pair.rgb.shape[:2]
        if pair.depth.shape != (h, w):
            dh, dw = pair.depth.shape
            self.problems.report(PAIR, 'size_mismatch', f'colour {w}x{h} and depth {dw}x{dh} '
                                 'differ: use depth registered (aligned) to colour',
                                 'frame dropped')
            return None
        if pair.header.frame_id != pair.depth_header.frame_id:
            self.problems.report(PAIR, 'frame_id_mismatch', f'colour frame_id '
                                 f'{pair.header.frame_id!r} != depth frame_id '
                                 f'{pair.depth_header.frame_id!r}: is the depth registered?',
                                 'frame kept')
        if camera_info is None:
            self.problems.report(INFO_TOPIC, 'missing', 'no valid camera_info received yet '
                                 "(is the driver's camera_info remapped to color/camera_info?)",
                                 'frame dropped')
            return None
        intrinsics, info_w, info_h = camera_info
        if (info_w, info_h) != (0, 0) and (info_w, info_h) != (w, h):
            self.problems.report(INFO_TOPIC, 'size_mismatch', f'camera_info is for {info_w}x'
                                 f'{info_h} but the colour image is {w}x{h}', 'frame dropped')
            return None
        try:
            return Frame(pair.rgb, pair.depth, intrinsics,
                         stamp=stamp_ns(pair.header.stamp) / 1e9)
        except InputError as exc:
            self.problems.report(PAIR, 'invalid_frame', str(exc), 'frame dropped')
            return None

    def _process(self, pair: _Pair, camera_info, reset: bool, box, epoch: int) -> None:
        started = time.perf_counter()
        frame = self._frame(pair, camera_info)
        if reset:
            self.tracker.reset()
            self.state = IDLE
        if frame is None:
            if box is not None:  # keep the request for the next usable frame
                with self._cond:
                    if self._pending_box is None and self._epoch == epoch:
                        self._pending_box = box
            return
        self._image_size = (frame.width, frame.height)
        want_debug = self.params.debug_image and self.pub_debug.get_subscription_count() > 0
        self.tracker.debug = want_debug
        result = None
        if box is not None:
            (x, y, bw, bh), source = box
            try:
                checked = validate_box((x, y, bw, bh), frame.width, frame.height)
            except InputError as exc:
                self.problems.report(source, 'bad_box', str(exc), 'request rejected')
            else:
                try:
                    result = self.tracker.initialize(frame, checked)
                    self.get_logger().info(f'{source}: tracking from box {list(box[0])}')
                except InputError as exc:  # e.g. nothing trackable in the box
                    self.problems.report(source, 'rejected_by_tracker', str(exc),
                                         'request rejected; waiting for a new box')
                    self.tracker.reset()
                    self.state = IDLE
        if result is None:
            if self.state == IDLE:
                result = TrackResult(box=None, score=0.0, state=IDLE)
            else:
                try:
                    result = self.tracker.track(frame)
                except InputError as exc:
                    self.problems.report('tracker', 'input_error', str(exc), 'frame dropped')
                    return
        tracked = time.perf_counter()
        with self._cond:
            if self._epoch != epoch:  # a reset/init arrived meanwhile: this result is stale
                self.counts['discarded_results'] += 1
                return
        self.state = result.state
        self._publish(pair, frame, result, {
            'queue_wait': (started - pair.synced_at) * 1e3,
            'tracker': (tracked - started) * 1e3}, want_debug)

    # ------------------------------------------------------------------ outputs
    def _publish(self, pair: _Pair, frame: Frame, result: TrackResult,
                 node_timings: dict[str, float], want_debug: bool) -> None:
        header = pair.header
        box = result.box
        polygon = PolygonStamped(header=header)
        if box is not None:
            polygon.polygon.points = box_corners(box)
        depth = None
        if box is not None:
            depth = result.target_depth
            if depth is None or not math.isfinite(depth):
                depth = median_depth(frame.depth, box)
        latency_ms = (self.get_clock().now().nanoseconds - stamp_ns(header.stamp)) / 1e6
        self.pub_bbox.publish(polygon)
        if box is not None and depth is not None:
            self.pub_target.publish(PointStamped(
                header=header, point=target_point(box, depth, frame.intrinsics)))
        if want_debug:
            self.pub_debug.publish(numpy_to_image(render_debug(frame.color, result), 'bgr8',
                                                  header))
        values = {'state': result.state, 'score': float(result.score),
                  'box': list(box) if box is not None else None, 'target_depth_m': depth,
                  'end_to_end_latency_ms': latency_ms}
        for stage, ms in {**result.timings, **node_timings}.items():
            values[f'latency_{stage}_ms'] = float(ms)
        level = OK if result.state in (TRACKING, IDLE) else WARN
        self.pub_status.publish(make_array(header, [make_status(
            f'{self.get_name()}: frame', level, result.state, values, self.device)]))
        self.rates['processed'].tick()
        with self._cond:
            self.counts['processed'] += 1
            self._latencies.append(latency_ms)
            self._processing.append(node_timings['tracker'])

    def _publish_diagnostics(self) -> None:
        with self._cond:
            counts = dict(self.counts)
            latencies, self._latencies = self._latencies, []
            processing, self._processing = self._processing, []
        problems = self.problems.snapshot()
        rates = {k: meter.rate() for k, meter in self.rates.items()}
        values = {'state': self.state, 'device': self.device, 'model': self.model}
        values.update({f'{k}_rate_hz': v for k, v in rates.items()})
        values.update({f'{k}_total': meter.total for k, meter in self.rates.items()})
        values.update(counts)
        values['sync_unmatched_color'], values['sync_unmatched_depth'] = self.sync.dropped
        values['latency_mean_ms'] = float(np.mean(latencies)) if latencies else None
        values['latency_max_ms'] = float(np.max(latencies)) if latencies else None
        values['tracker_mean_ms'] = float(np.mean(processing)) if processing else None
        values['errors_total'] = sum(problems.values())
        values.update({f'error {k}': v for k, v in sorted(problems.items())})
        if problems.get('tracker: exception'):
            level, message = ERROR, 'tracker raised exceptions'
        elif rates['synced'] == 0:
            level, message = WARN, 'no synchronized colour + depth input'
        elif problems:
            level, message = WARN, f'{self.state}; {sum(problems.values())} input problems'
        else:
            level, message = OK, self.state
        header = Header(stamp=self.get_clock().now().to_msg())
        self.pub_diagnostics.publish(make_array(header, [make_status(
            f'{self.get_name()}: MMDFF tracker', level, message, values, self.device)]))

    def destroy_node(self) -> None:
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        if self._worker.is_alive() and self._worker is not threading.current_thread():
            self._worker.join(timeout=10.0)
        super().destroy_node()


def main(args=None) -> int:
    rclpy.init(args=args)
    node = None
    try:
        node = TrackerNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, ParameterException) as exc:  # NodeConfigError, ParamError, ...
        print(f'tracker: cannot start: {exc}', file=sys.stderr)
        return 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
