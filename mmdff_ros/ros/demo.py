# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
demo: the tracker node tracks an RGB-D sequence delivered over real ROS topics.

With no arguments it renders (once; cached under ~/.cache/mmdff_ros/demo) a generated sequence
with exact ground truth, starts the real ``tracker`` node in this process and a camera in a
process of its own (:mod:`mmdff_ros.ros.demo_camera`, as a driver is), which publishes colour +
depth + camera_info on the node's default topics (reliable QoS, stamps from the ROS clock at
publish time, like a live driver) and collects ``~/bbox`` and ``~/status``; the first
ground-truth box is the node's ``initial_bbox``. It writes an annotated video, the predictions
and a summary, and prints the pacing mode, fps, end-to-end latency (publish -> ~/bbox received,
median/p95), drops and accuracy (EVAL's metrics; PTB success rate with the absent rule, mean
IoU).

Pacing: ``--rate 0`` (default) is lock-step: each frame is published when the node has answered
the previous one, so no frame is dropped and the accuracy is the tracker's own; its throughput
is one frame per tracker time plus a round trip of the messages, in turn
(``LOCK_STEP_MEANING``), not what a camera gets. ``--rate 30`` paces like a 30 Hz camera: the
node drops what it cannot process (its drop counter), and the accuracy then counts a dropped
frame with the last box the node had published. In that mode all messages are encoded before
the clock starts, so the camera costs only the stamping and publishing.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import itertools
import json
import math
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
from typing import Any, Callable, Optional, Sequence

import cv2
from mmdff_ros.eval import metrics
from mmdff_ros.eval.datasets import DatasetError, load_sequence, load_vot, RGBDSequence, \
    write_groundtruth
from mmdff_ros.eval.generator import ATTRIBUTES, generate_sequence, GeneratorError, write_vot_rgbd
from mmdff_ros.frame import Frame, InputError, TRACKING
from mmdff_ros.ros.demo_camera import read_record
from mmdff_ros.ros.fastdds import apply_default_profile
from mmdff_ros.ros.node import NodeConfigError, TrackerNode
from mmdff_ros.ros.topics import BBOX_TOPIC, STATUS_TOPIC
from mmdff_ros.viz import annotate
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

DEFAULT_ATTRIBUTE = 'full_occlusion'  # the target moves, is hidden, and reappears
DEFAULT_FRAMES = 150
DEFAULT_SIZE = (640, 480)
DEFAULT_OUTPUT = Path('out') / 'demo'
# Own namespace: a driver running on the same machine (e.g. on /color/image_raw) cannot mix
# its frames into the demo, while ros2 topic echo / rviz can still watch the demo's topics.
DEMO_NAMESPACE = '/mmdff_demo'
# What lock-step pacing measures (printed with its figures): not what a live camera gets.
LOCK_STEP_MEANING = (
    'lock-step measures the tracker plus one round trip of its messages through ROS, in turn: '
    'each frame is published only once the previous result arrived. A camera does not wait: '
    '--rate 30 paces like one (the camera in a process of its own, as a driver is)')


class DemoError(ValueError):
    """An option or sequence the demo cannot use; the text says why."""


def cache_dir() -> Path:
    base = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    return Path(base) / 'mmdff_ros' / 'demo'


def generated_sequence(attribute: str = DEFAULT_ATTRIBUTE, n_frames: int = DEFAULT_FRAMES,
                       size: tuple[int, int] = DEFAULT_SIZE, seed: int = 0,
                       cache: Optional[Path] = None, log: Callable[[str], None] = print
                       ) -> RGBDSequence:
    """Return the generated sequence as a VOT-RGBD folder in ``cache`` (rendered on first use)."""
    cache = cache_dir() if cache is None else Path(cache)
    folder = cache / f'{attribute}_seed{seed}_{n_frames}f_{size[0]}x{size[1]}'
    if not (folder / 'groundtruth.txt').is_file():
        log(f'rendering {n_frames} frames of the generated "{attribute}" sequence '
            f'({size[0]}x{size[1]}) into {folder} ...')
        seq = generate_sequence(attribute, n_frames, seed, size)
        try:
            cache.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix='.partial-', dir=cache))
        except OSError:  # read-only home: a temporary folder for this run
            cache = Path(tempfile.mkdtemp(prefix='mmdff_demo_'))
            folder, tmp = cache / folder.name, cache / '.partial'
        write_vot_rgbd(seq, tmp)
        shutil.rmtree(folder, ignore_errors=True)
        tmp.rename(folder)  # atomic: an interrupted render leaves no half cache
    return load_vot(folder)


