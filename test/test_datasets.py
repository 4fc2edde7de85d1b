# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

import json
from types import SimpleNamespace

import cv2
from mmdff_ros import image_encodings as E
from mmdff_ros.eval import bags as B
from mmdff_ros.eval import datasets as D
from mmdff_ros.eval.generator import generate_sequence, write_vot_rgbd
import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

W, H = 40, 30


def _rgb(i):
    rng = np.random.default_rng(i)
    return rng.integers(0, 256, (H, W, 3), dtype=np.uint8)


def _mm(i):
    mm = np.full((H, W), 1000 + 10 * i, np.uint16)
    mm[0, :5] = 0  # invalid
    mm[1, 0] = 65000
    return mm


# ----------------------------------------------------------------------------- decoding

def _img(encoding, height, width, step, data, is_bigendian=False):
    """Build a rosbags-style Image: plain fields, data as a numpy uint8 array."""
    return SimpleNamespace(encoding=encoding, height=height, width=width, step=step,
                           is_bigendian=is_bigendian, data=np.frombuffer(data, np.uint8))


def test_rosbags_style_images_decode_with_step_endianness_and_encodings():
    px = np.arange(12, dtype=np.uint16).reshape(3, 4) * 1000
    big = px.astype('>u2').tobytes()
    padded = b''.join(big[r * 8:(r + 1) * 8] + b'\xff\xff' for r in range(3))  # step 10
    out = E.image_to_numpy(_img('16UC1', 3, 4, 10, padded, is_bigendian=True))
    assert out.dtype == np.uint16 and np.array_equal(out, px)
    bgra = np.zeros((2, 2, 4), np.uint8)
    bgra[..., 0] = 255  # blue
    assert E.color_to_rgb(_img('bgra8', 2, 2, 8, bgra.tobytes()))[0, 0].tolist() == [0, 0, 255]
    mono = _img('mono8', 1, 2, 2, bytes([7, 9]))
    assert E.color_to_rgb(mono).tolist() == [[[7, 7, 7], [9, 9, 9]]]
    f = np.array([[1.5, 0.0], [np.inf, -1.0]], np.float32)
    depth = E.depth_to_metres(_img('32FC1', 2, 2, 8, f.tobytes()))
    assert depth[0, 0] == 1.5 and np.isnan(depth).sum() == 3
    with pytest.raises(E.ImageConversionError, match='step'):
        E.image_to_numpy(_img('rgb8', 2, 2, 5, bytes(10)))
    with pytest.raises(E.ImageConversionError, match='unsupported'):
        E.image_to_numpy(_img('yuv422', 2, 2, 4, bytes(8)))
    with pytest.raises(E.ImageConversionError, match='colour image has encoding'):
        E.color_to_rgb(SimpleNamespace(encoding='16UC1'))


def test_ptb_depth_rotation():
    mm = np.array([[0, 1, 1234, 8191]], np.uint16)
    stored = ((mm.astype(np.uint32) << 3) | (mm >> 13)).astype(np.uint16)
    m = D.ptb_depth_to_metres(stored)
    assert np.isnan(m[0, 0]) and np.allclose(m[0, 1:], mm[0, 1:] / 1000.0)


# ----------------------------------------------------------------------------- VOT

def test_vot_round_trip_with_generator(tmp_path):
    seq = generate_sequence('full_occlusion', n_frames=12, size=(160, 120))
    folder = write_vot_rgbd(seq, tmp_path / 'occ')
    loaded = D.load_sequence(folder)
    assert loaded.layout == 'vot' and loaded.name == 'occ' and len(loaded) == 12
    assert loaded.init_box == pytest.approx(seq.boxes[0], abs=1e-4)
    for (frame, box), orig, gt in zip(loaded, seq.frames, seq.boxes):
        assert np.array_equal(frame.color, orig.color)
        assert np.allclose(frame.depth, orig.depth, equal_nan=True, atol=1e-6)
        assert frame.intrinsics.fx == pytest.approx(orig.intrinsics.fx)
        assert frame.stamp == orig.stamp
        assert (box is None) == (gt is None)
    assert D.find_sequences(tmp_path) == [folder]
    # The people scenes' 15 fps stamps survive the VOT layout (timestamps.txt).
    people = write_vot_rgbd(generate_sequence('person_walk_in', n_frames=3, size=(160, 120)),
                            tmp_path / 'walk')
    assert [f.stamp for f, _ in D.load_sequence(people)] == [0.0, 1 / 15, 2 / 15]
    (people / 'timestamps.txt').write_text('0.0\n0.1\n')
    with pytest.raises(D.DatasetError, match='2 stamps for 3 frames'):
        D.load_vot(people)


