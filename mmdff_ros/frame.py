"""ROS-free data types shared by the tracker, the node, the evaluator and the tests."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

# Tracker states (DS-KCF-style state machine, see mmdff_ros.occlusion).
IDLE = 'idle'
TRACKING = 'tracking'
OCCLUDED = 'occluded'
LOST = 'lost'
STATES = (IDLE, TRACKING, OCCLUDED, LOST)


class InputError(ValueError):
    """A frame, box or camera model the tracker cannot use; the message says what is wrong."""


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole model of the colour camera, 0-based pixel coordinates (ROS CameraInfo K)."""
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self):
        vals = (self.fx, self.fy, self.cx, self.cy)
        if not all(math.isfinite(v) for v in vals) or self.fx <= 0 or self.fy <= 0:
            raise InputError(f'invalid intrinsics fx={self.fx} fy={self.fy} '
                             f'cx={self.cx} cy={self.cy}: focal lengths must be finite and > 0')

    @classmethod
    def from_k(cls, k) -> 'Intrinsics':
        """Read a camera matrix K (3 x 3, or its 9 entries row-major as in ROS CameraInfo.k).

        K = [fx 0 cx; 0 fy cy; 0 0 1]; skew and the last row are not used.
        """
        try:
            m = np.asarray(k, dtype=np.float64).reshape(3, 3)
        except (TypeError, ValueError):
            raise InputError(f'K must be a 3x3 camera matrix (9 numbers), got {k!r}') from None
        return cls(fx=float(m[0, 0]), fy=float(m[1, 1]), cx=float(m[0, 2]), cy=float(m[1, 2]))

    @classmethod
    def default_for(cls, width: int, height: int) -> 'Intrinsics':
        """Kinect-v1 style defaults (575.8 px focal, centred principal point)."""
        return cls(575.8, 575.8, width / 2.0, height / 2.0)

    def crop_resize(self, x0: float, y0: float, scale: float) -> 'Intrinsics':
        """Intrinsics of the crop with top-left (x0, y0) resized by ``scale`` (out px per in px)."""
        return Intrinsics(self.fx * scale, self.fy * scale,
                          (self.cx - x0) * scale, (self.cy - y0) * scale)


@dataclass
class Frame:
    """One registered RGB-D pair.

    color: H x W x 3 uint8, RGB order. depth: H x W float32 metres, NaN where invalid, registered
    to colour. intrinsics: the colour camera. stamp: seconds (sensor time, not wall time).
    """
    color: np.ndarray
    depth: np.ndarray
    intrinsics: Intrinsics
    stamp: float = 0.0

    def __post_init__(self):
        c, d = self.color, self.depth
        if not isinstance(c, np.ndarray) or c.dtype != np.uint8 or c.ndim != 3 or c.shape[2] != 3:
            raise InputError(f'colour must be an H x W x 3 uint8 array, got '
                             f'{getattr(c, "shape", None)} {getattr(c, "dtype", type(c))}')
        if not isinstance(d, np.ndarray) or d.dtype != np.float32 or d.ndim != 2:
            raise InputError(f'depth must be an H x W float32 array in metres, got '
                             f'{getattr(d, "shape", None)} {getattr(d, "dtype", type(d))}')
        if c.shape[0] == 0 or c.shape[1] == 0:
            raise InputError('empty image (zero width or height)')
        if c.shape[:2] != d.shape:
            raise InputError(f'colour {c.shape[1]}x{c.shape[0]} and depth {d.shape[1]}x{d.shape[0]} '
                             'differ in size: depth must be registered (aligned) to colour')
        if not isinstance(self.intrinsics, Intrinsics):
            raise InputError('intrinsics missing')

    @property
    def height(self) -> int:
        return self.color.shape[0]

    @property
    def width(self) -> int:
        return self.color.shape[1]


def validate_box(box, width: int, height: int) -> tuple[float, float, float, float]:
    """Check an [x, y, w, h] box (top-left, pixels) against an image; returns it as floats."""
    try:
        x, y, w, h = (float(v) for v in box)
    except (TypeError, ValueError):
        raise InputError(f'box must be 4 numbers [x, y, w, h], got {box!r}') from None
    if not all(math.isfinite(v) for v in (x, y, w, h)):
        raise InputError(f'box {box!r} has non-finite values')
    if w < 2 or h < 2:
        raise InputError(f'box {box!r} is degenerate: width and height must be >= 2 px')
    if x < 0 or y < 0 or x + w > width or y + h > height:
        raise InputError(f'box {box!r} is not inside the {width}x{height} image')
    return x, y, w, h


def clip_box(box, width: int, height: int) -> Optional[tuple[float, float, float, float]]:
    """The part of box (x, y, w, h) inside a width x height image; None if under a pixel wide or
    high there (a target partly out of view is reported by its visible part, as benchmarks
    annotate it)."""
    x, y, w, h = (float(v) for v in box)
    x0, y0 = max(x, 0.0), max(y, 0.0)
    x1, y1 = min(x + w, float(width)), min(y + h, float(height))
    if x1 - x0 < 1.0 or y1 - y0 < 1.0:
        return None
    return x0, y0, x1 - x0, y1 - y0


def elapsed_ms(t0: float) -> float:
    """Milliseconds since ``t0 = time.perf_counter()`` (the unit of TrackResult.timings)."""
    return (time.perf_counter() - t0) * 1e3


@dataclass
class TrackResult:
    """What the tracker says about one frame.

    box: (x, y, w, h) colour px, top-left, or None when the target is absent (occluded or lost).
    score: peak of the C-COT response (confidence). state: one of STATES.
    target_depth: median depth of the target (m) or None. timings: per-stage milliseconds
    (keys such as flow, hha, streams, fusion, ccot_detect, ccot_update, total).
    debug: optional panels (fused feature maps, response map) for the debug image.
    """
    box: Optional[tuple[float, float, float, float]]
    score: float
    state: str
    target_depth: Optional[float] = None
    timings: dict[str, float] = field(default_factory=dict)
    debug: Optional[dict[str, np.ndarray]] = None
