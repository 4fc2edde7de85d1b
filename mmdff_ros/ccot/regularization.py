# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""Spatial regularisation of the filter (penalty term of paper eq. 5/6, ``get_reg_filter.m``)."""
from __future__ import annotations

import numpy as np
import torch

from .fourier import mirror_columns


def regularization_kernel(support_sz: int, target_sz: tuple[float, float], edge: float,
                          minimum: float, power: float, sparsity_threshold: float) -> np.ndarray:
    """
    Sparse real Fourier kernel w^ of the spatial window w (rows, cols centred), float64.

    eq. (5)'s window w(m, n) = (edge - min) (|m/(h/2)|^p + |n/(w/2)|^p) + min on the support grid,
    with (h, w) the target size in sample pixels; its DFT / numel is thresholded at
    sparsity_threshold * max, the DC term is corrected so that the window's minimum is ``minimum``
    again, then centred, cropped to its non-zero rows/columns and made real.
    """
    n = int(support_sz)
    grid = np.arange(n) - (n - 1) / 2.0
    rows = np.abs(grid / (target_sz[0] / 2.0)) ** power
    cols = np.abs(grid / (target_sz[1] / 2.0)) ** power
    window = (edge - minimum) * (rows[:, None] + cols[None, :]) + minimum
    wf = np.fft.fft2(window) / window.size
    # (a floor of 1e-10 removes the round-off off the centre row/column, which is exactly 0)
    wf[np.abs(wf) < max(sparsity_threshold, 1e-10) * np.abs(wf).max()] = 0
    sparse_window = np.real(np.fft.ifft2(wf)) * window.size
    wf[0, 0] += minimum - sparse_window.min()  # sparse window's minimum is reg_window_min again
    wf = np.fft.fftshift(wf)
    keep_r = ~np.all(wf == 0, axis=1)
    keep_c = ~np.all(wf == 0, axis=0)
    return np.real(wf[keep_r][:, keep_c])


class RegularizationOperator:
    """
    W^H W applied to half-spectrum filters: convolve with w^ ('full'), then again ('valid').

    The window is a sum of a row and a column function, so w^ is non-zero only on its centre row
    and column (a cross): each convolution is a few shifted multiply-adds along one axis. The
    half spectrum is first padded with its K - 1 mirrored conjugate columns (the reach of the two
    convolutions). w^ is real and even, so convolution and correlation coincide.
    """

    def __init__(self, kernel: np.ndarray, device=None):
        k = np.asarray(kernel, dtype=np.float64)
        kh, kw = k.shape
        cr, cc = kh // 2, kw // 2
        off_cross = k.copy()
        off_cross[cr, :] = 0
        off_cross[:, cc] = 0
        if kh % 2 == 0 or kw % 2 == 0 or np.any(off_cross != 0):
            raise ValueError('regularisation kernel must be odd-sized and cross-shaped '
                             '(a window that is a sum of a row and a column function)')
        # Row taps (vertical offsets, including the centre) and column taps (without it).
        self.row_taps = [(a, float(k[a, cc])) for a in range(kh) if k[a, cc] != 0]
        self.col_taps = [(b, float(k[cr, b])) for b in range(kw) if b != cc and k[cr, b] != 0]
        self.centre = (cr, cc)
        self.pad = kw - 1
        self.energy = float((k ** 2).sum())  # reg_energy = ||w^||^2 (preconditioner)
        self._buffers: dict[tuple, torch.Tensor] = {}

    def _convolve_full(self, x: torch.Tensor) -> torch.Tensor:
        c, h, w = x.shape
        cr, cc = self.centre
        key = (c, h, w, x.dtype, x.device)
        out = self._buffers.get(key)
        if out is None:
            out = self._buffers[key] = x.new_zeros(c, h + 2 * cr, w + 2 * cc)
        else:
            out.zero_()
        for a, v in self.row_taps:
            out[:, a:a + h, cc:cc + w].add_(x, alpha=v)
        for b, v in self.col_taps:
            out[:, cr:cr + h, b:b + w].add_(x, alpha=v)
        return out

    def _convolve_valid(self, x: torch.Tensor, h: int, w: int, first: int) -> torch.Tensor:
        """Convolve ('valid'), output columns first..w-1 only (the rest are mirrored padding)."""
        cr, cc = self.centre
        a0, v0 = self.row_taps[0]
        out = x[:, a0:a0 + h, cc + first:cc + w] * v0
        for a, v in self.row_taps[1:]:
            out.add_(x[:, a:a + h, cc + first:cc + w], alpha=v)
        for b, v in self.col_taps:
            out.add_(x[:, cr:cr + h, b + first:b + w], alpha=v)
        return out

    def __call__(self, hf: torch.Tensor) -> torch.Tensor:
        """hf: (C, H, Wh) complex half spectrum -> W^H W hf, same shape."""
        padded = torch.cat([mirror_columns(hf, self.pad), hf], dim=-1)
        _, h, w = padded.shape
        return self._convolve_valid(self._convolve_full(padded), h, w, self.pad)
