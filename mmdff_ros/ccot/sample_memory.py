# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""Training-sample memories: C-COT's decaying weights ('lowest_prior'), ECO's mixture ('gmm')."""
from __future__ import annotations

import torch

from .fourier import inner_product


class SampleMemory:
    """
    Preallocated half-spectrum samples of each block.

    A block's samples are stored frequency-major, (H_b * Wh_b, C_b, n_samples) complex64, so that
    the data term of the normal equations is one batched matrix product per block (a channel x
    sample matrix per frequency) without copies.

    Weights alpha_j of paper eq. (5): frame 1 gets [1, 0, ...]; each later sample replaces the
    lowest weight (empty slots first), the previous latest weight being alpha_latest (frame 2:
    alpha_latest = 1 - lr, alpha_new = lr; later alpha_new = alpha_latest / (1 - lr)), then all are
    renormalised to sum 1. While slots are free this is exactly: newest lr, age a: lr (1 - lr)^a,
    first sample (1 - lr)^(n - 1).
    """

    def __init__(self, n_samples: int, shapes: list[tuple[int, int, int]], learning_rate: float,
                 device=None):
        if n_samples < 1:
            raise ValueError(f'ccot.n_samples must be >= 1, got {n_samples}')
        self.lr = float(learning_rate)
        self.shapes = [tuple(s) for s in shapes]
        self.samples = [torch.zeros(h * w, c, n_samples, dtype=torch.complex64, device=device)
                        for c, h, w in self.shapes]
        self.weights = torch.zeros(n_samples, dtype=torch.float64)
        self.count = 0
        self.latest = -1

    @property
    def n_samples(self) -> int:
        return self.weights.numel()

    def next_weights(self) -> tuple[int, torch.Tensor]:
        """Slot the next sample goes to and the new weight vector (not yet applied)."""
        w = self.weights.clone()
        slot = int(torch.argmin(w)) if self.count else 0
        if self.count == 0:
            w[slot] = 1.0
        elif self.count == 1:
            w[self.latest], w[slot] = 1.0 - self.lr, self.lr
        else:
            w[slot] = w[self.latest] / (1.0 - self.lr)
        return slot, w / w.sum()

    def insert(self, xf: list[torch.Tensor]) -> int:
        """Store one sample (per block (C, H, Wh)); returns its slot."""
        slot, self.weights = self.next_weights()
        for store, x in zip(self.samples, xf):
            store[:, :, slot].copy_(x.reshape(x.shape[0], -1).T)
        self.latest = slot
        self.count += 1
        return slot

    def used(self) -> int:
        """Count the filled slots (they are the first ones: empty slots fill in order)."""
        return min(self.count, self.n_samples)

    def matrices(self) -> list[torch.Tensor]:
        """Per block the (F_b, C_b, used) view of the filled slots."""
        return [s[:, :, :self.used()] for s in self.samples]


