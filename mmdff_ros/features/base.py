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

import numpy as np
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


def inside_image(regions: Sequence[Region], cells: tuple[int, int],
                 image_size: tuple[int, int]) -> torch.Tensor:
    """
    Return which cells of an H x W feature map over each region are centred inside the image.

    Cell (i, j) of ``cells`` = (H, W) is centred on the image point (cx + ((j + 0.5) / W - 0.5)
    side, cy + ((i + 0.5) / H - 0.5) side): inside when within the pixels' area, [-0.5, width -
    0.5) x [-0.5, height - 0.5) for ``image_size`` = (height, width). A float (S, 1, H, W)
    tensor of 1 (inside) and 0.
    """
    h, w = (int(v) for v in cells)
    height, width = image_size
    out = np.zeros((len(regions), 1, h, w), np.float32)
    for k, (cx, cy, side) in enumerate(regions):
        xs = cx + ((np.arange(w) + 0.5) / w - 0.5) * side
        ys = cy + ((np.arange(h) + 0.5) / h - 0.5) * side
        out[k, 0] = (((ys >= -0.5) & (ys < height - 0.5))[:, None]
                     & ((xs >= -0.5) & (xs < width - 0.5))[None, :])
    return torch.from_numpy(out)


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
