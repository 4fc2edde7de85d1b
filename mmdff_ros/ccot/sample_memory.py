"""Training-sample memory with decaying weights (``update_prior_weights.m``, 'lowest_prior')."""
from __future__ import annotations

import torch


class SampleMemory:
    """Preallocated half-spectrum samples of each block.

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
        """Number of filled slots (they are the first ones: empty slots fill in order)."""
        return min(self.count, self.n_samples)

    def matrices(self) -> list[torch.Tensor]:
        """Per block the (F_b, C_b, used) view of the filled slots."""
        return [s[:, :, :self.used()] for s in self.samples]
