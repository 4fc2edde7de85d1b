# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The ``tracker`` node: synchronized RGB-D in, MMDFF tracking results out.

Topics (relative, remap per driver; see the README):
  in   color/image_raw (rgb8 | bgr8 | rgba8 | bgra8 | mono8), depth/image_raw (16UC1 mm or 32FC1 m,
       registered to colour), color/camera_info (latest kept; pairs before the first valid
       one wait camera_info_wait s for it), ~/init_roi (RegionOfInterest);
       with image_transport compressed / depth_image_transport compressedDepth, CompressedImage
       on <remapped base name>/compressed and /compressedDepth (image_transport's names);
       reliability per input from input_qos, by default following the publishers (ros.input_qos)
  out  ~/detections (vision_msgs/Detection2DArray, when vision_msgs is installed), ~/bbox
       (PolygonStamped, pixels), ~/target (PointStamped), ~/status (DiagnosticArray per frame),
       ~/debug_image (bgr8, only while subscribed), /diagnostics (every diagnostics_period s),
       /tf (the target frame, tf.*; ros.tf_broadcast)
  srv  ~/reset (std_srvs/Trigger)

Callbacks keep each message with its stamp (checking only the stamp) and feed the synchronizer; a
worker thread takes the newest synchronized pair (older unprocessed pairs are dropped and
counted, never decoded; after a (re-)initialisation it first takes up to ``catch_up_frames``
pairs that came meanwhile, in order; ``frame_policy`` every, or auto with use_sim_time: every
pair in order, for a recording), decodes it into a Frame (``ros.inputs``) and steps the
``TrackingController``, which decides reset / initialise / track; the node publishes the outcome
(``ros.outputs``).
The executor stays responsive when tracking is slower than the camera (the camera_calibration
design). Every parameter of config/tracker.yaml is declared here; the tracker gets them through
``mmdff_ros.params``. Parameters that need a restart (``params.RESTART``) are read-only; a
change of any other (``ros2 param set``) is validated and handed to the controller, which
gives it to the tracker before the next frame.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from functools import partial
import signal
import sys
import threading
import time
from typing import Any, Callable, Optional

from geometry_msgs.msg import Point, PointStamped
from mmdff_ros.click import box_at_point
from mmdff_ros.controller import Step, TrackingController
from mmdff_ros.detector import DetectionBuffer, FrameDetections, MODES as DETECTOR_MODES
from mmdff_ros.params import applies, check_ranges, ParamError, Params
from mmdff_ros.people import check_params as check_people_params, PeopleSource
from mmdff_ros.ros import detections
from mmdff_ros.ros.detector_input import detections_from_msg, DETECTIONS_IN_TOPIC
from mmdff_ros.ros.diagnostics import NodeStats, ProblemLog
from mmdff_ros.ros.fastdds import apply_default_profile
from mmdff_ros.ros.image_conversion import ImageConversionError
from mmdff_ros.ros.input_qos import CHECK_PERIOD, InputSubscription, MODES
from mmdff_ros.ros.inputs import CameraModel, input_events, Pair, pair_to_frame, stamp_ns, \
    StampCheck
from mmdff_ros.ros.outputs import OUTPUT_QOS, Outputs
from mmdff_ros.ros.parameters import _plain, declare_all_parameters, report_unknown_overrides
from mmdff_ros.ros.tf_broadcast import TargetFrame
from mmdff_ros.ros.topics import COLOR_SUFFIX, COLOR_TOPIC, DEPTH_SUFFIX, DEPTH_TOPIC, \
    INFO_TOPIC, POINT_TOPIC, RESET_SERVICE, ROI_TOPIC
from mmdff_ros.ros.worker import describe_exception, NewestWorker
from mmdff_ros.sync import ApproximateTimeSync
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, RegionOfInterest
from std_srvs.srv import Trigger

RCLError = rclpy_implementation.RCLError
SPIN_PERIOD = 0.1  # s: the longest main waits before it sees a Ctrl-C
INFO_WAIT_CHECK = 0.05  # s between looks at the pairs waiting for the first camera_info
# image_transport parameter value -> (message type, suffix of the base topic name)
COLOR_TRANSPORTS = {'raw': (Image, ''), 'compressed': (CompressedImage, COLOR_SUFFIX)}
DEPTH_TRANSPORTS = {'raw': (Image, ''), 'compressedDepth': (CompressedImage, DEPTH_SUFFIX)}
FRAME_POLICIES = ('auto', 'newest', 'every')


class NodeConfigError(ValueError):
    """A node parameter with an unusable value (the message names it)."""


def _check_node_params(p: Params) -> None:
    for name, choices in (('image_transport', COLOR_TRANSPORTS),
                          ('depth_image_transport', DEPTH_TRANSPORTS), ('input_qos', MODES)):
        if p[name] not in choices:
            raise NodeConfigError(f'{name} must be one of {" | ".join(choices)}, got '
                                  f'{p[name]!r}')
    if p.frame_policy not in FRAME_POLICIES or p.backlog_frames < 1:
        raise NodeConfigError(f'frame_policy must be one of {" | ".join(FRAME_POLICIES)} and '
                              f'backlog_frames >= 1, got {p.frame_policy!r}, {p.backlog_frames}')
    if p.queue_size < 1:
        raise NodeConfigError(f'queue_size must be >= 1, got {p.queue_size}')
    if not p.slop >= 0:
        raise NodeConfigError(f'slop must be >= 0 s, got {p.slop}')
    if not p.diagnostics_period > 0:
        raise NodeConfigError(f'diagnostics_period must be > 0 s, got {p.diagnostics_period}')
    if not p.log_throttle >= 0:
        raise NodeConfigError(f'log_throttle must be >= 0 s, got {p.log_throttle}')
    if p.detector.mode not in DETECTOR_MODES or len(p.detector.near) not in (0, 2):
        raise NodeConfigError(f'detector.mode must be one of {" | ".join(DETECTOR_MODES)} and '
                              f'detector.near [] or [u, v], got {p.detector.mode!r}, '
                              f'{list(p.detector.near)}')
    check_people_params(p)   # detector.source, people.*
    if len(p.initial_bbox) != 4:
        raise NodeConfigError(f'initial_bbox must be [x, y, w, h], got {p.initial_bbox}')
    check_ranges(p)


def _initial_box(p: Params) -> Optional[list]:
    """Return initial_bbox, None when it is empty (wait for ~/init_roi)."""
    box = list(p.initial_bbox)
    return None if box[2] == 0 or box[3] == 0 else box


@dataclass(frozen=True)
class _InitialBox:
    """initial_bbox and the frame it belongs to (``stamp`` None until that pair forms)."""

    box: list
    generation: int  # stamp jumps back so far: pairs of an earlier one are not its frame
    stamp: Optional[int] = None  # ns: colour stamp of the generation's first pair


class TrackerNode(Node):
    """RGB-D single-object tracker node (see the module docstring for the interface)."""

    def __init__(self, tracker_factory: Optional[Callable[[Params], Any]] = None,
                 node_name: str = 'tracker', **node_kwargs):
        super().__init__(node_name, **node_kwargs)
        self.params = p = declare_all_parameters(self)
        _check_node_params(p)
        self.problems = ProblemLog(self.get_logger().warning, p.log_throttle)
        if tracker_factory is None:
            from mmdff_ros.tracker import MMDFFTracker as tracker_factory
        self.tracker = tracker_factory(p)
        # Build the feature model now (the MMDFF tracker does it lazily): loading weights takes
        # seconds that would otherwise delay the first frame, and bad settings surface here.
        features = getattr(self.tracker, 'features', None)
        self.device = str(getattr(features, 'device', getattr(self.tracker, 'device', p.device)))
        self.model = f'{p.features.backbone} [{", ".join(p.features.modalities)}]'
        self.controller = TrackingController(self.tracker, self.problems.report,
                                             self.get_logger().info)
        color_type, color_suffix = COLOR_TRANSPORTS[p.image_transport]
        depth_type, depth_suffix = DEPTH_TRANSPORTS[p.depth_image_transport]
        # (message type, topic as named in problem reports, topic subscribed to): the suffix
        # goes after the remapped base name, as image_transport's subscribers do
        self._inputs = [
            (color_type, COLOR_TOPIC + color_suffix,
             self._transport_topic(COLOR_TOPIC, color_suffix), self._on_color),
            (depth_type, DEPTH_TOPIC + depth_suffix,
             self._transport_topic(DEPTH_TOPIC, depth_suffix), self._on_depth),
            (CameraInfo, INFO_TOPIC, INFO_TOPIC, self._on_camera_info)]
        self._labels = (self._inputs[0][1], self._inputs[1][1])
        self.stats = NodeStats(['dropped_pairs', 'processed'] + [
            f'lost {label}' for _, label, _, _ in self._inputs])  # lost: reported by the DDS
        self._camera: Optional[CameraModel] = None  # latest valid camera_info
        # pairs that came before the first valid camera_info (realsense2_camera publishes each
        # frame's camera_info after its images), oldest first, and the timer that expires them
        self._waiting_for_info: deque = deque()
        self._info_timer = None
        self._color_stamps = StampCheck(self._labels[0], self.problems.report)
        self._generation = 0
        initial = _initial_box(p)
        self._initial_lock = threading.Lock()  # _initial: set by callbacks, taken by the worker
        self._initial = None if initial is None else _InitialBox(initial, 0)

        self.sync = ApproximateTimeSync(2, p.queue_size, p.slop, self._on_pair)
        self._create_interfaces(p)
        report_unknown_overrides(self, self.problems, [
            name for sub in self._input_subscriptions for name in sub.override_names])
        self.add_on_set_parameters_callback(self._on_set_parameters)
        sim_time = bool(self.get_parameter('use_sim_time').value)
        every = p.frame_policy == 'every' or (p.frame_policy == 'auto' and sim_time)
        self._worker = NewestWorker(
            self._process, lambda: self.stats.count('dropped_pairs'), self._on_worker_error,
            'mmdff_tracker', p.worker_niceness, lambda exc: self.problems.report(
                'worker_niceness', 'refused', str(exc), 'tracking at normal priority'),
            backlog=max(p.catch_up_frames + 1, p.backlog_frames if every else 1), every=every)
        self.get_logger().info(
            f'tracking on {self.device}, model {self.model}; input_qos {p.input_qos}, sync '
            f'queue {p.queue_size}, slop {p.slop} s; '
            + (f'every pair in order (frame_policy {p.frame_policy}'
               + (', use_sim_time' if p.frame_policy == 'auto' else '')
               + f'; at most {p.backlog_frames} waiting)' if every
               else f'the newest pair (frame_policy {p.frame_policy})') + '; inputs '
            + ', '.join(sub.topic for sub in self._input_subscriptions[:2]) + '; '
            + (f'initial box {list(initial)} for the first synchronized frame'
               if initial is not None
               else 'waiting for a box on ' + self.resolve_topic_name(ROI_TOPIC)))

    def _create_interfaces(self, p: Params) -> None:
        self._input_subscriptions = [InputSubscription(
            self, msg_type, topic, callback, p.input_qos,
            lambda hint, label=label: input_events(label, self.stats.count,
                                                   self.problems.report, hint,
                                                   self.problems.warn),
            self.get_logger().info) for msg_type, label, topic, callback in self._inputs]
        if any(sub.auto for sub in self._input_subscriptions):  # auto follows the publishers
            # on the steady clock: simulated time stands still until a player it waits for runs
            self.create_timer(CHECK_PERIOD, self._check_input_qos,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_subscription(RegionOfInterest, ROI_TOPIC, self._on_init_roi, OUTPUT_QOS)
        self.create_subscription(PointStamped, POINT_TOPIC,
                                 lambda msg: self._on_point(msg.point, POINT_TOPIC), OUTPUT_QOS)
        if p.click.point_topic:  # rqt_image_view's clicks: a bare Point
            self.create_subscription(Point, p.click.point_topic,
                                     lambda msg: self._on_point(msg, p.click.point_topic),
                                     OUTPUT_QOS)
        self._detection_sets = DetectionBuffer()
        self._people = PeopleSource(p, self.problems.report)  # detector.source people / both
        if detections.AVAILABLE:
            self.create_subscription(detections.Detection2DArray, DETECTIONS_IN_TOPIC,
                                     self._on_detections, OUTPUT_QOS)
        elif p.detector.mode != 'off' and p.detector.source != 'people':
            self.get_logger().warning(f'vision_msgs is not installed, so {DETECTIONS_IN_TOPIC} '
                                      f'is not subscribed and detector.mode {p.detector.mode} '
                                      'does nothing (install ros-jazzy-vision-msgs).')
        self.create_service(Trigger, RESET_SERVICE, self._on_reset)
        self.outputs = Outputs(self, self.device)
        self.target_frame = TargetFrame(self, self.get_logger().info)
        self._diagnostics_timer = self.create_timer(p.diagnostics_period,
                                                    self._publish_diagnostics)

    def _check_input_qos(self) -> None:
        for sub in self._input_subscriptions:
            sub.check()

    def _transport_topic(self, base: str, suffix: str) -> str:
        """Name ``base`` (raw), else the remapped, fully qualified ``base`` + ``suffix``."""
        return base + suffix if not suffix else self.resolve_topic_name(base) + suffix

    # ------------------------------------------------------------------ callbacks
    # They keep messages undecoded: only the pair the worker takes is converted (inputs.py).
    def _on_color(self, msg) -> None:  # Image or CompressedImage
        self.stats.rates['color'].tick()
        stamp = stamp_ns(msg.header.stamp)
        if self._color_stamps.jumped_back(stamp):
            self.sync.reset()
            self._generation += 1
            self.controller.request_reset()
            box = _initial_box(self.params)
            with self._initial_lock:  # the start-up box again, for the first frame of the loop
                self._initial = None if box is None else _InitialBox(box, self._generation)
        self.sync.add(0, stamp, msg)

    def _on_depth(self, msg) -> None:
        self.stats.rates['depth'].tick()
        self.sync.add(1, stamp_ns(msg.header.stamp), msg)

    def _on_camera_info(self, msg: CameraInfo) -> None:
        self.stats.rates['camera_info'].tick()
        try:
            self._camera = CameraModel.from_msg(msg)
        except ImageConversionError as exc:
            self.problems.report(INFO_TOPIC, exc.problem, str(exc),
                                 'message ignored (the last valid camera_info stays in use)')
            return
        if not self._waiting_for_info:
            return  # (catch_up below would end the worker's catch-up after an initialisation)
        self._worker.catch_up(len(self._waiting_for_info))  # in order: the first one may be
        while self._waiting_for_info:                       # the initial box's frame
            self._worker.offer(self._waiting_for_info.popleft())
        self._expire_waiting()  # stops its timer

    def _on_pair(self, color, depth) -> None:
        self.stats.rates['synced'].tick()
        pair = Pair(color, depth, time.perf_counter(), self._generation)
        with self._initial_lock:  # the first pair formed is the initial box's frame
            initial = self._initial
            first = initial is not None and initial.stamp is None
            if first:
                self._initial = _InitialBox(initial.box, initial.generation,
                                            stamp_ns(color.header.stamp))
        if self._camera is not None:
            if first:  # taken before the pairs that come behind it (a busy or late worker)
                self._worker.catch_up(1)
            self._worker.offer(pair)
            return
        self._waiting_for_info.append(pair)
        if self._info_timer is None:
            self._info_timer = self.create_timer(
                INFO_WAIT_CHECK, self._expire_waiting,
                clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _expire_waiting(self) -> None:
        """Drop the pairs that waited camera_info_wait s for a camera_info in vain."""
        wait = self.params.camera_info_wait
        while self._waiting_for_info and (time.perf_counter()
                                          - self._waiting_for_info[0].synced_at >= wait):
            self._waiting_for_info.popleft()
            self.problems.report(INFO_TOPIC, 'missing', f'no valid camera_info within {wait:g} '
                                 "s of the frame (is the driver's camera_info remapped to "
                                 f'{self.resolve_topic_name(INFO_TOPIC)}?)', 'frame dropped')
        if not self._waiting_for_info and self._info_timer is not None:
            self.destroy_timer(self._info_timer)
            self._info_timer = None

    def _on_init_roi(self, msg: RegionOfInterest) -> None:
        self.stats.rates['init_roi'].tick()
        box = [int(msg.x_offset), int(msg.y_offset), int(msg.width), int(msg.height)]
        self._forget_initial_box()  # the user's newer box wins
        if self.controller.request_init(box, ROI_TOPIC):
            self.get_logger().info(f'{ROI_TOPIC}: box {box} applies to the next frame')

    def _on_point(self, point: Point, topic: str) -> None:
        """Track the object under a clicked colour pixel (its box is found in the next frame)."""
        self.stats.rates['init_point'].tick()
        u, v = float(point.x), float(point.y)
        self.controller.request_init(partial(box_at_point, u=u, v=v, params=self.params), topic)
        self.get_logger().info(f'{topic}: point ({u:g}, {v:g}) applies to the next frame')

    def _on_detections(self, msg) -> None:  # kept by stamp for the frame it belongs to
        self.stats.rates['detections_in'].tick()
        if self.params.detector.mode != 'off':
            self._detection_sets.add(stamp_ns(msg.header.stamp),
                                     detections_from_msg(msg, self.problems.report))

    def _on_reset(self, request, response):
        self._forget_initial_box()
        self.controller.request_reset()
        self.get_logger().info(f'{RESET_SERVICE}: target forgotten; waiting for {ROI_TOPIC}')
        response.success = True
        response.message = f'target forgotten; send a box on {ROI_TOPIC} to track again'
        return response

    # ------------------------------------------------------------------ parameters
    def _on_set_parameters(self, changes: list[Parameter]) -> SetParametersResult:
        """
        Validate run-time changes; apply the node's own now, the tracker's at the next frame.

        rclpy itself refuses read-only parameters and wrong types before this is called.
        """
        overrides = {c.name: _plain(c.value) for c in changes if c.name in self.params.flat()}
        if not overrides:  # use_sim_time, qos_overrides.*: rclpy's own
            return SetParametersResult(successful=True)
        try:
            new = self.params.with_overrides(overrides)
            _check_node_params(new)
            self.controller.update_params(new)
        except (ValueError, ParamError) as exc:  # NodeConfigError, a component's own check
            return SetParametersResult(successful=False, reason=str(exc))
        # The node's settings: the synchronizer and the timer run in this executor thread;
        # the worker reads debug_image from self.params, replaced as a whole.
        self.sync.slop_ns = int(round(new.slop * 1e9))
        self.problems.throttle_s = float(new.log_throttle)
        if new.diagnostics_period != self.params.diagnostics_period:
            self._diagnostics_timer.timer_period_ns = int(new.diagnostics_period * 1e9)
        self.params = new
        self.get_logger().info('parameters set: ' + ', '.join(
            f'{k} = {v!r} ({applies(k).replace("next", "from the next")})'
            for k, v in overrides.items()))
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ worker
    def _on_worker_error(self, exc: Exception) -> None:  # the node survives what tracking raises
        self.problems.report('tracker', 'exception', describe_exception(exc), 'frame dropped')

    def _forget_initial_box(self) -> None:
        with self._initial_lock:
            self._initial = None

    def _give_initial_box(self, pair: Pair) -> None:
        """
        Hand initial_bbox to the controller with its frame, the first synchronized pair.

        When a later pair reaches the tracker first (the box's frame was dropped), the box is
        not applied to it (the target may have moved; on camera_motion such a box once gave a
        success of 0.12): the node says so and waits for ~/init_roi.
        """
        with self._initial_lock:
            initial = self._initial
            if initial is None or initial.generation != pair.generation:
                return  # no box pending, or a pair from before the stamp jump
            self._initial = None
        stamp = stamp_ns(pair.color.header.stamp)
        if stamp == initial.stamp:
            self.controller.request_init(initial.box, 'initial_bbox')
            return
        self.problems.report(
            'initial_bbox', 'frame_missed', f'the box is for the first synchronized frame '
            f'(stamp {initial.stamp / 1e9:.6f} s), which never reached the tracker (see the '
            f'warnings before); the first frame that did is stamped {stamp / 1e9:.6f} s',
            f'box not applied (the target may have moved); send one on {ROI_TOPIC}')

    def _process(self, pair: Pair) -> None:
        started = time.perf_counter()
        frame = pair_to_frame(pair, self._camera, self.problems.report, self._labels)
        if frame is None:
            return
        self._give_initial_box(pair)
        decoded = time.perf_counter()
        want_debug = self.params.debug_image and self.outputs.debug_wanted()
        latency: list[float] = []

        def publish(step: Step) -> None:   # as soon as the result is known (before C-COT's update)
            latency.append(self.outputs.publish(pair.color.header, step, want_debug, {
                'queue_wait': (started - pair.synced_at) * 1e3,
                'decode': (decoded - started) * 1e3, 'tracker': step.tracker_ms}))
            self.target_frame.send(self.params, pair.color.header, step.target)
        step = self.controller.step(frame, want_debug, self._frame_detections(pair, frame),
                                    publish)
        if step is not None and step.initialized:
            self._worker.catch_up(self.params.catch_up_frames)
        if step is not None:
            self.stats.frame_done(latency[0], step.tracker_ms)

    def _frame_detections(self, pair: Pair, frame) -> Optional[FrameDetections]:
        """
        Return this pair's detections (detector.mode not off), else None.

        The topic's set of the pair's stamp and / or the people detector's (detector.source).
        """
        d = self.params.detector
        found = None if d.mode == 'off' else self._detection_sets.take(
            stamp_ns(pair.color.header.stamp), d.stamp_tolerance)
        if self._people.params is not self.params:   # replaced as a whole by a param change
            self._people.update_params(self.params)
        return self._people.frame_detections(frame, self.controller.state, found,
                                             DETECTIONS_IN_TOPIC)

    # ------------------------------------------------------------------ outputs
    def _publish_diagnostics(self) -> None:
        values = {'device': self.device, 'model': self.model, **self.stats.period(),
                  'discarded_results': self.controller.discarded,
                  'stale_detections': self._detection_sets.dropped}
        values['sync_unmatched_color'], values['sync_unmatched_depth'] = self.sync.dropped
        self.outputs.publish_summary(self.controller.state, values, self.problems.snapshot())

    def destroy_node(self) -> None:
        self._worker.stop()
        super().destroy_node()


class _StopSignals:
    """
    SIGINT / SIGTERM ask the spin loop in ``main`` to stop; a second one interrupts at once.

    rclpy's own handlers shut the context down from their own thread while the main thread tears
    the node down (a Ctrl-C once ended the process with SIGSEGV in CI); with these, the whole
    shutdown runs in the main thread, in order.
    """

    def __init__(self):
        self.requested = False
        for number in (signal.SIGINT, signal.SIGTERM):
            signal.signal(number, self._handle)

    def _handle(self, number, _frame) -> None:
        if self.requested:  # the shutdown hangs: a second Ctrl-C must still end the process
            raise KeyboardInterrupt
        self.requested = True


def main(args=None) -> int:
    middleware = apply_default_profile()  # before rclpy creates the participant
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as exc:  # e.g. a --params-file rcl cannot read: its message names the line
        print(f'tracker: cannot start: {exc}', file=sys.stderr)
        return 1
    # logged before the node's own start-up lines, which a reader (or a test) may wait for
    rclpy.logging.get_logger('tracker').info(middleware)
    stop = _StopSignals()
    node = None
    executor = SingleThreadedExecutor()
    try:
        node = TrackerNode()
        executor.add_node(node)
        # Python runs the signal handler only between waits: SPIN_PERIOD bounds the reaction.
        while not stop.requested and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_PERIOD)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, ParameterException) as exc:  # NodeConfigError, ParamError, ...
        print(f'tracker: cannot start: {exc}', file=sys.stderr)
        return 1
    finally:
        executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
