# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Per-position softmax fusion of the modality feature maps (paper eq. 1-2).

No learned parameters: at every position i (and channel) the fused value is the
softmax-weighted sum of the J modalities' values p_i^j.
"""
from __future__ import annotations

from typing import Sequence

import torch


def fuse(maps: Sequence[torch.Tensor] | torch.Tensor) -> torch.Tensor:
    """
    Fuse J same-shaped maps (a sequence, or a tensor stacked on dim 0) into one.

    Numerically stable for any magnitude (torch.softmax subtracts the max); J = 1 is the identity.
    """
    stacked = maps if isinstance(maps, torch.Tensor) else torch.stack(list(maps))
    if stacked.shape[0] == 1:
        return stacked[0]
    weights = torch.softmax(stacked, dim=0)   # eq. (2): w_i^j = exp(p_i^j) / sum_k exp(p_i^k)
    return (weights * stacked).sum(dim=0)     # eq. (1): P_i = sum_j w_i^j p_i^j
