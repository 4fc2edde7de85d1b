# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
launch/tracker.launch.py, checked without `launch` (not a wheel).

It compiles, declares the documented arguments, and, run against stand-ins of the launch API,
starts the installed `tracker` with the README's RealSense remaps.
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

    return {
        'launch': module('launch', LaunchDescription=lambda actions: list(actions)),
        'launch.actions': module('launch.actions', DeclareLaunchArgument=Declare),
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


@pytest.fixture
def description(monkeypatch):
    for name, mod in _stub_modules().items():
        monkeypatch.setitem(sys.modules, name, mod)
    namespace = {'__name__': 'tracker_launch'}
    exec(compile(LAUNCH.read_text(), str(LAUNCH), 'exec'), namespace)
    return namespace['generate_launch_description']()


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
