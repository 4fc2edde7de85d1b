#!/usr/bin/env python3
# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
C-COT detect/update cost on realistic feature-block shapes, with random features (no CNN).

Block shapes (finest first): MobileNetV2 fused blocks 32 ch @ stride 8 + 96 ch @ stride 16,
VGG-16 fused conv3_3 / conv5_3 256 ch @ stride 4 + 512 ch @ stride 16. Prints the median
``ccot_detect`` (excluding feature extraction) and ``ccot_update`` in ms over --frames frames,
after --warmup frames that fill the sample memory (the steady state), as wall time and as process
CPU time (all threads; on a loaded shared machine the CPU time of a 1-thread run is steadier).

  .venv/bin/python scripts/benchmark_ccot.py [--frames 100] [--threads 1 2] \
      [--set ccot.n_samples=100]
"""
from __future__ import annotations

import argparse
import statistics
import time

from mmdff_ros.ccot.ccot import CCOT
from mmdff_ros.features.base import FeatureSample
from mmdff_ros.frame import Frame, Intrinsics
from mmdff_ros.params import load_params
import numpy as np
import torch

CONFIGS = {  # name: (strides, channels, target side px giving the typical network input)
    'mobilenet_v2': ((8, 16), (32, 96), 36),
    'vgg16': ((4, 16), (256, 512), 40),
}


class RandomFeatures:
    """FeatureModel stand-in: fixed random blocks (a pool of them), no image processing."""

    def __init__(self, strides, channels, pool: int = 8, seed: int = 0):
        self.strides, self.channels = tuple(strides), tuple(channels)
        self.device = torch.device('cpu')
        self._gen = torch.Generator().manual_seed(seed)
        self._pool, self._cache, self._i = pool, {}, 0

    def map_sizes(self, input_size):
        return [(input_size // s, input_size // s) for s in self.strides]

    def reset(self):
        self._i = 0

    def extract(self, frame, prev_frame, regions, input_size):
        key = (len(regions), input_size)
        if key not in self._cache:
            self._cache[key] = [[torch.rand(len(regions), c, h, w, generator=self._gen)
                                 for c, (h, w) in zip(self.channels, self.map_sizes(input_size))]
                                for _ in range(self._pool)]
        self._i += 1
        return FeatureSample(self._cache[key][self._i % self._pool], {})


def parse_overrides(items):
    out = {}
    for item in items or []:
        name, _, value = item.partition('=')
        for cast in (int, float):
            try:
                value = cast(value)
                break
            except ValueError:
                continue
        else:
            value = {'true': True, 'false': False}.get(value.lower(), value)
        out[name] = value
    return out


def bench(name, params, frames, warmup, scales):
    strides, channels, side = CONFIGS[name]
    model = RandomFeatures(strides, channels)
    frame = Frame(np.zeros((480, 640, 3), np.uint8), np.full((480, 640), 2.0, np.float32),
                  Intrinsics.default_for(640, 480))
    ccot = CCOT(params, model)
    t0 = time.perf_counter()
    ccot.initialize(frame, (300, 220, side, side))
    init_ms = (time.perf_counter() - t0) * 1e3
    factors = [params.ccot.scale_step ** e for e in range(-(scales // 2), scales - scales // 2)]
    detect, update, detect_cpu, update_cpu = [], [], [], []
    for i in range(warmup + frames):
        c0 = time.process_time()
        det = ccot.detect(frame, frame, factors)
        c1 = time.process_time()
        ccot.commit(det)
        ccot.set_scale(1.0)  # random features: keep the sample size fixed
        up = ccot.update(frame, frame, det)
        c2 = time.process_time()
        if i >= warmup:
            detect.append(det.timings['ccot_detect'])
            update.append(up['ccot_update'])
            detect_cpu.append((c1 - c0) * 1e3)
            update_cpu.append((c2 - c1) * 1e3)
    sizes = model.map_sizes(ccot.input_size)
    return {'input': ccot.input_size, 'maps': sizes, 'filters': ccot.filter_sz, 'init': init_ms,
            'detect': statistics.median(detect), 'update': statistics.median(update),
            'detect_cpu': statistics.median(detect_cpu),
            'update_cpu': statistics.median(update_cpu)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--frames', type=int, default=100, help='measured frames (median)')
    ap.add_argument('--warmup', type=int, default=None,
                    help='frames before measuring (default: ccot.n_samples)')
    ap.add_argument('--threads', type=int, nargs='+', default=[1, 2],
                    help='torch intra-op thread counts')
    ap.add_argument('--scales', type=int, nargs='+', default=[1, 3], help='scales per detect')
    ap.add_argument('--configs', nargs='+', default=list(CONFIGS), choices=list(CONFIGS))
    ap.add_argument('--set', nargs='*', metavar='NAME=VALUE',
                    help='parameter overrides, e.g. ccot.n_samples=100')
    args = ap.parse_args(argv)
    params = load_params(parse_overrides(args.set))
    warmup = params.ccot.n_samples if args.warmup is None else args.warmup
    print(f'n_samples={params.ccot.n_samples} cg_iter={params.ccot.cg_iter} '
          f'reuse_detection_sample={params.ccot.reuse_detection_sample}; '
          f'median of {args.frames} frames '
          f'after {warmup} warm-up frames')
    print(f'{"config":13s} {"thr":>3s} {"scales":>6s} {"input":>5s} {"maps":>16s} {"init ms":>8s} '
          f'{"detect ms":>9s} {"update ms":>9s} {"sum ms":>7s} {"cpu det":>7s} {"cpu upd":>7s}')
    for name in args.configs:
        for threads in args.threads:
            torch.set_num_threads(threads)
            for scales in args.scales:
                r = bench(name, params, args.frames, warmup, scales)
                maps = '+'.join(f'{h}x{w}' for h, w in r['maps'])
                print(f'{name:13s} {threads:3d} {scales:6d} {r["input"]:5d} {maps:>16s} '
                      f'{r["init"]:8.1f} '
                      f'{r["detect"]:9.2f} {r["update"]:9.2f} {r["detect"] + r["update"]:7.2f} '
                      f'{r["detect_cpu"]:7.2f} {r["update_cpu"]:7.2f}', flush=True)


if __name__ == '__main__':
    main()
