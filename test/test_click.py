# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""Click to track: the depth segment under a point (mmdff_ros.click), and ~/init_point in rclpy."""
import math

from geometry_msgs.msg import Point, PointStamped
from mmdff_ros.click import box_at_point, depth_at
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.frame import Frame, InputError
from mmdff_ros.params import load_params
import numpy as np
import pytest
from test_node import Harness, iou, polygon_box, RELIABLE, WAIT

PARAMS = load_params()
SIZE = (320, 240)


def _centre(box):
    x, y, w, h = box
    return x + w / 2 - 0.5, y + h / 2 - 0.5   # pixel-centre coordinates of the box centre


@pytest.fixture(scope='module')
def scenes():
    return {a: generate_sequence(a, n_frames=10, size=SIZE)
            for a in ('translation', 'scale_change', 'full_occlusion')}


def test_depth_at_is_the_median_of_the_valid_window():
    depth = np.full((20, 20), np.nan, np.float32)
    depth[8:13, 8:13] = [[1.0, 2.0, 3.0, 4.0, 5.0]] * 5
    assert depth_at(depth, 10, 10) == 3.0
    depth[8:13, 8:13] = np.nan
    assert math.isnan(depth_at(depth, 10, 10))


@pytest.mark.parametrize('attribute', ['translation', 'scale_change', 'full_occlusion'])
def test_a_click_on_the_target_gives_its_box(scenes, attribute):
    seq = scenes[attribute]
    for i in (0, 2):  # full_occlusion hides the target in the middle
        gt = seq.boxes[i]
        box, how = box_at_point(seq.frames[i], *_centre(gt), PARAMS)
        assert iou(box, gt) >= 0.7, (attribute, i, box, gt, how)
        assert 'depth segment at' in how


def test_a_click_off_centre_on_the_target_gives_the_same_box(scenes):
    seq = scenes['translation']
    x, y, w, h = gt = seq.boxes[0]
    box, _ = box_at_point(seq.frames[0], x + 0.25 * w, y + 0.7 * h, PARAMS)
    assert iou(box, gt) >= 0.7


def test_points_without_a_usable_segment_are_refused_with_the_reason(scenes):
    frame = scenes['translation'].frames[0]
    gt = scenes['translation'].boxes[0]
    u, v = _centre(gt)
    holed = frame.depth.copy()
    holed[int(v) - 4:int(v) + 5, int(u) - 4:int(u) + 5] = np.nan
    with pytest.raises(InputError, match='no valid depth'):
        box_at_point(Frame(frame.color, holed, frame.intrinsics), u, v, PARAMS)
    with pytest.raises(InputError, match='outside the 320x240 image'):
        box_at_point(frame, 320.0, 10.0, PARAMS)
    with pytest.raises(InputError, match='not finite'):
        box_at_point(frame, math.nan, 10.0, PARAMS)
    # the back wall above the target: a segment far larger than the target
    small = PARAMS.with_overrides({'click.max_area_fraction': 0.1})
    with pytest.raises(InputError, match='more than click.max_area_fraction 0.1 of the 320x240'):
        box_at_point(frame, 20.0, 20.0, small)


def test_a_segment_over_half_the_image_is_refused_by_default():
    """
    Check that the default refuses a box over half the image, saying why.

    table_top seed 2 (issue 31): before the continuity test the click at the centre of the
    object ran over the table into a 320 x 190 box of the 320 x 240 image, which the former
    400 px side limit let through; without the continuity test it still does.
    """
    seq = generate_sequence('table_top', n_frames=1, seed=2, size=SIZE)
    leaking = PARAMS.with_overrides({'click.jump_noise_factor': 1e4})
    with pytest.raises(InputError, match=r'more than click.max_area_fraction 0.5 .*a wall'):
        box_at_point(seq.frames[0], *_centre(seq.boxes[0]), leaking)
    loose = leaking.with_overrides({'click.max_area_fraction': 1.0})   # the control: no limit
    box, _ = box_at_point(seq.frames[0], *_centre(seq.boxes[0]), loose)
    assert box[2] * box[3] > 0.5 * SIZE[0] * SIZE[1]


def test_a_small_segment_is_grown_to_min_size(scenes):
    seq = scenes['translation']
    params = PARAMS.with_overrides({'click.min_size': 60})
    box, _ = box_at_point(seq.frames[0], *_centre(seq.boxes[0]), params)
    assert box[2] >= 60 and box[3] >= 60


# ---------------------------------------------------------------------- through rclpy

RQT_TOPIC = '/camera/color/image_raw_mouse_left'  # rqt_image_view: <image topic>_mouse_left


class ClickHarness(Harness):

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.infos = []
        info = self.node.controller.info
        self.node.controller.info = lambda line: (self.infos.append(line), info(line))
        self.pub_point = self.driver.create_publisher(PointStamped, '/tracker/init_point',
                                                      RELIABLE)
        self.pub_rqt = self.driver.create_publisher(Point, RQT_TOPIC, RELIABLE)
        assert self.spin_until(lambda: self.pub_point.get_subscription_count() > 0
                               and self.pub_rqt.get_subscription_count() > 0, WAIT)
        self.wait_connected()

    def click(self, u, v, stamped=True):
        if stamped:
            msg = PointStamped()
            msg.point.x, msg.point.y = float(u), float(v)
            publish = lambda: self.pub_point.publish(msg)  # noqa: E731
        else:
            publish = lambda: self.pub_rqt.publish(Point(x=float(u), y=float(v)))  # noqa: E731
        self.handled('init_point', publish)


