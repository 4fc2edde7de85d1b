# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

import cv2
from mmdff_ros.eval import generator
from mmdff_ros.eval.generator import ATTRIBUTES, generate_sequence, GeneratorError, \
    motion_blur_kernel, PEOPLE_ATTRIBUTES, sensor_depth, write_vot_rgbd
from mmdff_ros.frame import Frame
from mmdff_ros.occlusion import depth_noise_std
from mmdff_ros.params import load_params
import numpy as np
import pytest

NOISE = load_params().occlusion.noise_model     # the tracker's sigma(z), also the generator's

SIZE = (320, 240)


@pytest.fixture(scope='module')
def sequences():
    return {a: generate_sequence(a, n_frames=24, size=SIZE, return_masks=True) for a in ATTRIBUTES}


def centres(seq):
    return np.array([(b[0] + b[2] / 2, b[1] + b[3] / 2) for b in seq.boxes if b is not None])


def test_every_attribute_renders_valid_frames_and_boxes(sequences):
    for attribute, seq in sequences.items():
        assert seq.name == attribute and seq.attributes == (attribute,)
        assert len(seq.frames) == len(seq.boxes) == 24
        for frame, box in zip(seq.frames, seq.boxes):
            assert isinstance(frame, Frame) and frame.color.shape == (240, 320, 3)
            if box is not None:
                x, y, w, h = box
                assert 0 <= x and 0 <= y and x + w <= 320 and y + h <= 240 and w > 2 and h > 2
        assert seq.boxes[0] is not None, attribute  # initialisable
        steps = np.diff([f.stamp for f in seq.frames]) * generator.SCENE_FPS.get(attribute, 30)
        assert np.allclose(steps, np.round(steps)) and steps.min() == pytest.approx(1)
        if attribute != 'handheld':   # only the hand-held recording drops frames
            assert np.allclose(steps, 1)


def test_deterministic_with_the_seed():
    a = generate_sequence('translation', n_frames=3, size=SIZE)
    b = generate_sequence('translation', n_frames=3, size=SIZE)
    c = generate_sequence('translation', n_frames=3, size=SIZE, seed=1)
    assert all(np.array_equal(f.color, g.color) for f, g in zip(a.frames, b.frames))
    assert all(np.array_equal(f.depth, g.depth, equal_nan=True)
               for f, g in zip(a.frames, b.frames))
    assert a.boxes == b.boxes
    assert c.name == 'translation_seed1'
    assert not np.array_equal(a.frames[0].color, c.frames[0].color)


def test_box_is_the_tight_extent_of_the_visible_target(sequences):
    seq = sequences['translation']
    for box, mask, frac in zip(seq.boxes, seq.masks, seq.visible_fraction):
        ys, xs = np.nonzero(mask)
        assert frac > 0.95
        # Pixel i spans [i, i+1): the mask's extent, within one pixel of the exact silhouette.
        assert abs(xs.min() - box[0]) <= 1 and abs(xs.max() + 1 - (box[0] + box[2])) <= 1
        assert abs(ys.min() - box[1]) <= 1 and abs(ys.max() + 1 - (box[1] + box[3])) <= 1


def test_full_occlusion_has_a_contiguous_absent_run_and_a_nearer_occluder(sequences):
    seq = sequences['full_occlusion']
    absent = np.array([b is None for b in seq.boxes])
    idx = np.nonzero(absent)[0]
    assert 2 <= len(idx) <= 12 and np.all(np.diff(idx) == 1)
    assert not absent[:idx[0]].any() and not absent[idx[-1] + 1:].any()
    assert all(f < generator.MIN_VISIBLE_FRACTION for f in np.array(seq.visible_fraction)[idx])
    # Just before the target vanishes the occluder covers it partly, and it is nearer.
    k = idx[0] - 1
    x, y, w, h = (int(round(v)) for v in seq.boxes[k])
    region = seq.frames[k].depth[y:y + h, x:x + w]
    target_z = np.nanmedian(seq.frames[0].depth[seq.masks[0]])
    assert np.nanmin(region) < target_z - 0.5


