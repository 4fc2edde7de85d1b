# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Rendered RGB-D sequences with exact ground truth (ROS-free).

A pinhole camera (1.3 m above the floor, pitched 12 degrees down, f = 550 px at 640 x 480) looks
into a closed room (floor, ceiling, three walls: gravity and height are meaningful for HHA) with
static clutter boxes. The target is a textured cuboid moving in 3-D; every surface is ray-cast per
pixel, so colour and depth agree exactly. Each attribute is one named scenario (``ATTRIBUTES``).

Depth is made Kinect-like: Gaussian noise with the DS-KCF noise model sigma(z) of the parameters
(``occlusion.noise_model``, the model the tracker's depth segmentation assumes), holes at depth
discontinuities and in the projector shadow left of near objects, random dropouts, NaN outside the
valid range [0.5, 4.5] m, and quantisation to millimetres.

Ground truth (the definition every test and metric here relies on): the box is the bounding box of
the target's full projected silhouette (convex hull of its 8 projected corners, exact for a
cuboid), clipped to the image, in the (x, y, w, h) top-left convention where pixel (i, j) spans
[i, i+1) x [j, j+1). It is ``None`` while less than ``MIN_VISIBLE_FRACTION`` of the silhouette area
is visible in the image (fully occluded or out of view).

The people scenes (``PEOPLE_ATTRIBUTES``) differ: a static camera 2.4 m high, pitched 30 degrees
down (floor and back wall in view), 15-20 fps stamps (``SCENE_FPS``), and an articulated walker
as the target (torso, head, swinging legs and arms: six cuboids, ``person_parts``). Their ground
truth is the target's visible extent: the box of its visible pixels (what a person annotating a
partly hidden person draws), None below ``MIN_VISIBLE_FRACTION`` of its full silhouette.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Optional, Sequence

import cv2
import numpy as np

from .datasets import write_groundtruth
from ..frame import Frame, Intrinsics
from ..occlusion.depth import depth_noise_std
from ..params import Params, params_or_default

ATTRIBUTES = ('translation', 'full_occlusion', 'partial_occlusion', 'fast_motion',
              'scale_change', 'illumination', 'camera_motion', 'small_target',
              # harder scenes, modelled on the recordings robots meet: a static camera with people
              # walking between it and the target; a hand-held camera (shake, motion blur, frame
              # drops, RealSense's invalid depth band); a look-alike crossing in front; the
              # camera panning away from the target and back.
              'person_crossing', 'handheld', 'distractor_crossing', 'out_of_view',
              # people as the target (issue 11), seen by a static high-mounted structured-light
              # camera at 15-20 fps: an articulated walker entering at the bottom edge, turning,
              # crossing and touching others, leaving at a corner (``_people_scenario``).
              'person_walk_in', 'people_touching', 'person_turning',
              # scenes where colour is weak and depth or motion should carry the target: dim
              # light with high-gain sensor noise; a target in front of a backdrop printed with
              # look-alike texture; a fast target smeared by its own motion blur (static camera).
              'dim_light', 'camouflage', 'motion_blur')
PEOPLE_ATTRIBUTES = ('person_walk_in', 'people_touching', 'person_turning')
# Scenes reproducing what failed on real recordings (issue 20), a group of their own outside the
# report's generated set: a rigid object standing on a table among others, a notebook in front,
# seen by a hand-held camera looking down; an object on a shelf against a wall
# (``_support_scenario``); people near a high camera at a low frame rate, entering seen from
# behind among others in similar dark clothes (``_people_scenario``).
SUPPORT_ATTRIBUTES = ('table_top', 'shelf')
NEAR_PEOPLE_ATTRIBUTES = ('people_near_camera',)
REAL_FAILURE_ATTRIBUTES = SUPPORT_ATTRIBUTES + NEAR_PEOPLE_ATTRIBUTES
_FIRST_SCENES = ATTRIBUTES
ATTRIBUTES += REAL_FAILURE_ATTRIBUTES
WALKER_ATTRIBUTES = PEOPLE_ATTRIBUTES + NEAR_PEOPLE_ATTRIBUTES
# Scenes outside ``ATTRIBUTES`` (which the demo and the benchmarks offer), for one feature each:
# a full occlusion longer than occlusion.lost_after_frames, after which the target comes out at
# another depth, with a smaller look-alike in view (issue 19: a detector's re-acquisition;
# ``others[i][0]`` is the look-alike's box).
EXTRA_ATTRIBUTES = ('long_occlusion',)


def _stream(attribute: str) -> int:
    """
    Return the index of a scene's random stream (the scene must be known).

    Its place among the first 18 scenes, else 18 + its place in its own group: a group added
    later changes no other scene's frames.
    """
    if attribute in _FIRST_SCENES:
        return _FIRST_SCENES.index(attribute)
    group = REAL_FAILURE_ATTRIBUTES if attribute in REAL_FAILURE_ATTRIBUTES else EXTRA_ATTRIBUTES
    return len(_FIRST_SCENES) + group.index(attribute)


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
class GeneratedSequence:
    """A rendered sequence; ``boxes[i]``: exact ground truth of ``frames[i]`` (None: absent)."""

    name: str
    frames: list[Frame]
    boxes: list[Optional[Box]]
    attributes: tuple[str, ...]
    visible_fraction: list[float] = field(default_factory=list)  # per frame, of the silhouette
    masks: Optional[list[np.ndarray]] = None  # visible target pixels (H x W bool), on request
    # per frame, the 3-D centroid (x, y, z m, colour optical frame) of the target's visible
    # surface: what a depth camera sees of it (None while ``boxes`` is None)
    points: list[Optional[tuple[float, float, float]]] = field(default_factory=list)
    # per frame, the boxes of the other moving objects (distractors, occluders) in scene order,
    # by the target's definition (None: hidden); empty lists in the people scenes
    others: list[list[Optional[Box]]] = field(default_factory=list)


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


