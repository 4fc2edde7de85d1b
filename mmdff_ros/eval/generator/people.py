# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""The people scenes (ROS-free): articulated walkers under a static high camera."""
from __future__ import annotations

from dataclasses import dataclass
import math
from math import pi
from typing import Sequence

import numpy as np

from .render import _palette, make_texture
from .scene import _rot_x, _rot_y, camera_rotation, Cuboid, Scene, SCENE_FPS, TEXTURE_SIZE


# ----------------------------------------------------------------------------- people scenes

HIGH_CAMERA = {'pos': (0.0, 2.4, 0.6), 'pitch': math.radians(30.0)}  # wall-mounted, tilted down
# Body of a 1.75 m walker (m, body frame: x right, y up, z forward): half extents and joints.
BODY = {'leg': (0.075, 0.44, 0.085), 'hip': (0.10, 0.88), 'torso': (0.19, 0.30, 0.12),
        'torso_y': 1.16, 'head': (0.095, 0.15, 0.11), 'head_y': 1.60,
        'arm': (0.055, 0.32, 0.06), 'shoulder': (0.24, 1.43)}
STRIDE = 1.4          # m walked per leg cycle (two steps)
LEG_SWING = 0.42      # rad: leg amplitude at walking speed (the arms swing 0.7 x, opposite)
WALK_SPEED = 1.2      # m/s: full swing at this speed and above, proportionally less below


@dataclass
class Walker:
    """
    A person following keyframes; absent outside [first u, last u].

    Keyframes: sequence fraction u, x, z, heading rad (heading 0 = away from the camera,
    pi / 2 = to the right).
    """

    keys: Sequence[tuple[float, float, float, float]]
    clothes: tuple[np.ndarray, np.ndarray, np.ndarray]   # shirt, trousers, head textures
    phase: float = 0.0

    def pose(self, u: float, span_s: float):
        """
        Return (x, z, heading, leg swing angle) at u, None when absent.

        ``span_s``: the seconds the whole sequence lasts (walking speed -> swing amplitude).
        """
        keys = np.asarray(self.keys, float)
        if not keys[0, 0] <= u <= keys[-1, 0]:
            return None
        x, z, heading = (float(np.interp(u, keys[:, 0], keys[:, k])) for k in (1, 2, 3))
        # Distance walked so far (piecewise linear path) sets the gait phase.
        steps = np.hypot(np.diff(keys[:, 1]), np.diff(keys[:, 2]))
        done = np.clip((u - keys[:-1, 0]) / np.maximum(np.diff(keys[:, 0]), 1e-9), 0, 1)
        walked = float(steps @ done)
        seg = min(int(np.searchsorted(keys[:, 0], u, side='right')) - 1, len(steps) - 1)
        speed = steps[seg] / max((keys[seg + 1, 0] - keys[seg, 0]) * span_s, 1e-9)
        swing = LEG_SWING * min(speed / WALK_SPEED, 1.0) * math.sin(
            2 * math.pi * walked / STRIDE + self.phase)
        return x, z, heading, swing


def person_parts(x: float, z: float, heading: float, swing: float,
                 clothes: tuple[np.ndarray, np.ndarray, np.ndarray]) -> list[Cuboid]:
    """
    Make torso, head, two legs and two arms of a walker standing on the floor at (x, z).

    Legs swing by +-``swing`` about the hips, arms by 0.7 x that, opposite, about the shoulders.
    """
    shirt, trousers, head_tex = clothes
    rot = _rot_y(heading)
    base = np.array([x, 0.0, z])

    def limb(half, joint, angle, tex):
        # A box hanging from ``joint`` (body frame), rotated by ``angle`` about the body x axis.
        centre = np.array(joint) + _rot_x(angle) @ np.array([0.0, -half[1], 0.0])
        return Cuboid(base + rot @ centre, np.array(half), heading, tex, angle)

    hx, hy = BODY['hip']
    sx, sy = BODY['shoulder']
    return [Cuboid(base + np.array([0.0, BODY['torso_y'], 0.0]), np.array(BODY['torso']),
                   heading, shirt),
            Cuboid(base + np.array([0.0, BODY['head_y'], 0.0]), np.array(BODY['head']),
                   heading, head_tex),
            limb(BODY['leg'], (-hx, hy, 0.0), swing, trousers),
            limb(BODY['leg'], (hx, hy, 0.0), -swing, trousers),
            limb(BODY['arm'], (-sx, sy, 0.0), -0.7 * swing, shirt),
            limb(BODY['arm'], (sx, sy, 0.0), 0.7 * swing, shirt)]


N_PARTS = 6  # objects per person_parts()