def test_partial_occlusion_by_a_similar_distractor(sequences):
    seq = sequences['partial_occlusion']
    assert all(b is not None for b in seq.boxes)
    assert 0.2 < min(seq.visible_fraction) < 0.8
    # The distractor has the target's palette: hue histograms of the two agree.
    k = int(np.argmin(seq.visible_fraction))
    x, y, w, h = (int(round(v)) for v in seq.boxes[k])
    hsv = cv2.cvtColor(seq.frames[k].color, cv2.COLOR_RGB2HSV)
    occluded = np.zeros(seq.masks[k].shape, bool)
    occluded[y:y + h, x:x + w] = ~seq.masks[k][y:y + h, x:x + w]
    occluded &= seq.frames[k].depth < np.nanmedian(seq.frames[k].depth[seq.masks[k]]) - 0.2
    h_t = np.histogram(hsv[..., 0][seq.masks[0]], 18, (0, 180))[0] / seq.masks[0].sum()
    h_d = np.histogram(hsv[..., 0][occluded], 18, (0, 180))[0] / max(occluded.sum(), 1)
    assert occluded.sum() > 100 and np.minimum(h_t, h_d).sum() > 0.5


def test_motion_scale_illumination_camera_and_size_attributes(sequences):
    step = np.linalg.norm(np.diff(centres(sequences['fast_motion']), axis=0), axis=1)
    slow = np.linalg.norm(np.diff(centres(sequences['translation']), axis=0), axis=1)
    assert step.max() > 15 and step.max() > 4 * slow.max()  # 320 px wide: ~20 px/frame peak
    widths = [b[2] for b in sequences['scale_change'].boxes]
    assert max(widths) / min(widths) > 2.0
    brightness = [f.color.mean() for f in sequences['illumination'].frames]
    assert max(brightness) / min(brightness) > 2.5
    assert max(b[2] for b in sequences['small_target'].boxes) < 15
    # The camera pans: the static room moves in the image, unlike the static-camera sequence.

    def background_change(seq):
        change = np.abs(seq.frames[8].color.astype(int) - seq.frames[0].color.astype(int))
        return change[:60].mean()
    assert (background_change(sequences['camera_motion'])
            > 5 * background_change(sequences['translation']))


def absent_runs(seq):
    """(first, last) frame index of each run of frames with the target absent."""
    absent = np.array([b is None for b in seq.boxes] + [False])
    starts = np.nonzero(absent & ~np.r_[False, absent[:-1]])[0]
    ends = np.nonzero(absent & ~np.r_[absent[1:], False])[0]
    return list(zip(starts, ends))


def nearer_surface_over_last_box(seq, first):
    """Median depth over the last visible box before frame ``first`` minus the target's."""
    k = first - 1
    x, y, w, h = (int(round(v)) for v in seq.boxes[k])
    region = seq.frames[first].depth[y:y + h, x:x + w]
    return np.nanmedian(region) - np.nanmedian(seq.frames[k].depth[seq.masks[k]])


