# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
``~/detections_in``: a detector's vision_msgs/Detection2DArray into ``mmdff_ros.detector``.

Each Detection2D becomes a :class:`~mmdff_ros.detector.Detected`: its bbox (centre and size,
colour pixels, the convention of ``~/detections``) and its best-scoring hypothesis. Unusable
ones (NaN, empty box, no hypothesis) are reported and left out; the rest of the message is used.
vision_msgs is not a wheel: without it the topic is not subscribed (``detections.AVAILABLE``).
"""
from __future__ import annotations

import math
from typing import Any, Callable

from mmdff_ros.detector import Detected, detection_box
from mmdff_ros.frame import InputError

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
