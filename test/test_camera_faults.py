# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""scripts/camera_faults.py: what the faulty benchmark camera sends, without processes."""
import importlib.util
from pathlib import Path

from mmdff_ros.frame import Intrinsics
from mmdff_ros.image_encodings import check_color, check_depth, ImageConversionError
from mmdff_ros.ros.image_conversion import camera_info_to_intrinsics, \
    intrinsics_to_camera_info, numpy_to_image
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import CameraInfo, Image

_SPEC = importlib.util.spec_from_file_location(
    'camera_faults', Path(__file__).resolve().parents[1] / 'scripts' / 'camera_faults.py')
faults = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(faults)

W, H, RATE, COUNT = 64, 48, 10.0, 90


def templates():
    info = intrinsics_to_camera_info(Intrinsics(50.0, 50.0, 32.0, 24.0), W, H)
    color = numpy_to_image(np.zeros((H, W, 3), np.uint8), 'rgb8')
    depth = numpy_to_image(np.full((H, W), 1500, np.uint16), '16UC1')
    return info, color, depth


def fault(name):
    return faults.Fault(name, COUNT, RATE, templates(), serialize_message)


def blobs():
    return [bytearray(serialize_message(m)) for m in templates()]


def test_each_malformed_kind_is_refused_by_the_check_that_names_it():
    info, color, depth = templates()
    kinds = faults.malformed_messages(color, depth, info)
    assert set(kinds) == set(faults.MALFORMED_KINDS)
    expected = {'colour_encoding': 'encoding', 'colour_truncated': 'data_size',
                'zero_size': 'zero_size', 'depth_step': 'data_size'}
    for kind, (index, msg) in kinds.items():
        if kind in expected:
            with pytest.raises(ImageConversionError) as err:
                (check_color if index == 1 else check_depth)(msg)
            assert err.value.problem == expected[kind], kind
    check_depth(kinds['depth_half_size'][1])   # well-formed: only its size is wrong
    assert kinds['depth_half_size'][1].width == W // 2
    assert np.isnan(np.frombuffer(kinds['depth_all_nan'][1].data, np.float32)).all()
    with pytest.raises(ImageConversionError):
        camera_info_to_intrinsics(kinds['info_zero_k'][1])


def test_malformed_messages_follow_every_third_frame_only():
    f, good = fault('malformed'), blobs()
    counts = [len(f.messages(k, good)) for k in range(6)]
    assert counts == [3, 3, 10, 3, 3, 10]
    one = fault('malformed:depth_all_nan')
    extra = one.messages(2, good)[3:]
    assert [i for i, _ in extra] == [2]
    assert deserialize_message(bytes(extra[0][1]), Image).encoding == '32FC1'


def test_window_faults_change_only_the_window():
    good = blobs()
    start, end = COUNT // 3, COUNT // 3 + int(faults.WINDOW_S * RATE)
    for name in ('depth_gap', 'color_only', 'depth_only', 'info_resize'):
        f = fault(name)
        assert f.window == (start, end)
        assert f.messages(start - 1, good) == list(enumerate(good))
        assert f.messages(end, good) == list(enumerate(good))
        inside = dict(f.messages(start, good))
        if name == 'depth_gap':
            depth = deserialize_message(bytes(inside[2]), Image)
            assert not any(depth.data)
        elif name == 'color_only':
            assert set(inside) == {0, 1}
        elif name == 'depth_only':
            assert set(inside) == {0, 2}
        else:
            assert deserialize_message(bytes(inside[0]), CameraInfo).width == 2 * W


def test_dropout_zeroes_every_third_depth_frame():
    f, good = fault('dropout'), blobs()
    zeroed = [not any(deserialize_message(bytes(dict(f.messages(k, good))[2]), Image).data)
              for k in range(6)]
    assert zeroed == [False, False, True, False, False, True]


def test_stall_then_burst_and_loop_stamps():
    stall = fault('stall')
    start, end = stall.window
    assert end - start == faults.BURST
    assert stall.send_time(start - 1) == pytest.approx((start - 1) / RATE)
    times = [stall.send_time(k) for k in range(start, end)]
    assert times == pytest.approx([start / RATE + faults.WINDOW_S] * faults.BURST)
    assert stall.send_time(end) > stall.send_time(end - 1)
    loop, order = fault('loop'), list(range(COUNT))
    assert loop.index(start, order) == 0 and loop.index(start + 5, order) == 5
    assert loop.stamp(start - 1, 10**12, 10**9) == 10**12          # capture time
    assert 10**9 < loop.stamp(start, 10**12, 10**9) < 10**12       # back near the first one
    assert loop.stamp(start + 1, 10**12, 10**9) > loop.stamp(start, 10**12, 10**9)
    assert len(fault('duplicate').messages(0, blobs())) == 6


def test_an_unknown_fault_is_refused():
    with pytest.raises(ValueError, match='unknown fault'):
        fault('gremlins')
