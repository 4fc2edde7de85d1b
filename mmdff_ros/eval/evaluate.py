# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
``evaluate``: run a tracker offline over RGB-D sequences and score it (ROS-free).

Each sequence (PTB folder, VOT-RGBD folder, or rosbag2 + ``--groundtruth``) is tracked from its
initial box; the first frame counts as tracked (prediction = initial box), as in OTB/VOT. Writes
``DIR/<sequence>/predictions.txt`` (x,y,w,h or nan,nan,nan,nan), ``DIR/<sequence>/scores.txt``,
``DIR/summary.json``, ``DIR/success_plot.png`` and, with ``--video``, an annotated video per
sequence. ``fps`` counts the ``track()`` calls only (not the initialisation).
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import itertools
import json
import math
from pathlib import Path
import sys
import time
from typing import Callable, Optional, Sequence
import warnings

import numpy as np

from . import metrics
from .baselines import BaselineUnavailable
from .datasets import DatasetError, find_sequences, is_bag, load_sequence, RGBDSequence, \
    write_groundtruth
from .trackers import create_tracker, TRACKERS, UnknownTracker
from ..controller import TrackingController
from ..params import load_params, ParamError, Params, read_params_file
from ..people import PeopleSource
from ..viz import annotate

# A frame's stages add up to its total: 'other' is the part of the total no stage timed.
STAGES = ('flow', 'hha', 'streams', 'fusion', 'ccot_detect', 'ccot_update', 'occlusion',
          'segmentation', 'other', 'total')
METRIC_KEYS = ('frames', 'success_rate', 'auc', 'precision_20px', 'f_score', 'fps')


class EvaluationError(ValueError):
    """Bad command-line input (unknown tracker, unreadable config, no sequences)."""


@dataclass
class SequenceResult:
    """Per-frame output of one tracked sequence."""

    name: str
    boxes: list = field(default_factory=list)
    scores: list = field(default_factory=list)
    states: list = field(default_factory=list)
    groundtruth: list = field(default_factory=list)
    seconds: list = field(default_factory=list)     # wall time of each track() call
    timings: list = field(default_factory=list)     # TrackResult.timings of each track() call
    bad_frames: int = 0                              # frames the tracker rejected (InputError)
    left_out: int = 0                                # frames without ground truth, not run

    def summary(self) -> dict:
        out = metrics.summarize(self.boxes, self.groundtruth, self.scores, self.seconds)
        out['frames_left_out'] = self.left_out
        return out


def run_sequence(tracker, seq: RGBDSequence, max_frames: Optional[int] = None,
                 video: Optional[Path] = None, progress: bool = True,
                 people: Optional[PeopleSource] = None) -> SequenceResult:
    """
    Initialise on frame 0 with ``seq.init_box`` and track the rest.

    Frames go through the node's :class:`TrackingController`. A frame the tracker rejects
    (InputError) gets no box and a warning; a rejected initial box raises EvaluationError.
    ``people``: the frames' detections for ``detector.mode`` (``detector.source`` people or
    both; there is no topic offline), timed with the frame.
    """
    from tqdm import tqdm
    n = len(seq) if max_frames is None else min(len(seq), max_frames)
    result = SequenceResult(seq.name, left_out=seq.left_out)
    problems: list[str] = []
    controller = TrackingController(tracker, lambda source, kind, detail, action:
                                    problems.append(detail))
    controller.request_init(seq.init_box, 'init_box')
    writer = _VideoWriter(video) if video is not None else None
    bar = tqdm(total=n, desc=seq.name, unit='frame', leave=False,
               disable=None if progress else True)  # None: only on a terminal
    try:
        for frame_index, (frame, gt) in enumerate(itertools.islice(seq, n)):
            t0 = time.perf_counter()
            found = None if people is None or frame_index == 0 else people.frame_detections(
                frame, controller.state)
            step = controller.step(frame, detections=found)
            if frame_index == 0 and (step is None or not step.initialized):
                raise EvaluationError(f'{seq.name}: initial box {list(seq.init_box)} rejected: '
                                      + '; '.join(problems))
            for detail in problems:  # a bad frame: the tracker reports nothing for it
                warnings.warn(f'{seq.name} frame {frame_index}: {detail}', stacklevel=2)
            problems.clear()
            out = step.result if step is not None else None
            if frame_index > 0:  # fps counts the track() calls only
                result.seconds.append(time.perf_counter() - t0)
                result.timings.append(dict(out.timings) if out is not None else {})
                result.bad_frames += out is None
            box = None if out is None or out.box is None else tuple(float(v) for v in out.box)
            result.boxes.append(box)
            result.scores.append(float(out.score) if out is not None else 0.0)
            result.states.append(out.state if out is not None else 'error')
            result.groundtruth.append(gt)
            if writer is not None:
                writer.write(frame, gt, box, result.states[-1], result.scores[-1], frame_index)
            bar.update(1)
    finally:
        bar.close()
        if writer is not None:
            writer.close()
    return result


