# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""The object scenes (ROS-free): a textured cuboid moving in the room, one per attribute."""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Optional

import numpy as np

from .render import _palette, make_texture
from .scene import CAMERA_HEIGHT, CAMERA_PITCH, camera_rotation, Cuboid, EXPOSURE, FOCAL_640, \
    FPS, LIGHT_DIR, Scene, shake


def _height_for_row(z: float, row_angle: float = 0.0) -> float:
    """World height seen at depth z on the image row ``row_angle`` rad below the optical axis."""
    return CAMERA_HEIGHT - z * math.tan(CAMERA_PITCH + row_angle)


def _clutter(rng: np.random.Generator) -> list[Cuboid]:
    """Make static boxes on the floor and a shelf, textured from random non-target palettes."""
    specs = [((-1.5, 3.4), (0.35, 0.30, 0.30)), ((1.5, 3.0), (0.40, 0.40, 0.30)),
             ((0.9, 3.8), (0.30, 0.55, 0.25)), ((-0.8, 3.9), (0.45, 0.20, 0.30)),
             ((-2.1, 2.2), (0.25, 0.45, 0.25))]
    boxes = []
    for (x, z), half in specs:
        half = np.array(half) * rng.uniform(0.85, 1.15)
        boxes.append(Cuboid(np.array([x, half[1], z]), half, float(rng.uniform(-0.6, 0.6)),
                            make_texture(rng, _palette(rng))))
    return boxes


def _person(x: float, z: float, texture: np.ndarray, height: float = 1.7) -> Cuboid:
    """Make a pedestrian: a standing cuboid (shoulder width 0.46 m, depth 0.28 m) at (x, z)."""
    return Cuboid(np.array([x, height / 2.0, z]), np.array([0.23, height / 2.0, 0.14]), 0.0,
                  texture)


def _walk(u: float, start: float, end: float, x0: float, x1: float) -> Optional[float]:
    """Return x of someone walking from x0 to x1 in sequence fraction [start, end], else None."""
    if not start <= u <= end:
        return None
    return x0 + (x1 - x0) * (u - start) / (end - start)


@dataclass
class _Props:
    """The random parts of an object scene, drawn once, in this order (the scene's stream)."""

    target_tex: np.ndarray
    clutter: list[Cuboid]
    half: np.ndarray              # the target's half extents (m)
    phase: np.ndarray             # of the target's motion
    distractor_tex: np.ndarray    # the target's palette, another layout (a look-alike)
    occluder_tex: np.ndarray
    people: list[np.ndarray]      # the walkers' textures (person_crossing)
    shake_phase: np.ndarray       # of the hand-held camera's tremor
    backdrop: Optional[Cuboid]    # camouflage: a wall of the target's palette


def _draw_props(attribute: str, rng: np.random.Generator) -> _Props:
    """Draw an object scene's random parts (the order fixes every scene's frames)."""
    target_palette = _palette(rng)
    target_tex = make_texture(rng, target_palette)
    clutter = _clutter(rng)
    size = 0.08 if attribute == 'small_target' else 0.30
    half = np.array([size / 2, size / 2, size / 2]) * np.array([1.0, 1.1, 0.8])
    phase = rng.uniform(0, 2 * math.pi, 4)
    # Similar-looking distractor: same palette, different layout (partial occlusion).
    distractor_tex = make_texture(rng, target_palette)
    occluder_tex = make_texture(rng, _palette(rng))
    people = [make_texture(rng, _palette(rng)) for _ in range(3)]
    shake_phase = rng.uniform(0, 2 * math.pi, 12)
    backdrop = None
    if attribute == 'camouflage':  # drawn last: the other scenes' random streams are unchanged
        # 4 x 4 tiles of the target's palette at the target's texel scale (0.3 m per tile).
        backdrop = Cuboid(np.array([0.0, 1.0, 2.95]), np.array([0.6, 0.6, 0.02]), 0.0,
                          np.tile(make_texture(rng, target_palette), (4, 4, 1)))
    return _Props(target_tex, clutter, half, phase, distractor_tex, occluder_tex, people,
                  shake_phase, backdrop)


