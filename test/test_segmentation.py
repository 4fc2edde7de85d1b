# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""Depth segmentation on rendered depth with known masks (the generator's ray caster)."""
import math

from mmdff_ros.eval import generator as g
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.frame import InputError, Intrinsics
from mmdff_ros.params import load_params
from mmdff_ros.segmentation import ColourModel, cut_to_box, DepthSegmenter, estimate_floor, \
    Rigidity, Segment, support_planes, SupportPlanes, trim_by_colour
import numpy as np
import pytest

SIZE = (640, 480)
PARAMS = load_params()
NO_CUT = PARAMS.with_overrides({'segmentation.growth': 10.0})
TOLERANCE = 4   # px on every side of the box (work step 2 at this size plus edge holes)


def render(people, seed=0, target_index=0):
    """
    Render people standing in the room under the high camera.

    Return (sensor depth, intrinsics, target mask, visible-extent box, sensor colour);
    people[target_index] is the target; each person is (x, z, heading, leg swing).
    """
    rng = np.random.default_rng(seed)
    K = g.default_intrinsics(*SIZE)
    renderer = g.Renderer(*SIZE, K, g._room_textures(rng))
    objects = []
    for pose in people:
        objects += g.person_parts(*pose, g._clothes(rng))
    scene = g.Scene(np.array(g.HIGH_CAMERA['pos']), g.camera_rotation(0.0, g.HIGH_CAMERA['pitch']),
                    objects, target_parts=g.N_PARTS)
    colour, depth, ids, silhouettes = renderer.render(scene)
    parts = slice(target_index * g.N_PARTS, (target_index + 1) * g.N_PARTS)
    target = (ids >= parts.start) & (ids < parts.stop)
    box, _ = g.visible_extent(target, silhouettes[parts], *SIZE)
    return (g.sensor_depth(depth, np.random.default_rng(seed + 1), PARAMS.occlusion.noise_model),
            K, target, box, g.sensor_colour(colour, np.random.default_rng(seed + 2)))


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
    depth, K, _, _, _ = alone
    return estimate_floor(depth, K, PARAMS)


def test_floor_plane_from_gravity(alone, floor):
    pitch = g.HIGH_CAMERA['pitch']
    assert np.degrees(np.arccos(floor.gravity @ [0, math.cos(pitch), math.sin(pitch)])) < 1.0
    assert floor.height == pytest.approx(-g.HIGH_CAMERA['pos'][1], abs=0.02)
    assert floor.support > 0.2
    wall = np.full((240, 320), 2.0, np.float32)      # a fronto-parallel wall, no floor in view
    assert estimate_floor(wall, g.default_intrinsics(320, 240), PARAMS) is None


def test_person_against_floor_and_wall(alone, floor):
    depth, K, target, truth, _ = alone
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
    # Without the floor plane, the local support planes and the growth limit the region runs out
    # over the floor; the local planes alone remove the floor too.
    leaked = DepthSegmenter(NO_CUT.with_overrides({'segmentation.support_planes': 0})).segment(
        depth, K, pred, z, 0.1, None)
    assert_close(DepthSegmenter(NO_CUT).segment(depth, K, pred, z, 0.1, None).box, truth)
    assert leaked.box[1] + leaked.box[3] > truth[1] + truth[3] + 20


def test_two_touching_people_at_the_same_depth_are_cut_apart(floor):
    seg = DepthSegmenter(PARAMS)
    for people in ([(-0.115, 2.7, 0.5 * math.pi, 0.0), (0.115, 2.7, -0.5 * math.pi, 0.0)],
                   [(-0.29, 2.8, math.pi, 0.0), (0.29, 2.8, math.pi, 0.0)]):  # side by side
        depth, K, target, truth, _ = render(people, seed=3)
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
        depth, K, target, truth, _ = render([person], seed=5)
        assert truth[0] == 0 or truth[1] + truth[3] == SIZE[1]
        z = float(np.nanmedian(depth[target]))
        s = seg.segment(depth, K, predicted(truth), z, 0.1, floor)
        assert s.plausible
        assert_close(s.box, truth)


