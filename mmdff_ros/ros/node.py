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

import signal
import sys
import time
from typing import Any, Callable, Optional

from mmdff_ros.controller import Step, TrackingController
from mmdff_ros.detector import MODES as DETECTOR_MODES
from mmdff_ros.params import applies, check_ranges, ParamError, Params
from mmdff_ros.people import check_params as check_people_params
from mmdff_ros.ros.camera_info_wait import CameraInfoWait
from mmdff_ros.ros.click_input import ClickInput
from mmdff_ros.ros.detector_input import DetectorInput
from mmdff_ros.ros.diagnostics import NodeStats, ProblemLog
from mmdff_ros.ros.fastdds import apply_default_profile
from mmdff_ros.ros.initial_box import InitialBox
from mmdff_ros.ros.input_qos import CHECK_PERIOD, InputSubscription, MODES
from mmdff_ros.ros.inputs import Arrivals, input_events, Pair, pair_to_frame, stamp_ns, \
    StampCheck
from mmdff_ros.ros.outputs import OUTPUT_QOS, Outputs
from mmdff_ros.ros.parameters import _plain, declare_all_parameters, report_unknown_overrides
from mmdff_ros.ros.tf_broadcast import TargetFrame
from mmdff_ros.ros.topics import COLOR_SUFFIX, COLOR_TOPIC, DEPTH_SUFFIX, DEPTH_TOPIC, \
    INFO_TOPIC, RESET_SERVICE, ROI_TOPIC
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


def _steady() -> Clock:
    """Return the steady clock: simulated time stands still until a player it waits for runs."""
    return Clock(clock_type=ClockType.STEADY_TIME)


def _camera_topics(p: Params, resolve: Callable[[str], str]) -> list[tuple[Any, str, str]]:
    """
    List colour, depth and camera_info as (message type, topic in reports, topic subscribed to).

    A compressed transport's suffix goes after the remapped, fully qualified base name
    (``resolve``), as image_transport's subscribers do.
    """
    topics = []
    for (msg_type, suffix), base in ((COLOR_TRANSPORTS[p.image_transport], COLOR_TOPIC),
                                     (DEPTH_TRANSPORTS[p.depth_image_transport], DEPTH_TOPIC)):
        topics.append((msg_type, base + suffix, resolve(base) + suffix if suffix else base))
    return topics + [(CameraInfo, INFO_TOPIC, INFO_TOPIC)]


