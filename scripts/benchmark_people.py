# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The people detector (mmdff_ros.people) alone: recall and precision at IoU 0.5, per sequence.

Only people whose feet are in view count (mmdff_ros.eval.people_score); detections scoring
under detector.min_score are dropped. Real sets, converted by ``real_set`` into
``~/.cache/mmdff_ros/real`` (``--real DIR``):

- Bonn RGB-D Dynamic "crowd" (hand-held camera): five people sequences of one recording in two
  blocks of rgb.txt rows (p1, p2; p3, p4, p5), each labelled in its own folder with
  ``feet.txt`` (1: feet in view). A table row is one sequence's frames, every labelled person
  in them; false positives count only in the rows where every person in view is labelled
  (``BONN``).
- PIV (static Asus in a classroom): only the target is labelled among seated students: recall
  only, on piv2_cam1_walker (the one sequence whose target has its feet in view); the other
  PIV people sequences are run for the time.

Generated people scenes (only the target is labelled: recall only), seeds ``--seeds``. ms: the
median detect() time per frame (640x480, in-process, on whatever else the machine runs).
"""
import argparse
from pathlib import Path
import statistics
import time
from typing import Optional

from mmdff_ros.eval.datasets import load_sequence
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.eval.metrics import iou
from mmdff_ros.eval.people_score import Counts, feet_in_view, match_frame, score_recording
from mmdff_ros.eval.realset import DATA, load_spec
from mmdff_ros.params import load_params
from mmdff_ros.people import PeopleDetector
import yaml

# The Bonn "crowd" recording: its people sequences by block of rgb.txt rows, and the rows where
# every person in view is labelled (data/real/bonn_crowd_p3/SOURCE.md, "Other people"): before
# row 770 p2's hand shows unlabelled at the border; row 298 holds an unlabelled blur of p5;
# from row 336 p4 and p5 are not labelled.
BONN = ((('bonn_crowd_p1', 'bonn_crowd_p2'), range(770, 892)),
        (('bonn_crowd_p3', 'bonn_crowd_p4', 'bonn_crowd_p5'),
         [r for r in range(217, 336) if r != 298]))
# PIV sequences with the target's feet in view (by eye on the contact sheets): camera 2 looks
# up (no floor, the feet below the image), piv2_cam1_seated's student sits behind a table.
PIV = ('piv2_cam1_walker',)
PIV_PEOPLE = ('piv2_cam1_seated', 'piv2_cam1_walker', 'piv2_cam2_border', 'piv2_cam2_walker')
GENERATED = ('person_walk_in', 'people_touching', 'people_near_camera')


def _detect(detector, frame, min_score, ms):
    t0 = time.perf_counter()
    found = detector.detect(frame)
    ms.append((time.perf_counter() - t0) * 1e3)
    return [p.box for p in found if p.score >= min_score]


def _feet(folder: Path, n: int) -> list:
    rows = (folder / 'feet.txt').read_text().split()
    return [r == '1' for r in rows[:n]]


def bonn(real: Path, detector, min_score, misses=None) -> list:
    """
    Return (name, Counts, ms) rows of the Bonn crowd sequences ([] when not converted).

    Each row: one sequence's frames, every labelled person in them. ``misses``: a list that
    gets (row, sequence, label box, boxes found) for each person with feet in view not found.
    """
    out = []
    for names, complete in BONN:
        folders = [real / name for name in names]
        if not all(f.is_dir() for f in folders):
            continue
        labels: dict = {}
        frames: dict = {}
        for name, folder in zip(names, folders):
            seq = load_sequence(folder)
            rows = load_spec(DATA / name)['frames']
            feet = _feet(folder, len(seq))
            for k, (row, frame) in enumerate(zip(rows, seq.frames())):
                labels.setdefault(row, {})[name] = (seq.groundtruth[k], feet[k])
                frames.setdefault(row, frame)
        detected, ms = {}, {}
        for row, frame in sorted(frames.items()):
            row_ms: list = []
            detected[row] = _detect(detector, frame, min_score, row_ms)
            ms[row] = row_ms[0]
            for name, (box, feet) in labels[row].items():
                if misses is not None and box is not None and feet and \
                        match_frame(detected[row], [box], [True]).fn:
                    misses.append((row, name, box, detected[row]))
        counts = score_recording(labels, detected, set(complete))
        out += [(name, counts[name], [ms[r] for r in load_spec(DATA / name)['frames']])
                for name in names]
    return out


def piv(real: Path, detector, min_score, misses=None) -> list:
    """
    Return rows of the PIV people sequences: the target's recall, feet in view, only.

    Only the PIV sequences hold targets with their feet in view; the others are run for the
    time (and ``misses`` gets the misses, as in :func:`bonn`).
    """
    out = []
    for name in PIV_PEOPLE:
        if not (real / name).is_dir():
            continue
        counts, ms = Counts(), []
        for k, (frame, box) in enumerate(load_sequence(real / name)):
            found = _detect(detector, frame, min_score, ms)
            if box is not None and name in PIV and feet_in_view(box, frame.height):
                hit = match_frame(found, [box], [True])
                counts.add(Counts(hit.tp, 0, hit.fn, hit.ious))
                if hit.fn and misses is not None:
                    misses.append((k, name, box, found))
        out.append((name, counts, ms))
    return out


def generated(seeds, frames: int, detector, min_score) -> list:
    """Return rows of the generated people scenes, per scene and seed: the target's recall."""
    out = []
    for attribute in GENERATED:
        for seed in seeds:
            seq = generate_sequence(attribute, frames, seed)
            counts, ms = Counts(), []
            for frame, box in zip(seq.frames, seq.boxes):
                found = _detect(detector, frame, min_score, ms)
                if box is not None and feet_in_view(box, frame.height):
                    hit = match_frame(found, [box], [True])
                    counts.tp, counts.fn = counts.tp + hit.tp, counts.fn + hit.fn
                    counts.ious += hit.ious
            out.append((f'{attribute} seed {seed}', counts, ms))
    return out


