# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""Gaussian label function in the Fourier domain (paper eq. 7)."""
from __future__ import annotations

import math

import torch

from .fourier import frequencies


def gaussian_label(output_sz: int, sigma: float, filter_sizes: list[int],
                   device=None) -> list[torch.Tensor]:
    """
    Half-spectrum label of each block, (odd N_b, N_b // 2 + 1) complex64.

    eq. (7) with u_j = 0 (samples are extracted at the estimate, so the phase term vanishes), by
    Poisson summation per dimension with period T = output_sz and sigma in output-grid cells:
    y^[k] = (sqrt(2 pi) sigma / T) exp(-2 (pi sigma k / T)^2). The outer product is cropped to each
    block's filter size; the spatial label peaks at ~1 at displacement 0.
    """
    k = frequencies(output_sz, device=device).to(torch.float64)
    y1 = (math.sqrt(2.0 * math.pi) * sigma / output_sz
          * torch.exp(-2.0 * (math.pi * sigma * k / output_sz) ** 2))
    full = (y1[:, None] * y1[None, :]).to(torch.complex64)
    centre = (output_sz - 1) // 2
    labels = []
    for n in filter_sizes:
        r = (n - 1) // 2
        labels.append(full[centre - r:centre + r + 1, centre:centre + r + 1].contiguous())
    return labels