@pytest.fixture
def clicks(ros_context, ros_executor, spin_until):
    return ClickHarness(ros_context, ros_executor, spin_until,
                        **{'click.point_topic': RQT_TOPIC})


@pytest.mark.parametrize('stamped', [True, False], ids=['init_point', 'rqt_image_view'])
def test_a_click_starts_tracking_on_the_box_under_it(clicks, scenes, stamped):
    h, seq = clicks, scenes['translation']
    h.click(*_centre(seq.boxes[0]), stamped=stamped)
    stamp = h.send(seq.frames[0])
    box = polygon_box(h.bbox_for(stamp))
    assert iou(box, seq.boxes[0]) >= 0.7, box
    topic = '~/init_point' if stamped else RQT_TOPIC
    assert any(line.startswith(f'{topic}: point (') and 'depth segment at' in line
               for line in h.infos), h.infos


def test_a_click_on_invalid_depth_is_refused_and_the_node_runs_on(clicks, scenes):
    h = clicks
    frame = scenes['translation'].frames[0]
    holed = frame.depth.copy()
    holed[:40, :40] = np.nan
    h.click(20, 20)
    stamp = h.send(Frame(frame.color, holed, frame.intrinsics))
    assert polygon_box(h.bbox_for(stamp)) is None  # still no target
    assert any(line.startswith('~/init_point: no valid depth at (20, 20)')
               for line in h.logs)
    h.click(*_centre(scenes['translation'].boxes[0]))  # a good click after it still works
    stamp = h.send(frame)
    assert iou(polygon_box(h.bbox_for(stamp)), scenes['translation'].boxes[0]) >= 0.7


def _curved(shape: str, seed: int):
    """
    Render a 55 px dome (sphere cap) or upright cylinder before a wall at 3.8 m; its box.

    Depth 2.38 m at the centre, 2.47 m at the rim (issue 31's dome), the noise model's noise.
    """
    from mmdff_ros.frame import Intrinsics
    from mmdff_ros.occlusion.depth import depth_noise_std
    rng = np.random.default_rng(seed)
    w, h = SIZE
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    du, dv = (u - 160) / 27.5, (v - 120) / 27.5
    if shape == 'sphere':
        inside = du ** 2 + dv ** 2 <= 1.0
        t = np.sqrt(np.clip(1.0 - du ** 2 - dv ** 2, 0, 1))
    else:
        inside = (np.abs(du) <= 1.0) & (np.abs(dv) <= 1.2)
        t = np.sqrt(np.clip(1.0 - du ** 2, 0, 1))
    z = np.where(inside, 2.47 - 0.09 * t, 3.8)
    z = z + rng.normal(size=z.shape) * depth_noise_std(z, PARAMS.occlusion.noise_model)
    rows, cols = np.flatnonzero(inside.any(1)), np.flatnonzero(inside.any(0))
    box = (float(cols[0]), float(rows[0]), float(cols[-1] - cols[0] + 1),
           float(rows[-1] - rows[0] + 1))
    colour = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    return Frame(colour, z.astype(np.float32), Intrinsics(275.0, 275.0, 159.5, 119.5)), box


@pytest.mark.parametrize('shape', ['sphere', 'cylinder'])
def test_a_click_on_a_curved_object_gets_the_whole_object(shape):
    """The region follows the surface's depth continuity to the rim (seeds: the noise)."""
    for seed in range(4):
        frame, gt = _curved(shape, seed)
        box, _ = box_at_point(frame, *_centre(gt), PARAMS)
        assert iou(box, gt) >= 0.7, (shape, seed, box, gt)


@pytest.mark.parametrize('scene', ['table_top', 'shelf'])
def test_a_click_on_an_object_among_others_on_a_support_gets_that_object(scene):
    """
    Check the cluttered scenes: an object on a table among others, on a shelf (seeds 0-3).

    Before issue 31 the region ran over the table behind the object (its step is a few cm,
    under the 0.2 m floor of segmentation.jump_min): IoU 0.17 / 0.31 / 0.07 / 0.22 on table_top,
    0.52-0.71 on shelf. The control: without the continuity test (a factor no step reaches)
    the table_top region runs over again.
    """
    loose = PARAMS.with_overrides({'click.jump_noise_factor': 1e4,
                                   'click.max_area_fraction': 1.0})
    for seed in range(4):
        seq = generate_sequence(scene, n_frames=1, seed=seed, size=SIZE)
        frame, gt = seq.frames[0], seq.boxes[0]
        box, _ = box_at_point(frame, *_centre(gt), PARAMS)
        assert iou(box, gt) >= 0.7, (scene, seed, box, gt)
        if scene == 'table_top':
            assert iou(box_at_point(frame, *_centre(gt), loose)[0], gt) < 0.5


def test_a_click_on_a_person_gets_the_whole_person():
    """
    A person is no single depth-continuous surface: the segment is a part, the box the person's.

    Generated person_walk_in (640 x 480, the detector's working size), seeds 0-3, a click at the
    true box's centre. The control: without the people detector's box (click.person_part an
    empty range) the segment alone falls short of 0.7 on some seed.
    """
    alone = PARAMS.with_overrides({'click.person_part': [0.0, 0.0]})
    without = []
    for seed in range(4):
        seq = generate_sequence('person_walk_in', n_frames=1, seed=seed, size=(640, 480))
        frame, gt = seq.frames[0], seq.boxes[0]
        box, how = box_at_point(frame, *_centre(gt), PARAMS)
        assert iou(box, gt) >= 0.7 and 'person' in how, (seed, box, gt)
        without.append(iou(box_at_point(frame, *_centre(gt), alone)[0], gt))
    assert min(without) < 0.7, without
