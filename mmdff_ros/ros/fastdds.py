# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The tracker process's own Fast DDS profile (``config/fastdds_tracker.xml``).

With Fast DDS's default profile a camera on the same machine sends each frame through its own
512 KiB shared-memory segment, smaller than the frame: reliable frames arrive in bursts, up to
a heartbeat late, best-effort ones are lost (the profile's comment has the figures). The node
cannot change the camera's process, but its own participant can offer UDP locators only, so
the camera sends over the loopback, whose receive buffer holds the bursts. ``main`` applies it
before rclpy starts the middleware, unless the user chose a profile of their own or another
middleware: their choice wins.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping, Optional

from mmdff_ros.params import default_config_path

PROFILE_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'  # Fast DDS 2.x (Jazzy's rmw_fastrtps)
# Any of these set means the user configured Fast DDS already (FASTDDS_*: Fast DDS 3).
USER_ENV = (PROFILE_ENV, 'FASTDDS_DEFAULT_PROFILES_FILE', 'RMW_FASTRTPS_USE_QOS_FROM_XML')
DEFAULT_FILE = 'DEFAULT_FASTRTPS_PROFILES.xml'  # Fast DDS also loads this from the working dir
FASTDDS_RMWS = ('', 'rmw_fastrtps_cpp', 'rmw_fastrtps_dynamic_cpp')  # '': Jazzy's default
PROFILE_NAME = 'fastdds_tracker.xml'
RECEIVE_BUFFER = 4 * 2**20  # bytes: the profile's receiveBufferSize
RMEM_MAX = Path('/proc/sys/net/core/rmem_max')  # the kernel's cap on it (Linux)


def profile_path() -> Path:
    """Locate ``config/fastdds_tracker.xml`` (beside tracker.yaml)."""
    return default_config_path().parent / PROFILE_NAME


def choose_profile(environ: Mapping[str, str], cwd: Path, rmem_max: Optional[int] = None
                   ) -> tuple[Optional[Path], str]:
    """
    Return (profile to apply or None, why) for a process started with ``environ`` in ``cwd``.

    None when the middleware is not Fast DDS or the user gave Fast DDS a profile.
    ``rmem_max``: the kernel's net.core.rmem_max (None: unknown); below the profile's buffer
    the reason says so.
    """
    rmw = environ.get('RMW_IMPLEMENTATION', '')
    if rmw not in FASTDDS_RMWS:
        return None, f'RMW_IMPLEMENTATION={rmw}: not Fast DDS'
    for name in USER_ENV:
        if environ.get(name):
            return None, f"{name} is set: the user's Fast DDS settings apply"
    if (cwd / DEFAULT_FILE).is_file():
        return None, f"{cwd / DEFAULT_FILE} exists: the user's Fast DDS profile applies"
    path = profile_path()
    why = (f'Fast DDS profile {path}: inputs over UDP with a 4 MiB receive buffer (the default '
           "512 KiB shared-memory segment of a camera's process is smaller than a frame); set "
           'FASTRTPS_DEFAULT_PROFILES_FILE to use your own')
    if rmem_max is not None and rmem_max < RECEIVE_BUFFER:
        why += (f'. The kernel caps the buffer at net.core.rmem_max = {rmem_max} bytes: a '
                'best-effort camera will lose frames (measured: 288 of 600 pairs at 208 KiB); '
                f'raise it with sysctl -w net.core.rmem_max={RECEIVE_BUFFER}')
    return path, why


def _rmem_max() -> Optional[int]:
    try:
        return int(RMEM_MAX.read_text())
    except (OSError, ValueError):  # not Linux, or no /proc
        return None


def apply_default_profile(environ=os.environ) -> str:
    """Set ``PROFILE_ENV`` in ``environ`` when :func:`choose_profile` gives one; say why."""
    path, why = choose_profile(environ, Path.cwd(), _rmem_max())
    if path is not None:
        environ[PROFILE_ENV] = str(path)
    return why
