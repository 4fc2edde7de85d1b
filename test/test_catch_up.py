# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
catch_up_frames with the real tracker: a fast target survives the initialisation gap.

The camera goes on while C-COT trains on the first box (several frames on a CPU). Here that gap
is made exact: the real MMDFF tracker's ``initialize`` waits until the test has published the
next ``GAP`` frames of a generated fast_motion sequence (each one synchronised by the node).
With ``catch_up_frames`` >= ``GAP``, or ``frame_policy`` every (auto with use_sim_time: a
recording), the tracker then takes them in order and keeps the target;
with 0 it jumps from the first frame to the newest, ~90 px further on, and loses it (measured
ROS-free at 160x120: IoU 0.8-0.9 on every frame in order, 0 on every frame after the jump).
"""
import threading

from mmdff_ros.eval.generator import generate_sequence
from mmdff_ros.eval.metrics import iou
from mmdff_ros.ros.image_conversion import intrinsics_to_camera_info
from mmdff_ros.ros.node import TrackerNode
from mmdff_ros.tracker import MMDFFTracker
import pytest
from rclpy.parameter import Parameter
from test_node import Harness, IdentityTracker, make_header, polygon_box, WAIT

GAP = 10          # frames that come while the tracker initialises
AFTER = 3         # frames sent one by one after the gap
REAL_WAIT = 120.0  # s: one frame of the real tracker on a busy 2-core machine, at worst


class GatedInit(MMDFFTracker):
    """The real tracker; its ``initialize`` waits for ``release`` (the frames of the gap)."""

    def __init__(self, params):
        super().__init__(params)
        self.busy, self.release = threading.Event(), threading.Event()

    def initialize(self, frame, box):
        self.busy.set()
        if not self.release.wait(REAL_WAIT):
            raise RuntimeError('GatedInit was never released')
        return super().initialize(frame, box)


@pytest.fixture(scope='module')
def fast():
    return generate_sequence('fast_motion', n_frames=1 + GAP + AFTER, size=(160, 120))


@pytest.mark.parametrize('catch_up, policy', [
    (GAP, {}), (0, {}),
    # a recording played with its clock: every pair in order, whatever catch_up_frames says
    (0, {'use_sim_time': True}), (0, {'frame_policy': 'every'})])
def test_catch_up_keeps_a_fast_target_over_the_initialisation(ros_context, ros_executor,
                                                              spin_until, fast, catch_up,
                                                              policy):
    h = Harness(ros_context, ros_executor, spin_until, tracker_factory=GatedInit,
                initial_bbox=[int(round(v)) for v in fast.boxes[0]], catch_up_frames=catch_up,
                **policy)
    in_order = bool(catch_up or policy)
    h.wait_connected()
    first = fast.frames[0]
    h.send_camera_info(intrinsics_to_camera_info(first.intrinsics, first.width, first.height,
                                                 make_header(h.stamp)))
    synced = h.node.stats.rates['synced']
    # A 30 Hz camera's stamps (the tracker's motion prediction reads them), not the wall time's.
    camera_stamps = [h.stamp + i * 33_333_333 for i in range(1, len(fast.frames) + 1)]
    stamps = camera_stamps[:1]
    h.driver.publish_frame(first, stamps[0], info=False)
    assert h.spin_until(h.tracker.busy.is_set, WAIT)
    for frame in fast.frames[1:1 + GAP]:   # while the tracker initialises
        before = synced.total
        stamps.append(camera_stamps[len(stamps)])
        h.driver.publish_frame(frame, stamps[-1], info=False)
        assert h.spin_until(lambda: synced.total > before, WAIT), 'pair not synchronized'
    h.tracker.release.set()
    assert h.spin_until(lambda: h.driver.status_for(stamps[-1]), REAL_WAIT)
    processed = [s for s in stamps if h.driver.status_for(s)]
    # the node's order: every frame of the gap, or the first and the newest
    assert processed == (stamps if in_order else [stamps[0], stamps[-1]])
    ious = []
    for frame, truth, stamp in zip(fast.frames[1 + GAP:], fast.boxes[1 + GAP:],
                                   camera_stamps[1 + GAP:]):
        box = polygon_box(h.bbox_for(h.send(frame, timeout=REAL_WAIT, stamp=stamp)))
        ious.append(iou(box, truth) if box is not None else 0.0)
    if in_order:
        assert min(ious) > 0.5, ious
    else:
        assert max(ious) < 0.2, ious


@pytest.mark.parametrize('name, value', [('frame_policy', 'oldest'), ('backlog_frames', 0)])
def test_bad_frame_policy_is_refused_at_start_up(ros_context, name, value):
    with pytest.raises(ValueError, match='frame_policy must be one of auto | newest | every'):
        TrackerNode(tracker_factory=IdentityTracker, context=ros_context,
                    parameter_overrides=[Parameter(name, value=value)])
