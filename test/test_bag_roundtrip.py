# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""seq2bag round trip: generated frames -> rosbag2 (MCAP, sqlite3) -> read back identically."""
import math

from mmdff_ros.eval.datasets import load_sequence
from mmdff_ros.eval.generator import generate_sequence, write_vot_rgbd
from mmdff_ros.frame import Frame
from mmdff_ros.ros.image_conversion import camera_info_to_intrinsics, color_to_rgb, depth_to_metres
from mmdff_ros.ros.seq2bag import encode_depth, main, Seq2BagError, write_bag
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores
from sensor_msgs.msg import CameraInfo, Image
import yaml

N = 4


@pytest.fixture(scope='module')
def seq():
    return generate_sequence('full_occlusion', n_frames=N, size=(96, 72))


def _read(path):
    """{topic: [(bag time ns, rclpy message)]} via rosbags Reader + rclpy deserialisation."""
    classes = {'sensor_msgs/msg/Image': Image, 'sensor_msgs/msg/CameraInfo': CameraInfo}
    out = {}
    with Reader(path) as reader:
        for conn, t_ns, raw in reader.messages():
            out.setdefault(conn.topic, []).append(
                (t_ns, deserialize_message(bytes(raw), classes[conn.msgtype])))
    return out


def _ns(stamp):
    return stamp.sec * 10**9 + stamp.nanosec


def _expected_mm(depth_m):
    """REP 118 16UC1 pixel by pixel: round(m * 1000), 0 where invalid or unrepresentable."""
    out = np.zeros(depth_m.shape, np.uint16)
    for (r, c), z in np.ndenumerate(depth_m):
        if math.isfinite(z) and 0 < z <= 65.535:
            out[r, c] = int(math.floor(z * 1000.0 + 0.5))
    return out


@pytest.mark.parametrize('storage,identifier', [('mcap', 'mcap'), ('sqlite3', 'sqlite3')])
def test_roundtrip_16uc1(tmp_path, seq, storage, identifier):
    path = tmp_path / 'bag'
    summary = write_bag(seq.frames, path, storage=storage, namespace='/camera')
    meta = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == identifier
    assert meta['message_count'] == 3 * N

    msgs = _read(path)
    assert set(msgs) == {'/camera/color/image_raw', '/camera/depth/image_raw',
                         '/camera/color/camera_info'}
    # The generator's stamps start at 0 ("unset" in ROS), so auto mode synthesises 30 Hz.
    want = [10**9 + round(i * 1e9 / 30.0) for i in range(N)]
    assert (summary.frames, summary.start_ns, summary.end_ns) == (N, want[0], want[-1])
    for topic, items in msgs.items():
        assert [t for t, _ in items] == want, topic  # bag time = header stamp
        assert [_ns(m.header.stamp) for _, m in items] == want, topic
        assert all(m.header.frame_id == 'camera_color_optical_frame' for _, m in items)

    for i, frame in enumerate(seq.frames):
        color = msgs['/camera/color/image_raw'][i][1]
        depth = msgs['/camera/depth/image_raw'][i][1]
        info = msgs['/camera/color/camera_info'][i][1]
        assert color.encoding == 'rgb8' and depth.encoding == '16UC1'
        assert (color.width, color.height) == (96, 72) == (info.width, info.height)
        np.testing.assert_array_equal(color_to_rgb(color), frame.color)
        mm = np.frombuffer(bytes(depth.data), '<u2').reshape(72, 96)
        np.testing.assert_array_equal(mm, _expected_mm(frame.depth))
        back = depth_to_metres(depth)
        np.testing.assert_array_equal(np.isnan(back), np.isnan(frame.depth))
        assert np.nanmax(np.abs(back - frame.depth)) <= 0.0005 + 1e-6  # mm quantisation
        k = frame.intrinsics
        assert camera_info_to_intrinsics(info) == k
        np.testing.assert_array_equal(info.k, [k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1])
        np.testing.assert_array_equal(info.p, [k.fx, 0, k.cx, 0, 0, k.fy, k.cy, 0, 0, 0, 1, 0])
        assert info.distortion_model == 'plumb_bob' and list(info.d) == [0.0] * 5


