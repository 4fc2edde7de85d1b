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
               'matplotlib': 'python3-matplotlib', 'rosbags': 'python3-rosbags-pip'}
ROS_PACKAGES = ('rclpy', 'ament_index_python', 'launch', 'launch_ros')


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
    third_party = imports - ros - set(sys.stdlib_module_names) - {'mmdff_ros'}
    assert third_party <= set(ROSDEP_KEYS), third_party - set(ROSDEP_KEYS)
    assert {ROSDEP_KEYS[n] for n in third_party} <= exec_depends
    assert 'python3-rosbags' not in exec_depends  # not a rosdep key; rosdistro has -pip


def test_license_file_matches_package_xml():
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert root.find('license').text == 'MIT'
    assert (ROOT / 'LICENSE').read_text().startswith('MIT License')