def _image_box(box, width: int, height: int) -> list[int]:
    """Round a float box to the integer ``initial_bbox`` [x, y, w, h] inside the image."""
    x, y = max(0, int(round(box[0]))), max(0, int(round(box[1])))
    return [x, y, min(int(round(box[2])), width - x), min(int(round(box[3])), height - y)]


@dataclass
class DemoResult:
    """Per-frame outputs and the figures the demo prints (also written to summary.json)."""

    summary: dict[str, Any]
    predictions: list  # per frame: the box the node had published for it or, if dropped, last
    processed: list[bool]
    states: list[str]
    scores: list[float]
    outputs: dict[str, Path] = field(default_factory=dict)


def _percentiles(values: Sequence[float]) -> dict[str, Optional[float]]:
    if not values:
        return {'median': None, 'p95': None}
    return {'median': float(np.median(values)), 'p95': float(np.percentile(values, 95))}


def _accuracy(pred, gt, scores) -> dict[str, float]:
    out = metrics.summarize(pred, gt, scores)
    out.pop('fps')  # the demo's fps is the node's throughput, reported separately
    out['mean_iou'] = float(np.mean(metrics.overlaps(pred, gt))) if len(gt) else float('nan')
    return out


def _draw(frame: Frame, index: int, n: int, gt, pred, state: str, score: float,
          processed: bool, latency_ms: Optional[float]) -> np.ndarray:
    """Draw the ground truth and the node's box (thinner: a dropped frame) on the frame (BGR)."""
    text = f'{index + 1}/{n} {state} score {score:.2f}'
    if gt is not None or pred is not None:
        text += f' IoU {metrics.iou(pred, gt) if gt and pred else 0.0:.2f}'
    text += f' {latency_ms:.0f} ms' if processed and latency_ms is not None else ' (dropped)'
    return annotate(frame.color, pred, state, text, gt, 2 if processed else 1)


def run_demo(seq: RGBDSequence, output: str | Path = DEFAULT_OUTPUT, *, rate: float = 0.0,
             n_frames: Optional[int] = None, video: bool = True, save_frames: bool = False,
             tracker_factory: Optional[Callable] = None, params_file: Optional[str] = None,
             frame_timeout: float = 120.0, groundtruth: Optional[str] = None,
             log: Callable[[str], None] = print) -> DemoResult:
    """
    Track ``seq`` through the real node over ROS topics; write outputs into ``output``.

    ``rate`` 0: lock-step, else publish at ``rate`` Hz. ``tracker_factory``: passed to
    TrackerNode (default: the MMDFF tracker). ``frame_timeout``: seconds to wait for one
    result (lock-step) and for the last one. Raises DemoError on bad options.
    """
    if not (rate >= 0 and math.isfinite(rate)):
        raise DemoError(f'--rate must be >= 0 Hz (0 = lock-step), got {rate}')
    n = len(seq) if n_frames is None else min(int(n_frames), len(seq))
    if n < 1:
        raise DemoError(f'--frames must be >= 1, got {n_frames}')
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    run = _Run(seq, n, rate, output)
    counts, device, model = _run_node(run, tracker_factory, params_file, frame_timeout,
                                      groundtruth, log)
    sent, results, wall = read_record(run.record)
    return _report(run, results, sent, wall, counts, device, model, video, save_frames, log)


@dataclass
class _Run:
    """What one demo run tracks, and where it writes."""

    seq: RGBDSequence
    n: int
    rate: float
    output: Path

    @property
    def mode(self) -> str:
        return 'lock-step' if self.rate == 0 else f'{self.rate:g} Hz'

    @property
    def record(self) -> Path:
        return self.output / 'camera.json'  # the camera process's record of what it got