def _pct(v) -> str:
    return '-' if v is None else f'{v * 100:.0f}'


def table(rows, precision: bool) -> str:
    lines = ['| sequence | people (feet in view) | found | false | recall % | precision % | '
             'median IoU | ms / frame |', '|---|---:|---:|---:|---:|---:|---:|---:|']
    for name, c, ms in rows:
        iou = f'{statistics.median(c.ious):.2f}' if c.ious else '-'
        lines.append(f'| {name} | {c.tp + c.fn} | {c.tp} | {c.fp if precision else "-"} | '
                     f'{_pct(c.recall)} | {_pct(c.precision) if precision else "-"} | {iou} | '
                     f'{statistics.median(ms):.0f} |')
    return '\n'.join(lines)


def _print_misses(misses) -> None:
    print('\nMissed (row or frame, sequence, labelled box: best IoU of a box found):')
    for row, name, box, found in misses:
        best = max((iou(box, f) for f in found), default=0.0)
        print(f'{row} {name} [{", ".join(f"{v:.0f}" for v in box)}]: {best:.2f}')


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--real', default=str(Path.home() / '.cache' / 'mmdff_ros' / 'real'))
    ap.add_argument('--seeds', default='0,1,2')
    ap.add_argument('--frames', type=int, default=40)
    ap.add_argument('--no-generated', action='store_true')
    ap.add_argument('--misses', action='store_true', help='list each person missed')
    ap.add_argument('--param', action='append', default=[], metavar='NAME=VALUE',
                    help='a config/tracker.yaml value (YAML), e.g. people.width=[0.2,0.8]')
    args = ap.parse_args()
    params = load_params({k: yaml.safe_load(v) for k, v in
                          (item.split('=', 1) for item in args.param)})
    detector, min_score = PeopleDetector(params), float(params.detector.min_score)
    real = Path(args.real)
    misses: Optional[list] = [] if args.misses else None
    rows = bonn(real, detector, min_score, misses)
    print('Bonn crowd (all people labelled):\n' + (table(rows, True) if rows else
                                                   'not converted (real_set bonn_crowd_p1 ...)'))
    print('\nPIV (only the target labelled):\n'
          + table(piv(real, detector, min_score, misses), False))
    if misses is not None:
        _print_misses(misses)
    if not args.no_generated:
        seeds = [int(s) for s in args.seeds.split(',')]
        print('\nGenerated (only the target labelled):\n'
              + table(generated(seeds, args.frames, detector, min_score), False))


if __name__ == '__main__':
    main()
