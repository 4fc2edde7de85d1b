# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The contract between the feature model and C-COT (ROS-free).

A *region* is a square sample ``(cx, cy, side)`` in colour-image pixels: centre (cx, cy) in
0-based pixel coordinates (pixel i spans [i - 0.5, i + 0.5]) and side length ``side``. Output pixel
u of an n-pixel sample (0-based) sees image coordinate ``cx + (u - (n - 1) / 2) * side / n``;
borders are replicated.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Protocol, Sequence

import torch

from ..frame import Frame

Region = tuple[float, float, float]


@dataclass
class FeatureSample:
    """
    Feature blocks of a batch of regions.

    blocks: one tensor per block, finest stride first, each (S, C_b, H_b, W_b) float32 on the
    model's device, S = number of regions (same order). timings: milliseconds per stage (flow,
    hha, streams, fusion) for this call.
    """

    blocks: list[torch.Tensor]
    timings: dict[str, float] = field(default_factory=dict)


class FeatureModel(Protocol):
    """What C-COT needs from a feature extractor."""

    strides: tuple[int, ...]   # per block, finest first (C-COT's block 1 must be the finest)
    channels: tuple[int, ...]  # per block
    device: torch.device

    def map_sizes(self, input_size: int) -> list[tuple[int, int]]:
        """(H, W) of each block's map for a square input of ``input_size`` pixels."""

    def extract(self, frame: Frame, prev_frame: Optional[Frame], regions: Sequence[Region],
                input_size: int) -> FeatureSample:
        """Features of each region, resampled to input_size x input_size network input."""

    def reset(self) -> None:
        """Forget per-sequence state (gravity estimate, cached buffers)."""
