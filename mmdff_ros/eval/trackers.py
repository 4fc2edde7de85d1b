# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The one registry of trackers that ``evaluate`` and the benchmark report can run.

Every entry builds a :class:`~mmdff_ros.frame.Tracker` from the parameters. The core (the
tracker, the node) knows none of this: it builds :class:`~mmdff_ros.tracker.MMDFFTracker`
itself. Each tracker is imported only when built, so the OpenCV peers run in an environment
without torch (``./run.sh report``'s ``.venv-peers``) and MMDFF in one without opencv-contrib.
"""
from __future__ import annotations

from dataclasses import dataclass
import importlib.util
from typing import Callable, Optional

from . import baselines
from ..frame import Tracker
from ..params import Params, params_or_default


class UnknownTracker(ValueError):
    """No tracker of that name in the registry."""


@dataclass(frozen=True)
class TrackerEntry:
    """How to build one tracker and what its environment must provide."""

    build: Callable[[Params], Tracker]
    needs: str            # the package that must be importable: 'torch' or 'opencv-contrib'
    environment: str      # 'runtime' (the package's venv) or 'peers' (.venv-peers)


def _mmdff(params: Params) -> Tracker:
    from ..tracker import MMDFFTracker
    return MMDFFTracker(params)


def _opencv(name: str) -> Callable[[Params], Tracker]:
    return lambda params: baselines.OpenCVTracker(name)   # OpenCV's default settings


TRACKERS: dict[str, TrackerEntry] = {
    'mmdff': TrackerEntry(_mmdff, 'torch', 'runtime'),
    **{name: TrackerEntry(_opencv(name), 'opencv-contrib', 'peers')
       for name in baselines.BASELINES},
}


def _entry(name: str) -> TrackerEntry:
    try:
        return TRACKERS[name]
    except KeyError:
        raise UnknownTracker(f'unknown tracker {name!r}; choose from '
                             f'{", ".join(TRACKERS)}') from None


def create_tracker(name: str, params: Optional[Params] = None) -> Tracker:
    """Build the tracker ``name`` from ``params`` (default: config/tracker.yaml)."""
    return _entry(name).build(params_or_default(params))


def available(name: str) -> bool:
    """Tell whether this environment can build the tracker ``name``."""
    entry = _entry(name)
    if entry.needs == 'opencv-contrib':
        return baselines.available(name)
    return importlib.util.find_spec(entry.needs) is not None
