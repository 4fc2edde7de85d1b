# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
replay: play a rosbag2 recording (MCAP or sqlite3) into the ROS graph with its timing.

Like ``ros2 bag play`` (which is not available as a wheel): messages go out at their recorded
receive times scaled by ``--rate``, with ``--loop``, ``--start-offset``, ``--remap old:=new``
and ``/clock`` (rosgraph_msgs/Clock) carrying the bag time, so nodes started with
``use_sim_time:=true`` see the recording's clock. The recorded CDR bytes are published as they
are (``Publisher.publish`` accepts serialised bytes), so headers and stamps are exactly the
recorded ones; the message class is still resolved from the type name for the type support.

The bag is a rosbag2 folder or a bare ``.mcap`` / ``.db3`` file. Topics whose message type is
not installed here are skipped with one warning that names them, and the rest plays (as
``ros2 bag play`` does); naming such a topic in ``--topics`` is an error.

QoS: by default the offer recorded in the bag (reliability, durability, history and depth) when
all recorded offers of a topic agree, as ``ros2 bag play`` does; sensor data (best effort) when
they disagree (with a warning) or the bag has none. ``--qos sensor`` or ``--qos reliable`` set
one profile for every topic. ``/tf_static`` is always re-offered reliable + transient-local with
a depth of its message count, so a TF listener that starts later still gets every static
transform (what tf2's static broadcaster offers).

Fast DDS: unless the user chose the middleware's settings (a profile variable, a
DEFAULT_FASTRTPS_PROFILES.xml in the working directory, another RMW: ``fastdds.user_settings``,
the tracker's own rule), replay's own participant uses the shipped
``config/fastdds_large_frames.xml``: with the default 512 KiB shared-memory segment the writer
reuses it before a reader in another process has taken a raw frame, and most frames are lost.
Before it exits, ``replay`` waits up to ACK_TIMEOUT_S for reliable subscribers to acknowledge
the last messages.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import importlib
import os
from pathlib import Path
import sys
import threading
import time
from typing import Callable, Iterator, Mapping, Optional, Sequence

from mmdff_ros.params import config_path
from mmdff_ros.ros import fastdds
from mmdff_ros.ros.topics import CLOCK_TOPIC, COLOR_TOPIC, TF_STATIC
import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSProfile, \
    ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosbags.interfaces import QosDurability, QosHistory, QosReliability
from rosbags.rosbag2 import Reader
from rosgraph_msgs.msg import Clock

QOS_CHOICES = ('recorded', 'sensor', 'reliable')
BAG_FILES = ('.mcap', '.db3')
LARGE_FRAMES_PROFILE = 'fastdds_large_frames.xml'
ACK_TIMEOUT_S = 2.0  # at the end, for reliable subscribers to take the last messages


class ReplayError(ValueError):
    """A bag, topic or option replay cannot use; the text says why."""


def message_class(msgtype: str) -> type:
    """Return the rclpy class of a rosbag2 type name such as ``sensor_msgs/msg/Image``."""
    parts = msgtype.split('/')
    if len(parts) != 3 or parts[1] != 'msg':
        raise ReplayError(f'cannot resolve message type {msgtype!r} (expected pkg/msg/Name)')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2])
    except (ImportError, AttributeError):
        raise ReplayError(f'message type {msgtype!r} is not installed in this Python '
                          'environment') from None


def parse_remaps(items: Sequence[str]) -> dict[str, str]:
    """``['old:=new', ...]`` -> {old: new}; both names absolute (a leading '/' is added)."""
    remaps = {}
    for item in items:
        old, sep, new = item.partition(':=')
        if not sep or not old.strip('/') or not new.strip('/'):
            raise ReplayError(f'remap {item!r} is not of the form old_topic:=new_topic')
        remaps['/' + old.lstrip('/')] = '/' + new.lstrip('/')
    return remaps


def recorded_qos(connection, warn: Optional[Callable[[str], None]] = None) -> QoSProfile:
    """
    Return the recorded offer of ``connection``: reliability, durability, history and depth.

    Several offers that disagree (publishers with different QoS), or none, give sensor data;
    ``warn`` is told about the disagreement.
    """
    offers = getattr(connection.ext, 'offered_qos_profiles', None) or []
    if not offers:
        return qos_profile_sensor_data
    kinds = {(o.reliability, o.durability, o.history) for o in offers}
    if len(kinds) > 1:
        if warn is not None:
            warn(f'{connection.topic}: the recorded publishers offered different QoS; '
                 'replaying it with the sensor-data profile')
        return qos_profile_sensor_data
    offer = offers[0]
    keep_all = offer.history == QosHistory.KEEP_ALL
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
        depth=max(1, max(int(o.depth) for o in offers) or 10),
        reliability=(ReliabilityPolicy.RELIABLE if offer.reliability == QosReliability.RELIABLE
                     else ReliabilityPolicy.BEST_EFFORT),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL
                    if offer.durability == QosDurability.TRANSIENT_LOCAL
                    else DurabilityPolicy.VOLATILE))