def test_missing_depth_or_an_implausible_segment_falls_back_to_the_filter_box(alone, floor):
    depth, K, target, truth, _ = alone
    seg = DepthSegmenter(PARAMS)
    pred = predicted(truth)
    z = float(np.nanmedian(depth[target]))
    blank = np.full(depth.shape, np.nan, np.float32)
    for s in (seg.segment(blank, K, pred, z, 0.1, floor),
              seg.segment(depth, K, pred, float('nan'), 0.1, floor),
              seg.segment(depth, K, pred, z + 3.0, 0.1, floor)):   # the model is elsewhere
        assert not s.plausible and s.reason
        assert seg.blend(pred, s) == pytest.approx(pred)


def test_touching_people_in_other_clothes_are_separated_by_colour(floor):
    """
    Check that the colour model separates a touching person the predicted box already covers.

    The predicted box spans both people (it grew over the neighbour while they merged): depth
    and the box cannot separate them. The colour model, learnt on another frame where the
    neighbour was background, trims the neighbour off.
    """
    seg = DepthSegmenter(PARAMS)
    touching = [(-0.115, 2.7, 0.5 * math.pi, 0.0), (0.115, 2.7, -0.5 * math.pi, 0.0)]
    apart = [(-0.5, 2.6, 0.5 * math.pi, 0.3), (0.6, 2.9, -0.5 * math.pi, 0.3)]  # same clothes
    colours = seg.colour_model()
    _, _, target_apart, _, colour_apart = render(apart, seed=3)
    colours.learn(colour_apart, target_apart)
    depth, K, target, truth, colour = render(touching, seed=3)
    both = np.flatnonzero(np.isfinite(depth[int(truth[1] + truth[3] / 2)])
                          & (depth[int(truth[1] + truth[3] / 2)] < 3.0))
    pred = (float(both[0]), truth[1], float(both[-1] + 1 - both[0]), truth[3])
    assert pred[2] > 1.6 * truth[2]    # the box covers both people
    z = float(np.nanmedian(depth[target]))
    merged = seg.segment(depth, K, pred, z, 0.1, floor)
    assert merged.box[2] > 1.6 * truth[2]
    s = seg.segment(depth, K, pred, z, 0.1, floor, color=colour, colours=colours)
    assert s.plausible and s.split
    assert_close(s.box, truth)


def test_a_region_of_the_surroundings_colours_is_no_segment(floor):
    """
    Check that a neighbour whose colours the model saw around the target gives no segment.

    The filter may jump onto a neighbour at the target's depth; its region is found by depth
    alone, but the colour model (the neighbour was background) rejects it.
    """
    seg = DepthSegmenter(PARAMS)
    apart = [(-0.5, 2.6, 0.5 * math.pi, 0.3), (0.6, 2.9, -0.5 * math.pi, 0.3)]
    depth, K, target, truth, colour = render(apart, seed=3)
    colours = seg.colour_model()
    colours.learn(colour, target)
    _, _, other, box, _ = render(apart, seed=3, target_index=1)   # the same frame
    z = float(np.nanmedian(depth[other]))
    assert seg.segment(depth, K, box, z, 0.1, floor).plausible    # depth alone takes it
    s = seg.segment(depth, K, box, z, 0.1, floor, color=colour, colours=colours)
    assert not s.plausible    # trimmed to a sliver, or all of the surroundings' colours
    # A region wholly of the surroundings' colours: the trim keeps it (no run of the target's
    # colours), the mean P(target | colour) rejects it.
    block = np.full((120, 160), 4.0, np.float32)
    block[30:90, 50:110] = 2.0
    rgb = np.zeros((120, 160, 3), np.uint8)
    rgb[30:90, 50:110] = (200, 30, 30)                  # the block: red
    seen = np.zeros((120, 160, 3), np.uint8)
    seen[:, :80] = (30, 30, 200)                        # the target was blue, red around it
    seen[:, 80:] = (200, 30, 30)
    red_around = seg.colour_model()
    red_around.learn(seen, np.broadcast_to(np.arange(160) < 70, (120, 160)))
    Kb = g.default_intrinsics(160, 120)
    assert seg.segment(block, Kb, (50, 30, 60, 60), 2.0, 0.05).plausible
    s = seg.segment(block, Kb, (50, 30, 60, 60), 2.0, 0.05, color=rgb, colours=red_around)
    assert not s.plausible and 'colours' in s.reason
    mine = seg.segment(depth, K, truth, float(np.nanmedian(depth[target])), 0.1, floor,
                       color=colour, colours=colours)
    assert mine.plausible    # the target itself is


