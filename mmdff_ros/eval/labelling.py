# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
``label_sequence``: depth-assisted ground-truth boxes for a converted RGB-D sequence (ROS-free).

Two steps, each writing contact sheets (PNG) a person checks by looking:

1. ``propose``: boxes from depth, propagated frame to frame from an initial box. ``static``
   (fixed camera): the foreground against the per-pixel median depth of the sequence, the
   connected region that overlaps the previous box most. ``flow`` (moving camera, rigid
   object): the box moved by the similarity that its tracked corners fit best. The
   proposals are written as a keyframes file (one row per frame).
2. ``apply``: the keyframes file, after the person corrected it (rows deleted, boxes edited,
   ``absent`` rows added), is interpolated into ``groundtruth.txt``: linear between two box
   keyframes, absent from an ``absent`` keyframe up to the next keyframe.

Keyframes file: ``<frame> <x> <y> <w> <h>`` or ``<frame> absent`` per line, frames numbered from
1 as the colour files are (``color/00000001.png``), ``#`` starts a comment. The first and the last
frame must be keyframes, and a box keyframe followed by an absent one must be adjacent frames
(the frame the target leaves is a choice the person makes, not an interpolation).
"""
from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import Optional, Sequence
import warnings

import cv2
import numpy as np

from .datasets import _numbered, write_groundtruth
from .metrics import iou
from ..viz import draw_box, draw_caption

Box = tuple[float, float, float, float]
PROPOSAL_COLOUR = (0, 200, 255)  # BGR
GT_COLOUR = (0, 255, 0)


class LabelError(ValueError):
    """A keyframes file or labelling input that cannot be used; the text says why."""


# ----------------------------------------------------------------------------- proposals

def background_depth(depths: Sequence[np.ndarray]) -> np.ndarray:
    """Per-pixel median of the valid depths (> 0) over the frames; 0 where none is valid."""
    stack = np.stack([np.where(d > 0, d, np.nan) for d in depths]).astype(np.float64)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)  # all-NaN pixels: 0 below
        bg = np.nanmedian(stack, axis=0)
    return np.nan_to_num(bg, nan=0.0)


def component_boxes(mask: np.ndarray, min_area: int) -> list[Box]:
    """Bounding boxes of the connected regions of ``mask`` with at least ``min_area`` pixels."""
    n, _, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    return [tuple(float(v) for v in stats[i, :4]) for i in range(1, n)
            if stats[i, cv2.CC_STAT_AREA] >= min_area]


def foreground_mask(depth: np.ndarray, background: np.ndarray, min_diff: float = 0.2,
                    open_px: int = 5) -> np.ndarray:
    """
    Pixels nearer than the background by ``min_diff`` m (or valid where it is not).

    Only nearer: a person in front of the wall, not the wall seen through where the person
    stood in the median's frames. An opening of ``open_px`` removes speckle of the depth edges.
    """
    valid = depth > 0
    mask = valid & ((background <= 0) | (background - depth > min_diff))
    kernel = np.ones((open_px, open_px), np.uint8)
    return cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_OPEN, kernel) > 0


def flow_box(previous_grey: np.ndarray, grey: np.ndarray, box: Box,
             min_points: int = 8) -> Optional[Box]:
    """
    Move ``box`` with the object seen in ``previous_grey`` and then ``grey``.

    Corners inside it are tracked (pyramidal Lucas-Kanade, kept only when tracking them back
    lands within 1 px), a RANSAC similarity is fitted to them, and the box's centre is moved and
    its size scaled by it. None when fewer than ``min_points`` survive.
    """
    x, y, w, h = box
    mask = np.zeros_like(previous_grey)
    mask[int(max(y + 0.1 * h, 0)):int(y + 0.9 * h), int(max(x + 0.1 * w, 0)):int(x + 0.9 * w)] = 1
    p0 = cv2.goodFeaturesToTrack(previous_grey, 300, 0.01, 5, mask=mask)
    if p0 is None or len(p0) < min_points:
        return None
    lk = {'winSize': (21, 21), 'maxLevel': 3}
    p1, ok1, _ = cv2.calcOpticalFlowPyrLK(previous_grey, grey, p0, None, **lk)
    back, ok2, _ = cv2.calcOpticalFlowPyrLK(grey, previous_grey, p1, None, **lk)
    good = (ok1[:, 0] == 1) & (ok2[:, 0] == 1) & (np.linalg.norm(back - p0, axis=2)[:, 0] < 1.0)
    if good.sum() < min_points:
        return None
    m, _ = cv2.estimateAffinePartial2D(p0[good], p1[good], method=cv2.RANSAC,
                                       ransacReprojThreshold=2.0)
    if m is None:
        return None
    # Centre moved, size scaled; the rotation is left out: it would only inflate an axis-aligned
    # box frame after frame.
    cx, cy = m @ np.array([x + w / 2, y + h / 2, 1.0])
    scale = float(np.sqrt(abs(np.linalg.det(m[:, :2]))))
    return (float(cx - scale * w / 2), float(cy - scale * h / 2), scale * w, scale * h)


def pick(candidates: Sequence[Box], previous: Box, max_jump: float) -> Optional[Box]:
    """
    Return the candidate that continues ``previous``: the largest IoU, else the nearest centre.

    None (the target left) when no candidate overlaps and the nearest centre is farther than
    ``max_jump`` times the previous box's diagonal.
    """
    if not candidates:
        return None
    best = max(candidates, key=lambda c: iou(c, previous))
    if iou(best, previous) > 0:
        return best
    px, py = previous[0] + previous[2] / 2, previous[1] + previous[3] / 2

    def dist(c):
        return np.hypot(c[0] + c[2] / 2 - px, c[1] + c[3] / 2 - py)
    near = min(candidates, key=dist)
    return near if dist(near) <= max_jump * np.hypot(previous[2], previous[3]) else None


def propose(depths: Sequence[np.ndarray], init_box: Box, mode: str = 'static', *,
            colors: Sequence[np.ndarray] = (), background: Optional[np.ndarray] = None,
            min_diff: float = 0.2, min_area: int = 400,
            max_jump: float = 1.5) -> list[Optional[Box]]:
    """
    Propose a box per frame, frame 0 being ``init_box``.

    ``static``: foreground components of ``depths`` (metres, 0 invalid) against ``background``
    (default: the median of ``depths``; give the median of a longer recording when the target
    stays in most frames). ``flow``: the box moved through ``colors`` (BGR) by :func:`flow_box`.
    Once the target is lost (None) the last known box keeps being searched from.
    """
    if mode not in ('static', 'flow'):
        raise LabelError(f'unknown proposal mode {mode!r} (static or flow)')
    if mode == 'flow' and len(colors) != len(depths):
        raise LabelError(f'flow proposals need the colour frames ({len(colors)} for '
                         f'{len(depths)} depth frames)')
    out: list[Optional[Box]] = [tuple(float(v) for v in init_box)]
    last = out[0]
    if mode == 'static':
        bg = background if background is not None else background_depth(depths)
    else:
        greys = [cv2.cvtColor(c, cv2.COLOR_BGR2GRAY) for c in colors]
    for i in range(1, len(depths)):
        if mode == 'static':
            mask = foreground_mask(depths[i], bg, min_diff)
            box = pick(component_boxes(mask, min_area), last, max_jump)
        else:
            box = flow_box(greys[i - 1], greys[i], last)
        out.append(box)
        last = box or last
    return out


# ----------------------------------------------------------------------------- keyframes

def read_keyframes(path: Path) -> dict[int, Optional[Box]]:
    """Read a keyframes file (see the module docstring): frame number (from 1) -> box or None."""
    keys: dict[int, Optional[Box]] = {}
    try:
        lines = Path(path).read_text().splitlines()
    except OSError as exc:
        raise LabelError(f'cannot read keyframes {path}: {exc}') from None
    for n, line in enumerate(lines, start=1):
        fields = line.split('#', 1)[0].split()
        if not fields:
            continue
        try:
            frame = int(fields[0])
            if fields[1:] == ['absent']:
                box = None
            else:
                box = tuple(float(v) for v in fields[1:])
                if len(box) != 4 or box[2] <= 0 or box[3] <= 0:
                    raise ValueError
        except ValueError:
            raise LabelError(f'{path}:{n}: expected "<frame> x y w h" (w, h > 0) or '
                             f'"<frame> absent", got {line!r}') from None
        if frame < 1 or frame in keys:
            raise LabelError(f'{path}:{n}: frame {frame} is repeated or < 1')
        keys[frame] = box
    return keys


def write_keyframes(path: Path, boxes: Sequence[Optional[Box]], header: str = '') -> Path:
    """Write one keyframe per frame (the proposals); ``header`` lines become comments."""
    lines = [f'# {h}' for h in header.splitlines()]
    for i, b in enumerate(boxes, start=1):
        lines.append(f'{i} absent' if b is None else f'{i} ' + ' '.join(f'{v:.1f}' for v in b))
    Path(path).write_text('\n'.join(lines) + '\n')
    return Path(path)


def interpolate(keys: dict[int, Optional[Box]], frames: int) -> list[Optional[Box]]:
    """Ground truth for ``frames`` frames from keyframes (rules in the module docstring)."""
    if not keys:
        raise LabelError('no keyframes')
    order = sorted(keys)
    if order[0] != 1 or order[-1] != frames:
        raise LabelError(f'the first (1) and last ({frames}) frames must be keyframes; got '
                         f'{order[0]} .. {order[-1]}')
    out: list[Optional[Box]] = []
    for a, b in zip(order, order[1:]):
        ka, kb = keys[a], keys[b]
        if ka is not None and kb is None and b != a + 1:
            raise LabelError(f'frames {a + 1}..{b - 1} lie between a box ({a}) and absent '
                             f'({b}): add a keyframe where the target leaves')
        for f in range(a, b):
            if ka is None or kb is None:
                out.append(ka)
            else:
                t = (f - a) / (b - a)
                out.append(tuple(float(va + t * (vb - va)) for va, vb in zip(ka, kb)))
    out.append(keys[order[-1]])
    return out


# ----------------------------------------------------------------------------- viewing

def contact_sheet(images: Sequence[np.ndarray], path: Path, boxes=(), labels=(),
                  cols: int = 5, width: int = 320, colours=(),
                  crop: Optional[Box] = None) -> Path:
    """
    Write a grid of thumbnails (BGR) with boxes drawn, each captioned with its label.

    ``boxes``: per image a list of boxes (None skipped), drawn in ``colours`` (one per list
    position) on the full-size image before resizing, so they are where the pixels are.
    ``crop`` (x, y, w, h): show only that part of each image, enlarged, to judge small targets.
    """
    tiles = []
    for i, image in enumerate(images):
        img = image.copy()
        for j, box in enumerate(boxes[i] if i < len(boxes) else ()):
            if box is not None:
                draw_box(img, box, colours[j] if j < len(colours) else GT_COLOUR,
                         1 if crop else 3)
        if crop is not None:
            x, y, w, h = (int(round(v)) for v in crop)
            img = img[max(y, 0):y + h, max(x, 0):x + w]
        tile = cv2.resize(img, (width, round(img.shape[0] * width / img.shape[1])),
                          interpolation=cv2.INTER_NEAREST if crop else cv2.INTER_AREA)
        draw_caption(tile, labels[i] if i < len(labels) else str(i + 1), (255, 255, 255))
        tiles.append(tile)
    if not tiles:
        raise LabelError('no images for the contact sheet')
    blank = np.zeros_like(tiles[0])
    tiles += [blank] * (-len(tiles) % cols)
    rows = [np.hstack(tiles[r:r + cols]) for r in range(0, len(tiles), cols)]
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), np.vstack(rows))
    return Path(path)


def read_frames(folder: Path) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Colour (BGR) and depth (metres, 0 invalid) of a converted VOT-RGBD folder."""
    colors = _numbered(folder / 'color', ('.png', '.jpg'))
    depths = _numbered(folder / 'depth', ('.png',))
    if not colors or len(colors) != len(depths):
        raise LabelError(f'{folder}: expected as many color/ as depth/ images, got '
                         f'{len(colors)} and {len(depths)}')
    return ([cv2.imread(str(p), cv2.IMREAD_COLOR) for p in colors],
            [cv2.imread(str(p), cv2.IMREAD_UNCHANGED).astype(np.float64) * 0.001
             for p in depths])


