#!/usr/bin/env python3
# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
benchmark_node: what a user gets from the tracker node fed by a camera in another process.

Three processes, as on a robot:
  tracker   ``python -m mmdff_ros.ros.node`` (what the installed ``tracker`` executable runs),
            its parameters and namespace given on its command line;
  camera    publishes a sequence at --rate Hz like a registered RGB-D driver: raw 640x480 rgb8,
            aligned 16UC1 depth and camera_info, sensor-data QoS (``--camera-qos reliable``: as
            realsense2_camera), each frame stamped with its capture time (the clock when it is
            sent). Every frame is encoded and serialized before the clock starts; sending one
            only patches the stamp into the serialized message (what a C++ driver costs, not a
            Python one);
  listener  this process: ~/bbox, ~/status and /diagnostics, CPU and memory of the other two
            (/proc), then the report. It is not the camera process so that its callbacks never
            delay the camera's pacing, and it measures its own CPU, which is small (two small
            messages per answered frame), so it takes little from the tracker.

The initial box is the ground truth of the first frame sent: the ``initial_bbox`` parameter
(default; applies to the first frame) or, with ``--init topic``, a RegionOfInterest on
``~/init_roi`` sent with the frame --init-after seconds into the stream. Passes over a sequence
alternate forwards and backwards (--loops, --duration), so the motion stays continuous and the
ground truth valid on a long run. Figures (JSON with --json):

  results/s            answered frames per second of capture time, from the first result on
  answered             fraction of the frames sent from the first result on that got a ~/bbox
  latency              capture stamp -> ~/bbox received, p50 / p95 / max (first result excluded)
  dropped              frames sent but never answered; the node's own counters (/diagnostics)
  first result         init box sent -> first tracking result received
  CPU %                per process over the stream (100 % = one core); tracker threads too
  RSS                  tracker resident memory when ready, at the first result, at the end
  success rate         PTB success (IoU > 0.5, absent rule) of the answered frames; and of every
                       frame sent holding the last box received (what a consumer has)

  ./run.sh benchmark-node [--attribute camera_motion] [--rate 30] [--loops 1 | --duration 600] \
      [--num-threads 1] [--json out.json] [--py-spy profile.txt]
