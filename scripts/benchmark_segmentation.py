# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Per-frame cost of the depth segmentation on generated people frames (640 x 480).

For every frame of the people scenes with the target in view: segment from a filter box off the
truth (shifted, 15 % smaller) with the target depth of the true mask, then blend; prints the
median and 90th percentile wall time, and the process CPU time (the figure to trust on a busy
machine), plus the box error against the ground truth.
"""
import argparse
import time

from mmdff_ros.eval.generator import generate_sequence, PEOPLE_ATTRIBUTES
from mmdff_ros.params import load_params
from mmdff_ros.segmentation import DepthSegmenter, estimate_floor
import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--frames', type=int, default=60, help='frames per people scene')
    ap.add_argument('--repeats', type=int, default=5, help='timed calls per frame')
    args = ap.parse_args()
    params = load_params()
    seg = DepthSegmenter(params)
    wall, cpu, errors = [], [], []
    for attribute in PEOPLE_ATTRIBUTES:
        seq = generate_sequence(attribute, args.frames, return_masks=True)
        first = seq.frames[0]
        floor = estimate_floor(first.depth, first.intrinsics, params)
        for frame, box, mask in zip(seq.frames, seq.boxes, seq.masks):
            if box is None or not np.isfinite(frame.depth[mask]).any():
                continue
            x, y, w, h = box
            pred = (x + 0.15 * w, y + 0.05 * h, 0.85 * w, 0.85 * h)
            z = float(np.nanmedian(frame.depth[mask]))
            for _ in range(args.repeats):
                t0, c0 = time.perf_counter(), time.process_time()
                s = seg.segment(frame.depth, frame.intrinsics, pred, z, 0.1, floor, pred)
                out = seg.blend(pred, s)
                wall.append(time.perf_counter() - t0)
                cpu.append(time.process_time() - c0)
            truth = np.array([x, y, x + w, y + h])
            errors.append(np.abs(np.array([out[0], out[1], out[0] + out[2], out[1] + out[3]])
                                 - truth).max())
    wall, cpu = np.array(wall) * 1e3, np.array(cpu) * 1e3
    print(f'segment + blend over {len(errors)} frames x {args.repeats}: wall median '
          f'{np.median(wall):.2f} ms (p90 {np.percentile(wall, 90):.2f}), CPU median '
          f'{np.median(cpu):.2f} ms; blended box max edge error median {np.median(errors):.1f} '
          f'px (filter box off by 15 %)')


if __name__ == '__main__':
    main()
