# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Preconditioned conjugate gradient with a persistent search direction (``pcg_ccot.m``).

Solves A x = b for a list of blocks (half spectra) with a diagonal preconditioner M and the
half-spectrum inner product. Fletcher-Reeves beta; the direction p and rho carry over between
frames (warm start), rho being divided by (1 - lr)^forgetting_rate before each new frame so that
the old direction counts less. The iteration count is fixed (the reference's tolerance never acts).
"""
from __future__ import annotations

import math
from typing import Callable, Optional

import torch

from .fourier import inner_product

Blocks = list[torch.Tensor]


def blocks_ip(a: Blocks, b: Blocks) -> float:
    """Inner product summed over blocks."""
    return float(sum(inner_product(x, y) for x, y in zip(a, b)))


class ConjugateGradient:

    def __init__(self, forgetting_factor: float,
                 ip: Callable[[Blocks, Blocks], float] = blocks_ip):
        """
        forgetting_factor = (1 - lr)^CG_forgetting_rate (rho is divided by it each frame).

        ip: the inner product of the unknowns (default: half spectra; the joint filter and
        projection problem of ECO adds a real matrix part).
        """
        self.forgetting_factor = float(forgetting_factor)
        self.ip = ip
        self.p: Optional[Blocks] = None
        self.rho: Optional[float] = None

    def new_frame(self) -> None:
        if self.rho is not None:
            self.rho = self.rho / self.forgetting_factor

    def solve(self, apply_a: Callable[[Blocks], Blocks], b: Blocks, x: Blocks, precond: Blocks,
              iterations: int) -> Blocks:
        """Run ``iterations`` PCG steps from x (modified in place and returned)."""
        ax = apply_a(x)
        r = [bb - aa for bb, aa in zip(b, ax)]
        for _ in range(iterations):
            z = [rr / m for rr, m in zip(r, precond)]
            rho_prev, rho = self.rho, self.ip(r, z)
            if not 0.0 < rho < math.inf:
                break
            if self.p is None or rho_prev is None:
                self.p = z
            else:
                beta = rho / rho_prev  # Fletcher-Reeves
                if not 0.0 < beta < math.inf:
                    break
                self.p = [zz + beta * pp for zz, pp in zip(z, self.p)]
            self.rho = rho
            q = apply_a(self.p)
            pq = self.ip(self.p, q)
            if not 0.0 < pq < math.inf:
                break
            alpha = rho / pq
            for xx, pp in zip(x, self.p):
                xx.add_(pp, alpha=alpha)
            r = [rr - alpha * qq for rr, qq in zip(r, q)]
        return x
