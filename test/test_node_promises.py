# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The README's promises about the node, checked black-box through real rclpy.

The node is started in-process (as in test_node.py) and driven only through its public
interface: the camera topics, ``~/init_roi``, the ``~/reset`` service and its parameters in;
``~/bbox``, ``~/target``, ``~/status``, ``~/debug_image`` and ``/diagnostics`` out. Nothing of
the node's internals is read. Inputs are reliable on both sides (``input_qos: reliable``) so that
no sample is lost after matching, and every step waits for the node's answer (lock-step).
"""
import threading

from diagnostic_msgs.msg import DiagnosticStatus
from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.frame import Intrinsics, TRACKING
from mmdff_ros.ros.image_conversion import image_to_numpy
from mmdff_ros.ros.node import TrackerNode
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from test_node import color_msg, depth_msg, Driver, H, Harness, header_ns, IdentityTracker, \
    INTRINSICS, iou, polygon_box, status_values, synthetic_frame, W, WAIT

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
REAL_WAIT = 120.0  # s: one frame of the real tracker on a busy 2-core machine, at worst


class Camera:
    """A tracker node and a test driver on one executor; talks to the node through topics."""

    def __init__(self, ros_context, ros_executor, spin_until, tracker_factory=IdentityTracker,
                 node_name='tracker', **params):
        params.setdefault('diagnostics_period', 0.2)
        params.setdefault('log_throttle', 0.0)
        params.setdefault('input_qos', 'reliable')
        self.node = TrackerNode(tracker_factory=tracker_factory, node_name=node_name,
                                context=ros_context,
                                parameter_overrides=[Parameter(k, value=v)
                                                     for k, v in params.items()])
        self.driver = Driver(ros_context, qos=RELIABLE, tracker=f'/{node_name}')
        self.executor, self.spin_until = ros_executor, spin_until
        ros_executor.add_node(self.node)
        ros_executor.add_node(self.driver)
        d = self.driver
        pubs = [d.pub_color, d.pub_depth, d.pub_info, d.pub_roi]

        def matched():
            return (all(p.get_subscription_count() > 0 for p in pubs) and
                    all(s.get_publisher_count() > 0 for s in d.subscriptions))
        assert spin_until(matched, WAIT), 'discovery failed'
        self.stamp = 1_000_000_000_000

    def close(self):
        self.executor.remove_node(self.node)
        self.executor.remove_node(self.driver)
        self.node.destroy_node()
        self.driver.destroy_node()

    def next_stamp(self, step_ns=33_333_333):
        self.stamp += step_ns
        return self.stamp

    def diagnostics(self, predicate, timeout=WAIT):
        """Await the first /diagnostics status (from now on) whose values meet ``predicate``."""
        start = len(self.driver.diagnostics)

        def match():
            return [m.status[0] for m in self.driver.diagnostics[start:]
                    if predicate({kv.key: kv.value for kv in m.status[0].values})]
        assert self.spin_until(lambda: match(), timeout), 'no matching /diagnostics message'
        return match()[0]

    def camera_info(self, intrinsics=INTRINSICS, width=W, height=H):
        """Publish camera_info and wait until /diagnostics counts it (so frames never race it)."""
        before = int(values(self.diagnostics(lambda v: True))['camera_info_total'])
        self.driver.publish_camera_info(self.stamp, intrinsics, width, height)
        self.diagnostics(lambda v: int(v['camera_info_total']) > before)

    def send(self, frame, stamp=None, timeout=WAIT, expect=True, depth_frame_id=None):
        """Publish depth + colour; wait for the frame's ~/status. Returns the stamp."""
        stamp = self.next_stamp() if stamp is None else stamp
        self.stamp = max(self.stamp, stamp)
        depth = depth_msg(frame, stamp)
        if depth_frame_id is not None:
            depth.header.frame_id = depth_frame_id
        self.driver.pub_depth.publish(depth)
        self.driver.pub_color.publish(color_msg(frame, stamp))
        got = self.spin_until(lambda: self.driver.status_for(stamp), timeout if expect else 0.5)
        assert got == expect, f'~/status for the frame: expected {expect}, got {got}'
        return stamp

    def outputs(self, stamp):
        """(box from ~/bbox or None, ~/target point or None, ~/status values) of one frame."""
        d = self.driver
        assert self.spin_until(lambda: any(header_ns(b.header) == stamp for b in d.bbox), WAIT)
        box = polygon_box([b for b in d.bbox if header_ns(b.header) == stamp][-1])
        targets = [t.point for t in d.target if header_ns(t.header) == stamp]
        return box, (targets[-1] if targets else None), status_values(d.status_for(stamp)[0])

    def send_roi(self, box):
        before = int(values(self.diagnostics(lambda v: True))['init_roi_total'])
        self.driver.send_roi(box)
        self.diagnostics(lambda v: int(v['init_roi_total']) > before)

    reset = Harness.reset  # the ~/reset service call (uses only driver and spin_until)


