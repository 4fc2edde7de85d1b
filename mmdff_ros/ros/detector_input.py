# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
``~/detections_in``: a detector's vision_msgs/Detection2DArray into ``mmdff_ros.detector``.

Each Detection2D becomes a :class:`~mmdff_ros.detector.Detected`: its bbox (centre and size,
colour pixels, the convention of ``~/detections``) and its best-scoring hypothesis. Unusable
ones (NaN, empty box, no hypothesis) are reported and left out; the rest of the message is used.
vision_msgs is not a wheel: without it the topic is not subscribed (``detections.AVAILABLE``).
:class:`DetectorInput` keeps the sets by stamp and gives each frame its own, with the people
detector's (``detector.source``).
"""
from __future__ import annotations

import math
from typing import Any, Callable, Optional

from mmdff_ros.detector import Detected, detection_box, DetectionBuffer, FrameDetections
from mmdff_ros.frame import Frame, InputError
from mmdff_ros.params import Params
from mmdff_ros.people import PeopleSource
from mmdff_ros.ros import detections
from mmdff_ros.ros.inputs import stamp_ns

DETECTIONS_IN_TOPIC = '~/detections_in'


def detections_from_msg(msg, report: Callable[[str, str, str, str], Any]) -> list[Detected]:
    """Convert a Detection2DArray; each bad detection is reported (``report``) and skipped."""
    out = []
    for i, det in enumerate(msg.detections):
        try:
            if not det.results:
                raise InputError('detection has no hypothesis (class_id, score)')
            best = max(det.results, key=lambda r: r.hypothesis.score)
            score = float(best.hypothesis.score)
            if not math.isfinite(score):
                raise InputError(f'detection score {score} is not finite')
            b = det.bbox
            box = detection_box(b.center.position.x, b.center.position.y, b.size_x, b.size_y)
        except InputError as exc:
            report(DETECTIONS_IN_TOPIC, 'bad_detection', f'detection {i}: {exc}',
                   'detection ignored')
            continue
        out.append(Detected(box, str(best.hypothesis.class_id), score))
    return out


class DetectorInput:
    """
    A frame's detections for ``detector.mode``: the topic's set of its stamp, the people's or both.

    ``params()``: the node's parameters now (``detector.*`` and ``people.*`` are run-time
    parameters); ``report``: ProblemLog.report. Sets arrive on the executor thread and are taken
    on the worker's (``DetectionBuffer`` is thread-safe).
    """

    def __init__(self, params: Callable[[], Params], report: Callable[[str, str, str, str], Any]):
        self._params, self._report = params, report
        self.sets = DetectionBuffer()
        self.people = PeopleSource(params(), report)  # detector.source people / both

    def topics(self) -> list[tuple[Any, str, Callable[[Any], None]]]:
        """List (message type, topic, callback) to subscribe to: none without vision_msgs."""
        if not detections.AVAILABLE:
            return []
        return [(detections.Detection2DArray, DETECTIONS_IN_TOPIC, self.on_detections)]

    def missing(self) -> Optional[str]:
        """Return the warning when detector.mode needs a topic that cannot be read, else None."""
        d = self._params().detector
        if detections.AVAILABLE or d.mode == 'off' or d.source == 'people':
            return None
        return (f'vision_msgs is not installed, so {DETECTIONS_IN_TOPIC} is not subscribed and '
                f'detector.mode {d.mode} does nothing (install ros-jazzy-vision-msgs).')

    @property
    def dropped(self) -> int:
        """Count the sets that came too late for their frame (dropped)."""
        return self.sets.dropped

    def on_detections(self, msg) -> None:
        """Keep a Detection2DArray's set by its stamp, for the frame it belongs to."""
        if self._params().detector.mode != 'off':
            self.sets.add(stamp_ns(msg.header.stamp), detections_from_msg(msg, self._report))

    def frame_detections(self, stamp: int, frame: Frame, state: str
                         ) -> Optional[FrameDetections]:
        """
        Return the detections of the frame stamped ``stamp`` (ns), None when there are none.

        ``state``: the controller's (the people detector runs by it).
        """
        params = self._params()
        d = params.detector
        found = None if d.mode == 'off' else self.sets.take(stamp, d.stamp_tolerance)
        if self.people.params is not params:   # replaced as a whole by a param change
            self.people.update_params(params)
        return self.people.frame_detections(frame, state, found, DETECTIONS_IN_TOPIC)
