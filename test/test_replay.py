# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""replay: a small bag played through real rclpy topics in one process (timing, remap, /clock)."""
import os
from pathlib import Path
import random
import subprocess
import sys
import threading
import time
from types import SimpleNamespace

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PolygonStamped
from mmdff_ros.frame import Frame, Intrinsics, TRACKING, TrackResult
from mmdff_ros.ros import replay
from mmdff_ros.ros.node import TrackerNode
from mmdff_ros.ros.replay import BagPlayer, message_class, parse_remaps, ReplayError
from mmdff_ros.ros.seq2bag import write_bag
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image

N = 6
RATE = 30.0
RELIABLE = QoSProfile(depth=10)


def _frames(n=N):
    rng = np.random.default_rng(1)
    return [Frame(rng.integers(0, 256, (24, 32, 3), dtype=np.uint8),
                  rng.uniform(0.5, 4.0, (24, 32)).astype(np.float32),
                  Intrinsics(40.0, 41.0, 16.0, 12.0), 0.0) for _ in range(n)]


@pytest.fixture(params=['mcap', 'sqlite3'])
def bag(request, tmp_path):
    path = tmp_path / 'bag'
    summary = write_bag(_frames(), path, storage=request.param, namespace='/camera',
                        stamps='synthetic', rate=RATE, start=5.0)
    return path, summary


class Listener(Node):
    """Records the stamps of colour images, camera_info stamps, /clock."""

    def __init__(self, context, color_topic, info_topic, qos=qos_profile_sensor_data):
        super().__init__('listener', context=context)
        self.color, self.info, self.clock = [], [], []
        self.create_subscription(Image, color_topic, self._on_color, qos)
        self.create_subscription(CameraInfo, info_topic, self._on_info, qos)
        # A deep history: the test checks every /clock tick, not what a use_sim_time node needs.
        self.create_subscription(Clock, '/clock', self._on_clock,
                                 QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))

    @staticmethod
    def _ns(stamp):
        return stamp.sec * 10**9 + stamp.nanosec

    def _on_color(self, msg):
        self.color.append(self._ns(msg.header.stamp))

    def _on_info(self, msg):
        self.info.append(self._ns(msg.header.stamp))

    def _on_clock(self, msg):
        self.clock.append(self._ns(msg.clock))


def _play(executor, player, listener, topic, stop_when=None, extra_wait=0.3):
    """
    Run ``player.play`` in a thread while spinning the listener; returns the stats.

    Waits first for a subscriber on ``topic`` (and /clock), or on every topic when None.
    ``stop_when()`` true stops a looping player.
    """
    executor.add_node(player.node)
    executor.add_node(listener)
    topics = list(player.publishers) if topic is None else [topic] + (
        ['/clock'] if '/clock' in player.publishers else [])
    assert player.wait_for_subscribers(5.0, topics,
                                       spin=lambda: executor.spin_once(timeout_sec=0.01))
    # Matched on the writer side; a best-effort reader also drops data from a writer it has
    # not matched yet, so wait for the reader side of every subscription the player feeds.
    readers = [sub for node in executor.get_nodes() for sub in node.subscriptions
               if sub.topic_name in player.publishers]
    deadline = time.monotonic() + 5.0
    while not all(sub.get_publisher_count() > 0 for sub in readers):
        assert time.monotonic() < deadline, 'subscriptions never matched the player'
        executor.spin_once(timeout_sec=0.01)
    result, stop = {}, threading.Event()
    thread = threading.Thread(target=lambda: result.update(stats=player.play(stop)))
    thread.start()
    give_up = time.monotonic() + 30.0  # bounded: a looping player never ends by itself
    while thread.is_alive():
        executor.spin_once(timeout_sec=0.01)
        if (stop_when is not None and stop_when()) or time.monotonic() > give_up:
            stop.set()
    deadline = time.monotonic() + extra_wait
    while time.monotonic() < deadline:  # drain what is still in flight
        executor.spin_once(timeout_sec=0.01)
    thread.join()
    return result['stats']


