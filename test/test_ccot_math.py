# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""C-COT building blocks against slow direct formulas."""
import math

import cv2
from fakes import FakeFeatures
from mmdff_ros.ccot.ccot import CCOT
from mmdff_ros.ccot.cg import blocks_ip, ConjugateGradient
from mmdff_ros.ccot.fourier import block_scores, frequencies, HalfSpectrum, inner_product, \
    sample_fourier_series, shift_sample
from mmdff_ros.ccot.interpolation import cubic_kernel_fourier, interpolation_coefficients
from mmdff_ros.ccot.label import gaussian_label
from mmdff_ros.ccot.localization import optimize_scores, score_peaks
from mmdff_ros.ccot.projection import FactorizedProblem, pca_projection, project
from mmdff_ros.ccot.regularization import regularization_kernel, RegularizationOperator
from mmdff_ros.ccot.sample_memory import GaussianMixtureMemory, SampleMemory
from mmdff_ros.frame import Frame, Intrinsics
from mmdff_ros.params import load_params
import numpy as np
import pytest
import torch
import torch.nn.functional as F

pytestmark = pytest.mark.usefixtures('one_torch_thread')


def keys_kernel(t, a=-0.75):
    """Evaluate the Keys cubic kernel b(t) (support [-2, 2])."""
    t = np.abs(t)
    return np.where(t <= 1, (a + 2) * t ** 3 - (a + 3) * t ** 2 + 1,
                    np.where(t < 2, a * t ** 3 - 5 * a * t ** 2 + 8 * a * t - 4 * a, 0.0))


def full_from_half(xf):
    """Full centred spectrum (..., N, N) from the half spectrum by conjugate mirroring."""
    neg = torch.conj(torch.flip(xf[..., 1:], dims=(-2, -1)))
    return torch.cat([neg, xf], dim=-1)


def test_cubic_kernel_fourier_matches_direct_integral():
    t = np.linspace(-2, 2, 40001)
    for f in (0.0, 0.1, 0.25, 0.5, 0.8):
        direct = np.trapezoid(keys_kernel(t) * np.cos(2 * np.pi * f * t), t)  # b is even
        closed = float(cubic_kernel_fourier(torch.tensor([f]), -0.75)[0])
        assert closed == pytest.approx(direct, abs=1e-6)
    half = float(cubic_kernel_fourier(torch.tensor([0.5]), -0.75)[0])
    assert half == pytest.approx(48 / np.pi ** 4, rel=1e-6)


