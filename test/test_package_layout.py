# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""`colcon build` of a package copy gives the layout `ros2 run` needs (docs/reference.md)."""
import os
from pathlib import Path
import shutil
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXECUTABLES = ('tracker', 'replay', 'seq2bag', 'demo', 'evaluate', 'fetch_weights',
               'train_streams')


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory):
    colcon = Path(sys.executable).with_name('colcon')
    if not colcon.exists():
        pytest.fail(f'colcon not found beside {sys.executable}; run ./run.sh setup')
    ws = tmp_path_factory.mktemp('ws')
    shutil.copytree(ROOT, ws / 'src' / 'mmdff_ros', ignore=shutil.ignore_patterns(
        '.venv*', 'build', 'install', 'log', 'out', '.git', '__pycache__', '*.egg-info'))
    env = dict(os.environ, PATH=f'{colcon.parent}{os.pathsep}{os.environ["PATH"]}')
    proc = subprocess.run([str(colcon), 'build', '--base-paths', 'src'], cwd=ws, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return ws / 'install'


def test_ament_index_marker_and_share(colcon_install):
    prefix = colcon_install / 'mmdff_ros'
    assert (prefix / 'share/ament_index/resource_index/packages/mmdff_ros').is_file()
    assert (prefix / 'share/mmdff_ros/package.xml').is_file()
    assert (prefix / 'share/mmdff_ros/config/tracker.yaml').is_file()
    assert (prefix / 'share/mmdff_ros/config/tuning.yaml').is_file()
    assert (prefix / 'share/mmdff_ros/launch/tracker.launch.py').is_file()
    # colcon only adds ament hooks for a package it recognised as ament_python.
    assert (prefix / 'share/mmdff_ros/package.dsv').is_file()


def test_executables_where_ros2_run_looks(colcon_install):
    """ros2 run resolves <prefix from AMENT_PREFIX_PATH>/lib/<pkg>/<exe>."""
    script = ('source "$1/setup.bash" && for p in ${AMENT_PREFIX_PATH//:/ }; do '
              '[ -f "$p/share/ament_index/resource_index/packages/mmdff_ros" ] && echo "$p"; done')
    out = subprocess.run(['bash', '-c', script, '_', str(colcon_install)],
                         capture_output=True, text=True, check=True).stdout.split()
    assert out == [str(colcon_install / 'mmdff_ros')]
    lib = Path(out[0]) / 'lib' / 'mmdff_ros'
    for name in EXECUTABLES:
        exe = lib / name
        assert exe.is_file() and os.access(exe, os.X_OK), name


def test_installed_package_finds_its_config(colcon_install):
    """The installed library (not the source tree) finds the installed config files."""
    script = ('source "$1/setup.bash" && cd / && python -c "import mmdff_ros.params as p; '
              'print(p.__file__); print(p.default_config_path()); '
              "print(p.config_path('fastdds_large_frames.xml')); print(p.default_tuning_path())\"")
    env = dict(os.environ, PATH=f'{Path(sys.executable).parent}{os.pathsep}{os.environ["PATH"]}')
    out = subprocess.run(['bash', '-c', script, '_', str(colcon_install)], env=env,
                         capture_output=True, text=True, check=True).stdout.split()
    assert out[0].startswith(str(colcon_install))
    assert out[1] == str(colcon_install / 'mmdff_ros/share/mmdff_ros/config/tracker.yaml')
    assert out[2] == str(colcon_install / 'mmdff_ros/share/mmdff_ros/config/'
                         'fastdds_large_frames.xml')  # replay's profile
    assert out[3] == str(colcon_install / 'mmdff_ros/share/mmdff_ros/config/tuning.yaml')


def test_installed_package_carries_the_distilled_trunks(colcon_install):
    """
    The shipped distilled stream weights are found from the installed library.

    They are package data, and are checksum-verified.
    """
    script = ('source "$1/setup.bash" && cd / && python -c "from mmdff_ros.features import '
              "weights as w; p = w.packaged_distilled_path('mobilenet_v2'); print(p); "
              'print(sorted(w.read_distilled(\'mobilenet_v2\')[\'streams\']))"')
    env = dict(os.environ, PATH=f'{Path(sys.executable).parent}{os.pathsep}{os.environ["PATH"]}')
    out = subprocess.run(['bash', '-c', script, '_', str(colcon_install)], env=env,
                         capture_output=True, text=True, check=True).stdout.splitlines()
    assert out[0].startswith(str(colcon_install))
    assert out[1] == "['depth', 'motion']"


# What a 640x480 camera sends per frame: rgb8 colour + 16UC1 depth (bytes).
FRAME_BYTES = 640 * 480 * 3 + 640 * 480 * 2
SHM_PROBE = """
import os, rclpy
rclpy.init()
node = rclpy.create_node('shm_probe')
# This process's own Fast DDS shared-memory segment (the port queues are separate files).
mapped = {line.split()[-1] for line in open('/proc/self/maps') if '/dev/shm/fastrtps_' in line}
print('segments', *sorted(os.stat(p).st_size for p in mapped if 'port' not in p))
node.destroy_node()
rclpy.shutdown()
"""


def _shm_segment_sizes(profile=None):
    """Sizes of the segments a new rclpy participant maps, under ``profile``; its output."""
    env = {k: v for k, v in os.environ.items() if k != 'FASTRTPS_DEFAULT_PROFILES_FILE'}
    if profile is not None:
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(profile)
    proc = subprocess.run([sys.executable, '-c', SHM_PROBE], env=env, capture_output=True,
                          text=True, timeout=60)
    out = proc.stdout + proc.stderr   # Fast DDS logs its errors to stdout
    assert proc.returncode == 0, out
    (line,) = [line for line in proc.stdout.splitlines() if line.startswith('segments')]
    return [int(v) for v in line.split()[1:]], out


def test_installed_fastdds_profile_gives_the_shared_memory_segment_it_claims(colcon_install):
    """
    config/fastdds_large_frames.xml is installed, and Fast DDS itself takes it.

    Loaded by a real participant: no XML parser error, and the participant's shared-memory
    segment is the 32 MiB the profile sets (the default one is smaller than one frame).
    """
    profile = colcon_install / 'mmdff_ros/share/mmdff_ros/config/fastdds_large_frames.xml'
    assert profile.is_file()
    default, _ = _shm_segment_sizes()
    assert len(default) == 1 and default[0] < FRAME_BYTES, default
    sizes, out = _shm_segment_sizes(profile)
    assert 'XMLPARSER' not in out and 'rror' not in out, out
    assert len(sizes) == 1 and sizes[0] >= 32 * 2 ** 20 > 20 * FRAME_BYTES, sizes