def test_replay_with_remap_clock_and_recorded_stamps(ros_context, ros_executor, bag):
    path, summary = bag
    node = Node('replay', context=ros_context)
    # Reliable end to end: best effort may lose the very first sample after matching, and
    # this test checks that nothing is lost or reordered by the player.
    player = BagPlayer(node, path, rate=2.0, qos='reliable',
                       remap=parse_remaps(['/camera/color/image_raw:=/cam2/rgb']))
    assert set(player.publishers) == {'/cam2/rgb', '/camera/depth/image_raw',
                                      '/camera/color/camera_info', '/clock'}
    listener = Listener(ros_context, '/cam2/rgb', '/camera/color/camera_info', RELIABLE)
    stats = _play(ros_executor, player, listener, '/cam2/rgb')
    want = [5 * 10**9 + round(i * 1e9 / RATE) for i in range(N)]
    assert stats.published == {'/cam2/rgb': N, '/camera/depth/image_raw': N,
                               '/camera/color/camera_info': N}
    assert listener.color == want  # recorded stamps, in order, none lost
    assert listener.info == want
    # /clock: bag time, never backwards within one pass, reaching the last stamp.
    assert listener.clock and listener.clock == sorted(listener.clock)
    assert listener.clock[0] == want[0] and listener.clock[-1] == want[-1]


class FakeClock:
    """The player's monotonic clock; it only moves when the player waits (``Stop.wait``)."""

    def __init__(self, now=1000.0):
        self.now = now
        self.monotonic = lambda: self.now


class Stop(threading.Event):
    """A stop event whose wait(timeout) advances the fake clock instead of sleeping."""

    def __init__(self, clock):
        super().__init__()
        self.clock = clock

    def wait(self, timeout=None):
        self.clock.now += timeout
        return self.is_set()


@pytest.mark.parametrize('rate', [0.5, 2.0])
def test_rate_paces_messages_and_clock_on_a_fake_clock(ros_context, bag, rate, monkeypatch):
    """
    Pace the messages and /clock from the recorded times, with no wall-clock sleeps.

    Each message goes out at (recorded time - first) / rate after the start, /clock runs at
    rate x wall time between messages, ticking at --clock-rate.
    """
    path, _ = bag
    clock = FakeClock()
    monkeypatch.setattr(replay, 'time', SimpleNamespace(monotonic=clock.monotonic))
    player = BagPlayer(Node('replay', context=ros_context), path, rate=rate, clock_rate=100.0)
    sent = []  # (output topic, fake time, message)
    for topic, pub in player.publishers.items():
        def record(msg, topic=topic, publish=pub.publish):
            sent.append((topic, clock.now, msg))
            publish(msg)
        pub.publish = record
    start = clock.now
    stats = player.play(Stop(clock))
    assert stats.total == 3 * N and stats.max_late_s == 0.0
    data = [(t, deserialize_message(m, Image if 'image' in topic else CameraInfo).header.stamp)
            for topic, t, m in sent if topic != '/clock']
    assert len(data) == 3 * N
    for t, stamp in data:
        bag_s = stamp.sec + stamp.nanosec * 1e-9 - 5.0  # recorded at the stamp, from 5 s
        assert t - start == pytest.approx(bag_s / rate, abs=1e-9)
    assert clock.now - start == pytest.approx((N - 1) / RATE / rate, abs=1e-9)
    ticks = [(t, m.clock.sec * 10**9 + m.clock.nanosec) for topic, t, m in sent
             if topic == '/clock']
    for t, bag_ns in ticks:  # bag time = first stamp + rate x elapsed wall time
        assert bag_ns == pytest.approx(5e9 + (t - start) * rate * 1e9, abs=2)
    gaps = np.diff([t for t, _ in ticks])
    assert ticks[-1][1] == 5 * 10**9 + round((N - 1) * 1e9 / RATE)
    assert gaps.max() <= 0.01 + 1e-9 and len(ticks) >= (N - 1) / RATE / rate / 0.01


