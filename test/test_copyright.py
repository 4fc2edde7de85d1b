# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Every Python file starts with the project's copyright line and SPDX licence identifier.

ros2 pkg create's template runs ament_copyright here; it is not on the package registry (no
wheel), so this test checks the same promise itself: the header names the copyright holder of
LICENSE and the licence of package.xml, after a shebang line where a script has one.
"""
import os
from pathlib import Path
import re
import xml.etree.ElementTree as ET

from lint_paths import LINTED, ROOT

# Where colcon and build_test_interfaces.sh put generated files: not the project's sources.
BUILD_DIRS = {'build', 'install', 'log'}


def python_files():
    for dirpath, dirnames, filenames in os.walk(ROOT):
        dirnames[:] = [d for d in dirnames
                       if d[0] not in '._' and not (Path(dirpath) == ROOT and d in BUILD_DIRS)]
        yield from (Path(dirpath, f) for f in filenames if f.endswith('.py'))


def expected_header():
    """Return the two header lines: LICENSE's holder, package.xml's licence."""
    holder = re.search(r'^Copyright \(c\) \d{4} (.+)$', (ROOT / 'LICENSE').read_text(), re.M)
    assert holder, 'LICENSE has no "Copyright (c) YEAR HOLDER" line'
    spdx = ET.parse(ROOT / 'package.xml').getroot().findtext('license')
    return (rf'# Copyright \d{{4}} {re.escape(holder.group(1))}',
            f'# SPDX-License-Identifier: {spdx}')


def test_every_python_file_has_the_header():
    copyright_re, spdx_line = expected_header()
    assert spdx_line == '# SPDX-License-Identifier: MIT'
    files = sorted(python_files())
    assert len(files) > 50, files
    missing = []
    for path in files:
        lines = path.read_text().splitlines()
        if lines and lines[0].startswith('#!'):
            lines = lines[1:]
        if not (len(lines) >= 2 and re.fullmatch(copyright_re, lines[0])
                and lines[1] == spdx_line):
            missing.append(str(path.relative_to(ROOT)))
    assert not missing, 'no copyright + SPDX header:\n' + '\n'.join(missing)


def test_the_linters_see_every_python_file():
    unlinted = [str(p.relative_to(ROOT)) for p in python_files()
                if p.relative_to(ROOT).parts[0] not in LINTED]
    assert not unlinted, f'outside {LINTED}: {unlinted}'
