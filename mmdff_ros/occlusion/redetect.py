# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Re-detection: every piece of state the tracker needs while the target is hidden.

While OCCLUDED or LOST the search area grows (``occlusion.*_search_factor`` x the search region)
and is tiled by samples at ``redetection.tile_spacing`` x the region side. Each frame searches
the last position, the position the target's last motion predicts, and the next
``tiles_per_frame`` tiles in turn, so the cost per frame stays bounded while the whole area is
covered every few frames. The depth tolerances widen with the time since the target was last
seen (the depth slack): it may have moved in depth while hidden.

While the target is seen, the search centre is the constant-velocity prediction of its position
(``redetection.predict_every_frame``; velocity in px/s from the stamps, so 15, 20 and 30 fps
sources predict alike), with extra samples along the motion when the prediction's uncertainty
(``speed_search_gain`` x the predicted displacement) exceeds a quarter of the search region.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from .state import Decision
from ..params import Params, params_or_default

Point = tuple[float, float]


class ReDetector:
    """
    The hidden-time state of the tracker.

    Search centre, velocity, tiles and tile cursor, hidden frames, last-seen stamp, search
    factor and depth slack. Per frame: :meth:`begin` (before detection), :meth:`centers` (the
    samples to search, None for the tracker's position alone), :meth:`observe` (the state
    machine's decision).
    """

    def __init__(self, params: Optional[Params] = None):
        self.update_params(params_or_default(params))
        self.reset()

    def update_params(self, params: Params) -> None:
        """Take new settings (``redetection.*``, the depth drift) between frames; state stays."""
        p = params.redetection
        self.tile_spacing = float(p.tile_spacing)
        self.tiles_per_frame = int(p.tiles_per_frame)
        self.motion_prediction_frames = int(p.motion_prediction_frames)
        self.velocity_smoothing = float(p.velocity_smoothing)
        self.predict_every_frame = bool(p.predict_every_frame)
        self.speed_search_gain = float(p.speed_search_gain)
        self.speed_search_max = int(p.speed_search_max)
        self.search_area_scale = float(params.ccot.search_area_scale)
        self.depth_drift_speed = float(params.occlusion.depth_drift_speed)
        self.depth_drift_max = float(params.occlusion.depth_drift_max)

    def reset(self, stamp: float = 0.0) -> None:
        """Mark the target confirmed at ``stamp`` (s): nothing hidden, normal search."""
        self.hidden = False            # the last decision asked for re-detection
        self.search_factor = 1.0       # search area relative to the normal one
        self.hidden_frames = 0         # frames searched since the target was last confirmed
        self.seen_stamp = stamp        # stamp (s) of the last frame the target was confirmed on
        self.tile_cursor = 0
        self.velocity = (0.0, 0.0)     # px/s, from trained frames
        self.center: Optional[Point] = None   # the tracker's position this frame was searched at
        self.center_stamp = stamp      # stamp (s) of the frame the tracker's position is from
        self.stamp = stamp             # stamp (s) of the current frame
        self.frame_interval = 0.0      # s between the last two frames (0: not known yet)
        self.slack = 0.0               # m added to every depth tolerance this frame

    def begin(self, stamp: float, center: Point) -> None:
        """Start a new frame at ``stamp``, searched around the tracker's position ``center``."""
        if stamp > self.stamp:        # a repeated or out-of-order stamp keeps the last interval
            self.frame_interval = stamp - self.stamp
        self.stamp = stamp
        self.center = center
        self.slack = self.depth_slack(stamp - self.seen_stamp if self.hidden else 0.0)

    def depth_slack(self, hidden_s: float) -> float:
        """
        Depth tolerance (m) for a target hidden ``hidden_s`` seconds.

        depth_drift_speed x that time, at most depth_drift_max (a walking person or a moving
        hand-held camera changes the target's depth while it is hidden).
        """
        return min(max(hidden_s, 0.0) * self.depth_drift_speed, self.depth_drift_max)

    def _ahead(self) -> float:
        """
        Return the seconds to predict over.

        The time since the tracker's position, at most motion_prediction_frames intervals.
        """
        return min(max(self.stamp - self.center_stamp, 0.0),
                   self.motion_prediction_frames * self.frame_interval)

    def predicted(self, width: int, height: int) -> Point:
        """
        Predict the target centre at this frame by constant velocity (inside the image).

        The tracker's position moved on by the velocity over the time since that position,
        at most ``motion_prediction_frames`` frame intervals ahead.
        """
        ahead = self._ahead()
        last = self.center
        return (min(max(last[0] + self.velocity[0] * ahead, 0.0), width - 1.0),
                min(max(last[1] + self.velocity[1] * ahead, 0.0), height - 1.0))

    def centers(self, width: int, height: int,
                target_size: tuple[float, float]) -> Optional[list[Point]]:
        """
        Return the sample centres of this frame, None for the tracker's position alone.

        While hidden: the last position, the prediction, and the next tiles (in turn) of the
        enlarged search area around the prediction. While seen (``predict_every_frame``): the
        prediction and the speed samples (:meth:`speed_samples`).
        """
        if self.search_factor <= 1.0:
            if not self.predict_every_frame:
                return None
            predicted = self.predicted(width, height)
            centers = [predicted] + self.speed_samples(width, height, target_size, predicted)
            return None if centers == [self.center] else centers
        last = self.center
        cx, cy = self.predicted(width, height)
        tiles = self.tiles(width, height, target_size, (cx, cy))
        k = min(self.tiles_per_frame, len(tiles))
        chosen = [tiles[(self.tile_cursor + i) % len(tiles)] for i in range(k)]
        self.tile_cursor = (self.tile_cursor + k) % max(len(tiles), 1)
        return list(dict.fromkeys([last, (cx, cy)] + chosen))

    def speed_samples(self, width: int, height: int, target_size: tuple[float, float],
                      around: Point) -> list[Point]:
        """
        Return extra centres along the motion, ahead and behind ``around`` in turn.

        Spaced ``tile_spacing`` x the search-region side: one per half spacing of the
        prediction's uncertainty (speed_search_gain x the predicted displacement), at most
        speed_search_max.
        """
        vx, vy = self.velocity
        speed = math.hypot(vx, vy)
        if speed == 0.0 or self.speed_search_max <= 0:
            return []
        uncertainty = self.speed_search_gain * speed * self._ahead()
        step = self.tile_spacing * math.sqrt(target_size[0] * target_size[1]) \
            * self.search_area_scale
        n = min(int(2.0 * uncertainty / step), self.speed_search_max)
        ux, uy = vx / speed, vy / speed
        out = []
        for i in range(n):
            k = (i // 2 + 1) * (1 if i % 2 == 0 else -1)
            out.append((min(max(around[0] + k * step * ux, 0.0), width - 1.0),
                        min(max(around[1] + k * step * uy, 0.0), height - 1.0)))
        return [c for c in dict.fromkeys(out) if c != around]

    def tiles(self, width: int, height: int, target_size: tuple[float, float],
              around: Point) -> list[Point]:
        """
        Tile centres of the enlarged search area around ``around``, nearest first.

        Spaced ``tile_spacing`` x the search-region side, covering ``search_factor`` times the
        search region, clipped to the image.
        """
        cx, cy = around
        w, h = target_size
        side = math.sqrt(w * h) * self.search_area_scale
        step = self.tile_spacing * side
        reach = (self.search_factor - 1.0) * side / 2.0
        n = int(reach // step)
        offsets = np.arange(-n, n + 1) * step
        tiles = {(min(max(cx + ox, 0.0), width - 1.0), min(max(cy + oy, 0.0), height - 1.0))
                 for oy in offsets for ox in offsets if ox or oy}
        tiles.discard((cx, cy))
        return sorted(tiles, key=lambda c: ((c[0] - cx) ** 2 + (c[1] - cy) ** 2, c))

    def observe(self, decision: Decision, chosen: Point, stamp: float) -> None:
        """Take the decision on this frame's candidate at ``chosen`` (its centre)."""
        dt = stamp - self.center_stamp
        if decision.update_model and dt > 0:   # trained implies committed: it moved to ``chosen``
            a = self.velocity_smoothing
            self.velocity = tuple((1 - a) * v + a * (float(p) - q) / dt
                                  for v, p, q in zip(self.velocity, chosen, self.center))
        if decision.commit:
            self.center_stamp = stamp
        if decision.redetect:
            self.hidden_frames += 1
        else:
            self.tile_cursor = self.hidden_frames = 0
            self.seen_stamp = stamp
        self.hidden = decision.redetect
        self.search_factor = decision.search_factor if decision.redetect else 1.0
