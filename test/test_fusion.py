# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""Eq. (1)-(2) fusion against the direct formula written as explicit exp/sum loops."""
import math

from mmdff_ros.features.fusion import fuse
import pytest
import torch


def direct(maps):
    """P_i = sum_j w_i^j p_i^j, w_i^j = exp(p_i^j) / sum_k exp(p_i^k), one position at a time."""
    J = len(maps)
    flat = [m.double().flatten().tolist() for m in maps]
    out = []
    for i in range(len(flat[0])):
        shift = max(flat[j][i] for j in range(J))   # exact rewrite: exp(p - c) / sum exp(p - c)
        den = sum(math.exp(flat[k][i] - shift) for k in range(J))
        out.append(sum(math.exp(flat[j][i] - shift) / den * flat[j][i] for j in range(J)))
    return torch.tensor(out, dtype=torch.float64).reshape(maps[0].shape)


@pytest.mark.parametrize('J', [2, 3, 4])
def test_matches_direct_formula(J):
    g = torch.Generator().manual_seed(J)
    maps = [torch.randn(2, 3, 4, 5, generator=g) * 3 for _ in range(J)]
    torch.testing.assert_close(fuse(maps).double(), direct(maps), rtol=1e-5, atol=1e-5)


def test_large_values_do_not_overflow():
    a = torch.tensor([[1000.0, -1000.0, 500.0, 80.0]])
    b = torch.tensor([[999.0, -1001.0, 500.0, 90.0]])
    out = fuse([a, b])
    assert torch.isfinite(out).all()
    torch.testing.assert_close(out.double(), direct([a, b]), rtol=1e-6, atol=1e-4)
    assert out[0, 2] == 500.0                    # equal inputs: the common value
    assert abs(out[0, 3] - 90.0) < 1e-3          # a gap of 10 -> (almost) the larger one


def test_single_modality_is_identity_and_stacked_input():
    x = torch.randn(2, 8, 3, 3)
    assert torch.equal(fuse([x]), x)
    maps = torch.randn(4, 2, 8, 3, 3)
    torch.testing.assert_close(fuse(maps), fuse(list(maps)))


def test_weights_are_per_position_and_channel():
    # Modality 0 wins at channel 0, modality 1 at channel 1: fusion keeps each channel's winner.
    a = torch.tensor([[[[50.0]], [[0.0]]]])
    b = torch.tensor([[[[0.0]], [[60.0]]]])
    out = fuse([a, b])
    torch.testing.assert_close(out.flatten(), torch.tensor([50.0, 60.0]))
