#!/usr/bin/env python3
# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Milliseconds per feature stage (flow, hha, each stream, fusion, total) per frame.

One search region per frame, centred on the ground-truth box of a generated 640x480 RGB-D
sequence (``mmdff_ros.eval.generator``), side = sqrt(prod(box * ccot.search_area_scale)),
resampled to each CNN input size. Prints a markdown table of medians.

``streams`` is what the tracker pays: one batched forward of all enabled streams. The per-stream
columns time each stream alone (its own preprocessing + trunk + conv3..; correlated: conv3.. on
the mean of the RGB and depth trunk maps), so they add up to more than the batched figure.

    python scripts/benchmark_features.py [--backbones mobilenet_v2 vgg16] [--sizes 176 208]
        [--frames 100] [--vgg-frames 20] [--modalities rgb depth correlated motion] [--threads 1]
        [--engines torch onnxruntime]

The machine may be shared: besides the wall-clock medians it prints the process CPU time of the
whole extract() (``total_cpu``), which other processes inflate less, and the load average.
"""
from __future__ import annotations

import argparse
import math
import os
import platform
import time

from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.features.streams import MMDFFFeatures, MODALITIES
from mmdff_ros.params import load_params
import numpy as np
import torch


def _ms(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, 1e3 * (time.perf_counter() - t0)


def stream_alone_ms(model: MMDFFFeatures) -> dict[str, float]:
    """Each enabled stream run by itself on the last extracted region's inputs."""
    net, pre = model.engine, model.preprocess
    times, trunks = {}, {}
    with torch.inference_mode():
        for mod in ('rgb', 'depth', 'motion'):
            if mod not in model.modalities:
                continue
            img = torch.from_numpy(np.ascontiguousarray(model.last_inputs[mod]))
            x = img.permute(2, 0, 1)[None].to(model.device)

            def run(x=x):
                inp = pre.apply(x, model.dtype).contiguous(memory_format=net.memory_format)
                c2 = net.trunk(inp)
                net.rest(c2)
                return c2
            trunks[mod], times[mod] = _ms(run)
        if 'correlated' in model.modalities:
            _, times['correlated'] = _ms(lambda: net.rest((trunks['rgb'] + trunks['depth']) * 0.5))
    return times


def benchmark(params, size: int, sequence, warmup: int = 3) -> dict[str, float]:
    model = MMDFFFeatures(params)
    scale = params.ccot.search_area_scale
    rows: dict[str, list[float]] = {}
    prev = None
    for i, (frame, box) in enumerate(zip(sequence.frames, sequence.boxes)):
        if box is None:
            continue
        x, y, w, h = box
        region = (x + w / 2, y + h / 2, math.sqrt(w * scale * h * scale))
        c0 = time.process_time()
        sample, total = _ms(lambda: model.extract(frame, prev, [region], size))
        cpu = 1e3 * (time.process_time() - c0)
        prev = frame
        if i < warmup:
            continue
        for key, value in {**sample.timings, **stream_alone_ms(model), 'total': total,
                           'total_cpu': cpu}.items():
            rows.setdefault(key, []).append(value)
    return {k: float(np.median(v)) for k, v in rows.items()} | {'n': len(rows['total'])}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--backbones', nargs='+', default=['mobilenet_v2', 'vgg16'])
    parser.add_argument('--sizes', nargs='+', type=int, default=[176, 208])
    parser.add_argument('--frames', type=int, default=100, help='timed frames per configuration')
    parser.add_argument('--vgg-frames', type=int, default=None,
                        help='frames for vgg16 (default: --frames; it is ~50x slower)')
    parser.add_argument('--modalities', nargs='+', default=list(MODALITIES))
    parser.add_argument('--attribute', default='translation', help='generated sequence type')
    parser.add_argument('--engines', nargs='+', default=None,
                        help="features.engine values to compare (default: the config's)")
    parser.add_argument('--threads', type=int, default=None,
                        help='override num_threads (torch intra-op threads; 0 = all cores)')
    args = parser.parse_args(argv)

    base = load_params({} if args.threads is None else {'num_threads': args.threads})
    print(f'# features benchmark: {platform.processor() or platform.machine()}, '
          f'torch {torch.__version__}, {base.num_threads or os.cpu_count()} threads, '
          f'device {base.device}, modalities {args.modalities}\n')
    cols = ['flow', 'hha', *[m for m in MODALITIES if m in args.modalities], 'streams', 'fusion',
            'total', 'total_cpu']
    print('| backbone | engine | input px | frames | ' + ' | '.join(cols) + ' |')
    print('|---|---|---|---|' + '---|' * len(cols))
    engines = args.engines or [base.features.engine]
    for backbone in args.backbones:
        frames = args.vgg_frames if backbone == 'vgg16' and args.vgg_frames else args.frames
        sequence = generate_sequence(args.attribute, n_frames=frames + 3)
        for size in args.sizes:
            for engine in engines:
                params = base.with_overrides({'features.backbone': backbone,
                                              'features.modalities': args.modalities,
                                              'features.engine': engine})
                med = benchmark(params, size, sequence)
                cells = [f'{med[c]:.1f}' if c in med else '-' for c in cols]
                print(f'| {backbone} | {engine} | {size} | {med["n"]} | ' + ' | '.join(cells)
                      + ' |', flush=True)
    print('\nmedian milliseconds per frame (one region); streams = the batched forward of all '
          'enabled streams; per-stream columns = that stream run alone; total_cpu = process CPU '
          f'time of extract(); load average {os.getloadavg()[0]:.1f}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