Use ROS_DOMAIN_ID to keep other ROS processes out (discovery is limited to this machine). The
three processes share this environment, FASTRTPS_DEFAULT_PROFILES_FILE included; where it is
unset the tracker gives its own process config/fastdds_tracker.xml (UDP, mmdff_ros.ros.fastdds).
"""
from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
import queue
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from typing import Any, Optional, Sequence

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the camera's faults live beside it
from camera_faults import Fault, FAULTS  # noqa: E402, I100

NAMESPACE = '/mmdff_bench'
DEFAULT_MODULE = 'mmdff_ros.ros.node'
NODE_NAME = 'tracker'  # the node's default name: its private topics are NAMESPACE/tracker/...
INPUTS = ('color/camera_info', 'color/image_raw', 'depth/image_raw')  # sent in this order
DEFAULT_ATTRIBUTE = 'camera_motion'
DEFAULT_FRAMES = 150
START_TIMEOUT_S = 180.0  # model loading on a loaded 2-core machine
STOP_TIMEOUT_S = 10.0    # SIGINT -> exit, before SIGTERM then SIGKILL
SETTLE_S = 1.0          # after the camera sees the subscriptions, before the first frame
CDR_LE = b'\x00\x01'     # CDR little-endian encapsulation: header stamp at bytes 4..12


class BenchmarkError(RuntimeError):
    """A run that cannot be measured (the text says why)."""


# ---------------------------------------------------------------------------- pure functions
def pass_indices(n_frames: int, count: int) -> list[int]:
    """
    Sequence index of each of ``count`` sent frames: passes alternate forwards / backwards.

    0, 1, ..., n-1, n-2, ..., 0, 1, ...: no frame repeats at a turn, so the target's motion
    stays continuous over any number of passes.
    """
    if n_frames < 1 or count < 0:
        raise ValueError(f'need n_frames >= 1 and count >= 0, got {n_frames}, {count}')
    if n_frames == 1:
        return [0] * count
    period = 2 * (n_frames - 1)
    return [k % period if k % period < n_frames else period - k % period for k in range(count)]


def percentiles(values: Sequence[float]) -> dict[str, Optional[float]]:
    """p50, p95 and max of ``values`` (None for all three when empty)."""
    if len(values) == 0:
        return {'p50': None, 'p95': None, 'max': None}
    v = np.asarray(values, float)
    return {'p50': float(np.percentile(v, 50)), 'p95': float(np.percentile(v, 95)),
            'max': float(v.max())}


def match_results(sent: Sequence[tuple[int, int]], bboxes: dict[int, tuple[int, Any]],
                  states: dict[int, str]) -> list[dict[str, Any]]:
    """
    One record per sent frame: its ~/bbox (matched by header stamp), latency and state.

    ``sent``: (sequence index, stamp ns) in sending order; ``bboxes``: stamp ns -> (received
    ns, box or None); ``states``: stamp ns -> state from ~/status. A result whose stamp was
    never sent is ignored (another publisher on the topics).
    """
    records = []
    for index, stamp in sent:
        got = bboxes.get(stamp)
        records.append({'index': index, 'stamp': stamp, 'answered': got is not None,
                        'box': got[1] if got else None,
                        'latency_ms': (got[0] - stamp) / 1e6 if got else None,
                        'state': states.get(stamp)})
    return records


def first_tracking(records: Sequence[dict], start: int) -> Optional[int]:
    """Position of the first answered record at or after ``start`` that is not idle."""
    for k in range(start, len(records)):
        r = records[k]
        if r['answered'] and r['state'] != 'idle' and (r['box'] is not None
                                                       or r['state'] is not None):
            return k
    return None


def stream_figures(records: Sequence[dict], init_pos: int, init_sent_ns: int
                   ) -> dict[str, Any]:
    """
    Throughput, answered fraction, latency and first-result delay of matched records.

    ``init_pos``: position (in sending order) of the frame the initial box belongs to;
    ``init_sent_ns``: when the box was sent (the stamp of that frame for ``initial_bbox``).
    Steady state is measured from the first tracking result on (its own latency includes the
    tracker's initialisation, reported as the first-result delay instead).
    """
    first = first_tracking(records, init_pos)
    out: dict[str, Any] = {'sent': len(records) - init_pos, 'first_result_pos': first}
    if first is None:
        return {**out, 'answered': 0, 'results_per_s': None, 'answered_fraction': None,
                'answered_fraction_from_init': 0.0, 'unanswered': len(records) - init_pos,
                'latency_ms': percentiles([]), 'first_result_ms': None}
    first_ms = records[first]['latency_ms'] + (records[first]['stamp'] - init_sent_ns) / 1e6
    steady = records[first:]
    answered = [r for r in steady if r['answered']]
    span_s = (answered[-1]['stamp'] - answered[0]['stamp']) / 1e9
    return {**out, 'answered': len(answered),
            'results_per_s': (len(answered) - 1) / span_s if span_s > 0 else None,
            'answered_fraction': len(answered) / len(steady),
            'answered_fraction_from_init': len(answered) / (len(records) - init_pos),
            'unanswered': len(steady) - len(answered),
            'latency_ms': percentiles([r['latency_ms'] for r in answered[1:]]),
            'first_result_ms': first_ms}


def accuracy(records: Sequence[dict], groundtruth: Sequence, start: int) -> dict[str, Any]:
    """
    Success rates from ``start`` on: answered frames, and every frame holding the last box.

    The frame the tracker was initialised on is excluded (its box is the ground truth).
    """
    from mmdff_ros.eval import metrics
    answered_pred, answered_gt, held_pred, held_gt = [], [], [], []
    box = None
    for r in records[start + 1:]:
        if r['answered']:
            box = r['box']
            answered_pred.append(box)
            answered_gt.append(groundtruth[r['index']])
        held_pred.append(box)
        held_gt.append(groundtruth[r['index']])
    return {'answered_frames': len(answered_gt),
            'success_answered': metrics.success_rate(answered_pred, answered_gt)
            if answered_gt else None,
            'success_all_frames_held': metrics.success_rate(held_pred, held_gt)
            if held_gt else None}


def fault_figures(name: str, window: Sequence[int], records: Sequence[dict],
                  groundtruth: Sequence) -> dict[str, Any]:
    """Return the fault, its window (sending order) and the answered frames after it, scored."""
    after = records[window[1]:]
    answered = [r for r in after if r['answered']]
    states = [r['state'] for r in answered if r['state']]
    return {'name': name, 'window': list(window),
            'answered_in_window': sum(r['answered'] for r in records[window[0]:window[1]]),
            'answered_after': len(answered), 'sent_after': len(after),
            'state_end': states[-1] if states else None,
            'success_answered_after': accuracy(records, groundtruth,
                                               window[1] - 1)['success_answered']}


def cpu_percent(before: dict[str, float], after: dict[str, float]) -> Optional[float]:
    """CPU use between two /proc samples in % of one core (None if the wall time is zero)."""
    wall = after['wall'] - before['wall']
    return 100.0 * (after['cpu'] - before['cpu']) / wall if wall > 0 else None


# ---------------------------------------------------------------------------- /proc
_TICK = os.sysconf('SC_CLK_TCK')


def _stat_cpu(path: str) -> tuple[str, float]:
    """(comm, user + system CPU seconds) of a /proc/<pid>[/task/<tid>]/stat file."""
    with open(path) as f:
        text = f.read()
    comm = text[text.index('(') + 1:text.rindex(')')]
    fields = text[text.rindex(')') + 2:].split()
    return comm, (int(fields[11]) + int(fields[12])) / _TICK  # utime, stime


def proc_sample(pid: int) -> dict[str, Any]:
    """CPU seconds (process and per thread) and RSS of ``pid`` now."""
    threads = {}
    for tid in os.listdir(f'/proc/{pid}/task'):
        try:
            threads[int(tid)] = _stat_cpu(f'/proc/{pid}/task/{tid}/stat')
        except (OSError, ValueError):
            pass  # the thread ended meanwhile
    rss_kb = 0
    with open(f'/proc/{pid}/status') as f:
        for line in f:
            if line.startswith('VmRSS:'):
                rss_kb = int(line.split()[1])
    return {'wall': time.monotonic(), 'cpu': _stat_cpu(f'/proc/{pid}/stat')[1],
            'threads': threads, 'rss_mb': rss_kb / 1024.0}


def thread_cpu(before: dict, after: dict, top: int = 8) -> list[dict[str, Any]]:
    """List the busiest threads between two samples: tid, name, % of one core."""
    wall = after['wall'] - before['wall']
    rows = []
    for tid, (comm, cpu) in after['threads'].items():
        used = cpu - before['threads'].get(tid, (comm, 0.0))[1]
        rows.append({'tid': tid, 'name': comm, 'cpu_pct': 100.0 * used / wall if wall else 0.0})
    return sorted(rows, key=lambda r: -r['cpu_pct'])[:top]


# ---------------------------------------------------------------------------- camera process
def run_camera(args) -> int:
    """Run the camera: encode, wait for subscribers and 'go', send, write what was sent."""
    from mmdff_ros.eval.datasets import load_sequence
    from mmdff_ros.ros.seq2bag import frame_messages
    import rclpy
    from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import CameraInfo, Image, RegionOfInterest

    seq = load_sequence(args.sequence)
    frames = [f for f, _ in zip(seq.frames(), range(args.frames))]
    order = pass_indices(len(frames), args.count)
    messages = []  # per frame, in INPUTS order: serialized bytes (stamp patched at send)
    for frame in frames:
        color, depth, info = frame_messages(frame, 0)
        blobs = [bytearray(serialize_message(m)) for m in (info, color, depth)]
        if any(b[:2] != CDR_LE for b in blobs):
            raise BenchmarkError('unexpected CDR encapsulation (not little-endian)')
        messages.append(blobs)
    fault = Fault(args.fault, args.count, args.rate, (info, color, depth), serialize_message)
    del frames

    rclpy.init(args=['--ros-args', '-r', f'__ns:={NAMESPACE}'])
    node = rclpy.create_node('benchmark_camera')
    qos = (qos_profile_sensor_data if args.camera_qos == 'sensor_data'
           else QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE))
    pubs = [node.create_publisher(t, topic, qos)
            for t, topic in zip((CameraInfo, Image, Image), INPUTS)]
    roi_pub = node.create_publisher(RegionOfInterest, f'{NODE_NAME}/init_roi',
                                    QoSProfile(depth=10))
    wanted = pubs + ([roi_pub] if args.init_pos >= 0 else [])
    deadline = time.monotonic() + START_TIMEOUT_S
    while not all(p.get_subscription_count() > 0 for p in wanted):
        if time.monotonic() > deadline:
            print('camera: the tracker did not subscribe', file=sys.stderr, flush=True)
            return 1
        time.sleep(0.05)
    # The tracker's readers match these writers a moment after the writers see them; frames
    # sent in between are lost (best effort), and the initial box would land on a later frame.
    time.sleep(SETTLE_S)
    print('ready', flush=True)
    if sys.stdin.readline().strip() != 'go':
        return 1
    sent, late, roi_sent_ns = [], [], None
    x, y, w, h = (int(round(v)) for v in args.init_box)
    t0, cpu0 = time.monotonic(), time.process_time()
    try:
        for k in range(len(order)):
            delay = t0 + fault.send_time(k) - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            elif not (fault.name == 'stall' and fault.in_window(k)):
                late.append(-delay * 1e3)
            index = fault.index(k, order)
            stamp = fault.stamp(k, node.get_clock().now().nanoseconds,
                                sent[0][1] if sent else 0)
            sec, nsec = divmod(stamp, 10**9)
            for i, blob in fault.messages(k, messages[index]):
                struct.pack_into('<iI', blob, 4, sec, nsec)
                pubs[i].publish(bytes(blob))
            sent.append((index, stamp))
            if k == args.init_pos:
                roi_pub.publish(RegionOfInterest(x_offset=x, y_offset=y, width=w, height=h))
                roi_sent_ns = node.get_clock().now().nanoseconds
    except KeyboardInterrupt:
        pass
    wall = time.monotonic() - t0
    Path(args.sent_out).write_text(json.dumps({
        'sent': sent, 'fault_window': fault.window, 'roi_sent_ns': roi_sent_ns,
        'late_frames': len(late),
        'late_ms': percentiles(late), 'wall_s': wall,
        'cpu_pct': 100.0 * (time.process_time() - cpu0) / wall if wall > 0 else None}))
    time.sleep(0.5)  # let the middleware deliver the last frame before the process goes
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


# ---------------------------------------------------------------------------- listener
class Listener:
    """~/bbox, ~/status and /diagnostics of the tracker, spun in a background thread."""

    def __init__(self):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PolygonStamped
        from mmdff_ros.ros.demo_camera import polygon_box
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile

        self._polygon_box = polygon_box
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('benchmark_listener', namespace=NAMESPACE,
                                      context=self.context)
        qos = QoSProfile(depth=100)  # reliable and deep: every result is counted
        self.topics = [f'{NAMESPACE}/{NODE_NAME}/bbox', f'{NAMESPACE}/{NODE_NAME}/status']
        self.node.create_subscription(PolygonStamped, self.topics[0], self._on_bbox, qos)
        self.node.create_subscription(DiagnosticArray, self.topics[1], self._on_status, qos)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, qos)
        self.lock = threading.Lock()
        self.bboxes: dict[int, tuple[int, Any]] = {}
        self.states: dict[int, str] = {}
        self.node_timings: dict[str, list[float]] = {}
        self.diagnostics: dict[str, Any] = {}
        self.diagnostics_at = 0.0
        self.first_at: Optional[float] = None  # monotonic time of the first non-empty box
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # shutting down
                return

    @staticmethod
    def _stamp(msg) -> int:
        return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec

    def _on_bbox(self, msg) -> None:
        box = self._polygon_box(msg)
        with self.lock:
            self.bboxes[self._stamp(msg)] = (time.time_ns(), box)
            if box is not None and self.first_at is None:
                self.first_at = time.monotonic()

    def _on_status(self, msg) -> None:
        if not msg.status:
            return
        values = {kv.key: kv.value for kv in msg.status[0].values}
        with self.lock:
            self.states[self._stamp(msg)] = values.get('state')
            for key, value in values.items():
                if key.startswith('latency_') and key.endswith('_ms'):
                    try:
                        self.node_timings.setdefault(key[8:-3], []).append(float(value))
                    except ValueError:
                        pass

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            if NODE_NAME in status.name and 'frame' not in status.name:
                with self.lock:
                    self.diagnostics = {kv.key: kv.value for kv in status.values}
                    self.diagnostics_at = time.monotonic()

    def matched(self) -> bool:
        return all(self.node.count_publishers(t) > 0 for t in self.topics)

    def close(self) -> None:
        import rclpy
        rclpy.try_shutdown(context=self.context)
        self._thread.join(timeout=2.0)
        self.node.destroy_node()


# ---------------------------------------------------------------------------- orchestration
def _node_counters(diagnostics: dict[str, str]) -> dict[str, float]:
    """Pick the node's drop / loss counters from its last /diagnostics message."""
    out = {}
    for key, value in diagnostics.items():
        if any(word in key for word in ('dropped', 'lost', 'unmatched', 'discarded')):
            try:
                out[key] = float(value)
            except ValueError:
                pass
    return out


def _stop(proc: subprocess.Popen, timeout: float = STOP_TIMEOUT_S,
          group: bool = False) -> dict[str, Any]:
    """
    SIGINT, then SIGTERM, then SIGKILL: how the process ended and how long it took.

    ``group``: to its whole process group (its own session), as Ctrl-C in a terminal does:
    ``ros2 run`` leaves the signal to its child.
    """
    t0 = time.monotonic()
    for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        if proc.poll() is not None:
            break
        if group:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
        try:
            proc.wait(wait)
            return {'signal': sig.name, 'returncode': proc.returncode,
                    'seconds': time.monotonic() - t0}
        except subprocess.TimeoutExpired:
            continue
    return {'signal': None, 'returncode': proc.poll(), 'seconds': time.monotonic() - t0}


def _py_spy_command(args, pid: int, seconds: float) -> list[str]:
    """py-spy recording every thread of ``pid``, idle ones too, for the stream's duration."""
    exe = shutil.which('py-spy') or str(Path(sys.executable).with_name('py-spy'))
    return [exe, 'record', '--pid', str(pid), '--idle', '--threads', '--rate', '100',
            '--duration', str(max(1, int(seconds))), '--format', 'raw',
            '--output', str(args.py_spy), *args.py_spy_args.split()]


def _read_lines(stream, out: queue.Queue) -> None:
    for line in stream:
        out.put(line.strip())


def _sequence(args):
    from mmdff_ros.eval.datasets import load_sequence
    from mmdff_ros.ros.demo import generated_sequence
    if args.sequence:
        return load_sequence(args.sequence)
    return generated_sequence(args.attribute, args.frames, (640, 480), args.seed,
                              log=lambda text: print(f'benchmark_node: {text}', flush=True))


def _image_box(box, width: int, height: int) -> list[int]:
    """Round a float box to integer [x, y, w, h] inside the image (initial_bbox, init_roi)."""
    from mmdff_ros.frame import clip_box
    x, y, w, h = clip_box(box, width, height)
    return [int(round(x)), int(round(y)), max(1, int(round(w))), max(1, int(round(h)))]


def tracker_command(args, init_box: list[int]) -> list[str]:
    """Return the tracker's command line for ``--start`` (in NAMESPACE, on the camera's topics)."""
    box = json.dumps(init_box) if args.init == 'param' else None
    if args.start == 'ros2-launch':  # the launch file's arguments; inputs under NAMESPACE
        if args.num_threads is not None or args.param or args.node_module != DEFAULT_MODULE:
            raise BenchmarkError('--start ros2-launch takes no --num-threads, --param or '
                                 '--node-module (the launch file has no such arguments)')
        cmd = ['ros2', 'launch', 'mmdff_ros', 'tracker.launch.py', f'namespace:={NAMESPACE}',
               f'camera:={NAMESPACE}', 'color_topic:=color/image_raw',
               'depth_topic:=depth/image_raw', 'camera_info_topic:=color/camera_info']
        if args.params_file:
            cmd.append(f'params_file:={args.params_file}')
        return cmd + ([f'initial_bbox:={box}'] if box else [])
    if args.start == 'ros2-run':
        if args.node_module != DEFAULT_MODULE:
            raise BenchmarkError('--start ros2-run runs the installed tracker, not --node-module')
        cmd = ['ros2', 'run', 'mmdff_ros', 'tracker', '--ros-args']
    else:
        cmd = [sys.executable, '-m', args.node_module, '--ros-args']
    cmd += ['-r', f'__ns:={NAMESPACE}']
    if args.params_file:
        cmd += ['--params-file', args.params_file]
    if box:
        cmd += ['-p', f'initial_bbox:={box}']
    if args.num_threads is not None:
        cmd += ['-p', f'num_threads:={args.num_threads}']
    for item in args.param:
        cmd += ['-p', item]
    return cmd


def node_pid(pid: int) -> int:
    """Return the tracker's pid: ``pid``, or the leaf process ``ros2 run`` / ``launch`` started."""
    while True:
        try:
            with open(f'/proc/{pid}/task/{pid}/children') as f:
                children = [int(c) for c in f.read().split()]
        except OSError:
            return pid
        if not children:
            return pid
        pid = children[0]


def run(args) -> dict[str, Any]:
    """Run the three processes and return the report (see the module docstring)."""
    seq = _sequence(args)
    n = min(args.frames, len(seq))
    count = (int(round(args.duration * args.rate)) if args.duration
             else args.loops * n - (args.loops - 1))
    init_pos = int(round(args.init_after * args.rate)) if args.init == 'topic' else 0
    if init_pos >= count:
        raise BenchmarkError(f'--init-after {args.init_after} s is past the end of the stream')
    order = pass_indices(n, count)
    gt = list(seq.groundtruth[:n])
    init_index = order[init_pos]
    box = seq.init_box if init_index == 0 else gt[init_index]
    if box is None:
        raise BenchmarkError(f'the target is absent in frame {init_index}: change --init-after')
    first = next(seq.frames())
    init_box = _image_box(box, first.width, first.height)
    out_dir = Path(args.output)
    out_dir.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, PYTHONUNBUFFERED='1')
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')  # the listener too

    node_cmd = tracker_command(args, init_box)
    sent_file = Path(tempfile.mkstemp(prefix='sent-', suffix='.json', dir=out_dir)[1])
    camera_cmd = [sys.executable, os.path.abspath(__file__), '--role', 'camera',
                  '--sequence', str(seq.path),
                  '--frames', str(n), '--rate', str(args.rate), '--count', str(count),
                  '--init-pos', str(init_pos if args.init == 'topic' else -1),
                  '--init-box', *map(str, init_box), '--sent-out', str(sent_file),
                  '--camera-qos', args.camera_qos,
                  '--fault', args.fault]
    log = lambda text: print(f'benchmark_node: {text}', flush=True)  # noqa: E731
    load_start = list(os.getloadavg())
    log(f'{seq.name}: {count} frames ({n} per pass) at {args.rate:g} Hz, init box {init_box} '
        f'by {"initial_bbox" if args.init == "param" else "~/init_roi"}; camera QoS '
        f'{args.camera_qos}; Fast DDS profile '
        f'{os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE") or "default (tracker: its own)"}; '
        f'load {load_start[0]:.2f}')

    listener = Listener()
    tracker = camera = None
    files = {k: open(out_dir / f'{k}.log', 'w') for k in ('tracker', 'camera', 'py-spy')}
    spy = None
    report: dict[str, Any] = {}
    try:
        tracker = subprocess.Popen(node_cmd, env=env, stdout=files['tracker'],
                                   stderr=subprocess.STDOUT, start_new_session=True)
        camera = subprocess.Popen(camera_cmd, env=env, stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, stderr=files['camera'], text=True,
                                  start_new_session=True)
        lines: queue.Queue = queue.Queue()
        threading.Thread(target=_read_lines, args=(camera.stdout, lines), daemon=True).start()
        deadline = time.monotonic() + START_TIMEOUT_S
        ready = False
        while not (ready and listener.matched()):
            if time.monotonic() > deadline or tracker.poll() is not None \
                    or camera.poll() is not None:
                raise BenchmarkError(f'start failed (see {out_dir}/tracker.log, camera.log)')
            try:
                ready = ready or lines.get(timeout=0.1) == 'ready'
            except queue.Empty:
                pass
        tracker_pid = node_pid(tracker.pid)
        procs = {'tracker': tracker_pid, 'listener': os.getpid()}
        start = {k: proc_sample(pid) for k, pid in procs.items()}
        log(f'tracker pid {tracker_pid} ready (RSS {start["tracker"]["rss_mb"]:.0f} MB); '
            'streaming')
        camera.stdin.write('go\n')
        camera.stdin.flush()
        stream_s = count / args.rate
        if args.py_spy:
            spy = subprocess.Popen(_py_spy_command(args, tracker_pid, stream_s),
                                   stdout=files['py-spy'], stderr=subprocess.STDOUT)
        rss = [(0.0, start['tracker']['rss_mb'])]
        rss_first = None
        t0 = time.monotonic()
        while camera.poll() is None:
            if tracker.poll() is not None:
                raise BenchmarkError(f'the tracker exited during the run (see '
                                     f'{out_dir}/tracker.log)')
            if time.monotonic() - t0 > stream_s + 60.0:
                raise BenchmarkError('the camera did not finish its stream')
            time.sleep(0.5)
            sample = proc_sample(tracker_pid)
            rss.append((sample['wall'] - start['tracker']['wall'], sample['rss_mb']))
            if rss_first is None and listener.first_at is not None:
                rss_first = sample['rss_mb']
            if len(rss) % 120 == 0:
                log(f'{time.monotonic() - t0:.0f} s: {len(listener.bboxes)} results, tracker '
                    f'RSS {sample["rss_mb"]:.0f} MB')
        # The camera has exited: it measured its own CPU over the stream.
        end = {'tracker': proc_sample(tracker_pid), 'listener': proc_sample(os.getpid())}
        camera_sent = json.loads(sent_file.read_text())
        sent = [tuple(s) for s in camera_sent['sent']]
        # Drain: the newest frame is processed; wait for it and for a fresh /diagnostics.
        drain_end = time.monotonic() + args.drain
        stream_end = time.monotonic()
        while time.monotonic() < drain_end:
            with listener.lock:
                done = sent and sent[-1][1] in listener.bboxes
                fresh = listener.diagnostics_at > stream_end
            if done and fresh:
                break
            time.sleep(0.05)
        if spy is not None:
            try:
                spy.wait(timeout=30.0)  # it writes its file when its --duration is over
            except subprocess.TimeoutExpired:
                pass
        report['tracker_stop'] = _stop(tracker, group=args.start == 'ros2-run')
    finally:
        for proc in (spy, camera, tracker):
            if proc is not None and proc.poll() is None:
                _stop(proc)
        for f in files.values():
            f.close()
        listener.close()

    with listener.lock:
        records = match_results(sent, listener.bboxes, listener.states)
        diagnostics = dict(listener.diagnostics)
        timings = {k: percentiles(v) for k, v in listener.node_timings.items()}
    init_sent_ns = (camera_sent['roi_sent_ns'] if args.init == 'topic' else sent[init_pos][1])
    figures = stream_figures(records, init_pos, init_sent_ns)
    camera_cpu = camera_sent['cpu_pct']
    report.update({
        'sequence': seq.name, 'frames_per_pass': n, 'rate_hz': args.rate, 'init': args.init,
        'camera_qos': args.camera_qos,
        'init_box': init_box, 'num_threads': args.num_threads, 'params': args.param,
        'node_command': node_cmd, 'load_avg_start': load_start,
        'fastdds_profile': os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE'),
        **figures,
        'node_counters': _node_counters(diagnostics),
        'node_timings_ms': timings,
        'accuracy': accuracy(records, gt, figures['first_result_pos'] or init_pos),
        'fault': fault_figures(args.fault, camera_sent['fault_window'], records, gt),
        'camera': {'wall_s': camera_sent['wall_s'], 'late_frames': camera_sent['late_frames'],
                   'late_ms': camera_sent['late_ms'], 'cpu_pct': camera_cpu},
        'cpu_pct': {'tracker': cpu_percent(start['tracker'], end['tracker']),
                    'listener': cpu_percent(start['listener'], end['listener']),
                    'camera': camera_cpu},
        'tracker_threads': thread_cpu(start['tracker'], end['tracker']),
        # Less sensitive to other load than results/s: what one result costs the node.
        'tracker_cpu_ms_per_result': 1e3 * (end['tracker']['cpu'] - start['tracker']['cpu'])
        / figures['answered'] if figures['answered'] else None,
        'tracker_rss_mb': {'ready': rss[0][1], 'first_result': rss_first, 'end': rss[-1][1],
                           'max': max(r for _, r in rss),
                           'series': [(round(t, 1), round(r, 1)) for t, r in rss[::20]]},
        'load_avg': list(os.getloadavg()),
        'stream_s': stream_s,
        'frames': records,   # per sent frame: index, stamp, answered, box, latency_ms, state
    })
    if rss_first:
        report['tracker_rss_mb']['growth_from_first_result_pct'] = \
            100.0 * (rss[-1][1] - rss_first) / rss_first
    # The first result's RSS precedes the allocator's warm-up (buffers of the first frames);
    # growth over the second half of a long run is what a leak would show.
    half = next(r for t, r in rss if t >= rss[-1][0] / 2)
    report['tracker_rss_mb']['growth_second_half_pct'] = 100.0 * (rss[-1][1] - half) / half
    sent_file.unlink(missing_ok=True)
    return report