def test_roundtrip_32fc1_sequence_stamps_and_rosbags_reader(tmp_path, seq):
    """32FC1 is lossless; positive increasing stamps are kept; rosbags' own CDR agrees."""
    frames = [Frame(f.color, f.depth, f.intrinsics, 100.0 + 0.04 * i)
              for i, f in enumerate(seq.frames)]
    path = tmp_path / 'bag'
    write_bag(frames, path, depth_encoding='32FC1', frame_id='cam')
    want = [round((100.0 + 0.04 * i) * 1e9) for i in range(N)]
    msgs = _read(path)
    for i, (t, depth) in enumerate(msgs['/depth/image_raw']):
        assert t == want[i] and depth.encoding == '32FC1' and depth.header.frame_id == 'cam'
        np.testing.assert_array_equal(depth_to_metres(depth), frames[i].depth)  # NaN == NaN
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with Reader(path) as reader:
        conn = next(c for c in reader.connections if c.topic == '/color/image_raw')
        raw = next(raw for _, _, raw in reader.messages(connections=[conn]))
        pure = typestore.deserialize_cdr(raw, conn.msgtype)
    assert (pure.encoding, pure.width, pure.height) == ('rgb8', 96, 72)
    np.testing.assert_array_equal(pure.data.reshape(72, 96, 3), frames[0].color)


def test_encode_depth_edges():
    # 1.0625 m is exactly 1062.5 mm in float32: halves round up; 65.535 m is the largest uint16.
    d = np.array([[np.nan, 0.0, -1.0, np.inf, 70.0],
                  [0.0004, 1.0625, 1.2346, 65.535, 65.6]], np.float32)
    np.testing.assert_array_equal(encode_depth(d), [[0, 0, 0, 0, 0], [0, 1063, 1235, 65535, 0]])
    np.testing.assert_array_equal(encode_depth(d), _expected_mm(d))
    f = encode_depth(d, '32FC1')
    assert np.isnan(f[0, :4]).all() and f[0, 4] == 70.0 and f[1, 2] == np.float32(1.2346)


def test_stamp_modes_and_bad_options(tmp_path, seq):
    def stamps(frames, **kw):
        path = tmp_path / f'bag{len(list(tmp_path.iterdir()))}'
        write_bag(frames, path, **kw)
        return [t for t, _ in _read(path)['/color/image_raw']]

    frames = seq.frames[:2]
    at = [Frame(f.color, f.depth, f.intrinsics, s) for f, s in zip(frames, (3.0, 3.5))]
    assert stamps(frames, rate=10.0, start=2.0) == [2 * 10**9, 2_100_000_000]
    assert stamps(at) == [3 * 10**9, 3_500_000_000]
    assert stamps(at, stamps='synthetic') == [10**9, 10**9 + round(1e9 / 30)]
    same = [Frame(f.color, f.depth, f.intrinsics, 3.0) for f in frames]
    with pytest.raises(Seq2BagError, match='frame 1: timestamp 3.0 s is not after'):
        write_bag(same, tmp_path / 'e')
    assert not (tmp_path / 'e').exists()  # no half-written bag left behind
    with pytest.raises(Seq2BagError, match='rate'):
        write_bag(frames, tmp_path / 'f', stamps='synthetic', rate=0.0)
    with pytest.raises(Seq2BagError, match='no frames'):
        write_bag([], tmp_path / 'a')
    assert not (tmp_path / 'a').exists()
    with pytest.raises(Seq2BagError, match='storage'):
        write_bag(frames, tmp_path / 'b', storage='rosbag1')
    with pytest.raises(Seq2BagError, match='depth encoding'):
        write_bag(frames, tmp_path / 'c', depth_encoding='16UC3')
    (tmp_path / 'd').mkdir()
    with pytest.raises(Seq2BagError, match='exists'):
        write_bag(frames, tmp_path / 'd')


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_cli_vot_folder_to_bag_read_by_the_eval_loader(tmp_path, seq, storage):
    """seq2bag on a VOT-RGBD folder; EVAL's bag loader gives back the folder's frames and GT."""
    write_vot_rgbd(seq, tmp_path / 'vot')
    bag = tmp_path / 'bag'
    assert main([str(tmp_path / 'vot'), str(bag), '--storage', storage,
                 '--namespace', '/camera']) == 0
    vot = load_sequence(tmp_path / 'vot')
    back = load_sequence(bag, bag / 'groundtruth.txt')
    assert len(back) == len(vot) == N
    for i, ((fv, gv), (fb, gb)) in enumerate(zip(vot, back)):
        np.testing.assert_array_equal(fb.color, fv.color)
        np.testing.assert_array_equal(fb.depth, fv.depth)  # mm in both: exact, NaN where 0
        assert fb.intrinsics == fv.intrinsics
        assert fb.stamp == pytest.approx(1.0 + i / 30.0, abs=1e-9)
        assert (gb is None) == (gv is None)
        if gv is not None:
            np.testing.assert_allclose(gb, gv, atol=1e-4)
    assert main([str(tmp_path / 'vot'), str(bag)]) == 2  # exists: refused, bag untouched
    assert main([str(tmp_path / 'missing'), str(tmp_path / 'bag2')]) == 2
