# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Localisation on the continuous score (``optimize_scores.m``): grid maximum, then Newton.

:func:`score_peaks` also returns the next-highest local maxima of each score map (DS-KCF ranks
several response peaks by depth, ``bestResponses``), each refined the same way.
"""
from __future__ import annotations

import math

import torch
import torch.nn.functional as F

from .fourier import frequencies, sample_fourier_series


def _newton(scores_f: torch.Tensor, rows: torch.Tensor, cols: torch.Tensor,
            start: torch.Tensor, iterations: int):
    """
    Newton ascent of s(y, x) for spectrum ``scores_f[i]`` from grid point (rows[i], cols[i]).

    ``start[i]`` is the grid value there; a result below its start falls back to the grid point.
    Returns (score, dy, dx) with displacements in cells wrapped to [-N/2, N/2).
    """
    n, nh = scores_f.shape[1:]
    r = (n - 1) // 2
    y0 = 2.0 * math.pi * (((rows + r) % n) - r).to(torch.float64) / n
    x0 = 2.0 * math.pi * (((cols + r) % n) - r).to(torch.float64) / n
    # Real series from the half spectrum: the stored columns k_x > 0 stand for their mirrors too.
    col_weight = torch.full((nh,), 2.0, dtype=torch.float64, device=scores_f.device)
    col_weight[0] = 1.0
    sf = scores_f.to(torch.complex128) * col_weight
    ky = frequencies(n, device=scores_f.device).to(torch.float64)
    kx = frequencies(n, half=True, device=scores_f.device).to(torch.float64)
    y, x = y0.clone(), x0.clone()
    for _ in range(iterations):
        ey = torch.exp(1j * ky[None, :] * y[:, None])        # (S, N)
        ex = torch.exp(1j * kx[None, :] * x[:, None])        # (S, Nh)
        resp_x = torch.einsum('snm,sm->sn', sf, ex)          # sum over k_x
        resp_y = torch.einsum('sn,snm->sm', ey, sf)          # sum over k_y
        grad_y = -torch.einsum('sn,sn->s', ky * ey, resp_x).imag
        grad_x = -torch.einsum('sm,sm->s', resp_y, kx * ex).imag
        h_yy = -torch.einsum('sn,sn->s', ky * ky * ey, resp_x).real
        h_xx = -torch.einsum('sm,sm->s', resp_y, kx * kx * ex).real
        h_xy = -torch.einsum('sn,snm,sm->s', ky * ey, sf, kx * ex).real
        det = h_yy * h_xx - h_xy * h_xy
        y = y - (h_xx * grad_y - h_xy * grad_x) / det
        x = x - (h_yy * grad_x - h_xy * grad_y) / det
    ey = torch.exp(1j * ky[None, :] * y[:, None])
    ex = torch.exp(1j * kx[None, :] * x[:, None])
    score = torch.einsum('sn,snm,sm->s', ey, sf, ex).real
    start = start.to(torch.float64)
    # Also catches a NaN from a singular Hessian, or Newton walking to a neighbouring peak.
    worse = (~(score >= start) | (torch.abs(y - y0) > 2 * math.pi / n)
             | (torch.abs(x - x0) > 2 * math.pi / n))
    score = torch.where(worse, start, score)
    y = torch.where(worse, y0, y)
    x = torch.where(worse, x0, x)

    def wrap(a):  # angle -> displacement in cells, [-N/2, N/2)
        return (torch.remainder(a + math.pi, 2.0 * math.pi) - math.pi) / (2.0 * math.pi) * n
    return score, wrap(y), wrap(x)


def optimize_scores(scores_f: torch.Tensor, iterations: int
                    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """
    Maximise s(y, x) = sum_k s^[k] e^{i (k_y y + k_x x)} for each of S score spectra.

    scores_f: (S, N, N // 2 + 1) centred half spectra (N odd). Returns (score (S,), dy (S,),
    dx (S,), grid (S, N, N)): the refined maximum, its displacement in output-grid cells wrapped to
    [-N/2, N/2), and the sampled score grid (index 0 = displacement 0). A Newton result below its
    grid maximum falls back to the grid point.
    """
    s, n, _ = scores_f.shape
    grid = sample_fourier_series(scores_f, n)
    grid_max, idx = grid.reshape(s, -1).max(dim=1)
    rows = torch.div(idx, n, rounding_mode='floor')
    score, dy, dx = _newton(scores_f, rows, idx % n, grid_max, iterations)
    return score, dy, dx, grid


def score_peaks(scores_f: torch.Tensor, k: int, min_distance: int, iterations: int
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """
    Find the ``k`` highest local maxima of each periodic score grid, as :func:`optimize_scores`.

    Maxima are at least ``min_distance`` cells apart (a maximum over a (2 min_distance + 1)^2
    window), each refined by Newton. Returns (score, dy, dx), each (S, k), highest first (the first
    is optimize_scores' maximum; missing peaks score -inf), and the grid (S, N, N).
    """
    s, n, _ = scores_f.shape
    grid = sample_fourier_series(scores_f, n)
    win = 2 * min_distance + 1
    padded = F.pad(grid[:, None].float(), (min_distance,) * 4, mode='circular')
    local_max = F.max_pool2d(padded, win, stride=1)[:, 0]
    is_peak = grid.float() >= local_max
    values = torch.where(is_peak, grid.float(), torch.full_like(grid.float(), -math.inf))
    k = min(k, n * n)
    top, idx = values.reshape(s, -1).topk(k, dim=1)
    rows, cols = torch.div(idx, n, rounding_mode='floor'), idx % n
    spectra = scores_f.repeat_interleave(k, dim=0)
    score, dy, dx = _newton(spectra, rows.reshape(-1), cols.reshape(-1),
                            torch.nan_to_num(top.reshape(-1), neginf=-1e30), iterations)
    score = torch.where(torch.isfinite(top.reshape(-1)), score, torch.full_like(score, -math.inf))
    order = score.reshape(s, k).argsort(dim=1, descending=True)
    score, dy, dx = (torch.gather(t.reshape(s, k), 1, order) for t in (score, dy, dx))
    return score, dy, dx, grid
