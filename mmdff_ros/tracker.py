"""The tracker API (ROS-free): ``initialize(frame, box)`` / ``track(frame)``.

:class:`MMDFFTracker` runs, per frame: the MMDFF feature model inside C-COT's detection
(``mmdff_ros.ccot``), the RGB-D occlusion handler on the candidate box (``mmdff_ros.occlusion``),
then commits and trains C-COT only as the handler decides. Depth-aided scale: the handler's
depth-predicted scale factors replace or narrow C-COT's scale search. While the target is
occluded or lost, detection searches an enlarged area as a batch of tiled samples around the
last position. The node, ``evaluate`` and the tests all use this class through
:func:`create_tracker`.
"""
from __future__ import annotations

import math
import time
from typing import Optional

import numpy as np

from .ccot.ccot import CCOT, Detection
from .features.base import FeatureModel
from .frame import (IDLE, TRACKING, Frame, InputError, TrackResult, clip_box, elapsed_ms,
                    validate_box)
from .occlusion import OcclusionHandler
from .params import Params, load_params


class TrackerError(RuntimeError):
    """The tracker was used out of order (track before initialize)."""


def _box_of(det: Detection) -> tuple[float, float, float, float]:
    (cx, cy), (w, h) = det.center, det.size
    return cx - (w - 1) / 2.0, cy - (h - 1) / 2.0, w, h


def feature_panel(block) -> np.ndarray:
    """Mean absolute activation of a (C, H, W) fused feature map, as an H x W uint8 image."""
    energy = block.detach().abs().mean(dim=0).float().cpu().numpy()
    hi = float(energy.max())
    return (energy * (255.0 / hi)).astype(np.uint8) if hi > 0 else np.zeros_like(energy, np.uint8)