@dataclass
class _Motion:
    """The target's pose and what else the scene shows at one time (the attributes change it)."""

    x: float                      # m, world
    z: float                      # m, world
    row: float                    # rad below the optical axis: the target's height
    yaw: float                    # rad
    extra: list[Cuboid] = field(default_factory=list)   # moving objects after the target
    gain: float = 1.0
    tint: np.ndarray = field(default_factory=lambda: np.ones(3))
    light: np.ndarray = field(default_factory=LIGHT_DIR.copy)


def _fast_motion(m: _Motion, s: float, u: float, p: _Props) -> None:
    """~40 px/frame peak at 30 Hz."""
    m.x = 0.8 * math.sin(2 * math.pi * s / 1.0 + p.phase[0])
    m.row = 0.14 * math.sin(2 * math.pi * s / 0.8 + p.phase[2])


def _scale_change(m: _Motion, s: float, u: float, p: _Props) -> None:
    """1.3 m <-> 3.8 m."""
    m.z = 2.55 - 1.25 * math.cos(2 * math.pi * u)
    m.x = 0.15 * math.sin(2 * math.pi * s / 4.0 + p.phase[0])


def _full_occlusion(m: _Motion, s: float, u: float, p: _Props) -> None:
    """Sweep a panel nearer than the target across it."""
    m.x = -0.3 + 0.6 * u
    m.z, m.row = 2.2, 0.0
    panel_half = np.array([0.35, 0.8, 0.03])
    m.extra.append(Cuboid(np.array([1.2 - 2.4 * u, 0.8, 1.4]), panel_half, 0.0, p.occluder_tex))


def _partial_occlusion(m: _Motion, s: float, u: float, p: _Props) -> None:
    """Pass a similar box in front, covering ~half."""
    m.x = 0.1 * math.sin(2 * math.pi * s / 4.0 + p.phase[0])
    m.z, m.row = 2.2, 0.0
    zd = 1.7
    offset = -(p.half[1] / m.z + p.half[1] / zd) * 0.5   # rows: half the target covered
    m.extra.append(Cuboid(np.array([-1.0 + 2.0 * u, _height_for_row(zd, offset), zd]),
                          p.half.copy(), 0.3, p.distractor_tex))


def _illumination(m: _Motion, s: float, u: float, p: _Props) -> None:
    """Dim to 30 %, warm tint, moving light, then bright."""
    m.gain = float(np.interp(u, [0, 0.3, 0.5, 0.7, 1.0], [1.0, 0.3, 0.3, 1.3, 1.0]))
    m.tint = np.array([1.0, 0.9 + 0.1 * m.gain / 1.3, 0.75 + 0.25 * m.gain / 1.3])
    m.light = np.array([math.sin(2 * math.pi * u) * 0.8, 0.8, -0.4])


def _camera_motion(m: _Motion, s: float, u: float, p: _Props) -> None:
    """Move the target; the camera follows, loosely."""
    m.x = 0.5 * math.sin(2 * math.pi * s / 3.0 + 0.3)


def _small_target(m: _Motion, s: float, u: float, p: _Props) -> None:
    """Keep the small target farther away."""
    m.z = 2.8 + 0.2 * math.sin(2 * math.pi * s / 5.0 + p.phase[1])


def _person_crossing(m: _Motion, s: float, u: float, p: _Props) -> None:
    """Let three people walk through before the static camera."""
    m.x, m.z = -0.5 + 1.0 * u, 2.3          # the target moves on while it is hidden
    m.row = 0.03 * math.sin(2 * math.pi * s / 2.0)
    walkers = [(_walk(u, 0.12, 0.55, 1.6, -1.6), 1.4, p.people[0]),   # in front
               (_walk(u, 0.45, 0.95, -1.4, 1.4), 1.8, p.people[1]),   # in front, slower
               (_walk(u, 0.25, 0.75, -2.0, 2.0), 3.3, p.people[2])]   # behind the target
    m.extra += [_person(px, pz, tex) for px, pz, tex in walkers if px is not None]


def _handheld(m: _Motion, s: float, u: float, p: _Props) -> None:
    """Somebody also moves the target, nearer and farther."""
    m.x = 0.35 * math.sin(2 * math.pi * s / 3.5 + p.phase[0])
    m.z = 2.0 + 0.4 * math.sin(2 * math.pi * s / 4.5 + p.phase[1])