def _vot_fixture(folder, n=3, gt_lines=None, intrinsics=True):
    (folder / 'color').mkdir(parents=True)
    (folder / 'depth').mkdir()
    for i in range(1, n + 1):
        cv2.imwrite(str(folder / 'color' / f'{i:08d}.png'), _rgb(i)[..., ::-1])
        cv2.imwrite(str(folder / 'depth' / f'{i:08d}.png'), _mm(i))
    lines = gt_lines or ['1,2,10,8'] + ['nan,nan,nan,nan'] * (n - 2) + ['1,1,5,1,5,9,1,9']
    (folder / 'groundtruth.txt').write_text('\n'.join(lines) + '\n')
    if intrinsics:
        (folder / 'intrinsics.txt').write_text('500 501 19.5 14.5\n')
    return folder


def test_vot_fixture_defaults_and_polygons(tmp_path):
    seq = D.load_vot(_vot_fixture(tmp_path / 'a'))
    assert seq.groundtruth == [(1, 2, 10, 8), None, (1, 1, 4, 8)]
    frames = list(seq.frames())
    assert np.array_equal(frames[2].color, _rgb(3))
    assert np.isnan(frames[0].depth[0, 0]) and frames[0].depth[2, 2] == pytest.approx(1.01)
    assert frames[0].depth[1, 0] == pytest.approx(65.0)
    assert frames[1].stamp == pytest.approx(1 / 30)
    assert frames[0].intrinsics == D.Intrinsics(500, 501, 19.5, 14.5)
    with pytest.warns(UserWarning, match='Kinect-v1 defaults'):
        seq = D.load_vot(_vot_fixture(tmp_path / 'b', intrinsics=False))
    assert next(seq.frames()).intrinsics == D.Intrinsics(575.8, 575.8, W / 2, H / 2)


def test_vot_malformed_folders(tmp_path):
    with pytest.raises(D.DatasetError, match='3 ground-truth rows for 4 frames'):
        D.load_vot(_vot_fixture(tmp_path / 'a', n=4, gt_lines=['1,2,3,4'] * 3))
    with pytest.raises(D.DatasetError, match='expected numbers'):
        D.load_vot(_vot_fixture(tmp_path / 'b', gt_lines=['1,2,3,4', 'a,b,c,d', '1,2,3,4']))
    with pytest.raises(D.DatasetError, match='mask'):
        D.load_vot(_vot_fixture(tmp_path / 'c', gt_lines=['m1,2,3'] * 3))
    with pytest.raises(D.DatasetError, match='first frame has no ground-truth'):
        D.load_vot(_vot_fixture(tmp_path / 'd', gt_lines=['nan,nan,nan,nan'] * 3))
    folder = _vot_fixture(tmp_path / 'e')
    (folder / 'depth' / '00000003.png').unlink()
    with pytest.raises(D.DatasetError, match='3 colour images but 2 depth'):
        D.load_vot(folder)
    folder = _vot_fixture(tmp_path / 'f')
    (folder / 'depth' / '00000002.png').write_bytes(b'not a png')
    seq = D.load_vot(folder)
    with pytest.raises(D.DatasetError, match='cannot read image'):
        list(seq.frames())
    with pytest.raises(D.DatasetError, match='not a sequence'):
        D.load_sequence(tmp_path)
    with pytest.raises(D.DatasetError, match='does not exist'):
        D.load_sequence(tmp_path / 'nope')


# ----------------------------------------------------------------------------- PTB

def _ptb_fixture(folder, n=3):
    (folder / 'rgb').mkdir(parents=True)
    (folder / 'depth').mkdir()
    its = [1000000 + 33333 * i for i in range(n)]
    dts = [t + 500 for t in its]
    for i in range(n):
        cv2.imwrite(str(folder / 'rgb' / f'r-{its[i]}-{i + 1}.png'), _rgb(i)[..., ::-1])
        mm = _mm(i).astype(np.uint32)
        stored = ((mm << 3) | (mm >> 13)) & 0xFFFF  # PTB's 3-bit circular shift
        cv2.imwrite(str(folder / 'depth' / f'd-{dts[i]}-{i + 2}.png'), stored.astype(np.uint16))
    meta = {'K': [[520.0, 0, 19.0], [0, 521.0, 14.0], [0, 0, 1]], 'length': n,
            'imageTimestamp': its, 'imageFrameID': list(range(1, n + 1)),
            'depthTimestamp': dts, 'depthFrameID': list(range(2, n + 2))}
    (folder / 'frames.json').write_text(json.dumps(meta))
    (folder / f'{folder.name}.txt').write_text('3,4,10,12\nNaN,NaN,NaN,NaN\n5,4,10,12\n')
    (folder / 'init.txt').write_text('3,4,10,12\n')
    return folder


