# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The pairing of frames with camera_info: the latest valid camera model, and the wait for the first.

A pair needs a camera model to become a Frame. Pairs formed before the first valid camera_info
wait for it up to ``camera_info_wait`` s (realsense2_camera publishes each frame's camera_info
after its images), then are dropped and reported; when it comes they are handed to the worker
in order (the first one may be the initial box's frame). Afterwards each pair goes to the
worker at once, with the latest valid camera_info; an invalid one is reported and ignored.
"""
from __future__ import annotations

from collections import deque
import time
from typing import Any, Callable, Optional

from mmdff_ros.ros.image_conversion import ImageConversionError
from mmdff_ros.ros.inputs import CameraModel, Pair, Report
from mmdff_ros.ros.topics import INFO_TOPIC

CHECK_PERIOD = 0.05  # s between looks at the pairs waiting for the first camera_info


class CameraInfoWait:
    """
    The latest valid camera model (``camera``) and the pairs waiting for the first one.

    ``worker``: a ``NewestWorker`` (``offer``, ``catch_up``). ``wait_s()``: camera_info_wait
    now (a run-time parameter). ``start_timer(period, callback)`` / ``stop_timer(timer)``: a
    steady-clock timer that calls :meth:`expire` while pairs wait. ``info_topic``: camera_info's
    resolved name, for the report. ``clock``: seconds, the clock of ``Pair.synced_at``.
    """

    def __init__(self, worker: Any, report: Report, wait_s: Callable[[], float],
                 start_timer: Callable[[float, Callable[[], None]], Any],
                 stop_timer: Callable[[Any], None], info_topic: str,
                 clock: Callable[[], float] = time.perf_counter):
        self.camera: Optional[CameraModel] = None  # latest valid camera_info
        self._worker, self._report, self._wait_s = worker, report, wait_s
        self._start_timer, self._stop_timer = start_timer, stop_timer
        self._info_topic, self._clock = info_topic, clock
        self._waiting: deque[Pair] = deque()  # oldest first; only the executor thread uses it
        self._timer = None

    @property
    def waiting(self) -> int:
        """Tell how many pairs wait for the first valid camera_info."""
        return len(self._waiting)

    def on_camera_info(self, msg) -> None:
        """Keep a valid CameraInfo; hand over the pairs that waited for it, in order."""
        try:
            self.camera = CameraModel.from_msg(msg)
        except ImageConversionError as exc:
            self._report(INFO_TOPIC, exc.problem, str(exc),
                         'message ignored (the last valid camera_info stays in use)')
            return
        if not self._waiting:
            return  # (catch_up below would end the worker's catch-up after an initialisation)
        self._worker.catch_up(len(self._waiting))  # in order: the first one may be the
        while self._waiting:                        # initial box's frame
            self._worker.offer(self._waiting.popleft())
        self.expire()  # stops the timer

    def offer(self, pair: Pair, first: bool = False) -> None:
        """
        Hand ``pair`` to the worker, or keep it until the first valid camera_info.

        ``first``: the initial box's frame, taken before the pairs that come behind it (a busy
        or late worker).
        """
        if self.camera is not None:
            if first:
                self._worker.catch_up(1)
            self._worker.offer(pair)
            return
        self._waiting.append(pair)
        if self._timer is None:
            self._timer = self._start_timer(CHECK_PERIOD, self.expire)

    def expire(self) -> None:
        """Drop the pairs that waited camera_info_wait s for a camera_info in vain."""
        wait = self._wait_s()
        while self._waiting and self._clock() - self._waiting[0].synced_at >= wait:
            self._waiting.popleft()
            self._report(INFO_TOPIC, 'missing', f'no valid camera_info within {wait:g} s '
                         "of the frame (is the driver's camera_info remapped to "
                         f'{self._info_topic}?)', 'frame dropped')
        if not self._waiting and self._timer is not None:
            self._stop_timer(self._timer)
            self._timer = None
