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
import datetime
import json
import os
from pathlib import Path
import platform
import subprocess
import sys
import time
from typing import Optional, Sequence

import numpy as np
import yaml

from . import metrics
from .datasets import find_sequences, load_sequence, RGBDSequence
from .evaluate import build_params, evaluate, STAGES
from .generator import ATTRIBUTES, generate_sequence, REAL_FAILURE_ATTRIBUTES, write_vot_rgbd
from .realset import real_sequences
from .trackers import available, TRACKERS
from ..params import load_params

REPO = Path(__file__).resolve().parents[2]
# PTB success rates of the paper's Table 1
PAPER_TABLE1 = {'ablation-rgb': 0.73, 'ablation-rgb-depth': 0.77,
                'ablation-rgb-depth-correlated': 0.79, 'mmdff': 0.84}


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


# The rows run on the real set: the default, what the default changed last, the two peers.
REAL_RUNS = ('mmdff', 'segmentation-off', 'csrt', 'kcf')
REAL_HEADING = '## Real RGB-D development set'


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


def read_predictions(path: Path) -> list:
    boxes = []
    for line in path.read_text().split():
        vals = [float(v) for v in line.split(',')]
        boxes.append(None if any(np.isnan(vals)) else tuple(vals))
    return boxes


# ----------------------------------------------------------------------------- report

def _f(v, pct=True) -> str:
    if v is None:
        return '–'
    return f'{v * 100:.1f}' if pct else f'{v:.2f}'


