# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""The shape of the tracking path: no function over MAX_LINES lines (issue 9, 'one frame')."""
import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / 'mmdff_ros'
# The modules one frame runs through: tracker, C-COT, occlusion / re-detection, the feature
# streams (HHA, optical flow, fusion), segmentation, the controller and the frame conventions.
TRACKING_PATH = ('tracker.py', 'ccot', 'occlusion', 'features', 'segmentation',
                 'controller.py', 'frame.py')
MAX_LINES = 60   # def line to the last line of the body, docstring included


def long_functions(source: str, limit: int = MAX_LINES) -> list[tuple[str, int]]:
    """Return (qualified name, lines) of every function in ``source`` longer than ``limit``."""
    found = []

    def visit(node, prefix):
        for child in ast.iter_child_nodes(node):
            name = prefix
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f'{prefix}{child.name}.'
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = child.end_lineno - child.lineno + 1
                if lines > limit:
                    found.append((name[:-1], lines))
            visit(child, name)

    visit(ast.parse(source), '')
    return found


def tracking_path_files() -> list[Path]:
    files = []
    for entry in TRACKING_PATH:
        path = PACKAGE / entry
        files += sorted(path.rglob('*.py')) if path.is_dir() else [path]
    return files


def test_the_line_count_spans_def_to_the_last_line_of_the_body():
    def method(statements):
        body = '\n'.join(f'        x{i} = {i}' for i in range(statements))
        return f'class A:\n    def f(self):\n        """Doc."""\n{body}\n\n\nx = 1\n'
    assert long_functions(method(58)) == []               # def + docstring + 58 = 60 lines
    assert long_functions(method(59)) == [('A.f', 61)]


@pytest.mark.parametrize('path', tracking_path_files(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_function_on_the_tracking_path_is_over_60_lines(path):
    assert long_functions(path.read_text()) == [], f'split these into named steps: {path}'


MAX_FILE_LINES = 500   # a file holds one idea (issue 32)
# owned by the node/params work; removed at merge
NOT_YET = ('ros', 'params.py')


def package_files() -> list[Path]:
    """Every module under mmdff_ros/ but those of NOT_YET."""
    return [p for p in sorted(PACKAGE.rglob('*.py'))
            if p.relative_to(PACKAGE).parts[0] not in NOT_YET]


@pytest.mark.parametrize('path', package_files(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_every_module_is_under_500_lines_and_its_functions_under_60(path):
    source = path.read_text()
    assert len(source.splitlines()) <= MAX_FILE_LINES, f'split {path} by idea'
    assert long_functions(source) == [], f'split these into named steps: {path}'
