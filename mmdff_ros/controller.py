# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The tracking controller (ROS-free): what happens to each frame, for every front end.

The node, the demo (through the node) and ``evaluate`` drive frames through one
:class:`TrackingController`. Commands (reset, initialise on a box) may come from any thread at
any time and apply to the next frame :meth:`TrackingController.step` is given; per frame the
controller decides: reset if asked, initialise if a box is pending, else track, or stay idle
(no target). A command bumps the epoch: a result computed while a newer command arrived is
discarded, since the command already made it obsolete. It also gives the 3-D target point.

New parameters (:meth:`TrackingController.update_params`, e.g. from ``ros2 param set``) are
checked at once by the tracker's ``check_params`` and handed to its ``update_params`` between two
frames (a tracker without ``update_params`` keeps the parameters it was built with).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
import inspect
import math
import threading
import time
from typing import Any, Callable, Optional
import warnings

import numpy as np

from .association import TargetMotion
from .detector import FrameDetections
from .frame import box_borders, Frame, IDLE, InputError, Intrinsics, LOST, OCCLUDED, TRACKING, \
    TrackResult, validate_box
from .params import Params

# report(source, kind, detail, action): ProblemLog.report's signature
Report = Callable[[str, str, str, str], Any]


def _warn(source: str, kind: str, detail: str, action: str) -> None:
    warnings.warn(f'{source}: {detail}; {action}', stacklevel=3)


def median_depth(depth: np.ndarray, box) -> Optional[float]:
    """Median of the valid (finite) depth inside box (x, y, w, h); None when none is valid."""
    x, y, w, h = box
    crop = depth[max(int(y), 0):max(int(math.ceil(y + h)), 0),
                 max(int(x), 0):max(int(math.ceil(x + w)), 0)]
    valid = crop[np.isfinite(crop)]
    return float(np.median(valid)) if valid.size else None


def target_point(box, depth_m: float, intrinsics: Intrinsics) -> tuple[float, float, float]:
    """
    Back-project the box centre at ``depth_m`` into the colour optical frame (x, y, z metres).

    Pixel i spans [i, i+1) in box coordinates and has its centre at i in the camera model (the
    OpenCV/ROS convention of K), hence the 0.5 shift.
    """
    x, y, w, h = box
    return tuple(float(c) for c in intrinsics.back_project(x + w / 2.0 - 0.5, y + h / 2.0 - 0.5,
                                                           depth_m))


def box_point(frame: Frame, box) -> Optional[tuple[float, float, float]]:
    """
    Return the 3-D point of a box's central half (its median valid depth); None without depth.

    The central half of a person's or an object's box is mostly the target, its border mostly
    background.
    """
    x, y, w, h = box
    depth = median_depth(frame.depth, (x + w / 4, y + h / 4, w / 2, h / 2))
    return None if depth is None else target_point(box, depth, frame.intrinsics)


@dataclass
class Step:
    """The outcome of one frame: the tracker's result and what follows from it."""

    frame: Frame
    result: TrackResult
    tracker_ms: float  # initialise / track call, in milliseconds
    initialized: bool = False  # this frame (re-)initialised the target
    reacquired: bool = False  # ... on a detection of the same, hidden target (the track goes on)
    label: Optional[str] = None  # the class of the detection it (re-)started on

    @cached_property
    def target_depth(self) -> Optional[float]:
        """
        Return the tracker's target depth, else the median valid depth in the box (m); None.

        None unless the target is confirmed where the box is (TRACKING, ``result.confirmed``)
        and the frame has depth: a box held on the background, or an occluded target, gives
        no point (no stale TF frame).
        """
        r = self.result
        if r.box is None or r.state != TRACKING or not r.confirmed or not r.depth:
            return None
        depth = r.target_depth
        if depth is not None and math.isfinite(depth):
            return float(depth)
        return median_depth(self.frame.depth, self.result.box)

    @cached_property
    def target(self) -> Optional[tuple[float, float, float]]:
        """Return the 3-D target point (colour optical frame, m); None while it is absent."""
        depth = self.target_depth
        if depth is None:
            return None
        return target_point(self.result.box, depth, self.frame.intrinsics)


@dataclass
class _Request:

    box: Any
    source: str
    checked: Optional[tuple[float, float, float, float]] = None
    checked_for: Optional[tuple[int, int]] = None  # image size the box was validated against