class GaussianMixtureMemory(SampleMemory):
    """
    ECO's compact generative sample space (``update_sample_space_model.m``): L components.

    Each component is a weighted mean of samples; its weight alpha_l is the prior of eq. (5).
    A new sample gets weight lr and all others are scaled by (1 - lr). While components are free
    it fills the next one. When all L are used: a component whose weight fell below
    lr (1 - lr)^(2 L) is replaced by the sample; otherwise the sample is merged into its nearest
    component if that distance is below the smallest distance between two components, else the
    two closest components merge (weights add, the mean is the weighted mean) and the sample takes
    the freed slot. Distances are Euclidean in the full spectrum (the half-spectrum inner product),
    kept as a Gram matrix of the components so that a new sample costs one inner product with each.
    """

    def __init__(self, n_samples: int, shapes: list[tuple[int, int, int]], learning_rate: float,
                 device=None):
        super().__init__(n_samples, shapes, learning_rate, device)
        self.gram = torch.zeros(n_samples, n_samples, dtype=torch.float64)
        self.minimum_weight = self.lr * (1.0 - self.lr) ** (2 * n_samples)
        self.dc = [torch.arange(h * w, device=device).reshape(h, w)[:, 0] for _, h, w in shapes]

    def _gram_vector(self, new: list[torch.Tensor]) -> torch.Tensor:
        """Return <new, component_l> of every slot (full-spectrum real inner product)."""
        g = 0.0
        for store, x, dc in zip(self.samples, new, self.dc):
            full = torch.conj(x.reshape(-1)) @ store.reshape(-1, store.shape[-1])
            dcol = torch.conj(x[dc].reshape(-1)) @ store[dc].reshape(-1, store.shape[-1])
            g = g + 2.0 * full.real - dcol.real
        return g.to('cpu', torch.float64)

    def distances(self) -> torch.Tensor:
        """Squared distances between the used components (inf on the diagonal)."""
        n = self.used()
        g = self.gram[:n, :n]
        d = (g.diagonal()[:, None] + g.diagonal()[None, :] - 2.0 * g).clamp_min(0.0)
        d.fill_diagonal_(float('inf'))
        return d

    def _set(self, slot: int, new: list[torch.Tensor], g: torch.Tensor, norm: float) -> None:
        for store, x in zip(self.samples, new):
            store[:, :, slot].copy_(x)
        self.gram[:, slot] = g
        self.gram[slot, :] = g
        self.gram[slot, slot] = norm

    def _merge(self, slot: int, other: list[torch.Tensor], w_slot: float, w_other: float,
               g_other: torch.Tensor, norm_other: float) -> None:
        """Component ``slot`` <- weighted mean of itself and ``other`` (its Gram row updated)."""
        a1 = w_slot / (w_slot + w_other)
        a2 = 1.0 - a1
        for store, x in zip(self.samples, other):
            store[:, :, slot].mul_(a1).add_(x, alpha=a2)
        norm = (a1 * a1 * float(self.gram[slot, slot]) + a2 * a2 * norm_other
                + 2.0 * a1 * a2 * float(g_other[slot]))
        row = a1 * self.gram[:, slot] + a2 * g_other
        self.gram[:, slot] = row
        self.gram[slot, :] = row
        self.gram[slot, slot] = norm

    def insert(self, xf: list[torch.Tensor]) -> int:
        """Add one sample (per block (C, H, Wh)); returns the slot that changed last."""
        lr, n, w = self.lr, self.used(), self.weights
        new = [x.reshape(x.shape[0], -1).T for x in xf]               # (F_b, C_b)
        g = self._gram_vector(new)
        norm = float(sum(inner_product(x, x) for x in xf))
        if n < self.n_samples:                                        # a free component
            slot = n
            w.mul_(1.0 - lr)
            w[slot] = 1.0 if n == 0 else lr
            self._set(slot, new, g, norm)
        else:
            lowest = int(torch.argmin(w))
            if float(w[lowest]) < self.minimum_weight:                # forgotten: replace it
                slot = lowest
                w[slot] = 0.0
                w.mul_((1.0 - lr) / w.sum())
                w[slot] = lr
                self._set(slot, new, g, norm)
            else:
                to_new = (norm + self.gram.diagonal() - 2.0 * g).clamp_min(0.0)
                nearest = int(torch.argmin(to_new))
                pairs = self.distances()
                pair = int(torch.argmin(pairs))
                i, j = divmod(pair, n)
                w.mul_(1.0 - lr)
                if float(to_new[nearest]) < float(pairs[i, j]):       # merge the sample in
                    slot = nearest
                    self._merge(slot, new, float(w[slot]), lr, g, norm)
                    w[slot] += lr
                else:                                                 # merge the closest pair
                    if float(w[j]) > float(w[i]):
                        i, j = j, i
                    wi, wj = float(w[i]), float(w[j])
                    g_j, norm_j = self.gram[:, j].clone(), float(self.gram[j, j])
                    self._merge(i, [s[:, :, j] for s in self.samples], wi, wj, g_j, norm_j)
                    g[i] = (wi * g[i] + wj * g[j]) / (wi + wj)   # <new, merged mean>
                    w[i] += w[j]
                    w[j] = lr
                    slot = j
                    self._set(slot, new, g, norm)
        self.latest = slot
        self.count += 1
        return slot
