# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""InitialBox alone: initial_bbox goes to its own frame, ~/init_roi to the next (no node)."""
from mmdff_ros.ros.initial_box import configured_box, InitialBox
from mmdff_ros.ros.inputs import Pair
from sensor_msgs.msg import RegionOfInterest
from std_msgs.msg import Header

BOX = [10, 12, 20, 16]


def pair(stamp_ns, generation=0):
    header = Header()
    header.stamp.sec, header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    color = type('Msg', (), {'header': header})()
    return Pair(color, color, 0.0, generation)


class Rig:
    """An InitialBox whose controller, problem log and log record what they get."""

    def __init__(self, box=BOX, accept=True):
        self.requests, self.reports, self.logs = [], [], []
        self.accept = accept
        self.initial = InitialBox(box, self.request, lambda *a: self.reports.append(a),
                                  self.logs.append)

    def request(self, box, source):
        self.requests.append((box, source))
        return self.accept


def test_an_empty_box_waits_for_init_roi():
    assert configured_box([0, 0, 0, 0]) is None and configured_box([1, 2, 3, 0]) is None
    assert configured_box((1, 2, 3, 4)) == [1, 2, 3, 4]
    rig = Rig([0, 0, 0, 0])
    assert rig.initial.describe('/tracker/init_roi') == 'waiting for a box on /tracker/init_roi'
    assert not rig.initial.pair_formed(1)
    rig.initial.give(pair(1))
    assert rig.requests == [] and rig.reports == []


def test_the_box_goes_to_the_first_pair_formed_and_only_once():
    rig = Rig()
    assert rig.initial.describe('x') == f'initial box {BOX} for the first synchronized frame'
    assert rig.initial.pair_formed(100)
    assert not rig.initial.pair_formed(200)   # the second pair is not the box's frame
    rig.initial.give(pair(100))
    rig.initial.give(pair(200))
    assert rig.requests == [(BOX, 'initial_bbox')] and rig.reports == []


def test_a_later_pair_reaching_the_tracker_first_does_not_get_the_box():
    rig = Rig()
    rig.initial.pair_formed(1_000_000_000)
    rig.initial.give(pair(1_500_000_000))   # the first pair was dropped on the way
    assert rig.requests == []
    (topic, kind, detail, action), = rig.reports
    assert (topic, kind) == ('initial_bbox', 'frame_missed')
    assert 'stamp 1.000000 s' in detail and 'stamped 1.500000 s' in detail
    assert action.startswith('box not applied') and '~/init_roi' in action
    rig.initial.give(pair(1_000_000_000))   # reported once; the box is gone
    assert rig.requests == [] and len(rig.reports) == 1


def test_after_a_stamp_jump_the_box_is_for_the_first_pair_of_the_new_loop():
    rig = Rig()
    rig.initial.pair_formed(5)
    rig.initial.restart(1)
    rig.initial.give(pair(5, generation=0))   # a pair from before the jump: not its frame
    assert rig.requests == [] and rig.reports == []
    assert rig.initial.pair_formed(1)
    rig.initial.give(pair(1, generation=1))
    assert rig.requests == [(BOX, 'initial_bbox')]


def test_init_roi_applies_to_the_next_frame_and_replaces_the_pending_box():
    rig = Rig()
    rig.initial.on_roi(RegionOfInterest(x_offset=3, y_offset=4, width=30, height=20))
    assert rig.requests == [([3, 4, 30, 20], '~/init_roi')]
    assert rig.logs == ['~/init_roi: box [3, 4, 30, 20] applies to the next frame']
    assert not rig.initial.pair_formed(1)   # the start-up box was forgotten
    rig.initial.give(pair(1))
    assert len(rig.requests) == 1


def test_a_refused_roi_is_not_logged_as_applied_and_forget_drops_the_box():
    rig = Rig(accept=False)
    rig.initial.on_roi(RegionOfInterest(x_offset=0, y_offset=0, width=0, height=5))
    assert rig.logs == []
    rig = Rig()
    rig.initial.forget()
    rig.initial.give(pair(0))
    assert not rig.initial.pair_formed(0) and rig.requests == []