def test_colour_model_is_the_histogram_back_projection():
    """P(target | colour) = h_fg / (h_fg + h_bg), running histograms with weight rate."""
    model = ColourModel(bins=4, rate=0.25)
    assert model.likelihood(np.zeros((2, 2, 3), np.uint8)) is None   # nothing learnt yet
    rgb = np.zeros((4, 8, 3), np.uint8)
    rgb[:, :4] = (200, 0, 0)           # target: red; surroundings: blue, and red on one cell
    rgb[:, 4:] = (0, 0, 200)
    rgb[0, 7] = (200, 0, 0)
    mask = np.zeros((4, 8), bool)
    mask[:, :4] = True
    model.learn(rgb, mask)
    # Beyond the mask's rim (column 4 is the rim): 12 cells, 11 blue and 1 red.
    red, blue = 1.0 / (1.0 + 1.0 / 12), 0.0
    probe = np.array([[(200, 0, 0), (0, 0, 200), (0, 200, 0)]], np.uint8)
    assert model.likelihood(probe)[0] == pytest.approx([red, blue, 0.5], abs=1e-6)
    model.learn(np.full((4, 8, 3), (0, 0, 200), np.uint8), mask)   # now all blue
    fg_blue, bg_blue = 0.25, 0.75 * 11 / 12 + 0.25
    assert model.likelihood(probe)[0, 1] == pytest.approx(fg_blue / (fg_blue + bg_blue))


def test_trim_keeps_the_run_of_target_colours():
    mask = np.zeros((10, 30), bool)
    mask[:, 2:28] = True
    likely = np.full((10, 30), 0.9, np.float32)
    likely[:, 18:] = 0.1                # a touching region in background colours
    likely[:, 8] = 0.2                  # one weak column inside the target: kept
    trimmed = mask.copy()
    assert trim_by_colour(trimmed, likely, 1, 0.4)
    assert np.array_equal(np.flatnonzero(trimmed.any(axis=0)), np.arange(2, 18))
    assert np.array_equal(trimmed[:, 2:18], mask[:, 2:18])
    unknown = mask.copy()               # the colours tell nothing: nothing trimmed
    assert not trim_by_colour(unknown, np.full((10, 30), 0.3, np.float32), 1, 0.4)
    assert np.array_equal(unknown, mask)


def plane_scene(target_in_front: float):
    """
    Return (points, plane cells, box cells) of a table seen from 0.5 m above, pitched 40 deg.

    The box (the middle third of the view) shows a fronto-parallel patch ``target_in_front``
    (m) nearer than the table; 0: the patch is the table itself (a drawing on it).
    """
    K = Intrinsics(100.0, 100.0, 39.5, 29.5)
    v, u = np.mgrid[0:60, 0:80].astype(np.float64)
    x, y, _ = K.back_project(u, v, 1.0)
    pitch = math.radians(40.0)
    up = np.array([0.0, -math.cos(pitch), -math.sin(pitch)])   # world up in the camera frame
    z = -0.5 / (up[0] * x + up[1] * y + up[2])                 # the table: up . P = -0.5
    box = np.zeros(z.shape, bool)
    box[20:40, 27:53] = True
    z[box] = z[30, 40] - target_in_front
    points = np.stack([x * z, y * z, z], axis=2)
    return points, ~box | (target_in_front == 0), box


