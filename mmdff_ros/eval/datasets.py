# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
RGB-D sequence loaders (ROS-free): PTB folders, VOT-RGBD folders, rosbag2 recordings + GT.

Every loader returns an :class:`RGBDSequence`; iterating it yields ``(Frame, gt_box or None)``
with frames read lazily (one at a time), so long sequences do not fill the memory.

Bags are read by ``bags.load_bag`` (``rosbags``, never rclpy); :func:`load_sequence` dispatches
to it.
"""
from __future__ import annotations

from dataclasses import dataclass
import json
from pathlib import Path
import re
from typing import Callable, Iterator, Optional
import warnings

import cv2
import numpy as np

from ..frame import Frame, InputError, Intrinsics
from ..image_encodings import millimetres_to_metres

Box = tuple[float, float, float, float]

VOT_FPS = 30.0  # VOT-RGBD folders carry no timestamps: stamps are i / VOT_FPS


class DatasetError(ValueError):
    """A sequence folder, bag or ground-truth file that cannot be read; the text says why."""


@dataclass
class RGBDSequence:
    """A sequence with ground truth. ``len()`` frames; iterate for ``(Frame, box or None)``."""

    name: str
    path: Path
    layout: str                          # 'ptb' | 'vot' | 'bag'
    groundtruth: list[Optional[Box]]
    init_box: Box                        # the box to initialise the tracker with (frame 0)
    _frames: Callable[[], Iterator[Frame]]
    left_out: int = 0                    # trailing frames without ground truth, not scored

    def __len__(self) -> int:
        return len(self.groundtruth)

    def frames(self) -> Iterator[Frame]:
        return self._frames()

    def __iter__(self) -> Iterator[tuple[Frame, Optional[Box]]]:
        return zip(self._frames(), self.groundtruth)


def ptb_depth_to_metres(raw: np.ndarray) -> np.ndarray:
    """
    Convert a PTB depth PNG to metres: undo the 3-bit circular shift.

    d = (d >> 3) | (d << 13) (16-bit rotation, docs/reference.md 'PTB') gives millimetres, 0
    invalid.
    """
    raw = raw.astype(np.uint16)
    return millimetres_to_metres((raw >> 3) | (raw << 13))


# ----------------------------------------------------------------------------- files

def write_groundtruth(path: str | Path, boxes) -> Path:
    """
    Write one ``x,y,w,h`` row per box, ``nan,nan,nan,nan`` for None (absent).

    This is what :func:`read_groundtruth` reads, and the ``predictions.txt`` format of
    ``evaluate``.
    """
    path = Path(path)
    path.write_text(''.join(('nan,nan,nan,nan' if b is None else
                             ','.join(f'{v:.4f}' for v in b)) + '\n' for b in boxes))
    return path


def read_groundtruth(path: Path) -> list[Optional[Box]]:
    """
    Read x,y,w,h per line (comma, tab or space separated; extra columns ignored).

    A line with NaN (or w/h <= 0) is absent. 8 numbers (VOT polygon) become its axis-aligned
    bounding box.
    """
    if not path.is_file():
        raise DatasetError(f'ground-truth file {path} not found')
    boxes: list[Optional[Box]] = []
    for n, line in enumerate(path.read_text().splitlines(), start=1):
        line = line.strip()
        if not line:
            continue
        if line.startswith('m'):
            raise DatasetError(f'{path}:{n}: VOT mask ground truth is not supported (boxes only)')
        try:
            vals = [float(v) for v in re.split(r'[,\s]+', line)]
        except ValueError:
            raise DatasetError(f'{path}:{n}: expected numbers x,y,w,h, got {line!r}') from None
        if len(vals) == 8 and not any(np.isnan(vals)):
            xs, ys = vals[0::2], vals[1::2]
            vals = [min(xs), min(ys), max(xs) - min(xs), max(ys) - min(ys)]
        if len(vals) < 4:
            raise DatasetError(f'{path}:{n}: expected 4 values x,y,w,h, got {line!r}')
        x, y, w, h = vals[:4]
        ok = all(np.isfinite(v) for v in (x, y, w, h)) and w > 0 and h > 0
        boxes.append((x, y, w, h) if ok else None)
    if not boxes:
        raise DatasetError(f'ground-truth file {path} is empty')
    return boxes


def _imread(path: Path, flags: int) -> np.ndarray:
    img = cv2.imread(str(path), flags)
    if img is None:
        raise DatasetError(f'cannot read image {path}')
    return img


def _read_color(path: Path) -> np.ndarray:
    return np.ascontiguousarray(_imread(path, cv2.IMREAD_COLOR)[..., ::-1])


def _read_depth_png(path: Path) -> np.ndarray:
    raw = _imread(path, cv2.IMREAD_UNCHANGED)
    if raw.dtype != np.uint16 or raw.ndim != 2:
        raise DatasetError(f'{path}: depth must be a single-channel 16-bit PNG, got '
                           f'{raw.dtype} with shape {raw.shape}')
    return raw


def _make_frame(color, depth, K, stamp, where) -> Frame:
    try:
        return Frame(color, depth, K, stamp)
    except InputError as exc:
        raise DatasetError(f'{where}: {exc}') from None


def _first_box(name: str, gt: list[Optional[Box]]) -> Box:
    if gt[0] is None:
        raise DatasetError(f'{name}: the first frame has no ground-truth box, so the '
                           'tracker cannot start')
    return gt[0]


def _numbered(folder: Path, exts: tuple[str, ...]) -> list[Path]:
    files = [p for p in folder.iterdir() if p.suffix.lower() in exts] if folder.is_dir() else []

    def number(p: Path) -> int:
        found = re.findall(r'\d+', p.stem)
        return int(found[-1]) if found else -1
    return sorted(files, key=lambda p: (number(p), p.name))


def load_vot(path: str | Path, groundtruth: str | Path | None = None) -> RGBDSequence:
    """
    Load a VOT-RGBD folder.

    color/00000001.jpg|png, depth/00000001.png (uint16 mm, 0 invalid), groundtruth.txt, optional
    intrinsics.txt 'fx fy cx cy' (else Kinect-v1 defaults), optional timestamps.txt, one stamp (s)
    per line (not VOT's; the generator writes it; else i / 30).
    """
    path = Path(path)
    colors = _numbered(path / 'color', ('.jpg', '.jpeg', '.png'))
    depths = _numbered(path / 'depth', ('.png',))
    if not colors or not depths:
        raise DatasetError(f'{path}: not a VOT-RGBD sequence (needs color/*.jpg|png and '
                           'depth/*.png)')
    if len(colors) != len(depths):
        raise DatasetError(f'{path}: {len(colors)} colour images but {len(depths)} depth images')
    gt = read_groundtruth(Path(groundtruth) if groundtruth else path / 'groundtruth.txt')
    if len(gt) != len(colors):
        raise DatasetError(f'{path}: {len(gt)} ground-truth rows for {len(colors)} frames')
    first = _read_color(colors[0])
    K_file = path / 'intrinsics.txt'
    if K_file.is_file():
        try:
            fx, fy, cx, cy = (float(v) for v in K_file.read_text().split()[:4])
            K = Intrinsics(fx, fy, cx, cy)
        except (ValueError, InputError) as exc:
            raise DatasetError(f'{K_file}: expected "fx fy cx cy": {exc}') from None
    else:
        K = Intrinsics.default_for(first.shape[1], first.shape[0])
        warnings.warn(f'{path}: no intrinsics.txt; using Kinect-v1 defaults fx=fy={K.fx} '
                      f'cx={K.cx} cy={K.cy}', stacklevel=2)

    stamps = [i / VOT_FPS for i in range(len(colors))]
    stamp_file = path / 'timestamps.txt'
    if stamp_file.is_file():
        try:
            stamps = [float(v) for v in stamp_file.read_text().split()]
        except ValueError as exc:
            raise DatasetError(f'{stamp_file}: expected one stamp (s) per line: {exc}') from None
        if len(stamps) != len(colors):
            raise DatasetError(f'{stamp_file}: {len(stamps)} stamps for {len(colors)} frames')

    def frames() -> Iterator[Frame]:
        for c, d, t in zip(colors, depths, stamps):
            yield _make_frame(_read_color(c), millimetres_to_metres(_read_depth_png(d)), K, t, c)
    return RGBDSequence(path.name, path, 'vot', gt, _first_box(path.name, gt), frames)


def load_ptb(path: str | Path, groundtruth: str | Path | None = None) -> RGBDSequence:
    """
    Load a PTB folder.

    rgb/r-<ts>-<n>.png, depth/d-<ts>-<n>.png (3-bit circular shift), frames.json
    (K, imageTimestamp/imageFrameID, depthTimestamp/depthFrameID), <name>.txt GT, init.txt.
    """
    path = Path(path)
    meta_file = path / 'frames.json'
    try:
        meta = json.loads(meta_file.read_text())
    except (OSError, ValueError) as exc:
        raise DatasetError(f'{path}: not a PTB sequence (cannot read frames.json: {exc})'
                           ) from None
    try:
        K = Intrinsics.from_k(meta['K'])
    except (KeyError, InputError) as exc:
        raise DatasetError(f'{meta_file}: K must be a 3x3 camera matrix ({exc})') from None
    keys = ('imageTimestamp', 'imageFrameID', 'depthTimestamp', 'depthFrameID')
    if all(key in meta for key in keys):
        its, ids, dts, dids = (list(meta[key]) for key in keys)
        if not len(its) == len(ids) == len(dts) == len(dids):
            raise DatasetError(f'{meta_file}: timestamp and frame-id lists differ in length')
        colors = [path / 'rgb' / f'r-{t}-{n}.png' for t, n in zip(its, ids)]
        depths = [path / 'depth' / f'd-{t}-{n}.png' for t, n in zip(dts, dids)]
        # Timestamps are taken as microseconds (Kinect/OpenNI clock) -- an assumption.
        stamps = [(t - its[0]) * 1e-6 for t in its]
    else:
        colors = _numbered(path / 'rgb', ('.png',))
        depths = _numbered(path / 'depth', ('.png',))
        stamps = [i / VOT_FPS for i in range(len(colors))]
    if len(colors) != len(depths):
        raise DatasetError(f'{path}: {len(colors)} colour images but {len(depths)} depth images')
    gt_file = Path(groundtruth) if groundtruth else path / f'{path.name}.txt'
    gt = read_groundtruth(gt_file)
    if len(gt) > len(colors):
        raise DatasetError(f'{path}: {len(gt)} ground-truth rows for {len(colors)} frames')
    # PTB's own folders may list more frames than they label (bear_front: 281 rows for 295
    # frames): the trailing frames cannot be scored and are left out, not refused.
    left_out = len(colors) - len(gt)
    if left_out:
        warnings.warn(f'{path}: {len(gt)} ground-truth rows for {len(colors)} frames; the last '
                      f'{left_out} frames have no ground truth and are left out', stacklevel=2)
        colors, depths, stamps = colors[:len(gt)], depths[:len(gt)], stamps[:len(gt)]
    missing = [p for p in colors + depths if not p.is_file()]
    if missing or not colors:
        raise DatasetError(f'{path}: {len(missing)} of the PTB images listed in frames.json are '
                           f'missing (first: {missing[0] if missing else "rgb/ is empty"})')
    init_file = path / 'init.txt'
    init = read_groundtruth(init_file)[0] if init_file.is_file() else _first_box(path.name, gt)
    if init is None:
        raise DatasetError(f'{init_file}: the initial box is not a valid x,y,w,h')

    def frames() -> Iterator[Frame]:
        for c, d, t in zip(colors, depths, stamps):
            yield _make_frame(_read_color(c), ptb_depth_to_metres(_read_depth_png(d)), K, t, c)
    return RGBDSequence(path.name, path, 'ptb', gt, init, frames, left_out)


# ----------------------------------------------------------------------------- dispatch

def _bag_root(path: Path) -> Path:
    """Return what rosbags opens: the recording's folder, or a bare .mcap / .db3 (no metadata)."""
    return path.parent if path.is_file() and (path.parent / 'metadata.yaml').is_file() else path


def is_bag(path: str | Path) -> bool:
    path = Path(path)
    root = _bag_root(path)
    return (root / 'metadata.yaml').is_file() or path.suffix in ('.mcap', '.db3')


def load_sequence(path: str | Path, groundtruth: str | Path | None = None,
                  **bag_options) -> RGBDSequence:
    """Detect the layout of ``path`` (PTB folder, VOT-RGBD folder, rosbag2) and load it."""
    path = Path(path)
    if not path.exists():
        raise DatasetError(f'{path} does not exist')
    if is_bag(path):
        if groundtruth is None:
            raise DatasetError(f'{path} is a rosbag2 recording: pass its ground-truth file '
                               '(--groundtruth)')
        from .bags import load_bag   # the bag reader (and rosbags) only when a bag is read
        return load_bag(path, groundtruth, **bag_options)
    if (path / 'frames.json').is_file():
        return load_ptb(path, groundtruth)
    if (path / 'color').is_dir():
        return load_vot(path, groundtruth)
    raise DatasetError(f'{path}: not a sequence: expected a PTB folder (frames.json, rgb/, '
                       'depth/), a VOT-RGBD folder (color/, depth/, groundtruth.txt) or a rosbag2 '
                       'recording (metadata.yaml)')


def find_sequences(root: str | Path) -> list[Path]:
    """Sequence folders directly under ``root`` (or ``root`` itself if it is one), sorted."""
    root = Path(root)

    def is_seq(p: Path) -> bool:
        return (p / 'frames.json').is_file() or (p / 'color').is_dir() or is_bag(p)
    if is_seq(root):
        return [root]
    return sorted(p for p in root.iterdir() if p.is_dir() and is_seq(p)) if root.is_dir() else []