def _fmt(value, digits: int = 1, unit: str = '') -> str:
    return 'n/a' if value is None or (isinstance(value, float) and math.isnan(value)) \
        else f'{value:.{digits}f}{unit}'


def print_report(r: dict[str, Any]) -> None:
    lat, acc, rss, cpu = r['latency_ms'], r['accuracy'], r['tracker_rss_mb'], r['cpu_pct']
    print(f'results/s {_fmt(r["results_per_s"], 2)}; answered '
          f'{_fmt(100 * r["answered_fraction"] if r["answered_fraction"] is not None else None)}'
          f' % of the frames from the first result on ({r["answered"]} of '
          f'{r["sent"]} sent from init; {r["unanswered"]} unanswered after the first result)')
    print(f'latency stamp -> ~/bbox p50 {_fmt(lat["p50"])} ms, p95 {_fmt(lat["p95"])} ms, '
          f'max {_fmt(lat["max"])} ms; first result {_fmt(r["first_result_ms"], 0)} ms after '
          'the init box')
    print('node counters: ' + (', '.join(f'{k} {v:g}' for k, v in r['node_counters'].items())
                               or 'n/a (no /diagnostics)'))
    print(f'CPU % of one core: tracker {_fmt(cpu["tracker"])}, camera {_fmt(cpu["camera"])}, '
          f'listener {_fmt(cpu["listener"])}; tracker threads: '
          + ', '.join(f'{t["name"]}[{t["tid"]}] {t["cpu_pct"]:.0f}'
                      for t in r['tracker_threads'][:5]))
    stages = ', '.join(f'{k} {v["p50"]:.1f} ms' for k, v in r['node_timings_ms'].items())
    print(f'tracker CPU per result {_fmt(r["tracker_cpu_ms_per_result"], 0)} ms; node timings '
          f'(~/status p50): {stages or "n/a"}')
    print(f'tracker RSS ready {_fmt(rss["ready"], 0)} MB, first result '
          f'{_fmt(rss["first_result"], 0)} MB, end {_fmt(rss["end"], 0)} MB, max '
          f'{_fmt(rss["max"], 0)} MB (growth from the first result '
          f'{_fmt(rss.get("growth_from_first_result_pct"), 1)} %, over the second half '
          f'{_fmt(rss["growth_second_half_pct"], 1)} %)')
    print(f'success rate: answered frames {_fmt(acc["success_answered"], 3)} '
          f'({acc["answered_frames"]}), every frame holding the last box '
          f'{_fmt(acc["success_all_frames_held"], 3)}')
    f = r['fault']
    if f['name'] != 'none':
        print(f'fault {f["name"]} in sends {f["window"][0]}-{f["window"][1] - 1}: '
              f'{f["answered_in_window"]} answered in it; after it {f["answered_after"]} of '
              f'{f["sent_after"]} answered, success {_fmt(f["success_answered_after"], 3)}, '
              f'state at the end {f["state_end"]}')
    cam = r['camera']
    print(f'camera: {cam["late_frames"]} frames sent late (p95 {_fmt(cam["late_ms"]["p95"])} '
          f'ms); tracker stopped by {r["tracker_stop"]["signal"]} in '
          f'{r["tracker_stop"]["seconds"]:.1f} s (exit {r["tracker_stop"]["returncode"]}); '
          f'load {", ".join(f"{v:.2f}" for v in r["load_avg"])}')


