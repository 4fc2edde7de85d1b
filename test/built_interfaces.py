# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Make the test-only interface packages (scripts/build_test_interfaces.sh) importable.

They are vision_msgs (the Detection2DArray family) and tf2_msgs (TFMessage), which have no
wheel; each is used only where no real install of it is importable.

colcon installs them into build/test_interfaces/install. A sourced ``setup.sh`` would put its
``lib`` on LD_LIBRARY_PATH before Python starts; here the process is already running, so the
message libraries are loaded by path instead (RTLD_GLOBAL: the Python extension modules then
find them by soname) and LD_LIBRARY_PATH is extended for the type-support lookup, which rclpy
does by library name at run time, and for child processes.
"""
import ctypes
import importlib.util
import os
from pathlib import Path
import sys

INSTALL = Path(__file__).resolve().parent.parent / 'build' / 'test_interfaces' / 'install'
# Load order: each library after those it links to.
_LIBRARIES = ('rosidl_generator_c', 'rosidl_typesupport_c', 'rosidl_typesupport_fastrtps_c',
              'rosidl_typesupport_introspection_c', 'rosidl_typesupport_cpp',
              'rosidl_typesupport_fastrtps_cpp', 'rosidl_typesupport_introspection_cpp',
              'rosidl_generator_py')


def use_built_interfaces(install: Path = INSTALL) -> list[str]:
    """Add the built packages to this process; returns their names ([] when not built)."""
    lib = install / 'lib'
    site = lib / f'python{sys.version_info.major}.{sys.version_info.minor}' / 'site-packages'
    if not (install / '.mmdff-built').is_file() or not site.is_dir():
        return []
    # A package that is installed for real (a sourced ROS) wins: it is complete, ours are not.
    packages = sorted(p.name for p in site.iterdir()
                      if (p / 'msg').is_dir() and importlib.util.find_spec(p.name) is None)
    if not packages:
        return []
    paths = [p for p in os.environ.get('LD_LIBRARY_PATH', '').split(os.pathsep) if p]
    if str(lib) not in paths:
        os.environ['LD_LIBRARY_PATH'] = os.pathsep.join(paths + [str(lib)])
    if str(site) not in sys.path:
        sys.path.append(str(site))
    for package in packages:
        for name in _LIBRARIES:
            ctypes.CDLL(str(lib / f'lib{package}__{name}.so'), mode=ctypes.RTLD_GLOBAL)
    return packages


def require(package: str) -> None:
    """
    Fail (not skip) the calling test module when ``package`` cannot be imported.

    The test environment must have it (``./run.sh test`` builds it).
    """
    if importlib.util.find_spec(package) is None:
        import pytest
        pytest.fail(f'{package} is not importable: run scripts/build_test_interfaces.sh '
                    '(./run.sh test does) to build the test interface packages', pytrace=False)
