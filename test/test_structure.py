# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The shape of the code: short functions on the tracking path and in the ROS plumbing.

No function over MAX_LINES lines anywhere in mmdff_ros/ (issue 9, 'one frame', for the
tracking path first), its files under MAX_FILE_LINES lines (one idea each), and the node class
under NODE_MAX_LINES (issue 32, 'a thin node again').
"""
import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / 'mmdff_ros'
MAX_LINES = 60   # def line to the last line of the body, docstring included
ROS = PACKAGE / 'ros'
MAX_FILE_LINES = 500   # a module has fewer (issue 32: one idea per file)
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


def test_the_line_count_spans_def_to_the_last_line_of_the_body():
    def method(statements):
        body = '\n'.join(f'        x{i} = {i}' for i in range(statements))
        return f'class A:\n    def f(self):\n        """Doc."""\n{body}\n\n\nx = 1\n'
    assert long_functions(method(58)) == []               # def + docstring + 58 = 60 lines
    assert long_functions(method(59)) == [('A.f', 61)]


def package_files() -> list[Path]:
    """Every module under mmdff_ros/."""
    return sorted(PACKAGE.rglob('*.py'))


@pytest.mark.parametrize('path', package_files(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_every_module_is_under_500_lines_and_its_functions_under_60(path):
    source = path.read_text()
    assert len(source.splitlines()) < MAX_FILE_LINES, f'split {path} by idea'
    assert long_functions(source) == [], f'split these into named steps: {path}'


def test_the_node_class_only_wires_its_parts():
    tree = ast.parse((ROS / 'node.py').read_text())
    node, = (c for c in tree.body if isinstance(c, ast.ClassDef) and c.name == 'TrackerNode')
    assert node.end_lineno - node.lineno + 1 < NODE_MAX_LINES, \
        'TrackerNode wires subscriptions, the worker and the outputs: give new ideas a class'
