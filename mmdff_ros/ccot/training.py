# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
C-COT's learning (ROS-free): the filter trained on the sample memory.

:class:`FilterTraining` is the half of :class:`~.ccot.CCOT` that learns: the sample memory
(the weights alpha_j of eq. 5), the normal equations of eq. (6), (A^H Gamma A + W^H W) h =
A^H Gamma y, solved by PCG (``cg.py``) with the diagonal preconditioner of the running sample
energy, and ECO's first-frame Gauss-Newton on (filter, projection). It works on the operators
:meth:`CCOT.initialize` builds (``yf``, ``reg``, ``freq_index``, ``dims``, the Fourier
transform of the samples).
"""
from __future__ import annotations

import math
from typing import Optional

import torch

from .cg import ConjugateGradient
from .fourier import block_scores
from .projection import FactorizedProblem, pca_projection, project
from .sample_memory import GaussianMixtureMemory, SampleMemory


class FilterTraining:
    """The sample memory and the training of C-COT's filter (mixed into :class:`CCOT`)."""

    def _init_learning(self) -> None:
        """Start an empty sample memory (weights of eq. 5), a zero filter and a fresh CG."""
        p, dev = self.p, self.device
        shapes = [(c, n, n // 2 + 1) for c, n in zip(self.dims, self.filter_sz)]
        memory = GaussianMixtureMemory if p.sample_space == 'gmm' else SampleMemory
        self.memory = memory(p.n_samples, shapes, p.learning_rate, dev)
        self.hf = [torch.zeros(s, dtype=torch.complex64, device=dev) for s in shapes]
        self.cg = ConjugateGradient((1.0 - p.learning_rate) ** p.cg_forgetting_rate)
        self.sample_energy: Optional[list[torch.Tensor]] = None
        self.projection: Optional[list[torch.Tensor]] = None
        self._frame = 1               # update() calls so far + 1 (the first frame)
        self._since_train = 0         # update() calls since the filter was last trained
        self._initialized = True

    def _lhs(self, hf: list[torch.Tensor]) -> list[torch.Tensor]:
        """
        (A^H Gamma A + W^H W) h of the normal equations of eq. (6) (``lhs_operation.m``).

        Per frequency: s_j = the score of memory sample j (eq. 4, ``block_scores`` summed over
        the blocks), then out^d = sum_j conj(x_j^d) alpha_j s_j.
        """
        samples = self.memory.matrices()                       # (F_b, C_b, m)
        m = samples[0].shape[-1]
        alpha = self.memory.weights[:m].to(self.device, torch.float32)
        # the frequency-major memory seen sample-major (m, C_b, N_b, Nh_b), without a copy
        views = [x.permute(2, 1, 0).unflatten(-1, h.shape[-2:]) for x, h in zip(samples, hf)]
        scores = self._sum_blocks(block_scores(hf, views))     # (m, N_1, Nh_1)
        # back to frequency-major (F_1, m, 1), a view: block_scores returns that layout
        weighted = torch.conj(scores.reshape(m, -1).T.unsqueeze(1) * alpha).transpose(1, 2)
        out = []
        for b, (x, h) in enumerate(zip(samples, hf)):
            w = weighted if b == 0 else weighted.index_select(0, self.freq_index[b])
            # sum_j conj(x_j) alpha_j s_j = conj(X conj(alpha s)) (no conjugate copy of X)
            data = torch.conj(torch.bmm(x, w)).reshape(-1, h.shape[0]).T.reshape(h.shape)
            out.append(data + self.reg(h))
        return out

    def _rhs(self) -> list[torch.Tensor]:
        """Right-hand side A^H Gamma y of eq. (6)'s normal equations: sum_j alpha_j conj(x_j) y."""
        samples = self.memory.matrices()
        alpha = self.memory.weights[:samples[0].shape[-1]].to(self.device, torch.complex64)
        return [torch.conj(x @ alpha).T.reshape(shape) * y
                for x, y, shape in zip(samples, self.yf, self.memory.shapes)]

    def _preconditioner(self) -> list[torch.Tensor]:
        """Diagonal preconditioner from the running sample energy (tracker.m diag_M)."""
        p = self.p
        data, reg = p.precond_data_param, p.precond_reg_param
        return [(1 - reg) * (data * e + (1 - data) * e.mean(dim=0, keepdim=True))
                + reg * self.reg.energy for e in self.sample_energy]

    def _remember(self, xf: list[torch.Tensor]) -> None:
        """Put a sample into the memory and the running sample energy (preconditioner)."""
        self.memory.insert(xf)
        energy = [x.real.square() + x.imag.square() for x in xf]
        if self.sample_energy is None:
            self.sample_energy = energy
        else:
            lr = self.p.learning_rate
            self.sample_energy = [(1 - lr) * e + lr * n
                                  for e, n in zip(self.sample_energy, energy)]

    def _solve(self, iterations: int) -> None:
        """PCG on the filter over the whole memory (the projection, if any, stays fixed)."""
        self.hf = self.cg.solve(self._lhs, self._rhs(), self.hf, self._preconditioner(),
                                iterations)
        self._symmetrize()

    def _symmetrize(self) -> None:
        for h in self.hf:  # symmetrize_filter.m: the DC column of a real filter is Hermitian
            dc = h[..., 0]
            h[..., 0] = 0.5 * (dc + torch.conj(torch.flip(dc, dims=(-1,))))

    def _train_joint(self, blocks: list[torch.Tensor]) -> None:
        """
        First frame with projection: PCA init of P, then Gauss-Newton on (filter, P) (ECO).

        init_gn_iter GN steps of ceil(init_cg_iter / init_gn_iter) CG iterations each (the filter
        warm-started, dP from 0); then P is fixed and the projected sample enters the memory.
        """
        p = self.p
        normalized = self._normalized(blocks)
        self.projection = [pca_projection(x[0], d) for x, d in zip(normalized, self.dims)]
        xf = [x[0] for x in self._fourier(normalized, projected=False)]
        problem = FactorizedProblem(xf, self.yf, self.reg, p.projection_reg, self._sum_blocks,
                                    self.row_offset)
        # ECO: the filter part of the preconditioner uses the sample projected by the initial P.
        self.sample_energy = [z.real.square() + z.imag.square()
                              for z in (project(x, q) for x, q in zip(xf, self.projection))]
        precond = (self._preconditioner()
                   + problem.projection_preconditioner(p.precond_proj_param))
        cg_iter = math.ceil(p.init_cg_iter / p.init_gn_iter)
        # One CG whose direction carries over between the GN steps (P changes little per step):
        # a fresh CG per step, as ECO runs it, needs ~3x the iterations for the same objective.
        cg = ConjugateGradient(1.0, problem.ip)
        nb = len(xf)
        for _ in range(p.init_gn_iter):
            problem.linearize(self.hf, self.projection)
            unknowns = self.hf + [torch.zeros_like(q) for q in self.projection]
            solved = cg.solve(problem, problem.rhs(), unknowns, precond, cg_iter)
            self.hf = solved[:nb]
            self.projection = [q + d for q, d in zip(self.projection, solved[nb:])]
        self._symmetrize()
        self.memory.insert([project(x, q) for x, q in zip(xf, self.projection)])