def write_plots(done: dict, runs: dict, seqs: list[RGBDSequence], work: Path,
                docs: Path) -> list[str]:
    """Pooled success plot per tracker and a per-sequence success-rate chart."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    names = []
    fig, ax = plt.subplots(figsize=(7, 5))
    for key, summary in done.items():
        preds, gts = [], []
        for seq in seqs:
            p = work / key / seq.name / 'predictions.txt'
            if p.is_file():
                boxes = read_predictions(p)
                preds += boxes
                gts += seq.groundtruth[:len(boxes)]
        if not preds:
            continue
        curve = metrics.success_curve(preds, gts)
        ax.plot(metrics.AUC_THRESHOLDS, curve, lw=2 if runs[key].tracker == 'mmdff' else 1.5,
                ls='-' if runs[key].tracker == 'mmdff' else '--',
                label=f'{key} [{np.nanmean(curve) * 100:.1f}]')
    ax.set(xlabel='overlap threshold', ylabel='success rate', xlim=(0, 1), ylim=(0, 1.02),
           title='Success plot, all sequences pooled [AUC %]')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc='lower left')
    fig.tight_layout()
    fig.savefig(docs / 'benchmark_success.png', dpi=110)
    plt.close(fig)
    names.append('benchmark_success.png')

    seq_names = [s.name for s in seqs]
    fig, ax = plt.subplots(figsize=(max(7, 1.2 * len(seq_names)), 4.5))
    width = 0.8 / max(len(done), 1)
    for i, (key, summary) in enumerate(done.items()):
        vals = [(summary['sequences'].get(n) or {}).get('success_rate') or 0.0 for n in seq_names]
        ax.bar(np.arange(len(seq_names)) + (i - (len(done) - 1) / 2) * width, vals, width,
               label=key)
    ax.set_xticks(np.arange(len(seq_names)), seq_names, rotation=25, ha='right', fontsize=8)
    ax.set(ylabel='PTB success rate', ylim=(0, 1.05), title='Success rate per sequence')
    ax.legend(fontsize=7, ncol=2)
    ax.grid(axis='y', alpha=0.3)
    fig.tight_layout()
    fig.savefig(docs / 'benchmark_sequences.png', dpi=110)
    plt.close(fig)
    names.append('benchmark_sequences.png')
    return names


# The node benchmark is a separate script (three processes, no evaluate run): described here
# so the figures it prints have their definitions beside the offline ones.
NODE_BENCHMARK = [
    '## Live node: `scripts/benchmark_node.py`', '',
    'What a user gets from the `tracker` node fed by a camera driver in another process '
    '(`./run.sh benchmark-node --help`). Three processes: the node (`python -m '
    'mmdff_ros.ros.node`, what the installed `tracker` runs, parameters on its command line); a '
    'camera that publishes a generated sequence at `--rate` Hz (default 30) as a registered '
    'RGB-D driver does (raw 640x480 rgb8, aligned 16UC1 depth, camera_info, sensor-data QoS, '
    'each frame stamped with its capture time; every frame is serialized before the clock '
    'starts and sending only patches the stamp, so the camera costs what a C++ driver costs); '
    'and the listener (the script itself: `~/bbox`, `~/status`, `/diagnostics`, CPU and memory '
    'of the others from /proc). The listener is not the camera process so that its callbacks '
    'never delay the camera; it measures its own CPU (two small messages per answered frame).',
    '',
    '- **results/s**: answered frames per second of capture time, from the first result on; '
    '**answered**: the fraction of the frames sent from then on that got a `~/bbox`;',
    '- **latency**: capture stamp to `~/bbox` received, p50 / p95 / max;',
    "- **dropped**: frames never answered, and the node's own counters from `/diagnostics` "
    '(busy drops, samples the middleware reported lost);',
    '- **first result**: initial box sent (`initial_bbox`, or `--init topic` for '
    '`~/init_roi` sent `--init-after` s into the stream) to the first tracking result;',
    "- **CPU %** of each process over the stream (100 % = one core) and of the tracker's busiest "
    'threads; **RSS** of the tracker when ready, at the first result and at the end (`--duration '
    '600` for the 10-minute check: passes alternate forwards and backwards, so the motion and '
    'the ground truth stay valid);',
    '- **success rate** (PTB, IoU > 0.5) of the answered frames, and of every frame holding the '
    'last box received (what a consumer has);',
    '- `--num-threads`, `--param NAME:=VALUE`, `--json FILE`; `--py-spy FILE` profiles the node '
    'during the stream (every thread, idle ones too; `--py-spy-args=--gil` for the GIL holder).',
    '',
    "Transport: with rmw_fastrtps's default profile the writer's shared-memory segment "
    '(512 KiB) is smaller than one colour frame, and at 30 Hz most frames are lost before the '
    "node takes them (the node's `lost ...` counters). `config/fastdds_large_frames.xml` (32 MiB "
    "segment) fixes that; it must be used by the driver's process: "
    '`FASTRTPS_DEFAULT_PROFILES_FILE=$PWD/config/fastdds_large_frames.xml` for the benchmark (it '
    'passes its environment on) and for a real driver and node. The report names the profile.',
    '']


def render_real(done: dict, runs: dict, skipped: dict, seqs: list[RGBDSequence],
                problems: Sequence[str], machine: dict, command: str) -> list[str]:
    """Return the real-set section: SR and AUC per sequence and tracker, and pooled."""
    keys = [k for k in REAL_RUNS if k in runs]
    lines = [REAL_HEADING, '',
             f'Scored by `{command}` on {datetime.datetime.now():%Y-%m-%d %H:%M}, commit '
             f'{machine.get("commit")}, {machine.get("cpu")} (load average '
             f'{machine.get("load_start") or 0:.1f}). Real recordings (`data/real/*/SOURCE.md`: '
             'static Asus Xtion in a classroom, people at about 2 fps; the Bonn RGB-D Dynamic '
             '"crowd" recording, people at 30 fps from a hand-held camera; hand-held RealSense '
             'SR300 over a castle model), fetched and converted by `real_set`, ground truth '
             'labelled from depth / '
             'flow proposals and checked by eye (`label_sequence`). Every frame of each '
             'sequence. SR: PTB success rate (IoU > 0.5; an absent target counts if the tracker '
             'reports it absent); AUC: OTB success-plot area (visible-target frames); in %. '
             '"all": every frame pooled (frame-weighted).', '',
             '| sequence | frames | absent | '
             + ' | '.join(f'{runs[k].label}: SR | AUC' for k in keys) + ' |',
             '|---|---:|---:|' + '---:|---:|' * len(keys)]

    def cells(metrics_of) -> str:
        out = []
        for k in keys:
            m = metrics_of(done[k]) if k in done else None
            out += [_f(m.get('success_rate')), _f(m.get('auc'))] if m else ['–', '–']
        return ' | '.join(out)
    for s in seqs:
        absent = sum(b is None for b in s.groundtruth)
        lines.append(f'| {s.name} | {len(s)} | {absent} | '
                     + cells(lambda d, n=s.name: d['sequences'].get(n)) + ' |')
    lines.append(f'| **all** | {sum(len(s) for s in seqs)} | '
                 f'{sum(b is None for s in seqs for b in s.groundtruth)} | '
                 + cells(lambda d: d['overall']) + ' |')
    notes = [f'- {runs[k].label}: not run: {skipped[k]}' for k in keys if k in skipped]
    notes += [f'- left out (source not available): {p}' for p in problems]
    return lines + [''] + (notes + [''] if notes else [])


def replace_section(text: str, section: Sequence[str]) -> str:
    """
    Put ``section`` (its first line a '## ' heading) in place of the same section of ``text``.

    Without one it goes before '## Plots', else at the end.
    """
    lines = text.splitlines()
    heading = section[0]
    if heading in lines:
        start = lines.index(heading)
        end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith('## ')),
                   len(lines))
    else:
        start = end = lines.index('## Plots') if '## Plots' in lines else len(lines)
    return '\n'.join(lines[:start] + list(section) + lines[end:]) + '\n'


def render_markdown(done: dict, runs: dict, skipped: dict, seqs: list[RGBDSequence],
                    machine: dict, frames: int, command: str, plots: list[str],
                    elapsed_s: float, real: Sequence[str] = ()) -> str:
    seq_names = [s.name for s in seqs]
    lines = ['# Benchmark report', '',
             f'Generated by `{command}` on {datetime.datetime.now():%Y-%m-%d %H:%M} '
             f'({elapsed_s / 60:.0f} min). Every accuracy or speed figure this project quotes '
             'comes from this file; re-create it with `./run.sh report`.', '',
             '**Machine:** ' + '; '.join(f'{k} {v}' for k, v in machine.items()
                                         if k not in ('load_start', 'load_end') and v), '',
             f'**Load average** (1 min) at start {machine.get("load_start", 0):.1f}, at end '
             f'{machine.get("load_end", 0):.1f}: speed figures are only as quiet as the '
             'machine.', '',
             '## Sequences', '',
             '| sequence | frames | attribute | frames with the target absent '
             '| median target size (px) |',
             '|---|---:|---|---:|---:|']
    for s in seqs:
        boxes = [b for b in s.groundtruth if b is not None]
        size = (f'{np.median([b[2] for b in boxes]):.0f} x {np.median([b[3] for b in boxes]):.0f}'
                if boxes else '–')
        attribute = s.name if s.name in ATTRIBUTES else f'real ({s.layout})'
        lines.append(f'| {s.name} | {len(s)} | {attribute} | '
                     f'{sum(b is None for b in s.groundtruth)} | {size} |')
    lines += ['', f'Generated sequences: `generate_sequences` (ray-cast room, textured cuboids, '
              'Kinect-like depth; exact ground truth, see `mmdff_ros/eval/generator.py`). '
              f'Each tracker runs the first {frames} frames of each sequence unless its row says '
              'otherwise.', '',
              '## Results', '',
              'SR: PTB success rate (IoU > 0.5; an absent target counts only if the tracker '
              'reports it absent). AUC: OTB success-plot area (thresholds 0:0.05:1, '
              'visible-target frames). P@20: centre error <= 20 px. F: VOT long-term F-score '
              '(tracker score as confidence). All in %, pooled over all frames (frame-weighted). '
              'fps: track() calls only. The last columns are the SR per sequence.', '',
              '| tracker | frames/seq | SR | AUC | P@20 | F | fps | ' + ' | '.join(seq_names)
              + ' |',
              '|---|---:|---:|---:|---:|---:|---:|' + '---:|' * len(seq_names)]
    for key in runs:  # the report's row order, whatever order the runs finished in
        if key in skipped:
            lines.append(f'| {runs[key].label} | – | not run: {skipped[key]} |'
                         + ' |' * (5 + len(seq_names)))
        if key not in done:
            continue
        o = done[key]['overall']
        per = [_f((done[key]['sequences'].get(n) or {}).get('success_rate')) for n in seq_names]
        n = runs[key].frames or frames
        lines.append(f'| {runs[key].label} | {n} | {_f(o["success_rate"])} | {_f(o["auc"])} | '
                     f'{_f(o["precision_20px"])} | {_f(o["f_score"])} | {_f(o["fps"], False)} | '
                     + ' | '.join(per) + ' |')
    lines += ['', '### Median milliseconds per frame, by stage', '',
              '| tracker | ' + ' | '.join(STAGES) + ' |', '|---|' + '---:|' * len(STAGES)]
    for key, summary in done.items():
        st = summary['overall']['stages_ms']
        lines.append(f'| {runs[key].label} | ' + ' | '.join(
            '–' if st.get(s) is None else f'{st[s]:.1f}' for s in STAGES) + ' |')
    ablation = [k for k in PAPER_TABLE1 if k in done]
    if ablation:
        lines += ['', '### Table 1 ablation next to the paper', '',
                  'The paper reports the PTB success rate (VGG-16, Caffe, a TITAN GPU); ours is '
                  "measured on the generated set with this project's default backbone, so only "
                  'the trend between rows is comparable, not the values.', '',
                  '| streams | paper (PTB) SR | ours SR | ours AUC |', '|---|---:|---:|---:|']
        for k in ablation:
            o = done[k]['overall']
            lines.append(f'| {runs[k].label} | {PAPER_TABLE1[k] * 100:.0f} | '
                         f'{_f(o["success_rate"])} | {_f(o["auc"])} |')
    lines += [''] + list(real) + ['## Plots', ''] + [f'![{p}]({p})' for p in plots]
    lines += [''] + NODE_BENCHMARK + ['## Caveats', '']
    mmdff_sr = [done[k]['overall']['success_rate'] for k in done if runs[k].tracker == 'mmdff']
    if len(mmdff_sr) > 1 and min(v or 0 for v in mmdff_sr) > 0.95:
        lines.append('- **Ceiling:** every MMDFF configuration scores above 95 % SR here, so this '
                     'set does not separate them (nor reproduce the Table 1 gaps); longer or '
                     'harder sequences (`--frames`, real data via `--real`) are needed for that.')
    lines += [
              '- The generated sequences are synthetic (`mmdff_ros/eval/generator.py`); they '
              'exercise the attributes but are no substitute for PTB / VOT-RGBD, whose data are '
              'not on this machine (pass them with `--real`).',
              '- CSRT and KCF see colour only and report no confidence (score 1 or absent), so '
              'their F-score is a single operating point.',
              '- A row with fewer frames per sequence (VGG-16 by default) covers only the start '
              'of each sequence, where the scheduled events (occluder, dimming, depth sweep) may '
              'not have happened yet: compare it with the other rows only loosely.',
              '- The pretrained weights are ImageNet/HED ones for every stream (no HHA- or '
              'flow-finetuned nets, see `mmdff_ros/features/streams.py`).', '']
    return '\n'.join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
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
    args = ap.parse_args(argv)
    t_start = time.time()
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
    work, output = Path(args.work), Path(args.output)
    docs = output.parent
    docs.mkdir(parents=True, exist_ok=True)
    work.mkdir(parents=True, exist_ok=True)
    peers = Path(args.peers_python)
    peers = peers if peers.is_file() else None

    if args.real_only and not output.is_file():
        ap.error(f'--real-only rewrites a section of an existing report; {output} is missing')
    seq_paths = [] if args.real_only else prepare_generated(
        work / 'sequences', args.frames, (width, height), attributes, args.seed)
    real_paths, problems = ([], []) if args.no_real_set else real_sequences()
    for r in args.real:
        found = find_sequences(r)
        if not found:
            ap.error(f'--real {r}: no PTB or VOT-RGBD sequence there')
        real_paths += found
    seqs = [load_sequence(p) for p in seq_paths]
    real_seqs = [load_sequence(p) for p in real_paths]
    machine = machine_description(args.device or 'auto', peers)
    command = 'benchmark_report ' + ' '.join(argv if argv is not None else sys.argv[1:])
    done, skipped, done_real, skipped_real = {}, {}, {}, {}

    def write_report():
        machine['load_end'] = os.getloadavg()[0] if hasattr(os, 'getloadavg') else None
        real = render_real(done_real, all_runs, skipped_real, real_seqs, problems, machine,
                           command.strip()) if real_seqs or problems else []
        if args.real_only:
            output.write_text(replace_section(output.read_text(), real))
            return
        plots = write_plots(done, all_runs, seqs, work, docs) if done else []
        output.write_text(render_markdown(done, all_runs, skipped, seqs, machine, args.frames,
                                          command.strip(), plots, time.time() - t_start, real))

    def score(key: str, sequences: list[RGBDSequence], paths: list[Path], out: Path,
              frames: int, into: dict, skipped: dict) -> None:
        run = all_runs[key]
        t0 = time.time()
        print(f'== {key}: {run.label}, {frames} frames x {len(sequences)} sequences', flush=True)
        try:
            previous = _reusable(out, sequences, frames) if args.resume else None
            if previous is not None:
                into[key] = previous
            elif args.max_minutes and time.time() - t_start > 60 * args.max_minutes:
                skipped[key] = f'time budget of {args.max_minutes:g} min used up'
            elif available(run.tracker):
                params = build_params(device=args.device, overrides=run.overrides)
                into[key] = evaluate(sequences, out, run.tracker, params, max_frames=frames)
            elif TRACKERS[run.tracker].environment == 'peers' and peers is not None:
                into[key] = run_peers(run, paths, out, frames, peers)
            else:
                entry = TRACKERS[run.tracker]
                skipped[key] = f'{entry.needs} not available' + (
                    ' (./run.sh report builds .venv-peers with it)'
                    if entry.environment == 'peers' else '')
        except Exception as exc:  # one failing tracker must not lose the other rows
            skipped[key] = f'{type(exc).__name__}: {exc}'.replace('|', '/')[:300]
            print(f'{key} failed: {skipped[key]}', file=sys.stderr, flush=True)
        print(f'== {key} took {time.time() - t0:.0f} s', flush=True)
        write_report()

    for key in keys:
        if seqs:
            score(key, seqs, seq_paths, work / key, all_runs[key].frames or args.frames, done,
                  skipped)
        if real_seqs and key in REAL_RUNS:  # every frame: the real sequences are short
            score(key, real_seqs, real_paths, work / 'real' / key, max(map(len, real_seqs)),
                  done_real, skipped_real)
    if args.real_only and not real_seqs:
        write_report()   # says why nothing was scored
    print(f'wrote {output} ({(time.time() - t_start) / 60:.1f} min)')
    for problem in problems:
        print(f'real set: left out {problem}', file=sys.stderr)
    return 0 if not skipped and not skipped_real else 1


if __name__ == '__main__':
    sys.exit(main())