def _run_node(run: _Run, tracker_factory, params_file, frame_timeout, groundtruth,
              log) -> tuple[dict, str, str]:
    """Run the node in this process and the camera in its own; return its counts, device, model."""
    first = next(run.seq.frames())
    init_box = _image_box(run.seq.init_box, first.width, first.height)
    context = rclpy.Context()
    camera_env = dict(os.environ)   # the camera process: the middleware settings as they are
    # the tracker's side gets the tracker process's own Fast DDS profile, as `ros2 run` gives it
    log(f'demo: {apply_default_profile()}')
    # Ctrl-C raises KeyboardInterrupt in the spin loop below (clean stop in ``finally``).
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    executor = SingleThreadedExecutor(context=context)
    tracker = camera = None
    try:
        cli = ['--ros-args', '--params-file', str(params_file)] if params_file else None
        try:
            tracker = TrackerNode(tracker_factory, context=context, cli_args=cli,
                                  namespace=DEMO_NAMESPACE,
                                  parameter_overrides=[Parameter('initial_bbox', value=init_box),
                                                       Parameter('input_qos', value='reliable')])
        finally:   # the participant exists: this process's environment as it was
            os.environ.clear()
            os.environ.update(camera_env)
        executor.add_node(tracker)
        log(f'demo: {run.seq.name}, {run.n} frames {first.width}x{first.height}, pacing '
            f'{run.mode}' + (' (each frame sent when the previous result arrived)'
                             if run.rate == 0 else
                             ' (camera-like; the node drops what it cannot keep up with)')
            + f', initial box {init_box}; topics under {DEMO_NAMESPACE}/; the camera runs in '
            'a process of its own')
        run.record.unlink(missing_ok=True)
        camera = subprocess.Popen(
            [sys.executable, '-m', 'mmdff_ros.ros.demo_camera', '--sequence', str(run.seq.path),
             '--frames', str(run.n), '--rate', repr(run.rate), '--namespace', DEMO_NAMESPACE,
             '--bbox-topic', tracker.resolve_topic_name(BBOX_TOPIC),
             '--status-topic', tracker.resolve_topic_name(STATUS_TOPIC),
             '--timeout', repr(frame_timeout), '--out', str(run.record)]
            + (['--groundtruth', str(groundtruth)] if groundtruth else []), env=camera_env)
        while camera.poll() is None:
            executor.spin_once(timeout_sec=0.01)
        if camera.returncode != 0 or not run.record.is_file():
            raise DemoError(f'the demo camera process failed (exit code {camera.returncode})')
        return dict(tracker.stats.counts), tracker.device, tracker.model
    finally:
        if camera is not None and camera.poll() is None:
            camera.terminate()
            camera.wait(5.0)
        executor.shutdown(timeout_sec=1.0)
        if tracker is not None:
            tracker.destroy_node()
        rclpy.try_shutdown(context=context)


def _per_frame(results, sent, n: int) -> tuple[list, list, list, list, dict]:
    """Per frame: the box a consumer had, whether it was answered, state, score, latency (ms)."""
    predictions, processed, states, scores, latency = [], [], [], [], {}
    box, state, score = None, 'idle', 0.0
    for i in range(n):
        r = results.get(i)
        ok = r is not None and r.received is not None
        if ok:  # else: a dropped frame keeps the last published box (what a consumer has)
            box = r.box
            status = r.status or {}
            state = str(status.get('state', TRACKING if box else 'lost'))
            score = float(status.get('score', math.nan))
            latency[i] = (r.received - sent[i].published) * 1e3
        predictions.append(box)
        processed.append(ok)
        states.append(state)
        scores.append(score)
    return predictions, processed, states, scores, latency


def _status_values(results, frames: list[int], key: str) -> list[float]:
    return [float(results[i].status[key]) for i in frames
            if results[i].status and key in results[i].status]


