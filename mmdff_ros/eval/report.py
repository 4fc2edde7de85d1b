# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
``benchmark_report``: one command for every accuracy and speed figure this project quotes.

Runs MMDFF (default config; the paper's VGG-16 backbone on fewer frames; the Table 1 ablation
[rgb], [rgb, depth], [rgb, depth, correlated] -- "all four" is the default row), then OpenCV's
CSRT and KCF, over the generated set (``generate_sequences``), and MMDFF with and without
segmentation, CSRT and KCF over the real development set (``data/real``, fetched and converted by
``real_set``; ``--real`` adds sequence folders to it), and writes ``docs/benchmark.md`` (results
tables, stage timings, the machine) plus plots under ``docs/``. ``--real-only`` scores the real
set alone and rewrites only its section of an existing report. The report is rewritten after
each tracker, so an interrupted run still leaves the rows done so far; ``--resume`` reuses
finished runs from the work folder.

CSRT/KCF need opencv-contrib, which must not enter the runtime environment: they run through
``evaluate`` in the interpreter given by ``--peers-python`` (default ``.venv-peers``, made by
``./run.sh report``), or in-process if this environment's OpenCV has them, else are skipped.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import platform
import subprocess
import sys
import time
from typing import Optional, Sequence

import yaml

from .datasets import find_sequences, load_sequence, RGBDSequence
from .evaluate import build_params, evaluate
from .generator import ATTRIBUTES, generate_sequence, REAL_FAILURE_ATTRIBUTES, write_vot_rgbd
from .realset import real_sequences
from .report_markdown import REAL_RUNS, render_markdown, render_real, replace_section, \
    write_plots
from .trackers import available, TRACKERS
from ..params import load_params

REPO = Path(__file__).resolve().parents[2]


@dataclass
class Run:
    """One row of the report."""

    key: str
    label: str
    tracker: str = 'mmdff'
    overrides: dict = field(default_factory=dict)
    frames: Optional[int] = None     # per sequence; None = the report's --frames


def default_runs(vgg_frames: int) -> list[Run]:
    """List the report's rows, in run order: the slow VGG-16 row last ("where time allows")."""
    return [
        # The label names the streams tracker.yaml runs (a fixed one went stale when they changed).
        Run('mmdff', f'MMDFF default ({", ".join(load_params().features.modalities)})'),
        Run('ablation-rgb', 'ablation: [rgb]', overrides={'features.modalities': ['rgb']}),
        Run('ablation-rgb-depth', 'ablation: [rgb, depth]',
            overrides={'features.modalities': ['rgb', 'depth']}),
        Run('ablation-rgb-depth-correlated', 'ablation: [rgb, depth, correlated]',
            overrides={'features.modalities': ['rgb', 'depth', 'correlated']}),
        Run('segmentation-off', 'MMDFF, segmentation off',
            overrides={'segmentation.enabled': False}),
        # the peers as OpenCV has them: no detector moving their boxes
        Run('csrt', 'OpenCV CSRT (RGB)', tracker='csrt', overrides={'detector.mode': 'off'}),
        Run('kcf', 'OpenCV KCF (RGB)', tracker='kcf', overrides={'detector.mode': 'off'}),
        Run('mmdff-vgg16', 'MMDFF, VGG-16 backbone (paper)',
            overrides={'features.backbone': 'vgg16'}, frames=vgg_frames),
    ]


# ----------------------------------------------------------------------------- machine

def _cmd(args: Sequence[str], cwd: Path = REPO) -> str:
    try:
        proc = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=60)
        return proc.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ''