def test_ptb_fixture(tmp_path):
    seq = D.load_sequence(_ptb_fixture(tmp_path / 'bear_front'))
    assert seq.layout == 'ptb' and seq.name == 'bear_front'
    assert seq.groundtruth == [(3, 4, 10, 12), None, (5, 4, 10, 12)]
    assert seq.init_box == (3, 4, 10, 12)
    items = list(seq)
    frame, _ = items[1]
    assert np.array_equal(frame.color, _rgb(1))
    assert np.isnan(frame.depth[0, 0]) and frame.depth[2, 2] == pytest.approx(1.01)
    assert frame.depth[1, 0] == pytest.approx(65.0)
    assert frame.intrinsics == D.Intrinsics(520.0, 521.0, 19.0, 14.0)
    assert [f.stamp for f, _ in items] == pytest.approx([0, 0.033333, 0.066666])


def test_ptb_malformed(tmp_path):
    folder = _ptb_fixture(tmp_path / 'x')
    next((folder / 'rgb').iterdir()).unlink()
    with pytest.raises(D.DatasetError, match='missing'):
        D.load_ptb(folder)
    folder = _ptb_fixture(tmp_path / 'y')
    (folder / 'frames.json').write_text('{"K": [1, 2]}')
    with pytest.raises(D.DatasetError, match='3x3'):
        D.load_ptb(folder)
    folder = _ptb_fixture(tmp_path / 'z')
    (folder / 'z.txt').unlink()
    with pytest.raises(D.DatasetError, match='not found'):
        D.load_ptb(folder)


def _ptb_partial(folder):
    """
    Write a folder like PTB's bear_front.

    frames.json lists 5 frames, the image stream repeats a frame (same id and timestamp twice),
    ground truth has 5 columns, a NaN row and only 3 rows.
    """
    (folder / 'rgb').mkdir(parents=True)
    (folder / 'depth').mkdir()
    ids, its = [1, 2, 2, 3, 4], [1000000, 1033333, 1033333, 1066666, 1100000]
    dids, dts = [1, 2, 3, 4, 5], [1000500, 1033833, 1050000, 1067166, 1100500]
    for n, t in zip(ids, its):
        cv2.imwrite(str(folder / 'rgb' / f'r-{t}-{n}.png'), _rgb(n)[..., ::-1])
    for n, t in zip(dids, dts):
        mm = _mm(n).astype(np.uint32)
        cv2.imwrite(str(folder / 'depth' / f'd-{t}-{n}.png'),
                    (((mm << 3) | (mm >> 13)) & 0xFFFF).astype(np.uint16))
    meta = {'K': [[520.0, 0, 19.0], [0, 521.0, 14.0], [0, 0, 1]], 'length': 5,
            'imageTimestamp': its, 'imageFrameID': ids, 'depthTimestamp': dts,
            'depthFrameID': dids}
    (folder / 'frames.json').write_text(json.dumps(meta))
    (folder / f'{folder.name}.txt').write_text('3,4,10,12,0\nNaN,NaN,NaN,NaN,1\n5,4,10,12,0\n')
    return folder


def test_ptb_fewer_groundtruth_rows_than_frames_scores_the_labelled_frames(tmp_path):
    folder = _ptb_partial(tmp_path / 'bear_front')
    with pytest.warns(UserWarning, match='3 ground-truth rows for 5 frames; the last 2 frames'):
        seq = D.load_sequence(folder)
    assert len(seq) == 3 and seq.left_out == 2
    assert seq.groundtruth == [(3, 4, 10, 12), None, (5, 4, 10, 12)]
    items = list(seq)
    assert len(items) == 3
    # the repeated image (id 2 listed twice) is read for both entries; depth keeps its own ids
    assert np.array_equal(items[1][0].color, _rgb(2))
    assert np.array_equal(items[2][0].color, _rgb(2))
    assert items[2][0].depth[2, 2] == pytest.approx(1.03)
    assert [f.stamp for f, _ in items] == pytest.approx([0, 0.033333, 0.033333])

    from mmdff_ros.eval import evaluate as E
    from mmdff_ros.frame import TrackResult, TRACKING

    class Still:

        def initialize(self, frame, box):
            self.box = tuple(box)
            return TrackResult(box=self.box, score=1.0, state=TRACKING)

        def track(self, frame):
            return TrackResult(box=self.box, score=1.0, state=TRACKING)
    summary = E.evaluate([seq], tmp_path / 'out', 'still', E.build_params(device='cpu'),
                         tracker_factory=lambda name, params: Still(), progress=False,
                         quiet=True)
    assert summary['sequences']['bear_front']['frames'] == 3
    assert summary['sequences']['bear_front']['frames_left_out'] == 2
    assert summary['overall']['frames_left_out'] == 2
    assert 'left out (no ground truth): bear_front 2 frames' in E.format_table(summary)