def _distractor_crossing(m: _Motion, s: float, u: float, p: _Props) -> None:
    """Pass a look-alike in front; both move on."""
    m.x, m.z, m.row = -0.6 + 1.2 * u, 2.3, 0.0
    zd = 1.75
    m.extra.append(Cuboid(np.array([(0.6 - 1.2 * u) * zd / m.z * 1.6,
                                    _height_for_row(zd, 0.0), zd]), p.half.copy(), m.yaw,
                          p.distractor_tex))


def _out_of_view(m: _Motion, s: float, u: float, p: _Props) -> None:
    """Keep the target near the centre (the camera pans away)."""
    m.x, m.z = -0.2 + 0.1 * math.sin(2 * math.pi * s / 4.0 + p.phase[0]), 2.2


def _dim_light(m: _Motion, s: float, u: float, p: _Props) -> None:
    """12 % of the light throughout (the noise of a high gain: ``Scene.noise``)."""
    m.gain = 0.12


def _camouflage(m: _Motion, s: float, u: float, p: _Props) -> None:
    """Move 0.5-0.75 m in front of the look-alike backdrop."""
    m.x = 0.3 * math.sin(2 * math.pi * s / 4.0 + p.phase[0])
    m.z, m.row = 2.3 + 0.1 * math.sin(2 * math.pi * s / 5.0 + p.phase[1]), 0.0
    m.extra.append(p.backdrop)


def _long_occlusion(m: _Motion, s: float, u: float, p: _Props) -> None:
    """
    Hide the target fully behind a panel 1.2 m away from u = 0.15 to 0.65.

    It moves slowly right and nearer (2.4 -> 1.4 m) meanwhile; out by u = 0.8, then still. A
    0.75 x look-alike floats at the upper right, further back.
    """
    m.z = float(np.interp(u, [0.0, 0.2, 0.55, 1.0], [2.4, 2.4, 1.4, 1.4]))
    bearing = float(np.interp(u, [0.0, 0.15, 0.65, 0.8, 1.0], [-0.38, -0.17, 0.12, 0.4, 0.4]))
    m.x, m.row = bearing * m.z, 0.0
    m.extra.append(Cuboid(np.array([1.35, _height_for_row(3.0, -0.22), 3.0]), 0.75 * p.half,
                          0.4, p.distractor_tex))
    m.extra.append(Cuboid(np.array([0.0, _height_for_row(1.2, 0.0), 1.2]),
                          np.array([0.28, 0.35, 0.02]), 0.0, p.occluder_tex))


def _motion_blur(m: _Motion, s: float, u: float, p: _Props) -> None:
    """Up to ~25 px/frame, smeared over the exposure."""
    m.x = 0.6 * math.sin(2 * math.pi * s / 1.2 + p.phase[0])
    m.row = 0.1 * math.sin(2 * math.pi * s / 1.6 + p.phase[2])


# What each attribute changes of the default motion (translation: nothing).
_MOTIONS = {'fast_motion': _fast_motion, 'scale_change': _scale_change,
            'full_occlusion': _full_occlusion, 'partial_occlusion': _partial_occlusion,
            'illumination': _illumination, 'camera_motion': _camera_motion,
            'small_target': _small_target, 'person_crossing': _person_crossing,
            'handheld': _handheld, 'distractor_crossing': _distractor_crossing,
            'out_of_view': _out_of_view, 'dim_light': _dim_light, 'camouflage': _camouflage,
            'long_occlusion': _long_occlusion, 'motion_blur': _motion_blur}