def values(status):
    return {kv.key: kv.value for kv in status.values}


@pytest.fixture
def camera(ros_context, ros_executor, spin_until):
    made = []

    def make(**kwargs):
        made.append(Camera(ros_context, ros_executor, spin_until, **kwargs))
        return made[-1]
    yield make
    for c in made:
        c.close()


def pinhole(u, v, z, k):
    """Return the 3-D point of pixel (u, v) at depth z (colour optical frame: x right, y down)."""
    return ((u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z)


def centre(box):
    """Centre of a box in the 0-based pixel convention (pixel i spans [i - 0.5, i + 0.5])."""
    x, y, w, h = box
    return x + (w - 1) / 2.0, y + (h - 1) / 2.0


# ---------------------------------------------------------------------- camera_info


def test_the_latest_camera_info_is_used(camera):
    cam = camera(initial_bbox=[10, 12, 20, 16])
    frame = synthetic_frame(depth_m=2.0)
    u, v = centre((10, 12, 20, 16))
    other = Intrinsics(90.0, 80.0, 20.0, 30.0)
    for k in (INTRINSICS, other, INTRINSICS):
        cam.camera_info(k)
        for _ in range(2):
            box, point, _ = cam.outputs(cam.send(frame))
            assert box == (10, 12, 20, 16)
            assert (point.x, point.y, point.z) == pytest.approx(pinhole(u, v, 2.0, k), abs=1e-5)


# ---------------------------------------------------------------------- /diagnostics


class ScriptedTracker(IdentityTracker):
    """IdentityTracker whose track() can be held (until ``release``) or made to raise."""

    hold = None  # threading.Event: track() waits for it (bounded)
    entered = None
    fail = False

    def track(self, frame):
        if ScriptedTracker.fail:
            raise RuntimeError('scripted failure')
        if ScriptedTracker.hold is not None:
            ScriptedTracker.entered.set()
            assert ScriptedTracker.hold.wait(WAIT)
        return super().track(frame)


@pytest.fixture
def scripted():
    yield ScriptedTracker
    ScriptedTracker.hold = ScriptedTracker.entered = None
    ScriptedTracker.fail = False


def test_diagnostics_levels_and_problem_counters(camera, scripted):
    # queue_size 1: a message that is not matched at once is evicted (and counted) by the next.
    cam = camera(tracker_factory=scripted, initial_bbox=[10, 10, 20, 20], queue_size=1)
    # No input yet: WARN.
    idle = cam.diagnostics(lambda v: True)
    assert idle.level == DiagnosticStatus.WARN and 'no synchronized' in idle.message
    cam.camera_info()
    frame = synthetic_frame()
    for _ in range(3):
        cam.send(frame)
    healthy = cam.diagnostics(lambda v: v['processed'] == '3' and float(v['synced_rate_hz']) > 0)
    assert healthy.level == DiagnosticStatus.OK and values(healthy)['errors_total'] == '0'
    # A colour image whose depth never comes: unmatched once the next colour image evicts it.
    cam.driver.pub_color.publish(color_msg(frame, cam.next_stamp()))
    for _ in range(2):
        cam.send(frame)
    unmatched = cam.diagnostics(lambda v: int(v['sync_unmatched_color']) >= 1)
    assert values(unmatched)['sync_unmatched_color'] == '1'
    assert values(unmatched)['sync_unmatched_depth'] == '0'
    # A zero stamp: counted, WARN; the frame is still kept (it cannot be synced with depth).
    cam.driver.pub_color.publish(color_msg(frame, 0))
    zero = cam.diagnostics(lambda v: v.get('error color/image_raw: zero_stamp') == '1')
    assert zero.level == DiagnosticStatus.WARN and values(zero)['errors_total'] == '1'
    # Depth in another optical frame: counted, the frame is processed anyway.
    stamp = cam.send(frame, depth_frame_id='camera_depth_optical_frame')
    assert cam.outputs(stamp)[0] == (10, 10, 20, 20)
    mismatch = cam.diagnostics(
        lambda v: v.get('error color/image_raw + depth/image_raw: frame_id_mismatch') == '1')
    assert values(mismatch)['errors_total'] == '2'
    # The tracker raises: ERROR, counted; the node keeps running.
    scripted.fail = True
    cam.driver.pub_depth.publish(depth_msg(frame, cam.next_stamp()))
    cam.driver.pub_color.publish(color_msg(frame, cam.stamp))
    failed = cam.diagnostics(lambda v: v.get('error tracker: exception') == '1')
    assert failed.level == DiagnosticStatus.ERROR
    scripted.fail = False
    assert cam.outputs(cam.send(frame))[0] == (10, 10, 20, 20)


def test_diagnostics_rates_are_counts_per_second_of_each_interval(camera):
    """
    Each diagnostics rate is the count per second of its interval.

    rate_i x (stamp_i - stamp_i-1) = total_i - total_i-1 for every input, message by
    message (rates and totals of one message are taken together in the executor thread).
    """
    cam = camera(initial_bbox=[10, 10, 20, 20], diagnostics_period=0.1)
    cam.camera_info()
    frame = synthetic_frame()
    cam.diagnostics(lambda v: True)   # the last message before the frames is the baseline
    start = len(cam.driver.diagnostics) - 1
    for i in range(12):
        cam.send(frame)
        if i % 4 == 3:
            cam.camera_info()
    cam.diagnostics(lambda v: int(v['synced_total']) == 12)
    msgs = cam.driver.diagnostics[start:]
    assert len(msgs) >= 5
    moved = 0
    for prev, msg in zip(msgs, msgs[1:]):
        dt = (header_ns(msg.header) - header_ns(prev.header)) * 1e-9
        a, b = values(prev.status[0]), values(msg.status[0])
        for key in ('color', 'depth', 'camera_info', 'synced'):
            count = int(b[f'{key}_total']) - int(a[f'{key}_total'])
            assert float(b[f'{key}_rate_hz']) * dt == pytest.approx(count, abs=0.05 + 0.03 * count)
            moved += count
    assert moved >= 3 * 11  # the check saw (nearly) all frames


def test_a_result_overtaken_by_a_new_box_is_discarded_and_counted(camera, scripted):
    cam = camera(tracker_factory=scripted, initial_bbox=[10, 10, 20, 20])
    cam.camera_info()
    frame = synthetic_frame()
    cam.send(frame)  # initialised
    scripted.hold, scripted.entered = threading.Event(), threading.Event()
    stamp = cam.send(frame, expect=False)
    assert scripted.entered.wait(WAIT)  # the worker is inside track() for that frame
    cam.send_roi((30, 20, 12, 10))  # ... when a new box arrives
    scripted.hold.set()
    cam.diagnostics(lambda v: v['discarded_results'] == '1')
    assert not cam.driver.status_for(stamp) and not any(
        header_ns(b.header) == stamp for b in cam.driver.bbox)  # the stale result never left
    assert cam.outputs(cam.send(frame))[0] == (30, 20, 12, 10)


# ---------------------------------------------------------------------- debug image


def test_debug_image_frame_half_shows_the_frame_and_the_box(camera):
    cam = camera(initial_bbox=[24, 20, 30, 20])
    cam.camera_info()
    cam.driver.subscribe_debug()
    assert cam.spin_until(lambda: cam.driver._debug_sub.get_publisher_count() > 0, WAIT)
    frame = synthetic_frame()
    stamp = cam.send(frame)
    assert cam.spin_until(lambda: any(header_ns(m.header) == stamp for m in cam.driver.debug),
                          WAIT)
    image = [m for m in cam.driver.debug if header_ns(m.header) == stamp][-1]
    left = image_to_numpy(image)[:, :W].astype(int)
    bgr = frame.color[..., ::-1].astype(int)
    changed = np.abs(left - bgr).sum(axis=2) > 0
    outline = np.zeros((H, W), bool)  # the 2-px rectangle of box (24, 20, 30, 20)
    outline[19:22, 23:55] = outline[38:41, 23:55] = True
    outline[19:41, 23:26] = outline[19:41, 52:55] = True
    core = np.zeros((H, W), bool)  # its one-pixel-wide centre line, surely drawn
    core[20, 24:54] = core[39, 24:54] = True
    core[20:40, 24] = core[20:40, 53] = True
    text = np.zeros((H, W), bool)
    text[:30, :] = True  # the state/score label's band at the top
    assert changed[core].all()  # the box is drawn where it is
    assert not changed[~outline & ~text].any()  # elsewhere the frame itself, in BGR


def test_debug_image_false_publishes_no_debug_image(camera):
    cam = camera(initial_bbox=[10, 10, 20, 20], debug_image=False)
    cam.camera_info()
    cam.driver.subscribe_debug()
    # Matched before the frames: a debug image would reach the subscriber if one were sent.
    assert cam.spin_until(lambda: cam.driver._debug_sub.get_publisher_count() > 0, WAIT)
    frame = synthetic_frame()
    stamps = [cam.send(frame) for _ in range(3)]
    cam.diagnostics(lambda v: int(v['processed']) == 3)
    assert all(cam.driver.status_for(s) for s in stamps) and not cam.driver.debug


# ---------------------------------------------------------------------- the real tracker


def test_target_point_against_ground_truth_and_absent_while_occluded(camera):
    """
    ~/target is the true box centre at the target's true depth, and nothing while hidden.

    The centre of the true box back-projected at the target's true depth (the median over its
    visible pixels of the generated depth).
    """
    seq = generate_sequence('full_occlusion', n_frames=20, size=(160, 120), return_masks=True)
    k = seq.frames[0].intrinsics
    cam = camera(tracker_factory=None, initial_bbox=[int(round(v)) for v in seq.boxes[0]])
    cam.camera_info(k, 160, 120)
    checked = absent = 0
    full = max(int(m.sum()) for m in seq.masks)
    for frame, gt, mask in zip(seq.frames, seq.boxes, seq.masks):
        box, point, status = cam.outputs(cam.send(frame, timeout=REAL_WAIT))
        if box is None:
            assert point is None and status['state'] != TRACKING
            absent += gt is None
            continue
        assert point is not None
        # x/y only while the target is in full view: half hidden, its visible centre is not
        # the centre of its box (and the tracker's box lags the occluder's edge)
        if gt is None or iou(box, gt) < 0.5 or mask.sum() < 0.9 * full:
            continue
        z = float(np.nanmedian(frame.depth[mask]))
        want = pinhole(*centre(gt), z, k)
        half_width = gt[2] / 2 * z / k.fx  # m: half the target's width at its depth
        assert abs(point.z - z) < 0.1 * z, (point, want)
        assert abs(point.x - want[0]) < 0.25 * half_width and \
            abs(point.y - want[1]) < 0.25 * half_width, (point, want)
        checked += 1
    assert checked >= 8 and absent >= 2, (checked, absent)


def _track(cam, frames, start_ns):
    """
    Send frames at 32 Hz from ``start_ns``: [(box, (x, y, z) or None, score)] per frame.

    32 Hz: stamps of k / 32 s are exact in float seconds, so the intervals the tracker's
    velocity (px/s) divides by are the same whatever the start (at 30 Hz they differ in the last
    bits between a start at 1000 s and one at 2000 s, and re-detection amplifies that).
    """
    out = []
    for i, frame in enumerate(frames):
        box, point, status = cam.outputs(cam.send(frame, stamp=start_ns + i * 31_250_000,
                                                  timeout=REAL_WAIT))
        # the point to 1 nm: the same box can reach it through different float rounding
        xyz = None if point is None else tuple(round(v, 9) for v in (point.x, point.y, point.z))
        out.append((box, xyz, status['score']))
    return out


def test_reset_and_reinit_start_the_real_tracker_afresh(camera):
    """
    A re-initialised node gives exactly the outputs of a new node started on that target.

    Re-initialised on a new target by ~/init_roi while tracking, or after ~/reset: nothing of
    the previous target (C-COT sample memory and filter, depth model, velocity) carries over.
    """
    first = generate_sequence('translation', n_frames=24, size=(160, 120), seed=1)
    # The new target is hidden for two frames: re-detection searches along its velocity.
    second = generate_sequence('full_occlusion', n_frames=16, size=(160, 120), seed=2)
    a_frames, b_frames = first.frames[::3], second.frames
    b_box = [int(round(v)) for v in second.boxes[0]]
    k = second.frames[0].intrinsics

    fresh = camera(tracker_factory=None, node_name='fresh', initial_bbox=b_box)
    fresh.camera_info(k, 160, 120)
    want = _track(fresh, b_frames, 10**12)
    fresh.close()
    visible = [(b, g) for (b, _, _), g in zip(want, second.boxes) if g is not None]
    assert sum(b is not None and iou(b, g) > 0.5 for b, g in visible) >= 0.75 * len(visible)

    cam = camera(tracker_factory=None, node_name='reused',
                 initial_bbox=[int(round(v)) for v in first.boxes[0]])
    cam.camera_info(k, 160, 120)
    _track(cam, a_frames, 10**12)
    cam.send_roi(b_box)  # re-init while tracking
    assert _track(cam, b_frames, 2 * 10**12) == want
    _track(cam, a_frames[:3], 3 * 10**12)  # the box is stale for these frames: just run
    assert cam.reset().success
    cam.send_roi(b_box)
    assert _track(cam, b_frames, 4 * 10**12) == want