def machine_description(device: str, peers_python: Optional[Path]) -> dict:
    """Describe what the figures were measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                cpu = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    mem = ''
    try:
        kb = int(Path('/proc/meminfo').read_text().split('\n')[0].split()[1])
        mem = f'{kb / 2 ** 20:.0f} GiB RAM'
    except (OSError, ValueError, IndexError):
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity') else os.cpu_count()
    import cv2
    info = {'cpu': f'{cpu}, {cores} cores usable', 'memory': mem,
            'os': f'{platform.system()} {platform.release()}',
            'python': platform.python_version(), 'opencv': cv2.__version__,
            'load_start': os.getloadavg()[0] if hasattr(os, 'getloadavg') else None}
    try:
        import torch
        info['torch'] = f'{torch.__version__}, {torch.get_num_threads()} threads'
        if device != 'cpu' and torch.cuda.is_available():
            info['gpu'] = torch.cuda.get_device_name(0)
    except ImportError:
        info['torch'] = 'not installed'
    commit = _cmd(['git', 'rev-parse', '--short', 'HEAD'])
    dirty = _cmd(['git', 'status', '--porcelain', '--untracked-files=no'])
    info['commit'] = (commit + ('+uncommitted changes' if dirty else '')) if commit else 'unknown'
    if peers_python is not None:
        info['opencv_peers'] = _cmd([str(peers_python), '-c',
                                     'import cv2; print(cv2.__version__)'])
    return info


# ----------------------------------------------------------------------------- running

def prepare_generated(folder: Path, frames: int, size: tuple[int, int], attributes: Sequence[str],
                      seed: int) -> list[Path]:
    """Write the generated set once (re-generated when the arguments change)."""
    stamp = folder / 'generated.json'
    want = {'frames': frames, 'size': list(size), 'attributes': list(attributes), 'seed': seed}
    paths = [folder / (a if seed == 0 else f'{a}_seed{seed}') for a in attributes]
    fresh = stamp.is_file() and json.loads(stamp.read_text()) == want
    if fresh and all(p.is_dir() for p in paths):
        return paths
    for attribute in attributes:
        print(f'generating {attribute} ({frames} frames)', flush=True)
        write_vot_rgbd(generate_sequence(attribute, frames, seed, size), folder / attribute
                       if seed == 0 else folder / f'{attribute}_seed{seed}')
    stamp.write_text(json.dumps(want))
    return paths


def run_peers(run: Run, seq_paths: Sequence[Path], out: Path, frames: int,
              peers_python: Path) -> dict:
    """``evaluate --tracker csrt|kcf`` in the peers interpreter (opencv-contrib)."""
    cmd = [str(peers_python), '-m', 'mmdff_ros.eval.evaluate', *map(str, seq_paths),
           '--output', str(out), '--tracker', run.tracker, '--max-frames', str(frames),
           '--no-progress']
    if run.overrides:   # the row's parameters, as a --config file (flat dotted names)
        out.mkdir(parents=True, exist_ok=True)
        (out / 'overrides.yaml').write_text(yaml.safe_dump(run.overrides))
        cmd += ['--config', str(out / 'overrides.yaml')]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f'{" ".join(cmd)} failed ({proc.returncode}): '
                           f'{proc.stderr.strip()[-800:]}')
    print(proc.stdout, flush=True)
    return json.loads((out / 'summary.json').read_text())


def _reusable(out: Path, seqs: list[RGBDSequence], frames: int) -> Optional[dict]:
    """Return a finished run's summary.json if it covers exactly these sequences and lengths."""
    try:
        summary = json.loads((out / 'summary.json').read_text())
    except (OSError, ValueError):
        return None
    want = {s.name: min(len(s), frames) for s in seqs}
    got = {name: m.get('frames') for name, m in summary.get('sequences', {}).items()}
    return summary if got == want else None


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='benchmark_report', description=__doc__.split('\n\n')[0])
    ap.add_argument('--output', default=str(REPO / 'docs' / 'benchmark.md'), help='markdown file')
    ap.add_argument('--work', default=str(REPO / 'out' / 'benchmark'),
                    help='folder for sequences and per-tracker results')
    ap.add_argument('--frames', type=int, default=150, help='frames per sequence')
    ap.add_argument('--vgg-frames', type=int, default=30,
                    help='frames per sequence for VGG-16 (slow on a CPU; its row then covers '
                    'only the start of each sequence)')
    ap.add_argument('--size', default='640x480', help='generated image size WIDTHxHEIGHT')
    ap.add_argument('--attributes', help='generated sequences (default: all but the '
                    'scenes of real failures, ' + ', '.join(REAL_FAILURE_ATTRIBUTES) + ')',
                    default=','.join(a for a in ATTRIBUTES if a not in REAL_FAILURE_ATTRIBUTES))
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--real', nargs='*', default=[],
                    help='more real sequence folders (or folders of them) for the real-set table')
    ap.add_argument('--no-real-set', action='store_true',
                    help='leave out the committed real set (data/real)')
    ap.add_argument('--real-only', action='store_true', help='score the real set alone and '
                    'rewrite only its section of --output (the rest stays as it is)')
    ap.add_argument('--runs', help='comma-separated subset of: ' + ', '.join(
        r.key for r in default_runs(0)))
    ap.add_argument('--device', choices=('cpu', 'cuda', 'auto'), default=None)
    ap.add_argument('--peers-python', default=str(REPO / '.venv-peers' / 'bin' / 'python'),
                    help='interpreter with opencv-contrib for CSRT/KCF')
    ap.add_argument('--resume', action='store_true', help='reuse finished runs in --work')
    ap.add_argument('--max-minutes', type=float,
                    help='start no further tracker once this much time has passed (its row '
                    'says so)')
    return ap