def _with_other(timings: dict) -> dict:
    """Return a track() call's timings with 'other': its total less every stage reported."""
    if 'total' not in timings:
        return timings
    timed = sum(v for k, v in timings.items() if k not in ('total', 'other'))
    return dict(timings, other=max(timings['total'] - timed, 0.0))


def stage_medians(results: Sequence[SequenceResult], average=np.median) -> dict:
    """
    Median milliseconds of each stage over all track() calls; None where never reported.

    ``average`` np.mean: the means, which add up to the mean total (medians need not).
    """
    frames = [_with_other(t) for r in results for t in r.timings]
    out = {}
    for stage in STAGES:
        values = [t[stage] for t in frames if stage in t]
        out[stage] = float(average(values)) if values else None
    return out


def overall(results: Sequence[SequenceResult]) -> dict:
    """Frame-weighted metrics: computed over all frames of all sequences pooled."""
    boxes = [b for r in results for b in r.boxes]
    gts = [g for r in results for g in r.groundtruth]
    scores = [s for r in results for s in r.scores]
    seconds = [s for r in results for s in r.seconds]
    summary = metrics.summarize(boxes, gts, scores, seconds)
    summary['frames_left_out'] = sum(r.left_out for r in results)
    summary['stages_ms'] = stage_medians(results)
    summary['stages_mean_ms'] = stage_medians(results, np.mean)
    return summary


def _json_safe(value):
    """NaN/inf are not JSON: write them as null."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_sequence(result: SequenceResult, folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    write_groundtruth(folder / 'predictions.txt', result.boxes)
    (folder / 'scores.txt').write_text('\n'.join(f'{s:.6f}' for s in result.scores) + '\n')


def success_plot(results: Sequence[SequenceResult], path: Path, title: str) -> None:
    """OTB-style success plot: one curve per sequence and the pooled curve, AUC in the legend."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for r in results:
        curve = metrics.success_curve(r.boxes, r.groundtruth)
        ax.plot(metrics.AUC_THRESHOLDS, curve, lw=1, alpha=0.7,
                label=f'{r.name} [{np.nanmean(curve) * 100:.1f}]')
    pooled = metrics.success_curve([b for r in results for b in r.boxes],
                                   [g for r in results for g in r.groundtruth])
    ax.plot(metrics.AUC_THRESHOLDS, pooled, 'k', lw=2.5,
            label=f'all [{np.nanmean(pooled) * 100:.1f}]')
    ax.set(xlabel='overlap threshold', ylabel='success rate', xlim=(0, 1), ylim=(0, 1.02),
           title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc='lower left')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


class _VideoWriter:
    """
    Annotated mp4 (cv2.VideoWriter); falls back to a folder of JPEGs if no codec opens.

    Ground truth thin white, the tracker's box in the colour of its state (``mmdff_ros.viz``).
    """

    def __init__(self, path: Path):
        self.path, self.writer, self.folder = path, None, None

    def write(self, frame, gt, box, state, score, index):
        import cv2
        img = annotate(frame.color, box, state, f'#{index} {state} score {score:.2f}', gt)
        if self.writer is None and self.folder is None:
            self.writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*'mp4v'), 30.0,
                                          (img.shape[1], img.shape[0]))
            if not self.writer.isOpened():
                self.writer = None
                self.folder = self.path.with_suffix('')
                self.folder.mkdir(parents=True, exist_ok=True)
        if self.writer is not None:
            self.writer.write(img)
        else:
            cv2.imwrite(str(self.folder / f'{index:05d}.jpg'), img)

    def close(self):
        if self.writer is not None:
            self.writer.release()


def resolve_sequences(paths: Sequence[str], groundtruth: Optional[str] = None,
                      **bag_options) -> list[RGBDSequence]:
    """
    Load each path; a folder holding several sequences expands to all of them.

    ``bag_options`` (color_topic, depth_topic, info_topic, slop) go to the rosbag2 loader.
    """
    if groundtruth is not None and len(paths) != 1:
        raise EvaluationError('--groundtruth goes with exactly one sequence (a rosbag2 recording)')
    seqs = []
    for p in paths:
        path = Path(p)
        if groundtruth is not None or is_bag(path):
            seqs.append(load_sequence(path, groundtruth, **bag_options))
            continue
        found = find_sequences(path)
        if not found:
            load_sequence(path)  # raises the specific DatasetError
        seqs.extend(load_sequence(f) for f in found)
    names = [s.name for s in seqs]
    if len(set(names)) != len(names):
        raise EvaluationError('sequence names must be unique (they name the output folders): '
                              f'{names}')
    return seqs


def build_params(config: Optional[str] = None, modalities: Optional[str] = None,
                 device: Optional[str] = None, overrides: Optional[dict] = None) -> Params:
    """Defaults, then the --config file, then --modalities / --device, then ``overrides``."""
    flat = dict(read_params_file(config)) if config else {}
    if modalities:
        flat['features.modalities'] = [m.strip() for m in modalities.split(',') if m.strip()]
    if device:
        flat['device'] = device
    flat.update(overrides or {})
    try:
        return load_params(flat)
    except ParamError as exc:
        raise EvaluationError(str(exc)) from None


