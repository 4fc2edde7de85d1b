# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
`./run.sh setup` in a fresh clone, as a non-root user, with the system Python 3.11.

Debian's python3.11 makes venvs with pip 23.0.1, whose `pip install -e .` is the legacy
`setup.py develop`: it honours setup.cfg's [develop] script_dir (meant for colcon) and leaves
`.venv/bin` without console scripts. This test runs the set-up as a new user would (a throw-away
user when the tests run as root) and checks that the scripts are where a venv user calls them.
Slow (it installs the pinned requirements into a new venv), so it does the set-up only.
"""
import os
from pathlib import Path
import re
import shutil
import signal
import subprocess
import tempfile
import uuid

import pytest

ROOT = Path(__file__).resolve().parents[1]
SYSTEM_PYTHON = Path('/usr/bin/python3.11')
SETUP_TIMEOUT_S = 1800
PINNED_PIP = re.search(r'^PIP=pip==(\S+)$', (ROOT / 'run.sh').read_text(), re.M).group(1)
SCRIPTS = re.findall(r"'(\w+) = mmdff_ros[\w.]*:main'", (ROOT / 'setup.py').read_text())


def run_as(user, argv, cwd, env, timeout):
    """Run argv as ``user`` (None: this user) with only ``env``; killed as a group on timeout."""
    prefix = ['runuser', '-u', user, '--'] if user else []
    proc = subprocess.Popen(prefix + ['env', '-i', *(f'{k}={v}' for k, v in env.items()), *argv],
                            cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        pytest.fail(f'{" ".join(argv)} ran past {timeout} s:\n{out[-3000:]}')
    return proc.returncode, out


@pytest.fixture(scope='module')
def fresh_clone():
    """(user or None, clone folder, env): a clone of this repository owned by a non-root user."""
    if not SYSTEM_PYTHON.is_file():
        pytest.fail(f"{SYSTEM_PYTHON} not found: this test needs the distribution's Python 3.11 "
                    '(Debian/Ubuntu: apt-get install python3.11 python3.11-venv)')
    top = Path(tempfile.mkdtemp(prefix='mmdff-fresh-'))
    user = None
    try:
        top.chmod(0o755)
        home = top / 'home'
        home.mkdir()
        clone = home / 'mmdff_ros'
        subprocess.run(['git', 'clone', '-q', str(ROOT), str(clone)], check=True, timeout=120)
        if os.geteuid() == 0:
            user = 'mmdff-' + uuid.uuid4().hex[:8]
            subprocess.run(['useradd', '-M', '-d', str(home), '-s', '/bin/bash', user],
                           check=True)
            shutil.chown(home, user)
            subprocess.run(['chown', '-R', f'{user}:', str(home)], check=True)
        # A new user's environment: the distribution's Python first, no pyenv, no venv; pip's
        # index settings (mirrors, certificates) are kept.
        env = {k: v for k, v in os.environ.items() if k.startswith('PIP_')}
        env.update(HOME=str(home), PATH='/usr/sbin:/usr/bin:/sbin:/bin', LANG='C.UTF-8')
        yield user, clone, env
    finally:
        if user:
            subprocess.run(['userdel', user], check=False)
        shutil.rmtree(top, ignore_errors=True)


def test_setup_with_the_system_python_puts_the_console_scripts_in_the_venv(fresh_clone):
    user, clone, env = fresh_clone
    rc, out = run_as(user, ['./run.sh', 'setup'], clone, env, SETUP_TIMEOUT_S)
    assert rc == 0, out[-3000:]
    venv = clone / '.venv'
    assert len(SCRIPTS) >= 8, SCRIPTS
    missing = [s for s in SCRIPTS if not os.access(venv / 'bin' / s, os.X_OK)]
    assert not missing, f'console scripts missing from {venv}/bin: {missing}'
    rc, version = run_as(user, [str(venv / 'bin/python'), '-c',
                                'import sys, pip; print(sys.base_prefix, pip.__version__)'],
                         clone, env, 60)
    assert rc == 0 and version.split() == ['/usr', PINNED_PIP], version
    # The scripts run (as the user): fetch_weights finds the weights the set-up fetched.
    rc, out = run_as(user, [str(venv / 'bin/fetch_weights')], clone, env, 300)
    assert rc == 0, out
    assert any((Path(env['HOME']) / '.cache' / 'mmdff_ros').glob('*.pt'))