# ----------------------------------------------------------------------------- textures

def _palette(rng: np.random.Generator, n: int = 5) -> np.ndarray:
    """Draw a few related colours (one hue family plus contrast), float RGB in [0, 255]."""
    hue = rng.uniform(0, 180)
    hsv = np.stack([np.clip(hue + rng.normal(0, 12, n), 0, 179) % 180,
                    rng.uniform(90, 230, n), rng.uniform(60, 245, n)], axis=1)
    hsv[0, 2] = rng.uniform(30, 70)  # one dark colour for contrast
    rgb = cv2.cvtColor(hsv.astype(np.uint8)[None], cv2.COLOR_HSV2RGB)[0]
    return rgb.astype(np.float64)


def make_texture(rng: np.random.Generator, palette: np.ndarray,
                 size: int = TEXTURE_SIZE) -> np.ndarray:
    """
    Blobby low-frequency colour field + random shapes from ``palette`` + fine grain (uint8 RGB).

    Textures drawn from the same palette look alike (that is what makes a distractor similar).
    """
    low = rng.random((6, 6, 1)).astype(np.float32)
    low = cv2.resize(low, (size, size), interpolation=cv2.INTER_CUBIC)[..., None]
    img = palette[1] * (0.6 + 0.4 * low) + palette[2] * (0.4 - 0.4 * low)
    img = np.ascontiguousarray(np.clip(img, 0, 255).astype(np.uint8))
    for _ in range(14):
        color = tuple(float(c) for c in palette[rng.integers(0, len(palette))])
        kind = rng.integers(0, 3)
        p = rng.integers(0, size, 2)
        r = int(rng.integers(size // 16, size // 4))
        if kind == 0:
            cv2.circle(img, (int(p[0]), int(p[1])), r, color, -1, cv2.LINE_AA)
        elif kind == 1:
            cv2.rectangle(img, (int(p[0]), int(p[1])), (int(p[0] + r), int(p[1] + r // 2 + 2)),
                          color, -1, cv2.LINE_AA)
        else:
            q = rng.integers(0, size, 2)
            cv2.line(img, (int(p[0]), int(p[1])), (int(q[0]), int(q[1])), color,
                     int(rng.integers(2, 6)), cv2.LINE_AA)
    grain = rng.normal(0, 6, img.shape)
    return np.clip(img + grain, 0, 255).astype(np.uint8)


def _room_textures(rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Tiled floor, plastered walls with posters (clutter), plain ceiling; 1 texel = 1 cm."""
    tiles = np.zeros((200, 200, 3), np.float64)
    tiles[:] = (150, 120, 90)
    tiles[:100, :100] = tiles[100:, 100:] = (120, 95, 70)
    tiles[[0, 99, 100, 199], :] = tiles[:, [0, 99, 100, 199]] = (60, 50, 40)
    tiles += rng.normal(0, 8, tiles.shape)
    wall_low = cv2.resize(rng.random((8, 8)).astype(np.float32), (400, 400),
                          interpolation=cv2.INTER_CUBIC)
    wall = np.stack([200 + 25 * wall_low, 195 + 20 * wall_low, 180 + 10 * wall_low], axis=2)
    wall = np.clip(wall + rng.normal(0, 5, wall.shape), 0, 255)
    wall = np.ascontiguousarray(wall.astype(np.uint8))
    for _ in range(3):  # posters: textured rectangles on the wall
        poster = make_texture(rng, _palette(rng), 96)
        x, y = (int(v) for v in rng.integers(10, 290, 2))
        wall[y:y + 96, x:x + 96] = poster
    ceiling = np.full((100, 100, 3), 225, np.float64) + rng.normal(0, 3, (100, 100, 3))
    return {'floor': np.clip(tiles, 0, 255).astype(np.uint8), 'wall': wall,
            'ceiling': np.clip(ceiling, 0, 255).astype(np.uint8)}


# ----------------------------------------------------------------------------- rendering

def _sample(texture: np.ndarray, x: np.ndarray, y: np.ndarray, border: int) -> np.ndarray:
    """Bilinear texture lookup at N points (texel coordinates) -> (N, 3) float32."""
    n = len(x)
    cols = 1024  # cv2.remap needs both map sides < 32767
    rows = max(1, -(-n // cols))
    mx = np.zeros(rows * cols, np.float32)
    my = np.zeros(rows * cols, np.float32)
    mx[:n], my[:n] = x, y
    out = cv2.remap(texture, mx.reshape(rows, cols), my.reshape(rows, cols), cv2.INTER_LINEAR,
                    borderMode=border)
    return out.reshape(-1, texture.shape[2])[:n].astype(np.float32)


class Renderer:
    """Ray-casts scenes into (colour, camera-z depth, object id) images; id -1 = room."""

    def __init__(self, width: int, height: int, intrinsics: Intrinsics, room_textures):
        self.width, self.height, self.K = width, height, intrinsics
        u, v = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
        # Rays through pixel centres, scaled so that the ray parameter t is the camera z.
        self.rays = np.stack(intrinsics.back_project(u, v, np.ones_like(u)), axis=2)
        self.tex = room_textures
        self._room_cache = None

    def project(self, scene: Scene, points: np.ndarray) -> Optional[np.ndarray]:
        """(N, 2) pixel-centre coordinates of world points, None if any is behind the camera."""
        pc = (points - scene.cam_pos) @ scene.cam_rot
        if np.any(pc[:, 2] < 0.05):
            return None
        return np.stack(self.K.project(pc[:, 0], pc[:, 1], pc[:, 2]), axis=1)

    def _background(self, scene: Scene):
        """
        Return albedo, depth and normals of the room and the static objects.

        Cached while the camera does not move.
        """
        key = (scene.cam_pos.tobytes(), scene.cam_rot.tobytes(), id(scene.static))
        if self._room_cache is not None and self._room_cache[0] == key:
            return self._room_cache[1]
        d = (self.rays @ scene.cam_rot.T).astype(np.float32)  # world directions
        o = scene.cam_pos.astype(np.float32)
        planes = [  # (axis, value, normal sign, texture, the two in-plane axes); 1 texel = 1 cm
            (1, 0.0, 1, 'floor', (0, 2)), (1, ROOM['ceiling'], -1, 'ceiling', (0, 2)),
            (2, ROOM['back'], -1, 'wall', (0, 1)), (0, ROOM['x_min'], 1, 'wall', (2, 1)),
            (0, ROOM['x_max'], -1, 'wall', (2, 1))]
        with np.errstate(divide='ignore', invalid='ignore'):
            ts = np.stack([(np.float32(value) - o[axis]) / d[..., axis]
                           for axis, value, *_ in planes])
        ts[~(ts > 0)] = np.inf
        nearest = ts.argmin(axis=0)
        depth = np.take_along_axis(ts, nearest[None], axis=0)[0].astype(np.float64)
        points = o + depth[..., None].astype(np.float32) * d
        albedo = np.zeros(d.shape, np.float32)
        normal = np.zeros(d.shape, np.float64)
        for k, (axis, _, sign, tex_name, (a, b)) in enumerate(planes):
            hit = nearest == k
            if not hit.any():
                continue
            p = points[hit]
            albedo[hit] = _sample(self.tex[tex_name], p[:, a] * 100.0, p[:, b] * 100.0,
                                  cv2.BORDER_WRAP)
            normal[hit, axis] = sign
            if axis == 2:  # the open door shows a corridor beyond the depth range
                door = ((p[:, 0] > DOOR['x_min']) & (p[:, 0] < DOOR['x_max'])
                        & (p[:, 1] < DOOR['top']))
                rows, cols = np.nonzero(hit)
                rows, cols = rows[door], cols[door]
                depth[rows, cols] = (DOOR['corridor'] - o[2]) / d[rows, cols, 2]
                albedo[rows, cols] = 70.0
        self._draw(scene, scene.static, albedo, depth, normal, None)
        result = (albedo, depth, normal)
        self._room_cache = (key, result)
        return result

    def _cuboid(self, scene: Scene, obj: Cuboid, window):
        """Ray/box slab intersection in the window (u0, v0, u1, v1): t, albedo, world normals."""
        u0, v0, u1, v1 = window
        rays = self.rays[v0:v1, u0:u1] @ scene.cam_rot.T   # world
        rot = obj.rotation()
        d = rays @ rot                                   # object frame
        o = (scene.cam_pos - obj.center) @ rot
        with np.errstate(divide='ignore', invalid='ignore'):
            inv = 1.0 / np.where(np.abs(d) < 1e-12, 1e-12, d)
            t1 = (-obj.half - o) * inv
            t2 = (obj.half - o) * inv
        t_near = np.minimum(t1, t2)
        t_enter = t_near.max(axis=2)
        t_exit = np.maximum(t1, t2).min(axis=2)
        hit = (t_exit >= t_enter) & (t_enter > 0)
        face = t_near.argmax(axis=2)                      # axis of the entry face
        p = o + t_enter[..., None] * d
        # Texture coordinates: the two in-face axes, normalised to [0, 1].
        uv = (p / obj.half + 1.0) / 2.0
        a_idx = np.where(face == 0, 2, 0)
        b_idx = np.where(face == 1, 2, 1)
        ta = np.take_along_axis(uv, a_idx[..., None], axis=2)[..., 0]
        tb = np.take_along_axis(uv, b_idx[..., None], axis=2)[..., 0]
        n_tex = obj.texture.shape[0] - 1
        albedo = cv2.remap(obj.texture, (np.clip(ta, 0, 1) * n_tex).astype(np.float32),
                           (np.clip(tb, 0, 1) * n_tex).astype(np.float32), cv2.INTER_LINEAR,
                           borderMode=cv2.BORDER_REPLICATE)
        sign = np.sign(np.take_along_axis(p, face[..., None], axis=2)[..., 0])
        n_local = np.zeros(p.shape)
        np.put_along_axis(n_local, face[..., None], sign[..., None], axis=2)
        return np.where(hit, t_enter, np.inf), albedo, n_local @ rot.T

    def render(self, scene: Scene):
        """
        Render the noise-free frame.

        Returns (colour float RGB, camera-z depth, moving-object id (-1: none), projected
        corners of each moving object or None).
        """
        albedo, depth, normal = self._background(scene)
        albedo, depth, normal = albedo.copy(), depth.copy(), normal.copy()
        ids = np.full(depth.shape, -1, np.int32)
        silhouettes = self._draw(scene, scene.objects, albedo, depth, normal, ids)
        shade = 0.45 + 0.55 * np.clip(normal @ scene.light_dir, 0, None)
        colour = albedo * (shade * scene.light_gain)[..., None] * scene.light_tint
        return colour, depth, ids, silhouettes

    def _draw(self, scene, objects, albedo, depth, normal, ids):
        """Z-buffer ``objects`` into the images in place; returns their projected corners."""
        silhouettes = []
        for k, obj in enumerate(objects):
            uv = self.project(scene, obj.corners())
            if uv is None:
                silhouettes.append(None)
                continue
            silhouettes.append(uv)
            u0 = max(int(math.floor(uv[:, 0].min())), 0)
            v0 = max(int(math.floor(uv[:, 1].min())), 0)
            u1 = min(int(math.ceil(uv[:, 0].max())) + 1, self.width)
            v1 = min(int(math.ceil(uv[:, 1].max())) + 1, self.height)
            if u1 <= u0 or v1 <= v0:
                continue
            t, alb, nrm = self._cuboid(scene, obj, (u0, v0, u1, v1))
            win = (slice(v0, v1), slice(u0, u1))
            nearer = t < depth[win]
            depth[win][nearer] = t[nearer]
            albedo[win][nearer] = alb[nearer]
            normal[win][nearer] = nrm[nearer]
            if ids is not None:
                ids[win][nearer] = k
        return silhouettes


def sensor_depth(z: np.ndarray, rng: np.random.Generator, noise_model,
                 depth_range: tuple[float, float] = DEPTH_RANGE) -> np.ndarray:
    """
    Return Kinect-like measured depth (float32 m, NaN invalid) from the exact camera-z image.

    ``noise_model``: the sigma(z) coefficients (occlusion.noise_model); ``depth_range`` (m):
    the valid measured depth.
    """
    z = z.astype(np.float32)
    sigma = depth_noise_std(z, noise_model)
    measured = z + rng.standard_normal(z.shape).astype(np.float32) * sigma
    kernel = np.ones((3, 3), np.uint8)
    spread = cv2.dilate(z, kernel) - cv2.erode(z, kernel)
    holes = (spread > 0.04 * z) & (rng.random(z.shape) < 0.7)   # flying pixels at edges
    # Projector shadow: background pixels with a much nearer surface a few pixels to the right.
    right_min = cv2.erode(z, np.ones((1, 7), np.uint8), anchor=(0, 0))
    holes |= (z - right_min) > 0.15 * z
    holes |= rng.random(z.shape) < 0.001                         # random dropouts
    holes = cv2.dilate(holes.astype(np.uint8), np.ones((2, 2), np.uint8)).astype(bool)
    measured[holes] = np.nan
    with np.errstate(invalid='ignore'):
        measured[(measured < depth_range[0]) | (measured > depth_range[1])] = np.nan
    return (np.round(measured * 1000.0) / 1000.0).astype(np.float32)  # millimetre quantisation


def motion_blur_kernel(dx: float, dy: float) -> Optional[np.ndarray]:
    """Normalised box filter along the segment (0, 0) -> (dx, dy) px; None if under a pixel."""
    length = math.hypot(dx, dy)
    if length < 1.0:
        return None
    r = int(math.ceil(length / 2.0))
    kernel = np.zeros((2 * r + 1, 2 * r + 1), np.float32)
    for t in np.linspace(-0.5, 0.5, 4 * r + 1):   # dense points on the centred segment
        # pixel i spans [i - 0.5, i + 0.5)
        kernel[math.floor(r + t * dy + 0.5), math.floor(r + t * dx + 0.5)] = 1.0
    return kernel / kernel.sum()


def sensor_colour(colour: np.ndarray, rng: np.random.Generator,
                  blur: tuple[float, float] = (0.0, 0.0), noise: float = 2.0) -> np.ndarray:
    """
    Apply the sensor's blur and noise; returns uint8 RGB.

    Motion blur of ``blur`` px (image motion during the exposure), slight optical blur and
    sensor noise of std ``noise``.
    """
    colour = colour.astype(np.float32)
    kernel = motion_blur_kernel(*blur)
    if kernel is not None:
        colour = cv2.filter2D(colour, -1, kernel, borderType=cv2.BORDER_REPLICATE)
    blurred = cv2.GaussianBlur(colour, (0, 0), 0.6)
    noisy = blurred + rng.normal(0, noise, colour.shape).astype(np.float32)
    return np.clip(np.round(noisy), 0, 255).astype(np.uint8)


def ground_truth(silhouette: Optional[np.ndarray], visible_px: int, width: int,
                 height: int) -> tuple[Optional[Box], float]:
    """GT box (see module doc) and the visible fraction of the silhouette."""
    if silhouette is None:
        return None, 0.0
    hull = cv2.convexHull(silhouette.astype(np.float32))
    area = float(cv2.contourArea(hull))
    fraction = min(visible_px / area, 1.0) if area > 0 else 0.0
    if fraction < MIN_VISIBLE_FRACTION:
        return None, fraction
    # Pixel-centre coordinates -> top-left box convention (+0.5), clipped to the image.
    x0 = max(silhouette[:, 0].min() + 0.5, 0.0)
    y0 = max(silhouette[:, 1].min() + 0.5, 0.0)
    x1 = min(silhouette[:, 0].max() + 0.5, float(width))
    y1 = min(silhouette[:, 1].max() + 0.5, float(height))
    if x1 - x0 < 1 or y1 - y0 < 1:
        return None, fraction
    return (float(x0), float(y0), float(x1 - x0), float(y1 - y0)), fraction


# ----------------------------------------------------------------------------- scenarios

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


def _shake(s: float, amplitudes: Sequence[float], freqs: Sequence[float],
           phases: Sequence[float]) -> float:
    """Hand tremor: a sum of sinusoids (rad or m) at time ``s``."""
    return sum(a * math.sin(2 * math.pi * f * s + p) for a, f, p in zip(amplitudes, freqs, phases))


def frame_times(attribute: str, rng: np.random.Generator, n: int) -> np.ndarray:
    """
    Return the sensor frame index of each delivered frame.

    Consecutive, except that the hand-held recording drops 1-2 frames now and then (USB
    bandwidth, a busy robot computer).
    """
    steps = np.ones(n, np.int64)
    if attribute == 'handheld':
        drops = rng.random(n) < 0.07
        steps[drops] += rng.integers(1, 3, n)[drops]
    steps[0] = 0
    return np.cumsum(steps)


def _scenario(attribute: str, rng: np.random.Generator, n: int, fx: float):
    """
    Return a function sensor frame index (0 .. n - 1) -> Scene, plus the static parts it uses.

    ``fx``: the focal length (px), for the image-space blur.
    """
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
    span = max(n - 1, 1)
    backdrop = None
    if attribute == 'camouflage':  # drawn last: the other scenes' random streams are unchanged
        # 4 x 4 tiles of the target's palette at the target's texel scale (0.3 m per tile).
        backdrop = Cuboid(np.array([0.0, 1.0, 2.95]), np.array([0.6, 0.6, 0.02]), 0.0,
                          np.tile(make_texture(rng, target_palette), (4, 4, 1)))

    def camera(s: float, u: float):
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
            yaw = 0.08 * math.sin(2 * math.pi * s / 2.7) + _shake(
                s, (0.02, 0.012, 0.006), (1.7, 3.3, 5.9), shake_phase[0:3])
            pitch += 0.04 * math.sin(2 * math.pi * s / 3.4) + _shake(
                s, (0.015, 0.01, 0.005), (1.3, 2.9, 6.3), shake_phase[3:6])
            roll = 0.05 * math.sin(2 * math.pi * s / 4.1) + _shake(
                s, (0.01, 0.006), (2.1, 4.4), shake_phase[6:8])
            pos = pos + np.array([_shake(s, (0.04, 0.01), (0.4, 2.6), shake_phase[8:10]),
                                  _shake(s, (0.03, 0.008), (0.7, 3.1), shake_phase[10:12]), 0.0])
        elif attribute == 'out_of_view':  # pan 40 degrees away from the target and back
            yaw = -0.7 * float(np.interp(u, [0, 0.2, 0.4, 0.6, 0.8, 1.0],
                                         [0, 0, 1, 1, 0, 0]))
        return pos, camera_rotation(yaw, pitch, roll)

    def blur(s: float, u: float, pos: np.ndarray, rot: np.ndarray) -> tuple[float, float]:
        """
        Return the image motion (px) of the scene straight ahead during the exposure ending at s.

        For the camera pose (pos, rot) at s.
        """
        if attribute not in ('camera_motion', 'handheld', 'out_of_view'):
            return 0.0, 0.0
        earlier_pos, earlier_rot = camera(s - EXPOSURE, u - EXPOSURE * FPS / span)
        ahead = pos + rot @ np.array([0.0, 0.0, 2.0])
        pc = (ahead - earlier_pos) @ earlier_rot
        return (fx * pc[0] / pc[2], fx * pc[1] / pc[2])

    def at(i: int) -> Scene:
        s = i / FPS                      # seconds
        u = i / span                     # sequence fraction for scheduled events
        cam_pos, cam_rot = camera(s, u)
        x = 0.45 * math.sin(2 * math.pi * s / 4.0 + phase[0])
        z = 2.2 + 0.25 * math.sin(2 * math.pi * s / 5.0 + phase[1])
        row = 0.08 * math.sin(2 * math.pi * s / 3.0 + phase[2])
        yaw = 0.5 * math.sin(2 * math.pi * s / 6.0 + phase[3])
        extra: list[Cuboid] = []
        gain, tint = 1.0, np.ones(3)
        light = LIGHT_DIR.copy()
        if attribute == 'fast_motion':   # ~40 px/frame peak at 30 Hz
            x = 0.8 * math.sin(2 * math.pi * s / 1.0 + phase[0])
            row = 0.14 * math.sin(2 * math.pi * s / 0.8 + phase[2])
        elif attribute == 'scale_change':  # 1.3 m <-> 3.8 m
            z = 2.55 - 1.25 * math.cos(2 * math.pi * u)
            x = 0.15 * math.sin(2 * math.pi * s / 4.0 + phase[0])
        elif attribute == 'full_occlusion':  # a panel nearer than the target sweeps across it
            x = -0.3 + 0.6 * u
            z, row = 2.2, 0.0
            panel_half = np.array([0.35, 0.8, 0.03])
            extra.append(Cuboid(np.array([1.2 - 2.4 * u, 0.8, 1.4]), panel_half, 0.0,
                                occluder_tex))
        elif attribute == 'partial_occlusion':  # similar box passes in front, covering ~half
            x = 0.1 * math.sin(2 * math.pi * s / 4.0 + phase[0])
            z, row = 2.2, 0.0
            zd = 1.7
            offset = -(half[1] / z + half[1] / zd) * 0.5   # rows: half the target covered
            extra.append(Cuboid(np.array([-1.0 + 2.0 * u, _height_for_row(zd, offset), zd]),
                                half.copy(), 0.3, distractor_tex))
        elif attribute == 'illumination':  # dim to 30 %, warm tint, moving light, then bright
            gain = float(np.interp(u, [0, 0.3, 0.5, 0.7, 1.0], [1.0, 0.3, 0.3, 1.3, 1.0]))
            tint = np.array([1.0, 0.9 + 0.1 * gain / 1.3, 0.75 + 0.25 * gain / 1.3])
            light = np.array([math.sin(2 * math.pi * u) * 0.8, 0.8, -0.4])
        elif attribute == 'camera_motion':
            x = 0.5 * math.sin(2 * math.pi * s / 3.0 + 0.3)   # the camera follows, loosely
        elif attribute == 'small_target':
            z = 2.8 + 0.2 * math.sin(2 * math.pi * s / 5.0 + phase[1])
        elif attribute == 'person_crossing':  # static camera, three people walk through
            x, z = -0.5 + 1.0 * u, 2.3          # the target moves on while it is hidden
            row = 0.03 * math.sin(2 * math.pi * s / 2.0)
            walkers = [(_walk(u, 0.12, 0.55, 1.6, -1.6), 1.4, people[0]),   # in front
                       (_walk(u, 0.45, 0.95, -1.4, 1.4), 1.8, people[1]),   # in front, slower
                       (_walk(u, 0.25, 0.75, -2.0, 2.0), 3.3, people[2])]   # behind the target
            extra += [_person(px, pz, tex) for px, pz, tex in walkers if px is not None]
        elif attribute == 'handheld':  # somebody also moves the target, nearer and farther
            x = 0.35 * math.sin(2 * math.pi * s / 3.5 + phase[0])
            z = 2.0 + 0.4 * math.sin(2 * math.pi * s / 4.5 + phase[1])
        elif attribute == 'distractor_crossing':  # a look-alike passes in front, both move on
            x, z, row = -0.6 + 1.2 * u, 2.3, 0.0
            zd = 1.75
            extra.append(Cuboid(np.array([(0.6 - 1.2 * u) * zd / z * 1.6,
                                          _height_for_row(zd, 0.0), zd]), half.copy(), yaw,
                                distractor_tex))
        elif attribute == 'out_of_view':
            x, z = -0.2 + 0.1 * math.sin(2 * math.pi * s / 4.0 + phase[0]), 2.2
        elif attribute == 'dim_light':  # 12 % of the light throughout, noise of a high gain
            gain = 0.12
        elif attribute == 'camouflage':  # 0.5-0.75 m in front of the look-alike backdrop
            x = 0.3 * math.sin(2 * math.pi * s / 4.0 + phase[0])
            z, row = 2.3 + 0.1 * math.sin(2 * math.pi * s / 5.0 + phase[1]), 0.0
            extra.append(backdrop)
        elif attribute == 'long_occlusion':
            # Fully behind a panel 1.2 m away from u = 0.15 to 0.65, moving slowly right and
            # nearer (2.4 -> 1.4 m) meanwhile; out by u = 0.8, then still. A 0.75 x look-alike
            # floats at the upper right, further back.
            z = float(np.interp(u, [0.0, 0.2, 0.55, 1.0], [2.4, 2.4, 1.4, 1.4]))
            bearing = float(np.interp(u, [0.0, 0.15, 0.65, 0.8, 1.0],
                                      [-0.38, -0.17, 0.12, 0.4, 0.4]))
            x, row = bearing * z, 0.0
            extra.append(Cuboid(np.array([1.35, _height_for_row(3.0, -0.22), 3.0]),
                                0.75 * half, 0.4, distractor_tex))
            extra.append(Cuboid(np.array([0.0, _height_for_row(1.2, 0.0), 1.2]),
                                np.array([0.28, 0.35, 0.02]), 0.0, occluder_tex))
        elif attribute == 'motion_blur':  # up to ~25 px/frame, smeared over the exposure
            x = 0.6 * math.sin(2 * math.pi * s / 1.2 + phase[0])
            row = 0.1 * math.sin(2 * math.pi * s / 1.6 + phase[2])
        target = Cuboid(np.array([x, _height_for_row(z, row), z]), half, yaw, target_tex)
        return Scene(cam_pos, cam_rot, [target] + extra, clutter, gain, tint,
                     light / np.linalg.norm(light), blur(s, u, cam_pos, cam_rot),
                     invalid_band=round(40 * fx / FOCAL_640) if attribute == 'handheld' else 0,
                     noise=8.0 if attribute == 'dim_light' else 2.0)

    return at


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


def _support_scenario(attribute: str, rng: np.random.Generator, n: int):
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
    if attribute == 'table_top':
        side = rng.uniform(0.10, 0.13)
        half = np.array([side / 2, side / 2, 0.45 * side])
        top, zt = 0.75, 1.3
        center = np.array([0.0, top + half[1], zt])
        support = [Cuboid(np.array([0.0, top / 2, zt]), np.array([0.7, top / 2, 0.45]), 0.0,
                          wood)]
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
        depth_range = NEAR_DEPTH_RANGE
    else:   # shelf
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
        depth_range = DEPTH_RANGE
    target = Cuboid(center, half, float(rng.uniform(-0.3, 0.3)), make_texture(rng, target_palette))

    def at(i: int) -> Scene:
        s = i / FPS
        orbit = 0.15 * math.sin(2 * math.pi * s / 5.0 + shake_phase[0])   # slow sway around it
        tilt = pitch + 0.05 * math.sin(2 * math.pi * s / 4.0 + shake_phase[1])
        d = distance * (1.0 + 0.08 * math.sin(2 * math.pi * s / 4.5 + shake_phase[2]))
        forward = _rot_y(orbit) @ np.array([0.0, -math.sin(tilt), math.cos(tilt)])
        yaw = orbit + _shake(s, (0.03, 0.008), (0.6, 4.1), shake_phase[3:5])
        aim = tilt + _shake(s, (0.02, 0.006), (0.8, 5.3), shake_phase[5:7])
        roll = 0.03 * math.sin(2 * math.pi * s / 3.7 + shake_phase[7])
        return Scene(center - d * forward, camera_rotation(yaw, aim, roll), [target],
                     support + objects, depth_range=depth_range)

    return at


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


def _people_scenario(attribute: str, rng: np.random.Generator, n: int):
    """
    Return frame index -> Scene for the people scenes.

    The target (walkers[0]) and others walk through the room under a static high camera.
    Paths are keyframed in sequence fractions.
    """
    fps = SCENE_FPS[attribute]
    span_s = max(n - 1, 1) / fps
    others = [_clothes(rng) for _ in range(3)]
    target = _clothes(rng)
    phases = rng.uniform(0, 2 * math.pi, 4)
    pi = math.pi
    if attribute == 'person_walk_in':
        # Enters from under the camera at the bottom edge (head and shoulders first), walks
        # into the room, turns right, then walks towards the camera and out at the bottom-left
        # corner; one person passes behind it, one crosses in front (both at other depths).
        keys = [[(0.0, 0.25, 1.25, 0.0), (0.38, 0.25, 3.2, 0.0), (0.5, 1.1, 3.45, 0.5 * pi),
                 (0.56, 1.2, 3.3, 0.85 * pi), (1.0, -1.95, 0.9, 1.25 * pi)],
                [(0.1, -2.3, 3.9, 0.5 * pi), (0.55, 2.3, 3.9, 0.5 * pi)],
                [(0.55, 2.4, 1.9, -0.5 * pi), (0.9, -2.4, 1.9, -0.5 * pi)]]
    elif attribute == 'people_touching':
        # The target and another walk towards each other at the same depth, stand touching,
        # then the target walks off towards the camera, crossing in front of the other, who
        # walks away; a third person crosses in front of the target earlier.
        keys = [[(0.0, -1.15, 2.7, 0.5 * pi), (0.3, -0.115, 2.7, 0.5 * pi),
                 (0.5, -0.115, 2.7, 0.5 * pi), (0.56, -0.1, 2.65, 0.85 * pi),
                 (1.0, 1.0, 1.6, 0.85 * pi)],
                [(0.05, 1.9, 2.7, -0.5 * pi), (0.3, 0.115, 2.7, -0.5 * pi),
                 (0.5, 0.115, 2.7, -0.5 * pi), (0.56, 0.2, 2.8, 0.0),
                 (0.8, 0.6, 3.9, -0.3 * pi), (1.0, -1.0, 3.9, -0.5 * pi)],
                [(0.08, -2.2, 1.7, 0.5 * pi), (0.3, 2.2, 1.7, 0.5 * pi)]]
    elif attribute == 'people_near_camera':
        # Near the camera at 6 fps: the target enters at the bottom-left edge seen from behind,
        # walks away, across the room, back towards the camera and away again (box centres
        # move 40-80 px per frame over 40 frames). Everyone wears dark clothes of one palette;
        # one walks beside the target, one crosses behind it, one in front.
        dark = _palette(rng)
        target, *others = [_dark_clothes(rng, dark) for _ in range(4)]
        keys = [[(0.0, -0.6, 1.45, 0.1 * pi), (0.15, -0.3, 2.6, 0.1 * pi),
                 (0.2, -0.1, 2.8, 0.5 * pi), (0.4, 1.1, 2.8, 0.5 * pi),
                 (0.45, 1.2, 2.5, 1.0 * pi), (0.7, -0.9, 2.0, 1.4 * pi),
                 (0.78, -1.0, 2.3, 2.0 * pi), (0.88, -0.6, 3.1, 2.3 * pi),
                 (1.0, 1.0, 3.3, 2.5 * pi)],
                [(0.0, 0.1, 1.7, 0.1 * pi), (0.2, 0.5, 3.0, 0.1 * pi),
                 (0.45, 1.0, 3.7, 0.2 * pi)],
                [(0.25, 1.6, 3.4, -0.5 * pi), (0.65, -1.9, 3.4, -0.5 * pi)],
                [(0.5, -2.0, 1.6, 0.5 * pi), (0.8, 2.0, 1.6, 0.5 * pi)]]
    else:  # person_turning: a loop in the middle of the room, side-on then facing the camera
        keys = [[(0.0, -0.9, 3.3, 0.5 * pi), (0.2, 0.7, 3.3, 0.5 * pi),
                 (0.28, 0.8, 3.15, pi), (0.45, 0.8, 2.5, pi), (0.52, 0.7, 2.45, 1.5 * pi),
                 (0.72, -0.9, 2.5, 1.5 * pi), (0.8, -1.0, 2.65, 2.0 * pi),
                 (1.0, -1.0, 3.4, 2.0 * pi)],
                [(0.3, 2.3, 3.85, -0.5 * pi), (0.9, -2.3, 3.85, -0.5 * pi)]]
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


def visible_extent(target: np.ndarray, silhouettes: Sequence[Optional[np.ndarray]],
                   width: int, height: int) -> tuple[Optional[Box], float]:
    """
    Return the people scenes' ground truth.

    The box of the target's visible pixels (``target``, H x W bool) and the visible fraction of
    its full silhouette (union of the parts' projected hulls, also outside the image); None
    below MIN_VISIBLE_FRACTION.
    """
    hulls = [cv2.convexHull(s.astype(np.float32)) for s in silhouettes if s is not None]
    if not hulls:
        return None, 0.0
    pts = np.concatenate(hulls)[:, 0]
    lo = np.floor(pts.min(axis=0)).astype(int)
    size = np.ceil(pts.max(axis=0)).astype(int) - lo + 1
    canvas = np.zeros((size[1], size[0]), np.uint8)
    for hull in hulls:
        cv2.fillConvexPoly(canvas, np.round(hull[:, 0] - lo).astype(np.int32), 1)
    area = int(np.count_nonzero(canvas))
    ys, xs = np.nonzero(target)
    fraction = min(len(xs) / area, 1.0) if area else 0.0
    if fraction < MIN_VISIBLE_FRACTION or len(xs) == 0:
        return None, fraction
    x0, y0 = int(xs.min()), int(ys.min())
    return (float(x0), float(y0), float(xs.max() + 1 - x0), float(ys.max() + 1 - y0)), fraction


def default_intrinsics(width: int, height: int) -> Intrinsics:
    """Return the generator's camera: 550 px focal at 640 px width, principal point centred."""
    f = FOCAL_640 * width / 640.0
    return Intrinsics(f, f, (width - 1) / 2.0, (height - 1) / 2.0)


def generate_sequence(attribute: str, n_frames: int = 100, seed: int = 0,
                      size: tuple[int, int] = (640, 480), return_masks: bool = False,
                      params: Optional[Params] = None) -> GeneratedSequence:
    """
    Render one scenario; deterministic for (attribute, n_frames, seed, size, params).

    ``params`` (default: config/tracker.yaml) give the depth noise model.

    Motion is defined in seconds (30 Hz stamps; ``handheld`` skips some; the people scenes at
    SCENE_FPS); scheduled events (occluder passes, dimming, the depth sweep, the people's paths)
    in fractions of the sequence, so short sequences still contain them.
    """
    known = ATTRIBUTES + EXTRA_ATTRIBUTES
    if attribute not in known:
        raise GeneratorError(f'unknown attribute {attribute!r}; '
                             f'choose from {", ".join(known)}')
    if n_frames < 1:
        raise GeneratorError(f'n_frames must be >= 1, got {n_frames}')
    width, height = (int(v) for v in size)
    if width < 64 or height < 48:
        raise GeneratorError(f'image size {width}x{height} is too small (min 64x48)')
    noise_model = tuple(float(v) for v in params_or_default(params).occlusion.noise_model)
    rng = np.random.default_rng([seed, _stream(attribute)])
    K = default_intrinsics(width, height)
    renderer = Renderer(width, height, K, _room_textures(rng))
    times = frame_times(attribute, rng, n_frames)
    if attribute in WALKER_ATTRIBUTES:
        scene_at = _people_scenario(attribute, rng, int(times[-1]) + 1)
    elif attribute in SUPPORT_ATTRIBUTES:
        scene_at = _support_scenario(attribute, rng, int(times[-1]) + 1)
    else:
        scene_at = _scenario(attribute, rng, int(times[-1]) + 1, K.fx)
    fps = SCENE_FPS.get(attribute, FPS)
    frames, boxes, fractions, masks, points, others = [], [], [], [], [], []
    for i in times:
        noise = np.random.default_rng([seed, _stream(attribute), int(i)])
        scene = scene_at(int(i))
        colour, depth, ids, silhouettes = renderer.render(scene)
        if attribute == 'motion_blur':   # object motion blur: average over the exposure
            colour = np.mean([colour] + [renderer.render(scene_at(i - k / OBJECT_BLUR_STEPS
                                                                  * OBJECT_BLUR_EXPOSURE))[0]
                                         for k in range(1, OBJECT_BLUR_STEPS)], axis=0)
        target = (ids >= 0) & (ids < scene.target_parts)
        if attribute in WALKER_ATTRIBUTES:
            box, fraction = visible_extent(target, silhouettes[:scene.target_parts], width,
                                           height)
            others.append([])
        else:
            box, fraction = ground_truth(silhouettes[0], int(np.count_nonzero(target)), width,
                                         height)
            others.append([ground_truth(sil, int(np.count_nonzero(ids == k)), width, height)[0]
                           for k, sil in enumerate(silhouettes[1:], start=1)])
        measured = sensor_depth(depth, noise, noise_model, scene.depth_range)
        measured[:, :scene.invalid_band] = np.nan
        frames.append(Frame(sensor_colour(colour, noise, scene.blur, scene.noise), measured, K,
                            i / fps))
        boxes.append(box)
        fractions.append(fraction)
        points.append(None if box is None else _surface_centroid(depth, target, K))
        if return_masks:
            masks.append(target)
    name = attribute if seed == 0 else f'{attribute}_seed{seed}'
    return GeneratedSequence(name, frames, boxes, (attribute,), fractions,
                             masks if return_masks else None, points, others)


def _surface_centroid(depth: np.ndarray, target: np.ndarray,
                      K: Intrinsics) -> tuple[float, float, float]:
    """Mean 3-D point (camera frame) of the exact depth over the target's visible pixels."""
    v, u = np.nonzero(target)
    return tuple(float(np.mean(c)) for c in K.back_project(u, v, depth[v, u]))


def write_vot_rgbd(seq: GeneratedSequence, folder: str | Path) -> Path:
    """
    Write ``seq`` in the VOT-RGBD layout; returns the folder.

    Lossless PNG colour, uint16 mm depth with 0 invalid, groundtruth.txt with nan rows,
    intrinsics.txt 'fx fy cx cy', timestamps.txt: one stamp (s) per frame, which VOT lacks and
    ``load_vot`` reads.
    """
    folder = Path(folder)
    (folder / 'color').mkdir(parents=True, exist_ok=True)
    (folder / 'depth').mkdir(parents=True, exist_ok=True)
    for i, frame in enumerate(seq.frames, start=1):
        cv2.imwrite(str(folder / 'color' / f'{i:08d}.png'),
                    cv2.cvtColor(frame.color, cv2.COLOR_RGB2BGR))
        mm = np.nan_to_num(np.round(frame.depth * 1000.0), nan=0.0)
        cv2.imwrite(str(folder / 'depth' / f'{i:08d}.png'),
                    np.clip(mm, 0, 65535).astype(np.uint16))
    write_groundtruth(folder / 'groundtruth.txt', seq.boxes)
    K = seq.frames[0].intrinsics
    (folder / 'intrinsics.txt').write_text(f'{K.fx} {K.fy} {K.cx} {K.cy}\n')
    (folder / 'timestamps.txt').write_text(''.join(f'{float(f.stamp)!r}\n' for f in seq.frames))
    for attribute in seq.attributes:  # VOT-style per-frame tag: 1 where the attribute applies
        (folder / f'{attribute}.tag').write_text('1\n' * len(seq.frames))
    return folder


def main(argv: Optional[Sequence[str]] = None) -> None:
    """``generate_sequences``: write the generated set in the VOT-RGBD layout."""
    ap = argparse.ArgumentParser(description='Render RGB-D sequences with exact ground truth '
                                             '(VOT-RGBD layout, one folder per attribute).')
    ap.add_argument('--output', '-o', required=True, help='folder to write the sequences into')
    ap.add_argument('--attributes', default=','.join(ATTRIBUTES),
                    help='comma-separated subset of: ' + ', '.join(ATTRIBUTES))
    ap.add_argument('--frames', type=int, default=100, help='frames per sequence')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--size', default='640x480', help='WIDTHxHEIGHT')
    args = ap.parse_args(argv)
    try:
        width, height = (int(v) for v in args.size.lower().split('x'))
    except ValueError:
        ap.error(f'--size must look like 640x480, got {args.size!r}')
    for attribute in [a.strip() for a in args.attributes.split(',') if a.strip()]:
        try:
            seq = generate_sequence(attribute, args.frames, args.seed, (width, height))
        except GeneratorError as exc:
            ap.error(str(exc))
        path = write_vot_rgbd(seq, Path(args.output) / seq.name)
        absent = sum(b is None for b in seq.boxes)
        print(f'{path}: {len(seq.frames)} frames, {absent} with the target absent')


if __name__ == '__main__':
    main()
