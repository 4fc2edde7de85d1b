# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The people detector in detector.mode assist against the default, per sequence, with its cost.

Each sequence (the converted real set, ``--real``; the generated set, ``--scenes`` at
``--frames``, seed 0, written once under ``--generated``) runs twice through the offline
evaluation's loop (``evaluate.run_sequence``), in one process: ``detector.mode: off`` and
``detector.mode: assist``, ``detector.source: people`` (plus ``--param``; offline, where no
topic publishes, source both is the same), the rest config/tracker.yaml's.
Prints per sequence the success rate and AUC of both, the people sequences pooled, and the
assist run's cost: its mean ms per frame against the default's, the detector runs and their
mean ms (``PeopleDetector.detect``), the tracker's evidence calls (``associate`` and
``reacquire``) and their mean ms, and the re-initialisations on a detection.
"""
import argparse
from dataclasses import dataclass, field
from pathlib import Path
import statistics
import time

from mmdff_ros.eval import metrics
from mmdff_ros.eval.datasets import load_sequence
from mmdff_ros.eval.evaluate import run_sequence
from mmdff_ros.eval.generator import ATTRIBUTES
from mmdff_ros.eval.report import prepare_generated
from mmdff_ros.eval.trackers import create_tracker
from mmdff_ros.params import load_params
from mmdff_ros.people import PeopleSource
import yaml

PEOPLE = ('bonn_crowd_p1', 'bonn_crowd_p2', 'bonn_crowd_p3', 'bonn_crowd_p4', 'bonn_crowd_p5',
          'piv2_cam1_seated', 'piv2_cam1_walker', 'piv2_cam2_border', 'piv2_cam2_walker')
ASSIST = {'detector.mode': 'assist', 'detector.source': 'people'}


@dataclass
class Calls:
    """Milliseconds of each call of one wrapped function."""

    ms: list = field(default_factory=list)

    def wrap(self, fn):
        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.ms.append((time.perf_counter() - t0) * 1e3)
        return timed

    def mean(self) -> str:
        return f'{statistics.mean(self.ms):.1f}' if self.ms else '-'


def run(tracker, seq, params, people: bool) -> dict:
    """Run one sequence; return its SR, AUC, ms per frame and (assist) the calls' costs."""
    source = PeopleSource(params) if people else None
    detect, evidence, inits = Calls(), Calls(), Calls()
    if source is not None:
        source.detector.detect = detect.wrap(source.detector.detect)
    tracker.evidence = evidence.wrap(type(tracker).evidence.__get__(tracker))
    tracker.initialize = inits.wrap(type(tracker).initialize.__get__(tracker))
    r = run_sequence(tracker, seq, progress=False, people=source)
    s = metrics.summarize(r.boxes, r.groundtruth, r.scores, r.seconds)
    return {'sr': 100 * s['success_rate'], 'auc': 100 * s['auc'], 'result': r,
            'ms': 1e3 * statistics.mean(r.seconds), 'detect': detect, 'evidence': evidence,
            'reinit': len(inits.ms) - 1}


def pooled(rows, key: str) -> float:
    """Frame-weighted success rate of ``rows`` (name, default, assist) for run ``key``."""
    rs = [r[key]['result'] for r in rows]
    return 100 * metrics.success_rate([b for r in rs for b in r.boxes],
                                      [g for r in rs for g in r.groundtruth])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--real', default=str(Path.home() / '.cache' / 'mmdff_ros' / 'real'))
    ap.add_argument('--generated', default='/tmp/mmdff_generated', help='folder to write into')
    ap.add_argument('--scenes', default=','.join(ATTRIBUTES), help="generated ('' = none)")
    ap.add_argument('--frames', type=int, default=150)
    ap.add_argument('--param', action='append', default=[], metavar='NAME=VALUE',
                    help='an assist-run value (YAML), e.g. detector.people_period=0.5')
    args = ap.parse_args()
    paths = sorted(p for p in Path(args.real).iterdir() if (p / 'color').is_dir()) \
        if Path(args.real).is_dir() else []
    scenes = [s for s in args.scenes.split(',') if s]
    if scenes:
        paths += prepare_generated(Path(args.generated), args.frames, (640, 480), scenes, 0)
    default = load_params({'detector.mode': 'off'})
    assist = load_params({**ASSIST, **{k: yaml.safe_load(v) for k, v in
                                       (item.split('=', 1) for item in args.param)}})
    trackers = (create_tracker('mmdff', default), create_tracker('mmdff', assist))
    print('| sequence | frames | off: SR / AUC | assist + people SR / AUC | ms / frame '
          'off, assist | detector runs, ms / run | evidence calls, ms / call | '
          're-inits |\n|---|---:|---|---|---|---|---|---:|', flush=True)
    rows = []
    for path in paths:
        seq = load_sequence(path)
        row = (seq.name, run(trackers[0], seq, default, False),
               run(trackers[1], seq, assist, True))
        rows.append(row)
        _, d, a = row
        print(f'| {seq.name} | {len(seq)} | {d["sr"]:.1f} / {d["auc"]:.1f} | {a["sr"]:.1f} / '
              f'{a["auc"]:.1f} | {d["ms"]:.1f}, {a["ms"]:.1f} | {len(a["detect"].ms)}, '
              f'{a["detect"].mean()} | {len(a["evidence"].ms)}, {a["evidence"].mean()} | '
              f'{a["reinit"]} |', flush=True)
    people = [r for r in rows if r[0] in PEOPLE]
    if people:
        frames = sum(len(r[1]['result'].boxes) for r in people)
        print(f'\npeople pooled ({len(people)} sequences, {frames} frames): off '
              f'{pooled(people, 1):.1f}, assist + people {pooled(people, 2):.1f}')


if __name__ == '__main__':
    main()
