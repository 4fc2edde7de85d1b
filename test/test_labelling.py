# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""label_sequence: depth and flow proposals, keyframe interpolation, contact sheets."""
import cv2
from mmdff_ros.eval import labelling as L
from mmdff_ros.eval.datasets import read_groundtruth
import numpy as np
import pytest

SEEDS = (0, 1, 2)
H, W = 120, 160


def _scene(rng, n, step=None):
    """Make a wall at 3 m, a person-sized block at 1.5 m walking right, a chair at 2 m."""
    x0, y0 = int(rng.integers(5, 30)), int(rng.integers(10, 40))
    w, h = int(rng.integers(20, 30)), int(rng.integers(40, 60))
    step = step or int(rng.integers(4, 9))
    depths, truth = [], []
    for i in range(n):
        d = np.full((H, W), 3.0) + rng.normal(0, 0.01, (H, W))
        d[rng.random((H, W)) < 0.02] = 0.0   # missing depth, as a sensor has
        d[90:110, 120:150] = 2.0              # static: part of the background
        x = x0 + step * i
        d[y0:y0 + h, x:x + w] = 1.5
        depths.append(d)
        truth.append((float(x), float(y0), float(w), float(h)))
    return depths, truth


@pytest.mark.parametrize('seed', SEEDS)
def test_static_proposals_follow_the_foreground_region(seed):
    depths, truth = _scene(np.random.default_rng(seed), 6)
    boxes = L.propose(depths, truth[0], 'static', min_area=100)
    assert boxes[0] == truth[0]
    # the block stands where it was in most of these frames' medians: it is background there,
    # and what is left is only the part that moved
    assert boxes[1][2] < truth[1][2]
    # the background of a longer recording (the camera's other frames, empty) gives it whole
    bg = L.background_depth(depths + [np.full((H, W), 3.0)] * 7)
    assert L.propose(depths, truth[0], 'static', background=bg, min_area=100) == truth


@pytest.mark.parametrize('seed', SEEDS)
def test_static_proposals_report_the_target_gone_and_keep_other_foreground_out(seed):
    rng = np.random.default_rng(seed)
    depths, truth = _scene(rng, 4)
    bg = L.background_depth(depths + [np.full((H, W), 3.0)] * 5)
    gone = np.full((H, W), 3.0)
    gone[5:25, 130:150] = 1.0   # someone else, far from where the target was
    boxes = L.propose(depths + [gone], truth[0], 'static', background=bg, min_area=100,
                      max_jump=1.0)
    assert boxes[:4] == truth and boxes[4] is None


def test_background_is_the_per_pixel_median_of_valid_depths():
    a = np.array([[1.0, 0.0], [2.0, 0.0]])
    b = np.array([[3.0, 0.0], [2.0, 5.0]])
    c = np.array([[2.0, 0.0], [0.0, 7.0]])
    assert L.background_depth([a, b, c]).tolist() == [[2.0, 0.0], [2.0, 6.0]]


@pytest.mark.parametrize('seed', SEEDS)
def test_flow_proposals_move_and_scale_with_the_image(seed):
    rng = np.random.default_rng(seed)
    texture = cv2.GaussianBlur(rng.integers(0, 256, (H * 2, W * 2), dtype=np.uint8), (3, 3), 0)
    dx, dy, scale = rng.uniform(-6, 6), rng.uniform(-4, 4), rng.uniform(0.95, 1.05)
    # frame 1 = frame 0 scaled about (80, 60) and shifted: a known similarity
    m = np.array([[scale, 0, (1 - scale) * 80 + dx], [0, scale, (1 - scale) * 60 + dy]])
    first = cv2.cvtColor(texture[:H, :W], cv2.COLOR_GRAY2BGR)
    second = cv2.warpAffine(first, m, (W, H), flags=cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_REFLECT)
    box = (50.0, 35.0, 60.0, 50.0)
    zeros = [np.zeros((H, W))] * 2
    _, moved = L.propose(zeros, box, 'flow', colors=[first, second])
    cx, cy = m @ np.array([80.0, 60.0, 1.0])
    assert moved[0] + moved[2] / 2 == pytest.approx(cx, abs=0.5)
    assert moved[1] + moved[3] / 2 == pytest.approx(cy, abs=0.5)
    assert moved[2] == pytest.approx(60 * scale, rel=0.01)
    assert moved[3] == pytest.approx(50 * scale, rel=0.01)


def test_flow_without_texture_proposes_nothing():
    flat = np.full((H, W, 3), 128, np.uint8)
    assert L.propose([np.zeros((H, W))] * 2, (10, 10, 40, 40), 'flow',
                     colors=[flat, flat]) == [(10.0, 10.0, 40.0, 40.0), None]


def test_propose_rejects_bad_input():
    with pytest.raises(L.LabelError, match='unknown proposal mode'):
        L.propose([np.zeros((H, W))], (0, 0, 5, 5), 'magic')
    with pytest.raises(L.LabelError, match='colour frames'):
        L.propose([np.zeros((H, W))] * 2, (0, 0, 5, 5), 'flow')


def test_pick_prefers_overlap_then_the_nearest_centre_within_the_jump():
    prev = (10.0, 10.0, 10.0, 10.0)
    assert L.pick([(40, 10, 10, 10), (14, 12, 10, 10)], prev, 1.5) == (14, 12, 10, 10)
    assert L.pick([(50, 10, 10, 10), (30, 10, 10, 10)], prev, 1.5) == (30, 10, 10, 10)
    assert L.pick([(50, 10, 10, 10)], prev, 1.5) is None
    assert L.pick([], prev, 1.5) is None


# ----------------------------------------------------------------------------- keyframes

