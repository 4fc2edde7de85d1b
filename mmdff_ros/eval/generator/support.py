# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""The support scenes (ROS-free): a rigid target standing on a table top or a shelf board."""
from __future__ import annotations

import math

import cv2
import numpy as np

from .render import _palette, make_texture
from .scene import _rot_y, camera_rotation, Cuboid, DEPTH_RANGE, FPS, NEAR_DEPTH_RANGE, Scene, \
    shake, TEXTURE_SIZE


def _plain_texture(rng: np.random.Generator, base, grain: float = 6.0) -> np.ndarray:
    """Make a weakly textured surface (a table top, a plastered wall): ``base`` RGB, shaded."""
    size = (TEXTURE_SIZE, TEXTURE_SIZE)
    low = cv2.resize(rng.random((5, 5)).astype(np.float32), size,
                     interpolation=cv2.INTER_CUBIC)[..., None]
    img = np.asarray(base, float) * (0.9 + 0.2 * low) + rng.normal(0, grain, size + (3,))
    return np.clip(img, 0, 255).astype(np.uint8)


def _notebook_texture(rng: np.random.Generator) -> np.ndarray:
    """Make a ruled notebook page: light paper with blue lines and a dark margin line."""
    img = _plain_texture(rng, (232, 230, 222), 3.0)
    img[::8] = (120, 140, 200)
    img[:, 14:16] = (190, 60, 60)
    return img


def _table_top(rng: np.random.Generator, wood: np.ndarray):
    """
    Draw the table_top set: a 10-13 cm box on a table, three neighbours, a notebook in front.

    Returns the target's half extents and centre, the support (the table), the other objects,
    the camera's distance and pitch, and the depth camera's range.
    """
    side = rng.uniform(0.10, 0.13)
    half = np.array([side / 2, side / 2, 0.45 * side])
    top, zt = 0.75, 1.3
    center = np.array([0.0, top + half[1], zt])
    support = [Cuboid(np.array([0.0, top / 2, zt]), np.array([0.7, top / 2, 0.45]), 0.0, wood)]
    gaps = rng.uniform(0.03, 0.06, 3)
    neighbours = [((0.05, 0.09, 0.05), (-(half[0] + gaps[0] + 0.05), 0.0)),
                  ((0.06, 0.045, 0.07), (half[0] + gaps[1] + 0.06, 0.02)),
                  ((0.08, 0.06, 0.04), (0.03, half[2] + gaps[2] + 0.04))]
    objects = [Cuboid(np.array([x, top + h[1], zt + dz]), np.array(h),
                      float(rng.uniform(-0.3, 0.3)), make_texture(rng, _palette(rng)))
               for h, (x, dz) in neighbours]
    objects.append(Cuboid(np.array([rng.uniform(-0.06, 0.06), top + 0.008,
                                    zt - half[2] - rng.uniform(0.05, 0.08) - 0.14]),
                          np.array([0.1, 0.008, 0.14]), float(rng.uniform(-0.3, 0.3)),
                          _notebook_texture(rng)))
    distance, pitch = 0.6, math.radians(rng.uniform(35.0, 45.0))
    return half, center, support, objects, distance, pitch, NEAR_DEPTH_RANGE


def _shelf(rng: np.random.Generator, wood: np.ndarray):
    """Draw the shelf set: a box on a board 0-3 cm in front of a wall, a book on either side."""
    half = np.array([rng.uniform(0.08, 0.10), rng.uniform(0.10, 0.13), 0.07])
    wall_z, board_y = 2.0, 0.9
    center = np.array([0.0, board_y + 0.015 + half[1],
                       wall_z - half[2] - rng.uniform(0.0, 0.03)])
    plaster = _plain_texture(rng, rng.uniform((180, 175, 160), (225, 220, 205)))
    support = [Cuboid(np.array([0.0, 1.2, wall_z + 0.02]), np.array([1.2, 1.2, 0.02]), 0.0,
                      plaster),
               Cuboid(np.array([0.0, board_y, wall_z - 0.17]), np.array([0.8, 0.015, 0.17]),
                      0.0, wood)]
    gaps = rng.uniform(0.03, 0.06, 2)
    objects = []
    for sign, gap in zip((-1, 1), gaps):   # books standing against the wall
        h = np.array([0.02, rng.uniform(0.1, 0.14), 0.1])
        objects.append(Cuboid(np.array([sign * (half[0] + gap + h[0]), board_y + 0.015 + h[1],
                                        wall_z - h[2]]), h, 0.0,
                              make_texture(rng, _palette(rng))))
    distance, pitch = 1.1, math.radians(rng.uniform(12.0, 20.0))
    return half, center, support, objects, distance, pitch, DEPTH_RANGE


def support_scenario(attribute: str, rng: np.random.Generator, n: int):
    """
    Return frame index -> Scene for a rigid target standing on a support surface.

    ``table_top``: a textured box (10-13 cm) on a table among other objects (3-6 cm gaps), a
    notebook lying in front, seen from about 0.6 m by a hand-held camera looking down at
    35-45 degrees (short-range depth, ``NEAR_DEPTH_RANGE``): the table top surrounds the
    target's base at its depth. ``shelf``: a box on a shelf board 0-3 cm in front of a wall,
    books beside it, seen from about 1.1 m. The camera sways slowly around the target and
    trembles (the target moves some 30 px and changes scale by ~15 %).
    """
    target_palette = _palette(rng)
    wood = _plain_texture(rng, rng.uniform((120, 80, 45), (190, 140, 90)))
    shake_phase = rng.uniform(0, 2 * math.pi, 8)
    half, center, support, objects, distance, pitch, depth_range = (
        _table_top if attribute == 'table_top' else _shelf)(rng, wood)
    target = Cuboid(center, half, float(rng.uniform(-0.3, 0.3)), make_texture(rng, target_palette))

    def at(i: int) -> Scene:
        s = i / FPS
        orbit = 0.15 * math.sin(2 * math.pi * s / 5.0 + shake_phase[0])   # slow sway around it
        tilt = pitch + 0.05 * math.sin(2 * math.pi * s / 4.0 + shake_phase[1])
        d = distance * (1.0 + 0.08 * math.sin(2 * math.pi * s / 4.5 + shake_phase[2]))
        forward = _rot_y(orbit) @ np.array([0.0, -math.sin(tilt), math.cos(tilt)])
        yaw = orbit + shake(s, (0.03, 0.008), (0.6, 4.1), shake_phase[3:5])
        aim = tilt + shake(s, (0.02, 0.006), (0.8, 5.3), shake_phase[5:7])
        roll = 0.03 * math.sin(2 * math.pi * s / 3.7 + shake_phase[7])
        return Scene(center - d * forward, camera_rotation(yaw, aim, roll), [target],
                     support + objects, depth_range=depth_range)

    return at
