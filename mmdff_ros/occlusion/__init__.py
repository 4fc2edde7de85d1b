# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
RGB-D occlusion handling, depth-aided scale and re-detection (DS-KCF style, beyond the paper).

- :mod:`.depth`: the target's depth model (:class:`TargetDepthModel`, :func:`segment_depth`,
  :class:`DepthAssessment`) and the depth noise model sigma(z) (:func:`depth_noise_std`).
- :mod:`.state`: :class:`OcclusionStateMachine`, TRACKING -> OCCLUDED -> LOST -> TRACKING, and
  its :class:`Decision`.
- :mod:`.scale`: depth-aided scale (:class:`DepthScale`, :func:`depth_scale_factor`).
- :mod:`.redetect`: :class:`ReDetector`, all state of the search while the target is hidden.
- :mod:`.handler`: :class:`OcclusionHandler`, the tracker's façade: ``plan(frame, ccot)`` before
  C-COT's detection and ``judge(frame, detection)`` after it.

docs/design.md (section "Occlusion handling") states the model and its parameters.
"""
from .depth import depth_noise_std, DepthAssessment, DepthClusters, segment_depth, TargetDepthModel
from .handler import OcclusionHandler, SearchPlan
from .redetect import ReDetector
from .scale import depth_scale_factor, DepthScale
from .state import Decision, OcclusionStateMachine

__all__ = ['Decision', 'DepthAssessment', 'DepthClusters', 'DepthScale', 'OcclusionHandler',
           'OcclusionStateMachine', 'ReDetector', 'SearchPlan', 'TargetDepthModel',
           'depth_noise_std', 'depth_scale_factor', 'segment_depth']
