# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
launch/tracker.launch.py and camera_tracker.launch.py, checked without `launch` (not a wheel).

They compile, declare the documented arguments, and, run against stand-ins of the launch API,
start the installed `tracker` with the README's remaps, camera_tracker after the driver's own
launch file. scripts/check_real_launch.sh runs them with the real launch packages.
"""
import ast
from pathlib import Path
import re
import sys
import types

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = ROOT / 'launch' / 'tracker.launch.py'
DOCUMENTED = {'camera', 'color_topic', 'depth_topic', 'camera_info_topic', 'image_transport',
              'depth_image_transport', 'initial_bbox', 'use_sim_time', 'namespace', 'node_name',
              'params_file'}


def _tree():
    return ast.parse(LAUNCH.read_text(), filename=str(LAUNCH))


def _literal_arguments():
    for node in _tree().body:
        if isinstance(node, ast.Assign) and [t.id for t in node.targets] == ['ARGUMENTS']:
            return ast.literal_eval(node.value)
    raise AssertionError('no ARGUMENTS list')


def test_compiles_and_declares_the_documented_arguments():
    compile(LAUNCH.read_text(), str(LAUNCH), 'exec')
    tree = _tree()
    declared = {name for name, _, _ in _literal_arguments()}
    declared |= {call.args[0].value for call in ast.walk(tree)
                 if isinstance(call, ast.Call) and getattr(call.func, 'id', '') ==
                 'DeclareLaunchArgument' and call.args and isinstance(call.args[0], ast.Constant)}
    assert declared == DOCUMENTED
    used = {call.args[0].value for call in ast.walk(tree) if isinstance(call, ast.Call)
            and call.args and isinstance(call.args[0], ast.Constant)
            and getattr(call.func, 'id', '') in ('config', 'LaunchConfiguration')}
    # under_camera(topic) passes the name through a parameter
    used |= {call.args[0].value for call in ast.walk(tree) if isinstance(call, ast.Call)
             and getattr(call.func, 'id', '') == 'under_camera'}
    assert used == DOCUMENTED  # every argument is used, nothing undeclared is read
    assert all(description for _, _, description in _literal_arguments())


class _Config:

    def __init__(self, name):
        self.name = name

    def perform(self, context):
        return context.launch_configurations[self.name]


class _Action:
    """Any launch action: keeps its arguments."""

    def __init__(self, *args, **kw):
        self.args, self.kw = args, kw


def _stub_modules():
    """Minimal stand-ins for the launch / launch_ros names the file imports."""
    def module(name, **attrs):
        mod = types.ModuleType(name)
        mod.__dict__.update(attrs)
        return mod

    class Declare:

        def __init__(self, name, default_value=None, description=None):
            self.name, self.default, self.description = name, default_value, description

    class Node:

        def __init__(self, **kw):
            self.kw = kw

    class PackageNotFoundError(KeyError):
        pass

    def share(package):
        if package not in SHARES:
            raise PackageNotFoundError(package)
        return SHARES[package]

    return {
        'launch': module('launch', LaunchDescription=lambda actions: list(actions)),
        'launch.actions': module('launch.actions', DeclareLaunchArgument=Declare,
                                 **{name: type(name, (_Action,), {}) for name in (
                                     'GroupAction', 'IncludeLaunchDescription', 'LogInfo',
                                     'OpaqueFunction', 'SetEnvironmentVariable')}),
        'launch.launch_description_sources': module(
            'launch.launch_description_sources', AnyLaunchDescriptionSource=lambda p: p),
        'ament_index_python': module('ament_index_python'),
        'ament_index_python.packages': module(
            'ament_index_python.packages', get_package_share_directory=share,
            PackageNotFoundError=PackageNotFoundError),
        'launch.substitutions': module('launch.substitutions', LaunchConfiguration=_Config,
                                       PathJoinSubstitution=lambda parts: ('join', parts)),
        'launch_ros': module('launch_ros'),
        'launch_ros.actions': module('launch_ros.actions', Node=Node),
        'launch_ros.substitutions': module('launch_ros.substitutions',
                                           FindPackageShare=lambda pkg: ('share', pkg)),
    }


def _resolve(value, values):
    if isinstance(value, _Config):
        return values[value.name]
    if isinstance(value, list):
        return ''.join(_resolve(v, values) for v in value)
    return value


SHARES = {}  # installed packages of the ament_index stand-in: name -> share folder


def _run_launch_file(monkeypatch, path):
    for name, mod in _stub_modules().items():
        monkeypatch.setitem(sys.modules, name, mod)
    namespace = {'__name__': path.stem.replace('.', '_'), '__file__': str(path)}
    exec(compile(path.read_text(), str(path), 'exec'), namespace)
    return namespace['generate_launch_description']()


@pytest.fixture
def description(monkeypatch):
    return _run_launch_file(monkeypatch, LAUNCH)


def test_defaults_give_the_readme_realsense_remaps(description):
    declares = [a for a in description if hasattr(a, 'default')]
    (node,) = [a for a in description if hasattr(a, 'kw')]
    defaults = {a.name: a.default for a in declares}
    assert node.kw['package'] == 'mmdff_ros' and node.kw['executable'] == 'tracker'
    assert "'tracker = mmdff_ros." in (ROOT / 'setup.py').read_text()
    assert defaults['params_file'] == ('join', [('share', 'mmdff_ros'), 'config',
                                                'tracker.yaml'])
    assert (ROOT / 'config' / 'tracker.yaml').is_file()
    remaps = {src: _resolve(dst, defaults) for src, dst in node.kw['remappings']}
    readme = (ROOT / 'README.md').read_text()
    row = next(line for line in readme.splitlines() if line.startswith('| realsense2_camera'))
    assert remaps == dict(re.findall(r'-r ([^\s`]+):=([^\s`]+)', row))
    params_file, overrides = node.kw['parameters']
    assert params_file.name == 'params_file'
    assert {k: _resolve(v, defaults) for k, v in overrides.items()} == {
        'use_sim_time': 'false', 'initial_bbox': '[0, 0, 0, 0]', 'image_transport': 'raw',
        'depth_image_transport': 'raw'}


def test_installed_by_setup_py():
    setup = ast.parse((ROOT / 'setup.py').read_text())
    pairs = [ast.unparse(e) for e in ast.walk(setup) if isinstance(e, ast.Tuple)]
    assert any("'/launch'" in p and "glob('launch/*.launch.py')" in p for p in pairs), pairs


# ---------------------------------------------------------------------- camera_tracker.launch.py
CAMERA_LAUNCH = ROOT / 'launch' / 'camera_tracker.launch.py'
# camera -> (driver package, its launch file, its arguments, the README's remap row)
DRIVERS = {
    'realsense': ('realsense2_camera', 'rs_launch.py', {'align_depth.enable': 'true'},
                  '| realsense2_camera'),
    'openni2': ('openni2_camera', 'camera_with_cloud.launch.py', {'namespace': 'camera'},
                '| openni2_camera'),
    'astra': ('astra_camera', 'astra.launch.xml',
              {'camera_name': 'camera', 'depth_registration': 'true'}, '| ros2_astra_camera'),
}


def _bring_up(monkeypatch, camera, installed=True):
    """Run camera_tracker.launch.py's launch-time function for ``camera:=camera``."""
    shares = {'mmdff_ros': str(ROOT)}
    if installed:
        shares.update({pkg: f'/opt/ros/jazzy/share/{pkg}' for pkg, *_ in DRIVERS.values()})
    monkeypatch.setattr(sys.modules[__name__], 'SHARES', shares)
    actions = _run_launch_file(monkeypatch, CAMERA_LAUNCH)
    declared = {a.name: a.default for a in actions if hasattr(a, 'default')}
    (opaque,) = [a for a in actions if type(a).__name__ == 'OpaqueFunction']
    values = dict(declared, camera=camera)
    context = types.SimpleNamespace(launch_configurations=values)
    return declared, opaque.kw['function'](context)


