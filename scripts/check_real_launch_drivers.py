#!/usr/bin/env python3
# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Stand-in camera drivers for scripts/check_real_launch.sh, and the listener that counts results.

``check_real_launch_drivers.py PREFIX`` writes an ament prefix with realsense2_camera,
openni2_camera and astra_camera packages holding the real drivers' launch file names
(launch/camera_tracker.launch.py's CAMERAS). Each declares the arguments camera_tracker gives it,
logs their values, and plays PREFIX/bag (a seq2bag recording written here) on that driver's
topic names with ``replay``. PREFIX/box is the first frame's ground-truth box.
``--listen FILE`` counts ~/status messages of /tracker until none came for a while and writes
``<messages> <of them in state tracking>`` to FILE.
"""
import argparse
import ast
import json
from pathlib import Path
import sys
import time

ROOT = Path(__file__).resolve().parents[1]
FRAMES = 90
IDLE_S = 8.0      # no new result for this long: the bag is over
START_S = 300.0   # model loading and discovery on a loaded machine
# the bag's topics (seq2bag, no namespace) -> tracker.launch.py's topic arguments
BAG_TOPICS = {'/color/image_raw': 'color_topic', '/depth/image_raw': 'depth_topic',
              '/color/camera_info': 'camera_info_topic'}


def cameras() -> dict:
    """CAMERAS of launch/camera_tracker.launch.py, read without importing launch."""
    tree = ast.parse((ROOT / 'launch' / 'camera_tracker.launch.py').read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and [t.id for t in node.targets] == ['CAMERAS']:
            return ast.literal_eval(node.value)
    raise SystemExit('no CAMERAS in launch/camera_tracker.launch.py')


def _play_command(prefix: Path, topics: dict) -> list[str]:
    cmd = [sys.executable, '-m', 'mmdff_ros.ros.replay', str(prefix / 'bag'), '--no-clock',
           '--wait-subscribers', '300']
    for bag_topic, argument in BAG_TOPICS.items():
        cmd += ['--remap', f'{bag_topic}:={topics["camera"]}/{topics[argument]}']
    return cmd


def _python_launch(package: str, arguments: list[str], play: list[str]) -> str:
    return f"""from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, LogInfo
from launch.substitutions import LaunchConfiguration


def generate_launch_description():
    names = {arguments!r}
    given = [part for name in names for part in (' ' + name + '=', LaunchConfiguration(name))]
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value='unset') for name in names]
        + [LogInfo(msg=['stand-in {package}: arguments'] + given),
           ExecuteProcess(cmd={play!r}, output='screen')])
"""


def _xml_launch(package: str, arguments: list[str], play: list[str]) -> str:
    declared = ''.join(f'<arg name="{name}" default="unset"/>' for name in arguments)
    given = ''.join(f' {name}=$(var {name})' for name in arguments)
    return (f'<launch>{declared}<log message="stand-in {package}: arguments{given}"/>'
            f'<executable cmd="{" ".join(play)}" output="screen"/></launch>\n')


def write_drivers(prefix: Path) -> None:
    """Write the bag, the first box and the stand-in driver packages under ``prefix``."""
    from mmdff_ros.eval.generator import generate_sequence
    from mmdff_ros.ros.seq2bag import write_bag
    seq = generate_sequence('translation', n_frames=FRAMES, size=(640, 480))
    write_bag(seq.frames, prefix / 'bag', stamps='synthetic')
    (prefix / 'box').write_text(json.dumps([int(round(v)) for v in seq.boxes[0]]))
    index = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
    index.mkdir(parents=True)
    for camera in cameras().values():
        package, name = camera['package'], camera['launch']
        (index / package).touch()
        launch = prefix / 'share' / package / 'launch'
        launch.mkdir(parents=True)
        play = _play_command(prefix, camera['topics'])
        write = _xml_launch if name.endswith('.xml') else _python_launch
        (launch / name).write_text(write(package, list(camera['arguments']), play))


def listen(out: Path) -> None:
    """Count /tracker/status messages until the stream is over (see the module docstring)."""
    from diagnostic_msgs.msg import DiagnosticArray
    import rclpy
    from rclpy.qos import QoSProfile
    rclpy.init()
    node = rclpy.create_node('check_listener')
    states = []
    node.create_subscription(DiagnosticArray, '/tracker/status', lambda msg: states.append(
        {kv.key: kv.value for kv in msg.status[0].values}.get('state')), QoSProfile(depth=100))
    last = time.monotonic()
    while time.monotonic() - last < (IDLE_S if states else START_S):
        count = len(states)
        rclpy.spin_once(node, timeout_sec=0.1)
        if len(states) > count:
            last = time.monotonic()
    out.write_text(f'{len(states)} {states.count("tracking")}\n')
    node.destroy_node()
    rclpy.try_shutdown()


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('prefix', nargs='?', help='ament prefix to create')
    p.add_argument('--listen', metavar='FILE', help='count /tracker/status into FILE instead')
    args = p.parse_args()
    if args.listen:
        listen(Path(args.listen))
    elif args.prefix:
        write_drivers(Path(args.prefix))
    else:
        p.error('give PREFIX or --listen FILE')
    return 0


if __name__ == '__main__':
    sys.exit(main())
