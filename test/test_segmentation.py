# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""Depth segmentation on rendered depth with known masks (the generator's ray caster)."""
import math

from mmdff_ros.eval import generator as g
from mmdff_ros.frame import InputError
from mmdff_ros.params import load_params
from mmdff_ros.segmentation import cut_to_box, DepthSegmenter, estimate_floor, Segment
import numpy as np
import pytest

SIZE = (640, 480)
PARAMS = load_params()
NO_CUT = PARAMS.with_overrides({'segmentation.growth': 10.0})
TOLERANCE = 4   # px on every side of the box (work step 2 at this size plus edge holes)


def render(people, seed=0):
    """
    Render people standing in the room under the high camera.

    Return (sensor depth, intrinsics, target mask, visible-extent box); people[0] is the
    target; each person is (x, z, heading, leg swing).
    """
    rng = np.random.default_rng(seed)
    K = g.default_intrinsics(*SIZE)
    renderer = g.Renderer(*SIZE, K, g._room_textures(rng))
    objects = []
    for pose in people:
        objects += g.person_parts(*pose, g._clothes(rng))
    scene = g.Scene(np.array(g.HIGH_CAMERA['pos']), g.camera_rotation(0.0, g.HIGH_CAMERA['pitch']),
                    objects, target_parts=g.N_PARTS)
    _, depth, ids, silhouettes = renderer.render(scene)
    target = (ids >= 0) & (ids < g.N_PARTS)
    box, _ = g.visible_extent(target, silhouettes[:g.N_PARTS], *SIZE)
    return (g.sensor_depth(depth, np.random.default_rng(seed + 1), PARAMS.occlusion.noise_model),
            K, target, box)


def predicted(box, dx=0.08, dy=-0.04, scale=0.85):
    """Return a filter box off the truth: shifted and uniformly smaller."""
    x, y, w, h = box
    return (x + dx * w + (1 - scale) * w / 2, y + dy * h + (1 - scale) * h / 2,
            scale * w, scale * h)


def edges(box):
    return np.array([box[0], box[1], box[0] + box[2], box[1] + box[3]])


def assert_close(box, truth, tol=TOLERANCE):
    assert np.abs(edges(box) - edges(truth)).max() <= tol, (box, truth)


@pytest.fixture(scope='module')
def alone():
    return render([(0.2, 3.0, math.pi, 0.3)])


@pytest.fixture(scope='module')
def floor(alone):
    depth, K, _, _ = alone
    return estimate_floor(depth, K, PARAMS)


def test_floor_plane_from_gravity(alone, floor):
    pitch = g.HIGH_CAMERA['pitch']
    assert np.degrees(np.arccos(floor.gravity @ [0, math.cos(pitch), math.sin(pitch)])) < 1.0
    assert floor.height == pytest.approx(-g.HIGH_CAMERA['pos'][1], abs=0.02)
    assert floor.support > 0.2
    wall = np.full((240, 320), 2.0, np.float32)      # a fronto-parallel wall, no floor in view
    assert estimate_floor(wall, g.default_intrinsics(320, 240), PARAMS) is None


def test_person_against_floor_and_wall(alone, floor):
    depth, K, target, truth = alone
    seg = DepthSegmenter(PARAMS)
    pred = predicted(truth)
    z = float(np.nanmedian(depth[target]))
    s = seg.segment(depth, K, pred, z, 0.1, floor)
    assert s.plausible and not s.split and s.confidence > 0.5
    assert_close(s.box, truth)
    # The mask is the person: few pixels off the known mask (in the work grid).
    x0, y0 = s.origin
    known = target[y0::s.step, x0::s.step][:s.mask.shape[0], :s.mask.shape[1]]
    assert np.count_nonzero(s.mask != known) < 0.1 * np.count_nonzero(known)
    # Without the floor plane (and the growth limit) the region runs out over the floor.
    leaked = DepthSegmenter(NO_CUT).segment(depth, K, pred, z, 0.1, None)
    assert leaked.box[1] + leaked.box[3] > truth[1] + truth[3] + 20


