# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The target's colours against its surroundings' (ROS-free).

After CSR-DCF (Lukezic et al. CVPR 2017): :class:`ColourModel` keeps the two histograms;
:func:`trim_by_colour` trims off a touching region (at the target's depth) of the
surroundings' colours.
"""
from __future__ import annotations

from typing import Optional

import cv2
import numpy as np


class ColourModel:
    """
    CSR-DCF's colour histograms of the target (its segments) and of its surroundings.

    RGB quantised to ``bins`` levels per channel; each histogram is a running average with
    weight ``rate`` for the newest frame. :meth:`likelihood` is the back-projection
    P(target | colour) = h_fg / (h_fg + h_bg) (equal priors; 0.5 for a colour neither has seen).
    """

    def __init__(self, bins: int, rate: float):
        self.bins, self.rate = int(bins), float(rate)
        self.fg: Optional[np.ndarray] = None
        self.bg: Optional[np.ndarray] = None
        self._table: Optional[np.ndarray] = None   # P(target | bin), updated by learn

    def index(self, rgb: np.ndarray) -> np.ndarray:
        """Return the histogram bin of each pixel of an ... x 3 uint8 array."""
        q = ((rgb.astype(np.uint16) * self.bins) >> 8).astype(np.int32)
        return (q[..., 0] * self.bins + q[..., 1]) * self.bins + q[..., 2]

    def likelihood(self, rgb: np.ndarray) -> Optional[np.ndarray]:
        """Return P(target | colour) per pixel (float32), None before anything was learnt."""
        return None if self._table is None else self._table[self.index(rgb)]

    def learn(self, rgb: np.ndarray, mask: np.ndarray) -> None:
        """Learn the colours of ``mask`` (target) and of the rest of ``rgb`` beyond its rim."""
        idx = self.index(rgb)
        rim = cv2.dilate(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
        n = self.bins ** 3
        fg = np.bincount(idx[mask], minlength=n).astype(np.float64)
        bg = np.bincount(idx[~rim], minlength=n).astype(np.float64)
        if fg.sum() == 0 or bg.sum() == 0:
            return
        fg, bg = fg / fg.sum(), bg / bg.sum()
        if self.fg is None:
            self.fg, self.bg = fg, bg
        else:
            self.fg = (1 - self.rate) * self.fg + self.rate * fg
            self.bg = (1 - self.rate) * self.bg + self.rate * bg
        total = self.fg + self.bg
        self._table = np.where(total > 0, self.fg / np.maximum(total, 1e-12),
                               0.5).astype(np.float32)


def trim_by_colour(mask: np.ndarray, likelihood: np.ndarray, axis: int,
                   threshold: float) -> bool:
    """
    Keep (in place) the run of columns (axis 1) / rows (0) of ``mask`` most of the target's colour.

    Each line scores the sum over its mask cells of (likelihood - threshold); the kept run is the
    one of largest total score, the lines beyond it (another region's colours) are cleared.
    Nothing is cleared when no line scores above 0 (the colours tell nothing). Returns True if
    it cleared mask cells.
    """
    score = np.where(mask, likelihood - np.float32(threshold), 0).sum(axis=1 - axis)
    run = np.concatenate(([0.0], np.cumsum(score, dtype=np.float64)))
    lowest = np.minimum.accumulate(run)
    end = int(np.argmax(run[1:] - lowest[:-1]))          # the run ends at line ``end``
    if run[end + 1] - lowest[end] <= 0:
        return False
    start = int(np.argmin(run[:end + 1]))               # ... and starts at line ``start``
    sl = [slice(None), slice(None)]
    trimmed = False
    for part in (slice(0, start), slice(end + 1, None)):
        sl[axis] = part
        trimmed |= bool(mask[tuple(sl)].any())
        mask[tuple(sl)] = False
    return trimmed