def _report(run: _Run, results, sent, wall, counts, device, model, video, save_frames,
            log) -> DemoResult:
    gt = list(run.seq.groundtruth[:run.n])
    predictions, processed, states, scores, latency = _per_frame(results, sent, run.n)
    done = sorted(i for i, r in results.items() if r.received is not None)
    after_init = [i for i in done if i > 0]
    init_status = results[0].status if 0 in results and results[0].status else {}
    span = (results[done[-1]].received - results[done[0]].received) if len(done) > 1 else 0.0
    published, dropped = len(sent), int(counts.get('dropped_pairs', 0))
    summary = {
        'sequence': run.seq.name, 'frames': run.n, 'pacing': run.mode, 'rate_hz': run.rate,
        'device': device, 'model': model,
        'published': published, 'processed': len(done), 'dropped_by_node': dropped,
        'lost_or_unanswered': published - len(done) - dropped,
        'wall_s': wall,
        # Results per second after initialisation (the init frame trains C-COT from scratch).
        'fps': (len(done) - 1) / span if span > 0 else None,
        'init_ms': init_status.get('latency_tracker_ms'),
        'tracker_ms': _percentiles(_status_values(results, after_init, 'latency_tracker_ms')),
        'latency_ms': _percentiles([latency[i] for i in after_init]),
        'node_latency_ms': _percentiles(_status_values(results, after_init,
                                                       'end_to_end_latency_ms')),
        'accuracy': _accuracy(predictions, gt, scores) if any(g is not None for g in gt)
        else None,
        'accuracy_processed_frames': _accuracy(
            [predictions[i] for i in done], [gt[i] for i in done], [scores[i] for i in done])
        if done else None,
    }
    outputs = {'summary': run.output / 'summary.json',
               'predictions': run.output / 'predictions.txt'}
    write_groundtruth(outputs['predictions'], predictions)
    if video or save_frames:
        outputs.update(_draw_all(run, gt, predictions, states, scores, processed, latency,
                                 video, save_frames))
    summary['outputs'] = {k: str(v) for k, v in outputs.items()}
    outputs['summary'].write_text(json.dumps(summary, indent=2) + '\n')
    _print_summary(summary, log)
    return DemoResult(summary, predictions, processed, states, scores, outputs)


def _draw_all(run: _Run, gt, predictions, states, scores, processed, latency, video: bool,
              save_frames: bool) -> dict[str, Path]:
    """Write the annotated video and / or frames; return their paths."""
    outputs, writer = {}, None
    if save_frames:
        outputs['frames'] = run.output / 'frames'
        outputs['frames'].mkdir(exist_ok=True)
    for i, frame in enumerate(itertools.islice(run.seq.frames(), run.n)):
        img = _draw(frame, i, run.n, gt[i], predictions[i], states[i], scores[i],
                    processed[i], latency.get(i))
        if video:
            if writer is None:
                outputs['video'] = run.output / 'demo.mp4'
                writer = cv2.VideoWriter(str(outputs['video']), cv2.VideoWriter_fourcc(*'mp4v'),
                                         run.rate if run.rate > 0 else 30.0,
                                         (img.shape[1], img.shape[0]))
            writer.write(img)
        if save_frames:
            cv2.imwrite(str(outputs['frames'] / f'{i + 1:05d}.png'), img)
    if writer is not None:
        writer.release()
    return outputs


def _fmt(value, unit='', digits=1) -> str:
    return 'n/a' if value is None or (isinstance(value, float) and math.isnan(value)) \
        else f'{value:.{digits}f}{unit}'


