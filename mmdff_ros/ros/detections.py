# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
vision_msgs/Detection2DArray for the tracked target (the node's ``~/detections``).

One message per processed frame, with the colour image's header: one ``Detection2D`` while the
target is reported, an empty ``detections`` list while it is absent (occluded or lost) or not
initialised. Fields (vision_msgs 4.1.1):

- ``bbox``: centre and size in colour-image pixels, in the coordinates of ``~/bbox`` and
  ``initial_bbox`` (pixel i spans [i, i + 1), so a box [x, y, w, h] has its centre at
  (x + w / 2, y + h / 2)); ``theta`` 0.
- ``id``: the track id, the same on every frame of one target and new after each
  (re-)initialisation; see :class:`DetectionBuilder`.
- ``results[0].hypothesis``: ``class_id`` 'target' (the tracker is class-agnostic; the
  detection's class when the track started on, or was re-acquired on, a detector's) and
  ``score`` = :func:`hypothesis_score` of the C-COT score.
- ``results[0].pose.pose.position``: the 3-D target point in the colour optical frame (metres)
  when its depth is known, NaN otherwise (REP 117's "no measurement"); orientation identity,
  covariance 0 (not estimated).

vision_msgs is not a wheel: :data:`AVAILABLE` says whether it can be imported here.
"""
from __future__ import annotations

import math
from typing import Optional

try:
    from vision_msgs.msg import Detection2D, Detection2DArray, ObjectHypothesisWithPose
    AVAILABLE = True
except ImportError:
    AVAILABLE = False

CLASS_ID = 'target'


def hypothesis_score(ccot_score: float) -> float:
    """
    C-COT score -> [0, 1]: the peak of the response clipped to [0, 1].

    C-COT regresses the response to a Gaussian label that peaks at 1 at the target (paper
    eq. 7), so the peak is already on a confidence scale: 1 = the response matches the training
    label, 0 or less = no evidence. ``initialize`` reports 1. Non-finite scores give 0.
    """
    score = float(ccot_score)
    if not math.isfinite(score):
        return 0.0
    return min(max(score, 0.0), 1.0)


class DetectionBuilder:
    """
    Builds the Detection2DArray of each frame and keeps the track id.

    Call :meth:`new_target` at each initialisation (the id changes), :meth:`build` per frame.
    Ids are decimal strings counting from 1 within the node's lifetime.
    """

    def __init__(self):
        if not AVAILABLE:
            raise ImportError('vision_msgs is not installed (ros-jazzy-vision-msgs)')
        self._count = 0
        self.class_id = CLASS_ID  # the hypothesis' class_id (a detection's class, see above)

    @property
    def track_id(self) -> Optional[str]:
        """Return the current target's id, None before the first initialisation."""
        return str(self._count) if self._count else None

    def new_target(self, class_id: Optional[str] = None) -> str:
        """Start a new track (after an initialisation) of ``class_id``; returns its id."""
        self._count += 1
        self.class_id = class_id or CLASS_ID
        return self.track_id

    def build(self, header, box, score: float, point=None) -> 'Detection2DArray':
        """
        Build the message of one frame.

        ``header``: the colour image's std_msgs/Header. ``box``: (x, y, w, h) pixels, or None
        when the target is absent (empty array). ``score``: the C-COT score. ``point``: the 3-D
        target point (anything with x, y, z, e.g. geometry_msgs/Point) or None when unknown.
        """
        msg = Detection2DArray(header=header)
        if box is None:
            return msg
        if self.track_id is None:
            raise ValueError('DetectionBuilder.build with a box before new_target()')
        x, y, w, h = (float(v) for v in box)
        det = Detection2D(header=header, id=self.track_id)
        det.bbox.center.position.x = x + w / 2.0
        det.bbox.center.position.y = y + h / 2.0
        det.bbox.size_x, det.bbox.size_y = w, h
        hyp = ObjectHypothesisWithPose()
        hyp.hypothesis.class_id = self.class_id
        hyp.hypothesis.score = hypothesis_score(score)
        position = hyp.pose.pose.position
        if point is None:
            position.x = position.y = position.z = math.nan
        else:
            position.x, position.y, position.z = float(point.x), float(point.y), float(point.z)
        det.results.append(hyp)
        msg.detections.append(det)
        return msg
