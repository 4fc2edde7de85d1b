#!/usr/bin/env python3
# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
benchmark_real_failures: the generated scenes of the real failures, every seed.

The scenes that reproduce what failed on real recordings (``generator.REAL_FAILURE_ATTRIBUTES``): a
rigid object on a table and on a shelf (100 frames, seeds 0-3 by default) and people near a high
camera at 6 fps (40 frames, seeds 0-19: a single seed there decides the mean, one that is lost
moves the mean of four by 23 points; seeds 10-19 were added after the default at f87fa54 had been
chosen on seeds 0-9, as seeds it was not tuned on). Each seed is scored with the default
configuration (or ``--config``), with the segmentation off, and with OpenCV's CSRT when an
interpreter with opencv-contrib is given (``./run.sh real-failures`` gives it ``.venv-peers``).
Prints SR / AUC per scene and seed, the mean per scene, and the figures the scenes are held to: on
table_top and shelf the default at least as good as the segmentation off on every seed; on
people_near_camera a mean success rate of 80 % and CSRT's + 20 points.

  ./run.sh real-failures [--people-seeds 0-19] [--rigid-seeds 0-3] [--config my.yaml]
"""
from __future__ import annotations

import argparse
from pathlib import Path
import sys
import tempfile
from typing import Optional, Sequence

PEOPLE_TARGET = 0.80     # mean success rate over the seeds ...
PEOPLE_MARGIN = 0.20     # ... and at least this above CSRT's


def seed_list(text: str) -> list[int]:
    """Parse '0-3', '0,2,5' or '1' into a list of seeds."""
    seeds: list[int] = []
    try:
        for part in text.split(','):
            lo, _, hi = part.partition('-')
            seeds += list(range(int(lo), int(hi or lo) + 1))
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected seeds like 0-9 or 0,2,5, got {text!r}')
    if not seeds or min(seeds) < 0:
        raise argparse.ArgumentTypeError(f'expected seeds >= 0, got {text!r}')
    return seeds


def scene_of(name: str) -> tuple[str, int]:
    """Split a generated sequence's name into (scene, seed): 'shelf_seed2' -> ('shelf', 2)."""
    scene, _, seed = name.rpartition('_seed')
    return (scene, int(seed)) if scene and seed.isdigit() else (name, 0)


def per_scene(summaries: dict[str, dict]) -> dict[str, dict[int, dict[str, tuple[float, float]]]]:
    """Regroup evaluate summaries {run: summary.json} as {scene: {seed: {run: (SR, AUC)}}}."""
    out: dict[str, dict[int, dict[str, tuple[float, float]]]] = {}
    for run, summary in summaries.items():
        for name, m in summary['sequences'].items():
            scene, seed = scene_of(name)
            out.setdefault(scene, {}).setdefault(seed, {})[run] = (m['success_rate'], m['auc'])
    return out


def criteria(table: dict, default: str = 'default', off: str = 'segmentation off',
             peer: str = 'CSRT') -> list[str]:
    """Return the lines saying how the scenes meet the figures they are held to."""
    lines = []
    for scene in ('table_top', 'shelf'):
        seeds = table.get(scene, {})
        pairs = [(s, r[default], r[off]) for s, r in sorted(seeds.items())
                 if default in r and off in r]
        if not pairs:
            continue
        worse = [f'seed {s} ({d[0] * 100:.1f}/{d[1] * 100:.1f} < {o[0] * 100:.1f}/'
                 f'{o[1] * 100:.1f})' for s, d, o in pairs if d[0] < o[0] or d[1] < o[1]]
        lines.append(f'{scene}: default >= segmentation off in SR and AUC on every seed '
                     f'({len(pairs)}): ' + ('yes' if not worse else 'NO, ' + ', '.join(worse)))
    people = table.get('people_near_camera', {})
    rates = [r[default][0] for _, r in sorted(people.items()) if default in r]
    if rates:
        mean = sum(rates) / len(rates)
        line = (f'people_near_camera: mean SR {mean * 100:.1f} % over {len(rates)} seeds, '
                f'target >= {PEOPLE_TARGET * 100:.0f}: {"yes" if mean >= PEOPLE_TARGET else "NO"}')
        peers = [r[peer][0] for _, r in sorted(people.items()) if peer in r]
        if len(peers) == len(rates):
            pmean = sum(peers) / len(peers)
            ok = mean >= pmean + PEOPLE_MARGIN
            line += (f'; {peer} {pmean * 100:.1f} %, target >= {peer} + '
                     f'{PEOPLE_MARGIN * 100:.0f}: {"yes" if ok else "NO"}')
        lines.append(line)
    return lines


