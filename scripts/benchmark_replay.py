#!/usr/bin/env python3
# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
benchmark_replay: how much of a recording the project's own player gets into the tracker.

Three processes, as a user replays a bag: the tracker (``python -m mmdff_ros.ros.node``,
``use_sim_time``, the initial box of the first frame), ``replay`` of a raw RealSense-style bag
(``seq2bag`` of a generated sequence under ``/camera/camera``, unless ``--bag`` names one with a
``<bag>.box`` beside it) and this listener, which counts the distinct colour stamps answered on
``~/status`` and reads the node's drop and loss counters from /diagnostics. The environment is
used as it is: with no Fast DDS profile set, the tracker and the player choose their own.

  scripts/benchmark_replay.py [--frames 98] [--rate 1] [--qos recorded] [--bag DIR]
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time
from typing import Optional, Sequence

COLOR = '/camera/camera/color/image_raw'
REMAPS = ('-r', f'color/image_raw:={COLOR}',
          '-r', 'depth/image_raw:=/camera/camera/depth/image_raw',
          '-r', 'color/camera_info:=/camera/camera/color/camera_info')


def make_bag(path: Path, attribute: str, frames: int, seed: int) -> None:
    """Write a generated sequence as a raw bag at ``path`` and its first box beside it."""
    from mmdff_ros.eval.generator import generate_sequence
    from mmdff_ros.ros.seq2bag import write_bag
    seq = generate_sequence(attribute, n_frames=frames, seed=seed, size=(640, 480))
    write_bag(seq.frames, path, namespace='/camera/camera', stamps='synthetic')
    Path(f'{path}.box').write_text(json.dumps([float(v) for v in seq.boxes[0]]))


def colour_stamps(bag: Path) -> list[int]:
    """Return the header stamps (ns) of the bag's colour images, in the order recorded."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic == COLOR]
        stamps = []
        for conn, _, raw in reader.messages(connections=conns):
            s = store.deserialize_cdr(raw, conn.msgtype).header.stamp
            stamps.append(s.sec * 10**9 + s.nanosec)
    return stamps


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog='benchmark_replay', description=__doc__.split('\n\n')[0])
    ap.add_argument('--bag', type=Path, help='raw bag to replay (default: a generated one)')
    ap.add_argument('--attribute', default='camera_motion')
    ap.add_argument('--frames', type=int, default=98)
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--rate', type=float, default=1.0, help='replay speed factor')
    ap.add_argument('--qos', default='recorded', choices=('recorded', 'sensor', 'reliable'))
    ap.add_argument('--drain', type=float, default=5.0,
                    help='s to wait for the last results after the player ends')
    args = ap.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix='benchmark_replay_'))
    bag = args.bag or work / 'bag'
    if args.bag is None:
        make_bag(bag, args.attribute, args.frames, args.seed)
    box = [int(round(v)) for v in json.loads(Path(f'{bag}.box').read_text())]
    sent = colour_stamps(bag)

    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile
    rclpy.init()
    node = rclpy.create_node('benchmark_replay_listener')
    answered: set[int] = set()
    counters: dict[str, str] = {}
    node.create_subscription(
        DiagnosticArray, '/tracker/status',
        lambda m: answered.add(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec),
        QoSProfile(depth=200))

    def diagnostics(msg):
        for status in msg.status:
            counters.update({kv.key: kv.value for kv in status.values
                             if 'drop' in kv.key or 'lost' in kv.key})
    node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics, QoSProfile(depth=50))
    log = open(work / 'tracker.log', 'w')
    tracker = subprocess.Popen(
        [sys.executable, '-m', 'mmdff_ros.ros.node', '--ros-args', '-p',
         f'initial_bbox:={box}', '-p', 'use_sim_time:=true', *REMAPS],
        stdout=log, stderr=subprocess.STDOUT)
    try:
        load = os.getloadavg()[0]
        play = subprocess.Popen(
            [sys.executable, '-m', 'mmdff_ros.ros.replay', str(bag), '--rate', str(args.rate),
             '--qos', args.qos, '--wait-subscribers', '120'],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        while play.poll() is None:
            rclpy.spin_once(node, timeout_sec=0.05)
        end = time.monotonic() + args.drain
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        tracker.send_signal(2)
        tracker.wait(30)
        log.close()
    got = answered & set(sent)
    print(f'benchmark_replay: {len(got)} of {len(sent)} frames answered '
          f'({100 * len(got) / len(sent):.1f} %) at {args.rate}x, --qos {args.qos}, '
          f'load {load:.2f}; node counters {counters}; player: '
          f'{play.stdout.read().strip().splitlines()[-1:]}; tracker log {work / "tracker.log"}')
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