def test_interpolation_is_linear_between_box_keyframes():
    keys = {1: (0.0, 10.0, 20.0, 40.0), 5: (8.0, 10.0, 28.0, 36.0)}
    gt = L.interpolate(keys, 5)
    assert gt[0] == keys[1] and gt[4] == keys[5]
    assert gt[1] == pytest.approx((2.0, 10.0, 22.0, 39.0))
    assert gt[2] == pytest.approx((4.0, 10.0, 24.0, 38.0))
    assert gt[3] == pytest.approx((6.0, 10.0, 26.0, 37.0))


def test_absent_keyframes_hold_until_the_next_keyframe():
    a, b = (1.0, 2.0, 3.0, 4.0), (5.0, 6.0, 7.0, 8.0)
    assert L.interpolate({1: a, 2: None, 4: b, 6: b}, 6) == [a, None, None, b, b, b]


def test_interpolation_refuses_what_it_would_have_to_guess():
    a = (1.0, 2.0, 3.0, 4.0)
    with pytest.raises(L.LabelError, match='where the target leaves'):
        L.interpolate({1: a, 4: None}, 4)
    with pytest.raises(L.LabelError, match='first .* and last'):
        L.interpolate({1: a, 3: a}, 5)
    with pytest.raises(L.LabelError, match='first .* and last'):
        L.interpolate({2: a, 5: a}, 5)
    with pytest.raises(L.LabelError, match='no keyframes'):
        L.interpolate({}, 5)


def test_keyframes_file_round_trip_and_errors(tmp_path):
    boxes = [(1.0, 2.0, 3.0, 4.0), None, (5.5, 6.0, 7.0, 8.0)]
    path = L.write_keyframes(tmp_path / 'k.txt', boxes, 'proposals\nsecond line')
    assert path.read_text().startswith('# proposals\n# second line\n1 1.0 2.0 3.0 4.0\n')
    assert L.read_keyframes(path) == {1: boxes[0], 2: None, 3: boxes[2]}
    for text, problem in (('1 1 2 3\n', 'expected'), ('1 1 2 0 4\n', 'expected'),
                          ('1 gone\n', 'expected'), ('2 absent\n2 absent\n', 'repeated'),
                          ('0 absent\n', 'repeated or < 1')):
        (tmp_path / 'bad.txt').write_text('# comment\n' + text)
        with pytest.raises(L.LabelError, match=problem):
            L.read_keyframes(tmp_path / 'bad.txt')
    with pytest.raises(L.LabelError, match='cannot read'):
        L.read_keyframes(tmp_path / 'missing.txt')


def test_contact_sheet_grid_and_crop(tmp_path):
    images = [np.full((H, W, 3), v, np.uint8) for v in (10, 20, 30)]
    path = L.contact_sheet(images, tmp_path / 's.png', [[(10, 10, 20, 20)], [None], []],
                           ['a', 'b', 'c'], cols=2, width=80)
    sheet = cv2.imread(str(path))
    assert sheet.shape == (2 * 60, 2 * 80, 3)
    assert (sheet[-1, -1] == 0).all()   # the empty cell of the grid
    crop = cv2.imread(str(L.contact_sheet(images[:1], tmp_path / 'c.png', [[(10, 10, 20, 20)]],
                                          crop=(0, 0, 40, 30), width=160, cols=1)))
    assert crop.shape == (120, 160, 3)
    # the box's top-left corner (10, 10) lands 4x enlarged at (40, 40)
    assert tuple(crop[45, 40]) == L.GT_COLOUR and tuple(crop[45, 30]) != L.GT_COLOUR


def test_cli_propose_then_apply(tmp_path):
    depths, truth = _scene(np.random.default_rng(5), 4, step=30)  # never over itself
    folder = tmp_path / 'seq'
    (folder / 'color').mkdir(parents=True)
    (folder / 'depth').mkdir()
    for i, d in enumerate(depths, start=1):
        cv2.imwrite(str(folder / 'color' / f'{i:08d}.png'), np.zeros((H, W, 3), np.uint8))
        cv2.imwrite(str(folder / 'depth' / f'{i:08d}.png'),
                    np.round(d * 1000).astype(np.uint16))
    keys = tmp_path / 'keys.txt'
    init = ','.join(str(int(v)) for v in truth[0])
    assert L.main(['propose', str(folder), '--init', init, '--keyframes', str(keys)]) == 0
    assert (tmp_path / 'keys.png').is_file()
    got = L.read_keyframes(keys)
    assert [got[i] for i in range(1, 5)] == truth
    gt_file = tmp_path / 'groundtruth.txt'

    def apply(text):
        """Write the person's keyframes, apply them, return the status and the rows written."""
        keys.write_text(text)
        rc = L.main(['apply', str(folder), '--keyframes', str(keys), '--groundtruth',
                     str(gt_file)])
        return rc, read_groundtruth(gt_file) if rc == 0 else None

    def row(n, box):
        return f'{n} ' + ' '.join(str(v) for v in box)
    # The proposals as they are: every frame a keyframe, the truth.
    assert apply(keys.read_text()) == (0, truth)
    assert (tmp_path / 'groundtruth.png').is_file()
    # Frames 2-3 deleted: interpolated (the block moves 30 px a frame, linearly), frame n on
    # row n of the file.
    assert apply(f'{row(1, truth[0])}\n{row(4, truth[3])}\n') == (0, truth)
    # Frame 3 marked absent: absent up to the next keyframe, frame 4 the box of its own row.
    moved = (truth[3][0] + 5, truth[3][1], truth[3][2], truth[3][3])
    assert apply(f'{row(1, truth[0])}\n{row(2, truth[1])}\n3 absent\n{row(4, moved)}\n') \
        == (0, [truth[0], truth[1], None, moved])
    assert apply('1 absent\n')[0] == 2
