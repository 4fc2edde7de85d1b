# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
``train_streams``: cross-modal distillation of the depth and motion streams (ROS-free).

Gupta, Hoffman & Malik, "Cross Modal Distillation for Supervision Transfer" (CVPR 2016): a
network for a modality without labels (HHA) is trained so that its mid-level features reproduce
those of a network trained on labelled images (RGB, ImageNet) on the *paired* image of the same
scene. Here the student starts from the RGB network's own weights and only its trunk
(``Backbone.trunk``: stem .. stride 4, ``features.0-3`` of MobileNetV2, about 9 k parameters) is
trained; conv3 onwards stays shared with the frozen RGB stream, so the taps the tracker fuses are
the teacher's layers applied to adapted early features. Loss: mean squared error at the trunk
output and at both taps, each divided by the teacher's variance at that level (the three levels
weigh alike):

- depth: student(HHA of the depth crop) -> teacher(colour crop of the same region);
- motion: student(motion image of the previous and current crop) -> teacher(colour crop with
  everything but the moving target replaced by the ImageNet mean colour), so the motion stream
  answers "a moving object is here" and stays at the mean-colour response elsewhere.

Pairs are crops of generated sequences (``eval.generator``: the 12 original scenes with seeds
other than 0, the evaluation seed; the colour-weak scenes dim_light, camouflage and motion_blur
are never trained on), around the target like the tracker's search regions (jittered centre and
scale) and at random places. Deterministic for a given ``--seed`` and thread count. Writes the
adapted trunk weights of both streams (``weights.DISTILLED_FORMAT``, with a feature fingerprint
of a fixed probe input for the load test), its sha256 side file and a loss plot.
"""
from __future__ import annotations

import argparse
import copy
import math
from pathlib import Path
import sys
import time
from typing import Optional, Sequence

import numpy as np
import torch

from ..features.backbones import Backbone
from ..features.weights import DISTILLED_FORMAT, DISTILLED_STREAMS, load_backbone, \
    packaged_distilled_path, sha256_file, trunk_state_dict, WeightsError
from ..frame import Frame

# The 12 scenes of the generated set; the colour-weak ones appended after them stay unseen.
TRAIN_ATTRIBUTES = ('translation', 'full_occlusion', 'partial_occlusion', 'fast_motion',
                    'scale_change', 'illumination', 'camera_motion', 'small_target',
                    'person_crossing', 'handheld', 'distractor_crossing', 'out_of_view')
MEAN_RGB = (124, 116, 104)          # ImageNet mean colour, uint8: zero after normalisation
SEARCH_SCALE = 4.5                  # region side / target size, as ccot.search_area_scale
PROBE_SEED = 20161                  # fixed probe input of the feature fingerprint
PROBE_SIZE = 64


def _regions(box, width: int, height: int, rng: np.random.Generator, count: int):
    """``count`` square regions (cx, cy, side): tracker-like around the target, one random."""
    out = []
    for k in range(count):
        if box is None or k == count - 1:
            side = rng.uniform(0.25, 0.6) * min(width, height)
            out.append((rng.uniform(0, width), rng.uniform(0, height), side))
            continue
        x, y, w, h = box
        side = math.sqrt(w * h) * SEARCH_SCALE * math.exp(rng.normal(0, 0.25))
        jitter = rng.normal(0, 0.12, 2) * side
        out.append((x + w / 2 - 0.5 + jitter[0], y + h / 2 - 0.5 + jitter[1], side))
    return out


def _sequence_pairs(job) -> dict:
    """Pairs of one generated sequence; its own random stream (order-independent workers)."""
    from ..features.hha import HHAEncoder
    from ..features.motion import MotionImage
    from ..features.sampling import sample_patch
    from ..features.streams import _crop_intrinsics
    from .generator import ATTRIBUTES, generate_sequence
    from ..params import load_params

    attribute, seq_seed, frames, size, crop, regions_per_frame, seed = job
    params = load_params()
    hha, motion = HHAEncoder(params), MotionImage(params)
    rng = np.random.default_rng([seed, seq_seed, ATTRIBUTES.index(attribute)])
    seq = generate_sequence(attribute, frames, seq_seed, size, return_masks=True)
    pairs: dict[str, list] = {'rgb': [], 'hha': [], 'motion': [], 'motion_target': []}
    prev: Optional[Frame] = None
    for frame, box, mask in zip(seq.frames, seq.boxes, seq.masks):
        if prev is None:
            prev = frame
            continue
        height, width = frame.color.shape[:2]
        for region in _regions(box, width, height, rng, regions_per_frame):
            rgb = sample_patch(frame.color, region, crop, 'linear')
            depth = sample_patch(frame.depth, region, crop, 'nearest', outside=np.nan)
            moving = sample_patch(mask.astype(np.uint8), region, crop, 'nearest') > 0
            pairs['rgb'].append(rgb)
            pairs['hha'].append(hha.encode(frame, depth, _crop_intrinsics(frame, region, crop)))
            pairs['motion'].append(motion.compute(
                sample_patch(prev.color, region, crop, 'linear'), rgb))
            pairs['motion_target'].append(np.where(moving[..., None], rgb,
                                                   np.uint8(MEAN_RGB)).astype(np.uint8))
        prev = frame
    return pairs


def make_pairs(attributes: Sequence[str], seeds: Sequence[int], frames: int, size, crop: int,
               regions_per_frame: int, seed: int, workers: int = 1,
               progress: bool = True) -> dict:
    """
    Paired uint8 crops (N, crop, crop, 3): ``rgb``, ``hha``, ``motion``, ``motion_target``.

    The result is the same for any number of ``workers`` (processes rendering sequences).
    """
    from multiprocessing import get_context

    from tqdm import tqdm

    jobs = [(a, s, frames, tuple(size), crop, regions_per_frame, seed)
            for s in seeds for a in attributes]
    bar = {'total': len(jobs), 'desc': 'render pairs', 'unit': 'seq',
           'disable': None if progress else True}
    if workers > 1:
        with get_context('spawn').Pool(workers) as pool:
            parts = list(tqdm(pool.imap(_sequence_pairs, jobs), **bar))
    else:
        parts = list(tqdm(map(_sequence_pairs, jobs), **bar))
    return {k: np.stack([x for p in parts for x in p[k]]) for k in parts[0]}


def levels(net: Backbone, x: torch.Tensor, trunk: Optional[torch.nn.Module] = None):
    """[trunk output, shallow tap, deep tap] of ``net`` (trunk replaced by ``trunk`` if given)."""
    t = trunk(x) if trunk is not None else net.trunk(x)
    return [t] + net.rest(t)


def distillation_loss(student, target, scales) -> torch.Tensor:
    """Mean over the levels of MSE / teacher variance (Gupta et al.: L2 on mid-level features)."""
    return sum(((s - t) ** 2).mean() / v for s, t, v in zip(student, target, scales)) / len(scales)


class Distiller:
    """One stream's student trunk against the frozen teacher (the RGB backbone)."""

    def __init__(self, teacher: Backbone, preprocess, lr: float):
        self.teacher = teacher.eval().requires_grad_(False)
        self.preprocess = preprocess
        # BN statistics stay frozen (eval mode) and fold into the convolutions at load time;
        # the convolutions and BN affine parameters of the trunk learn.
        self.trunk = copy.deepcopy(teacher.features[:teacher._split]).eval().requires_grad_(True)
        self.optimizer = torch.optim.Adam(self.trunk.parameters(), lr=lr)

    def inputs(self, images: np.ndarray) -> torch.Tensor:
        """(N, n, n, 3) uint8 -> normalised network input."""
        return self.preprocess.apply(torch.from_numpy(images).permute(0, 3, 1, 2))

    @torch.no_grad()
    def targets(self, images: np.ndarray) -> list[torch.Tensor]:
        """Return the teacher's levels on the target images (no gradient)."""
        return levels(self.teacher, self.inputs(images))

    def loss(self, images: np.ndarray, target, scales) -> torch.Tensor:
        """Distillation loss of the student on ``images`` against the teacher's ``target``."""
        return distillation_loss(levels(self.teacher, self.inputs(images), self.trunk),
                                 target, scales)

    def step(self, images: np.ndarray, target, scales) -> float:
        """One Adam step on a batch; returns its loss."""
        self.optimizer.zero_grad(set_to_none=True)
        loss = self.loss(images, target, scales)
        loss.backward()
        self.optimizer.step()
        return float(loss.detach())


