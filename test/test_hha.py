# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
HHA encoding.

Normals against a direct least-squares fit, gravity/height/angle on rendered floor-and-wall
scenes with a known camera tilt, hole handling, and real SR300 depth (ViSP).
"""
import math

import cv2
from mmdff_ros.features import hha
from mmdff_ros.features.hha import compute_normals, encode_hha, estimate_gravity, gravity_prior, \
    GravityEstimate, HHAEncoder
from mmdff_ros.frame import Frame, InputError, Intrinsics
from mmdff_ros.params import load_params
import numpy as np
import pytest
from visp import castel_depth_files, read_visp_depth

PARAMS = load_params()
R = PARAMS.features.hha_normal_radius
GRAVITY_WIDTH = PARAMS.features.hha_gravity_width
FLOOR_PERCENTILE = PARAMS.features.hha_floor_percentile


def angle_deg(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return math.degrees(math.acos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


# ---------------------------------------------------------------- rendered scenes

def camera_rotation(pitch_deg, roll_deg):
    """World (x right, y down = gravity, z forward) <- camera; pitch > 0 looks down."""
    p, r = math.radians(pitch_deg), math.radians(roll_deg)
    pitch = np.array([[1, 0, 0], [0, math.cos(p), math.sin(p)], [0, -math.sin(p), math.cos(p)]])
    roll = np.array([[math.cos(r), -math.sin(r), 0], [math.sin(r), math.cos(r), 0], [0, 0, 1]])
    return pitch @ roll


def render_room(pitch_deg, roll_deg, size=(640, 480), f=525.0, cam_height=1.3, wall=3.0,
                noise=0.0015, holes=True, seed=0):
    """
    Pinhole depth of a floor (cam_height below) and a wall (wall m ahead, horizontally).

    Returns depth (float32 m, NaN holes), intrinsics, true gravity in the camera frame, and the
    true per-pixel labels (1 floor, 2 wall) and heights above the floor (m).
    """
    w, h = size
    k = Intrinsics(f, f, (w - 1) / 2.0, (h - 1) / 2.0)
    rot = camera_rotation(pitch_deg, roll_deg)
    u, v = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u)], axis=-1)
    rays_w = rays @ rot.T
    with np.errstate(divide='ignore'):
        t_floor = np.where(rays_w[..., 1] > 1e-9, cam_height / rays_w[..., 1], np.inf)
        t_wall = np.where(rays_w[..., 2] > 1e-9, wall / rays_w[..., 2], np.inf)
    z = np.minimum(t_floor, t_wall)  # ray z component is 1: t is the depth
    label = np.where(t_floor < t_wall, 1, 2)
    height = cam_height - z * rays_w[..., 1]
    rng = np.random.default_rng(seed)
    depth = z + rng.normal(0.0, 1.0, z.shape) * noise * z * z  # Kinect-like sigma ~ z^2
    depth = depth.astype(np.float32)
    depth[~np.isfinite(z)] = np.nan
    if holes:
        depth[rng.random(depth.shape) < 0.01] = np.nan  # speckle dropouts
        for _ in range(6):  # blobs
            cv2.circle(depth, (int(rng.integers(0, w)), int(rng.integers(0, h))),
                       int(rng.integers(3, 15)), float('nan'), -1)
    gravity = rot.T @ np.array([0.0, 1.0, 0.0])
    return depth, k, gravity, label, height


# ---------------------------------------------------------------- normals

def direct_normals(depth, k, radius):
    """Per-pixel least squares of 1/Z = a X/Z + b Y/Z + c (computeNormalsSquareSupport.m)."""
    h, w = depth.shape
    out = np.full((h, w, 3), np.nan)
    for v in range(h):
        for u in range(w):
            if not (np.isfinite(depth[v, u]) and depth[v, u] > 0):  # holes: NaN, inf, <= 0
                continue
            rows, cols = np.mgrid[max(0, v - radius):min(h, v + radius + 1),
                                  max(0, u - radius):min(w, u + radius + 1)]
            z = depth[rows, cols].astype(float)
            ok = np.isfinite(z) & (z > 0)
            if ok.sum() < hha.MIN_VALID_FRACTION * (2 * radius + 1) ** 2:
                continue
            a = np.stack([(cols[ok] - k.cx) / k.fx, (rows[ok] - k.cy) / k.fy,
                          np.ones(ok.sum())], axis=1)
            n = np.linalg.lstsq(a, 1.0 / z[ok], rcond=None)[0]
            n /= np.linalg.norm(n)
            p = depth[v, u] * np.array([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0])
            out[v, u] = n if n @ p >= 0 else -n  # orientation: N . P >= 0
    return out


@pytest.mark.parametrize('radius', [1, 3])
def test_normals_match_direct_least_squares(radius):
    rng = np.random.default_rng(1)
    h, w = 18, 23
    k = Intrinsics(60.0, 55.0, 9.5, 8.0)
    u, v = np.meshgrid(np.arange(w), np.arange(h))
    depth = 1.5 + 0.02 * u + 0.001 * (v - 6) ** 2 + rng.normal(0, 0.01, (h, w))
    depth = depth.astype(np.float32)
    depth[rng.random((h, w)) < 0.1] = np.nan
    depth[3:6, 15:19] = np.nan  # a blob: some windows fall below the valid fraction
    depth[12, 4] = 0.0          # 0 and inf are holes too
    depth[2, 2] = np.inf
    ours = compute_normals(depth, k, radius)
    ref = direct_normals(depth, k, radius)
    assert ours.shape == (h, w, 3) and ours.dtype == np.float32
    np.testing.assert_array_equal(np.isnan(ours[..., 0]), np.isnan(ref[..., 0]))
    np.testing.assert_allclose(ours, ref, atol=2e-4, equal_nan=True)
    assert np.isfinite(ours[..., 0]).mean() > 0.6


def test_normals_of_planes_and_orientation():
    k = Intrinsics(100.0, 100.0, 20.0, 15.0)
    wall = np.full((30, 40), 2.0, np.float32)
    n = compute_normals(wall, k, 3)
    np.testing.assert_allclose(n.reshape(-1, 3), [[0, 0, 1]] * n[..., 0].size, atol=1e-5)
    # Floor 1 m below the camera: Z = f / (v - cy) for v > cy; normal = +y (N . P >= 0).
    v = np.arange(30, dtype=np.float32)[:, None] - 15.0
    floor = np.broadcast_to(np.where(v > 2, 100.0 / np.maximum(v, 1), np.nan), (30, 40))
    n = compute_normals(np.ascontiguousarray(floor, dtype=np.float32), k, 2)
    ok = np.isfinite(n[..., 0])
    assert ok.sum() > 300
    np.testing.assert_allclose(n[ok], [[0, 1, 0]] * ok.sum(), atol=1e-4)


def test_bad_inputs_raise_input_error():
    k = Intrinsics(100.0, 100.0, 20.0, 15.0)
    with pytest.raises(InputError):
        compute_normals(np.ones((10, 10), np.uint16), k, 3)
    with pytest.raises(InputError):
        compute_normals(np.ones((10, 10, 1), np.float32), k, 3)
    with pytest.raises(InputError):
        compute_normals(np.ones((10, 10), np.float32), k, 0)
    with pytest.raises(InputError):
        compute_normals(np.ones((10, 10), np.float32), (100, 100, 5, 5), 3)
    with pytest.raises(InputError):
        encode_hha(np.ones((10, 10), np.float32), k, (0, 1, 0), 3)
    enc = HHAEncoder(PARAMS)
    with pytest.raises(InputError):
        enc.encode(None, np.ones((10, 10), np.float32), k)


# ---------------------------------------------------------------- channels

def test_channels_follow_the_fixed_affine_maps():
    """Fronto-parallel wall: disparity 31000/Z_cm (Z >= 100 cm), height 100(-P.g - floor), 128."""
    k = Intrinsics(100.0, 100.0, 20.0, 15.0)
    g = GravityEstimate(np.array([0.0, 1.0, 0.0]), -1.3)
    for z, disparity in ((3.0, 103), (6.0, 52), (2.5, 124), (1.0, 255), (0.4, 255)):
        out = encode_hha(np.full((30, 40), z, np.float32), k, g, 3)
        assert out.dtype == np.uint8 and out.shape == (30, 40, 3)
        assert (out[..., 0] == disparity).all()
        assert (out[..., 2] == 128).all()  # normal (0, 0, 1) is 90 deg from gravity: 90 + 38
        exact = 100 * (-(np.arange(30) - k.cy) / k.fy * z + 1.3)
        expect = np.clip(np.rint(exact), 0, 255)
        tie = np.abs(exact % 1 - 0.5) < 1e-3  # float32 may round a .5 either way
        np.testing.assert_array_equal(out[~tie, 7, 1], expect[~tie])
        assert np.all(np.abs(out[tie, 7, 1] - expect[tie]) <= 1)


@pytest.mark.parametrize('pitch, roll', [(20.0, 0.0), (35.0, 10.0), (5.0, -15.0)])
def test_gravity_floor_and_channels_on_rendered_room(pitch, roll):
    depth, k, g_true, label, height = render_room(pitch, roll)
    est = estimate_gravity(depth, k, work_width=GRAVITY_WIDTH, floor_percentile=FLOOR_PERCENTILE)
    assert angle_deg(est.direction, g_true) < 3.0
    assert abs(np.linalg.norm(est.direction) - 1) < 1e-9
    assert abs(est.floor - (-1.3)) < 0.03

    out = encode_hha(depth, k, est, R)
    valid = np.isfinite(depth)
    # Pixels whose window lies on one surface and has no hole.
    inner = {}
    for lab in (1, 2):
        clean = cv2.erode(((label == lab) & valid).astype(np.uint8), np.ones((2 * R + 3,) * 2))
        inner[lab] = clean.astype(bool)
        assert inner[lab].sum() > 5000
    floor_angle, wall_angle = out[..., 2][inner[1]], out[..., 2][inner[2]]
    # Noise tilts normals in all directions, so the floor's angle (0 deg: the minimum) is biased
    # up by the noise; the wall (90 deg) is not.
    assert 38 <= np.median(floor_angle) <= 46 and abs(np.median(wall_angle) - 128) <= 2
    assert np.mean(floor_angle < 60) > 0.95 and np.mean(np.abs(wall_angle - 128.0) < 20) > 0.9
    noise_free = encode_hha(render_room(pitch, roll, noise=0.0)[0], k, est, R)[..., 2]
    assert np.mean(np.abs(noise_free[inner[1]] - 38.0) <= 1) > 0.99
    assert np.mean(np.abs(noise_free[inner[2]] - 128.0) <= 1) > 0.99
    # Height: the truth in cm, to within 4 cm on 95 % of valid pixels; increasing up the wall.
    expect = np.clip(np.rint(100 * height), 0, 255)
    err = np.abs(out[..., 1].astype(float) - expect)[valid]
    assert np.mean(err <= 4) > 0.95
    col = out.shape[1] // 2
    rows = np.flatnonzero(inner[2][:, col])
    wall_h = out[rows, col, 1].astype(int)
    true_drop = 100 * (height[rows[0], col] - height[rows[-1], col])
    assert true_drop > 20 and abs((wall_h[0] - wall_h[-1]) - true_drop) <= 5  # higher at the top
    assert np.all(np.diff(wall_h) <= 2)  # non-increasing with the row index, up to the noise
    # Disparity: 31000 / Z_cm, clamped.
    expect = np.clip(np.rint(31000 / np.maximum(100 * depth, 100)), 0, 255)
    assert np.array_equal(out[..., 0][valid], expect[valid])


@pytest.mark.parametrize('pitch, roll', [(55.0, 10.0), (70.0, 0.0), (25.0, 0.0)])
def test_steep_camera_needs_and_gets_a_pitch_prior(pitch, roll):
    """
    Capture a steep table-top camera's gravity with the pitch prior.

    getYDir.m captures gravity within ~45 deg of its start: a table-top camera looking down
    steeply sets features.hha_gravity_prior_pitch (here 50 deg; still fine for a 25 deg camera).
    """
    depth, k, g_true, _, _ = render_room(pitch, roll, cam_height=0.8, wall=1.5)
    params = PARAMS.with_overrides({'features.hha_gravity_prior_pitch': 50.0})
    enc = HHAEncoder(params)
    enc.encode(make_frame(depth, k), depth[:64, :64].copy(), k)
    assert angle_deg(enc.gravity.direction, g_true) < 3.0
    # The table is 0.8 m below: less than 0.9 m, so the reference's rule assumes 1.3 m instead.
    assert enc.gravity.floor == hha.FLOOR_DEFAULT_M
    np.testing.assert_allclose(gravity_prior(50.0), enc.gravity_prior)


def test_holes_do_not_spread():
    depth_holes, k, g_true, _, _ = render_room(25.0, 5.0, size=(320, 240), f=262.5, holes=True)
    depth_clean, *_ = render_room(25.0, 5.0, size=(320, 240), f=262.5, holes=False)
    gravity = GravityEstimate(g_true, -1.3)
    with_holes = encode_hha(depth_holes, k, gravity, R)
    clean = encode_hha(depth_clean, k, gravity, R)
    hole = np.isnan(depth_holes) & np.isfinite(depth_clean)
    assert hole.mean() > 0.01
    near = cv2.dilate(hole.astype(np.uint8), np.ones((2 * R + 1,) * 2)).astype(bool)
    far = ~near & np.isfinite(depth_clean)
    # Beyond R of any hole: the normals and the encoding are those of the hole-free image.
    n_holes, n_clean = compute_normals(depth_holes, k, R), compute_normals(depth_clean, k, R)
    np.testing.assert_allclose(n_holes[far], n_clean[far], atol=1e-5)
    assert np.mean(with_holes[far] == clean[far]) > 0.9999
    # Holes are neutral (not the reference's 255 "very near" disparity).
    assert (with_holes[hole] == hha.HOLE_VALUE).all()
    # Within R of a hole the normals use the remaining neighbours: no artefact either.
    ring = near & ~hole & np.isfinite(depth_clean)
    diff = np.abs(with_holes[ring].astype(int) - clean[ring].astype(int))
    assert np.mean(diff[:, 2] <= 3) > 0.95
    assert (diff[:, :2] == 0).all()  # disparity and height are per-pixel


def test_gravity_without_usable_depth_falls_back_to_the_reference_defaults():
    k = Intrinsics(100.0, 100.0, 20.0, 15.0)
    est = estimate_gravity(np.full((30, 40), np.nan, np.float32), k, work_width=GRAVITY_WIDTH)
    np.testing.assert_array_equal(est.direction, [0, 1, 0])
    assert est.floor == hha.FLOOR_DEFAULT_M
    # One fronto-parallel wall: gravity is unobservable, keep image-down (reference: arbitrary).
    est = estimate_gravity(np.full((30, 40), 2.0, np.float32), k)
    np.testing.assert_allclose(est.direction, [0, 1, 0], atol=1e-9)


# ---------------------------------------------------------------- encoder

def make_frame(depth, k):
    return Frame(np.zeros(depth.shape + (3,), np.uint8), depth, k)


def test_encoder_reestimates_gravity_every_interval(monkeypatch):
    calls = []
    real = hha.estimate_gravity

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(hha, 'estimate_gravity', counting)
    params = PARAMS.with_overrides({'features.hha_gravity_interval': 3})
    enc = HHAEncoder(params)
    depth, k, g_true, _, _ = render_room(20.0, 0.0, size=(320, 240), f=262.5)
    frames = [make_frame(depth, k) for _ in range(7)]
    n = 64
    x0, y0 = 100, 120
    crop = np.ascontiguousarray(depth[y0:y0 + n, x0:x0 + n])
    crop_k = k.crop_resize(x0, y0, 1.0)
    for i, frame in enumerate(frames):
        for _ in range(2):  # two crops (scales) of the same frame share one estimate
            out = enc.encode(frame, crop, crop_k)
        assert out.shape == (n, n, 3) and out.dtype == np.uint8
        assert len(calls) == 1 + i // 3
    assert angle_deg(enc.gravity.direction, g_true) < 3.0
    np.testing.assert_array_equal(out, encode_hha(crop, crop_k, enc.gravity, R))
    # A depth dropout at a re-estimate keeps the previous gravity.
    before = enc.gravity
    for _ in range(3):  # frames 7, 8, 9: the estimate is due at frame 9
        enc.encode(make_frame(np.full_like(depth, np.nan), k), crop, crop_k)
    assert len(calls) == 4 and enc.gravity is before
    enc.reset()
    assert enc.gravity is None
    enc.encode(frames[0], crop, crop_k)
    assert len(calls) == 5
    assert enc.gravity.normals > 1000
    # Interval 0: once per sequence.
    enc = HHAEncoder(PARAMS.with_overrides({'features.hha_gravity_interval': 0}))
    calls.clear()
    for frame in frames:
        enc.encode(frame, crop, crop_k)
    assert len(calls) == 1


def test_crop_uses_the_full_frame_gravity():
    """A crop of the wall alone cannot tell gravity; the encoder takes it from the full frame."""
    depth, k, g_true, label, height = render_room(30.0, 8.0, size=(320, 240), f=262.5, holes=False)
    enc = HHAEncoder(PARAMS)
    y0, x0, n = 0, 130, 40
    assert (label[y0:y0 + 2 * n, x0:x0 + 2 * n] == 2).all()
    crop = np.ascontiguousarray(depth[y0:y0 + 2 * n:2, x0:x0 + 2 * n:2])  # 2x subsampled
    crop_k = k.crop_resize(x0, y0, 0.5)
    out = enc.encode(make_frame(depth, k), crop, crop_k)
    assert angle_deg(enc.gravity.direction, g_true) < 3.0
    assert np.mean(np.abs(out[..., 2].astype(int) - 128) <= 8) > 0.95  # wall at 3-4 m: noisy
    expect = np.clip(np.rint(100 * height[y0:y0 + 2 * n:2, x0:x0 + 2 * n:2]), 0, 255)
    assert np.mean(np.abs(out[..., 1].astype(float) - expect) <= 3) > 0.95
    assert out[0, :, 1].mean() > out[-1, :, 1].mean() + 20  # higher at the top


# ---------------------------------------------------------------- real SR300 depth (ViSP)

def test_real_sr300_depth():
    """
    Castle model on a table seen from above by an SR300 on a gantry (ViSP mbt-depth/castel).

    Depth intrinsics from chateau_depth.xml (the raw depth is not registered to colour; we use
    the depth camera). The model's floor polygon (chateau_floor.cao) is the plane y_obj = 0.08076,
    so gravity is along the model's y axis, which is R[:, 1] of the frame-0 pose cMo used by
    ViSP's testGenericTrackerDepth (thetaU vector below); -R[:, 1] points image-down.
    """
    files = castel_depth_files()
    k = Intrinsics(476.0536193848, 476.0534973145, 311.4845581055, 246.2832336426)
    depth = read_visp_depth(files[0])
    assert 0.15 < np.nanmedian(depth) < 0.6
    rot, _ = cv2.Rodrigues(np.array([-2.677922443, 0.121297639, -0.6028463357]))
    est = estimate_gravity(depth, k, work_width=GRAVITY_WIDTH, floor_percentile=FLOOR_PERCENTILE)
    assert est.direction[1] > 0.7  # roughly image-down: the camera is upright
    assert angle_deg(est.direction, -rot[:, 1]) < 10
    enc = HHAEncoder(PARAMS)
    frame = make_frame(depth, k)
    n, side = 176, 352
    x0, y0 = 320 - side // 2, 240 - side // 2
    crop = cv2.resize(np.ascontiguousarray(depth[y0:y0 + side, x0:x0 + side]), (n, n),
                      interpolation=cv2.INTER_NEAREST)
    out = enc.encode(frame, crop, k.crop_resize(x0, y0, n / side))
    valid = np.isfinite(crop)
    assert valid.mean() > 0.5
    normals = compute_normals(depth, k, R)  # defined at (nearly) every valid pixel
    assert np.mean(np.isnan(normals[..., 0])[np.isfinite(depth)]) < 0.01
    assert np.isnan(normals[~np.isfinite(depth)]).all()
    assert (out[~valid] == hha.HOLE_VALUE).all()
    assert (out[..., 0][valid] == 255).all()  # everything is nearer than 1.216 m
    # The camera is ~0.3 m above the table: no floor within 0.9 m, so the reference's 1.3 m.
    assert est.floor == hha.FLOOR_DEFAULT_M
    heights = out[..., 1][valid]
    assert 80 < np.median(heights) < 120
    angles = out[..., 2][valid]
    # Horizontal surfaces (platform, terrain, roofs) and vertical ones (tower walls) both exist.
    assert np.mean(angles < 60) > 0.08
    assert np.mean(np.abs(angles.astype(int) - 128) <= 20) > 0.3
