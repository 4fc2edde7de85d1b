"""Spatial regularisation of the filter (the penalty term of paper eq. 5/6, ``get_reg_filter.m``)."""
from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F

from .fourier import mirror_columns


def regularization_kernel(support_sz: int, target_sz: tuple[float, float], edge: float,
                          minimum: float, power: float, sparsity_threshold: float) -> np.ndarray:
    """Sparse real Fourier kernel w^ of the spatial window w (rows, cols centred), float64.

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
    wf[np.abs(wf) < sparsity_threshold * np.abs(wf).max()] = 0
    sparse_window = np.real(np.fft.ifft2(wf)) * window.size
    wf[0, 0] += minimum - sparse_window.min()  # the sparse window's minimum is reg_window_min again
    wf = np.fft.fftshift(wf)
    keep_r = ~np.all(wf == 0, axis=1)
    keep_c = ~np.all(wf == 0, axis=0)
    return np.real(wf[keep_r][:, keep_c])


class RegularizationOperator:
    """W^H W applied to half-spectrum filters: convolve with w^ ('full'), then again ('valid').

    Both convolutions are done as one 'same' convolution with w^ * w^ (associativity), on the
    half spectrum padded with its mirrored conjugate columns.
    """

    def __init__(self, kernel: np.ndarray, device=None):
        k = torch.as_tensor(kernel, dtype=torch.float64)
        kk = F.conv2d(F.pad(k, (k.shape[1] - 1,) * 2 + (k.shape[0] - 1,) * 2)[None, None],
                      torch.flip(k, (0, 1))[None, None])[0, 0]  # full self-convolution
        self.kernel2 = torch.flip(kk, (0, 1)).to(torch.float32)[None, None].to(device)
        self.pad = (k.shape[0] - 1, k.shape[1] - 1)
        self.energy = float((k ** 2).sum())  # reg_energy = ||w^||^2 (preconditioner)

    def __call__(self, hf: torch.Tensor) -> torch.Tensor:
        """hf: (C, H, Wh) complex half spectrum -> W^H W hf, same shape."""
        pr, pc = self.pad
        padded = torch.cat([mirror_columns(hf, pc), hf], dim=-1)
        c, h, w = padded.shape
        planes = torch.view_as_real(padded).permute(0, 3, 1, 2).reshape(2 * c, 1, h, w)
        out = F.conv2d(planes, self.kernel2, padding=(pr, pc))
        out = out.reshape(c, 2, h, w).permute(0, 2, 3, 1).contiguous()
        return torch.view_as_complex(out)[..., pc:]
