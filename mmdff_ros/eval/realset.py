# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
``real_set``: fetch and convert the real RGB-D development set (ROS-free).

The set's ground truth, its sources and their checksums live in the repository under
``data/real/`` (one folder per sequence: ``sequence.yaml``, ``keyframes.txt``,
``groundtruth.txt``, ``SOURCE.md``; ``data/real/sources.sha256``). The frames do not: this module
reads the source files (public GitHub repositories at pinned commits: the PIV recordings, the Bonn
RGB-D Dynamic 'crowd' recording in TUM layout, see ``tumset``; the Debian package
visp-images-data; the readers: ``realsources``), checks every file against ``sources.sha256``,
registers depth to colour and writes each sequence as a VOT-RGBD folder (``color/``, ``depth/``
uint16 mm, ``groundtruth.txt``, ``intrinsics.txt``, ``timestamps.txt``, a sequence's
``feet.txt`` if it has one) that ``evaluate`` reads. The converted pixels are checked
against the sequence's ``frames.sha256`` too, so every machine scores the same frames.

Sources are read from ``--source NAME=DIR`` (a checkout, a bare git mirror, or for visp an unpacked
package root) or, without it, from the network: raw files from GitHub at the pinned commit, the
Debian package with ``apt-get download`` + ``dpkg -x`` (no root).
"""
from __future__ import annotations

import argparse
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
from typing import Optional, Sequence

import cv2
import numpy as np
import yaml

from . import tumset
from .datasets import read_groundtruth, write_groundtruth
from .realsources import cache_dir, read_checksums, readers, RealSetError, sha256, SOURCES

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / 'data' / 'real'


def load_spec(folder: Path) -> dict:
    """Read ``sequence.yaml`` of a sequence folder under data/real."""
    try:
        spec = yaml.safe_load((folder / 'sequence.yaml').read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise RealSetError(f'{folder}: cannot read sequence.yaml: {exc}') from None
    for key in ('source', 'frames', 'fps'):
        if key not in spec:
            raise RealSetError(f'{folder}/sequence.yaml: {key!r} missing')
    return spec


def to_millimetres(depth_m: np.ndarray) -> np.ndarray:
    """Metres (0 invalid) to the uint16 millimetres of a depth PNG (0 invalid, clipped)."""
    return np.clip(np.round(depth_m * 1000.0), 0, 65535).astype(np.uint16)


# ----------------------------------------------------------------------------- conversion

def frame_digest(rgb: np.ndarray, depth_mm: np.ndarray) -> str:
    """sha256 of a converted frame's pixels (colour RGB uint8, then depth uint16 LE)."""
    return sha256(np.ascontiguousarray(rgb, np.uint8).tobytes()
                  + np.ascontiguousarray(depth_mm, '<u2').tobytes())