def tf_static_qos(count: int) -> QoSProfile:
    """/tf_static: reliable + transient-local, keeping all ``count`` recorded messages."""
    return QoSProfile(depth=max(1, count), reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def publisher_qos(mode: str, connection, warn: Optional[Callable[[str], None]] = None
                  ) -> QoSProfile:
    """Give the QoS to re-offer a topic with under ``--qos mode`` (/tf_static: always latched)."""
    if connection.topic == TF_STATIC:
        return tf_static_qos(connection.msgcount)
    if mode == 'sensor':
        return qos_profile_sensor_data
    if mode == 'reliable':
        return QoSProfile(depth=10)
    if mode == 'recorded':
        return recorded_qos(connection, warn)
    raise ReplayError(f'--qos must be one of {", ".join(QOS_CHOICES)}, got {mode!r}')


def bag_path(bag: str | Path) -> Path:
    """
    Resolve what to open: a rosbag2 folder, or a bare .mcap / .db3 file.

    A file inside a folder with metadata.yaml means that folder, as for ``ros2 bag play``.
    """
    bag = Path(bag)
    if bag.is_file() and bag.suffix in BAG_FILES:
        return bag.parent if (bag.parent / 'metadata.yaml').is_file() else bag
    if (bag / 'metadata.yaml').is_file():
        return bag
    raise ReplayError(f'{bag} is not a rosbag2 recording (a folder with metadata.yaml, or a '
                      '.mcap / .db3 file)')


def use_large_frames_profile(environ=os.environ) -> str:
    """
    Give this process's Fast DDS participant the shipped large-frames profile (before rclpy.init).

    The user's settings are kept (:func:`fastdds.user_settings`). Returns what to log.
    """
    theirs = fastdds.user_settings(environ, Path.cwd())
    if theirs is not None:
        return f'{theirs} (kept)'
    try:
        profile = config_path(LARGE_FRAMES_PROFILE)
    except FileNotFoundError as exc:
        return f'Fast DDS default profile: raw frames may be lost ({exc})'
    environ[fastdds.PROFILE_ENV] = str(profile)
    return (f'Fast DDS profile {profile} (set {fastdds.PROFILE_ENV} to choose another): '
            'raw frames fit its shared-memory segment')


@dataclass
class ReplayStats:
    """What a `BagPlayer.play` call did: messages per output topic, loops, worst lateness (s)."""

    published: dict[str, int] = field(default_factory=dict)
    loops: int = 0
    max_late_s: float = 0.0

    @property
    def total(self) -> int:
        return sum(self.published.values())


class BagPlayer:
    """
    Publishes a bag's messages from ``node`` on the recorded schedule (see module docstring).

    ``play()`` blocks until the bag ends (or, with ``loop``, until ``stop`` is set); it needs no
    executor, so it can run in a thread beside nodes being spun (the integration tests do).
    """

    def __init__(self, node: Node, bag: str | Path, *, rate: float = 1.0, loop: bool = False,
                 start_offset: float = 0.0, remap: Optional[Mapping[str, str]] = None,
                 topics: Optional[Sequence[str]] = None, qos: str = 'recorded',
                 clock: bool = True, clock_rate: float = 100.0):
        if not rate > 0:
            raise ReplayError(f'--rate must be > 0, got {rate}')
        if start_offset < 0:
            raise ReplayError(f'--start-offset must be >= 0 s, got {start_offset}')
        if clock and not clock_rate > 0:
            raise ReplayError(f'--clock-rate must be > 0 Hz, got {clock_rate}')
        self.bag = bag_path(bag)
        self.node = node
        self.rate, self.loop, self.start_offset = rate, loop, start_offset
        self.clock_period = 1.0 / clock_rate if clock else None
        remap = dict(remap or {})
        self.skipped: dict[str, str] = {}  # topic -> message type not installed here
        with Reader(self.bag) as reader:
            conns = list(reader.connections)
            self.start_ns, self.end_ns = reader.start_time, reader.end_time
        wanted = {'/' + t.lstrip('/') for t in topics} if topics else None
        if wanted is not None:
            missing = wanted - {c.topic for c in conns}
            if missing:
                raise ReplayError(f'topics not in the bag: {", ".join(sorted(missing))}')
            conns = [c for c in conns if c.topic in wanted]
        unknown = set(remap) - {c.topic for c in conns}
        if unknown:
            raise ReplayError(f'remapped topics not in the bag: {", ".join(sorted(unknown))}')
        classes, missing = {}, {}
        for conn in conns:
            try:
                classes[conn.id] = message_class(conn.msgtype)
            except ReplayError:
                missing[conn.topic] = conn.msgtype
        if missing and wanted is not None:
            raise ReplayError('message types of the requested topics are not installed in this '
                              'Python environment: ' + _listing(missing))
        if missing:
            self.skipped = missing
            node.get_logger().warn('skipping topics whose message type is not installed: '
                                   + _listing(missing))
        conns = [c for c in conns if c.id in classes]
        if not conns:
            raise ReplayError(f'{self.bag}: no topic of an installed message type to play')
        warn = node.get_logger().warn
        self._publishers = {}  # connection id -> (output topic, publisher)
        for conn in conns:
            out = remap.get(conn.topic, conn.topic)
            pub = node.create_publisher(classes[conn.id], out, publisher_qos(qos, conn, warn))
            self._publishers[conn.id] = (out, pub)
        self._conns = conns
        self._clock_pub = node.create_publisher(Clock, CLOCK_TOPIC, QoSProfile(depth=1)) \
            if clock else None
        self._last_clock_ns = None

    @property
    def publishers(self) -> dict[str, object]:
        """{output topic: rclpy Publisher}, /clock included when published."""
        pubs = dict(self._publishers.values())
        if self._clock_pub is not None:
            pubs[CLOCK_TOPIC] = self._clock_pub
        return pubs

    def wait_for_subscribers(self, timeout: float, topics: Optional[Sequence[str]] = None,
                             spin: Optional[Callable[[], None]] = None) -> bool:
        """
        Wait until each of ``topics`` (default: the bag's output topics) has a subscriber.

        ``topics`` may include /clock. ``spin`` is called while waiting (e.g. an executor's
        spin_once when the subscribers live in this process).
        """
        pubs = self.publishers
        names = list(topics) if topics else [out for out, _ in self._publishers.values()]
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if all(pubs[t].get_subscription_count() > 0 for t in names):
                return True
            spin() if spin else time.sleep(0.02)
        return False

    def wait_for_acknowledgements(self, timeout: float) -> list[str]:
        """
        Wait up to ``timeout`` s until reliable subscribers have acknowledged every message.

        Returns the output topics still unacknowledged. A process that exits right after its
        last publish would take the messages still in flight with it.
        """
        deadline = time.monotonic() + timeout
        pending = []
        for out, pub in self._publishers.values():
            left = max(0.0, deadline - time.monotonic())
            if not pub.wait_for_all_acked(Duration(seconds=left)):
                pending.append(out)
        return pending

    def _publish_clock(self, t_ns: int) -> None:
        if self._clock_pub is not None and t_ns != self._last_clock_ns:
            self._last_clock_ns = t_ns
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = divmod(int(t_ns), 10**9)
            self._clock_pub.publish(msg)

    def _messages(self) -> Iterator[tuple[int, int, bytes]]:
        start = self.start_ns + int(round(self.start_offset * 1e9))
        with Reader(self.bag) as reader:
            for conn, t_ns, raw in reader.messages(connections=self._conns, start=start):
                yield conn.id, t_ns, bytes(raw)

    def play(self, stop: Optional[threading.Event] = None) -> ReplayStats:
        """Publish the bag (once, or until ``stop`` with ``loop``) and return what was sent."""
        stop = stop or threading.Event()
        stats = ReplayStats({out: 0 for out, _ in self._publishers.values()})
        while not stop.is_set():
            first_ns = None
            wall0 = time.monotonic()
            for conn_id, t_ns, raw in self._messages():
                if first_ns is None:
                    first_ns = t_ns
                due = wall0 + (t_ns - first_ns) * 1e-9 / self.rate
                if not self._sleep_until(due, first_ns, wall0, stop):
                    return stats
                stats.max_late_s = max(stats.max_late_s, time.monotonic() - due)
                self._publish_clock(t_ns)  # the clock reaches each stamp before its message
                out, pub = self._publishers[conn_id]
                pub.publish(raw)
                stats.published[out] += 1
            if first_ns is None:
                raise ReplayError(f'{self.bag}: no messages after the start offset '
                                  f'{self.start_offset} s')
            stats.loops += 1
            if not self.loop:
                break
        return stats

    def _sleep_until(self, due: float, first_ns: int, wall0: float,
                     stop: threading.Event) -> bool:
        """Sleep until ``due`` (monotonic s), ticking /clock; False when ``stop`` was set."""
        while True:
            now = time.monotonic()
            if now >= due:
                return not stop.is_set()
            step = due - now
            if self.clock_period is not None:
                step = min(step, self.clock_period)
            if stop.wait(step):
                return False
            if self.clock_period is not None and time.monotonic() < due:
                elapsed = (time.monotonic() - wall0) * self.rate
                self._publish_clock(first_ns + int(elapsed * 1e9))


def _listing(topics: Mapping[str, str]) -> str:
    return ', '.join(f'{topic} ({msgtype})' for topic, msgtype in sorted(topics.items()))


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """
    (own arguments, ``--ros-args ...``).

    Ours may contain ``old:=new``, which rcl would take for a (deprecated) remap rule of the node
    itself, so only the ROS part goes to rclpy.
    """
    argv = list(argv)
    k = argv.index('--ros-args') if '--ros-args' in argv else len(argv)
    return argv[:k], argv[k:]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='replay', description=__doc__.split('\n\n')[0],
        epilog='Example: replay seq_bag --rate 0.5 '
               f'--remap /camera/{COLOR_TOPIC}:=/{COLOR_TOPIC}')
    p.add_argument('bag', help='rosbag2 folder (MCAP or sqlite3), or a bare .mcap / .db3 file')
    p.add_argument('--rate', type=float, default=1.0, help='playback speed factor (default 1)')
    p.add_argument('--loop', action='store_true', help='play again from the start until Ctrl-C')
    p.add_argument('--start-offset', type=float, default=0.0, metavar='S',
                   help='skip the first S seconds of the bag')
    p.add_argument('--remap', action='append', default=[], metavar='OLD:=NEW',
                   help='publish topic OLD as NEW (repeatable)')
    p.add_argument('--topics', nargs='+', metavar='TOPIC', help='play only these topics')
    p.add_argument('--qos', choices=QOS_CHOICES, default='recorded',
                   help="publisher QoS: the bag's recorded offer (reliability, durability, "
                        'depth; default, as ros2 bag play), sensor data (best effort) or '
                        'reliable; /tf_static is always reliable + transient-local')
    p.add_argument('--no-clock', action='store_true', help='do not publish /clock')
    p.add_argument('--clock-rate', type=float, default=100.0, metavar='HZ',
                   help='/clock ticks between messages (default 100 Hz)')
    p.add_argument('--wait-subscribers', type=float, default=0.0, metavar='S',
                   help='first wait up to S seconds for a subscriber on every topic')
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    own, ros = split_ros_args(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(own)
    # Without rclpy's SIGINT handler Ctrl-C raises KeyboardInterrupt here (a clean stop)
    # instead of invalidating the context under a publish.
    profile = use_large_frames_profile()
    rclpy.init(args=['replay'] + ros, signal_handler_options=SignalHandlerOptions.NO)
    node = Node('replay')
    node.get_logger().info(profile)
    try:
        player = BagPlayer(node, args.bag, rate=args.rate, loop=args.loop,
                           start_offset=args.start_offset, remap=parse_remaps(args.remap),
                           topics=args.topics, qos=args.qos, clock=not args.no_clock,
                           clock_rate=args.clock_rate)
        if args.wait_subscribers > 0 and not player.wait_for_subscribers(args.wait_subscribers):
            node.get_logger().warn('not every topic has a subscriber yet; playing anyway')
        stats = player.play()
        pending = player.wait_for_acknowledgements(ACK_TIMEOUT_S)
        if pending:
            node.get_logger().warn(f'not acknowledged within {ACK_TIMEOUT_S:g} s by every '
                                   f'subscriber: the last messages of {", ".join(pending)}')
        node.get_logger().info(f'published {stats.total} messages in {stats.loops} pass(es): '
                               + ', '.join(f'{t} {n}' for t, n in stats.published.items()))
    except ReplayError as exc:
        print(f'replay: error: {exc}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