def test_start_offset_and_topic_selection(ros_context, ros_executor, bag):
    path, _ = bag
    node = Node('replay', context=ros_context)
    player = BagPlayer(node, path, rate=4.0, start_offset=2.5 / RATE,
                       topics=['/camera/color/image_raw', '/camera/color/camera_info'],
                       clock=False)
    assert '/camera/depth/image_raw' not in player.publishers
    listener = Listener(ros_context, '/camera/color/image_raw', '/camera/color/camera_info')
    stats = _play(ros_executor, player, listener, '/camera/color/image_raw')
    want = [5 * 10**9 + round(i * 1e9 / RATE) for i in range(3, N)]
    assert listener.color == want
    assert stats.total == 2 * len(want) and listener.clock == []


def test_loop_repeats_until_stopped(ros_context, ros_executor, bag):
    path, _ = bag
    node = Node('replay', context=ros_context)
    # Reliable on both sides: a best-effort reader may lose the burst at the loop boundary.
    player = BagPlayer(node, path, rate=4.0, loop=True, topics=['/camera/color/image_raw'],
                       qos='reliable')
    listener = Listener(ros_context, '/camera/color/image_raw', '/camera/color/camera_info',
                        qos=RELIABLE)
    stats = _play(ros_executor, player, listener, '/camera/color/image_raw',
                  stop_when=lambda: len(listener.color) > 2 * N)
    stamps = listener.color
    assert stats.loops >= 2 and len(stamps) > 2 * N
    assert stamps[:2 * N] == 2 * stamps[:N]  # the second pass repeats the recorded stamps


def test_wait_for_acknowledgements_names_what_is_still_in_flight(ros_context, ros_executor,
                                                                 bag):
    """The CLI waits for reliable subscribers before exiting (it would drop the last frame)."""
    path, _ = bag
    player = BagPlayer(Node('replay', context=ros_context), path, topics=[
        '/camera/color/image_raw'], qos='reliable', clock=False)
    listener = Listener(ros_context, '/camera/color/image_raw', '/camera/color/camera_info',
                        qos=RELIABLE)
    _play(ros_executor, player, listener, '/camera/color/image_raw')
    assert player.wait_for_acknowledgements(2.0) == []
    pub = player.publishers['/camera/color/image_raw']
    waited = []
    pub.wait_for_all_acked = lambda timeout: waited.append(timeout) or False
    assert player.wait_for_acknowledgements(0.5) == ['/camera/color/image_raw']
    assert 0 < waited[0].nanoseconds <= 0.5e9


def test_qos_choices(ros_context, ros_executor, bag, tmp_path):
    """The recorded offer by default (seq2bag's: reliable, or sensor data), else the one named."""
    path, _ = bag
    sensor_bag = tmp_path / 'sensor_bag'
    write_bag(_frames(), sensor_bag, stamps='synthetic', qos='sensor_data')
    node = Node('replay', context=ros_context)
    for bag_path, kw, reliable in ((path, {}, True), (sensor_bag, {}, False),
                                   (path, {'qos': 'sensor'}, False),
                                   (sensor_bag, {'qos': 'reliable'}, True)):
        pubs = BagPlayer(node, bag_path, clock=False, **kw).publishers
        topic = next(t for t in pubs if t.endswith('color/image_raw'))
        profile = pubs[topic].qos_profile
        assert (profile.reliability == ReliabilityPolicy.RELIABLE) == reliable, (bag_path, kw)
    assert replay.build_parser().parse_args(['b']).qos == 'recorded'


def test_large_frames_profile_unless_the_user_set_one(tmp_path):
    """
    The replay participant gets the shipped profile; a profile the user named is kept.

    Checked in a fresh process with the wheel's rclpy: the 32 MiB shared-memory segment of
    config/fastdds_large_frames.xml is mapped (Fast DDS's default: 512 KiB).
    """
    env = {}
    assert 'fastdds_large_frames.xml' in replay.use_large_frames_profile(env)
    assert Path(env['FASTRTPS_DEFAULT_PROFILES_FILE']).is_file()
    for name in replay.PROFILE_VARIABLES:
        mine = {name: '/my/profile.xml'}
        assert '/my/profile.xml (kept)' in replay.use_large_frames_profile(mine)
        assert mine == {name: '/my/profile.xml'}
    script = """
import os, sys
from mmdff_ros.ros.replay import use_large_frames_profile
use_large_frames_profile()
import rclpy
rclpy.init()
node = rclpy.create_node('segment_check')
sizes = {}
for line in open('/proc/self/maps'):
    parts = line.split()
    if len(parts) >= 6 and os.path.basename(parts[5]).startswith('fastrtps_') \
            and 'port' not in parts[5]:
        start, end = (int(x, 16) for x in parts[0].split('-'))
        sizes[parts[5]] = sizes.get(parts[5], 0) + end - start
print(max(sizes.values()))
"""
    env = {k: v for k, v in os.environ.items() if k not in replay.PROFILE_VARIABLES}
    out = subprocess.run([sys.executable, '-c', script], env=env, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.split()[-1]) >= 32 * 2**20