def format_table(table: dict, runs: Sequence[str]) -> str:
    """Markdown table: one row per scene and seed, SR / AUC (%) per run; a mean row per scene."""
    rows = ['| scene | seed | ' + ' | '.join(runs) + ' |', '|---|---|' + '---|' * len(runs)]
    for scene, seeds in table.items():
        for seed, r in sorted(seeds.items()):
            cells = [f'{r[k][0] * 100:.1f} / {r[k][1] * 100:.1f}' if k in r else '–'
                     for k in runs]
            rows.append(f'| {scene} | {seed} | ' + ' | '.join(cells) + ' |')
        means = []
        for k in runs:
            vals = [r[k] for r in seeds.values() if k in r]
            means.append(f'{sum(v[0] for v in vals) / len(vals) * 100:.1f} / '
                         f'{sum(v[1] for v in vals) / len(vals) * 100:.1f}' if vals else '–')
        rows.append(f'| **{scene}** | mean | ' + ' | '.join(means) + ' |')
    return '\n'.join(rows)


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--people-seeds', type=seed_list, default=seed_list('0-19'))
    ap.add_argument('--rigid-seeds', type=seed_list, default=seed_list('0-3'))
    ap.add_argument('--people-frames', type=int, default=40)
    ap.add_argument('--rigid-frames', type=int, default=100)
    ap.add_argument('--config', help='parameters YAML for the default row (tracker.yaml format, '
                    'any subset); the segmentation-off row adds segmentation.enabled: false')
    ap.add_argument('--peers-python', type=Path,
                    help='interpreter with opencv-contrib for the CSRT row (none: no CSRT row)')
    ap.add_argument('--work', type=Path, default=None,
                    help='folder for the generated sequences and results (default: a '
                    'temporary one; give one to keep the sequences between runs)')
    args = ap.parse_args(argv)

    from mmdff_ros.eval.datasets import load_sequence
    from mmdff_ros.eval.evaluate import build_params, evaluate
    from mmdff_ros.eval.generator import NEAR_PEOPLE_ATTRIBUTES, SUPPORT_ATTRIBUTES
    from mmdff_ros.eval.report import default_runs, prepare_generated, run_peers
    report_runs = {run.key: run for run in default_runs(vgg_frames=0)}

    with tempfile.TemporaryDirectory() as tmp:
        work = args.work or Path(tmp)
        paths = []
        for attributes, frames, seeds in ((SUPPORT_ATTRIBUTES, args.rigid_frames,
                                           args.rigid_seeds),
                                          (NEAR_PEOPLE_ATTRIBUTES, args.people_frames,
                                           args.people_seeds)):
            for seed in seeds:
                folder = work / 'sequences' / f'{"_".join(attributes)}_{frames}_seed{seed}'
                folder.mkdir(parents=True, exist_ok=True)
                paths += prepare_generated(folder, frames, (640, 480), attributes, seed)
        sequences = [load_sequence(p) for p in paths]
        params = build_params(args.config)
        summaries = {
            'default': evaluate(sequences, work / 'default', 'mmdff', params, quiet=True,
                                progress=False),
            'segmentation off': evaluate(
                sequences, work / 'segmentation-off', 'mmdff',
                params.with_overrides(report_runs['segmentation-off'].overrides), quiet=True,
                progress=False)}
        if args.peers_python is not None:
            frames = max(args.people_frames, args.rigid_frames)
            summaries['CSRT'] = run_peers(report_runs['csrt'], paths, work / 'csrt', frames,
                                          args.peers_python)
    table = per_scene(summaries)
    print(f'SR / AUC in %, {"default" if not args.config else args.config} configuration\n')
    print(format_table(table, list(summaries)))
    print()
    for line in criteria(table):
        print(line)
    return 0


if __name__ == '__main__':
    sys.exit(main())
