# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""package.xml declares what the code imports, with rosdep keys rosdistro knows; LICENSE."""
import ast
from pathlib import Path
import sys
import xml.etree.ElementTree as ET

ROOT = Path(__file__).resolve().parents[1]
# Third-party Python imports -> their rosdep keys (rosdistro rosdep/python.yaml).
ROSDEP_KEYS = {'numpy': 'python3-numpy', 'cv2': 'python3-opencv', 'torch': 'python3-torch',
               'yaml': 'python3-yaml', 'h5py': 'python3-h5py', 'tqdm': 'python3-tqdm',
               'matplotlib': 'python3-matplotlib', 'rosbags': 'python3-rosbags-pip',
               'onnxruntime': 'python3-onnxruntime-pip'}
# Imports rosdistro has no key for: each must be pinned in requirements.txt instead. onnx is only
# imported for features.engine onnxruntime (torch's exporter needs it), which reports a clear
# error when it is missing.
NO_ROSDEP_KEY = {'onnx'}
ROS_PACKAGES = ('rclpy', 'ament_index_python', 'launch', 'launch_ros', 'tf2_ros')


def _imports():
    names = set()
    for path in list((ROOT / 'mmdff_ros').rglob('*.py')) + list((ROOT / 'launch').glob('*.py')):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split('.')[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names.add(node.module.split('.')[0])
    return names


def _depends(tag):
    return {e.text for e in ET.parse(ROOT / 'package.xml').getroot().iter(tag)}


def test_every_import_is_declared_with_a_known_rosdep_key():
    imports = _imports()
    exec_depends = _depends('exec_depend')
    ros = {n for n in imports
           if n in ROS_PACKAGES or n.endswith(('_msgs', '_srvs', '_interfaces'))}
    assert ros - exec_depends == set()
    third_party = imports - ros - set(sys.stdlib_module_names) - {'mmdff_ros'} - NO_ROSDEP_KEY
    assert third_party <= set(ROSDEP_KEYS), third_party - set(ROSDEP_KEYS)
    assert {ROSDEP_KEYS[n] for n in third_party} <= exec_depends
    assert 'python3-rosbags' not in exec_depends  # not a rosdep key; rosdistro has -pip


def test_imports_without_a_rosdep_key_are_pinned_in_requirements():
    pinned = {line.split('==')[0].strip().lower()
              for line in (ROOT / 'requirements.txt').read_text().splitlines()
              if '==' in line and not line.lstrip().startswith('#')}
    assert NO_ROSDEP_KEY <= pinned, NO_ROSDEP_KEY - pinned


def test_license_file_matches_package_xml():
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert root.find('license').text == 'MIT'
    assert (ROOT / 'LICENSE').read_text().startswith('MIT License')