def _of(actions, kind):
    return [a for a in actions if type(a).__name__ == kind]


def test_camera_tracker_declares_camera_and_the_tracker_arguments(monkeypatch):
    declared, _ = _bring_up(monkeypatch, 'realsense')
    assert declared['camera'] == 'realsense'
    assert set(declared) == {'camera', 'initial_bbox', 'namespace', 'node_name', 'params_file'}
    assert declared['params_file'] == ('join', [('share', 'mmdff_ros'), 'config',
                                                'tracker.yaml'])
    assert set(declared) - {'camera'} <= DOCUMENTED  # handed on to tracker.launch.py


@pytest.mark.parametrize('camera', list(DRIVERS))
def test_each_camera_gets_its_driver_launch_and_the_readme_remaps(monkeypatch, camera):
    for var in ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE'):
        monkeypatch.delenv(var, raising=False)
    package, launch_file, arguments, row_start = DRIVERS[camera]
    _, actions = _bring_up(monkeypatch, camera)
    (profile,) = _of(actions, 'SetEnvironmentVariable')
    assert profile.args == ('FASTRTPS_DEFAULT_PROFILES_FILE',
                            str(ROOT / 'config' / 'fastdds_large_frames.xml'))
    assert Path(profile.args[1]).is_file()
    driver_group, tracker_group = _of(actions, 'GroupAction')
    # the profile is set before the tracker's include starts a process
    assert actions.index(profile) < actions.index(tracker_group)
    assert driver_group.kw == {'forwarding': False}  # the driver sees its own arguments only
    # ... and starts from launch's initial environment (the real GroupAction): set it again
    again, driver = driver_group.args[0]
    assert type(again).__name__ == 'SetEnvironmentVariable' and again.args == profile.args
    assert driver.args == (f'/opt/ros/jazzy/share/{package}/launch/{launch_file}',)
    assert dict(driver.kw['launch_arguments']) == arguments
    assert tracker_group.kw == {}  # scoped, forwarding: initial_bbox, params_file, ... reach it
    (tracker,) = tracker_group.args[0]
    assert tracker.args == (str(LAUNCH),)
    given = dict(tracker.kw['launch_arguments'])
    remaps = {'color/image_raw': given['camera'] + '/' + given['color_topic'],
              'depth/image_raw': given['camera'] + '/' + given['depth_topic'],
              'color/camera_info': given['camera'] + '/' + given['camera_info_topic']}
    readme = (ROOT / 'README.md').read_text()
    row = next(line for line in readme.splitlines() if line.startswith(row_start))
    assert remaps == dict(re.findall(r'-r ([^\s`]+):=([^\s`]+)', row))