def test_ptb_more_groundtruth_rows_than_frames_is_refused(tmp_path):
    folder = _ptb_partial(tmp_path / 'x')
    (folder / 'x.txt').write_text('3,4,10,12\n' * 6)
    with pytest.raises(D.DatasetError, match='6 ground-truth rows for 5 frames'):
        D.load_ptb(folder)


# ----------------------------------------------------------------------------- rosbag2

def _write_bag(path, storage, *, depth_encoding='16UC1', drop_depth=(), info=True):
    store = get_typestore(Stores.ROS2_JAZZY)
    Image = store.types['sensor_msgs/msg/Image']
    Info = store.types['sensor_msgs/msg/CameraInfo']
    Header = store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']
    RoI = store.types['sensor_msgs/msg/RegionOfInterest']
    with Writer(path, version=9, storage_plugin=storage) as writer:
        c_col = writer.add_connection('/cam/color/image_raw', B.IMAGE_TYPE, typestore=store)
        c_dep = writer.add_connection('/cam/depth/image_raw', B.IMAGE_TYPE, typestore=store)
        c_inf = writer.add_connection('/cam/color/camera_info', B.INFO_TYPE, typestore=store)
        for i in range(4):
            t_ns = 1_000_000_000 + i * 33_333_333

            def header(offset_ns=0):
                sec, ns = divmod(t_ns + offset_ns, 10**9)
                return Header(stamp=Time(sec=sec, nanosec=ns), frame_id='cam')
            if info:
                k = np.array([510.0, 0, 19.5, 0, 511.0, 14.5, 0, 0, 1])
                writer.write(c_inf, t_ns, store.serialize_cdr(Info(
                    header=header(), height=H, width=W, distortion_model='plumb_bob',
                    d=np.zeros(5), k=k, r=np.eye(3).reshape(-1), p=np.zeros(12), binning_x=0,
                    binning_y=0, roi=RoI(x_offset=0, y_offset=0, height=0, width=0,
                                         do_rectify=False)), B.INFO_TYPE))
            bgr = np.zeros((H, W * 3 + 4), np.uint8)  # padded rows: step = 3W + 4
            bgr[:, :W * 3] = _rgb(i)[..., ::-1].reshape(H, -1)
            writer.write(c_col, t_ns, store.serialize_cdr(Image(
                header=header(), height=H, width=W, encoding='bgr8', is_bigendian=0,
                step=W * 3 + 4, data=bgr.reshape(-1)), B.IMAGE_TYPE))
            if i in drop_depth:
                continue
            if depth_encoding == '16UC1':
                data, step, big = _mm(i).astype('>u2').tobytes(), W * 2, 1
            else:
                data, step, big = (_mm(i) / 1000.0).astype('<f4').tobytes(), W * 4, 0
            writer.write(c_dep, t_ns + 5_000_000, store.serialize_cdr(Image(
                header=header(5_000_000), height=H, width=W, encoding=depth_encoding,
                is_bigendian=big, step=step, data=np.frombuffer(data, np.uint8)), B.IMAGE_TYPE))
    return path


@pytest.mark.parametrize('storage,encoding', [(StoragePlugin.MCAP, '16UC1'),
                                              (StoragePlugin.SQLITE3, '32FC1')])
def test_bag_with_groundtruth(tmp_path, storage, encoding):
    bag = _write_bag(tmp_path / 'rec', storage, depth_encoding=encoding)
    gt = tmp_path / 'gt.txt'
    gt.write_text('1,2,10,8\n1,2,10,8\nnan,nan,nan,nan\n2,2,10,8\n')
    seq = D.load_sequence(bag, groundtruth=gt)
    assert seq.layout == 'bag' and len(seq) == 4
    items = list(seq)
    assert len(items) == 4
    for i, (frame, box) in enumerate(items):
        assert np.array_equal(frame.color, _rgb(i))
        assert frame.depth[2, 2] == pytest.approx(1.0 + 0.01 * i) and np.isnan(frame.depth[0, 0])
        assert frame.stamp == pytest.approx(1.0 + i * 0.033333333)
        assert frame.intrinsics == D.Intrinsics(510.0, 511.0, 19.5, 14.5)
    assert items[2][1] is None


