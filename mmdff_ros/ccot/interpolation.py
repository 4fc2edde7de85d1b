# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Implicit interpolation of the feature maps to the continuous domain (paper eq. 3).

J_d{x^d}(t) = sum_n x^d[n] b_d(t - T n / N_d) has the Fourier coefficients X^d[k] b_d^[k], so the
interpolation is a multiplication of each channel's centred DFT by b^ along rows and columns
(``interpolate_dft.m``); b is the Keys cubic kernel.
"""
from __future__ import annotations

import math

import torch

from .fourier import frequencies


def cubic_kernel_fourier(f: torch.Tensor, a: float) -> torch.Tensor:
    """
    Continuous Fourier transform B(f) of the Keys cubic kernel with parameter a (B(0) = 1).

    Real closed form of ``cubic_spline_fourier.m`` (as in pytracking ``dcf.py``).
    """
    f = f.to(torch.float64)
    pf = math.pi * f
    num = (6.0 * (1.0 - torch.cos(2.0 * pf)) + 3.0 * a * (1.0 - torch.cos(4.0 * pf))
           - (6.0 + 8.0 * a) * pf * torch.sin(2.0 * pf) - 2.0 * a * pf * torch.sin(4.0 * pf))
    den = 4.0 * pf ** 4
    safe = torch.where(f == 0, torch.ones_like(den), den)
    return torch.where(f == 0, torch.ones_like(f), num / safe)


def interpolation_coefficients(n: int, a: float, centering: bool = True, half: bool = False,
                               device=None) -> torch.Tensor:
    """
    b^[k] = (1/N) B(k/N) e^{-i pi k / N} for an odd N (``get_interp_fourier.m``), complex64.

    The centring phase moves cell n to t = T (n + 1/2) / N, so the middle cell of an odd map sits
    at T/2, where the spatial regularisation window has its minimum. half=True: k = 0..(N-1)/2.
    """
    k = frequencies(n, half=half).to(torch.float64)
    b = cubic_kernel_fourier(k / n, a) / n
    coeff = b.to(torch.complex128)
    if centering:
        coeff = coeff * torch.exp(-1j * math.pi * k / n)
    return coeff.to(torch.complex64).to(device)
