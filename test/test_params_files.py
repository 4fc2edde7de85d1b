# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Parameters files through rcl's own YAML parser, as ``--params-file`` and ``ros2 launch`` give them.

rcl types values by itself: an empty list ``[]`` gets no type, ``35`` is an integer, ``1e-7`` a
double. The shipped files must load into the node exactly as the library reads them, and a real
node started with each of them must subscribe and track.
"""
import os
from pathlib import Path
import random
import subprocess
import sys
import threading
import time

from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.eval.metrics import iou
from mmdff_ros.frame import TRACKING
from mmdff_ros.params import load_params, ParamError, read_params_file
from mmdff_ros.ros.demo_camera import DemoCamera
from mmdff_ros.ros.node import TrackerNode
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = [ROOT / 'config' / 'tracker.yaml', ROOT / 'config' / 'ccot_paper.yaml']
# What a user's file may hold that rcl types differently from PyYAML or from the defaults.
USER_FILE = """\
/**:
  ros__parameters:
    slop: 1                        # an int for a float
    features:
      modalities: [rgb]
      weights_path: ''
    detector:
      near: []                     # rcl: no type
      stamp_tolerance: 1e-3        # PyYAML 1.1 alone would read a string
    people:
      height: [1, 2]               # ints for a list of floats
    occlusion:
      enabled: false
"""


class _NoTracker:

    def __init__(self, params):
        self.params = params


def _node_params(context, path):
    import rclpy
    rclpy.init(args=['tracker', '--ros-args', '--params-file', str(path)], context=context)
    node = TrackerNode(tracker_factory=_NoTracker, context=context)
    try:
        return node.params.flat()
    finally:
        node.destroy_node()


@pytest.mark.parametrize('path', SHIPPED, ids=lambda p: p.name)
def test_shipped_files_load_through_rcl_as_the_library_reads_them(path, tmp_path):
    """
    Check each shipped file through rcl (tracker.yaml with one value moved off the default).

    tracker.yaml is the defaults: a node that ignored --params-file would pass on it alone, so
    its copy moves ``slop``; every file checked must differ from the defaults somewhere.
    """
    import rclpy
    if path.name == 'tracker.yaml':
        text = path.read_text()
        assert '    slop: 0.02 ' in text
        path = tmp_path / 'tracker.yaml'
        path.write_text(text.replace('    slop: 0.02 ', '    slop: 0.035 ', 1))
    expected = load_params(read_params_file(path)).flat()
    assert expected != load_params().flat()   # else the check below cannot fail
    context = rclpy.Context()
    try:
        got = _node_params(context, path)
    finally:
        rclpy.try_shutdown(context=context)
    assert got == expected
    assert all(type(v) is type(d) for v, d in zip(got.values(), load_params().flat().values()))


def test_a_user_file_rcl_types_loosely_loads_with_the_defaults_types(tmp_path):
    import rclpy
    path = tmp_path / 'user.yaml'
    path.write_text(USER_FILE)
    context = rclpy.Context()
    try:
        got = _node_params(context, path)
    finally:
        rclpy.try_shutdown(context=context)
    want = load_params(read_params_file(path)).flat()
    assert got == want
    assert got['slop'] == 1.0 and isinstance(got['slop'], float)
    assert got['detector.stamp_tolerance'] == 1e-3 and got['detector.near'] == []
    assert got['people.height'] == [1.0, 2.0]
    assert all(isinstance(v, float) for v in got['people.height'])


@pytest.mark.parametrize('path', SHIPPED, ids=lambda p: p.name)
def test_the_node_started_with_a_shipped_file_subscribes_and_tracks(path, monkeypatch):
    """The real node (a subprocess, the console entry point's module) fed by this process."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    seq = generate_sequence('translation', n_frames=24, size=(160, 120))
    frames, truth = seq.frames[::4], seq.boxes[::4]
    box = [int(round(v)) for v in truth[0]]
    # this test's own ROS graph on the machine: localhost discovery, a random domain
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    monkeypatch.setenv('ROS_DOMAIN_ID', str(random.SystemRandom().randint(101, 200)))
    ns = f'/params_{os.getpid()}'
    env = dict(os.environ, PYTHONUNBUFFERED='1', RCUTILS_LOGGING_BUFFERED_STREAM='0')
    tracker = subprocess.Popen(
        [sys.executable, '-m', 'mmdff_ros.ros.node', '--ros-args', '--params-file', str(path),
         '-p', f'initial_bbox:={box}', '-r', f'__ns:={ns}'],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    context = rclpy.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    camera = DemoCamera(f'{ns}/tracker/bbox', f'{ns}/tracker/status', namespace=ns,
                        context=context)
    executor.add_node(camera)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin)
    spinner.start()
    try:
        deadline = time.monotonic() + 90
        while not camera.ready() and tracker.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        assert camera.ready(), f'the node did not subscribe: {tracker.poll()=}'
        for index, frame in enumerate(frames):
            camera.publish_frame(index, camera.prepare(frame))
            assert camera.wait_for(index, 60, stop), f'no result for frame {index}'
    finally:
        stop.set()
        spinner.join()
        tracker.terminate()
        out, _ = tracker.communicate(timeout=30)
        executor.shutdown(timeout_sec=1.0)
        camera.destroy_node()
        rclpy.try_shutdown(context=context)
    assert 'cannot start' not in out and 'Traceback' not in out, out
    results = [camera.results[i] for i in range(len(frames))]
    assert all(r.status['state'] == TRACKING for r in results), out
    ious = [iou(r.box, gt) if r.box else 0.0 for r, gt in zip(results, truth)]
    assert sum(i > 0.5 for i in ious) >= 0.8 * len(frames), ious
    assert tracker.returncode == 0, out


def test_a_file_rcl_cannot_parse_is_refused_with_rcls_reason(tmp_path):
    """A list of mixed types, which rcl refuses (the library would take it): no traceback."""
    path = tmp_path / 'mixed.yaml'
    path.write_text('/**:\n  ros__parameters:\n    occlusion:\n      noise_model: [2, 0.5]\n')
    for given, why in ((path, 'Sequence should be of same type'),
                       (tmp_path / 'none.yaml', 'Error opening YAML file')):
        proc = subprocess.run([sys.executable, '-m', 'mmdff_ros.ros.node', '--ros-args',
                               '--params-file', str(given)],
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode == 1 and 'Traceback' not in proc.stderr, proc.stderr
        assert 'tracker: cannot start: ' in proc.stderr and str(given) in proc.stderr
        assert why in proc.stderr


# ------------------------------------------------------------ tuning constants (issue 32)

TUNING = ROOT / 'config' / 'tuning.yaml'


def _changed(value):
    """Return a value of ``value``'s type that differs from it (as a user's file would set)."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, (int, float)):
        return value + 1 if isinstance(value, int) else value + 0.125
    if isinstance(value, list):
        return [_changed(v) for v in value] if value else ['depth']
    return value + '_other'


def _nested(flat):
    tree = {}
    for name, value in flat.items():
        *sections, key = name.split('.')
        node = tree
        for section in sections:
            node = node.setdefault(section, {})
        node[key] = value
    return tree


def _params_file(tmp_path, flat):
    path = tmp_path / 'user.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': _nested(flat)}}))
    return path


def _start(path):
    """Start a TrackerNode with --params-file ``path`` through rcl; its Params, or the error."""
    import rclpy
    context = rclpy.Context()
    try:
        return _node_params(context, path)
    except ParamError as exc:
        return exc
    finally:
        rclpy.try_shutdown(context=context)


MOVED = read_params_file(TUNING)


@pytest.mark.parametrize('name', sorted(MOVED))
def test_a_moved_key_in_a_users_params_file_is_refused_naming_the_tuning_file(name, tmp_path):
    got = _start(_params_file(tmp_path, {name: _changed(MOVED[name]), 'slop': 0.03}))
    assert isinstance(got, ParamError), f'{name} was accepted: {got.get(name)!r}'
    assert str(got) == (
        f'{name} is no longer a ROS parameter: it moved to the tuning file (config/tuning.yaml); '
        'set it there (a copy of that file, or a file of just the entries you change) and pass '
        'tuning_file:=/path/to/your/tuning.yaml')


def test_moved_keys_at_their_values_start_the_node_with_a_warning(tmp_path):
    """A copy of the old tracker.yaml (every key at its default) changes nothing: it starts."""
    got = _start(_params_file(tmp_path, {**MOVED, 'slop': 0.03}))
    assert got == {**load_params().flat(), 'slop': 0.03}


def test_a_moved_key_through_the_command_line_says_where_it_went():
    proc = subprocess.run([sys.executable, '-m', 'mmdff_ros.ros.node', '--ros-args',
                           '-p', 'ccot.learning_rate:=0.02'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and 'Traceback' not in proc.stderr, proc.stderr
    assert ('tracker: cannot start: ccot.learning_rate is no longer a ROS parameter: it moved to '
            'the tuning file (config/tuning.yaml)') in proc.stderr


def test_tuning_file_replaces_the_tuning_constants_it_holds(tmp_path):
    tuning = tmp_path / 'my_tuning.yaml'
    tuning.write_text('ccot:\n  learning_rate: 0.02\nocclusion:\n  noise_model: [2, 0, 0]\n')
    got = _start(_params_file(tmp_path, {'tuning_file': str(tuning)}))
    want = {**load_params().flat(), 'tuning_file': str(tuning), 'ccot.learning_rate': 0.02,
            'occlusion.noise_model': [2.0, 0.0, 0.0]}
    assert got == want
    assert got == load_params({'tuning_file': str(tuning)}).flat()  # as evaluate --config reads
    for text, why in (('slop: 0.1\n', 'slop is a ROS parameter'),
                      ('ccot:\n  no_such: 1\n', "unknown parameter 'ccot.no_such'")):
        tuning.write_text(text)
        got = _start(_params_file(tmp_path, {'tuning_file': str(tuning)}))
        assert isinstance(got, ParamError) and why in str(got) and str(tuning) in str(got), got
    got = _start(_params_file(tmp_path, {'tuning_file': str(tmp_path / 'none.yaml')}))
    assert isinstance(got, ParamError) and 'none.yaml' in str(got), got


def test_ros2_param_list_shows_exactly_tracker_yaml(tmp_path):
    """The list_parameters service (ros2 param list) of a running node against the yaml."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter_client import AsyncParameterClient
    entries = read_params_file(ROOT / 'config' / 'tracker.yaml')
    context = rclpy.Context()
    rclpy.init(context=context)
    node = TrackerNode(tracker_factory=_NoTracker, context=context)
    client_node = rclpy.create_node('param_lister', context=context)
    executor = SingleThreadedExecutor(context=context)
    try:
        executor.add_node(node)
        executor.add_node(client_node)
        client = AsyncParameterClient(client_node, node.get_fully_qualified_name())
        assert client.wait_for_services(timeout_sec=10.0)
        future = client.list_parameters()
        executor.spin_until_future_complete(future, timeout_sec=10.0)
        names = set(future.result().result.names)
    finally:
        executor.shutdown(timeout_sec=1.0)
        client_node.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    ros_own = {'use_sim_time', 'start_type_description_service'}
    assert names - ros_own == set(entries)
    assert len(entries) <= 60 and not set(entries) & set(MOVED)