def _camera(attribute: str, shake_phase: np.ndarray, s: float, u: float):
    """Camera position and R_wc at time s (sequence fraction u)."""
    yaw, pitch, roll, pos = 0.0, CAMERA_PITCH, 0.0, np.array([0.0, CAMERA_HEIGHT, 0.0])
    if attribute == 'camera_motion':  # pan +-14 degrees with hand-held shake
        yaw = 0.25 * math.sin(2 * math.pi * s / 3.0)
        yaw += (0.012 * math.sin(2 * math.pi * s * 4.7)
                + 0.008 * math.sin(2 * math.pi * s * 7.3))
        roll = 0.01 * math.sin(2 * math.pi * s * 3.1)
        pos = pos + np.array([0.03 * math.sin(2 * math.pi * s * 2.3),
                              0.02 * math.sin(2 * math.pi * s * 5.1), 0.0])
    elif attribute == 'handheld':  # slow sway + tremor at 1.7-5.9 Hz, up to ~15 px/frame
        yaw = 0.08 * math.sin(2 * math.pi * s / 2.7) + shake(
            s, (0.02, 0.012, 0.006), (1.7, 3.3, 5.9), shake_phase[0:3])
        pitch += 0.04 * math.sin(2 * math.pi * s / 3.4) + shake(
            s, (0.015, 0.01, 0.005), (1.3, 2.9, 6.3), shake_phase[3:6])
        roll = 0.05 * math.sin(2 * math.pi * s / 4.1) + shake(
            s, (0.01, 0.006), (2.1, 4.4), shake_phase[6:8])
        pos = pos + np.array([shake(s, (0.04, 0.01), (0.4, 2.6), shake_phase[8:10]),
                              shake(s, (0.03, 0.008), (0.7, 3.1), shake_phase[10:12]), 0.0])
    elif attribute == 'out_of_view':  # pan 40 degrees away from the target and back
        yaw = -0.7 * float(np.interp(u, [0, 0.2, 0.4, 0.6, 0.8, 1.0], [0, 0, 1, 1, 0, 0]))
    return pos, camera_rotation(yaw, pitch, roll)


class ObjectScene:
    """Sensor frame index (0 .. n - 1) -> Scene of one object scene."""

    def __init__(self, attribute: str, rng: np.random.Generator, n: int, fx: float):
        """Draw the scene's parts; ``fx``: the focal length (px), for the image-space blur."""
        self.attribute, self.fx = attribute, fx
        self.props = _draw_props(attribute, rng)
        self.span = max(n - 1, 1)

    def blur(self, s: float, u: float, pos: np.ndarray, rot: np.ndarray) -> tuple[float, float]:
        """
        Return the image motion (px) of the scene straight ahead during the exposure ending at s.

        For the camera pose (pos, rot) at s.
        """
        if self.attribute not in ('camera_motion', 'handheld', 'out_of_view'):
            return 0.0, 0.0
        earlier_pos, earlier_rot = _camera(self.attribute, self.props.shake_phase, s - EXPOSURE,
                                           u - EXPOSURE * FPS / self.span)
        ahead = pos + rot @ np.array([0.0, 0.0, 2.0])
        pc = (ahead - earlier_pos) @ earlier_rot
        return (self.fx * pc[0] / pc[2], self.fx * pc[1] / pc[2])

    def __call__(self, i: float) -> Scene:
        """Return the scene of sensor frame ``i`` (a fraction: within the exposure)."""
        p = self.props
        s = i / FPS                      # seconds
        u = i / self.span                # sequence fraction for scheduled events
        cam_pos, cam_rot = _camera(self.attribute, p.shake_phase, s, u)
        m = _Motion(0.45 * math.sin(2 * math.pi * s / 4.0 + p.phase[0]),
                    2.2 + 0.25 * math.sin(2 * math.pi * s / 5.0 + p.phase[1]),
                    0.08 * math.sin(2 * math.pi * s / 3.0 + p.phase[2]),
                    0.5 * math.sin(2 * math.pi * s / 6.0 + p.phase[3]))
        if self.attribute in _MOTIONS:
            _MOTIONS[self.attribute](m, s, u, p)
        target = Cuboid(np.array([m.x, _height_for_row(m.z, m.row), m.z]), p.half, m.yaw,
                        p.target_tex)
        handheld = self.attribute == 'handheld'
        return Scene(cam_pos, cam_rot, [target] + m.extra, p.clutter, m.gain, m.tint,
                     m.light / np.linalg.norm(m.light), self.blur(s, u, cam_pos, cam_rot),
                     invalid_band=round(40 * self.fx / FOCAL_640) if handheld else 0,
                     noise=8.0 if self.attribute == 'dim_light' else 2.0)