def test_bad_input(ros_context, tmp_path, bag):
    path, _ = bag
    node = Node('replay', context=ros_context)
    with pytest.raises(ReplayError, match='not a rosbag2'):
        BagPlayer(node, tmp_path / 'nothing')
    with pytest.raises(ReplayError, match='not in the bag'):
        BagPlayer(node, path, topics=['/nope'])
    with pytest.raises(ReplayError, match='remapped topics not in the bag'):
        BagPlayer(node, path, remap={'/nope': '/x'})
    with pytest.raises(ReplayError, match='rate'):
        BagPlayer(node, path, rate=0.0)
    with pytest.raises(ReplayError, match='old_topic:=new_topic'):
        parse_remaps(['/a=/b'])
    with pytest.raises(ReplayError, match='not installed'):
        message_class('nonexistent_msgs/msg/Thing')
    with pytest.raises(ReplayError, match='no messages after'):
        BagPlayer(node, path, start_offset=100.0, clock=False).play()
    assert message_class('sensor_msgs/msg/Image') is Image


# ---------------------------------------------------------------------- replay into the node

class RecordingTracker:
    """Stand-in tracker: reports the initial box, records the stamps and calls it gets."""

    def __init__(self, params=None):
        self.debug = False
        self.box = None
        self.stamps, self.inits = [], 0

    def initialize(self, frame, box):
        self.inits += 1
        self.box = tuple(box)
        self.stamps.append(frame.stamp)
        return TrackResult(self.box, 1.0, TRACKING, timings={'total': 0.1})

    def track(self, frame):
        self.stamps.append(frame.stamp)
        return TrackResult(self.box, 0.9, TRACKING, timings={'total': 0.1})

    def reset(self):
        self.box = None


class Results(Node):

    def __init__(self, context):
        super().__init__('results', context=context)
        self.bbox, self.latency = [], []
        self.create_subscription(PolygonStamped, '/tracker/bbox', self._on_bbox,
                                 QoSProfile(depth=100))
        self.create_subscription(DiagnosticArray, '/tracker/status', self._on_status,
                                 QoSProfile(depth=100))

    def _on_bbox(self, msg):
        self.bbox.append((Listener._ns(msg.header.stamp), len(msg.polygon.points)))

    def _on_status(self, msg):
        values = {kv.key: kv.value for kv in msg.status[0].values}
        self.latency.append(float(values['end_to_end_latency_ms']))