def test_people_cross_in_front_while_the_target_moves_on(sequences):
    seq = sequences['person_crossing']
    runs = absent_runs(seq)
    assert len(runs) == 2   # two people walk in front of it (the third passes behind)
    for first, last in runs:
        assert nearer_surface_over_last_box(seq, first) < -0.3   # hidden by something nearer
        before, after = seq.boxes[first - 1], seq.boxes[last + 1]
        assert after[0] - before[0] > 2   # the target kept moving right while hidden
    # A person is tall: the occluder's depth covers the image rows above and below the box.
    first = runs[0][0]
    x, y, w, h = (int(round(v)) for v in seq.boxes[first - 1])
    column = seq.frames[first].depth[:, x + w // 2]
    assert np.isfinite(column).mean() > 0.5 and np.nanmin(column) < 1.6


def test_handheld_shakes_blurs_drops_frames_and_has_an_invalid_depth_band(sequences):
    seq = sequences['handheld']
    steps = np.round(np.diff([f.stamp for f in seq.frames]) * 30)
    assert steps.max() >= 2                                    # frames were dropped
    band = round(40 * SIZE[0] / 640)
    assert all(np.isnan(f.depth[:, :band]).all() for f in seq.frames)
    assert all(np.isfinite(f.depth[:, band:]).mean() > 0.8 for f in seq.frames)
    # The static room jumps between frames: the camera shakes.

    def median_jump(s):   # mean colour change of the top rows between consecutive frames
        return np.median([np.abs(b.color.astype(int) - a.color.astype(int))[:60].mean()
                          for a, b in zip(s.frames, s.frames[1:])])
    # still camera: sensor noise only
    assert median_jump(seq) > 3 * median_jump(sequences['translation'])


def test_motion_blur_kernel_spreads_a_point_along_the_motion():
    assert motion_blur_kernel(0.5, 0.3) is None
    k = motion_blur_kernel(9.0, 0.0)
    assert k.sum() == pytest.approx(1.0) and k.shape == (11, 11)
    assert np.count_nonzero(k) == 10 and np.count_nonzero(k[5]) == 10   # one horizontal line
    diagonal = motion_blur_kernel(6.0, 6.0)
    ys, xs = np.nonzero(diagonal)
    assert np.array_equal(ys, xs) and xs.max() - xs.min() == 6


def test_a_look_alike_crosses_in_front_and_both_move_on(sequences):
    seq = sequences['distractor_crossing']
    runs = absent_runs(seq)
    assert len(runs) == 1
    first, last = runs[0]
    assert nearer_surface_over_last_box(seq, first) < -0.3
    assert seq.boxes[last + 1][0] > seq.boxes[first - 1][0]   # the target moved right
    # Afterwards the look-alike (nearer, at the target's rows) is left of the target.
    k = len(seq.frames) - 1
    x, y, w, h = (int(round(v)) for v in seq.boxes[k])
    left = seq.frames[k].depth[y + h // 4:y + 3 * h // 4, :x]
    target_z = np.nanmedian(seq.frames[k].depth[seq.masks[k]])
    assert (np.abs(left - (target_z - 0.55)) < 0.1).sum() > 200


def test_out_of_view_the_target_leaves_the_image_unoccluded(sequences):
    seq = sequences['out_of_view']
    runs = absent_runs(seq)
    assert len(runs) == 1
    first, last = runs[0]
    # It leaves at an image edge (not behind something) and comes back in at the same edge.
    before, after = seq.boxes[first - 1], seq.boxes[last + 1]
    assert before[0] + before[2] > SIZE[0] - 2 or before[0] < 2
    assert (after[0] + after[2] > SIZE[0] - 2) == (before[0] + before[2] > SIZE[0] - 2)
    assert all(seq.masks[i].sum() < 0.1 * seq.masks[0].sum() for i in range(first, last + 1))


def test_kinect_like_depth():
    z = np.full((200, 200), 1.0, np.float32)
    z[:, 100:] = 3.0
    d = sensor_depth(z, np.random.default_rng(0), NOISE)
    assert np.allclose(d[np.isfinite(d)] * 1000, np.round(d[np.isfinite(d)] * 1000), atol=1e-3)
    near, far = d[:, 10:90], d[:, 115:190]
    sigma_near, sigma_far = depth_noise_std(np.array([1.0, 3.0]), NOISE)
    assert np.nanstd(near) == pytest.approx(sigma_near, rel=0.15)
    assert np.nanstd(far) == pytest.approx(sigma_far, rel=0.15)
    assert np.isnan(d[:, 98:102]).mean() > 0.5          # hole at the depth edge
    shadowed = sensor_depth(z[:, ::-1].copy(), np.random.default_rng(0), NOISE)  # near right
    assert np.isnan(shadowed[:, 94:100]).mean() > 0.9     # projector shadow left of it
    assert np.isnan(near).mean() < 0.02
    out = sensor_depth(np.array([[0.2, 2.0, 9.0]] * 3, np.float32), np.random.default_rng(0),
                       NOISE)
    assert np.isnan(out[1, 0]) and np.isnan(out[1, 2])  # too near / too far


def test_depth_noise_comes_from_the_parameters():
    """
    The generator's sigma(z) is the parameters' occlusion.noise_model.

    3x the coefficients, 3x the noise on a flat wall.
    """
    loud = load_params({'occlusion.noise_model': [3 * c for c in NOISE]})
    quiet = generate_sequence('translation', n_frames=1, size=(160, 120))
    noisy = generate_sequence('translation', n_frames=1, size=(160, 120), params=loud)
    same = generate_sequence('translation', n_frames=1, size=(160, 120), params=load_params())
    assert np.array_equal(quiet.frames[0].depth, same.frames[0].depth, equal_nan=True)
    wall = (slice(10, 30), slice(60, 100))            # back wall, above the target

    def roughness(seq):
        d = seq.frames[0].depth[wall].astype(np.float64)
        return np.nanstd(np.diff(d, axis=1))          # pixel-to-pixel: noise, not the slope
    assert roughness(noisy) == pytest.approx(3 * roughness(quiet), rel=0.2)


def test_bad_arguments():
    with pytest.raises(GeneratorError, match='unknown attribute'):
        generate_sequence('teleport')
    with pytest.raises(GeneratorError, match='n_frames'):
        generate_sequence('translation', n_frames=0)


def test_write_vot_rgbd_and_cli(tmp_path):
    seq = generate_sequence('full_occlusion', n_frames=24, size=SIZE)
    folder = write_vot_rgbd(seq, tmp_path / 'seq')
    depth = cv2.imread(str(folder / 'depth' / '00000001.png'), cv2.IMREAD_UNCHANGED)
    assert depth.dtype == np.uint16
    expected = np.nan_to_num(seq.frames[0].depth * 1000, nan=0).round()
    assert np.array_equal(depth, expected.astype(np.uint16))
    colour = cv2.imread(str(folder / 'color' / '00000024.png'))[..., ::-1]
    assert np.array_equal(colour, seq.frames[-1].color)
    lines = (folder / 'groundtruth.txt').read_text().split()
    assert len(lines) == 24 and sum(line == 'nan,nan,nan,nan' for line in lines) == \
        sum(b is None for b in seq.boxes)
    fx, fy, cx, cy = map(float, (folder / 'intrinsics.txt').read_text().split())
    assert fx == seq.frames[0].intrinsics.fx and cy == seq.frames[0].intrinsics.cy
    generator.main(['--output', str(tmp_path / 'set'), '--attributes', 'small_target',
                    '--frames', '2', '--size', '160x120'])
    assert len(list((tmp_path / 'set' / 'small_target' / 'color').glob('*.png'))) == 2


def inside(box, margin=1):
    """Tell whether the box does not touch the image border."""
    x, y, w, h = box
    return x >= margin and y >= margin and x + w <= SIZE[0] - margin and y + h <= SIZE[1] - margin


def test_people_scenes_come_at_15_to_20_fps_from_a_high_tilted_camera(sequences):
    for attribute in PEOPLE_ATTRIBUTES:
        seq = sequences[attribute]
        steps = np.diff([f.stamp for f in seq.frames])
        assert 1 / 20 - 1e-9 <= steps.min() and steps.max() <= 1 / 15 + 1e-9
        assert np.allclose(steps, steps[0])
        # Floor and back wall in depth: valid depth from the bottom rows (floor, camera z
        # ~2.7 m) up to the top rows (the back wall, farther).
        depth = seq.frames[-1].depth
        bottom = np.nanmedian(depth[-5:])
        assert 2.2 < bottom < 3.2 and np.nanmedian(depth[:5]) > bottom + 0.4
        # The person is tall and thin in the image while fully in view.
        full = [b for b in seq.boxes if b is not None and inside(b)]
        assert full and all(b[3] > 1.3 * b[2] for b in full)


def test_person_walks_in_at_the_bottom_edge_grows_into_view_and_leaves_at_a_corner(sequences):
    seq = sequences['person_walk_in']
    x, y, w, h = seq.boxes[0]
    assert y + h == SIZE[1] and y > SIZE[1] / 2          # head and shoulders at the bottom edge
    heights = [b[3] for b in seq.boxes if b is not None]
    assert h < 0.6 * max(heights)
    assert seq.boxes[3][3] > 1.3 * h                     # the target grows into view
    runs = absent_runs(seq)
    assert runs and runs[-1][1] == len(seq.boxes) - 1    # gone at the end ...
    last = seq.boxes[runs[-1][0] - 1]                    # ... through the bottom-left corner
    assert last[0] == 0 and last[1] + last[3] == SIZE[1]
    # It crosses people at other depths: partly hidden by a nearer one while in view.

    def nearer_inside_box(k):
        x, y, w, h = (int(v) for v in seq.boxes[k])
        region = seq.frames[k].depth[y:y + h, x:x + w][~seq.masks[k][y:y + h, x:x + w]]
        target_z = np.nanmedian(seq.frames[k].depth[seq.masks[k]])
        with np.errstate(invalid='ignore'):
            return np.count_nonzero(region < target_z - 0.3) / (w * h)
    assert max(nearer_inside_box(k) for k, b in enumerate(seq.boxes) if b is not None) > 0.05


def test_person_turning_changes_the_aspect_ratio_2x(sequences):
    seq = sequences['person_turning']
    aspect = [b[2] / b[3] for b in seq.boxes if b is not None and inside(b)]
    assert len(aspect) > len(seq.boxes) // 2 and max(aspect) / min(aspect) > 1.8


def test_people_touch_at_equal_depth(sequences):
    """
    Some frames show another person touching the target at its depth.

    The pixels right around the target's mask (upper body rows) are at the target's depth, not
    background.
    """
    seq = sequences['people_touching']
    touching = []
    for frame, box, mask in zip(seq.frames, seq.boxes, seq.masks):
        if box is None:
            touching.append(0)
            continue
        ring = cv2.dilate(mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool) & ~mask
        x, y, w, h = (int(v) for v in box)
        ring[y + int(0.6 * h):] = False                  # not the floor around the feet
        target_z = np.nanmedian(frame.depth[mask])
        with np.errstate(invalid='ignore'):
            touching.append(np.count_nonzero(ring & (np.abs(frame.depth - target_z) < 0.15)))
    touching = np.array(touching)
    assert (touching > 40).sum() >= 3
    # ... and not all the time: at first the target walks alone.
    assert touching[0] < 10


def _ring(mask, width=6):
    """Pixels within ``width`` px outside the mask (the target's immediate background)."""
    grown = cv2.dilate(mask.astype(np.uint8), np.ones((2 * width + 1,) * 2, np.uint8)) > 0
    return grown & ~mask


def test_colour_weak_scenes(sequences, monkeypatch):
    """
    Colour is weak in dim_light, camouflage and motion_blur.

    dim_light is dark and noisy; the camouflaged target matches its background in colour but
    not in depth; motion_blur smears the target (no sharp edges) while the camera stands still:
    against the same scene rendered with a single exposure sample, not another scene (the
    textures of two scenes differ by more than the blur does).
    """
    k = 12
    bright = sequences['translation'].frames[k].color.astype(float)
    dim = sequences['dim_light'].frames[k].color.astype(float)
    assert dim.mean() < 0.2 * bright.mean()
    frame, mask = sequences['camouflage'].frames[k], sequences['camouflage'].masks[k]
    ring = _ring(mask)
    colour_gap = np.abs(frame.color[mask].mean(0) - frame.color[ring].mean(0)).max()
    plain = sequences['translation']
    plain_gap = np.abs(plain.frames[k].color[plain.masks[k]].mean(0)
                       - plain.frames[k].color[_ring(plain.masks[k])].mean(0)).max()
    assert colour_gap < 0.5 * plain_gap
    depth_gap = np.nanmedian(frame.depth[ring]) - np.nanmedian(frame.depth[mask])
    assert depth_gap > 0.3      # m: the backdrop stands behind the target

    def edge_energy(seq):
        grey = [cv2.cvtColor(f.color, cv2.COLOR_RGB2GRAY).astype(float) for f in seq.frames]
        return np.mean([np.abs(np.diff(g, axis=1))[m[:, 1:]].mean()
                        for g, m in zip(grey, seq.masks)])
    monkeypatch.setattr(generator.sequence, 'OBJECT_BLUR_STEPS', 1)   # no exposure averaging
    sharp = generate_sequence('motion_blur', n_frames=24, size=SIZE, return_masks=True)
    # measured 0.69-0.77 over seeds 0-2; without the averaging it is exactly 1
    assert edge_energy(sequences['motion_blur']) < 0.85 * edge_energy(sharp)