def labelled_first_frame(attribute: str, seed: int, size: tuple[int, int]):
    """
    Return the sequence of ``attribute``'s first frame and the object id of each of its pixels.

    The generator draws the support and the other objects into the background (no id): the
    scene it rendered is drawn again here, all of them as objects. table_top: -1 the room,
    0 the target, 1 the table, 2-4 the neighbours (left, right, behind), 5 the notebook.
    """
    from dataclasses import replace
    render, drawn = g.Renderer.render, []

    def recorded(renderer, scene):
        drawn.append((renderer, scene))
        return render(renderer, scene)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(g.Renderer, 'render', recorded)
        seq = generate_sequence(attribute, 1, seed, size=size, return_masks=True)
    renderer, scene = drawn[0]
    return seq, render(renderer, replace(scene, objects=scene.objects + scene.static,
                                         static=[]))[2]


def test_a_box_on_a_table_is_cut_off_the_table_top():
    """
    Check that the region of a box standing on a table does not spread over the table top.

    Hand-held camera looking down at 35-45 deg from 0.6 m (generated table_top, first frame,
    no growth limit): the table top around the box's base lies at its depth. With the support
    planes the region holds most of the target and, of the table, at most a tenth of the
    target's area (its contact line); a neighbour standing right behind may join it (no depth
    step between them from this view, which the rigidity decision is for). Without them (the
    control) the region spreads over the table. Measured (seeds 0-3): table pixels / target
    area 0.038, 0.017, 0.015, 0.022 with the planes, 1.53, 1.39, 1.16, 1.36 without; target
    covered 0.90, 0.82, 0.90, 0.91 (the region's area 2.06, 1.69, 2.04, 2.32 x the box's).
    """
    size = (320, 240)
    for seed in (0, 1, 2, 3):
        seq, ids = labelled_first_frame('table_top', seed, size)
        frame, truth, mask = seq.frames[0], seq.boxes[0], seq.masks[0]
        assert np.array_equal(ids == 0, mask), seed   # the same scene as the sequence's
        z = float(np.nanmedian(frame.depth[mask]))
        table, covered = [], []
        for planes in (3, 0):
            params = NO_CUT.with_overrides({'segmentation.support_planes': planes})
            s = DepthSegmenter(params).segment(frame.depth, frame.intrinsics, truth, z, 0.02,
                                               estimate_floor(frame.depth, frame.intrinsics,
                                                              params))
            assert s.plausible, (seed, planes, s.reason)
            rows, cols = np.nonzero(s.mask)
            cells = ids[s.origin[1] + rows * s.step, s.origin[0] + cols * s.step]
            grid = mask[s.origin[1] % s.step::s.step, s.origin[0] % s.step::s.step]
            table.append(np.count_nonzero(cells == 1) / np.count_nonzero(grid))
            covered.append(np.count_nonzero(cells == 0) / np.count_nonzero(grid))
        assert table[0] < 0.1 and covered[0] > 0.5, (seed, table, covered)
        assert table[1] > 0.1, (seed, table)   # without the planes the check fails


def test_support_planes_are_the_planes_around_the_box_behind_the_target():
    margin = np.full((60, 80), 0.01)
    points, table, box = plane_scene(0.1)
    removed, _ = support_planes(points, margin, ~box, box, 3, 0.1, 0.35, 0.15)
    assert np.array_equal(removed, table)     # the table, exactly; the target in front kept
    # A plane through what the box shows is its own face (a drawing on the table): kept.
    points, _, box = plane_scene(0.0)
    assert not support_planes(points, margin, ~box, box, 3, 0.1, 0.35, 0.15)[0].any()
    # None asked for.
    points, _, box = plane_scene(0.1)
    assert not support_planes(points, margin, ~box, box, 0, 0.1, 0.35, 0.15)[0].any()
    # Seen edge-on (|cos| of the normal to the ray below min_facing) it is no surface.
    assert not support_planes(points, margin, ~box, box, 3, 0.1, 0.35, 0.99)[0].any()