def _clothes(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Shirt (a patterned texture), darker trousers, and a head: skin below, hair on top."""
    shirt = make_texture(rng, _palette(rng))
    trousers = (make_texture(rng, _palette(rng)) * rng.uniform(0.35, 0.6)).astype(np.uint8)
    skin = np.array([rng.uniform(150, 230), rng.uniform(110, 170), rng.uniform(80, 140)])
    head = np.clip(skin + rng.normal(0, 6, (TEXTURE_SIZE, TEXTURE_SIZE, 3)), 0, 255)
    head[int(0.65 * TEXTURE_SIZE):] = rng.uniform(20, 70, 3)   # texture rows grow upwards
    return shirt, trousers, head.astype(np.uint8)


def _dark_clothes(rng: np.random.Generator,
                  palette: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Make clothes of one dark palette (people in similar dark clothes) and a head."""
    shirt = (make_texture(rng, palette) * rng.uniform(0.3, 0.45)).astype(np.uint8)
    trousers = (make_texture(rng, palette) * rng.uniform(0.2, 0.3)).astype(np.uint8)
    return shirt, trousers, _clothes(rng)[2]


# The walkers' paths, the target's first: keyframes (sequence fraction u, x, z, heading rad).
PATHS = {
    # Enters from under the camera at the bottom edge (head and shoulders first), walks into
    # the room, turns right, then walks towards the camera and out at the bottom-left corner;
    # one person passes behind it, one crosses in front (both at other depths).
    'person_walk_in': [
        [(0.0, 0.25, 1.25, 0.0), (0.38, 0.25, 3.2, 0.0), (0.5, 1.1, 3.45, 0.5 * pi),
         (0.56, 1.2, 3.3, 0.85 * pi), (1.0, -1.95, 0.9, 1.25 * pi)],
        [(0.1, -2.3, 3.9, 0.5 * pi), (0.55, 2.3, 3.9, 0.5 * pi)],
        [(0.55, 2.4, 1.9, -0.5 * pi), (0.9, -2.4, 1.9, -0.5 * pi)]],
    # The target and another walk towards each other at the same depth, stand touching, then
    # the target walks off towards the camera, crossing in front of the other, who walks away;
    # a third person crosses in front of the target earlier.
    'people_touching': [
        [(0.0, -1.15, 2.7, 0.5 * pi), (0.3, -0.115, 2.7, 0.5 * pi),
         (0.5, -0.115, 2.7, 0.5 * pi), (0.56, -0.1, 2.65, 0.85 * pi),
         (1.0, 1.0, 1.6, 0.85 * pi)],
        [(0.05, 1.9, 2.7, -0.5 * pi), (0.3, 0.115, 2.7, -0.5 * pi),
         (0.5, 0.115, 2.7, -0.5 * pi), (0.56, 0.2, 2.8, 0.0),
         (0.8, 0.6, 3.9, -0.3 * pi), (1.0, -1.0, 3.9, -0.5 * pi)],
        [(0.08, -2.2, 1.7, 0.5 * pi), (0.3, 2.2, 1.7, 0.5 * pi)]],
    # Near the camera at 6 fps: the target enters at the bottom-left edge seen from behind,
    # walks away, across the room, back towards the camera and away again (box centres move
    # 40-80 px per frame over 40 frames). Everyone wears dark clothes of one palette; one walks
    # beside the target, one crosses behind it, one in front.
    'people_near_camera': [
        [(0.0, -0.6, 1.45, 0.1 * pi), (0.15, -0.3, 2.6, 0.1 * pi),
         (0.2, -0.1, 2.8, 0.5 * pi), (0.4, 1.1, 2.8, 0.5 * pi),
         (0.45, 1.2, 2.5, 1.0 * pi), (0.7, -0.9, 2.0, 1.4 * pi),
         (0.78, -1.0, 2.3, 2.0 * pi), (0.88, -0.6, 3.1, 2.3 * pi),
         (1.0, 1.0, 3.3, 2.5 * pi)],
        [(0.0, 0.1, 1.7, 0.1 * pi), (0.2, 0.5, 3.0, 0.1 * pi),
         (0.45, 1.0, 3.7, 0.2 * pi)],
        [(0.25, 1.6, 3.4, -0.5 * pi), (0.65, -1.9, 3.4, -0.5 * pi)],
        [(0.5, -2.0, 1.6, 0.5 * pi), (0.8, 2.0, 1.6, 0.5 * pi)]],
    # A loop in the middle of the room, side-on then facing the camera.
    'person_turning': [
        [(0.0, -0.9, 3.3, 0.5 * pi), (0.2, 0.7, 3.3, 0.5 * pi),
         (0.28, 0.8, 3.15, pi), (0.45, 0.8, 2.5, pi), (0.52, 0.7, 2.45, 1.5 * pi),
         (0.72, -0.9, 2.5, 1.5 * pi), (0.8, -1.0, 2.65, 2.0 * pi),
         (1.0, -1.0, 3.4, 2.0 * pi)],
        [(0.3, 2.3, 3.85, -0.5 * pi), (0.9, -2.3, 3.85, -0.5 * pi)]]}


def people_scenario(attribute: str, rng: np.random.Generator, n: int):
    """
    Return frame index -> Scene for the people scenes.

    The target (walkers[0]) and others walk through the room under a static high camera, on
    the paths of ``PATHS`` (keyframed in sequence fractions).
    """
    fps = SCENE_FPS[attribute]
    span_s = max(n - 1, 1) / fps
    others = [_clothes(rng) for _ in range(3)]
    target = _clothes(rng)
    phases = rng.uniform(0, 2 * math.pi, 4)
    if attribute == 'people_near_camera':   # everyone in dark clothes of one palette
        dark = _palette(rng)
        target, *others = [_dark_clothes(rng, dark) for _ in range(4)]
    keys = PATHS[attribute]
    walkers = [Walker(k, c, float(p)) for k, c, p in zip(keys, [target] + others, phases)]
    cabinet = Cuboid(np.array([-2.25, 0.55, 3.5]), np.array([0.3, 0.55, 0.35]), 0.0,
                     make_texture(rng, _palette(rng)))
    cam_pos = np.array(HIGH_CAMERA['pos'])
    cam_rot = camera_rotation(0.0, HIGH_CAMERA['pitch'])
    span = max(n - 1, 1)

    def at(i: int) -> Scene:
        u = i / span
        objects: list[Cuboid] = []
        for k, walker in enumerate(walkers):
            pose = walker.pose(u, span_s)
            if pose is not None:
                objects += person_parts(*pose, walker.clothes)
            elif k == 0:   # keep the target's slots: it is parts 0 .. N_PARTS - 1 or absent
                return Scene(cam_pos, cam_rot, [], [cabinet], target_parts=0)
        return Scene(cam_pos, cam_rot, objects, [cabinet], target_parts=N_PARTS)

    return at
