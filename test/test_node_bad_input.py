# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Bad input (issue 2 item 9).

One clear log line naming the topic and the problem, the frame dropped or the request
rejected, a counter in /diagnostics, and tracking on at the next good frame.
"""
from fakes import FakeFeatures
from mmdff_ros.frame import IDLE, InputError, TRACKING
from mmdff_ros.ros.diagnostics import ProblemLog
from mmdff_ros.ros.image_conversion import intrinsics_to_camera_info
from mmdff_ros.tracker import MMDFFTracker
import numpy as np
import pytest
from sensor_msgs.msg import CameraInfo
from test_node import BlockingTracker, color_msg, depth_msg, H, harness, IdentityTracker, \
    INTRINSICS, make_header, polygon_box, status_values, synthetic_frame, W, WAIT  # noqa: I100

BOX = [10, 10, 20, 20]
__all__ = ['harness']  # the fixture, re-used from test_node


def fake_mmdff(params):
    """Build the real tracker on colour-only test features (it decides what has depth)."""
    return MMDFFTracker(params, feature_model=FakeFeatures())


def _expect_problem(h, topic, kind, action, stamp=None):
    """
    Expect exactly one log line for this topic and kind, and its counter in /diagnostics.

    No output for the bad frame; then the next good frame is tracked.
    """
    key = f'{topic}: {kind}'
    assert h.spin_until(lambda: any(line.startswith(f'{topic}: ') and action in line
                                    for line in h.logs), WAIT), h.logs
    lines = [line for line in h.logs if line.startswith(f'{topic}: ')]
    assert len(lines) == 1, lines
    h.diagnostics(lambda v: int(v.get(f'error {key}', 0)) == 1)
    good = h.send()
    assert polygon_box(h.bbox_for(good)) is not None
    if stamp is not None:
        assert not h.driver.status_for(stamp)
    return lines[0]


def _publish(h, color=None, depth=None, info=True, frame=None):
    stamp = h.next_stamp()
    frame = frame or synthetic_frame()
    c = color_msg(frame, stamp) if color is None else color
    d = depth_msg(frame, stamp) if depth is None else depth
    c.header, d.header = make_header(stamp), make_header(stamp)
    if info:
        h.send_camera_info()
    h.driver.pub_depth.publish(d)
    h.driver.pub_color.publish(c)
    return stamp


def _bad_encoding(msg):
    msg.encoding = 'yuv422'


def _bad_step(msg):
    msg.step = msg.width  # fewer bytes per row than width x pixel size


def _zero_size(msg):
    msg.height, msg.width, msg.step, msg.data = 0, 0, 0, b''


def _truncated(msg):
    msg.data = bytes(msg.data)[: len(msg.data) // 2]


# (topic, mutation, problem kind) of every malformed image the checks name
KINDS = ((_bad_encoding, 'encoding'), (_bad_step, 'step'), (_zero_size, 'zero_size'),
         (_truncated, 'data_size'))
MALFORMED = [(which, mutate, kind) for mutate, kind in KINDS for which in ('color', 'depth')]


@pytest.mark.parametrize('which,mutate,kind', MALFORMED)
def test_malformed_images_are_dropped(harness, which, mutate, kind):
    h = harness(initial_bbox=BOX)
    h.send()
    frame = synthetic_frame()
    msg = color_msg(frame, 0) if which == 'color' else depth_msg(frame, 0)
    mutate(msg)
    stamp = _publish(h, **{which: msg})
    topic = 'color/image_raw' if which == 'color' else 'depth/image_raw'
    line = _expect_problem(h, topic, kind, 'frame dropped', stamp)
    assert {'encoding': 'yuv422', 'step': 'step', 'zero_size': 'zero-size',
            'data_size': 'truncated'}[kind] in line


@pytest.mark.parametrize('encoding,value', [('16UC1', 0), ('32FC1', np.nan), ('32FC1', np.inf)])
def test_all_invalid_depth_is_a_frame_without_depth(harness, encoding, value):
    """An emitter switched off: the frame is tracked on colour alone, ~/status says so."""
    h = harness(initial_bbox=BOX, tracker_factory=fake_mmdff)
    good = h.send(timeout=4 * WAIT)   # the first frame loads torch: slow on a busy machine
    assert status_values(h.driver.status_for(good)[0])['depth'] == 'valid'
    frame = synthetic_frame()
    frame.depth[:] = value
    if encoding == '32FC1':
        frame.depth[0, 0] = -np.inf
    stamp = _publish(h, depth=depth_msg(frame, 0, encoding), frame=frame)
    assert h.spin_until(lambda: h.driver.status_for(stamp), WAIT)
    values = status_values(h.driver.status_for(stamp)[0])
    assert values['depth'] == 'none' and values['state'] == TRACKING
    assert polygon_box(h.bbox_for(stamp)) is not None
    assert not h.logs


def test_partly_invalid_depth_is_fine(harness):
    h = harness(initial_bbox=BOX)
    frame = synthetic_frame(depth_m=1.5)
    frame.depth[:, : W // 2] = np.nan
    stamp = h.send(frame, depth_encoding='32FC1')
    assert status_values(h.driver.status_for(stamp)[0])['state'] == TRACKING
    assert not h.logs


def test_colour_depth_size_mismatch_is_dropped(harness):
    h = harness(initial_bbox=BOX)
    h.send()
    small = synthetic_frame(width=W // 2, height=H // 2)
    stamp = _publish(h, depth=depth_msg(small, 0))
    line = _expect_problem(h, 'color/image_raw + depth/image_raw', 'size_mismatch',
                           'frame dropped', stamp)
    assert f'{W}x{H}' in line and f'{W // 2}x{H // 2}' in line and 'registered' in line


def test_missing_camera_info_drops_frames_until_one_arrives(harness):
    """
    A pair waits camera_info_wait s for the first camera_info, then is dropped (reported).

    The initial box belongs to that first frame: it is not applied to the next one (reported);
    a box on ~/init_roi starts tracking.
    """
    h = harness(initial_bbox=BOX, camera_info=False, camera_info_wait=0.2)
    stamp = _publish(h, info=False)
    assert h.spin_until(lambda: h.logs, WAIT)
    assert h.logs[0].startswith('color/camera_info: no valid camera_info within 0.2 s')
    h.diagnostics(lambda v: int(v.get('error color/camera_info: missing', 0)) == 1)
    assert not h.driver.status_for(stamp)
    later = h.send()  # publishes camera_info first
    assert status_values(h.driver.status_for(later)[0])['state'] == IDLE
    missed = [line for line in h.logs if line.startswith('initial_bbox: ')]
    assert len(missed) == 1 and f'{stamp / 1e9:.6f}' in missed[0], h.logs
    assert 'box not applied' in missed[0]
    h.diagnostics(lambda v: int(v.get('error initial_bbox: frame_missed', 0)) == 1)
    h.send_roi(BOX)
    assert polygon_box(h.bbox_for(h.send())) == tuple(BOX)


@pytest.mark.parametrize('kind', ['all_zero', 'invalid_k', 'size_mismatch'])
def test_bad_camera_info_is_rejected(harness, kind):
    h = harness(initial_bbox=BOX)
    h.send()
    if kind == 'all_zero':
        info = CameraInfo(width=W, height=H)
        action = 'message ignored'
    elif kind == 'invalid_k':
        info = intrinsics_to_camera_info(INTRINSICS, W, H)
        info.k[4] = float('nan')
        action = 'message ignored'
    else:
        info = intrinsics_to_camera_info(INTRINSICS, 2 * W, 2 * H)
        action = 'frame dropped'
    stamp = h.next_stamp()
    info.header = make_header(stamp)
    h.send_camera_info(info)
    frame = synthetic_frame()
    h.driver.pub_depth.publish(depth_msg(frame, stamp))
    h.driver.pub_color.publish(color_msg(frame, stamp))
    if kind == 'size_mismatch':
        _expect_problem(h, 'color/camera_info', kind, action, stamp)
    else:  # the previous valid camera_info stays in use: the frame is tracked
        assert h.spin_until(lambda: h.driver.status_for(stamp), WAIT)
        _expect_problem(h, 'color/camera_info', kind, action)


@pytest.mark.parametrize('box,why', [([50, 40, 30, 30], 'not inside'), ([5, 5, 1, 20],
                                                                        'degenerate')])
def test_bad_init_roi_is_rejected_and_tracking_continues(harness, box, why):
    h = harness(initial_bbox=BOX)
    h.send()
    h.send_roi(box)
    line = _expect_problem(h, '~/init_roi', 'bad_box', 'request rejected')
    assert why in line
    assert polygon_box(h.bbox_for(h.send())) == tuple(BOX)  # still the old target


def test_bad_initial_bbox_parameter_is_rejected(harness):
    h = harness(initial_bbox=[60, 40, 30, 30])
    stamp = h.send()
    assert status_values(h.driver.status_for(stamp)[0])['state'] == IDLE
    assert any(line.startswith('initial_bbox: ') and 'not inside' in line for line in h.logs)
    h.diagnostics(lambda v: int(v.get('error initial_bbox: bad_box', 0)) == 1)
    h.send_roi(BOX)
    assert polygon_box(h.bbox_for(h.send())) == tuple(BOX)


def test_stamps_jumping_back_reset_the_tracker_and_the_sync(harness):
    h = harness(initial_bbox=BOX)
    h.send()
    h.send_roi([30, 20, 10, 10])
    assert polygon_box(h.bbox_for(h.send())) == (30, 20, 10, 10)
    stamp = h.send(stamp=h.stamp - 10_000_000_000)  # the bag loops: 10 s back
    assert any(line.startswith('color/image_raw: stamp jumped back by 10.0') for line in h.logs)
    # reset, then the start-up box again (the first frame of the loop)
    assert polygon_box(h.bbox_for(stamp)) == tuple(BOX)
    h.diagnostics(lambda v: int(v.get('error color/image_raw: stamp_backwards', 0)) == 1)
    assert polygon_box(h.bbox_for(h.send())) == tuple(BOX)


def test_the_first_pair_after_a_stamp_jump_gets_the_box_while_the_tracker_is_busy(harness):
    """
    The initial box's frame is taken before the pairs queued behind it, not dropped as older.

    The tracker is busy when the stamps jump back (a bag loops); three pairs of the new loop
    wait meanwhile: the first one gets the box, the others follow in order.
    """
    h = harness(tracker_factory=BlockingTracker, initial_bbox=BOX)
    synced = h.node.stats.rates['synced']
    h.send()  # initialise (initialize does not block)

    def publish(stamp):
        before = synced.total
        h.driver.publish_frame(synthetic_frame(), stamp)
        assert h.spin_until(lambda: synced.total > before, WAIT), 'pair not synchronized'
    publish(h.next_stamp())  # tracked: the tracker blocks on it
    assert h.spin_until(h.tracker.busy.is_set, WAIT)
    loop = [h.stamp - 10_000_000_000 + k * 1000 for k in range(3)]
    for stamp in loop:
        publish(stamp)
    h.tracker.release.set()
    assert h.spin_until(lambda: all(h.driver.status_for(s) for s in loop), WAIT), h.logs
    assert polygon_box(h.bbox_for(loop[0])) == tuple(BOX)
    assert not [line for line in h.logs if line.startswith('initial_bbox: ')], h.logs


def test_zero_stamp_and_frame_id_mismatch_are_warned_about(harness):
    h = harness(initial_bbox=BOX)
    h.send()
    frame = synthetic_frame()
    stamp = h.next_stamp()
    h.send_camera_info()
    d = depth_msg(frame, stamp)
    d.header.frame_id = 'camera_depth_optical_frame'
    h.driver.pub_depth.publish(d)
    h.driver.pub_color.publish(color_msg(frame, stamp))
    assert h.spin_until(lambda: h.driver.status_for(stamp), WAIT)  # kept: only a warning
    assert any(line.startswith('color/image_raw + depth/image_raw: colour frame_id')
               and "'camera_depth_optical_frame'" in line for line in h.logs)
    h.driver.pub_color.publish(color_msg(frame, 0))
    assert h.spin_until(lambda: any(line.startswith('color/image_raw: header stamp is zero')
                                    for line in h.logs), WAIT)


class RaisingTracker(IdentityTracker):

    def track(self, frame):
        if self.tracked == 0:
            self.tracked += 1
            raise RuntimeError('boom inside the tracker')
        return super().track(frame)


def test_tracker_exception_is_logged_and_the_node_goes_on(harness):
    h = harness(tracker_factory=RaisingTracker, initial_bbox=BOX)
    h.send()
    stamp = _publish(h)
    assert h.spin_until(lambda: any(
        line.startswith('tracker: RuntimeError: boom inside the tracker (at '
                        'test_node_bad_input.py:') and 'in track); frame dropped' in line
        for line in h.logs), WAIT), h.logs
    values = h.diagnostics(lambda v: int(v.get('error tracker: exception', 0)) == 1)
    assert values['errors_total'] == '1'
    assert polygon_box(h.bbox_for(h.send())) == tuple(BOX)
    assert not h.driver.status_for(stamp)


def test_problem_log_throttles_per_topic_and_kind():
    now = [0.0]
    lines = []
    log = ProblemLog(lines.append, throttle_s=5.0, clock=lambda: now[0])
    for _ in range(3):
        log.report('color/image_raw', 'encoding', 'unsupported encoding', 'frame dropped')
    log.report('depth/image_raw', 'encoding', 'unsupported encoding', 'frame dropped')
    assert lines == ['color/image_raw: unsupported encoding; frame dropped',
                     'depth/image_raw: unsupported encoding; frame dropped']
    now[0] = 6.0
    log.report('color/image_raw', 'encoding', 'unsupported encoding', 'frame dropped')
    assert lines[-1] == ('color/image_raw: unsupported encoding; frame dropped '
                         '(2 more since the last report)')
    assert log.snapshot() == {'color/image_raw: encoding': 4, 'depth/image_raw: encoding': 1}


class PickyTracker(IdentityTracker):
    """Raises InputError (the tracker's own bad-input signal) on chosen calls."""

    def initialize(self, frame, box):
        if box[0] > 30:
            raise InputError('no valid depth in the box')
        return super().initialize(frame, box)

    def track(self, frame):
        if frame.color[0, 0, 0] == 7:
            raise InputError('frame rejected by the tracker')
        return super().track(frame)


def test_tracker_input_errors_reject_the_request_or_drop_the_frame(harness):
    h = harness(tracker_factory=PickyTracker, initial_bbox=BOX)
    h.send()
    marked = synthetic_frame()
    marked.color[0, 0, 0] = 7
    stamp = _publish(h, frame=marked)
    line = _expect_problem(h, 'tracker', 'input_error', 'frame dropped', stamp)
    assert 'frame rejected by the tracker' in line
    h.send_roi([40, 10, 10, 10])
    stamp = h.send()  # the failed init leaves the tracker reset: idle until a new box
    assert any(line.startswith('~/init_roi: no valid depth in the box; request rejected')
               for line in h.logs), h.logs
    assert status_values(h.driver.status_for(stamp)[0])['state'] == IDLE
    h.diagnostics(lambda v: int(v.get('error ~/init_roi: rejected_by_tracker', 0)) == 1)


def _half_size(msg):
    small = synthetic_frame(width=W // 2, height=H // 2)
    msg.height, msg.width, msg.step = H // 2, W // 2, W
    msg.data = depth_msg(small, 0).data


def _all_nan(msg):
    nan = np.full((H, W), np.nan, np.float32)
    msg.encoding, msg.step, msg.data = '32FC1', 4 * W, nan.tobytes()


@pytest.mark.parametrize('which,mutate,kind', MALFORMED + [
    ('depth', _half_size, 'duplicate_stamp'),
    ('depth', _all_nan, 'duplicate_stamp'),
])
def test_a_bad_message_with_a_good_frames_stamp_leaves_that_frame_alone(harness, which, mutate,
                                                                        kind):
    """
    Issue 31: a malformed message sent right after a good one with the same header.

    It must neither take the good message's place in the synchronizer (the frame would be
    dropped, or tracked without depth) nor pair later: the good frame is tracked with its
    depth, the bad message is reported once with its kind.
    """
    h = harness(initial_bbox=BOX, tracker_factory=fake_mmdff)
    h.send(timeout=4 * WAIT)   # the first frame loads torch: slow on a busy machine
    stamp = h.next_stamp()
    h.send_camera_info(intrinsics_to_camera_info(INTRINSICS, W, H, make_header(stamp)))
    frame = synthetic_frame()
    make = {'color': color_msg, 'depth': depth_msg}
    pub = {'color': h.driver.pub_color, 'depth': h.driver.pub_depth}
    other = 'depth' if which == 'color' else 'color'
    bad = make[which](frame, stamp)
    mutate(bad)
    h.handled(which, lambda: pub[which].publish(make[which](frame, stamp)))
    h.handled(which, lambda: pub[which].publish(bad))
    pub[other].publish(make[other](frame, stamp))
    assert h.spin_until(lambda: h.driver.status_for(stamp), WAIT), h.logs
    assert status_values(h.driver.status_for(stamp)[0])['depth'] == 'valid'
    assert polygon_box(h.bbox_for(stamp)) is not None
    topic = f'{which}/image_raw'
    assert h.spin_until(lambda: any(line.startswith(f'{topic}: ') for line in h.logs), WAIT)
    lines = [line for line in h.logs if line.startswith(f'{topic}: ')]
    assert len(lines) == 1, lines
    h.diagnostics(lambda v: int(v.get(f'error {topic}: {kind}', 0)) == 1)