def test_two_touching_people_at_the_same_depth_are_cut_apart(floor):
    seg = DepthSegmenter(PARAMS)
    for people in ([(-0.115, 2.7, 0.5 * math.pi, 0.0), (0.115, 2.7, -0.5 * math.pi, 0.0)],
                   [(-0.29, 2.8, math.pi, 0.0), (0.29, 2.8, math.pi, 0.0)]):  # side by side
        depth, K, target, truth = render(people, seed=3)
        z = float(np.nanmedian(depth[target]))
        s = seg.segment(depth, K, predicted(truth, dx=0.05, dy=0.0, scale=0.9), z, 0.1, floor)
        assert s.plausible and s.split
        assert_close(s.box, truth)
        # Depth alone merges them: without the cut the region spans both people.
        merged = DepthSegmenter(NO_CUT).segment(
            depth, K, predicted(truth, dx=0.05, dy=0.0, scale=0.9), z, 0.1, floor)
        assert not merged.split and merged.box[2] > 1.4 * truth[2]


def test_target_cut_by_the_image_border(floor):
    seg = DepthSegmenter(PARAMS)
    for person in ((0.25, 1.3, 0.0, 0.2),       # entering at the bottom edge: head and shoulders
                   (-1.4, 2.9, math.pi, 0.2)):   # partly out at the left edge
        depth, K, target, truth = render([person], seed=5)
        assert truth[0] == 0 or truth[1] + truth[3] == SIZE[1]
        z = float(np.nanmedian(depth[target]))
        s = seg.segment(depth, K, predicted(truth), z, 0.1, floor)
        assert s.plausible
        assert_close(s.box, truth)


def test_missing_depth_or_an_implausible_segment_falls_back_to_the_filter_box(alone, floor):
    depth, K, target, truth = alone
    seg = DepthSegmenter(PARAMS)
    pred = predicted(truth)
    z = float(np.nanmedian(depth[target]))
    blank = np.full(depth.shape, np.nan, np.float32)
    for s in (seg.segment(blank, K, pred, z, 0.1, floor),
              seg.segment(depth, K, pred, float('nan'), 0.1, floor),
              seg.segment(depth, K, pred, z + 3.0, 0.1, floor)):   # the model is elsewhere
        assert not s.plausible and s.reason
        assert seg.blend(pred, s) == pytest.approx(pred)


def test_blend_moves_width_and_height_independently():
    seg = DepthSegmenter(PARAMS)
    w = PARAMS.segmentation.blend_weight
    s = Segment(None, (0, 0), 1, (100.0, 50.0, 40.0, 200.0), 2.0, 1.0, 1.0, 0.5, 0.7, True,
                False)
    x, y, bw, bh = seg.blend((90.0, 60.0, 60.0, 120.0), s)
    assert x == pytest.approx(90 + w * 10) and bw == pytest.approx(60 - w * 20)
    assert y == pytest.approx(60 - 0.5 * w * 10) and bh == pytest.approx(120 + 0.5 * w * 80)


def test_cut_along_the_weakest_column():
    mask = np.zeros((40, 60), bool)
    mask[5:35, 10:25] = True          # the target
    mask[5:35, 29:45] = True          # a neighbour ...
    mask[18:21, 25:29] = True         # ... joined by a thin bridge
    cut = mask.copy()
    assert cut_to_box(cut, 10.0, 24.0, 1, 5.0, 0.5)
    cols = np.flatnonzero(cut.any(axis=0))
    assert cols[0] == 10 and 24 <= cols[-1] <= 28
    small = mask[:, :27].copy()       # within the allowed growth: not cut
    assert not cut_to_box(small, 10.0, 24.0, 1, 5.0, 0.5)


def test_bad_input():
    seg = DepthSegmenter(PARAMS)
    depth = np.ones((48, 64), np.float32)
    K = g.default_intrinsics(64, 48)
    with pytest.raises(InputError, match='box'):
        seg.segment(depth, K, (1, 2, 0, 5), 1.0, 0.1)
    with pytest.raises(InputError, match='depth'):
        seg.segment(np.ones(5), K, (1, 2, 3, 5), 1.0, 0.1)


def test_refused_settings_leave_the_current_ones_whole():
    seg = DepthSegmenter(load_params({'segmentation.growth': 0.4}))
    before = dict(vars(seg))
    with pytest.raises(InputError, match='work_pixels >= 100'):
        seg.update_params(load_params({'segmentation.growth': 0.9,
                                       'segmentation.work_pixels': 50}))
    assert vars(seg) == before
    seg.update_params(load_params({'segmentation.growth': 0.9}))
    assert seg.growth == 0.9