def _start_line(p: Params, device: str, model: str, every: bool, inputs: list[str],
                box: str) -> str:
    """Say how the node runs (the log's start-up line, which readers and tests wait for)."""
    policy = (f'every pair in order (frame_policy {p.frame_policy}'
              + (', use_sim_time' if p.frame_policy == 'auto' else '')
              + f'; at most {p.backlog_frames} waiting)' if every
              else f'the newest pair (frame_policy {p.frame_policy})')
    return (f'tracking on {device}, model {model}; input_qos {p.input_qos}, sync queue '
            f'{p.queue_size}, slop {p.slop} s; {policy}; inputs {", ".join(inputs)}; {box}')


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
        info = self._counted('camera_info', lambda msg: self.camera_info.on_camera_info(msg))
        self._inputs = [(*topic, callback) for topic, callback in zip(
            _camera_topics(p, self.resolve_topic_name), (self._on_color, self._on_depth, info))]
        self._labels = (self._inputs[0][1], self._inputs[1][1])
        self.stats = NodeStats(['dropped_pairs', 'processed'] + [
            f'lost {label}' for _, label, _, _ in self._inputs])  # lost: reported by the DDS
        self._color_stamps = StampCheck(self._labels[0], self.problems.report)
        self._generation = 0  # colour stamp jumps back so far
        self.initial = InitialBox(p.initial_bbox, self.controller.request_init,
                                  self.problems.report, self.get_logger().info)
        self.click = ClickInput(self.controller.request_init, lambda: self.params,
                                self.get_logger().info)
        self.detector = DetectorInput(lambda: self.params, self.problems.report)
        self._arrivals = Arrivals(self._labels, self.problems.report)
        self.sync = ApproximateTimeSync(2, p.queue_size, p.slop, self._on_pair,
                                        self._arrivals.duplicate)
        self._create_interfaces(p)
        report_unknown_overrides(self, self.problems, [
            name for sub in self._input_subscriptions for name in sub.override_names])
        self.add_on_set_parameters_callback(self._on_set_parameters)
        every = self._start_worker(p)
        self.camera_info = CameraInfoWait(
            self._worker, self.problems.report, lambda: self.params.camera_info_wait,
            lambda period, callback: self.create_timer(period, callback, clock=_steady()),
            self.destroy_timer, self.resolve_topic_name(INFO_TOPIC))
        self.get_logger().info(_start_line(
            p, self.device, self.model, every, [s.topic for s in self._input_subscriptions[:2]],
            self.initial.describe(self.resolve_topic_name(ROI_TOPIC))))

    def _start_worker(self, p: Params) -> bool:
        """Start the worker thread; return whether it takes every pair (a recording)."""
        sim_time = bool(self.get_parameter('use_sim_time').value)
        every = p.frame_policy == 'every' or (p.frame_policy == 'auto' and sim_time)
        self._worker = NewestWorker(
            self._process, lambda: self.stats.count('dropped_pairs'), self._on_worker_error,
            'mmdff_tracker', p.worker_niceness, lambda exc: self.problems.report(
                'worker_niceness', 'refused', str(exc), 'tracking at normal priority'),
            backlog=max(p.catch_up_frames + 1, p.backlog_frames if every else 1), every=every)
        return every

    def _create_interfaces(self, p: Params) -> None:
        self._input_subscriptions = [InputSubscription(
            self, msg_type, topic, callback, p.input_qos,
            lambda hint, label=label: input_events(label, self.stats.count,
                                                   self.problems.report, hint,
                                                   self.problems.warn),
            self.get_logger().info) for msg_type, label, topic, callback in self._inputs]
        if any(sub.auto for sub in self._input_subscriptions):  # auto follows the publishers
            self.create_timer(CHECK_PERIOD, self._check_input_qos, clock=_steady())
        commands = [(RegionOfInterest, ROI_TOPIC, 'init_roi', self.initial.on_roi)] + [
            (msg_type, topic, 'init_point', callback)
            for msg_type, topic, callback in self.click.topics(p.click.point_topic)] + [
            (msg_type, topic, 'detections_in', callback)
            for msg_type, topic, callback in self.detector.topics()]
        for msg_type, topic, rate, callback in commands:
            self.create_subscription(msg_type, topic, self._counted(rate, callback), OUTPUT_QOS)
        if missing := self.detector.missing():   # vision_msgs not installed
            self.get_logger().warning(missing)
        self.create_service(Trigger, RESET_SERVICE, self._on_reset)
        self.outputs = Outputs(self, self.device)
        self.target_frame = TargetFrame(self, self.get_logger().info)
        self._diagnostics_timer = self.create_timer(p.diagnostics_period,
                                                    self._publish_diagnostics)

    def _check_input_qos(self) -> None:
        for sub in self._input_subscriptions:
            sub.check()

    def _counted(self, rate: str, callback: Callable[[Any], None]) -> Callable[[Any], None]:
        """Wrap a subscription's ``callback`` so that it ticks the input's ``rate``."""
        def on_message(msg) -> None:
            self.stats.rates[rate].tick()
            callback(msg)
        return on_message

    # ------------------------------------------------------------------ callbacks
    # They keep messages undecoded: only the pair the worker takes is converted (inputs.py).
    def _on_color(self, msg) -> None:  # Image or CompressedImage
        self.stats.rates['color'].tick()
        if not self._arrivals.admit(0, msg):
            return
        stamp = stamp_ns(msg.header.stamp)
        if self._color_stamps.jumped_back(stamp):
            self.sync.reset()
            self._generation += 1
            self.controller.request_reset()
            self.initial.restart(self._generation)  # the start-up box, for the loop's first frame
        self.sync.add(0, stamp, msg)

    def _on_depth(self, msg) -> None:
        self.stats.rates['depth'].tick()
        if self._arrivals.admit(1, msg):
            self.sync.add(1, stamp_ns(msg.header.stamp), msg)

    def _on_pair(self, color, depth) -> None:
        self.stats.rates['synced'].tick()
        pair = Pair(color, depth, time.perf_counter(), self._generation)
        first = self.initial.pair_formed(stamp_ns(color.header.stamp))  # the box's frame
        self.camera_info.offer(pair, first)

    def _on_reset(self, request, response):
        self.initial.forget()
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

    def _process(self, pair: Pair) -> None:
        started = time.perf_counter()
        frame = pair_to_frame(pair, self.camera_info.camera, self.problems.report, self._labels)
        if frame is None:
            return
        self.initial.give(pair)
        decoded = time.perf_counter()
        want_debug = self.params.debug_image and self.outputs.debug_wanted()
        latency: list[float] = []

        def publish(step: Step) -> None:   # as soon as the result is known (before C-COT's update)
            latency.append(self.outputs.publish(pair.color.header, step, want_debug, {
                'queue_wait': (started - pair.synced_at) * 1e3,
                'decode': (decoded - started) * 1e3, 'tracker': step.tracker_ms}))
            self.target_frame.send(self.params, pair.color.header, step.target)
        found = self.detector.frame_detections(stamp_ns(pair.color.header.stamp), frame,
                                               self.controller.state)
        step = self.controller.step(frame, want_debug, found, publish)
        if step is not None and step.initialized:
            self._worker.catch_up(self.params.catch_up_frames)
        if step is not None:
            self.stats.frame_done(latency[0], step.tracker_ms)

    # ------------------------------------------------------------------ outputs
    def _publish_diagnostics(self) -> None:
        values = {'device': self.device, 'model': self.model, **self.stats.period(),
                  'discarded_results': self.controller.discarded,
                  'stale_detections': self.detector.dropped}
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
