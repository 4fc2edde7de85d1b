# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
CSRT and KCF, the peers of the benchmark comparison, run for real on the report's own path.

They need opencv-contrib, whose ``cv2`` replaces the runtime's opencv-python-headless, so it
never enters the test venv. ``./run.sh report`` builds a whole ``.venv-peers`` for it; here the
contrib wheel alone (no dependencies) goes into a folder of its own, once per version (cached
beside the weights), and a small interpreter wrapper puts that folder before the venv's
site-packages. ``benchmark_report`` then runs ``evaluate --tracker csrt|kcf`` through the
wrapper exactly as it runs ``.venv-peers/bin/python``.
"""
import json
from pathlib import Path
import re
import shutil
import subprocess
import sys
import tempfile

from mmdff_ros.eval import baselines, report
import pytest

ROOT = Path(__file__).resolve().parents[1]
CONTRIB = re.search(r"'(opencv-contrib-python-headless==[^']+)'",
                    (ROOT / 'setup.py').read_text()).group(1)


@pytest.fixture(scope='module')
def peers_python(tmp_path_factory):
    """Make an interpreter whose cv2 is opencv-contrib's (the test venv's own stays untouched)."""
    cache = Path.home() / '.cache' / 'mmdff_ros'
    folder = cache / CONTRIB.replace('==', '-')
    if not (folder / 'cv2').is_dir():
        cache.mkdir(parents=True, exist_ok=True)
        partial = Path(tempfile.mkdtemp(prefix='opencv-contrib-', dir=cache))
        proc = subprocess.run([sys.executable, '-m', 'pip', 'install', '-q', '--no-deps',
                               '--target', str(partial), CONTRIB],
                              capture_output=True, text=True, timeout=600)
        if proc.returncode != 0:
            shutil.rmtree(partial, ignore_errors=True)
            pytest.fail(f'pip could not fetch {CONTRIB} for the CSRT/KCF tests:\n'
                        f'{proc.stderr[-2000:]}', pytrace=False)
        partial.rename(folder)   # whole or not at all: a broken download is never reused
    wrapper = tmp_path_factory.mktemp('peers') / 'python'
    wrapper.write_text(f'#!/bin/sh\nPYTHONPATH="{folder}${{PYTHONPATH:+:$PYTHONPATH}}" '
                       f'exec "{sys.executable}" "$@"\n')
    wrapper.chmod(0o755)
    return wrapper


def test_csrt_and_kcf_track_in_the_benchmark_report(peers_python, tmp_path):
    assert not baselines.available('csrt')   # the runtime's OpenCV: no contrib in this venv
    md = tmp_path / 'docs' / 'benchmark.md'
    rc = report.main(['--output', str(md), '--work', str(tmp_path / 'work'), '--frames', '12',
                      '--size', '160x120', '--attributes', 'translation', '--runs', 'csrt,kcf',
                      '--peers-python', str(peers_python)])
    text = md.read_text()
    assert rc == 0, text
    assert '| OpenCV CSRT (RGB) | 12 |' in text and '| OpenCV KCF (RGB) | 12 |' in text
    for key in ('csrt', 'kcf'):
        summary = json.loads((tmp_path / 'work' / key / 'summary.json').read_text())
        assert summary['sequences']['translation']['success_rate'] > 0.8, (key, summary)
        assert summary['config']['detector.mode'] == 'off'   # no detector moves the peers
