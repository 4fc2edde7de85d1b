# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The shape of the code: short functions on the tracking path and in the ROS plumbing.

No function over MAX_LINES lines on the tracking path (issue 9, 'one frame') nor under
mmdff_ros/ros/, whose files stay under MAX_FILE_LINES lines and whose node class under
NODE_MAX_LINES (issue 32, 'a thin node again').
"""
import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / 'mmdff_ros'
# The modules one frame runs through: tracker, C-COT, occlusion / re-detection, the feature
# streams (HHA, optical flow, fusion), segmentation, the controller and the frame conventions.
TRACKING_PATH = ('tracker.py', 'ccot', 'occlusion', 'features', 'segmentation.py',
                 'controller.py', 'frame.py')
MAX_LINES = 60   # def line to the last line of the body, docstring included
ROS = PACKAGE / 'ros'
MAX_FILE_LINES = 500   # a file under ros/ has fewer
NODE_MAX_LINES = 200   # TrackerNode, class line to its last line, has fewer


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


@pytest.mark.parametrize('path', sorted(ROS.glob('*.py')), ids=lambda p: p.name)
def test_no_function_of_the_ros_plumbing_is_over_60_lines_nor_a_file_over_500(path):
    source = path.read_text()
    assert long_functions(source) == [], f'split these into named steps: {path}'
    assert len(source.splitlines()) < MAX_FILE_LINES, f'split {path} by idea'


def test_the_node_class_only_wires_its_parts():
    tree = ast.parse((ROS / 'node.py').read_text())
    node, = (c for c in tree.body if isinstance(c, ast.ClassDef) and c.name == 'TrackerNode')
    assert node.end_lineno - node.lineno + 1 < NODE_MAX_LINES, \
        'TrackerNode wires subscriptions, the worker and the outputs: give new ideas a class'
