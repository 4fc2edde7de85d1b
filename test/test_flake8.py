# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""ament_flake8 (ament's configuration: max-line-length 99, google import order, ...)."""
from ament_flake8.main import main_with_errors
from lint_paths import LINTED, ROOT
import pytest


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(monkeypatch):
    monkeypatch.chdir(ROOT)
    rc, errors = main_with_errors(argv=list(LINTED))
    assert rc == 0, \
        'Found %d code style errors / warnings:\n' % len(errors) + \
        '\n'.join(errors)
