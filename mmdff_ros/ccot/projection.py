# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Factorized convolution (ECO, Danelljan et al. CVPR 2017, Section 3.1): one projection per block.

The filter of block b acts on D_b << C_b channels: the score is sum_d (P_b^T x_b)^d f_b^d with a
real C_b x D_b matrix P_b. P_b starts as the top-D_b principal directions of the first sample
(ECO's 'pca' initialisation) and is learned jointly with the filter in the first frame by
Gauss-Newton, each step a few CG iterations on the linearised problem of ECO eq. (10):

    E(f, dP) = ||A f + B dP - y||^2 + sum_d ||w f^d||^2 + lambda ||P + dP||_F^2,

where A f = sum_d z^d f^d with z = P^T x (the projected sample) and B dP = x^T dP f_0 (the
linearisation in P around the current filter f_0), all per frequency on the half spectrum with the
full-spectrum inner product. Afterwards P stays fixed and samples are projected before anything
else sees them (``project``), so the memory, the filter and the CG work on D_b channels.
"""
from __future__ import annotations

from typing import Callable

import torch

from .fourier import block_scores, inner_product

Blocks = list[torch.Tensor]


def pca_projection(x: torch.Tensor, dim: int) -> torch.Tensor:
    """
    (C, H, W) real features -> (C, dim): the principal directions of the C-vectors, first first.

    ECO's initialisation: eigenvectors of the covariance of the mean-subtracted feature vectors.
    """
    flat = x.reshape(x.shape[0], -1).to(torch.float64)
    flat = flat - flat.mean(dim=1, keepdim=True)
    _, vectors = torch.linalg.eigh(flat @ flat.T)          # ascending eigenvalues
    return vectors[:, -dim:].flip(-1).to(x.dtype).contiguous()


def project(x: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
    """P^T x over the channel axis: (..., C, H, W) and P (C, D) -> (..., D, H, W)."""
    return torch.einsum('...chw,cd->...dhw', x, p.to(x.dtype))


def column_weights(x: torch.Tensor) -> torch.Tensor:
    """Half-spectrum weights of the full-spectrum sum: 1 on the DC column, 2 elsewhere."""
    w = torch.full(x.shape[-1:], 2.0, dtype=torch.float32, device=x.device)
    w[0] = 1.0
    return w


class FactorizedProblem:
    """
    The normal equations of ECO eq. (10) for one (first-frame) sample, per GN linearisation.

    xf: per block the un-projected half spectrum (C_b, N_b, Nh_b); yf: the label per block;
    reg: W^H W (``RegularizationOperator``); sum_blocks adds per-block (N_b, Nh_b) maps into block
    1's grid, row_offset[b] is where block b's rows start there. Unknowns: the filters f_b (D_b,
    N_b, Nh_b) followed by the projection updates dP_b (C_b, D_b).
    """

    def __init__(self, xf: Blocks, yf: Blocks, reg: Callable[[torch.Tensor], torch.Tensor],
                 projection_reg: float, sum_blocks: Callable[[Blocks], torch.Tensor],
                 row_offset: list[int]):
        self.xf, self.yf, self.reg = xf, yf, reg
        self.lam = float(projection_reg)
        self.sum_blocks, self.row_offset = sum_blocks, row_offset
        self.weights = [column_weights(x) for x in xf]
        self.f0: Blocks = []
        self.p0: Blocks = []
        self.z: Blocks = []

    def linearize(self, f0: Blocks, p0: Blocks) -> None:
        """Set the point (f_0, P_0) of the Gauss-Newton step."""
        self.f0 = [f.clone() for f in f0]
        self.p0 = [p.clone() for p in p0]
        self.z = [project(x, p) for x, p in zip(self.xf, p0)]

    def _crop(self, s: torch.Tensor, b: int) -> torch.Tensor:
        n, nh = self.xf[b].shape[-2:]
        off = self.row_offset[b]
        return s[off:off + n, :nh]

    def _b_adjoint(self, b: int, r: torch.Tensor) -> torch.Tensor:
        """B_b^H r = Re sum_k w_k conj(x^c[k] f_0^d[k]) r[k] (C_b, D_b), full-spectrum sum."""
        wr = r * self.weights[b]
        return torch.einsum('chw,dhw->cd', torch.conj(self.xf[b]),
                            torch.conj(self.f0[b]) * wr).real

    def jacobian(self, v: Blocks) -> torch.Tensor:
        """J v = A f + B dP on block 1's grid (the linearised score of eq. 10)."""
        nb = len(self.xf)
        f, dp = v[:nb], v[nb:]
        a_f = block_scores(f, self.z)                        # the score of z = P^T x under f
        # x^T dP f_0: the score of x under the filter dP f_0 (eq. 4 linearised in P)
        b_dp = block_scores([project(f0, d.T) for f0, d in zip(self.f0, dp)], self.xf)
        return self.sum_blocks([a + b for a, b in zip(a_f, b_dp)])

    def __call__(self, v: Blocks) -> Blocks:
        """(J^H J + reg) v with J = [A B] at the current linearisation point."""
        nb = len(self.xf)
        f, dp = v[:nb], v[nb:]
        s = self.jacobian(v)
        out_f, out_p = [], []
        for b in range(nb):
            r = self._crop(s, b)
            out_f.append(torch.conj(self.z[b]) * r + self.reg(f[b]))
            out_p.append(self._b_adjoint(b, r) + self.lam * dp[b])
        return out_f + out_p

    def rhs(self) -> Blocks:
        """[A^H y; B^H y - lambda P_0]."""
        out_f = [torch.conj(z) * y for z, y in zip(self.z, self.yf)]
        out_p = [self._b_adjoint(b, y) - self.lam * p
                 for b, (y, p) in enumerate(zip(self.yf, self.p0))]
        return out_f + out_p

    def projection_preconditioner(self, precond_proj_param: float) -> Blocks:
        """Diagonal of the P part (ECO): param * (2 ||y_b||^2 / C_b + lambda), per block."""
        return [torch.tensor(precond_proj_param * (2.0 * float(inner_product(y, y)) / x.shape[0]
                                                   + self.lam), device=x.device)
                for x, y in zip(self.xf, self.yf)]

    def ip(self, a: Blocks, b: Blocks) -> float:
        """Half-spectrum inner product of the filters plus the Frobenius one of the matrices."""
        nb = len(self.xf)
        return float(sum(inner_product(x, y) for x, y in zip(a[:nb], b[:nb]))
                     + sum((x * y).sum() for x, y in zip(a[nb:], b[nb:])))
