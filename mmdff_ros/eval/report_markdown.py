# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The benchmark report's text and plots (ROS-free): what ``benchmark_report`` writes.

:func:`render_markdown` (docs/benchmark.md: sequences, results, stage timings, the Table 1
ablation, plots, the live-node benchmark's definitions, caveats), :func:`render_real` (the real
set's section, which ``--real-only`` swaps in with :func:`replace_section`) and
:func:`write_plots`.
"""
from __future__ import annotations

import datetime
from pathlib import Path
from typing import Sequence

import numpy as np

from . import metrics
from .datasets import RGBDSequence
from .evaluate import STAGES
from .generator import ATTRIBUTES

# PTB success rates of the paper's Table 1
PAPER_TABLE1 = {'ablation-rgb': 0.73, 'ablation-rgb-depth': 0.77,
                'ablation-rgb-depth-correlated': 0.79, 'mmdff': 0.84}
# The rows run on the real set: the default, what the default changed last, the two peers.
REAL_RUNS = ('mmdff', 'segmentation-off', 'csrt', 'kcf')
REAL_HEADING = '## Real RGB-D development set'


def read_predictions(path: Path) -> list:
    boxes = []
    for line in path.read_text().split():
        vals = [float(v) for v in line.split(',')]
        boxes.append(None if any(np.isnan(vals)) else tuple(vals))
    return boxes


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


def _header(machine: dict, command: str, elapsed_s: float) -> list[str]:
    """Return the report's title, what made it and the machine it ran on."""
    return ['# Benchmark report', '',
            f'Generated by `{command}` on {datetime.datetime.now():%Y-%m-%d %H:%M} '
            f'({elapsed_s / 60:.0f} min). Every accuracy or speed figure this project quotes '
            'comes from this file; re-create it with `./run.sh report`.', '',
            '**Machine:** ' + '; '.join(f'{k} {v}' for k, v in machine.items()
                                        if k not in ('load_start', 'load_end') and v), '',
            f'**Load average** (1 min) at start {machine.get("load_start", 0):.1f}, at end '
            f'{machine.get("load_end", 0):.1f}: speed figures are only as quiet as the '
            'machine.', '']


def _sequences(seqs: list[RGBDSequence], frames: int) -> list[str]:
    """Return the table of the generated sequences (frames, attribute, absent, target size)."""
    lines = ['## Sequences', '',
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
    return lines + ['', f'Generated sequences: `generate_sequences` (ray-cast room, textured '
                    'cuboids, Kinect-like depth; exact ground truth, see '
                    '`mmdff_ros/eval/generator/`). '
                    f'Each tracker runs the first {frames} frames of each sequence unless its row '
                    'says otherwise.', '']


def _results(done: dict, runs: dict, skipped: dict, seq_names: list[str],
             frames: int) -> list[str]:
    """Return the results table: pooled SR, AUC, P@20, F, fps and the SR per sequence."""
    lines = ['## Results', '',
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
    return lines


def _stages(done: dict, runs: dict) -> list[str]:
    """Return the median milliseconds per frame of each stage, per tracker."""
    lines = ['', '### Median milliseconds per frame, by stage', '',
             '| tracker | ' + ' | '.join(STAGES) + ' |', '|---|' + '---:|' * len(STAGES)]
    for key, summary in done.items():
        st = summary['overall']['stages_ms']
        lines.append(f'| {runs[key].label} | ' + ' | '.join(
            '–' if st.get(s) is None else f'{st[s]:.1f}' for s in STAGES) + ' |')
    return lines


def _ablation(done: dict, runs: dict) -> list[str]:
    """Return the Table 1 ablation beside the paper's figures (nothing if none was run)."""
    ablation = [k for k in PAPER_TABLE1 if k in done]
    if not ablation:
        return []
    lines = ['', '### Table 1 ablation next to the paper', '',
             'The paper reports the PTB success rate (VGG-16, Caffe, a TITAN GPU); ours is '
             "measured on the generated set with this project's default backbone, so only "
             'the trend between rows is comparable, not the values.', '',
             '| streams | paper (PTB) SR | ours SR | ours AUC |', '|---|---:|---:|---:|']
    for k in ablation:
        o = done[k]['overall']
        lines.append(f'| {runs[k].label} | {PAPER_TABLE1[k] * 100:.0f} | '
                     f'{_f(o["success_rate"])} | {_f(o["auc"])} |')
    return lines


def _caveats(done: dict, runs: dict) -> list[str]:
    """Return the caveats section (the ceiling note when every MMDFF row is above 95 % SR)."""
    lines = ['## Caveats', '']
    mmdff_sr = [done[k]['overall']['success_rate'] for k in done if runs[k].tracker == 'mmdff']
    if len(mmdff_sr) > 1 and min(v or 0 for v in mmdff_sr) > 0.95:
        lines.append('- **Ceiling:** every MMDFF configuration scores above 95 % SR here, so this '
                     'set does not separate them (nor reproduce the Table 1 gaps); longer or '
                     'harder sequences (`--frames`, real data via `--real`) are needed for that.')
    return lines + [
        '- The generated sequences are synthetic (`mmdff_ros/eval/generator/`); they '
        'exercise the attributes but are no substitute for PTB / VOT-RGBD, whose data are '
        'not on this machine (pass them with `--real`).',
        '- CSRT and KCF see colour only and report no confidence (score 1 or absent), so '
        'their F-score is a single operating point.',
        '- A row with fewer frames per sequence (VGG-16 by default) covers only the start '
        'of each sequence, where the scheduled events (occluder, dimming, depth sweep) may '
        'not have happened yet: compare it with the other rows only loosely.',
        '- The pretrained weights are ImageNet/HED ones for every stream (no HHA- or '
        'flow-finetuned nets, see `mmdff_ros/features/streams.py`).', '']


def render_markdown(done: dict, runs: dict, skipped: dict, seqs: list[RGBDSequence],
                    machine: dict, frames: int, command: str, plots: list[str],
                    elapsed_s: float, real: Sequence[str] = ()) -> str:
    """Return docs/benchmark.md: the generated set's tables, ``real`` (its section), plots."""
    lines = (_header(machine, command, elapsed_s) + _sequences(seqs, frames)
             + _results(done, runs, skipped, [s.name for s in seqs], frames)
             + _stages(done, runs) + _ablation(done, runs))
    lines += [''] + list(real) + ['## Plots', ''] + [f'![{p}]({p})' for p in plots]
    lines += [''] + NODE_BENCHMARK + _caveats(done, runs)
    return '\n'.join(lines)
