# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Click to track (ROS-free): the box of the object under a pixel, from its depth segment.

The depth at the point (median of the valid depth in a small window) seeds
:class:`~mmdff_ros.segmentation.DepthSegmenter`, the tracker's own segmentation, on a
``click.min_size`` square around the point. The segmenter lets a region outgrow its box by only
``segmentation.growth`` per side (a touching neighbour is cut there), so the box is re-segmented
from the last segment until it stops growing: the object's connected region at its depth,
bounded by depth jumps, the floor and the image border. A jump is a neighbour step beyond
``click.jump_noise_factor`` x sigma(z) (the depth noise model at that depth): the region follows
a curved surface's depth continuity up to its rim, and a table-top object stops where the table
behind it lies a few centimetres deeper (the tracker's 0.2 m floor on jumps let it run over;
the price: a person's arm in front of the torso is a jump too). A point on invalid depth, or
whose segment is missing or covers more than ``click.max_area_fraction`` of the image (a wall,
the floor), is refused with the reason (:class:`~mmdff_ros.frame.InputError`).

A person is not one depth-continuous surface (an arm before the torso, a leg in stride): where
the people detector (``mmdff_ros.people``) finds a person whose box holds the point and the
segment as a part of them (``PART_INSIDE`` of the segment inside, ``click.person_part`` of the
person's area), the click gets the person's box (generated person_walk_in seeds 0-3, a click at
the centre: IoU 0.63-0.74 -> 0.83-0.97).
"""
from __future__ import annotations

import math

import numpy as np

from .frame import box_inside, Frame, InputError
from .params import Params
from .people import PeopleDetector
from .segmentation import DepthSegmenter, estimate_floor

DEPTH_WINDOW = 2      # px: the depth at the point is the median over (2 r + 1)^2 pixels
MAX_ROUNDS = 12       # re-segmentations at most (the searched region doubles per round)
UNBOUNDED = 1e6       # segmentation.growth that never cuts
PART_INSIDE = 0.95    # a segment this much inside a person's box is part of that person


def depth_at(depth_m: np.ndarray, u: float, v: float) -> float:
    """Median valid depth (m) of the window around pixel (u, v); NaN when none is valid."""
    h, w = depth_m.shape
    c, r = int(round(u)), int(round(v))
    crop = depth_m[max(r - DEPTH_WINDOW, 0):r + DEPTH_WINDOW + 1,
                   max(c - DEPTH_WINDOW, 0):c + DEPTH_WINDOW + 1]
    valid = crop[np.isfinite(crop) & (crop > 0)]
    return float(np.median(valid)) if valid.size else math.nan


def box_at_point(frame: Frame, u: float, v: float, params: Params
                 ) -> tuple[tuple[float, float, float, float], str]:
    """
    Return the box (x, y, w, h) of the object under colour pixel (u, v) and how it was found.

    Raises InputError with the reason when the point cannot give a box.
    """
    if not (math.isfinite(u) and math.isfinite(v)):
        raise InputError(f'point ({u}, {v}) is not finite')
    if not (-0.5 <= u < frame.width - 0.5 and -0.5 <= v < frame.height - 0.5):
        raise InputError(f'point ({u:g}, {v:g}) is outside the {frame.width}x{frame.height} '
                         'image')
    p = params.click
    z = depth_at(frame.depth, u, v)
    o = params.occlusion
    if not o.depth_min <= z <= o.depth_max:
        raise InputError(f'no valid depth at ({u:g}, {v:g}) (none within {DEPTH_WINDOW} px, or '
                         f'outside [{o.depth_min:g}, {o.depth_max:g}] m): click on the object, '
                         'not on a hole of the depth image')
    # no growth limit: the cut at a neighbour needs a predicted box, here the box is unknown;
    # the region follows depth continuity against the noise at its depth, up to the jump
    segmenter = DepthSegmenter(params.with_overrides({
        'segmentation.growth': UNBOUNDED, 'segmentation.jump_min': 0.0,
        'segmentation.jump_relative': 0.0,
        'segmentation.jump_noise_factor': float(p.jump_noise_factor)}))
    floor = estimate_floor(frame.depth, frame.intrinsics, params)
    side = float(p.min_size)
    box = (u + 0.5 - side / 2, v + 0.5 - side / 2, side, side)
    for rounds in range(1, MAX_ROUNDS + 1):
        segment = segmenter.segment(frame.depth, frame.intrinsics, box, z, math.nan, floor)
        if segment.box is None:
            raise InputError(f'no depth segment at ({u:g}, {v:g}), depth {z:.2f} m: '
                             f'{segment.reason}')
        grown = segment.box
        if grown[2] * grown[3] > p.max_area_fraction * frame.width * frame.height:
            raise InputError(f'the depth segment at ({u:g}, {v:g}), depth {z:.2f} m, is '
                             f'{grown[2]:.0f}x{grown[3]:.0f} px, more than '
                             f'click.max_area_fraction {p.max_area_fraction:g} of the '
                             f'{frame.width}x{frame.height} image: background (a wall, the '
                             'floor)?')
        if _same(grown, box, segment.step):
            break
        box = grown
    how = f'point ({u:g}, {v:g}): depth segment at {z:.2f} m, {rounds} round(s)'
    person = None if floor is None else _person_of(frame, u, v, grown, params, floor)
    if person is not None:
        return person, how + ', a part of the person detected there'
    return _at_least(grown, float(p.min_size), frame.width, frame.height), how


def _person_of(frame: Frame, u: float, v: float, segment, params: Params, floor):
    """Return the box of a detected person holding point (u, v) and ``segment``; or None."""
    low, high = (float(f) for f in params.click.person_part)
    area = segment[2] * segment[3]
    for person in PeopleDetector(params).detect(frame, floor):
        x, y, w, h = person.box
        if not (x <= u + 0.5 <= x + w and y <= v + 0.5 <= y + h):
            continue
        if box_inside(segment, person.box) >= PART_INSIDE and low <= area / (w * h) < high:
            return tuple(float(c) for c in person.box)
    return None


def _same(a, b, step: int) -> bool:
    """Whether boxes ``a`` and ``b`` agree to the segmenter's work-grid step on every side."""
    return all(abs(p - q) <= step for p, q in zip(
        (a[0], a[1], a[0] + a[2], a[1] + a[3]), (b[0], b[1], b[0] + b[2], b[1] + b[3])))


def _at_least(box, side: float, width: int, height: int) -> tuple[float, float, float, float]:
    """Grow ``box`` about its centre to ``side`` px where it is smaller, inside the image."""
    x, y, w, h = box
    w2, h2 = min(max(w, side), width), min(max(h, side), height)
    x2 = min(max(x - (w2 - w) / 2, 0.0), width - w2)
    y2 = min(max(y - (h2 - h) / 2, 0.0), height - h2)
    return float(x2), float(y2), float(w2), float(h2)