def test_bag_pairing_and_errors(tmp_path):
    bag = _write_bag(tmp_path / 'rec', StoragePlugin.MCAP, drop_depth=(1,), info=False)
    gt = tmp_path / 'gt.txt'
    gt.write_text('1,2,10,8\n' * 3)
    with pytest.warns(UserWarning) as record:
        seq = B.load_bag(bag, gt)
        frames = list(seq.frames())
    messages = ' '.join(str(w.message) for w in record)
    assert '1 colour images have no depth' in messages and 'Kinect-v1' in messages
    assert [f.stamp for f in frames] == pytest.approx([1.0, 1.066666667, 1.1])
    assert np.array_equal(frames[1].color, _rgb(2))
    with pytest.raises(D.DatasetError, match='no colour/depth pair'):
        B.load_bag(bag, gt, slop=0.001)
    with pytest.raises(D.DatasetError, match='ground-truth file'):
        D.load_sequence(bag)
    with pytest.raises(D.DatasetError, match='no sensor_msgs/msg/Image topic'):
        B.load_bag(bag, gt, color_topic='/nope')
    gt.write_text('1,2,10,8\n' * 4)
    with pytest.warns(UserWarning), \
            pytest.raises(D.DatasetError, match='4 ground-truth rows for 3'):
        B.load_bag(bag, gt)


def test_bag_pairs_colour_and_depth_exactly_as_the_node_does(tmp_path):
    """The loader and the node's ApproximateTimeSync pair the same stamp stream identically."""
    from mmdff_ros.sync import ApproximateTimeSync
    store = get_typestore(Stores.ROS2_JAZZY)
    Image, Header = store.types['sensor_msgs/msg/Image'], store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']
    ms = 1_000_000
    rng = np.random.default_rng(5)
    arrivals = []  # (receive ns, 0 colour | 1 depth, index in its stream, header stamp ns)
    for k in range(40):
        t = 1000 * ms + k * 33 * ms
        arrivals.append((t + int(rng.integers(0, 4 * ms)), 0, k, t))
        if k % 9 == 4:
            continue  # a lost depth image
        offset = 20 * ms if k == 7 else int(rng.integers(-6, 7)) * ms  # k = 7: exactly slop
        arrivals.append((t + int(rng.integers(0, 12 * ms)), 1, k, t + offset))
    # a stalled depth stream: colours 40..54 pile up past the queue, then their depths arrive
    for k in range(40, 55):
        t = 1000 * ms + k * 33 * ms
        arrivals.append((t, 0, k, t))
        arrivals.append((t + 600 * ms, 1, k, t + 2 * ms))
    arrivals.sort()
    path = tmp_path / 'jitter'
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = [writer.add_connection(f'/cam/{kind}/image_raw', B.IMAGE_TYPE, typestore=store)
                 for kind in ('color', 'depth')]
        for received, which, k, stamp in arrivals:
            sec, nanosec = divmod(stamp, 10**9)
            header = Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id='cam')
            if which == 0:
                msg = Image(header=header, height=2, width=2, encoding='rgb8', is_bigendian=0,
                            step=6, data=np.full(12, k, np.uint8))
            else:
                msg = Image(header=header, height=2, width=2, encoding='16UC1', is_bigendian=0,
                            step=4, data=np.full(4, 1000 + k, '<u2').view(np.uint8))
            writer.write(conns[which], received, store.serialize_cdr(msg, B.IMAGE_TYPE))

    node_pairs = []  # what the node's synchronizer fires for the same arrivals
    sync = ApproximateTimeSync(2, 10, 0.02, lambda c, d: node_pairs.append((c, d)))
    for _, which, k, stamp in arrivals:
        sync.add(which, stamp, k)
    assert (7, 7) not in node_pairs  # a spread of exactly slop never pairs (strict <)
    assert sync.dropped[0] > 0       # the stall evicted colours
    assert len(node_pairs) > 30

    gt = tmp_path / 'gt.txt'
    gt.write_text('1,1,1,1\n' * len(node_pairs))
    with pytest.warns(UserWarning, match='have no depth'):
        seq = B.load_bag(path, gt, slop=0.02, queue_size=10)
        loaded = [(int(f.color[0, 0, 0]), int(round(f.depth[0, 0] * 1000)) - 1000)
                  for f in seq.frames()]
    assert loaded == sorted(node_pairs)
