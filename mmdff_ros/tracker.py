# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The MMDFF tracker (ROS-free): ``initialize(frame, box)`` / ``track(frame)`` / ``reset()``.

:class:`MMDFFTracker` implements the :class:`~mmdff_ros.frame.Tracker` contract. One frame
reads like pytracking's ECO ``track``: localise (C-COT's detection with the MMDFF features over
the search the occlusion handler plans: depth-predicted scales, an enlarged tiled area while the
target is hidden), judge (the handler picks the candidate and decides; C-COT commits to it),
report (the box: C-COT's, or blended with the depth segment), update (train C-COT only as the
decision says; a rigid target's segment, which teaches only its colours and rigidity; nothing
reported depends on either, so a caller may publish the result first).
"""
from __future__ import annotations

from dataclasses import replace
from functools import partial
import math
import time
from typing import Any, Callable, Optional

import numpy as np

from .ccot.ccot import CCOT, Detection
from .detector import Evidence
from .features.base import FeatureModel
from .frame import box_borders, box_center, box_from_center, clip_box, elapsed_ms, Frame, \
    has_depth, IDLE, InputError, TRACKING, TrackResult, validate_box, without_depth
from .occlusion import Decision, OcclusionHandler
from .params import applies, check_ranges, ParamError, Params, params_or_default
from .segmentation import ColourModel, DepthSegmenter, estimate_floor, FloorPlane, Rigidity, \
    SupportPlanes


class TrackerError(RuntimeError):
    """The tracker was used out of order (track before initialize)."""


def feature_panel(block) -> np.ndarray:
    """Mean absolute activation of a (C, H, W) fused feature map, as an H x W uint8 image."""
    energy = block.detach().abs().mean(dim=0).float().cpu().numpy()
    hi = float(energy.max())
    return (energy * (255.0 / hi)).astype(np.uint8) if hi > 0 else np.zeros_like(energy, np.uint8)


class MMDFFTracker:
    """
    MMDFF features + C-COT + DS-KCF-style occlusion handling and depth-aided scale.

    ``params``: a :class:`Params` (default: config/tracker.yaml). ``feature_model``: any
    :class:`FeatureModel` (default: the MMDFF four-stream model built from ``params``).
    Set ``debug = True`` to get ``TrackResult.debug`` panels (fused deep features, response).
    New parameters between frames: :meth:`update_params` (:meth:`check_params` checks them).
    """

    def __init__(self, params: Optional[Params] = None,
                 feature_model: Optional[FeatureModel] = None):
        self.params = params_or_default(params)
        self._features = feature_model
        self.occlusion = OcclusionHandler(self.params)
        self.segmenter = (DepthSegmenter(self.params) if self.params.segmentation.enabled
                          else None)
        self.floor_interval = int(self.params.features.hha_gravity_interval)
        self.debug = False
        self.ccot: Optional[CCOT] = None
        self._target_params = self.params  # what the running C-COT was built from
        self._prev: Optional[Frame] = None
        self._shape: Optional[_BoxShape] = None
        self._clean_shape: Optional[_BoxShape] = None
        self._floor: Optional[FloorPlane] = None
        self._colours: Optional[ColourModel] = None
        self._rigidity: Optional[Rigidity] = None
        self._planes: Optional[SupportPlanes] = None   # the last segment's, followed
        self._frames_since_floor = self._frames_since_planes = 0

    @property
    def features(self) -> FeatureModel:
        if self._features is None:  # built on first use: loading weights takes a moment
            from .features.streams import create_feature_model
            self._features = create_feature_model(self.params)
        return self._features

    @property
    def state(self) -> str:
        return IDLE if self.ccot is None else self.occlusion.state

    def check_params(self, params: Params) -> None:
        """
        Raise ValueError, naming the parameter, when ``params`` cannot replace the current ones.

        Restart-only ones (``params.RESTART``: the feature model, ...) must keep their values;
        the others must lie in range and suit every component (their constructors check them).
        """
        now = self.params.flat()
        fixed = [name for name, value in params.flat().items()
                 if applies(name) == 'restart' and value != now.get(name)]
        if fixed:
            raise ParamError(f'{", ".join(fixed)}: read at start-up only (build a new tracker '
                             'to change it)')
        check_ranges(params)
        OcclusionHandler(params)
        if params.segmentation.enabled:
            DepthSegmenter(params)

    def update_params(self, params: Params) -> None:
        """
        Take new parameters between frames (ValueError from :meth:`check_params`: none taken).

        Next-frame ones reach the components now, which keep their state; next-init ones
        (``ccot.*``) take effect at the next initialize: until then the components keep the
        values the running C-COT was built from (the re-detector's tiles follow its search area).
        """
        self.check_params(params)
        self.params = params
        if self.ccot is not None:
            params = params.with_overrides({
                name: value for name, value in self._target_params.flat().items()
                if applies(name) == 'next init'})
        self._configure(params)

    def _configure(self, params: Params) -> None:
        """Give the components ``params``; segmentation switched off forgets its box shape."""
        self.occlusion.update_params(params)
        if not params.segmentation.enabled:
            self.segmenter, self._shape, self._floor, self._colours = None, None, None, None
            self._rigidity = self._planes = None
        elif self.segmenter is None:
            self.segmenter = DepthSegmenter(params)
        else:
            self.segmenter.update_params(params)
            if self._colours is not None and self._colours.bins != self.segmenter.colour_bins:
                self._colours = None   # relearnt in the new bins from the next segment
            elif self._colours is not None:
                self._colours.rate = self.segmenter.colour_rate

    def reset(self) -> None:
        """Forget the target; the next call must be initialize()."""
        self.ccot = None
        self._prev = None
        self._shape = self._clean_shape = None
        self._floor = None
        self._colours = None
        self._rigidity = self._planes = None
        self.occlusion.reset()

    def initialize(self, frame: Frame, box) -> TrackResult:
        """Learn the target in ``box`` (x, y, w, h, colour px, top-left) of ``frame``."""
        t0 = time.perf_counter()
        box = validate_box(box, frame.width, frame.height)
        self.reset()
        self._target_params = self.params
        self._configure(self.params)
        ccot = CCOT(self.params, self.features)
        timings = ccot.initialize(frame, box)
        assessment = self.occlusion.initialize(frame, box, ccot.scale)
        self.ccot, self._prev = ccot, frame
        if self.segmenter is not None:
            t1 = time.perf_counter()
            self._shape = _BoxShape.of(box, ccot)
            self._update_floor(frame, force=True)
            self._learn_first_colours(frame, box, assessment)
            timings['segmentation'] = elapsed_ms(t1)
        timings['total'] = elapsed_ms(t0)
        found = assessment.target_found and math.isfinite(assessment.target_depth)
        return TrackResult(box=box, score=1.0, state=TRACKING,
                           target_depth=assessment.target_depth if found else None,
                           timings=timings, depth=self._has_depth(frame))

    def _learn_first_colours(self, frame: Frame, box, assessment) -> None:
        """Start the colour model from the segment in the initial box (if there is one)."""
        self._colours = self.segmenter.colour_model()
        if math.isfinite(assessment.target_depth):
            segment = self.segmenter.segment(frame.depth, frame.intrinsics, box,
                                             assessment.target_depth, assessment.target_std,
                                             self._floor)
            self.segmenter.learn_colours(self._colours, frame.color, segment)
            self._planes, self._frames_since_planes = segment.planes, 0

    def track(self, frame: Frame,
              early: Optional[Callable[[TrackResult], Any]] = None) -> TrackResult:
        """
        Locate the target in the next frame: localise -> judge -> report -> update.

        ``early(result)`` is called with the frame's result before the updates, which cannot
        change it: a node publishes it then, so the updates (a filter training every
        ``ccot.train_skipping`` frames; a rigid target's segment) add nothing to its latency.
        The returned result is the same, with the updates' timings added.
        """
        self._check_frame(frame)
        t0 = time.perf_counter()
        depth = self._has_depth(frame)
        if not depth:   # no depth evidence: nothing depth-driven moves (judge_without_depth)
            frame = without_depth(frame)
        plan = self.occlusion.plan(frame, self.ccot)
        t1 = time.perf_counter()
        detection = self.ccot.detect(frame, self._prev, plan.scale_factors, plan.centers,
                                     plan.peaks)
        t2 = time.perf_counter()
        if depth:
            chosen, decision = self.occlusion.judge(frame, detection)
        else:
            chosen, decision = self.occlusion.judge_without_depth(
                frame, detection, train=not self._features_see_depth)
        if decision.commit:
            self.ccot.commit(chosen)
        timings = dict(chosen.timings, occlusion=1e3 * (t1 - t0) + elapsed_ms(t2))
        box, learn_segment = self._report(frame, decision, timings, depth)
        result = replace(self._result(box, chosen, decision, timings), depth=depth)
        if early is not None:
            early(replace(result, timings=dict(timings, total=elapsed_ms(t0))))
        if learn_segment is not None:
            t1 = time.perf_counter()
            learn_segment()
            timings['segmentation'] += elapsed_ms(t1)
        if decision.update_model:
            for key, ms in self.ccot.update(frame, self._prev, chosen).items():
                timings[key] = timings.get(key, 0.0) + ms
        self._prev = frame
        timings['total'] = elapsed_ms(t0)
        return result

    def evidence(self, frame: Frame, box) -> Evidence:
        """
        How ``box`` (a detector's, while the target is hidden) agrees with the target; read-only.

        C-COT's score at the box's centre and size (the best peak within half its side of the
        centre), relative to the reference score; the box's metric size (side x its depth: the
        target's cluster where the depth model finds it in the box, else the nearest, so that an
        occluder at the box's edge does not shrink it) relative to the target's (C-COT's side x
        the depth model's depth) and the depth change, NaN when either depth is unknown; the
        time since the target was last seen.
        """
        self._check_frame(frame)
        (cx, cy), side = box_center(box), math.sqrt(box[2] * box[3])
        target_side = math.sqrt(self.ccot.target_size[0] * self.ccot.target_size[1])
        found = self.ccot.detect(frame, self._prev, [side / target_side], [(cx, cy)],
                                 self.occlusion.peaks)
        near = [c.score for c in found.candidates
                if math.hypot(c.center[0] - cx, c.center[1] - cy) <= 0.5 * side]
        score = max(near, default=0.0)
        model = self.occlusion.depth_model
        a = model.assess(frame.depth, box)
        size = change = math.nan
        if a.evidence and model.has_depth:
            z = a.target_depth if a.target_found else a.nearest_depth
            size = side * z / (target_side * model.depth)
            change = z - model.depth
        hidden_s = max(float(frame.stamp) - self.occlusion.redetector.seen_stamp, 0.0)
        return Evidence(score / self.occlusion.machine.reference_score(score), size, change,
                        hidden_s)

    @property
    def _features_see_depth(self) -> bool:
        """Whether the feature model has a depth-fed stream (one without ``modalities``: yes)."""
        modalities = getattr(self.features, 'modalities', ('depth',))
        return bool({'depth', 'correlated'} & set(modalities))

    def _has_depth(self, frame: Frame) -> bool:
        """Whether ``frame`` has depth (occlusion.frame_min_valid_fraction of its pixels)."""
        return has_depth(frame, float(self.params.occlusion.frame_min_valid_fraction))

    def _check_frame(self, frame: Frame) -> None:
        if self.ccot is None:
            raise TrackerError('track() before initialize(): give the tracker a box first')
        if (frame.height, frame.width) != self.ccot.image_size:
            raise InputError(f'frame size {frame.width}x{frame.height} differs from the '
                             f'{self.ccot.image_size[1]}x{self.ccot.image_size[0]} the target was '
                             'initialised on; re-initialise')

    def _report(self, frame: Frame, decision: Decision, timings: dict[str, float],
                depth: bool = True) -> tuple[Optional[tuple[float, float, float, float]],
                                             Optional[Callable[[], Any]]]:
        """
        Return the reported box (None: target absent) and the segmentation left for later.

        The box is the part inside the image; the segmentation left for after the report is a
        rigid target's (None when there is none). The tracker's box: the detection when
        committed, else the held position. With the segmentation, the box of the last report
        carried along by C-COT (position and scale), then blended with the target's depth
        segment when the target is tracked and its depth found (``segmentation.*``; the blend
        falls back to the carried box; without a segment a side carried on the image border
        stays there only within ``segmentation.growth`` of it); C-COT's box while the target is
        occluded or lost, or once it is decided rigid. A non-rigid target's track resumes with
        its last shape from a clean frame (C-COT trained on it), others' from C-COT's box.
        A frame without ``depth`` leaves the floor as it is (and has no segment).
        """
        if self.segmenter is None:
            if not decision.report_box:
                return None, None
            return clip_box(self.ccot.box, frame.width, frame.height), None
        t0 = time.perf_counter()
        learn_segment = None
        started = self._shape is None   # segmentation switched on while tracking
        if depth:
            self._update_floor(frame, force=started)
        if started:
            self._shape = _BoxShape.of(self.ccot.box, self.ccot)
        if decision.state != TRACKING:
            box = self._hidden_box()
        else:
            # a rigid target's segment is searched around the filter's box (no compounding)
            rigid = self._rigidity is not None and self._rigidity.rigid
            segment = decision.report_box and decision.target_depth is not None
            if rigid:
                box = self.ccot.box
                if segment:
                    # its segment teaches only the colours and the rigidity (which a change of
                    # shape revokes from the next frame on): after the report
                    learn_segment = partial(self._segmented, frame, decision, box)
            elif segment:
                box = self._segmented(frame, decision, self._shape.carried(self.ccot))
                if decision.update_model:   # no occluder, confident: the shape to resume
                    self._clean_shape = self._shape
            elif not depth and not (self._rigidity is not None and self._rigidity.rigid is False):
                box = self.ccot.box   # what a frame with depth reports until decided non-rigid
            else:
                # no segment: the filter that moved off a border no longer shows a target cut
                # by it (the shape stays, so the next segment may still reach the border)
                box = self._shape.carried(self.ccot, border_reach=self.segmenter.growth)
        inside = clip_box(box, frame.width, frame.height)
        if inside is None:   # the carried shape left the image: start again from C-COT's box
            self._shape = _BoxShape.of(self.ccot.box, self.ccot)
            inside = clip_box(self.ccot.box, frame.width, frame.height)
        timings['segmentation'] = elapsed_ms(t0)
        return (inside if decision.report_box else None), learn_segment

    def _hidden_box(self):
        """
        Return the box of an occluded or lost target (C-COT's); keep the shape to resume with.

        The shape is stale (an occluder narrowed it). A person resumes with its last unoccluded
        shape: relearnt from C-COT's box (sized on the first frame's head) its segment is cut at
        the neck, frame after frame.
        """
        non_rigid = self._rigidity is not None and self._rigidity.rigid is False
        self._shape = (self._clean_shape if non_rigid and self._clean_shape is not None
                       else _BoxShape.of(self.ccot.box, self.ccot))
        return self.ccot.box

    def _segmented(self, frame: Frame, decision: Decision, box):
        """
        Return the carried ``box`` blended with the target's depth segment; learn its colours.

        The segment is searched around the carried box, else around the last reported box
        (the filter jumped onto a neighbour: its segment is of the surroundings' colours), else
        (the filter jumped back onto the target, or the segment is lost) around C-COT's own
        position with the carried size, which is also the fallback: the reported box never stays
        away from the filter without a segment.
        """
        a = decision.assessment   # the target's depth and std found in C-COT's box
        if self._colours is None:   # segmentation switched on, or new colour bins
            self._colours = self.segmenter.colour_model()
        follow = self._planes_to_follow()
        for box in (box, self._shape.box, self._shape.carried(self.ccot, offset=False)):
            segment = self.segmenter.segment(frame.depth, frame.intrinsics, box,
                                             a.target_depth, a.target_std, self._floor,
                                             color=frame.color, colours=self._colours,
                                             planes=follow)
            if segment.plausible:
                break
        if segment.planes is not None:
            self._planes = segment.planes
        self.segmenter.learn_colours(self._colours, frame.color, segment)
        box = self.segmenter.blend(box, segment)
        self._shape = _BoxShape.of(box, self.ccot)
        if self._rigidity is None:   # segmentation switched on, or new rigidity settings
            self._rigidity = self.segmenter.rigidity()
        if segment.plausible:
            self._rigidity.observe(segment.box, self.ccot.box)
        # Only a non-rigid target reports the segmented box; until decided the search follows it
        return box if self._rigidity.rigid is False else self.ccot.box

    def _planes_to_follow(self) -> Optional[SupportPlanes]:
        """
        Return the support planes this frame's segment follows (None: searched by RANSAC).

        Searched every ``segmentation.plane_refit_interval`` segmented frames and while none
        are known; in between the last segment's are followed (issue 30: RANSAC every frame
        tripled the segmentation's cost).
        """
        self._frames_since_planes += 1
        due = self._frames_since_planes >= self.segmenter.plane_refit_interval
        if self._planes is None or due:
            self._frames_since_planes = 0
            return None
        return self._planes

    def _update_floor(self, frame: Frame, force: bool = False) -> None:
        """
        Estimate the floor plane on the first frame and every hha_gravity_interval frames.

        Gravity is the HHA encoder's estimate of this frame when the feature model has one
        (it was just computed for the depth stream), else estimated here.
        """
        self._frames_since_floor += 1
        due = self.floor_interval > 0 and self._frames_since_floor >= self.floor_interval
        if not (force or due):
            return
        hha = getattr(self.features, 'hha', None)
        gravity = getattr(hha, 'gravity', None)
        self._floor = estimate_floor(frame.depth, frame.intrinsics, self.params, gravity)
        self._frames_since_floor = 0

    def _result(self, box, chosen: Detection, decision: Decision,
                timings: dict[str, float]) -> TrackResult:
        debug = None
        if self.debug:
            debug = {'response': chosen.response}
            if chosen.sample_blocks:
                debug['features'] = feature_panel(chosen.sample_blocks[-1])
        return TrackResult(box=box, score=chosen.score, state=decision.state,
                           target_depth=decision.target_depth, timings=timings, debug=debug,
                           confirmed=decision.confirmed)


class _BoxShape:
    """
    The reported box relative to C-COT's box.

    Its centre offset and size in units of C-COT's scale, so that it moves and scales with the
    filter between segmentations (free aspect).

    A side on the image border stays there: the target is cut by the border (a person entering
    at the bottom edge), its visible extent reaches the border whatever the filter's scale does;
    only the segment moves that side off the border. A report without a segment may bound that
    (``border_reach``): a person who walked back from the right border, the depth of his box
    lost for nine frames, was otherwise carried pinned to it, 72 to 640 px wide
    (people_near_camera seed 18).
    """

    def __init__(self, box, offset, size, border: tuple[bool, bool, bool, bool], image_size):
        self.box = box   # the reported box it was taken from (image coordinates)
        self.offset, self.size, self.border, self.image_size = offset, size, border, image_size

    @classmethod
    def of(cls, box, ccot: CCOT) -> '_BoxShape':
        (bx, by), (px, py), s = box_center(box), ccot.pos, ccot.scale
        height, width = ccot.image_size
        w, h = box[2], box[3]
        return cls(tuple(box), ((bx - px) / s, (by - py) / s), (w / s, h / s),
                   box_borders(box, width, height), (width, height))

    def carried(self, ccot: CCOT, offset: bool = True, border_reach: Optional[float] = None
                ) -> tuple[float, float, float, float]:
        """
        Return the box at C-COT's position and scale (``offset`` False: centred on it).

        ``border_reach``: a side stays on the border only while the carried box's own side lies
        within this fraction of its size of it (None: always).
        """
        (px, py), s = ccot.pos, ccot.scale
        dx, dy = self.offset if offset else (0.0, 0.0)
        x, y, w, h = box_from_center((px + dx * s, py + dy * s),
                                     (self.size[0] * s, self.size[1] * s))
        left, top, right, bottom = self.border
        width, height = self.image_size
        if border_reach is not None:
            left, top = left and x <= border_reach * w, top and y <= border_reach * h
            right = right and width - (x + w) <= border_reach * w
            bottom = bottom and height - (y + h) <= border_reach * h
        x0, y0 = (0.0 if left else x), (0.0 if top else y)
        x1, y1 = (float(width) if right else x + w), (float(height) if bottom else y + h)
        # a box carried past the border it is pinned to keeps a pixel inside the image (its
        # target leaving the view), never a negative size
        x0, y0 = (min(x0, width - 1.0) if right else x0), (min(y0, height - 1.0) if bottom else y0)
        x1, y1 = (max(x1, 1.0) if left else x1), (max(y1, 1.0) if top else y1)
        return x0, y0, x1 - x0, y1 - y0