class TrackingController:
    """
    Reset / initialise / track / idle for one tracker, with stale-result discarding.

    ``tracker``: initialize(frame, box) / track(frame) / reset() -> TrackResult, a ``debug``
    attribute it may read, optionally check_params(params) / update_params(params).
    ``report(source, kind, detail, action)``: bad requests and frames the tracker rejects
    (default: a warning). ``info``: one line per accepted initialisation.
    Thread-safe: commands from any thread, :meth:`step` from one worker.
    """

    def __init__(self, tracker, report: Optional[Report] = None,
                 info: Optional[Callable[[str], Any]] = None):
        self.tracker = tracker
        self.report = report or _warn
        self.info = info or (lambda line: None)
        self.state = IDLE
        self.discarded = 0  # results dropped because a newer command arrived meanwhile
        self._lock = threading.Lock()
        self._reset = False
        self._request: Optional[_Request] = None
        self._epoch = 0
        self._image_size: Optional[tuple[int, int]] = None  # (width, height) of the last frame
        self._params: Optional[Params] = None  # new parameters, not given to the tracker yet
        self.motion = TargetMotion()  # the target's confirmed 3-D points (detector assist)
        self._started = (1.0, 1.0, 1.0, 1.0)  # the box the target was last started on
        track = getattr(tracker, 'track', None)   # does it publish before its model update?
        self._early = track is not None and 'early' in inspect.signature(track).parameters

    # ------------------------------------------------------------------ commands
    def request_init(self, box, source: str) -> bool:
        """
        (Re-)initialise on ``box`` (x, y, w, h) at the next frame; False if rejected now.

        The box is checked at once when the image size is known, else on the next frame.
        ``box`` may be a function ``frame -> (box, how)`` that finds it in the next frame
        (click to track); its InputError refuses the request with the reason.
        """
        request = _Request(box, source)
        size = self._image_size
        if size is not None and not callable(box) and not self._check(request, size):
            return False
        self._command(reset=False, request=request)
        return True

    def request_reset(self, box=None, source: str = '') -> None:
        """Forget the target at the next frame; then initialise on ``box`` if one is given."""
        self._command(reset=True, request=None if box is None else _Request(box, source))

    def update_params(self, params: Params) -> None:
        """
        Give the tracker ``params`` before the next frame (any thread).

        Raises ValueError at once when the tracker's ``check_params`` refuses them.
        """
        check = getattr(self.tracker, 'check_params', None)
        if check is not None:
            check(params)
        with self._lock:
            self._params = params

    def _command(self, reset: bool, request: Optional[_Request]) -> None:
        with self._lock:
            if reset:
                self._reset = True
                self._request = None
            if request is not None:
                self._request = request
            self._epoch += 1

    def _check(self, request: _Request, size: tuple[int, int]) -> bool:
        """Validate the request's box once per image size; report and False if it is bad."""
        if request.checked_for != size:
            try:
                request.checked = validate_box(request.box, *size)
            except InputError as exc:
                self.report(request.source, 'bad_box', str(exc), 'request rejected')
                return False
            request.checked_for = size
        return True

    # ------------------------------------------------------------------ frames
    def step(self, frame: Frame, debug: bool = False,
             detections: Optional[FrameDetections] = None,
             publish: Optional[Callable[[Step], Any]] = None) -> Optional[Step]:
        """
        Process one frame; None when it gives no output (rejected, or made stale).

        ``detections``: a detector's for this frame (``detector.mode``): with no target and no
        request, it may start one; in mode assist, re-acquire the target (hidden, or away from
        the tracked box). ``publish(step)``: once per frame with output, when its result is
        known: before the model update if ``track`` takes an ``early`` callback (and no
        detection of mode assist may still move the target), else with the returned step. Its
        ``tracker_ms`` is the time until then; the returned step's is the whole call.
        """
        with self._lock:
            reset, self._reset = self._reset, False
            request, self._request = self._request, None
            epoch = self._epoch
            params, self._params = self._params, None
        update = getattr(self.tracker, 'update_params', None)
        if params is not None and update is not None:
            update(params)
        self._image_size = (frame.width, frame.height)
        if reset:
            self.tracker.reset()
            self.motion.reset()
            self.state = IDLE
        self.tracker.debug = debug
        started = time.perf_counter()
        label = None
        if request is None and self.state == IDLE and detections is not None:
            chosen = detections.initial(frame)
            if chosen is not None:
                request, label = _Request(chosen.box, detections.source), chosen.class_id
                self.info(f'{detections.source}: starting on {chosen.describe()}')
        result = self._initialize(frame, request) if request is not None else None
        initialized = result is not None
        published: list[Step] = []

        def early(result: TrackResult) -> None:
            if detections is not None and detections.p.mode == 'assist':
                return   # a detection may re-acquire it: published with the final result
            if not self._stale(epoch, count=False):
                published.append(Step(frame, result, (time.perf_counter() - started) * 1e3))
                publish(published[0])
        if result is None:
            result = self._track(frame, early if publish is not None else None)
            if result is None:
                return None
        reacquired = detections is not None and not initialized and \
            self._reacquire(frame, detections, result)
        if reacquired:
            (result, label), initialized = reacquired, True
        tracker_ms = (time.perf_counter() - started) * 1e3
        if not published and self._stale(epoch):
            return None
        self.state = result.state
        step = Step(frame, result, tracker_ms, initialized, bool(reacquired), label)
        if publish is not None and not published:
            publish(step)
        return step

    def _track(self, frame: Frame,
               early: Optional[Callable[[TrackResult], Any]]) -> Optional[TrackResult]:
        """Return the tracker's result (``early``: for a tracker that takes it); None: rejected."""
        if self.state == IDLE:
            return TrackResult(box=None, score=0.0, state=IDLE)
        try:
            if early is not None and self._early:
                return self.tracker.track(frame, early=early)
            return self.tracker.track(frame)
        except InputError as exc:
            self.report('tracker', 'input_error', str(exc), 'frame dropped')
            return None

    def _stale(self, epoch: int, count: bool = True) -> bool:
        """Whether a reset/init arrived since ``epoch`` (the result is obsolete; counted)."""
        with self._lock:
            stale = self._epoch != epoch
        if stale and count:
            self.discarded += 1
        return stale

    def _reacquire(self, frame: Frame, detections: FrameDetections, result: TrackResult):
        """
        Re-initialise on a detection of the target: (result, class) or None.

        While the target is hidden, a detection that agrees with its appearance, size and depth
        (its depth model is the target's); while it is tracked, a detection away from the
        tracked box where the target's motion predicts it, one of another size overlapping it,
        or a detected person a partial view lies in (``FrameDetections.associate``).
        """
        evidence = getattr(self.tracker, 'evidence', None)
        if result.state in (OCCLUDED, LOST):
            found = detections.reacquire(evidence, frame) if evidence is not None else None
        else:
            found = detections.associate(
                frame, result.box, self.motion, lambda box: box_point(frame, box),
                None if evidence is None else lambda box: evidence(frame, box),
                started_cut=any(box_borders(self._started, frame.width, frame.height)))
        if found is None:
            return None
        chosen, why = found
        try:
            result = self.tracker.initialize(frame, chosen.box)
        except InputError as exc:
            self.report(detections.source, 'rejected_by_tracker', str(exc), 'target still hidden')
            return None
        self.motion.confirm(frame.stamp, box_point(frame, chosen.box), detected=True)
        self._started = chosen.box
        self.info(f'{detections.source}: re-acquired the target on {why}')
        return result, chosen.class_id

    def _initialize(self, frame: Frame, request: _Request) -> Optional[TrackResult]:
        if callable(request.box):
            try:
                request.box, how = request.box(frame)
            except InputError as exc:
                self.report(request.source, 'refused', str(exc), 'request ignored')
                return None
            self.info(f'{request.source}: {how}')
        if not self._check(request, (frame.width, frame.height)):
            return None
        try:
            result = self.tracker.initialize(frame, request.checked)
        except InputError as exc:  # e.g. nothing trackable in the box
            self.report(request.source, 'rejected_by_tracker', str(exc),
                        'request rejected; waiting for a new box')
            self.tracker.reset()
            self.state = IDLE
            return None
        self.motion.reset()
        self.motion.confirm(frame.stamp, box_point(frame, request.checked))
        self._started = request.checked
        self.info(f'{request.source}: tracking from box {list(request.box)}')
        return result