def _checked(ap: argparse.ArgumentParser, args):
    """Return the image size, attributes, every run by key and the runs asked for."""
    try:
        width, height = (int(v) for v in args.size.lower().split('x'))
    except ValueError:
        ap.error(f'--size must look like 640x480, got {args.size!r}')
    attributes = [a.strip() for a in args.attributes.split(',') if a.strip()]
    unknown = [a for a in attributes if a not in ATTRIBUTES]
    if unknown:
        ap.error(f'unknown attributes {unknown}; choose from {", ".join(ATTRIBUTES)}')
    all_runs = {r.key: r for r in default_runs(args.vgg_frames)}
    keys = [k.strip() for k in args.runs.split(',')] if args.runs else list(all_runs)
    if any(k not in all_runs for k in keys):
        ap.error(f'unknown runs {[k for k in keys if k not in all_runs]}; '
                 f'choose from {list(all_runs)}')
    return (width, height), attributes, all_runs, keys


class _Benchmark:
    """One ``benchmark_report`` invocation: its sequences, the rows done, the report file."""

    def __init__(self, args, all_runs: dict, command: str, seqs: list[RGBDSequence],
                 real_seqs: list[RGBDSequence], problems: list[str], peers: Optional[Path],
                 t_start: float):
        self.args, self.all_runs, self.command = args, all_runs, command
        self.seqs, self.real_seqs, self.problems = seqs, real_seqs, problems
        self.peers, self.t_start = peers, t_start
        self.work, self.output = Path(args.work), Path(args.output)
        self.machine = machine_description(args.device or 'auto', peers)
        self.done, self.skipped, self.done_real, self.skipped_real = {}, {}, {}, {}

    def write_report(self) -> None:
        """Rewrite the report with the rows done so far (only the real section: --real-only)."""
        machine = self.machine
        machine['load_end'] = os.getloadavg()[0] if hasattr(os, 'getloadavg') else None
        real = render_real(self.done_real, self.all_runs, self.skipped_real, self.real_seqs,
                           self.problems, machine, self.command.strip()) \
            if self.real_seqs or self.problems else []
        if self.args.real_only:
            self.output.write_text(replace_section(self.output.read_text(), real))
            return
        plots = write_plots(self.done, self.all_runs, self.seqs, self.work,
                            self.output.parent) if self.done else []
        self.output.write_text(render_markdown(
            self.done, self.all_runs, self.skipped, self.seqs, machine, self.args.frames,
            self.command.strip(), plots, time.time() - self.t_start, real))

    def score(self, key: str, sequences: list[RGBDSequence], paths: list[Path], out: Path,
              frames: int, into: dict, skipped: dict) -> None:
        """Run row ``key`` over ``sequences`` (or reuse it, or say why not), then the report."""
        args, run = self.args, self.all_runs[key]
        t0 = time.time()
        print(f'== {key}: {run.label}, {frames} frames x {len(sequences)} sequences', flush=True)
        try:
            previous = _reusable(out, sequences, frames) if args.resume else None
            if previous is not None:
                into[key] = previous
            elif args.max_minutes and time.time() - self.t_start > 60 * args.max_minutes:
                skipped[key] = f'time budget of {args.max_minutes:g} min used up'
            elif available(run.tracker):
                params = build_params(device=args.device, overrides=run.overrides)
                into[key] = evaluate(sequences, out, run.tracker, params, max_frames=frames)
            elif TRACKERS[run.tracker].environment == 'peers' and self.peers is not None:
                into[key] = run_peers(run, paths, out, frames, self.peers)
            else:
                entry = TRACKERS[run.tracker]
                skipped[key] = f'{entry.needs} not available' + (
                    ' (./run.sh report builds .venv-peers with it)'
                    if entry.environment == 'peers' else '')
        except Exception as exc:  # one failing tracker must not lose the other rows
            skipped[key] = f'{type(exc).__name__}: {exc}'.replace('|', '/')[:300]
            print(f'{key} failed: {skipped[key]}', file=sys.stderr, flush=True)
        print(f'== {key} took {time.time() - t0:.0f} s', flush=True)
        self.write_report()


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``benchmark_report`` (the module doc)."""
    ap = _parser()
    args = ap.parse_args(argv)
    t_start = time.time()
    size, attributes, all_runs, keys = _checked(ap, args)
    work, output = Path(args.work), Path(args.output)
    output.parent.mkdir(parents=True, exist_ok=True)
    work.mkdir(parents=True, exist_ok=True)
    peers = Path(args.peers_python)
    peers = peers if peers.is_file() else None

    if args.real_only and not output.is_file():
        ap.error(f'--real-only rewrites a section of an existing report; {output} is missing')
    seq_paths = [] if args.real_only else prepare_generated(
        work / 'sequences', args.frames, size, attributes, args.seed)
    real_paths, problems = ([], []) if args.no_real_set else real_sequences()
    for r in args.real:
        found = find_sequences(r)
        if not found:
            ap.error(f'--real {r}: no PTB or VOT-RGBD sequence there')
        real_paths += found
    command = 'benchmark_report ' + ' '.join(argv if argv is not None else sys.argv[1:])
    bench = _Benchmark(args, all_runs, command, [load_sequence(p) for p in seq_paths],
                       [load_sequence(p) for p in real_paths], problems, peers, t_start)
    for key in keys:
        if bench.seqs:
            bench.score(key, bench.seqs, seq_paths, work / key,
                        all_runs[key].frames or args.frames, bench.done, bench.skipped)
        if bench.real_seqs and key in REAL_RUNS:  # every frame: the real sequences are short
            bench.score(key, bench.real_seqs, real_paths, work / 'real' / key,
                        max(map(len, bench.real_seqs)), bench.done_real, bench.skipped_real)
    if args.real_only and not bench.real_seqs:
        bench.write_report()   # says why nothing was scored
    print(f'wrote {output} ({(time.time() - t_start) / 60:.1f} min)')
    for problem in problems:
        print(f'real set: left out {problem}', file=sys.stderr)
    return 0 if not bench.skipped and not bench.skipped_real else 1


if __name__ == '__main__':
    sys.exit(main())
