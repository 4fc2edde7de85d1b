# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
What the linter tests check: the package's own Python, named from the package root.

``ros2 pkg create``'s tests pass no path (``argv=[]``: the current directory, which colcon makes
the package root). Here the root also holds build/test_interfaces (rosidl-generated Python of
the test-only interface packages) and may hold a colcon build/ install/ log/, so the sources
are named instead; test_copyright checks that they are all the Python the tree holds.
"""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINTED = ('mmdff_ros', 'test', 'scripts', 'launch', 'setup.py')