def _box_arg(text: str) -> Box:
    try:
        box = tuple(float(v) for v in text.replace(',', ' ').split())
    except ValueError:
        box = ()
    if len(box) != 4 or box[2] <= 0 or box[3] <= 0:
        raise argparse.ArgumentTypeError(f'expected x,y,w,h with w, h > 0, got {text!r}')
    return box


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog='label_sequence', description='Depth-assisted ground '
                                 'truth for a converted RGB-D sequence (see the module doc).')
    sub = ap.add_subparsers(dest='command', required=True)
    p = sub.add_parser('propose', help='propose a box per frame; write keyframes + sheet')
    p.add_argument('frames', type=Path, help='converted sequence folder (color/, depth/)')
    p.add_argument('--init', type=_box_arg, required=True, help='x,y,w,h on frame 1')
    p.add_argument('--mode', choices=('static', 'flow'), default='static')
    p.add_argument('--background', type=Path, help='static: converted folder of the same camera '
                   'whose median depth is the background (default: the sequence itself)')
    p.add_argument('--keyframes', type=Path, required=True, help='keyframes file to write')
    p.add_argument('--sheet', type=Path, help='contact sheet PNG (default beside keyframes)')
    p.add_argument('--crop', type=_box_arg, help='x,y,w,h: sheet of that region only, enlarged')
    a = sub.add_parser('apply', help='interpolate keyframes into groundtruth.txt + sheet')
    a.add_argument('frames', type=Path, help='converted sequence folder (color/, depth/)')
    a.add_argument('--keyframes', type=Path, required=True)
    a.add_argument('--groundtruth', type=Path, required=True, help='groundtruth.txt to write')
    a.add_argument('--sheet', type=Path, help='contact sheet PNG (default beside groundtruth)')
    a.add_argument('--crop', type=_box_arg, help='x,y,w,h: sheet of that region only, enlarged')
    args = ap.parse_args(argv)
    try:
        colors, depths = read_frames(args.frames)
        labels = [str(i) for i in range(1, len(colors) + 1)]
        if args.command == 'propose':
            bg = background_depth(read_frames(args.background)[1]) if args.background else None
            boxes = propose(depths, args.init, args.mode, colors=colors, background=bg)
            write_keyframes(args.keyframes, boxes, f'proposals ({args.mode}) for {args.frames}'
                            f' from {list(args.init)}; check the sheet, correct, then apply')
            sheet = args.sheet or args.keyframes.with_suffix('.png')
            contact_sheet(colors, sheet, [[b] for b in boxes], labels,
                          colours=[PROPOSAL_COLOUR], crop=args.crop)
        else:
            keys = read_keyframes(args.keyframes)
            boxes = interpolate(keys, len(colors))
            write_groundtruth(args.groundtruth, boxes)
            sheet = args.sheet or args.groundtruth.with_name('groundtruth.png')
            captions = [f'{n}{" key" if n in keys else ""}' for n in range(1, len(colors) + 1)]
            contact_sheet(colors, sheet, [[b] for b in boxes], captions, crop=args.crop)
        print(sheet)
    except LabelError as exc:
        print(f'label_sequence: error: {exc}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
