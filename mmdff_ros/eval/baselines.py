# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
OpenCV's CSRT and KCF trackers behind the tracker API, for side-by-side runs (RGB only).

They live in opencv-contrib, which replaces (not complements) opencv-python-headless: both wheels
install the same ``cv2`` package. Keep them out of the runtime environment: ``./run.sh report``
builds a separate ``.venv-peers`` with opencv-contrib-python-headless (the ``peers`` extra) and
runs ``evaluate --tracker csrt|kcf`` there.
"""
from __future__ import annotations

import time
from typing import Callable

import cv2

from ..frame import clip_box, elapsed_ms, Frame, LOST, TRACKING, TrackResult, validate_box

BASELINES = ('csrt', 'kcf')
INSTALL_HINT = ('install the peers extra in a separate environment: '
                'python3 -m venv .venv-peers && .venv-peers/bin/pip install -e ".[peers]" '
                '(opencv-contrib-python-headless provides the same cv2 module as '
                'opencv-python-headless; never install both into one environment), or run '
                './run.sh report, which does this')


class BaselineUnavailable(RuntimeError):
    """The installed OpenCV has no CSRT/KCF (opencv-contrib missing)."""


def _factory(name: str) -> Callable[[], object]:
    """cv2's constructor for ``name`` across the OpenCV 4.x / 5.x spellings."""
    cls = {'csrt': 'TrackerCSRT', 'kcf': 'TrackerKCF'}[name]
    for owner in (cv2, getattr(cv2, 'legacy', None)):
        if owner is None:
            continue
        if hasattr(getattr(owner, cls, None), 'create'):
            return getattr(owner, cls).create
        if callable(getattr(owner, f'{cls}_create', None)):
            return getattr(owner, f'{cls}_create')
    raise BaselineUnavailable(f'OpenCV {cv2.__version__} at {cv2.__file__} has no {cls} '
                              f'(it is in opencv-contrib): {INSTALL_HINT}')


def available(name: str) -> bool:
    """Tell whether this environment's OpenCV has the baseline ``name``."""
    try:
        _factory(name)
        return True
    except BaselineUnavailable:
        return False


class OpenCVTracker:
    """
    cv2.TrackerCSRT / TrackerKCF behind the :class:`~mmdff_ros.frame.Tracker` contract.

    OpenCV gives no usable confidence, so ``score`` is 1.0 when it reports the target and 0.0
    (with ``box=None``, state lost) when its update fails. Depth is ignored.
    """

    def __init__(self, name: str):
        if name not in BASELINES:
            raise ValueError(f'unknown baseline {name!r}; choose from {", ".join(BASELINES)}')
        self.name = name
        self._create = _factory(name)
        self._tracker = None

    def reset(self) -> None:
        self._tracker = None

    def initialize(self, frame: Frame, box) -> TrackResult:
        t0 = time.perf_counter()
        x, y, w, h = validate_box(box, frame.width, frame.height)
        self._tracker = self._create()
        self._tracker.init(cv2.cvtColor(frame.color, cv2.COLOR_RGB2BGR),
                           (int(round(x)), int(round(y)), int(round(w)), int(round(h))))
        return TrackResult(box=(x, y, w, h), score=1.0, state=TRACKING,
                           timings={'total': elapsed_ms(t0)})

    def track(self, frame: Frame) -> TrackResult:
        if self._tracker is None:
            raise RuntimeError('track() before initialize(): give the tracker a box first')
        t0 = time.perf_counter()
        ok, rect = self._tracker.update(cv2.cvtColor(frame.color, cv2.COLOR_RGB2BGR))
        timings = {'total': elapsed_ms(t0)}
        box = clip_box(rect, frame.width, frame.height) if ok else None
        if box is None:
            return TrackResult(box=None, score=0.0, state=LOST, timings=timings)
        return TrackResult(box=box, score=1.0, state=TRACKING, timings=timings)
