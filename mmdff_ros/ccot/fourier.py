# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Half-spectrum Fourier conventions of C-COT (torch.fft, native complex tensors).

A real 2-D map of size H x W is represented by the Fourier coefficients of its odd-sized
C-COT counterpart (``cfft2.m``): rows hold the centred frequencies ``-(Nh-1)/2 .. (Nh-1)/2`` and
columns the non-negative frequencies ``0 .. (Nw-1)/2`` (DC column FIRST, the ``rfft`` layout;
the MATLAB reference keeps ``-(Nw-1)/2 .. 0`` with DC last). ``Nh = H + (H+1) % 2`` is odd: an even
map gets its Nyquist row/column duplicated at both ends, exactly as ``cfft2.m`` does. The negative
columns are the conjugate mirror of the stored ones (the map is real).
"""
from __future__ import annotations

import math

import torch


def odd_size(n: int) -> int:
    """C-COT filter size of an n-cell map: n + ((n + 1) mod 2)."""
    return n + (n + 1) % 2


def frequencies(n_odd: int, half: bool = False, device=None) -> torch.Tensor:
    """Integer frequencies of an odd-sized axis: centred, or 0..(n-1)/2 for the half axis."""
    r = (n_odd - 1) // 2
    start = 0 if half else -r
    return torch.arange(start, r + 1, dtype=torch.float32, device=device)


def cosine_window(h: int, w: int, device=None) -> torch.Tensor:
    """Separable hann(N+2) without its end points (never zero), built at the feature-map size."""
    def hann(n):
        k = torch.arange(1, n + 1, dtype=torch.float32, device=device)
        return 0.5 * (1.0 - torch.cos(2.0 * math.pi * k / (n + 1)))
    return hann(h)[:, None] * hann(w)[None, :]


class HalfSpectrum:
    """Centred half spectrum of real (..., H, W) maps: (..., odd(H), odd(W) // 2 + 1) complex."""

    def __init__(self, h: int, w: int, device=None):
        self.h, self.w = h, w
        # Rows of the rfft2 output in centred order; an even H repeats the Nyquist row at the end.
        self.row_index = torch.cat([torch.arange((h + 1) // 2, h),
                                    torch.arange(0, h // 2 + 1)]).to(device)
        self.shape = (odd_size(h), odd_size(w) // 2 + 1)

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        # rfft2 keeps columns 0..W//2, which for an even W already ends on the Nyquist column.
        return torch.fft.rfft2(x).index_select(-2, self.row_index)


def block_scores(hf: list[torch.Tensor], xf: list[torch.Tensor]) -> list[torch.Tensor]:
    """
    Score spectra of eq. (4) per feature block: sum_d h_b^d[k] x_b^d[k] at each frequency k.

    hf[b]: a filter (D_b, N_b, Nh_b); xf[b]: interpolated sample spectra (..., D_b, N_b, Nh_b),
    any leading batch axes (strided views are fine). Returns per block (..., N_b, Nh_b); eq. (4)'s
    sum over the blocks adds them on block 1's grid (``CCOT._sum_blocks``).
    """
    out = []
    for h, x in zip(hf, xf):
        d, n, nh = h.shape
        rows = h.reshape(d, -1).T.unsqueeze(1)                    # (F, 1, D)
        cols = x.reshape(-1, d, n * nh).permute(2, 1, 0)          # (F, D, S), frequency-major
        # eq. (4): S_f{x} = sum_d f^d * J_d{x^d}, in the Fourier domain a product per frequency:
        # one (1 x D)(D x S) product per frequency, as the memory is laid out for CCOT._lhs.
        scores = torch.bmm(rows, cols)                            # (F, 1, S)
        out.append(scores[:, 0, :].T.reshape(*x.shape[:-3], n, nh))
    return out


def inner_product(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """
    Real inner product <a, b> of the full spectra, computed from half spectra (pcg_ccot.m ip).

    The negative columns mirror the positive ones, so the full sum is 2 Re(a^H b) minus the DC
    column, which is stored once.
    """
    full = torch.vdot(a.reshape(-1), b.reshape(-1)).real
    dc = torch.vdot(a[..., 0].reshape(-1), b[..., 0].reshape(-1)).real
    return 2.0 * full - dc


def mirror_columns(x: torch.Tensor, n: int) -> torch.Tensor:
    """Return the negative columns -n..-1 of a half spectrum (conjugate mirror, rows flipped)."""
    m = min(n, x.shape[-1] - 1)
    cols = torch.conj(torch.flip(x[..., 1:m + 1], dims=(-2, -1)))
    if m < n:  # frequencies beyond the filter support are zero
        cols = torch.cat([cols.new_zeros(*cols.shape[:-1], n - m), cols], dim=-1)
    return cols


def sample_fourier_series(xf: torch.Tensor, n: int) -> torch.Tensor:
    """
    Values of the Fourier series sum_k xf[k] e^{i 2 pi k . t / n} on the n x n grid t = 0..n-1.

    xf: (..., n, n // 2 + 1) centred half spectrum of an odd n. Returns (..., n, n) real, with
    grid index 0 at displacement 0 (not centred); the n^2 factor undoes ifft's 1/n^2.
    """
    unshifted = torch.fft.ifftshift(xf, dim=-2)
    return torch.fft.irfft2(unshifted, s=(n, n)) * float(n * n)


def shift_sample(xf: torch.Tensor, shift: tuple[float, float]) -> torch.Tensor:
    """
    Translate the continuous sample by shift = (dy, dx), in fractions of the period T.

    x'(t) = x(t + d)  <=>  x'[k] = x[k] e^{i 2 pi k d} (ECO's shift_sample.m).
    """
    ky = frequencies(xf.shape[-2], device=xf.device)
    kx = frequencies(2 * xf.shape[-1] - 1, half=True, device=xf.device)
    angle = 2.0 * math.pi * (ky[:, None] * shift[0] + kx[None, :] * shift[1])
    return xf * torch.exp(1j * angle)