class MMDFFTracker:
    """MMDFF features + C-COT + DS-KCF-style occlusion handling and depth-aided scale.

    ``params``: a :class:`Params` (default: config/tracker.yaml). ``feature_model``: any
    :class:`FeatureModel` (default: the MMDFF four-stream model built from ``params``).
    Set ``debug = True`` to get ``TrackResult.debug`` panels (fused deep features, response).
    """

    def __init__(self, params: Optional[Params] = None,
                 feature_model: Optional[FeatureModel] = None):
        self.params = params if params is not None else load_params()
        self._features = feature_model
        self.occlusion = OcclusionHandler(self.params)
        self.debug = False
        self.ccot: Optional[CCOT] = None
        self._prev: Optional[Frame] = None
        self._search_factor = 1.0
        self._tile_cursor = 0
        self._velocity = (0.0, 0.0)  # px per processed frame, from confident frames
        self._hidden = 0             # frames searched since the target was last confirmed
        self._seen_stamp = 0.0       # stamp (s) of the last frame the target was confirmed on

    @property
    def features(self) -> FeatureModel:
        if self._features is None:  # built on first use: loading weights takes a moment
            from .features.streams import create_feature_model
            self._features = create_feature_model(self.params)
        return self._features

    @property
    def state(self) -> str:
        return IDLE if self.ccot is None else self.occlusion.state

    def reset(self) -> None:
        """Forget the target; the next call must be initialize()."""
        self.ccot = None
        self._prev = None
        self._search_factor = 1.0
        self._tile_cursor = 0
        self._velocity = (0.0, 0.0)
        self._hidden = 0
        self.occlusion.reset()

    def initialize(self, frame: Frame, box) -> TrackResult:
        """Learn the target in ``box`` (x, y, w, h, colour px, top-left) of ``frame``."""
        t0 = time.perf_counter()
        box = validate_box(box, frame.width, frame.height)
        self.reset()
        ccot = CCOT(self.params, self.features)
        timings = ccot.initialize(frame, box)
        assessment = self.occlusion.initialize(frame.depth, box, ccot.scale)
        self.ccot, self._prev, self._seen_stamp = ccot, frame, frame.stamp
        timings['total'] = elapsed_ms(t0)
        depth = assessment.target_depth if assessment.target_found else None
        return TrackResult(box=box, score=1.0, state=TRACKING,
                           target_depth=depth if depth is not None and math.isfinite(depth) else None,
                           timings=timings)

    def track(self, frame: Frame) -> TrackResult:
        """Locate the target in the next frame."""
        if self.ccot is None:
            raise TrackerError('track() before initialize(): give the tracker a box first')
        if (frame.height, frame.width) != self.ccot.image_size:
            raise InputError(f'frame size {frame.width}x{frame.height} differs from the '
                             f'{self.ccot.image_size[1]}x{self.ccot.image_size[0]} the target was '
                             'initialised on; re-initialise')
        t0 = time.perf_counter()
        ccot = self.ccot
        hidden = self.occlusion.state != TRACKING
        self.occlusion.set_hidden_time(frame.stamp - self._seen_stamp if hidden else 0.0)
        factors = self.occlusion.scale_factors(ccot.scale)
        centers = None
        if self._search_factor > 1.0:
            centers = self._search_centers(frame)
            factors = [factors[len(factors) // 2]] if factors else [1.0]  # one scale per tile
        det = ccot.detect(frame, self._prev, factors, centers, self.params.occlusion.peaks)
        det, assessment = self._rank_by_depth(frame, det)
        decision = self.occlusion.step(frame.depth, _box_of(det), det.score, det.scale,
                                       assessment)
        timings = dict(det.timings)
        old = ccot.pos
        if decision.commit:
            ccot.commit(det)
        if decision.update_model:
            a = self.params.redetection.velocity_smoothing
            self._velocity = tuple((1 - a) * v + a * (p - q)
                                   for v, p, q in zip(self._velocity, ccot.pos, old))
            for key, ms in ccot.update(frame, self._prev, det).items():
                timings[key] = timings.get(key, 0.0) + ms
        if decision.redetect:
            self._hidden += 1
        else:
            self._tile_cursor = self._hidden = 0
            self._seen_stamp = frame.stamp
        self._search_factor = decision.search_factor if decision.redetect else 1.0
        self._prev = frame
        timings['total'] = elapsed_ms(t0)
        # not committed: hold the position
        box = clip_box(ccot.box, frame.width, frame.height) if decision.report_box else None
        debug = None
        if self.debug:
            debug = {'response': det.response}
            if det.sample_blocks:
                debug['features'] = feature_panel(det.sample_blocks[-1])
        return TrackResult(box=box, score=det.score, state=decision.state,
                           target_depth=decision.target_depth, timings=timings, debug=debug)

    def _rank_by_depth(self, frame: Frame, det: Detection):
        """DS-KCF's multi-peak check: the best-scoring candidate whose box shows the target's
        depth unoccluded, among those scoring at least occlusion.peak_score_ratio x the best
        (a look-alike or occluder may hold the highest peak); else the best candidate."""
        floor = self.params.occlusion.peak_score_ratio * det.score
        best_assessment = None
        for cand in det.candidates or [det]:
            if cand.score < floor:
                break
            agrees, assessment = self.occlusion.depth_agrees(frame.depth, _box_of(cand))
            if assessment is None:    # no depth model: appearance alone
                return det, None
            if agrees:
                return cand, assessment
            if cand is det:
                best_assessment = assessment
        return det, best_assessment

    def _search_centers(self, frame: Frame) -> list[tuple[float, float]]:
        """The last position, the position the target's last motion predicts, and the next
        tiles (in turn) of the enlarged search area around the prediction."""
        p = self.params.redetection
        last = self.ccot.pos
        steps = min(self._hidden, p.motion_prediction_frames)
        cx = min(max(last[0] + self._velocity[0] * steps, 0.0), frame.width - 1.0)
        cy = min(max(last[1] + self._velocity[1] * steps, 0.0), frame.height - 1.0)
        tiles = self._tiles(frame, cx, cy)
        k = min(p.tiles_per_frame, len(tiles))
        chosen = [tiles[(self._tile_cursor + i) % len(tiles)] for i in range(k)]
        self._tile_cursor = (self._tile_cursor + k) % max(len(tiles), 1)
        return list(dict.fromkeys([last, (cx, cy)] + chosen))

    def _tiles(self, frame: Frame, cx: float, cy: float) -> list[tuple[float, float]]:
        """Tile centres at ``tile_spacing`` x the search-region side covering ``search_factor``
        times the search region around (cx, cy), nearest first, clipped to the image."""
        w, h = self.ccot.target_size
        side = math.sqrt(w * h) * self.params.ccot.search_area_scale
        step = self.params.redetection.tile_spacing * side
        reach = (self._search_factor - 1.0) * side / 2.0
        n = int(reach // step)
        offsets = np.arange(-n, n + 1) * step
        tiles = {(min(max(cx + ox, 0.0), frame.width - 1.0),
                  min(max(cy + oy, 0.0), frame.height - 1.0))
                 for oy in offsets for ox in offsets if ox or oy}
        tiles.discard((cx, cy))
        return sorted(tiles, key=lambda c: ((c[0] - cx) ** 2 + (c[1] - cy) ** 2, c))


def create_tracker(params: Optional[Params] = None, name: str = 'mmdff'):
    """The tracker named ``name`` (mmdff, or the OpenCV peers csrt / kcf for side-by-side runs)."""
    params = params if params is not None else load_params()
    if name == 'mmdff':
        return MMDFFTracker(params)
    from .eval.baselines import create_baseline
    return create_baseline(name, params)
