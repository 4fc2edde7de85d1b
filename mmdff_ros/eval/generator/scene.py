# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
What a generated frame shows (ROS-free).

The room's and the camera's constants, the textured :class:`Cuboid` and the :class:`Scene` of
one frame.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Sequence

import numpy as np


FPS = 30.0                    # frame rate of the generated stream (stamps are i / FPS)
# The people scenes come at the lower rates of such installations (stamps i / their rate).
SCENE_FPS = {'person_walk_in': 15.0, 'people_touching': 20.0, 'person_turning': 18.0,
             'people_near_camera': 6.0}
FOCAL_640 = 550.0             # focal length (px) at 640 px width; scales with the image width
CAMERA_HEIGHT = 1.3           # m above the floor
CAMERA_PITCH = math.radians(12.0)  # downward tilt
ROOM = {'x_min': -2.6, 'x_max': 2.6, 'ceiling': 2.7, 'back': 4.2}  # floor at y = 0, world y up
# An open door in the back wall shows a corridor beyond the depth range.
DOOR = {'x_min': 0.9, 'x_max': 1.8, 'top': 2.0, 'corridor': 6.5}
DEPTH_RANGE = (0.5, 4.5)      # m; outside -> NaN (Kinect-like working range)
NEAR_DEPTH_RANGE = (0.2, 1.5)  # m: the table_top camera's (a RealSense SR300 at short range)
MIN_VISIBLE_FRACTION = 0.1    # GT absent below this visible fraction of the silhouette
EXPOSURE = 0.5 / FPS          # s: motion blur integrates the image motion over this time
LIGHT_DIR = np.array([-0.35, 0.85, -0.4])  # towards the light (world), normalised below
TEXTURE_SIZE = 128            # object texture side (px)
OBJECT_BLUR_EXPOSURE = 0.8    # frames: exposure of the motion_blur scene (a slow shutter)
OBJECT_BLUR_STEPS = 6         # renders averaged over that exposure

Box = tuple[float, float, float, float]


class GeneratorError(ValueError):
    """Unknown attribute or unusable generator arguments."""


@dataclass
class Cuboid:
    """A textured box: centre (world, m), half extents (m), yaw about world y (rad)."""

    center: np.ndarray
    half: np.ndarray
    yaw: float
    texture: np.ndarray
    tilt: float = 0.0  # rad about the box's own x axis after the yaw (a swinging limb)

    def rotation(self) -> np.ndarray:
        return _rot_y(self.yaw) @ _rot_x(self.tilt) if self.tilt else _rot_y(self.yaw)

    def corners(self) -> np.ndarray:
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)],
                         float)
        return self.center + (signs * self.half) @ self.rotation().T


@dataclass
class Scene:
    """
    What one frame shows.

    Camera pose, lighting, moving objects (the first ``target_parts`` are the target) and
    static clutter (rendered once with the room while the camera stands still).
    """

    cam_pos: np.ndarray
    cam_rot: np.ndarray        # R_wc: camera (x right, y down, z forward) -> world (y up)
    objects: list[Cuboid]
    static: list[Cuboid] = field(default_factory=list)
    light_gain: float = 1.0
    light_tint: np.ndarray = field(default_factory=lambda: np.ones(3))
    light_dir: np.ndarray = field(default_factory=lambda: LIGHT_DIR / np.linalg.norm(LIGHT_DIR))
    blur: tuple[float, float] = (0.0, 0.0)  # px the image moves during the exposure (camera shake)
    invalid_band: int = 0      # px of invalid depth at the left edge (RealSense D4xx stereo)
    target_parts: int = 1      # leading objects that make up the target (an articulated person)
    noise: float = 2.0         # colour sensor noise std (8-bit levels); high gain in dim light
    depth_range: tuple[float, float] = DEPTH_RANGE  # m: valid measured depth


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def camera_rotation(yaw: float = 0.0, pitch: float = CAMERA_PITCH,
                    roll: float = 0.0) -> np.ndarray:
    """R_wc for a camera yawed left/right, pitched down by ``pitch`` and rolled about its axis."""
    flip = np.diag([1.0, -1.0, 1.0])  # camera y is down, world y is up
    return _rot_y(yaw) @ _rot_x(pitch) @ flip @ _rot_z(roll)


def shake(s: float, amplitudes: Sequence[float], freqs: Sequence[float],
          phases: Sequence[float]) -> float:
    """Hand tremor: a sum of sinusoids (rad or m) at time ``s``."""
    return sum(a * math.sin(2 * math.pi * f * s + p) for a, f, p in zip(amplitudes, freqs, phases))
