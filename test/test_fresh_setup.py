# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
`./run.sh setup` in a fresh clone, as a non-root user, per distribution Python; run.sh's pick.

run.sh makes its venv with python3.12 (Ubuntu 24.04) or python3.11 (Debian 12). Debian's
python3.11 makes venvs with pip 23.0.1, whose `pip install -e .` is the legacy `setup.py
develop`: it honours setup.cfg's [develop] script_dir (meant for colcon) and leaves `.venv/bin`
without console scripts. The set-up test runs the set-up as a new user would (a throw-away user
when the tests run as root) once per distribution Python installed in /usr/bin, each alone on
PATH, and checks that the scripts are where a venv user calls them. Slow (it installs the
pinned requirements into a new venv), so it does the set-up only. The choice itself is checked
with stand-in interpreters, in a second.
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
# The distribution Pythons run.sh may use, in its order of preference.
SYSTEM_PYTHONS = ('python3.12', 'python3.11')
INSTALLED = [name for name in SYSTEM_PYTHONS if (Path('/usr/bin') / name).is_file()]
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


def path_without_pythons(folder: Path, keep=()) -> str:
    """Fill ``folder`` with links to /usr/bin's and /usr/sbin's tools, no Python but ``keep``."""
    folder.mkdir(parents=True, exist_ok=True)
    for tool in [*Path('/usr/bin').iterdir(), *Path('/usr/sbin').iterdir()]:
        skip = tool.name.startswith('python') and tool.name not in keep
        if not skip and not (folder / tool.name).exists():
            (folder / tool.name).symlink_to(tool)
    return str(folder)


@pytest.fixture(scope='module', params=INSTALLED or [None])
def fresh_clone(request):
    """(user or None, clone folder, env, python): a clone owned by a non-root user."""
    python = request.param
    if python is None:
        pytest.fail('neither /usr/bin/python3.12 nor /usr/bin/python3.11 found: this test needs '
                    "the distribution's Python (apt-get install python3.12-venv, or "
                    'python3.11-venv on Debian 12)')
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
        # A new user's environment: this distribution Python alone, no pyenv, no venv; pip's
        # index settings (mirrors, certificates) are kept.
        env = {k: v for k, v in os.environ.items() if k.startswith('PIP_')}
        env.update(HOME=str(home), PATH=path_without_pythons(top / 'bin', keep=(python,)),
                   LANG='C.UTF-8')
        yield user, clone, env, python
    finally:
        if user:
            subprocess.run(['userdel', user], check=False)
        shutil.rmtree(top, ignore_errors=True)


def test_setup_with_the_system_python_puts_the_console_scripts_in_the_venv(fresh_clone):
    user, clone, env, python = fresh_clone
    rc, out = run_as(user, ['./run.sh', 'setup'], clone, env, SETUP_TIMEOUT_S)
    assert rc == 0, out[-3000:]
    venv = clone / '.venv'
    assert len(SCRIPTS) >= 8, SCRIPTS
    missing = [s for s in SCRIPTS if not os.access(venv / 'bin' / s, os.X_OK)]
    assert not missing, f'console scripts missing from {venv}/bin: {missing}'
    rc, version = run_as(user, [str(venv / 'bin/python'), '-c',
                                'import sys, pip; print(sys.base_prefix, pip.__version__, '
                                '"python%d.%d" % sys.version_info[:2])'], clone, env, 60)
    assert rc == 0 and version.split() == ['/usr', PINNED_PIP, python], version
    # The scripts run (as the user): fetch_weights finds the weights the set-up fetched.
    rc, out = run_as(user, [str(venv / 'bin/fetch_weights')], clone, env, 300)
    assert rc == 0, out
    assert any((Path(env['HOME']) / '.cache' / 'mmdff_ros').glob('*.pt'))


STAND_IN = """#!/bin/sh
# A stand-in interpreter: answers run.sh's probe, records the venv it is asked to make.
[ "$1" = -c ] && exit 0
echo "$(basename "$0") $*" > "$MMDFF_TEST_LOG"
exit 3
"""
BROKEN = '#!/bin/sh\nexit 127\n'   # a pyenv shim for a version that is not selected


@pytest.mark.parametrize('interpreters, chosen', [
    ({'python3.12': STAND_IN, 'python3.11': STAND_IN}, 'python3.12'),
    ({'python3.11': STAND_IN}, 'python3.11'),
    ({'python3.12': STAND_IN}, 'python3.12'),
    ({'python3.12': BROKEN, 'python3.11': STAND_IN}, 'python3.11'),
    ({'python3.12': BROKEN}, None),
    ({}, None),
], ids=['both', '3.11-only', '3.12-only', 'broken-3.12', 'only-broken', 'none'])
def test_run_sh_makes_its_venv_with_python3_12_else_3_11(tmp_path, interpreters, chosen):
    bin_dir = tmp_path / 'bin'
    path = path_without_pythons(bin_dir)
    for name, script in interpreters.items():
        (bin_dir / name).write_text(script)
        (bin_dir / name).chmod(0o755)
    log = tmp_path / 'venv.log'
    proc = subprocess.run([str(ROOT / 'run.sh'), 'setup'], capture_output=True, text=True,
                          timeout=60, env={'PATH': path, 'HOME': str(tmp_path),
                                           'MMDFF_VENV': str(tmp_path / 'venv'),
                                           'MMDFF_TEST_LOG': str(log)})
    if chosen is None:
        assert proc.returncode == 1, proc.stderr
        assert 'Python 3.12 or 3.11 is needed' in proc.stderr and not log.exists()
    else:
        assert proc.returncode == 3, proc.stderr   # the stand-in's venv step, and no further
        assert log.read_text().split() == [chosen, '-m', 'venv', str(tmp_path / 'venv')]