def evaluate(sequences: Sequence[RGBDSequence], output: str | Path, tracker_name: str,
             params: Params, *, tracker_factory: Optional[Callable] = None,
             max_frames: Optional[int] = None, video: bool = False,
             progress: bool = True, quiet: bool = False) -> dict:
    """Track and score ``sequences``; write the outputs under ``output``; return summary.json."""
    if not sequences:
        raise EvaluationError('no sequences to evaluate')
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    try:
        tracker = (tracker_factory or create_tracker)(tracker_name, params)
    except UnknownTracker as exc:
        raise EvaluationError(str(exc)) from None
    results = []
    for seq in sequences:
        folder = output / seq.name
        folder.mkdir(parents=True, exist_ok=True)
        try:
            people = PeopleSource(params)   # one per sequence: its schedule starts afresh
        except ParamError as exc:
            raise EvaluationError(str(exc)) from None
        r = run_sequence(tracker, seq, max_frames, folder / 'video.mp4' if video else None,
                         progress, people if people.runs_people else None)
        write_sequence(r, folder)
        results.append(r)
    summary = {'tracker': tracker_name, 'config': params.flat(),
               'sequences': {r.name: r.summary() for r in results},
               'overall': overall(results)}
    summary = _json_safe(summary)
    (output / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n')
    success_plot(results, output / 'success_plot.png', f'{tracker_name}: success plot')
    if not quiet:
        print(format_table(summary))
    return summary


def _pct(v) -> str:
    return '   -' if v is None else f'{v * 100:5.1f}'


def format_table(summary: dict) -> str:
    """Plain-text tables: per-sequence metrics, the overall row, the stage medians."""
    rows = [f'{"sequence":<24} {"frames":>6} {"SR%":>6} {"AUC%":>6} {"P@20%":>6} {"F%":>6} '
            f'{"fps":>7}']
    items = list(summary['sequences'].items()) + [('OVERALL', summary['overall'])]
    for name, m in items:
        fps = '      -' if m['fps'] is None else f'{m["fps"]:7.2f}'
        rows.append(f'{name:<24} {m["frames"]:>6} {_pct(m["success_rate"]):>6} '
                    f'{_pct(m["auc"]):>6} '
                    f'{_pct(m["precision_20px"]):>6} {_pct(m["f_score"]):>6} {fps}')
    left_out = {name: m['frames_left_out'] for name, m in summary['sequences'].items()
                if m.get('frames_left_out')}
    if left_out:
        rows.append('left out (no ground truth): ' + ', '.join(
            f'{name} {n} frames' for name, n in left_out.items()))
    for average in ('median', 'mean'):
        stages = summary['overall']['stages_ms' if average == 'median' else 'stages_mean_ms']
        rows.append(f'{average} ms per frame: ' + ', '.join(
            f'{k} {"-" if v is None else f"{v:.1f}"}' for k, v in stages.items()))
    return '\n'.join(rows)


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(
        prog='evaluate', description='Run a tracker offline over RGB-D sequences (PTB or VOT-RGBD '
        'folders, or a rosbag2 recording with --groundtruth) and score it.')
    ap.add_argument('sequences', nargs='+', metavar='SEQ',
                    help='sequence folder, folder of sequences, or rosbag2 recording')
    ap.add_argument('--output', '-o', required=True, help='output folder')
    ap.add_argument('--tracker', default='mmdff', choices=list(TRACKERS))
    ap.add_argument('--modalities', help='comma-separated streams, e.g. rgb,depth (Table 1 '
                    'ablation); default: features.modalities of the config')
    ap.add_argument('--config', help='parameters YAML: any subset of the keys of '
                    'config/tracker.yaml and config/tuning.yaml (tuning_file too), nested')
    ap.add_argument('--device', choices=('cpu', 'cuda', 'auto'), help="default: the config's")
    ap.add_argument('--groundtruth', help='ground-truth file for a rosbag2 recording')
    for kind in ('color', 'depth', 'info'):
        ap.add_argument(f'--{kind}-topic', help=f'rosbag2: the {kind} topic (default: detected)')
    ap.add_argument('--max-frames', type=int, help='track at most N frames per sequence')
    ap.add_argument('--video', action='store_true', help='write an annotated video per sequence')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    args = ap.parse_args(argv)
    if args.max_frames is not None and args.max_frames < 1:
        ap.error('--max-frames must be >= 1')
    try:
        params = build_params(args.config, args.modalities, args.device)
        topics = {f'{k}_topic': getattr(args, f'{k}_topic') for k in ('color', 'depth', 'info')}
        seqs = resolve_sequences(args.sequences, args.groundtruth,
                                 **{k: v for k, v in topics.items() if v})
        evaluate(seqs, args.output, args.tracker, params, max_frames=args.max_frames,
                 video=args.video, progress=not args.no_progress)
    except (EvaluationError, DatasetError) as exc:
        print(f'evaluate: error: {exc}', file=sys.stderr)
        return 2
    except BaselineUnavailable as exc:  # opencv-contrib missing
        print(f'evaluate: error: {exc}', file=sys.stderr)
        return 3
    return 0


if __name__ == '__main__':
    sys.exit(main())
