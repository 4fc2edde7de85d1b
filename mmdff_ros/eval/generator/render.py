# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The generator's ray caster (ROS-free).

The room's and the objects' textures and the :class:`Renderer`, which ray-casts a
:class:`~.scene.Scene` per pixel into colour, camera-z depth and object ids (colour and depth
agree exactly).
"""
from __future__ import annotations

import math
from typing import Optional

import cv2
import numpy as np

from .scene import Cuboid, DOOR, ROOM, Scene, TEXTURE_SIZE
from ...frame import Intrinsics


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
