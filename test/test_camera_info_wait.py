# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""CameraInfoWait alone: pairs wait for the first valid camera_info, then go in order."""
from mmdff_ros.ros.camera_info_wait import CameraInfoWait, CHECK_PERIOD
from mmdff_ros.ros.inputs import Pair
from sensor_msgs.msg import CameraInfo

INFO = '/camera/color/camera_info'


class Worker:
    """Records what a NewestWorker would be asked."""

    def __init__(self):
        self.calls = []

    def offer(self, item):
        self.calls.append(('offer', item))

    def catch_up(self, items):
        self.calls.append(('catch_up', items))


class Rig:
    """A CameraInfoWait with a fake worker, fake timers and a hand-set clock."""

    def __init__(self, wait=0.5):
        self.worker, self.reports, self.timers, self.now = Worker(), [], [], 0.0
        self.wait = CameraInfoWait(self.worker, lambda *a: self.reports.append(a), lambda: wait,
                                   self.start_timer, self.stop_timer, INFO, lambda: self.now)

    def start_timer(self, period, callback):
        self.timers.append([period, callback, True])
        return self.timers[-1]

    def stop_timer(self, timer):
        timer[2] = False


def info(fx=60.0):
    return CameraInfo(width=64, height=48, k=[fx, 0.0, 31.5, 0.0, 60.0, 23.5, 0.0, 0.0, 1.0])


def pair(synced_at):
    return Pair(None, None, synced_at)


def test_pairs_before_the_first_camera_info_wait_and_are_handed_over_in_order():
    rig = Rig()
    first, second = pair(0.0), pair(0.03)
    rig.wait.offer(first, first=True)
    rig.wait.offer(second)
    assert rig.worker.calls == [] and rig.wait.waiting == 2 and rig.wait.camera is None
    (period, callback, running), = rig.timers   # one timer for all waiting pairs
    assert period == CHECK_PERIOD and running and callback == rig.wait.expire
    rig.wait.on_camera_info(info())
    camera = rig.wait.camera
    assert camera.intrinsics.fx == 60.0 and (camera.width, camera.height) == (64, 48)
    assert rig.worker.calls == [('catch_up', 2), ('offer', first), ('offer', second)]
    assert rig.wait.waiting == 0 and not rig.timers[0][2] and rig.reports == []


def test_with_a_camera_model_each_pair_goes_at_once_the_initial_box_frame_first():
    rig = Rig()
    rig.wait.on_camera_info(info())
    assert rig.worker.calls == []   # no catch-up when nothing waited
    a, b = pair(1.0), pair(2.0)
    rig.wait.offer(a, first=True)
    rig.wait.offer(b)
    assert rig.worker.calls == [('catch_up', 1), ('offer', a), ('offer', b)]
    assert rig.timers == []


def test_a_pair_that_waited_camera_info_wait_in_vain_is_dropped_and_reported():
    rig = Rig(wait=0.5)
    old, young = pair(0.0), pair(0.4)
    rig.wait.offer(old)
    rig.wait.offer(young)
    rig.now = 0.45
    rig.wait.expire()
    assert rig.wait.waiting == 2 and rig.reports == []
    rig.now = 0.6
    rig.wait.expire()
    assert rig.wait.waiting == 1 and rig.timers[0][2]
    (topic, kind, detail, action), = rig.reports
    assert (topic, kind, action) == ('color/camera_info', 'missing', 'frame dropped')
    assert detail.startswith('no valid camera_info within 0.5 s of the frame') and INFO in detail
    rig.now = 1.0
    rig.wait.expire()
    assert rig.wait.waiting == 0 and not rig.timers[0][2] and len(rig.reports) == 2
    rig.wait.on_camera_info(info())
    assert rig.worker.calls == []


def test_an_invalid_camera_info_is_reported_and_the_last_valid_one_stays():
    rig = Rig()
    rig.wait.on_camera_info(info(fx=60.0))
    rig.wait.on_camera_info(info(fx=0.0))
    assert rig.wait.camera.intrinsics.fx == 60.0
    (topic, _, _, action), = rig.reports
    assert topic == 'color/camera_info' and 'last valid camera_info stays in use' in action