@pytest.fixture
def tracker_node(ros_context):
    def make(**params):
        tracker = RecordingTracker()
        node = TrackerNode(lambda p: tracker, context=ros_context,
                           parameter_overrides=[Parameter(k, value=v)
                                                for k, v in params.items()])
        return node, tracker
    return make


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_replay_into_the_tracker_node_with_sim_time(ros_context, ros_executor, tmp_path,
                                                    tracker_node, storage):
    """
    Track the replayed frames on /clock, with the bag's stamps.

    The node's latency (ROS clock now - stamp) is measured on the bag's clock, not the wall clock.
    Reliable inputs (the node's input_qos reliable), so that no frame is lost in transport.
    """
    path = tmp_path / 'bag'
    write_bag(_frames(), path, storage=storage, stamps='synthetic', rate=RATE, start=5.0)
    node, tracker = tracker_node(use_sim_time=True, input_qos='reliable',
                                 initial_bbox=[4, 4, 10, 8])
    results = Results(ros_context)
    ros_executor.add_node(node)
    ros_executor.add_node(results)
    player = BagPlayer(Node('replay', context=ros_context), path, rate=0.5, qos='reliable')
    _play(ros_executor, player, results, None, extra_wait=1.0)
    want = [5 * 10**9 + round(i * 1e9 / RATE) for i in range(N)]
    got = [s for s, _ in results.bbox]
    # Bag stamps, in order, ending with the newest frame; a frame the worker had not picked up
    # before the next one arrived is dropped and counted (loaded 2-core machine), never lost.
    assert set(got) <= set(want) and got == sorted(got) and got[-1] == want[-1]
    assert len(got) + node.stats.counts['dropped_pairs'] == N, node.stats.counts
    assert len(got) >= N // 2
    assert all(points == 4 for _, points in results.bbox)
    assert tracker.stamps == pytest.approx([t / 1e9 for t in got], abs=1e-9)
    assert node.get_clock().ros_time_is_active
    span_ms = (want[-1] - want[0]) / 1e6
    assert results.latency and all(0.0 <= v <= span_ms + 1.0 for v in results.latency), \
        results.latency  # wall-clock now would give ~1e12 ms


def test_looping_bag_reinitialises_the_node(ros_context, ros_executor, tmp_path, tracker_node):
    """
    Reset the node at each pass of --loop (the recorded reliable offer, the node follows it).

    Stamps jump back at each pass; the node starts again from its initial box instead of tracking
    across.
    """
    path = tmp_path / 'bag'
    write_bag(_frames(), path, stamps='synthetic', rate=RATE, start=5.0)
    node, tracker = tracker_node(use_sim_time=True, initial_bbox=[4, 4, 10, 8])
    results = Results(ros_context)
    ros_executor.add_node(node)
    ros_executor.add_node(results)
    player = BagPlayer(Node('replay', context=ros_context), path, rate=0.5, loop=True)
    _play(ros_executor, player, results, None,
          stop_when=lambda: len(results.bbox) >= 2 * N + 1)
    assert tracker.inits >= 2
    stamps = [s for s, _ in results.bbox]
    jumps = [k for k in range(1, len(stamps)) if stamps[k] < stamps[k - 1]]
    assert jumps  # a later pass restarts near the bag's first stamp


LISTEN = """
import sys, time
import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import Image
rclpy.init()
node = Node('cli_listener')
got = []
node.create_subscription(Image, '/cli/rgb', lambda m: got.append(
    m.header.stamp.sec * 10**9 + m.header.stamp.nanosec), QoSProfile(depth=10))
print('ready', flush=True)
deadline = time.monotonic() + 30
while len(got) < int(sys.argv[1]) and time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.05)
print(' '.join(map(str, got)), flush=True)
"""


def test_cli_between_processes(tmp_path):
    """
    Run `replay` as a user does, heard by a node in another process.

    Localhost discovery on a random domain: this test's own small ROS graph.
    """
    path = tmp_path / 'bag'
    write_bag(_frames(), path, stamps='synthetic', rate=RATE, start=5.0)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=str(random.SystemRandom().randint(101, 200)))
    listener = subprocess.Popen([sys.executable, '-c', LISTEN, str(N)], env=env, text=True,
                                stdout=subprocess.PIPE)
    try:
        assert listener.stdout.readline().strip() == 'ready'
        replay = subprocess.run(
            [sys.executable, '-m', 'mmdff_ros.ros.replay', str(path), '--rate', '4',
             '--qos', 'reliable', '--wait-subscribers', '20',
             '--remap', '/color/image_raw:=/cli/rgb', '--topics', '/color/image_raw'],
            env=env, capture_output=True, text=True, timeout=60)
        out, _ = listener.communicate(timeout=40)
    finally:
        listener.kill()
    assert replay.returncode == 0, replay.stderr
    assert 'published 6 messages' in replay.stderr
    assert out.split() == [str(5 * 10**9 + round(i * 1e9 / RATE)) for i in range(N)]
    bad = subprocess.run([sys.executable, '-m', 'mmdff_ros.ros.replay', str(path), '--remap',
                          'no-separator'], env=env, capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and 'old_topic:=new_topic' in bad.stderr
