# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
C-COT: continuous convolution operators (Danelljan et al. ECCV 2016) on FeatureModel blocks.

A port of martin-danelljan/Continuous-ConvOp ``tracker.m`` (see docs/design.md,
'C-COT') to torch with native complex tensors and ``torch.fft``, CPU or CUDA:
scale normalisation and a square sample grown until the deepest map is odd ('odd_cells'); a
hann(N+2) cosine window; per-block power normalisation; implicit interpolation with the cubic
kernel (eq. 3, ``interpolation.py``); the Gaussian label by Poisson summation (eq. 7,
``label.py``); the sparse spatial-regularisation kernel (``regularization.py``); the normal
equations of eq. (5)/(6) solved by preconditioned CG in the Fourier domain (``training.py``) with
warm start of the filter, the direction and rho (``cg.py``); half-spectrum storage with the
matching inner product (``fourier.py``); a sample memory with decaying prior weights,
'lowest_prior' replacement (``sample_memory.py``); the grid maximum of the summed score refined
by Newton iterations on the Fourier series (``localization.py``), over a batch of scales
evaluated in one extract call.

Deviations from the reference (for speed on a 2-core CPU, or by design of the API):
- ECO's efficiency (Danelljan et al. CVPR 2017), each a ccot.* parameter; the paper's C-COT is
  ``projection: false, train_skipping: 1, sample_space: lowest_prior, init_cg_iter: 100``:
  - ``projection`` (factorized convolution, ``projection.py``): a per-block matrix P maps the
    fused channels to ``compressed_dim`` (default 16 of 32 and 32 of 96 for MobileNetV2), PCA
    initialised and learned with the filter in frame 1 by Gauss-Newton + CG with ECO's ||P||^2
    regularisation; then fixed, samples are projected before the DFT, so detection, the memory
    and the CG all work on the compressed channels.
  - ``init_gn_iter`` x ``init_cg_iter`` (bounded first frame): 5 GN steps of 5 CG iterations
    instead of C-COT's 100 CG iterations. Unlike ECO, one CG direction carries over between the
    GN steps: restarting CG at each step (ECO) left a 1.4x higher objective (1.7x the data term)
    on the test features for the same 25 iterations, and lost the fast-motion test sequence.
  - ``train_skipping`` (sparse updates, ECO's N_s): the filter is trained on every N_s-th update
    (and every update before ``skip_after_frame``); every update still enters the memory. The
    CG's rho forgetting acts per training, not per frame.
  - ``sample_space: gmm`` (``sample_memory.GaussianMixtureMemory``): ECO's compact generative
    sample space, ``n_samples`` components merged by the nearest-component rule, instead of the
    lowest-prior replacement of n_samples samples.
  Measured effect (real MobileNetV2 features, generated sequences, 1 torch thread): see
  docs/eco.md.
- ``reuse_detection_sample`` (default on, ECO's trick): the update trains on the detection sample
  at the chosen scale, shifted in the Fourier domain to the new position, instead of extracting
  features again at the new position (which would cost a second CNN pass per frame). The shift is
  circular, so a few border cells wrap around. If the scale is changed (set_scale) between
  detect and update, the reused sample is still the one taken at the detection's scale.
- The position is kept in sub-pixel precision (no rounding of the translation, as ECO; the
  reference floors the initial position and size and rounds each translation); the feature
  model samples at sub-pixel centres anyway. Box sizes are not floored either.
- Default parameters follow the CNN_HOG settings (search area 4.5, lr 0.012, forgetting rate 5,
  preconditioner 0.7/0.02) with a smaller sample area (150^2..200^2 px instead of 200^2..300^2)
  so that the CNN input stays ~176 px.
- ``n_samples`` defaults to 50 instead of 400: the data term of every CG iteration streams the
  whole memory, which dominates the update cost.
- ``number_of_scales`` defaults to 3 instead of 5; the tracker passes ``scale_factors`` (e.g. a
  depth-predicted factor) to ``detect`` instead.
- The sample support equals the network input (``img_support_sz == img_sample_sz``): the feature
  model's maps cover the whole square region (features/base.py), so every block spans the full
  period T as eq. (3) assumes.
- ``scale`` / ``Detection.scale`` / ``set_scale`` are relative to the initial box (1.0 at
  initialisation); the reference's scale additionally contains the scale normalisation.
- No feature_reg term (0 in every reference setting), one refinement iteration, no lt memory.
- Non-finite feature values (a feature model fed a broken frame) are zeroed before the DFT so they
  can never reach the filter.

Coordinates: centres are 0-based pixel coordinates where pixel i spans [i - 0.5, i + 0.5]
(features/base.py), so a box (x, y, w, h) has its centre at (x + (w - 1) / 2, y + (h - 1) / 2).
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
import time
from typing import Optional, Sequence

import numpy as np
import torch

from .fourier import block_scores, cosine_window, HalfSpectrum, odd_size, shift_sample
from .interpolation import interpolation_coefficients
from .label import gaussian_label
from .localization import optimize_scores, score_peaks
from .projection import project
from .regularization import regularization_kernel, RegularizationOperator
from .training import FilterTraining
from ..features.base import FeatureModel, FeatureSample, inside_image
from ..frame import box_borders, box_center, box_from_center, elapsed_ms, Frame, scale_pyramid, \
    validate_box

SAMPLE_SPACES = ('gmm', 'lowest_prior')
OUTSIDE_FEATURES = ('mean_if_cut', 'replicate')


class CCOTError(ValueError):
    """C-COT cannot be used as asked (not initialised, feature model unsuitable, bad arguments)."""


@dataclass
class Detection:
    """
    Result of :meth:`CCOT.detect` (the tracker's state is unchanged until :meth:`CCOT.commit`).

    center (cx, cy) and size (w, h) in colour pixels; scale relative to the initial box; score:
    maximum of the continuous score (~1 for a perfect match); response: the sampled score map of
    the chosen sample, centred (zero displacement in the middle); timings in ms.
    """

    center: tuple[float, float]
    size: tuple[float, float]
    scale: float
    score: float
    response: np.ndarray
    timings: dict[str, float] = field(default_factory=dict)
    # The chosen sample: its feature blocks (C, H, W) as extracted (debug panels), its half
    # spectra per block (reuse_detection_sample), its region centre and its absolute scale
    # (image pixels per sample pixel).
    sample_blocks: Optional[list[torch.Tensor]] = field(default=None, repr=False)
    sample_xf: Optional[list[torch.Tensor]] = field(default=None, repr=False)
    sample_center: Optional[tuple[float, float]] = None
    sample_scale: float = 1.0
    # detect(peaks=...): every candidate (sample maximum or secondary peak), best first.
    candidates: list['Detection'] = field(default_factory=list, repr=False)


class CCOT(FilterTraining):
    """C-COT tracker core operating on the blocks of a :class:`FeatureModel`."""

    def __init__(self, params, feature_model: FeatureModel):
        p = getattr(params, 'ccot', params)
        self.p = p
        self.model = feature_model
        self.device = torch.device(getattr(feature_model, 'device', 'cpu'))
        strides = tuple(feature_model.strides)
        if not strides or list(strides) != sorted(strides):
            raise CCOTError(f'feature model strides must be finest first, got {strides}')
        try:
            self.scale_factors = scale_pyramid(p.number_of_scales, p.scale_step)
        except ValueError as exc:
            raise CCOTError(f'ccot.number_of_scales, ccot.scale_step: {exc}') from None
        if p.sample_space not in SAMPLE_SPACES:
            raise CCOTError(f'ccot.sample_space must be one of {sorted(SAMPLE_SPACES)}, '
                            f'got {p.sample_space!r}')
        if p.outside_features not in OUTSIDE_FEATURES:
            raise CCOTError(f'ccot.outside_features must be one of {sorted(OUTSIDE_FEATURES)}, '
                            f'got {p.outside_features!r}')
        self._entered_cut = False   # per target: initialize() decides
        if p.train_skipping < 1:
            raise CCOTError(f'ccot.train_skipping must be >= 1, got {p.train_skipping}')
        if p.projection:
            dims = list(p.compressed_dim)
            if len(dims) != len(strides) or min(dims) < 1:
                raise CCOTError(f'ccot.compressed_dim needs one dimension >= 1 per feature block '
                                f'({len(strides)}), got {dims}')
            if p.init_gn_iter < 1:
                raise CCOTError(f'ccot.init_gn_iter must be >= 1, got {p.init_gn_iter}')
            # more than the block has: no compression, P is a learned rotation of all channels
            self.dims = [min(d, c) for d, c in zip(dims, feature_model.channels)]
        else:
            self.dims = list(feature_model.channels)
        self._initialized = False

    # ------------------------------------------------------------------ public state
    @property
    def pos(self) -> tuple[float, float]:
        """Target centre (cx, cy), colour pixels."""
        self._check()
        return self._pos

    @property
    def scale(self) -> float:
        """Target size relative to the initial box."""
        self._check()
        return self._scale / self._scale0

    @property
    def target_size(self) -> tuple[float, float]:
        """(w, h) in colour pixels."""
        self._check()
        h, w = self.base_target_sz * self._scale
        return float(w), float(h)

    @property
    def box(self) -> tuple[float, float, float, float]:
        """(x, y, w, h), top-left corner."""
        return box_from_center(self.pos, self.target_size)

    def set_scale(self, scale: float) -> None:
        """Set the scale (relative to the initial box), clamped to the reference's bounds."""
        self._check()
        try:
            value = float(scale)
        except (TypeError, ValueError):
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise CCOTError(f'scale must be a finite number > 0, got {scale!r}')
        self._scale = self._clamp_scale(value * self._scale0)

    # ------------------------------------------------------------------ initialisation
    def initialize(self, frame: Frame, box,
                   prev_frame: Optional[Frame] = None) -> dict[str, float]:
        """Set up all sizes and operators for this target and train on the first frame."""
        x, y, w, h = validate_box(box, frame.width, frame.height)
        self.model.reset()
        self.image_size = (frame.height, frame.width)
        self._pos = box_center((x, y, w, h))
        self._entered_cut = (self.p.outside_features == 'mean_if_cut'
                             and any(box_borders((x, y, w, h), frame.width, frame.height)))
        self._normalize_scale(np.array([h, w], dtype=np.float64))
        self._init_operators(self._init_sizes())
        self._init_learning()
        return self._train_first_frame(frame, prev_frame)

    def _normalize_scale(self, target_sz: np.ndarray) -> None:
        """Normalise the scale (tracker.m): the search area within [min, max]_image_sample_size."""
        p = self.p
        search_area = float(np.prod(target_sz * p.search_area_scale))
        if search_area > p.max_image_sample_size:
            scale = math.sqrt(search_area / p.max_image_sample_size)
        elif search_area < p.min_image_sample_size:
            scale = math.sqrt(search_area / p.min_image_sample_size)
        else:
            scale = 1.0
        self.base_target_sz = target_sz / scale
        self._scale0 = self._scale = scale

    def _init_sizes(self) -> list[tuple[int, int]]:
        """
        Size the sample ('odd_cells'), the per-block filters and block 1's output grid.

        Also where each block's frequencies lie on block 1's grid (row_offset, freq_index), where
        the blocks' scores are added (eq. 4). Returns the feature map sizes.
        """
        side = math.sqrt(float(np.prod(self.base_target_sz * self.p.search_area_scale)))
        self.input_size = self._odd_cells_input(side)
        self.support = float(self.input_size)  # img_support_sz (see the module docstring)
        feature_sz = [tuple(s) for s in self.model.map_sizes(self.input_size)]
        self.filter_sz = [odd_size(max(s)) for s in feature_sz]
        if any(hh != ww for hh, ww in feature_sz):
            raise CCOTError(f'feature maps of a square sample must be square, got {feature_sz}')
        if self.filter_sz[0] != max(self.filter_sz):
            raise CCOTError(f'block 1 must be the finest (largest map), got maps {feature_sz}')
        self.output_sz = self.filter_sz[0]
        self.row_offset = [(self.output_sz - n) // 2 for n in self.filter_sz]
        half1 = self.output_sz // 2 + 1
        self.freq_index = [((torch.arange(n)[:, None] + off) * half1
                            + torch.arange(n // 2 + 1)[None, :]).reshape(-1).to(self.device)
                           for n, off in zip(self.filter_sz, self.row_offset)]
        return feature_sz

    def _init_operators(self, feature_sz: list[tuple[int, int]]) -> None:
        """Build windows, DFTs, interpolation (eq. 3), label (eq. 7), regularisation (eq. 5)."""
        p, dev = self.p, self.device
        self.windows = [cosine_window(hh, ww, dev) for hh, ww in feature_sz]
        self.spectra = [HalfSpectrum(hh, ww, dev) for hh, ww in feature_sz]
        a = p.interpolation_bicubic_a
        self.interp = [interpolation_coefficients(n, a, device=dev)[:, None]
                       * interpolation_coefficients(n, a, half=True, device=dev)[None, :]
                       for n in self.filter_sz]
        sigma = (math.sqrt(float(np.prod(np.floor(self.base_target_sz)))) * p.output_sigma_factor
                 * self.output_sz / self.support)
        self.yf = gaussian_label(self.output_sz, sigma, self.filter_sz, dev)
        kernel = regularization_kernel(self.input_size, tuple(self.base_target_sz),
                                       p.reg_window_edge, p.reg_window_min, p.reg_window_power,
                                       p.reg_sparsity_threshold)
        self.reg = RegularizationOperator(kernel, dev)
        # Scale bounds (tracker.m): the sample keeps >= 5 px, the target fits in the image.
        step = p.scale_step
        self._min_scale = step ** math.ceil(math.log(5.0 / self.support) / math.log(step))
        fit = float(np.min(np.array(self.image_size) / self.base_target_sz))
        self._max_scale = step ** math.floor(math.log(fit) / math.log(step))

    def _train_first_frame(self, frame: Frame, prev_frame: Optional[Frame]) -> dict[str, float]:
        """Train on the first sample: filter and projection (ECO) or the filter alone (C-COT)."""
        sample = self._extract(frame, prev_frame, [self._region(self._pos, 1.0)])
        t1 = time.perf_counter()
        self._check_blocks(sample.blocks, 1)
        if self.p.projection:
            self._train_joint(sample.blocks)
        else:
            self._remember([b[0] for b in self._transform(sample.blocks)])
            self._solve(self.p.init_cg_iter)
        timings = dict(sample.timings)
        timings['ccot_update'] = elapsed_ms(t1)
        return timings

    # ------------------------------------------------------------------ detection
    def detect(self, frame: Frame, prev_frame: Optional[Frame],
               scale_factors: Optional[Sequence[float]] = None,
               centers: Optional[Sequence[tuple[float, float]]] = None,
               peaks: int = 1) -> Detection:
        """
        Localise the target at each centre x scale factor (one batched extract); best wins.

        ``peaks`` > 1: also the next-highest local maxima of each sample's score (at least half a
        target apart) become candidates; all candidates, best first, are in ``candidates``.
        """
        self._check()
        factors = list(self.scale_factors if scale_factors is None else scale_factors)
        cands = [self._pos] if centers is None else [(float(c[0]), float(c[1])) for c in centers]
        if not factors or not cands or not all(math.isfinite(f) and f > 0 for f in factors):
            raise CCOTError(f'detect: need >= 1 finite positive scale factor and >= 1 centre, '
                            f'got {factors!r}, {centers!r}')
        if not all(math.isfinite(v) for c in cands for v in c):
            raise CCOTError(f'detect: centres must be finite, got {centers!r}')
        pairs = [(c, f) for c in cands for f in factors]
        regions = [self._region(c, f) for c, f in pairs]
        t0 = time.perf_counter()
        sample = self._extract(frame, prev_frame, regions)
        self._check_blocks(sample.blocks, len(regions))
        xf = self._transform(sample.blocks)
        scores_f = self._sum_blocks(block_scores(self.hf, xf))
        if peaks > 1:
            half_target = max(1, round(scores_f.shape[1] / (2.0 * self.p.search_area_scale)))
            score, dy, dx, grid = score_peaks(scores_f, peaks, half_target,
                                              self.p.newton_iterations)
        else:
            score, dy, dx, grid = optimize_scores(scores_f, self.p.newton_iterations)
            score, dy, dx = score[:, None], dy[:, None], dx[:, None]
        order = sorted(((float(score[i, j]), i, j) for i in range(len(pairs))
                        for j in range(score.shape[1]) if math.isfinite(float(score[i, j]))),
                       reverse=True)
        responses = torch.fft.fftshift(grid, dim=(-2, -1)).cpu().numpy()
        found = []
        for value, i, j in order:
            (cx, cy), factor = pairs[i]
            sample_scale = self._scale * factor
            cell = self.support / self.output_sz * sample_scale  # image px per output-grid cell
            center = (min(max(cx + float(dx[i, j]) * cell, 0.0), frame.width - 1.0),
                      min(max(cy + float(dy[i, j]) * cell, 0.0), frame.height - 1.0))
            new_scale = self._clamp_scale(sample_scale)
            h, w = self.base_target_sz * new_scale
            found.append(Detection(
                center=center, size=(float(w), float(h)), scale=new_scale / self._scale0,
                score=value, response=responses[i], sample_blocks=[b[i] for b in sample.blocks],
                sample_xf=[x[i] for x in xf], sample_center=(cx, cy), sample_scale=sample_scale))
        timings = _rest_of(sample.timings, 'ccot_detect', elapsed_ms(t0))
        for d in found:
            d.timings = timings
        best = found[0]
        best.candidates = found
        return best

    def commit(self, detection: Detection) -> None:
        """Accept a detection: pos and scale <- detection."""
        self._check()
        self._pos = (float(detection.center[0]), float(detection.center[1]))
        self._scale = self._clamp_scale(detection.scale * self._scale0)

    # ------------------------------------------------------------------ update
    def update(self, frame: Frame, prev_frame: Optional[Frame],
               detection: Optional[Detection] = None) -> dict[str, float]:
        """Train on the sample at the current pos/scale (sample memory + PCG)."""
        self._check()
        t0 = time.perf_counter()
        timings: dict[str, float] = {}
        reuse = detection is not None and detection.sample_xf is not None
        if self.p.reuse_detection_sample and reuse:
            d = detection.sample_scale * self.support  # image px per period T
            shift = ((self._pos[1] - detection.sample_center[1]) / d,
                     (self._pos[0] - detection.sample_center[0]) / d)
            xf = [shift_sample(x, shift) for x in detection.sample_xf]
        else:
            sample = self._extract(frame, prev_frame, [self._region(self._pos, 1.0)])
            self._check_blocks(sample.blocks, 1)
            xf = [b[0] for b in self._transform(sample.blocks)]
            timings = sample.timings
        self._remember(xf)
        # Sparse updates (ECO): the memory takes every sample, the filter is trained only every
        # train_skipping-th update (and on every update of the first skip_after_frame frames).
        self._frame += 1
        self._since_train += 1
        if self._since_train >= self.p.train_skipping or self._frame < self.p.skip_after_frame:
            self.cg.new_frame()
            self._solve(self.p.cg_iter)
            self._since_train = 0
        return _rest_of(timings, 'ccot_update', elapsed_ms(t0))

    # ------------------------------------------------------------------ internals
    def _check(self) -> None:
        if not self._initialized:
            raise CCOTError('C-COT is not initialised: call initialize(frame, box) first')

    def _clamp_scale(self, s: float) -> float:
        return min(max(s, self._min_scale), self._max_scale)

    def _odd_cells_input(self, side: float) -> int:
        """Smallest network input >= the odd-cell size whose deepest map is odd ('odd_cells')."""
        cell = max(self.model.strides)
        size = int((1 + 2 * round(side / (2 * cell))) * cell)
        for grow in range(2 * cell + 1):
            deepest = self.model.map_sizes(size + grow)[-1]
            if all(n % 2 == 1 for n in deepest):
                return size + grow
        raise CCOTError(f'feature model gives no odd deepest map for inputs '
                        f'{size}..{size + 2 * cell}')

    def _extract(self, frame: Frame, prev_frame: Optional[Frame], regions) -> FeatureSample:
        """
        Extract the regions' feature blocks (the padding of a target cut by the border: flat).

        A target whose first box touched the image border (a person entering the view), while
        its box still crosses the border: each cell beyond the image takes its sample's mean
        over the cells inside, per channel. The replicated border (streaks fixed to the image)
        is then nothing the filter can learn as the target's and follow into the corner. Once
        the box is inside, the replicated context is C-COT's again.
        """
        sample = self.model.extract(frame, prev_frame, regions, self.input_size)
        height, width = self.image_size
        if self._entered_cut and any(box_borders(self.box, width, height)):
            blocks = []
            for b in sample.blocks:
                inside = inside_image(regions, b.shape[-2:], self.image_size).to(b)
                mean = ((b * inside).sum(dim=(-2, -1), keepdim=True)
                        / inside.sum(dim=(-2, -1), keepdim=True).clamp(min=1.0))
                blocks.append(b * inside + mean * (1.0 - inside))
            sample.blocks = blocks
        return sample

    def _region(self, center: tuple[float, float], factor: float) -> tuple[float, float, float]:
        return (center[0], center[1], self.support * self._scale * factor)

    def _check_blocks(self, blocks: list[torch.Tensor], n: int) -> None:
        want = [(n, c, w.shape[0], w.shape[1]) for c, w in zip(self.model.channels, self.windows)]
        got = [tuple(b.shape) for b in blocks]
        if got != want:
            raise CCOTError(f'feature model returned blocks {got}, expected {want}')

    def _normalized(self, blocks: list[torch.Tensor]) -> list[torch.Tensor]:
        """Per block x <- x (H W C / sum |x|^2)^(1/2), mean square 1 (extract_features)."""
        out = []
        for x in blocks:
            # A feature model fed a bad frame must not turn the filter into NaN: zero such values.
            x = torch.nan_to_num(x.to(torch.float32), nan=0.0, posinf=0.0, neginf=0.0)
            _, c, h, w = x.shape
            energy = x.square().sum(dim=(1, 2, 3), keepdim=True)
            out.append(x * torch.sqrt(h * w * c / (energy + 1e-12)))
        return out

    def _fourier(self, blocks: list[torch.Tensor], projected: bool = True) -> list[torch.Tensor]:
        """
        Projection (once learned), cosine window, centred half DFT, interpolation (eq. 3).

        P acts on channels and the later steps on every channel alike, so projecting first (fewer
        DFTs) equals projecting the interpolated spectra.
        """
        out = []
        parts = zip(blocks, self.windows, self.spectra, self.interp)
        for b, (x, window, spectrum, interp) in enumerate(parts):
            if projected and self.projection is not None:
                x = project(x, self.projection[b])
            out.append(spectrum(x * window) * interp)
        return out

    def _transform(self, blocks: list[torch.Tensor]) -> list[torch.Tensor]:
        """Feature blocks (S, C, H, W) -> the samples' half spectra (S, D, N, Nh) per block."""
        return self._fourier(self._normalized(blocks))

    def _sum_blocks(self, per_block: list[torch.Tensor]) -> torch.Tensor:
        """Add each block's (..., N_b, Nh_b) into the centre rows / first columns of block 1."""
        total = per_block[0].clone()
        for t, off in zip(per_block[1:], self.row_offset[1:]):
            total[..., off:off + t.shape[-2], :t.shape[-1]] += t
        return total


def _rest_of(stages: dict[str, float], name: str, ms: float) -> dict[str, float]:
    """
    Return ``stages`` (the feature model's) with ``name``: the ``ms`` they do not account for.

    So a call's stages add up to its time: C-COT's own work (the border padding, transforms,
    scores, candidates, training) and whatever the feature model left untimed.
    """
    out = dict(stages)
    out[name] = max(ms - sum(stages.values()), 0.0)
    return out