def build_parser() -> argparse.ArgumentParser:
    from mmdff_ros.eval.generator import ATTRIBUTES
    p = argparse.ArgumentParser(prog='benchmark_node', description=__doc__.split('\n\n')[0])
    p.add_argument('--sequence', metavar='FOLDER', help='PTB or VOT-RGBD folder (default: a '
                   'generated sequence, rendered once into the demo cache)')
    p.add_argument('--attribute', default=DEFAULT_ATTRIBUTE, choices=ATTRIBUTES,
                   help=f'generated scenario (default {DEFAULT_ATTRIBUTE})')
    p.add_argument('--frames', type=int, default=DEFAULT_FRAMES,
                   help=f'frames per pass (default {DEFAULT_FRAMES})')
    p.add_argument('--seed', type=int, default=0, help='generated sequence seed')
    p.add_argument('--rate', type=float, default=30.0, help='camera rate, Hz (default 30)')
    p.add_argument('--camera-qos', choices=('sensor_data', 'reliable'), default='sensor_data',
                   help="the camera's publishers: sensor data (best effort, default) or "
                   "reliable (realsense2_camera's and openni2's default)")
    length = p.add_mutually_exclusive_group()
    length.add_argument('--loops', type=int, default=1,
                        help='passes over the sequence, alternately forwards and backwards')
    length.add_argument('--duration', type=float, metavar='S',
                        help='stream for S seconds instead (passes repeat as with --loops)')
    p.add_argument('--fault', default='none', choices=FAULTS,
                   help='what the camera does wrong (scripts/camera_faults.py; default none)')
    p.add_argument('--num-threads', type=int, help="the node's num_threads (default: its own)")
    p.add_argument('--param', action='append', default=[], metavar='NAME:=VALUE',
                   help='another node parameter (repeatable)')
    p.add_argument('--params-file', metavar='YAML', help='node parameters file (ROS format)')
    p.add_argument('--init', choices=('param', 'topic'), default='param',
                   help='initial box by the initial_bbox parameter (default) or ~/init_roi')
    p.add_argument('--init-after', type=float, default=1.0, metavar='S',
                   help='with --init topic: seconds of stream before the box is sent')
    p.add_argument('--drain', type=float, default=5.0, metavar='S',
                   help='after the stream, wait up to S s for the last result')
    p.add_argument('--node-module', default=DEFAULT_MODULE,
                   help='module run as the node (python -m; default the tracker)')
    p.add_argument('--start', choices=('module', 'ros2-run', 'ros2-launch'), default='module',
                   help='start the tracker by python -m --node-module (default), `ros2 run '
                   'mmdff_ros tracker` or `ros2 launch mmdff_ros tracker.launch.py` (installed '
                   'package and ros2 CLI: scripts/check_real_launch.sh)')
    p.add_argument('--output', default='out/benchmark_node', metavar='DIR',
                   help='logs of the node and the camera (default ./out/benchmark_node)')
    p.add_argument('--json', metavar='FILE', help='also write the report as JSON')
    p.add_argument('--py-spy', metavar='FILE', help='profile the tracker during the stream '
                   'with py-spy (pip install py-spy): every thread, idle too, collapsed stacks')
    p.add_argument('--py-spy-args', default='', metavar='"ARGS"',
                   help='more py-spy record options, e.g. "--gil" or "--native"')
    # The camera process (this script run again).
    p.add_argument('--role', choices=('camera',), help=argparse.SUPPRESS)
    p.add_argument('--count', type=int, help=argparse.SUPPRESS)
    p.add_argument('--init-pos', type=int, default=-1, help=argparse.SUPPRESS)
    p.add_argument('--init-box', type=float, nargs=4, help=argparse.SUPPRESS)
    p.add_argument('--sent-out', help=argparse.SUPPRESS)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    if args.role == 'camera':
        return run_camera(args)
    if not (args.rate > 0 and math.isfinite(args.rate)):
        print(f'benchmark_node: error: --rate must be > 0 Hz, got {args.rate}', file=sys.stderr)
        return 2
    if args.frames < 2 or args.loops < 1 or (args.duration is not None and args.duration <= 0):
        print('benchmark_node: error: need --frames >= 2, --loops >= 1, --duration > 0',
              file=sys.stderr)
        return 2
    try:
        report = run(args)
    except (BenchmarkError, ValueError) as exc:
        print(f'benchmark_node: error: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    print_report(report)
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