def _print_summary(s: dict, log) -> None:
    lat, node_lat, trk = s['latency_ms'], s['node_latency_ms'], s['tracker_ms']
    log(f'pacing: {s["pacing"]}; published {s["published"]} frames, processed {s["processed"]}, '
        f'dropped by the node (busy) {s["dropped_by_node"]}, lost or unanswered '
        f'{s["lost_or_unanswered"]}; device {s["device"]}, model {s["model"]}')
    log(f'fps (results/s after init): {_fmt(s["fps"], "", 2)}; tracker per frame median '
        f'{_fmt(trk["median"], " ms")}, p95 {_fmt(trk["p95"], " ms")}; initialisation '
        f'{_fmt(s["init_ms"], " ms", 0)}')
    log(f'end-to-end latency (publish -> ~/bbox received) median {_fmt(lat["median"], " ms")}, '
        f'p95 {_fmt(lat["p95"], " ms")}; node stamp -> publish median '
        f'{_fmt(node_lat["median"], " ms")}, p95 {_fmt(node_lat["p95"], " ms")}')
    if s['pacing'] == 'lock-step':
        log(LOCK_STEP_MEANING)
    for key, what in (('accuracy', 'all frames'), ('accuracy_processed_frames',
                                                   'processed frames only')):
        a = s[key]
        if a is None:
            continue
        log(f'accuracy ({what}, {a["frames"]} frames): success rate (IoU > 0.5, absent rule) '
            f'{_fmt(a["success_rate"], "", 3)}, mean IoU {_fmt(a["mean_iou"], "", 3)}, '
            f'AUC {_fmt(a["auc"], "", 3)}, precision@20px {_fmt(a["precision_20px"], "", 3)}, '
            f'F-score {_fmt(a["f_score"], "", 3)}')
    log('outputs: ' + ', '.join(s['outputs'].values()))


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split('x'))
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected WIDTHxHEIGHT like 640x480, got {text!r}')
    return w, h


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='demo', description=__doc__.split('\n\n')[0],
                                epilog='Without --sequence: a generated sequence '
                                       f'({DEFAULT_ATTRIBUTE}, {DEFAULT_FRAMES} frames, '
                                       f'{DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]}).')
    p.add_argument('--sequence', metavar='FOLDER|BAG',
                   help='PTB or VOT-RGBD folder, or a rosbag2 (with --groundtruth, default '
                        'BAG/groundtruth.txt as seq2bag writes it)')
    p.add_argument('--groundtruth', metavar='FILE', help='ground truth for --sequence')
    p.add_argument('--frames', type=int, metavar='N',
                   help=f'use the first N frames (generated default {DEFAULT_FRAMES})')
    p.add_argument('--rate', type=float, default=0.0, metavar='HZ',
                   help='publish at HZ like a camera (node drops what it cannot keep up '
                        'with); 0 = lock-step, each frame after the previous result (default)')
    p.add_argument('--output', default=str(DEFAULT_OUTPUT), metavar='DIR',
                   help=f'output folder (default ./{DEFAULT_OUTPUT})')
    p.add_argument('--attribute', default=DEFAULT_ATTRIBUTE, choices=ATTRIBUTES,
                   help='generated scenario')
    p.add_argument('--size', type=_size, default=DEFAULT_SIZE, metavar='WxH',
                   help='generated image size (default 640x480)')
    p.add_argument('--seed', type=int, default=0, help='generated sequence seed')
    p.add_argument('--config', metavar='YAML', help='tracker parameters file (ROS format)')
    p.add_argument('--no-video', action='store_true', help='do not write demo.mp4')
    p.add_argument('--save-frames', action='store_true', help='also write annotated PNGs')
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if not (args.rate >= 0 and math.isfinite(args.rate)):  # before any rendering
            raise DemoError(f'--rate must be >= 0 Hz (0 = lock-step), got {args.rate}')
        gt = None
        if args.sequence:
            gt = args.groundtruth
            bag_gt = Path(args.sequence) / 'groundtruth.txt'
            if gt is None and (Path(args.sequence) / 'metadata.yaml').is_file() \
                    and bag_gt.is_file():
                gt = bag_gt
            seq = load_sequence(args.sequence, gt)
        else:
            seq = generated_sequence(args.attribute, args.frames or DEFAULT_FRAMES, args.size,
                                     args.seed)
        run_demo(seq, args.output, rate=args.rate, n_frames=args.frames,
                 video=not args.no_video, save_frames=args.save_frames,
                 params_file=args.config, groundtruth=gt if args.sequence else None)
    except (DemoError, DatasetError, GeneratorError, InputError, NodeConfigError) as exc:
        print(f'demo: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == '__main__':
    sys.exit(main())