@pytest.mark.parametrize('var', ['FASTRTPS_DEFAULT_PROFILES_FILE',
                                 'FASTDDS_DEFAULT_PROFILES_FILE'])
def test_camera_tracker_keeps_the_users_profile(monkeypatch, var):
    monkeypatch.setenv(var, '/home/me/my_profile.xml')
    _, actions = _bring_up(monkeypatch, 'openni2')
    assert not _of(actions, 'SetEnvironmentVariable')
    driver_group, _ = _of(actions, 'GroupAction')
    assert [type(a).__name__ for a in driver_group.args[0]] == ['IncludeLaunchDescription']
    (log,) = _of(actions, 'LogInfo')
    assert f'{var}=/home/me/my_profile.xml' in log.kw['msg']


def test_a_missing_driver_or_unknown_camera_says_what_to_do(monkeypatch):
    with pytest.raises(RuntimeError, match='sudo apt install ros-jazzy-realsense2-camera'):
        _bring_up(monkeypatch, 'realsense', installed=False)
    with pytest.raises(RuntimeError, match='needs the openni2_camera package'):
        _bring_up(monkeypatch, 'openni2', installed=False)
    with pytest.raises(RuntimeError, match='ros2_astra_camera'):
        _bring_up(monkeypatch, 'astra', installed=False)
    with pytest.raises(RuntimeError, match=re.escape('not one of realsense | openni2 | astra')):
        _bring_up(monkeypatch, 'kinect')


def test_check_real_launch_stand_in_drivers_are_valid_launch_files():
    """scripts/check_real_launch_drivers.py: the stand-ins parse and play on the driver topics."""
    import importlib.util
    import xml.etree.ElementTree as ET
    spec = importlib.util.spec_from_file_location(
        'check_real_launch_drivers', ROOT / 'scripts' / 'check_real_launch_drivers.py')
    drivers = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(drivers)
    cameras = drivers.cameras()
    assert set(cameras) == set(DRIVERS)
    for name, camera in cameras.items():
        play = drivers._play_command(Path('/p'), camera['topics'])
        remaps = [play[i + 1] for i, a in enumerate(play) if a == '--remap']
        assert [r.split(':=')[1] for r in remaps] == [
            camera['topics']['camera'] + '/' + camera['topics'][k]
            for k in ('color_topic', 'depth_topic', 'camera_info_topic')]
        text = drivers._xml_launch if camera['launch'].endswith('.xml') \
            else drivers._python_launch
        source = text(camera['package'], list(camera['arguments']), play)
        if camera['launch'].endswith('.xml'):
            root = ET.fromstring(source)
            assert [a.get('name') for a in root.iter('arg')] == list(camera['arguments'])
        else:
            compile(source, camera['launch'], 'exec')