def convert(folder: Path, output: Path, sources: dict[str, Path],
            check_frames: bool = True) -> Path:
    """
    Convert one data/real/<sequence> into ``output/<sequence>`` (VOT-RGBD layout).

    The source checksums are ``sources.sha256`` beside the sequence folder.
    The frames are written to a temporary folder and moved into place only when every source file
    and (``check_frames``) every converted frame matched its committed sha256.
    """
    spec = load_spec(folder)
    read = readers(spec, sources, folder.parent / 'sources.sha256')
    frames_of, intrinsics_of, stamps_of = SOURCES[spec['source']]
    # A sequence being labelled has no ground truth yet: its frames are converted alone.
    gt = read_groundtruth(folder / 'groundtruth.txt') if (folder / 'groundtruth.txt').is_file() \
        else None
    if gt is not None and len(gt) != len(spec['frames']):
        raise RealSetError(f'{folder}: {len(gt)} ground-truth rows for {len(spec["frames"])} '
                           'frames in sequence.yaml')
    want = read_checksums(folder / 'frames.sha256') if check_frames else {}
    output.mkdir(parents=True, exist_ok=True)
    target = output / folder.name
    tmp = Path(tempfile.mkdtemp(prefix=f'.{folder.name}-', dir=output))
    try:
        (tmp / 'color').mkdir()
        (tmp / 'depth').mkdir()
        digests = []
        for i, (rgb, depth) in enumerate(frames_of(spec, read), start=1):
            depth_mm = to_millimetres(depth)
            digest = frame_digest(rgb, depth_mm)
            if check_frames and want.get(f'{i:08d}') != digest:
                raise RealSetError(f'{folder.name} frame {i}: converted pixels differ from '
                                   f'{folder / "frames.sha256"} (got {digest[:12]})')
            digests.append(f'{digest}  {i:08d}\n')
            cv2.imwrite(str(tmp / 'color' / f'{i:08d}.png'), rgb[..., ::-1])
            cv2.imwrite(str(tmp / 'depth' / f'{i:08d}.png'), depth_mm)
        if gt is not None:
            write_groundtruth(tmp / 'groundtruth.txt', gt)
        (tmp / 'intrinsics.txt').write_text(' '.join(f'{v:.6f}' for v in intrinsics_of(read))
                                            + '\n')
        stamps = stamps_of(spec, read) if stamps_of else \
            [i / float(spec['fps']) for i in range(len(digests))]
        (tmp / 'timestamps.txt').write_text(''.join(f'{t:.6f}\n' for t in stamps))
        if (folder / 'feet.txt').is_file():
            shutil.copyfile(folder / 'feet.txt', tmp / 'feet.txt')
        (tmp / 'frames.sha256').write_text(''.join(digests))
        shutil.rmtree(target, ignore_errors=True)
        tmp.rename(target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return target


def sequence_folders(names: Sequence[str] = ()) -> list[Path]:
    """Return the data/real/<sequence> folders, all or the named ones."""
    if not DATA.is_dir():
        raise RealSetError(f'{DATA} not found: the real set is read from a source checkout')
    found = sorted(p.parent for p in DATA.glob('*/sequence.yaml'))
    if not names:
        return found
    by_name = {p.name: p for p in found}
    missing = [n for n in names if n not in by_name]
    if missing:
        raise RealSetError(f'unknown real sequences {missing} (known: {sorted(by_name)})')
    return [by_name[n] for n in names]


def default_output() -> Path:
    return cache_dir() / 'real'


def is_current(folder: Path, target: Path) -> bool:
    """Whether ``target`` holds the conversion of ``folder``'s present frames and ground truth."""
    try:
        return all((target / name).read_bytes() == (folder / name).read_bytes()
                   for name in ('groundtruth.txt', 'frames.sha256'))
    except OSError:
        return False


def real_sequences(output: Optional[Path] = None,
                   sources: Optional[dict[str, Path]] = None) -> tuple[list[Path], list[str]]:
    """
    Return the set's converted sequences in ``output`` (default the cache); convert missing ones.

    A sequence whose source cannot be had (no network, no package) is left out; the second
    value says which and why, one line each.
    """
    output = output or default_output()
    paths, problems = [], []
    for folder in sequence_folders():
        target = output / folder.name
        if not is_current(folder, target):
            try:
                convert(folder, output, sources or {})
            except (RealSetError, tumset.TumError, OSError, subprocess.SubprocessError) as exc:
                problems.append(f'{folder.name}: {exc}')
                continue
        paths.append(target)
    return paths, problems


def _source_arg(text: str) -> tuple[str, Path]:
    name, sep, path = text.partition('=')
    if not sep or name not in SOURCES:
        raise argparse.ArgumentTypeError(f'expected NAME=DIR with NAME one of {sorted(SOURCES)}')
    return name, Path(path).expanduser()


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(
        prog='real_set', description='Fetch and convert the real RGB-D development set '
        '(data/real) into VOT-RGBD folders that evaluate reads.')
    ap.add_argument('sequences', nargs='*', help='sequence names (default: all of data/real)')
    ap.add_argument('--output', '-o', type=Path, default=default_output(),
                    help=f'where the sequences go (default {default_output()})')
    ap.add_argument('--source', action='append', type=_source_arg, default=[],
                    metavar='NAME=DIR', help='read a source locally: piv=<clone or mirror of '
                    'TrackingMovingObjects_PIV>, bonn=<clone or mirror of CarlSAZ/EC720-3D>, '
                    'visp=<unpacked visp-images-data>')
    ap.add_argument('--no-frame-check', action='store_true', help='skip the converted-pixel '
                    'check (for a new sequence, before its frames.sha256 exists)')
    args = ap.parse_args(argv)
    try:
        for folder in sequence_folders(args.sequences):
            print(convert(folder, args.output, dict(args.source),
                          check_frames=not args.no_frame_check))
    except (RealSetError, tumset.TumError, OSError, subprocess.SubprocessError) as exc:
        print(f'real_set: error: {exc}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
