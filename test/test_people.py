# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The people detector (mmdff_ros.people) on analytic scenes and the generated people scenes.

An analytic scene: a floor plane seen by a camera at 1.2-2.5 m pitched down, with upright
cylinders (a body 0.44 m wide to the shoulders, a head 0.2 m wide on it) and boxes standing on
it, ray-cast exactly; the expected box of each is the extent of its pixels.
"""
from dataclasses import replace
import math

from mmdff_ros.controller import TrackingController
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.eval.metrics import iou
from mmdff_ros.eval.people_score import Counts, feet_in_view, match_frame, score_recording
from mmdff_ros.frame import Frame, IDLE, Intrinsics, LOST, TRACKING, TrackResult
from mmdff_ros.params import load_params, ParamError
from mmdff_ros.people import PeopleDetector, PeopleSource
from mmdff_ros.people.clusters import cluster_labels, make_grid
from mmdff_ros.people.ground import above_floor
from mmdff_ros.segmentation import estimate_floor
import numpy as np
import pytest

W, H = 640, 480
K = Intrinsics(525.0, 525.0, 319.5, 239.5)


def person(x, z, height=1.75):
    """Return a person as two cylinders (centre x, z, radius, y0, y1): body and head."""
    return [(x, z, 0.22, 0.0, height - 0.28), (x, z, 0.10, height - 0.28, height)]


def _cylinder_t(origin, d, cyl):
    """Ray parameter of the first hit of each ray on a capped vertical cylinder (inf: none)."""
    x, z, r, y0, y1 = cyl
    ox, oz = origin[0] - x, origin[2] - z
    a = d[..., 0] ** 2 + d[..., 2] ** 2
    b = 2 * (ox * d[..., 0] + oz * d[..., 2])
    c = ox ** 2 + oz ** 2 - r ** 2
    disc = b * b - 4 * a * c
    with np.errstate(invalid='ignore', divide='ignore'):
        t_side = (-b - np.sqrt(disc)) / (2 * a)
        y = origin[1] + t_side * d[..., 1]
        t_side = np.where((disc >= 0) & (t_side > 0) & (y >= y0) & (y <= y1), t_side, np.inf)
        t_cap = (y1 - origin[1]) / d[..., 1]
        px, pz = ox + t_cap * d[..., 0], oz + t_cap * d[..., 2]
        t_cap = np.where((t_cap > 0) & (px ** 2 + pz ** 2 <= r ** 2), t_cap, np.inf)
    return np.minimum(t_side, t_cap)


def _box_t(origin, d, box):
    """Slab-method hit of each ray on an axis-aligned box (x0, x1, y0, y1, z0, z1)."""
    lo, hi = np.array(box[0::2]), np.array(box[1::2])
    with np.errstate(divide='ignore', invalid='ignore'):
        t1, t2 = (lo - origin) / d, (hi - origin) / d
    t_near = np.nanmax(np.minimum(t1, t2), axis=-1)
    t_far = np.nanmin(np.maximum(t1, t2), axis=-1)
    return np.where((t_near <= t_far) & (t_near > 0), t_near, np.inf)


def render(cam_height, pitch_deg, people=(), boxes=(), wall=7.0, roll_deg=0.0):
    """
    Ray-cast the scene; return (Frame, {object index: expected box}).

    World: y up, floor y = 0, a back wall at z = ``wall`` (a room; None: open space), camera at
    (0, cam_height, 0) looking along +z, pitched down, rolled about its axis by ``roll_deg``
    (a hand-held camera). Objects: people (lists of cylinders) first, then boxes, indexed in
    that order.
    """
    p, r = math.radians(pitch_deg), math.radians(roll_deg)
    y_cam = np.array([0.0, -math.cos(p), -math.sin(p)])   # image down
    z_cam = np.array([0.0, -math.sin(p), math.cos(p)])    # optical axis
    x_cam = np.cross(y_cam, z_cam)
    x_cam, y_cam = (math.cos(r) * x_cam + math.sin(r) * y_cam,
                    -math.sin(r) * x_cam + math.cos(r) * y_cam)
    rot = np.stack([x_cam, y_cam, z_cam], axis=1)   # camera -> world
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    rays = np.stack([(u - K.cx) / K.fx, (v - K.cy) / K.fy, np.ones_like(u, float)], -1)
    d = rays @ rot.T                      # per pixel: world direction of a ray with z_cam = 1
    origin = np.array([0.0, cam_height, 0.0])
    with np.errstate(divide='ignore'):
        floor_t = np.where(d[..., 1] < 0, -cam_height / d[..., 1], np.inf)
    hits = [floor_t] + ([_box_t(origin, d, (-20, 20, 0, 20, wall, wall + 0.2))] if wall else [])
    first = len(hits)
    for parts in people:
        hits.append(np.min([_cylinder_t(origin, d, c) for c in parts], axis=0))
    hits += [_box_t(origin, d, b) for b in boxes]
    t = np.stack(hits)
    owner = np.argmin(t, axis=0)
    depth = np.min(t, axis=0)             # rays have z_cam = 1: t is the camera depth
    depth = np.where(np.isfinite(depth) & (depth < 8.0), depth, np.nan).astype(np.float32)
    expected = {}
    for k in range(first, len(hits)):
        ys, xs = np.nonzero(owner == k)
        if len(xs):
            x0, y0 = float(xs.min()), float(ys.min())
            expected[k - first] = (x0, y0, float(xs.max() + 1 - x0), float(ys.max() + 1 - y0))
    shade = (np.nan_to_num(depth) * 30).clip(0, 255).astype(np.uint8)
    color = np.repeat(shade[..., None], 3, axis=2)
    return Frame(color, depth, K), expected


def detect(frame, **overrides):
    return PeopleDetector(load_params(overrides)).detect(frame)


def _confident(found):
    return [p for p in found if p.score >= load_params().detector.min_score]


@pytest.mark.parametrize('cam_height, pitch, z', [(1.2, 10.0, 3.6), (1.8, 20.0, 3.6),
                                                  (2.5, 35.0, 3.2)])
def test_a_person_standing_on_the_floor_is_found_with_its_projected_box(cam_height, pitch, z):
    frame, expected = render(cam_height, pitch, people=[person(0.4, z)])
    found = _confident(detect(frame))
    assert len(found) == 1
    assert iou(found[0].box, expected[0]) >= 0.7, (found[0].box, expected[0])
    assert found[0].height == pytest.approx(1.75, abs=0.08)


def test_two_touching_people_are_separated_by_their_heads():
    """Shoulder to shoulder (heads 0.4 m apart): one cluster on the floor, two heads, 2 people."""
    frame, expected = render(2.2, 25.0, people=[person(-0.2, 3.6), person(0.2, 3.6, 1.65)])
    params = load_params()
    floor = estimate_floor(frame.depth, frame.intrinsics, params)
    pts = above_floor(frame.depth, K, floor, 160, 0.03, params.occlusion.noise_model)
    _, labels = cluster_labels(make_grid(pts.ground, 0.06))
    near = (pts.height > 1.0) & (pts.ground[:, 1] < 5.0)   # not the back wall
    assert len(np.unique(labels[near])) == 1   # the clustering alone joins them
    found = _confident(detect(frame))
    assert len(found) == 2
    for k in (0, 1):
        assert max(iou(p.box, expected[k]) for p in found) >= 0.7


def test_a_table_and_an_empty_floor_give_no_person():
    table = (-0.6, 0.6, 0.0, 0.75, 2.6, 3.4)         # 1.2 x 0.8 m, 0.75 m high
    cabinet = (1.0, 1.6, 0.0, 1.2, 3.5, 3.9)         # person-high, but as wide at the top
    frame, _ = render(2.0, 25.0, boxes=[table, cabinet])
    assert _confident(detect(frame)) == []
    frame, _ = render(2.0, 30.0)
    assert detect(frame) == []


def test_a_person_behind_a_table_is_found_and_the_table_is_not():
    table = (-0.6, 0.6, 0.0, 0.75, 2.2, 2.8)
    frame, expected = render(2.0, 25.0, people=[person(0.0, 3.3)], boxes=[table])
    found = _confident(detect(frame))
    assert len(found) == 1
    assert iou(found[0].box, expected[0]) >= 0.6   # the box goes down to the hidden feet


def test_the_height_and_width_limits_are_configurable():
    frame, _ = render(2.0, 25.0, people=[person(0.0, 3.5, 1.2)])   # a child
    assert len(_confident(detect(frame))) == 1
    assert detect(frame, **{'people.height': [1.3, 2.3]}) == []     # PCL's adult range
    frame, _ = render(2.0, 25.0, people=[person(0.0, 3.5)])
    assert detect(frame, **{'people.width': [0.6, 1.0]}) == []


@pytest.mark.parametrize('z, x', [(2.6, 0.0), (2.7, -0.5), (2.8, 0.4)])
def test_a_person_whose_head_the_top_of_the_view_cuts_is_found(z, x):
    """
    A camera 1.5 m high pitched 20 deg down cuts a 1.75 m person 2.6-2.8 m away at 1.70 m.

    The back wall, which the view cuts at 2.05 m (or 1.82 m, 4 m away), is no person: it goes
    on at the same depth beside any piece a head takes.
    """
    for wall in (7.0, 4.0):
        frame, expected = render(1.5, 20.0, people=[person(x, z)], wall=wall)
        assert expected[0][1] == 0.0                     # the head touches the image top
        found = _confident(detect(frame))
        assert len(found) == 1, (wall, found)
        assert iou(found[0].box, expected[0]) >= 0.7, (found[0].box, expected[0])


@pytest.mark.parametrize('wall, pitch, roll', [(3.0, 20.0, 0.0), (5.0, 25.0, 0.0),
                                               (4.0, 20.0, 8.0), (5.0, 25.0, -6.0)])
def test_a_wall_the_view_cuts_is_no_person(wall, pitch, roll):
    """
    A bare wall 3-5 m away, cut by the top of the view at 1.46-1.74 m.

    Its pieces are cut heads on the floor, and a piece can look narrower at its top than below
    (5 m, 25 deg: score 0.5 without the side test); but the wall goes on beside each piece.
    """
    frame, _ = render(1.5, pitch, wall=wall, roll_deg=roll)
    assert _confident(detect(frame)) == []


@pytest.mark.parametrize('z, x', [(2.6, 0.0), (2.7, -0.5), (2.8, 0.4)])
def test_a_pillar_or_a_hanging_coat_the_view_cuts_is_no_person(z, x):
    """
    Cut by the top of the view and standing out at its sides, but no person's shape.

    A pillar is as wide at the top; a coat on a hook (a person's shape from 0.8 m up, nothing
    under it: score 1.0 without the test) does not stand on the floor.
    """
    pillar = (x - 0.2, x + 0.2, 0.0, 2.5, z, z + 0.3)
    frame, expected = render(1.5, 20.0, boxes=[pillar], wall=4.0)
    assert expected[0][1] == 0.0
    assert _confident(detect(frame)) == []
    coat = [(x, z, 0.22, 0.8, 1.47), (x, z, 0.10, 1.47, 1.75)]
    frame, expected = render(1.5, 20.0, people=[coat])
    assert expected[0][1] == 0.0
    assert _confident(detect(frame)) == []


def test_no_floor_in_view_and_bad_depth_give_no_person():
    frame, _ = render(1.5, -20.0, people=[person(0.0, 3.5)])   # looking up: no floor
    assert detect(frame) == []
    empty = Frame(np.zeros((H, W, 3), np.uint8), np.full((H, W), np.nan, np.float32), K)
    assert detect(empty) == []


def _target_recall(attribute, n, seed=0):
    """Recall of the generated target (feet in view) at IoU 0.5, and its IoUs."""
    seq = generate_sequence(attribute, n, seed=seed)
    detector = PeopleDetector()
    counts = Counts()
    for frame, box in zip(seq.frames, seq.boxes):
        found = [p.box for p in _confident(detector.detect(frame))]
        if box is not None and feet_in_view(box, frame.height):
            hit = match_frame(found, [box], [True])
            counts.tp, counts.fn = counts.tp + hit.tp, counts.fn + hit.fn
            counts.ious += hit.ious
    return counts


@pytest.mark.parametrize('attribute', ['person_walk_in', 'people_near_camera'])
def test_the_generated_target_with_feet_in_view_is_found(attribute):
    """
    Check the generated target's recall (feet in view) at IoU 0.5 and its median IoU.

    people_touching is left out: its two people stand chest to chest, heads 0.23 m apart, one
    candidate (docs/benchmark.md, "People detector").
    """
    counts = _target_recall(attribute, 16)
    assert counts.tp + counts.fn >= 5
    assert counts.recall >= 0.8, (counts.tp, counts.fn)
    assert np.median(counts.ious) >= 0.7


def test_match_frame_counts_hits_misses_false_and_cut_off_people():
    person_box, cut_off = (100, 100, 50, 200), (300, 300, 50, 180)   # the second ends at 480
    people = [person_box, cut_off]
    counted = [feet_in_view(p, 480) for p in people]
    assert counted == [True, False]
    counts = match_frame([(102, 100, 50, 200), (301, 300, 50, 180), (500, 0, 20, 20),
                          (101, 101, 50, 200)], people, counted)
    assert (counts.tp, counts.fp, counts.fn) == (1, 2, 0)    # a stray box and a duplicate
    assert match_frame([], people, counted).fn == 1


def test_score_recording_counts_each_sequence_on_its_rows_with_every_person_in_them():
    """Two people labelled in two sequences of one recording; false boxes count where all are."""
    a, b = (100, 100, 50, 200), (300, 100, 50, 200)
    labels = {1: {'s1': (a, True)},                          # s2's person not labelled yet
              2: {'s1': (a, True), 's2': (b, True)},
              3: {'s1': (None, False), 's2': (b, False)}}    # s1 absent, s2 cut off
    stray = (500, 0, 30, 30)
    detected = {1: [a, stray], 2: [b, stray], 3: [b]}
    counts = score_recording(labels, detected, complete={2, 3})
    s1, s2 = counts['s1'], counts['s2']
    # s1: row 1 a found (its stray box uncounted), row 2 b found but a missed, stray false
    assert (s1.tp, s1.fn, s1.fp) == (2, 1, 1)
    # s2: rows 2 and 3; row 3's box on a person cut off is neither a hit nor false
    assert (s2.tp, s2.fn, s2.fp) == (1, 1, 1)
    assert score_recording(labels, detected, complete={1, 2})['s1'].fp == 2


def _source(**overrides):
    return PeopleSource(load_params({'detector.source': 'people', **overrides}))


def test_the_source_runs_the_detector_only_when_its_detections_can_be_used():
    frame, _ = render(2.0, 25.0, people=[person(0.0, 3.5)])
    src = _source(**{'detector.mode': 'assist', 'detector.people_period': 0.25})
    states = [IDLE, IDLE, IDLE, IDLE, TRACKING, TRACKING, TRACKING, LOST, LOST, LOST]
    runs = [src.frame_detections(replace(frame, stamp=0.1 * i), s) is not None
            for i, s in enumerate(states)]
    # 0.25 s after its last run whatever the state (assist confirms a tracked target), and at
    # once on the loss
    assert runs == [True, False, False, True, False, False, True, True, False, False]
    # a stamp going back (a bag looping) runs it again at once
    assert src.frame_detections(replace(frame, stamp=0.0), LOST) is not None
    init = _source(**{'detector.mode': 'init', 'detector.people_period': 0.0})
    assert init.frame_detections(frame, LOST) is None          # init never re-acquires
    assert _source(**{'detector.mode': 'off'}).frame_detections(frame, IDLE) is None


def test_the_sources_topic_people_and_both():
    frame, _ = render(2.0, 25.0, people=[person(0.0, 3.5)])
    from mmdff_ros.detector import Detected
    topic = [Detected((10, 10, 40, 80), 'person', 0.9)]
    mode = {'detector.mode': 'init', 'detector.people_period': 0.0, 'detector.source': 'topic'}
    only_topic = PeopleSource(load_params(mode)).frame_detections(frame, IDLE, topic)
    assert only_topic.detections == topic
    assert PeopleSource(load_params(mode)).frame_detections(frame, IDLE, None) is None
    people = _source(**{**mode, 'detector.source': 'people'}).frame_detections(frame, IDLE, topic)
    assert len(people.detections) == 1 and people.detections[0] != topic[0]
    both = _source(**{**mode, 'detector.source': 'both'}).frame_detections(frame, IDLE, topic)
    assert both.detections[0] == topic[0] and len(both.detections) == 2
    with pytest.raises(ParamError, match='detector.source'):
        PeopleSource(load_params({'detector.source': 'yolo'}))
    with pytest.raises(ParamError, match=r'people.height must be \[min, max\]'):
        PeopleDetector(load_params({'people.height': [2.1, 1.0]}))
    with pytest.raises(ParamError, match='people.voxel'):
        PeopleDetector(load_params({'people.voxel': 0.0}))


class _Recorder:
    """A tracker stand-in that records the box it is started on."""

    debug = False

    def __init__(self):
        self.boxes = []

    def initialize(self, frame, box):
        self.boxes.append(tuple(box))
        return TrackResult(tuple(box), 1.0, TRACKING)

    def track(self, frame):
        return TrackResult(None, 0.0, LOST)

    def reset(self):
        pass


def test_mode_init_starts_on_the_person_without_an_external_detector():
    frame, expected = render(2.0, 25.0, people=[person(0.3, 3.5)])
    tracker = _Recorder()
    controller = TrackingController(tracker)
    src = _source(**{'detector.mode': 'init'})
    step = controller.step(frame, detections=src.frame_detections(frame, controller.state))
    assert step.initialized and len(tracker.boxes) == 1
    assert iou(tracker.boxes[0], expected[0]) >= 0.7


def test_evaluate_runs_the_people_detector_on_the_frames_the_target_is_lost(tmp_path):
    from mmdff_ros.eval import evaluate as E
    from mmdff_ros.eval.generator import write_vot_rgbd
    write_vot_rgbd(generate_sequence('person_walk_in', 8, size=(320, 240)), tmp_path / 'walk')
    seq = E.resolve_sequences([str(tmp_path / 'walk')])[0]
    src = _source(**{'detector.mode': 'assist', 'detector.people_period': 0.13})
    ran = []
    detect = src.detector.detect
    src.detector.detect = lambda frame: ran.append(frame.stamp) or detect(frame)
    result = E.run_sequence(_Recorder(), seq, progress=False, people=src)
    assert result.states[1:] == [LOST] * 7
    # Frame 1 (tracked: the controller's state is the last frame's), at once on the loss
    # (frame 2), then 0.13 s (two frames at 15 fps) after each run: 4, 6.
    assert ran == pytest.approx([1 / 15, 2 / 15, 4 / 15, 6 / 15])
    params = load_params({'detector.mode': 'assist', 'detector.source': 'yolo'})
    with pytest.raises(E.EvaluationError, match='detector.source'):
        E.evaluate([seq], tmp_path / 'out', 'mmdff', params, tracker_factory=lambda n, p:
                   _Recorder(), progress=False, quiet=True)