@pytest.mark.parametrize('n', [7, 11])
def test_interpolation_coefficients_are_fourier_coefficients_of_eq3(n):
    """J{x}(t) = sum_n x[n] b(N t - (n + 1/2)) on the period [0, 1): its Fourier coefficients."""
    rng = np.random.default_rng(n)
    x = rng.standard_normal(n)
    fine = 64 * n
    t = np.arange(fine) / fine
    j = sum(x[m] * keys_kernel(n * (t - (m + 0.5) / n + w)) for m in range(n) for w in (-1, 0, 1))
    direct = np.fft.fft(j) / fine                     # c_k = int J(t) e^{-i2pi k t} dt
    k = np.arange(-(n - 1) // 2, (n - 1) // 2 + 1)
    dft = np.array([np.sum(x * np.exp(-2j * np.pi * kk * np.arange(n) / n)) for kk in k])
    coeff = interpolation_coefficients(n, -0.75).numpy()
    np.testing.assert_allclose(dft * coeff, direct[k % fine], atol=2e-4)


def test_half_spectrum_and_inner_product_match_full_spectrum():
    rng = np.random.default_rng(1)
    for h, w in [(7, 9), (8, 6), (5, 10)]:
        a, b = (torch.from_numpy(rng.standard_normal((3, h, w)).astype(np.float32))
                for _ in range(2))
        spectrum = HalfSpectrum(h, w)
        af, bf = spectrum(a), spectrum(b)
        assert af.shape == (3, h + (h + 1) % 2, (w + (w + 1) % 2) // 2 + 1)
        full_a, full_b = full_from_half(af), full_from_half(bf)
        direct = float(torch.sum(torch.conj(full_a) * full_b).real)
        assert float(inner_product(af, bf)) == pytest.approx(direct, rel=1e-5)
        if h % 2 and w % 2:  # odd maps: exactly the centred DFT of the reference (cfft2)
            cfft = torch.fft.fftshift(torch.fft.fft2(a.double()), dim=(-2, -1)).to(torch.complex64)
            np.testing.assert_allclose(full_a.numpy(), cfft.numpy(), atol=1e-4)
            assert float(inner_product(af, bf)) == pytest.approx(
                float(torch.sum(torch.conj(torch.fft.fft2(a)) * torch.fft.fft2(b)).real), rel=1e-5)


def test_block_scores_are_the_channel_sums_of_eq4():
    torch.manual_seed(4)
    hf = [torch.randn(3, 7, 4, dtype=torch.complex64), torch.randn(2, 5, 3, dtype=torch.complex64)]
    xf = [torch.randn(4, 3, 7, 4, dtype=torch.complex64),
          torch.randn(4, 2, 5, 3, dtype=torch.complex64)]
    for h, x, got in zip(hf, xf, block_scores(hf, xf)):
        assert got.shape == (4,) + h.shape[1:]
        for s in range(4):
            for i in range(h.shape[1]):
                for j in range(h.shape[2]):   # S[k] = sum_d h^d[k] x^d[k], one frequency k
                    want = sum(complex(h[d, i, j]) * complex(x[s, d, i, j])
                               for d in range(h.shape[0]))
                    assert complex(got[s, i, j]) == pytest.approx(want, rel=1e-5, abs=1e-5)
    # no batch axis, and a strided (frequency-major) view as CCOT._lhs passes the memory
    assert torch.allclose(block_scores(hf[:1], [xf[0][2]])[0], block_scores(hf, xf)[0][2])
    memory = xf[0].flatten(2).permute(2, 1, 0).contiguous()          # (F, C, m)
    view = memory.permute(2, 1, 0).unflatten(-1, (7, 4))
    assert torch.allclose(block_scores(hf[:1], [view])[0], block_scores(hf, xf)[0])


def test_shift_sample_by_one_cell_is_a_roll():
    x = torch.from_numpy(np.random.default_rng(2).standard_normal((2, 9, 9)).astype(np.float32))
    spectrum = HalfSpectrum(9, 9)
    shifted = shift_sample(spectrum(x), (2 / 9, -1 / 9))            # x'(t) = x(t + d)
    expected = spectrum(torch.roll(x, shifts=(-2, 1), dims=(-2, -1)))
    np.testing.assert_allclose(shifted.numpy(), expected.numpy(), atol=1e-4)


def test_label_is_the_periodic_gaussian():
    t_sz, sigma = 31, 2.5
    yf = gaussian_label(t_sz, sigma, [t_sz, 15])
    grid = sample_fourier_series(yf[0][None], t_sz)[0].double().numpy()
    t = np.arange(t_sz)
    g = sum(np.exp(-((t - m * t_sz) ** 2) / (2 * sigma ** 2)) for m in (-1, 0, 1, 2))
    np.testing.assert_allclose(grid, g[:, None] * g[None, :], atol=1e-5)
    assert yf[1].shape == (15, 8)
    np.testing.assert_allclose(yf[1].numpy(), yf[0][8:23, :8].numpy())


def test_regularization_kernel_sizes_and_definition():
    edge, wmin = 10e-3, 1e-4
    assert regularization_kernel(250, (50, 50), edge, wmin, 2, 0.05).shape == (5, 5)
    assert regularization_kernel(250, (50, 50), edge, wmin, 2, 0.12).shape == (3, 3)
    n, target = 60, (14.0, 20.0)
    kernel = regularization_kernel(n, target, edge, wmin, 2, 0.05)
    g = np.arange(n) - (n - 1) / 2
    window = (edge - wmin) * ((g[:, None] / 7.0) ** 2 + (g[None, :] / 10.0) ** 2) + wmin
    wf = np.fft.fftshift(np.fft.fft2(window)) / window.size
    kh, kw = kernel.shape
    c = n // 2
    crop = wf[c - kh // 2:c + kh // 2 + 1, c - kw // 2:c + kw // 2 + 1]
    kept = kernel != 0
    kept[kh // 2, kw // 2] = False  # DC is corrected
    np.testing.assert_allclose(kernel[kept], np.real(crop[kept]), rtol=1e-9)
    # The corrected sparse window has its minimum at reg_window_min.
    padded = np.zeros((n, n))
    padded[c - kh // 2:c + kh // 2 + 1, c - kw // 2:c + kw // 2 + 1] = kernel
    sparse = np.real(np.fft.ifft2(np.fft.ifftshift(padded))) * n * n
    assert sparse.min() == pytest.approx(wmin, abs=1e-9)


def test_regularization_operator_is_full_then_valid_convolution():
    kernel = regularization_kernel(60, (14.0, 20.0), 10e-3, 1e-4, 2, 0.05)
    op = RegularizationOperator(kernel)
    x = torch.from_numpy(np.random.default_rng(3).standard_normal((2, 11, 11)).astype(np.float32))
    hf = HalfSpectrum(11, 11)(x)
    full = full_from_half(hf)
    k = torch.from_numpy(kernel).float()[None, None]
    kh, kw = kernel.shape

    def conv(z, pad):  # true convolution of a complex (C, H, W) with the real kernel
        kf = torch.flip(k, (2, 3))
        re = F.conv2d(z.real[:, None], kf, padding=pad)[:, 0]
        im = F.conv2d(z.imag[:, None], kf, padding=pad)[:, 0]
        return torch.complex(re, im)
    direct = conv(conv(full, (kh - 1, kw - 1)), 0)          # 'full' then 'valid'
    np.testing.assert_allclose(op(hf).numpy(), direct[..., 5:].numpy(), atol=1e-4)
    assert op.energy == pytest.approx(float((kernel ** 2).sum()))


def test_newton_matches_fine_grid_search():
    n = 21
    rng = np.random.default_rng(4)
    ky, kx = frequencies(n)[:, None], frequencies(n, half=True)[None, :]
    peaks = [(1.37, -2.71), (-4.2, 3.05), (0.4, 9.6)]
    sfs = []
    for (y0, x0) in peaks:
        bump = torch.exp(-0.5 * (ky ** 2 + kx ** 2) * (2 * math.pi * 1.8 / n) ** 2)
        decay = np.exp(-0.1 * np.arange(n // 2 + 1))
        noise = 0.02 * torch.from_numpy(rng.standard_normal((n, n // 2 + 1)) * decay)
        sfs.append(bump * torch.exp(-2j * math.pi * (ky * y0 + kx * x0) / n) + noise)
    sf = torch.stack(sfs).to(torch.complex64)
    score, dy, dx, grid = optimize_scores(sf, 5)
    fine = torch.arange(-n / 2, n / 2, 0.01, dtype=torch.float64)
    full = full_from_half(sf.to(torch.complex128))
    kf = frequencies(n).double()
    ey = torch.exp(2j * math.pi * kf[None, :] * fine[:, None] / n)       # (G, N)
    for i in range(len(peaks)):
        values = torch.einsum('gk,kl,hl->gh', ey, full[i], ey).real  # series on a 0.01 grid
        g = int(torch.argmax(values))
        fy, fx = fine[g // fine.numel()], fine[g % fine.numel()]
        assert float(dy[i]) == pytest.approx(float(fy), abs=0.02)
        assert float(dx[i]) == pytest.approx(float(fx), abs=0.02)
        assert float(score[i]) >= float(values.max()) - 1e-4
    t_int = torch.arange(n, dtype=torch.float64)[:, None]
    e_int = torch.exp(2j * math.pi * kf[None, :] * t_int / n)
    on_grid = torch.einsum('gk,skl,hl->sgh', e_int, full, e_int).real
    np.testing.assert_allclose(grid.double().numpy(), on_grid.numpy(), atol=1e-4)


def test_score_peaks_are_the_local_maxima_of_the_series_highest_first():
    n = 31
    ky, kx = frequencies(n)[:, None], frequencies(n, half=True)[None, :]
    bump = torch.exp(-0.5 * (ky ** 2 + kx ** 2) * (2 * math.pi * 1.5 / n) ** 2)
    peaks = [((2.3, -5.6), 1.0), ((-8.4, 6.2), 0.7), ((10.1, 9.7), 0.4)]  # (dy, dx), height
    sf = sum(a * bump * torch.exp(-2j * math.pi * (ky * y0 + kx * x0) / n)
             for (y0, x0), a in peaks)[None].to(torch.complex64)
    best, by, bx, grid = optimize_scores(sf, 5)
    score, dy, dx, peaks_grid = score_peaks(sf, 4, 3, 5)
    assert torch.equal(peaks_grid, grid)
    assert score.shape == (1, 4)
    assert float(score[0, 0]) == pytest.approx(float(best[0]), abs=1e-5)   # first = the maximum
    assert (float(dy[0, 0]), float(dx[0, 0])) == pytest.approx((float(by[0]), float(bx[0])))
    assert torch.all(score[0, :-1] >= score[0, 1:])
    # Each of the three bumps is found where a fine grid search of the series puts its maximum.
    full = full_from_half(sf.to(torch.complex128))[0]
    kf = frequencies(n).double()
    for k, ((y0, x0), _) in enumerate(peaks):
        fy = torch.arange(y0 - 1, y0 + 1, 0.01, dtype=torch.float64)
        fx = torch.arange(x0 - 1, x0 + 1, 0.01, dtype=torch.float64)
        ey = torch.exp(2j * math.pi * kf[None, :] * fy[:, None] / n)
        ex = torch.exp(2j * math.pi * kf[None, :] * fx[:, None] / n)
        values = torch.einsum('gk,kl,hl->gh', ey, full, ex).real
        g = int(torch.argmax(values))
        assert float(dy[0, k]) == pytest.approx(float(fy[g // len(fx)]), abs=0.02)
        assert float(dx[0, k]) == pytest.approx(float(fx[g % len(fx)]), abs=0.02)
        assert float(score[0, k]) == pytest.approx(float(values.max()), abs=1e-3)
    assert float(score[0, 3]) < 0.1    # no fourth bump: only the flat floor between them


def test_sample_memory_weights_closed_form_and_replacement():
    lr, m = 0.1, 6
    mem = SampleMemory(m, [(1, 3, 2)], lr)
    for n in range(1, m + 1):
        mem.insert([torch.full((1, 3, 2), float(n), dtype=torch.complex64)])
        w = mem.weights.numpy()
        expected = [(1 - lr) ** (n - 1)] + [lr * (1 - lr) ** (n - 1 - i) for i in range(1, n)]
        np.testing.assert_allclose(w[:n], expected, rtol=1e-12)
        assert w.sum() == pytest.approx(1.0)
    for _ in range(20):
        lowest, previous = int(np.argmin(mem.weights.numpy())), mem.latest
        slot = mem.insert([torch.zeros((1, 3, 2), dtype=torch.complex64)])
        assert slot == lowest and mem.weights.sum() == pytest.approx(1.0)
        assert float(mem.weights[slot] / mem.weights[previous]) == pytest.approx(1 / (1 - lr))


def test_cg_matches_dense_solve():
    """PCG on A h = b (data term of two blocks + regularisation) vs a dense solve."""
    rng = np.random.default_rng(5)
    sizes = [(2, 7), (3, 5)]                                      # (channels, odd map size)
    spectra = [HalfSpectrum(n, n) for _, n in sizes]
    samples = [sp(torch.from_numpy(rng.standard_normal((4, c, n, n)).astype(np.float32)))
               for sp, (c, n) in zip(spectra, sizes)]
    alpha = torch.tensor([0.4, 0.3, 0.2, 0.1])
    op = RegularizationOperator(regularization_kernel(40, (9.0, 9.0), 10e-3, 1e-4, 2, 0.05))

    def apply_a(h):
        s = torch.einsum('mchw,chw->mhw', samples[0], h[0])
        s[:, 1:6, :3] += torch.einsum('mchw,chw->mhw', samples[1], h[1])
        s = s * alpha[:, None, None]
        return [torch.einsum('mchw,mhw->chw', samples[0].conj(), s) + op(h[0]),
                torch.einsum('mchw,mhw->chw', samples[1].conj(), s[:, 1:6, :3]) + op(h[1])]
    b = [sp(torch.from_numpy(rng.standard_normal((c, n, n)).astype(np.float32)))
         for sp, (c, n) in zip(spectra, sizes)]
    # Unknowns: real spatial filters v, h = T v (half spectra of real maps).
    dims = [c * n * n for c, n in sizes]

    def to_h(v):
        out, o = [], 0
        for sp, (c, n), d in zip(spectra, sizes, dims):
            out.append(sp(v[o:o + d].reshape(c, n, n)))
            o += d
        return out
    basis = [to_h(e) for e in torch.eye(sum(dims))]
    a_basis = [apply_a(h) for h in basis]

    def flat(h):  # half-spectrum inner product <u, v> = Re(flat(u)^H diag(weight) flat(v))
        return torch.cat([x.reshape(-1) for x in h]).to(torch.complex128)
    weight = flat([torch.where(torch.arange(x.shape[-1]) == 0, 1.0, 2.0).expand(x.shape)
                   for x in b]).real
    bm, am = torch.stack([flat(h) for h in basis]), torch.stack([flat(h) for h in a_basis])
    dense = ((bm.conj() * weight) @ am.T).real
    rhs = ((bm.conj() * weight) @ flat(b)).real
    assert float(rhs[3]) == pytest.approx(blocks_ip(basis[3], b), rel=1e-4)
    h_dense = to_h(torch.linalg.solve(dense, rhs).float())
    x0 = [torch.zeros_like(x) for x in b]
    h_cg = ConjugateGradient(1.0).solve(apply_a, b, x0, [torch.ones(x.shape) for x in b], 300)
    for hc, hd in zip(h_cg, h_dense):
        np.testing.assert_allclose(hc.numpy(), hd.numpy(), atol=2e-3 * float(hd.abs().max()))


def random_half(rng, *shape):
    """Half spectrum of a random real map (..., n, n) of odd n."""
    n = shape[-1]
    return HalfSpectrum(n, n)(torch.from_numpy(rng.standard_normal(shape)).double())


def full_ip(a, b):
    """Real inner product over the full centred spectra (plain sum over every frequency)."""
    return float(torch.vdot(full_from_half(a).reshape(-1), full_from_half(b).reshape(-1)).real)


def test_factorized_problem_is_the_gauss_newton_system_of_eco_eq10():
    """J against the derivative of the bilinear score, (J^H J + reg) and the rhs against J."""
    rng = np.random.default_rng(11)
    chans, dims, sizes, offsets = [4, 6], [2, 3], [7, 3], [0, 2]
    xf = [random_half(rng, c, n, n) for c, n in zip(chans, sizes)]
    label = random_half(rng, 7, 7)
    yf = [label, label[2:5, :2]]                          # block 2's label: the centre crop
    reg = RegularizationOperator(regularization_kernel(40, (9.0, 9.0), 10e-3, 1e-4, 2, 0.05))

    def sum_blocks(per_block):
        total = per_block[0].clone()
        total[..., 2:5, :2] += per_block[1]
        return total

    def score(f, p):  # the score of eq. (10) directly: sum_b sum_d (P_b^T x_b)^d f_b^d
        per = [torch.einsum('chw,cd,dhw->hw', x, q.to(x.dtype), h) for x, q, h in zip(xf, p, f)]
        return sum_blocks(per)

    lam = 0.3
    prob = FactorizedProblem(xf, yf, reg, lam, sum_blocks, offsets)
    f0 = [random_half(rng, d, n, n) for d, n in zip(dims, sizes)]
    p0 = [torch.from_numpy(rng.standard_normal((c, d))) for c, d in zip(chans, dims)]
    prob.linearize(f0, p0)

    def rand_v():
        return ([random_half(rng, d, n, n) for d, n in zip(dims, sizes)]
                + [torch.from_numpy(rng.standard_normal((c, d))) for c, d in zip(chans, dims)])
    u, v = rand_v(), rand_v()
    # J (df, dP) = d/de score(f0 + e df, P0 + e dP) at e = 0 (central difference: bilinear)
    e = 1e-3
    plus = score([a + e * b for a, b in zip(f0, v[:2])], [a + e * b for a, b in zip(p0, v[2:])])
    minus = score([a - e * b for a, b in zip(f0, v[:2])], [a - e * b for a, b in zip(p0, v[2:])])
    np.testing.assert_allclose(prob.jacobian(v).numpy(), ((plus - minus) / (2 * e)).numpy(),
                               rtol=1e-9, atol=1e-9)
    assert float(prob.jacobian(v).abs().max()) > 1.0
    # <u, (J^H J + R) v> = <J u, J v> + <u_f, W^H W v_f> + lambda <u_P, v_P> (full spectrum)
    lhs = prob.ip(u, prob(v))
    ju, jv = prob.jacobian(u), prob.jacobian(v)
    direct = (full_ip(ju, jv) + sum(full_ip(a, reg(b)) for a, b in zip(u[:2], v[:2]))
              + lam * sum(float((a * b).sum()) for a, b in zip(u[2:], v[2:])))
    assert lhs == pytest.approx(direct, rel=1e-4)
    assert prob.ip(v, prob(u)) == pytest.approx(lhs, rel=1e-4)        # symmetric
    # rhs: <u, b> = <J u, y> - lambda <u_P, P0>, with y the label on block 1's grid
    assert prob.ip(u, prob.rhs()) == pytest.approx(
        full_ip(ju, label) - lam * sum(float((a * b).sum()) for a, b in zip(u[2:], p0)), rel=1e-4)


def test_projection_is_pca_and_commutes_with_the_fourier_transform():
    rng = np.random.default_rng(2)
    basis = np.linalg.qr(rng.standard_normal((6, 6)))[0]
    coeff = rng.standard_normal((6, 9 * 9)) * np.array([5.0, 3.0, 1.0, 0.1, 0.05, 0.01])[:, None]
    x = torch.from_numpy(basis @ coeff).reshape(6, 9, 9)
    p = pca_projection(x, 2)
    assert p.shape == (6, 2)
    np.testing.assert_allclose(np.abs(p.numpy().T @ basis[:, :2]), np.eye(2), atol=0.05)
    spectrum = HalfSpectrum(9, 9)
    np.testing.assert_allclose(spectrum(project(x, p)).numpy(), project(spectrum(x), p).numpy(),
                               atol=1e-9)


class DirectMixture:
    """
    ECO's sample space model with explicit means and distances (no Gram matrix).

    A sample is a list of blocks; distances sum the squared full-spectrum norms of the blocks.
    """

    def __init__(self, size, lr):
        self.size, self.lr, self.means, self.w = size, lr, [], np.zeros(size)
        self.branches = set()

    @staticmethod
    def dist(a, b):
        return sum(float((full_from_half(u - v).abs() ** 2).sum()) for u, v in zip(a, b))

    @staticmethod
    def mix(wa, a, wb, b):
        return [(wa * u + wb * v) / (wa + wb) for u, v in zip(a, b)]

    def insert(self, x):
        lr, n = self.lr, len(self.means)
        if n < self.size:
            self.w *= 1 - lr
            self.w[n] = 1.0 if n == 0 else lr
            self.means.append(x)
            self.branches.add('fill')
            return
        low = int(np.argmin(self.w))
        if self.w[low] < lr * (1 - lr) ** (2 * self.size):
            self.w[low] = 0
            self.w *= (1 - lr) / self.w.sum()
            self.w[low] = lr
            self.means[low] = x
            self.branches.add('replace')
            return
        to_new = [self.dist(m, x) for m in self.means]
        pairs = {(i, j): self.dist(self.means[i], self.means[j])
                 for i in range(n) for j in range(n) if i != j}
        (i, j), d_pair = min(pairs.items(), key=lambda kv: kv[1])
        self.w *= 1 - lr
        k = int(np.argmin(to_new))
        if to_new[k] < d_pair:
            self.means[k] = self.mix(self.w[k], self.means[k], lr, x)
            self.w[k] += lr
            self.branches.add('merge new')
        else:
            if self.w[j] > self.w[i]:
                i, j = j, i
            self.means[i] = self.mix(self.w[i], self.means[i], self.w[j], self.means[j])
            self.w[i] += self.w[j]
            self.w[j] = lr
            self.means[j] = x
            self.branches.add('merge pair')


def test_gaussian_mixture_memory_matches_direct_computation():
    rng = np.random.default_rng(4)
    size, lr = 5, 0.15
    shapes = [(2, 5, 3), (3, 3, 2)]                      # (C, H, Wh) per block
    mem = GaussianMixtureMemory(size, shapes, lr)
    direct = DirectMixture(size, lr)
    centres = [[random_half(rng, c, h, h) for c, h, _ in shapes] for _ in range(3)]
    for t in range(80):
        # mostly noisy copies of three centres (merges), sometimes an outlier (replacement)
        base = (centres[rng.integers(3)] if t % 7 else
                [4 * random_half(rng, c, h, h) for c, h, _ in shapes])
        x = [(b + 0.3 * random_half(rng, c, h, h)).to(torch.complex64)
             for b, (c, h, _) in zip(base, shapes)]
        mem.insert(x)
        direct.insert([b.to(torch.complex128) for b in x])
        np.testing.assert_allclose(mem.weights.numpy(), direct.w, rtol=1e-6, atol=1e-12)
        assert mem.weights.sum() == pytest.approx(1.0)
        assert mem.used() == len(direct.means)
        for slot, mean in enumerate(direct.means):
            for store, (c, h, w), m in zip(mem.samples, shapes, mean):
                np.testing.assert_allclose(store[:, :, slot].T.reshape(c, h, w).numpy(),
                                           m.numpy(), atol=1e-4)
    assert direct.branches == {'fill', 'replace', 'merge new', 'merge pair'}


class Small(FakeFeatures):
    """The fake feature model with fewer channels: the dense system stays a few hundred wide."""

    channels = (2, 3)


def test_ccot_normal_equations_match_the_dense_system_of_eq_5_6():
    """
    Check CCOT._lhs / _rhs against the normal equations of eq. (5)/(6) built densely.

    Two blocks of different sizes and channels, a filled sample memory, the full spectra:
    E(f) = sum_j alpha_j ||sum_b,d P_b (x_j^bd . f^bd) - y||^2 + sum_b,d ||w^ * f^bd||^2,
    P_b placing block b's frequencies on block 1's centre ones, w^ * a full 2-D convolution;
    then PCG on the class's own operator reaches the dense solution.
    """
    p = load_params({'ccot.min_image_sample_size': 38 ** 2, 'ccot.max_image_sample_size': 42 ** 2,
                     'ccot.n_samples': 3, 'ccot.learning_rate': 0.3,
                     # the paper's C-COT (config/ccot_paper.yaml): full channels, N samples
                     'ccot.projection': False, 'ccot.sample_space': 'lowest_prior',
                     'ccot.train_skipping': 1}).ccot
    rng = np.random.default_rng(11)
    frames = [Frame(cv2.GaussianBlur(rng.integers(0, 256, (60, 80, 3), np.uint8), (0, 0), 2.0),
                    np.full((60, 80), 2.0, np.float32), Intrinsics.default_for(80, 60))
              for _ in range(5)]
    tracker = CCOT(p, Small())
    tracker.initialize(frames[0], (36, 26, 8, 8))
    for prev, frame in zip(frames, frames[1:]):  # 4 more samples: one replaces the lowest weight
        tracker.update(frame, prev)
    sizes = tracker.filter_sz
    assert len(sizes) == 2 and sizes[0] > sizes[1] and tracker.model.channels == (2, 3)
    m = tracker.memory.used()
    alpha = tracker.memory.weights[:m].numpy()
    assert m == 3 and len(set(np.round(alpha, 9))) == 3
    # Full spectra (m, C_b, N_b, N_b) of the stored samples and the label on block 1's grid.
    xs = [full_from_half(x.permute(2, 1, 0).reshape(m, c, n, n // 2 + 1)).numpy()
          .astype(np.complex128) for x, c, n in zip(tracker.memory.matrices(), (2, 3), sizes)]
    y = full_from_half(tracker.yf[0]).numpy().astype(np.complex128).reshape(-1)
    kernel = regularization_kernel(tracker.input_size, tuple(tracker.base_target_sz),
                                   p.reg_window_edge, p.reg_window_min, p.reg_window_power,
                                   p.reg_sparsity_threshold)
    n1, (kh, kw) = sizes[0], kernel.shape
    unknowns = [(b, d) for b, c in enumerate((2, 3)) for d in range(c)]
    offsets = np.cumsum([0] + [sizes[b] ** 2 for b, _ in unknowns])
    total = int(offsets[-1])

    def place(b):  # P_b: block b's (N_b x N_b) frequencies -> block 1's centre ones
        n, o = sizes[b], (n1 - sizes[b]) // 2
        P = np.zeros((n1 * n1, n * n))
        for i in range(n):
            for j in range(n):
                P[(i + o) * n1 + j + o, i * n + j] = 1.0
        return P

    def full_conv(n):  # W: f (n x n) -> w^ * f, full 2-D convolution ((n+kh-1) x (n+kw-1))
        W = np.zeros(((n + kh - 1) * (n + kw - 1), n * n))
        for i in range(n):
            for j in range(n):
                for a in range(kh):
                    for c in range(kw):
                        W[(i + a) * (n + kw - 1) + j + c, i * n + j] += kernel[a, c]
        return W
    places, convs = [place(b) for b in (0, 1)], [full_conv(n) for n in sizes]
    lhs = np.zeros((total, total), complex)
    rhs = np.zeros(total, complex)
    for j in range(m):
        A = np.zeros((n1 * n1, total), complex)
        for u, (b, d) in enumerate(unknowns):
            A[:, offsets[u]:offsets[u + 1]] = places[b] * xs[b][j, d].reshape(-1)
        lhs += alpha[j] * A.conj().T @ A
        rhs += alpha[j] * A.conj().T @ y
    for u, (b, _) in enumerate(unknowns):
        sl = slice(offsets[u], offsets[u + 1])
        lhs[sl, sl] += convs[b].T @ convs[b]

    def to_full(hf):
        return np.concatenate([full_from_half(h).numpy().astype(complex).reshape(h.shape[0], -1)
                               .reshape(-1) for h in hf])

    def to_half(v):
        out = []
        for b, c in enumerate((2, 3)):
            n = sizes[b]
            start = offsets[unknowns.index((b, 0))]
            f = v[start:start + c * n * n].reshape(c, n, n)
            out.append(f[..., n // 2:])
        return out

    for got, want in zip(tracker._rhs(), to_half(rhs)):
        np.testing.assert_allclose(got.numpy(), want, atol=1e-5 * np.abs(want).max())
    # A random filter of real maps (Hermitian spectra, the only kind CG ever sees).
    h = [HalfSpectrum(n, n)(torch.from_numpy(rng.standard_normal((c, n, n)).astype(np.float32)))
         for c, n in zip((2, 3), sizes)]
    for got, want in zip(tracker._lhs(h), to_half(lhs @ to_full(h))):
        np.testing.assert_allclose(got.numpy(), want, atol=1e-4 * np.abs(want).max())
    # The dense solution is Hermitian (a real filter) and PCG on _lhs / _rhs converges to it.
    f = np.linalg.solve(lhs, rhs)
    half = to_half(f)
    np.testing.assert_allclose(to_full([torch.from_numpy(x) for x in half]), f,
                               atol=1e-9 * np.abs(f).max())
    x0 = [torch.zeros_like(x) for x in tracker.hf]
    solved = ConjugateGradient(1.0).solve(tracker._lhs, tracker._rhs(), x0,
                                          tracker._preconditioner(), 400)
    for got, want in zip(solved, half):
        np.testing.assert_allclose(got.numpy(), want, atol=2e-3 * np.abs(want).max())
