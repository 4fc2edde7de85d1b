# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""ament_pep257 with its default "ament" convention (D213: summary on the second line, ...)."""
from ament_pep257.main import main
from lint_paths import LINTED, ROOT
import pytest


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(monkeypatch):
    monkeypatch.chdir(ROOT)
    rc = main(argv=list(LINTED))
    assert rc == 0, 'Found code style errors / warnings'