def test_support_planes_followed_from_a_previous_frame():
    """Followed planes give the fresh search's cells without it; a lost one is searched again."""
    margin = np.full((60, 80), 0.01)
    points, table, box = plane_scene(0.1)
    removed, planes = support_planes(points, margin, ~box, box, 3, 0.1, 0.35, 0.15)
    assert len(planes.planes) == 1   # the table, then too few cells left for another
    moved = points * np.float64(1.004)                          # the camera moved 2 mm back
    followed, again = support_planes(moved, margin, ~box, box, 3, 0.1, 0.35, 0.15, follow=planes)
    assert np.array_equal(followed, table) and len(again.planes) == 1
    normal = planes.planes[0][1]
    assert abs(float(again.planes[0][1] @ normal)) > 0.999      # refined, the same table
    # A plane that no longer holds (3 m away from anything) is searched again by RANSAC.
    gone = SupportPlanes(((planes.planes[0][0] + 3.0 * normal, normal),), True)
    searched, _ = support_planes(points, margin, ~box, box, 3, 0.1, 0.35, 0.15, follow=gone)
    assert np.array_equal(searched, removed)
    # An exhausted search with no plane: none is searched until the next re-fit.
    none = SupportPlanes((), True)
    assert not support_planes(points, margin, ~box, box, 3, 0.1, 0.35, 0.15, follow=none)[0].any()


def test_rigidity_from_the_segment_size_relative_to_the_filter_box():
    steady = Rigidity(10, 0.15)
    filter_box = (0.0, 0.0, 100.0, 80.0)
    for k in range(9):   # two frames of a segment joining a neighbour do not count
        h = 80.0 * (1.15 if k in (2, 3) else 0.9 + 0.01 * k)
        assert steady.observe((0.0, 0.0, 101.0, h), filter_box) is None
    assert steady.observe((0.0, 0.0, 99.0, 75.0), filter_box) is True
    assert steady.observe((0.0, 0.0, 300.0, 75.0), filter_box) is True   # one frame: kept
    # A lasting change (most of the last 10 segments 1.5 x wider) revokes it, for good.
    assert [steady.observe((0.0, 0.0, 150.0, 75.0), filter_box) for _ in range(7)][-1] is False
    assert steady.observe((0.0, 0.0, 99.0, 75.0), filter_box) is False
    walking = Rigidity(10, 0.15)   # a person: the width swings with the stride
    widths = 100.0 * np.exp(0.14 * np.sin(np.arange(10)))
    assert [walking.observe((0.0, 0.0, w, 80.0), filter_box) for w in widths] \
        == [None] * 9 + [False]
    entering = Rigidity(10, 0.15)   # decided at once: a range over 2 x tolerance
    assert entering.observe((0.0, 0.0, 100.0, 80.0), filter_box) is None
    assert entering.observe((0.0, 0.0, 100.0, 110.0), filter_box) is False


def test_too_little_measured_depth_gives_no_segment(alone, floor):
    """
    Check that a box mostly without depth gives no segment, a partly blank one a segment.

    Structured light leaves dark and oblique surfaces blank (the SR300 castel box: 7-25 %
    measured): the region would be the few measured pixels, not the target.
    """
    depth, K, target, truth, _ = alone
    seg = DepthSegmenter(PARAMS)
    pred = predicted(truth)
    z = float(np.nanmedian(depth[target]))
    x, y, w, h = (int(round(v)) for v in pred)
    drop = np.random.default_rng(7).random((h, w))
    for fraction, found in ((0.7, False), (0.3, True)):
        blank = depth.copy()
        blank[y:y + h, x:x + w][drop < fraction] = np.nan
        s = seg.segment(blank, K, pred, z, 0.1, floor)
        assert s.plausible == found, (fraction, s.reason)
        if found:
            assert_close(s.box, truth)
        else:
            assert 'measured depth' in s.reason and seg.blend(pred, s) == pytest.approx(pred)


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
