#!/usr/bin/env python3
# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

r"""
benchmark_node_faults: the tracker node against a faulty camera process, beside the clean run.

Runs scripts/benchmark_node.py once per fault and run (``--faults``, scripts/camera_faults.py;
``none`` is the clean stream and always runs) with the same camera options, and prints one
row per fault: the runs, frames answered, success of the answered frames (min / median / max
over the runs), of those after the fault's window, the node's state at the end, and whether
the answered frames stay within ``MAX_GAP`` of the clean run's median in every run (issue 31).

  PYTHONPATH=$PWD python scripts/benchmark_node_faults.py \\
      --sequence ~/.cache/mmdff_ros/real/visp_castel_keep --loops 6 --runs 3 \\
      --faults malformed,dropout,stall -- --rate 10 --camera-qos reliable
Options after ``--`` go to benchmark_node. Each run's JSON is kept under --output.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
from typing import Any, Optional, Sequence

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import benchmark_node  # noqa: E402, I100
from camera_faults import FAULTS  # noqa: E402

MAX_GAP = 0.02   # success of the answered frames at most this below the clean run's


def _spread(values: Sequence[Optional[float]]) -> str:
    v = [x for x in values if x is not None]
    if not v:
        return 'n/a'
    return f'{min(v):.3f} / {float(np.median(v)):.3f} / {max(v):.3f}'


def row(name: str, reports: Sequence[dict[str, Any]], clean: Optional[float]) -> str:
    """One markdown row for a fault's runs; ``clean``: the clean runs' median success."""
    ok = [r['accuracy']['success_answered'] for r in reports]
    after = [r['fault']['success_answered_after'] for r in reports]
    answered = [f'{r["answered"]}/{r["sent"]}' for r in reports]
    states = sorted({str(r['fault']['state_end']) for r in reports})
    held = (clean is not None and all(s is not None and s >= clean - MAX_GAP for s in ok))
    return (f'| {name} | {len(reports)} | {", ".join(answered)} | {_spread(ok)} | '
            f'{_spread(after)} | {", ".join(states)} | {"yes" if held else "NO"} |')


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    passthrough = argv[argv.index('--') + 1:] if '--' in argv else []
    argv = argv[: argv.index('--')] if '--' in argv else argv
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--sequence', required=True, help='sequence folder (PTB / VOT-RGBD)')
    ap.add_argument('--loops', type=int, default=4, help='passes over the sequence')
    ap.add_argument('--runs', type=int, default=1, help='runs per fault')
    ap.add_argument('--faults', default=','.join(FAULTS[1:]),
                    help='comma-separated (default: all of camera_faults.FAULTS)')
    ap.add_argument('--output', type=Path, default=Path('out/benchmark_node_faults'))
    args = ap.parse_args(argv)
    faults = ['none'] + [f for f in args.faults.split(',') if f and f != 'none']
    unknown = set(faults) - set(FAULTS)
    if unknown:
        ap.error(f'unknown fault(s) {", ".join(sorted(unknown))}')
    results: dict[str, list[dict[str, Any]]] = {}
    for name in faults:
        for run in range(args.runs):
            out = args.output / f'{name.replace(":", "-")}-{run}.json'
            node_args = benchmark_node.build_parser().parse_args(
                ['--sequence', args.sequence, '--loops', str(args.loops), '--fault', name,
                 '--output', str(args.output / 'logs'), *passthrough])
            report = benchmark_node.run(node_args)
            report.pop('frames', None)
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(json.dumps(report))
            print(f'{name} run {run}: success {report["accuracy"]["success_answered"]}, '
                  f'answered {report["answered"]}/{report["sent"]}', flush=True)
            results.setdefault(name, []).append(report)
    clean = [r['accuracy']['success_answered'] for r in results['none']]
    clean_median = float(np.median([c for c in clean if c is not None])) if any(
        c is not None for c in clean) else None
    print('| fault | runs | answered / sent | success answered min / median / max | '
          'after the fault | state at the end | within 0.02 of clean |')
    print('|---|---|---|---|---|---|---|')
    for name, reports in results.items():
        print(row(name, reports, clean_median))
    return 0


if __name__ == '__main__':
    sys.exit(main())
