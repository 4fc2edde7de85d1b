"""Localisation on the continuous score (``optimize_scores.m``): grid maximum, then Newton."""
from __future__ import annotations

import math

import torch

from .fourier import frequencies, sample_fourier_series


def optimize_scores(scores_f: torch.Tensor, iterations: int
                    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """Maximise s(y, x) = sum_k s^[k] e^{i (k_y y + k_x x)} for each of S score spectra.

    scores_f: (S, N, N // 2 + 1) centred half spectra (N odd). Returns (score (S,), dy (S,),
    dx (S,), grid (S, N, N)): the refined maximum, its displacement in output-grid cells wrapped to
    [-N/2, N/2), and the sampled score grid (index 0 = displacement 0). A Newton result below its
    grid maximum falls back to the grid point.
    """
    s, n, nh = scores_f.shape
    grid = sample_fourier_series(scores_f, n)
    grid_max, idx = grid.reshape(s, -1).max(dim=1)
    r = (n - 1) // 2
    rows = torch.div(idx, n, rounding_mode='floor')
    cols = idx % n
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
    worse = ~(score >= grid_max.to(torch.float64))  # also catches a NaN from a singular Hessian
    score = torch.where(worse, grid_max.to(torch.float64), score)
    y = torch.where(worse, y0, y)
    x = torch.where(worse, x0, x)

    def wrap(a):  # angle -> displacement in cells, [-N/2, N/2)
        return (torch.remainder(a + math.pi, 2.0 * math.pi) - math.pi) / (2.0 * math.pi) * n
    return score, wrap(y), wrap(x), grid