def probe_image() -> np.ndarray:
    """Return the fixed fingerprint input: smoothed uniform noise, (1, 64, 64, 3) uint8."""
    import cv2
    rng = np.random.default_rng(PROBE_SEED)
    noise = rng.integers(0, 256, (PROBE_SIZE, PROBE_SIZE, 3), dtype=np.uint8)
    return cv2.GaussianBlur(noise, (0, 0), 1.5)[None]


def fingerprint(net: Backbone, trunk, preprocess) -> list[float]:
    """Sum, sum of squares and four values of each level on :func:`probe_image` (float64)."""
    with torch.no_grad():
        x = preprocess.apply(torch.from_numpy(probe_image()).permute(0, 3, 1, 2))
        out = []
        for level in levels(net, x, trunk):
            v = level.double().flatten()
            out += [float(v.sum()), float((v * v).sum())] + [float(a) for a in v[::v.numel() // 4]
                                                             [:4]]
    return out


def _batches(n: int, batch: int, rng: np.random.Generator):
    while True:
        order = rng.permutation(n)
        for i in range(0, n - batch + 1, batch):
            yield order[i:i + batch]


def train(args) -> dict:
    """Render the pairs, distil each stream, write the weight file; returns the run's record."""
    from tqdm import tqdm

    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    torch.use_deterministic_algorithms(True)
    teacher, preprocess, origin = load_backbone(args.backbone)
    t0 = time.perf_counter()
    data = make_pairs(TRAIN_ATTRIBUTES, args.seeds, args.frames, (args.width, args.height),
                      args.crop, args.regions, args.seed, args.workers)
    render_s = time.perf_counter() - t0
    n = len(data['rgb'])
    n_val = max(n // 10, 1)
    rng = np.random.default_rng(args.seed)
    perm = rng.permutation(n)
    val, tr = perm[:n_val], perm[n_val:]
    sources = {'depth': ('hha', 'rgb'), 'motion': ('motion', 'motion_target')}
    record = {'losses': {}, 'val': {}, 'step_ms': {}, 'samples': n, 'render_s': render_s}
    trunks = {}
    for stream in args.streams:
        student_key, target_key = sources[stream]
        d = Distiller(teacher, preprocess, args.lr)
        targets = d.targets(data[target_key])
        # Teacher variance per level over the training pairs: the loss scale of that level.
        scales = [float(t[tr].var()) for t in targets]
        x_tr, x_val = data[student_key][tr], data[student_key][val]
        t_val = [t[val] for t in targets]
        with torch.no_grad():
            val_before = float(d.loss(x_val, t_val, scales))
        t_tr = [t[tr] for t in targets]
        losses = []
        batches = _batches(len(tr), min(args.batch, len(tr)), rng)
        t1 = time.perf_counter()
        for _ in tqdm(range(args.steps), desc=f'distil {stream}', unit='step'):
            idx = next(batches)
            losses.append(d.step(x_tr[idx], [t[idx] for t in t_tr], scales))
        record['step_ms'][stream] = 1e3 * (time.perf_counter() - t1) / args.steps
        with torch.no_grad():
            val_after = float(d.loss(x_val, t_val, scales))
        record['losses'][stream] = losses
        record['val'][stream] = (val_before, val_after)
        trunks[stream] = d.trunk
        print(f'{stream}: held-out loss {val_before:.4f} (ImageNet trunk) -> {val_after:.4f} '
              f'(distilled), {record["step_ms"][stream]:.0f} ms/step')
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    torch.save({'format': DISTILLED_FORMAT, 'backbone': args.backbone, 'teacher': origin,
                'streams': {s: trunk_state_dict(teacher, t) for s, t in trunks.items()},
                'fingerprint': {s: fingerprint(teacher, t, preprocess) for s, t in trunks.items()},
                'config': {k: v for k, v in vars(args).items() if k != 'output'},
                'held_out_loss': record['val']}, out)
    digest = sha256_file(out)
    out.with_name(out.name + '.sha256').write_text(f'{digest}  {out.name}\n')
    print(f'wrote {out} ({out.stat().st_size / 1e3:.0f} kB, sha256 {digest})')
    if args.plot:
        plot_losses(record, args.plot)
    return record


def plot_losses(record: dict, path: str) -> None:
    """Training loss per step (and its running mean) of each stream, held-out loss marked."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for k, (stream, losses) in enumerate(record['losses'].items()):
        colour = f'C{k}'
        ax.plot(losses, color=colour, alpha=0.3, lw=0.8)
        w = min(25, len(losses))
        ax.plot(np.arange(w - 1, len(losses)), np.convolve(losses, np.ones(w) / w, 'valid'),
                color=colour, label=f'{stream} (running mean)')
        before, after = record['val'][stream]
        ax.scatter([0, len(losses) - 1], [before, after], color=colour, marker='x',
                   label=f'{stream} held-out {before:.2f} -> {after:.2f}')
    ax.set_xlabel('step')
    ax.set_ylabel('loss (MSE / teacher variance)')
    ax.set_title('Cross-modal distillation of the stream trunks')
    ax.legend(fontsize=7)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: Optional[list[str]] = None) -> int:
    """Console script ``train_streams``."""
    ap = argparse.ArgumentParser(
        prog='train_streams',
        description='Cross-modal distillation (Gupta et al. 2016) of the depth and motion '
                    'stream trunks from the frozen RGB stream, on generated RGB-D pairs.')
    ap.add_argument('--backbone', default='mobilenet_v2', choices=('mobilenet_v2',))
    ap.add_argument('--streams', default=','.join(DISTILLED_STREAMS),
                    help='comma-separated subset of ' + ', '.join(DISTILLED_STREAMS))
    ap.add_argument('--output', default=str(packaged_distilled_path('mobilenet_v2')),
                    help='weight file (a .sha256 side file is written next to it)')
    ap.add_argument('--plot', default='docs/distillation_loss.png', help='loss plot (empty: none)')
    ap.add_argument('--seeds', default='1,2', help='generator seeds of the training sequences')
    ap.add_argument('--frames', type=int, default=12, help='frames per training sequence')
    ap.add_argument('--width', type=int, default=320)
    ap.add_argument('--height', type=int, default=240)
    ap.add_argument('--crop', type=int, default=48, help='network input side of the pairs (px)')
    ap.add_argument('--regions', type=int, default=6, help='regions per frame')
    ap.add_argument('--steps', type=int, default=200, help='optimiser steps per stream')
    ap.add_argument('--batch', type=int, default=16)
    ap.add_argument('--lr', type=float, default=1e-3, help='Adam learning rate')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--workers', type=int, default=2, help='processes rendering the pairs')
    ap.add_argument('--threads', type=int, default=1,
                    help='torch threads (the result depends on it in the last bits)')
    args = ap.parse_args(argv)
    args.streams = [s.strip() for s in args.streams.split(',') if s.strip()]
    if not args.streams or any(s not in DISTILLED_STREAMS for s in args.streams):
        ap.error(f'--streams: choose from {", ".join(DISTILLED_STREAMS)}')
    try:
        args.seeds = [int(s) for s in args.seeds.split(',')]
    except ValueError:
        ap.error(f'--seeds must be comma-separated integers, got {args.seeds!r}')
    if 0 in args.seeds:
        ap.error('--seeds: seed 0 is the evaluation set; train on other seeds')
    if args.crop < 32 or args.steps < 1 or args.batch < 1 or args.frames < 2:
        ap.error('need --crop >= 32, --steps >= 1, --batch >= 1, --frames >= 2')
    try:
        train(args)
    except WeightsError as exc:
        print(f'train_streams: error: {exc}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
