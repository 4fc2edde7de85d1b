# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""The tracker's one entry point to occlusion handling: ``plan`` then ``judge``, once per frame."""
from __future__ import annotations

from dataclasses import dataclass, replace
import math
from typing import Optional, TYPE_CHECKING

import numpy as np

from .depth import DepthAssessment, TargetDepthModel
from .redetect import Point, ReDetector
from .scale import DepthScale
from .state import Decision, OcclusionStateMachine
from ..frame import box_from_center, Frame, TRACKING
from ..params import Params, params_or_default

if TYPE_CHECKING:  # the C-COT types only annotate here (importing them loads torch)
    from ..ccot.ccot import CCOT, Detection


@dataclass(frozen=True)
class SearchPlan:
    """
    Where ``ccot.detect`` looks this frame.

    scale_factors: multipliers of C-COT's scale (None: C-COT's own scale pyramid); centers:
    sample centres (None: the tracker's position); peaks: response peaks kept per sample.
    """

    scale_factors: Optional[list[float]]
    centers: Optional[list[Point]]
    peaks: int


class OcclusionHandler:
    """
    Depth model + state machine + depth-aided scale + re-detection, behind two calls.

    ``initialize(frame, box, scale)`` on the first frame; then per frame ``plan(frame, ccot)``
    before ``ccot.detect`` and ``judge(frame, detection)`` after it. With ``occlusion.enabled``
    false every frame is TRACKING, reported and trained (paper C-COT); the depth model still runs
    when depth scale is on.
    """

    def __init__(self, params: Optional[Params] = None):
        params = params_or_default(params)
        self.depth_model = TargetDepthModel(params)
        self.machine = OcclusionStateMachine(params)
        self.depth_scale = DepthScale(params)
        self.redetector = ReDetector(params)
        self._configure(params)
        self.reset()

    def update_params(self, params: Params) -> None:
        """Take new settings between frames: each part its own; every state stays."""
        self._configure(params)
        for part in (self.depth_model, self.machine, self.depth_scale, self.redetector):
            part.update_params(params)

    def _configure(self, params: Params) -> None:
        self.enabled = bool(params.occlusion.enabled)
        self.peaks = int(params.occlusion.peaks)
        self.peak_score_ratio = float(params.occlusion.peak_score_ratio)
        self.visible_reach = float(params.occlusion.visible_reach)
        self.hold_score_ratio = float(params.occlusion.hold_score_ratio)

    @property
    def state(self) -> str:
        return self.machine.state

    def reset(self, stamp: float = 0.0) -> None:
        """Forget the target; ``stamp`` (s): when it was last seen (the first frame's)."""
        self._previous_depth: Optional[np.ndarray] = None
        self.depth_model.reset()
        self.machine.reset(stamp)
        self.depth_scale.reset()
        self.redetector.reset(stamp)

    def initialize(self, frame: Frame, box, scale: float = 1.0) -> DepthAssessment:
        """Learn the target's depth in ``box`` of the first frame (C-COT's ``scale``)."""
        self.reset(frame.stamp)
        self.depth_model.begin(frame.stamp)
        self._previous_depth = frame.depth
        return self._seed(frame.depth, box, scale)

    def plan(self, frame: Frame, ccot: CCOT) -> SearchPlan:
        """
        Plan this frame's search.

        Depth-predicted scales, the centre predicted by constant velocity, the enlarged area
        while hidden.
        """
        self.redetector.begin(frame.stamp, ccot.pos)
        self.depth_model.begin(frame.stamp)
        factors = self.depth_scale.search_factors(ccot.scale)
        centers = self.redetector.centers(frame.width, frame.height, ccot.target_size)
        if self.redetector.search_factor > 1.0:   # one scale per tile: the middle one
            factors = [factors[len(factors) // 2]] if factors else [1.0]
        return SearchPlan(scale_factors=factors, centers=centers, peaks=self.peaks)

    def judge(self, frame: Frame, detection: Detection) -> tuple[Detection, Decision]:
        """Choose the candidate among the detection's peaks and decide what to do with it."""
        chosen, assessment = self._rank_by_depth(frame.depth, detection)
        decision = self._decide(frame, chosen, assessment)
        self.redetector.observe(decision, chosen.center, frame.stamp)
        return chosen, decision

    def judge_without_depth(self, frame: Frame, detection: Detection, train: bool = False
                            ) -> tuple[Detection, Decision]:
        """
        Decide on a frame without depth (:func:`~mmdff_ros.frame.has_depth`): colour alone.

        The state machine, the depth model, the depth scale and the still test's previous depth
        stay as they are. A tracked target follows C-COT's best candidate (plain C-COT: without
        depth nothing says the peak is elsewhere) when its score can stand alone (at least
        occlusion.lost_score_ratio x the reference). A weaker peak does not move it; down to
        occlusion.hold_score_ratio x the reference the held box is reported (a frame without
        depth is no evidence that the target left), below it the target is reported absent
        for the frame (no peak at all: it left, or is covered). C-COT is trained (a confident
        score, as on a frame with depth) only when ``train``: features that see depth saw none
        here, and a sample of them teaches the filter an empty depth (real piv2_cam1_seated,
        every third depth frame dropped: 100 -> 62.5 % SR trained, 100 % not). A hidden target
        stays hidden until depth comes back.
        """
        machine = self.machine
        ref = machine.reference_score(float(detection.score))
        rel = float(detection.score) / ref
        tracked = machine.state == TRACKING
        commit = tracked and rel >= machine.lost_score_ratio
        reason = ('no depth: ' + ('tracked on colour alone' if commit else 'score too weak alone')
                  if tracked else 'no depth: target still hidden')
        update = train and commit and rel >= machine.update_score_ratio
        held = tracked and rel >= self.hold_score_ratio
        d = Decision(state=machine.state, report_box=held, commit=commit, update_model=update,
                     redetect=not tracked, search_factor=self.redetector.search_factor,
                     reference_score=ref, reason=reason, depth_scale=self.depth_scale.scale,
                     confirmed=commit)
        self.redetector.observe(d, detection.center, frame.stamp)
        return detection, d

    def _rank_by_depth(self, depth_m: np.ndarray, detection: Detection
                       ) -> tuple[Detection, Optional[DepthAssessment]]:
        """
        Rank the peaks by depth (DS-KCF's multi-peak check).

        The best-scoring candidate whose box shows the target's depth unoccluded, among those
        scoring at least occlusion.peak_score_ratio x the best (a look-alike or occluder may
        hold the highest peak); else the best candidate. No depth model (or occlusion handling
        off): the best candidate, unassessed.
        """
        if not self.enabled or not self.depth_model.has_depth:
            return detection, None
        floor = self.peak_score_ratio * detection.score
        best_assessment = None
        for cand in detection.candidates or [detection]:
            if cand.score < floor:
                break
            assessment = self._assess(depth_m, cand)
            if self.machine.depth_agrees(assessment):
                return cand, assessment
            if cand is detection:
                best_assessment = assessment
        return detection, best_assessment

    def _assess(self, depth_m: np.ndarray, det: Detection) -> DepthAssessment:
        box = box_from_center(det.center, det.size)
        # The depth may have drifted since it was stored: while hidden, and over the frames a
        # busy node skipped (the constant-velocity prediction does not know the acceleration).
        slack = max(self.redetector.slack, self.redetector.depth_slack(self.depth_model.age))
        return self.depth_model.assess(depth_m, box, slack)

    def _decide(self, frame: Frame, det: Detection,
                assessment: Optional[DepthAssessment]) -> Decision:
        """
        Step the state machine on the chosen candidate.

        The depth model and the depth scale then follow the decision.
        """
        a, depth_m = assessment, frame.depth
        if a is None and (self.enabled or self.depth_scale.mode != 'off'):
            a = self._assess(depth_m, det)
        was_hidden = self.machine.state != TRACKING
        if self.enabled:
            unchanged = (0.0 if a is None or self._previous_depth is None else
                         self.depth_model.unchanged_fraction(
                             depth_m, self._previous_depth, box_from_center(det.center, det.size)))
            d = self.machine.step(det.score, a, near=self._near_prediction(depth_m, det),
                                  stamp=frame.stamp, unchanged=unchanged)
        else:
            d = Decision(state=TRACKING, report_box=True, commit=True, update_model=True,
                         redetect=False, search_factor=1.0, reference_score=float(det.score),
                         reason='occlusion handling disabled', confirmed=True)
        if a is not None:
            a = self._learn_depth(depth_m, det, d, a,
                                  resumed=self.enabled and was_hidden and d.state == TRACKING)
        self._previous_depth = depth_m
        return replace(d, depth_scale=self.depth_scale.scale, assessment=a)

    def _near_prediction(self, depth_m: np.ndarray, det: Detection) -> bool:
        """Whether ``det`` lies within visible_reach x the target's side of the prediction."""
        px, py = self.redetector.predicted(depth_m.shape[1], depth_m.shape[0])
        side = math.sqrt(det.size[0] * det.size[1])
        return math.hypot(det.center[0] - px, det.center[1] - py) <= self.visible_reach * side

    def _learn_depth(self, depth_m: np.ndarray, det: Detection, d: Decision,
                     a: DepthAssessment, resumed: bool) -> DepthAssessment:
        """
        Re-seed, adopt or update the depth model as the decision allows.

        Returns the assessment of the box (the new seed's when re-seeded).
        """
        if d.reseed_depth:
            return self._seed(depth_m, box_from_center(det.center, det.size), det.scale)
        if resumed:
            self.depth_model.adopt(a)
            if self.depth_model.has_depth:
                self.depth_scale.observe(self.depth_model.depth)
        elif d.update_model or not self.enabled:
            had_depth = self.depth_model.has_depth
            if self.depth_model.update(a):
                if had_depth:
                    self.depth_scale.observe(self.depth_model.depth)
                else:  # depth appeared only now: reference for the scale is this frame
                    self.depth_scale.set_reference(self.depth_model.depth, det.scale)
        return a

    def _seed(self, depth_m: np.ndarray, box, scale: float) -> DepthAssessment:
        a = self.depth_model.initialize(depth_m, box)
        if self.depth_model.has_depth:
            self.depth_scale.set_reference(self.depth_model.depth, scale)
        return a
