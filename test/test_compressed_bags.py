# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Bags with image_transport compressed topics.

seq2bag --compressed, and the bag loader's topic choice on RealSense / Azure Kinect / openni2
recordings.
"""
from mmdff_ros.compressed import depth_to_compressed_depth, rgb_to_compressed
from mmdff_ros.eval import bags as B
from mmdff_ros.eval import datasets as D
from mmdff_ros.frame import Frame, Intrinsics
from mmdff_ros.ros.seq2bag import main as seq2bag_main
from mmdff_ros.ros.seq2bag import write_bag
from mmdff_ros.ros.topics import input_topics
import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

H, W = 30, 40
K = Intrinsics(50.0, 51.0, 19.5, 14.5)


def _frames(n=4):
    y, x = np.mgrid[0:H, 0:W]
    out = []
    for i in range(n):
        color = np.stack([(x * 6 + i * 10) % 256, y * 8, np.full_like(x, 90)], -1)
        depth = (1.0 + 0.01 * x + 0.02 * y + 0.1 * i).astype(np.float32)
        depth[:3, :3] = np.nan
        out.append(Frame(color.astype(np.uint8), depth, K, 0.0))
    return out


@pytest.mark.parametrize('depth_encoding', ['16UC1', '32FC1'])
def test_compressed_bag_loads_like_the_raw_bag(tmp_path, depth_encoding):
    frames = _frames()
    gt = D.write_groundtruth(tmp_path / 'gt.txt', [(5, 5, 10, 8)] * len(frames))
    raw, comp = tmp_path / 'raw', tmp_path / 'comp'
    write_bag(frames, raw, depth_encoding=depth_encoding, stamps='synthetic')
    summary = write_bag(frames, comp, depth_encoding=depth_encoding, stamps='synthetic',
                        compressed=True)
    assert summary.topics == input_topics('', compressed=True)
    assert summary.topics['color'] == '/color/image_raw/compressed'
    assert summary.topics['depth'] == '/depth/image_raw/compressedDepth'
    a, b = list(B.load_bag(raw, gt).frames()), list(B.load_bag(comp, gt).frames())
    assert len(a) == len(b) == len(frames)
    for fa, fb in zip(a, b):
        assert fa.stamp == fb.stamp and fa.intrinsics == fb.intrinsics == K
        assert np.abs(fa.color.astype(int) - fb.color).mean() < 3.0  # JPEG, quality 95
        assert np.array_equal(np.isnan(fa.depth), np.isnan(fb.depth))
        valid = np.isfinite(fa.depth)
        if depth_encoding == '16UC1':
            assert np.array_equal(fa.depth[valid], fb.depth[valid])  # PNG: lossless
        else:  # inverse-depth quantisation: one code step is d^2 / 10100 m
            step = fa.depth[valid] ** 2 / 10100.0
            assert np.all(np.abs(fa.depth[valid] - fb.depth[valid]) <= step * 1.001 + 1e-6)


def test_seq2bag_cli_compressed(tmp_path, capsys):
    """seq2bag --compressed on a VOT-RGBD folder; evaluate's loader reads the result back."""
    import cv2
    vot = tmp_path / 'vot'
    (vot / 'color').mkdir(parents=True)
    (vot / 'depth').mkdir()
    for i, frame in enumerate(_frames(3), start=1):
        cv2.imwrite(str(vot / 'color' / f'{i:08d}.png'), frame.color[..., ::-1])
        mm = np.nan_to_num(frame.depth * 1000.0).astype(np.uint16)
        cv2.imwrite(str(vot / 'depth' / f'{i:08d}.png'), mm)
    (vot / 'groundtruth.txt').write_text('5,5,10,8\n' * 3)
    (vot / 'intrinsics.txt').write_text('50 51 19.5 14.5')
    out = tmp_path / 'bag'
    assert seq2bag_main([str(vot), str(out), '--compressed', '--namespace', '/camera',
                         '--jpeg-quality', '90']) == 0
    assert 'compressed' in capsys.readouterr().out
    seq = D.load_sequence(out, out / 'groundtruth.txt')
    frames = list(seq.frames())
    assert len(frames) == 3 and frames[0].intrinsics == K
    mm0 = np.nan_to_num(_frames(1)[0].depth * 1000.0).astype(np.uint16)
    assert np.array_equal(np.nan_to_num(frames[0].depth * 1000.0).round().astype(np.uint16),
                          mm0)
    assert seq2bag_main([str(vot), str(tmp_path / 'b2'), '--compressed',
                         '--jpeg-quality', '0']) == 2


def _write_recording(path, topics: dict, n=3, size=None):
    """
    Write a bag with ``topics`` {name: kind}.

    kind is colour, depth, depth_small (another size), info, info_depth (another K), junk
    (CompressedImage that is no image) or tf_static.
    """
    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    Header, Time = T['std_msgs/msg/Header'], T['builtin_interfaces/msg/Time']
    rgb = _frames(1)[0].color
    mm = np.full((H, W), 1500, np.uint16)
    types = {'colour': B.COMPRESSED_TYPE, 'depth': B.COMPRESSED_TYPE,
             'depth_small': B.COMPRESSED_TYPE, 'junk': B.COMPRESSED_TYPE,
             'info': B.INFO_TYPE, 'info_depth': B.INFO_TYPE,
             'tf_static': 'tf2_msgs/msg/TFMessage'}
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {t: writer.add_connection(t, types[k], typestore=store)
                 for t, k in topics.items()}
        for i in range(n):
            t_ns = 2_000_000_000 + i * 33_333_333
            header = Header(stamp=Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id='c')
            for topic, kind in topics.items():
                if kind == 'tf_static':
                    if i == 0:
                        msg = T['tf2_msgs/msg/TFMessage'](transforms=[])
                        writer.write(conns[topic], t_ns, store.serialize_cdr(msg, types[kind]))
                    continue
                if kind in ('info', 'info_depth'):
                    fx, fy = (50.0, 51.0) if kind == 'info' else (30.0, 30.0)
                    msg = T[B.INFO_TYPE](
                        header=header, height=H, width=W, distortion_model='plumb_bob',
                        d=np.zeros(5), k=np.array([fx, 0, 19.5, 0, fy, 14.5, 0, 0, 1.0]),
                        r=np.eye(3).reshape(-1), p=np.zeros(12), binning_x=0, binning_y=0,
                        roi=T['sensor_msgs/msg/RegionOfInterest'](
                            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))
                else:
                    if kind == 'colour':
                        fmt, data = rgb_to_compressed(rgb)
                    elif kind == 'depth':
                        fmt, data = depth_to_compressed_depth(mm)
                    elif kind == 'depth_small':
                        fmt, data = depth_to_compressed_depth(mm[::2, ::2])
                    else:
                        fmt, data = 'rgb8; jpeg compressed bgr8', b'not an image'
                    msg = T[B.COMPRESSED_TYPE](header=header, format=fmt,
                                               data=np.frombuffer(data, np.uint8))
                writer.write(conns[topic], t_ns, store.serialize_cdr(msg, types[kind]))
    return path


REALSENSE = {  # realsense2_camera with align_depth.enable:=true, image_transport plugins on
    '/camera/camera/color/image_raw/compressed': 'colour',
    '/camera/camera/color/image_raw/compressedDepth': 'junk',
    '/camera/camera/color/camera_info': 'info',
    '/camera/camera/aligned_depth_to_color/image_raw/compressedDepth': 'depth',
    '/camera/camera/aligned_depth_to_color/image_raw/compressed': 'junk',
    '/camera/camera/aligned_depth_to_color/camera_info': 'info',
    '/camera/camera/depth/image_rect_raw/compressedDepth': 'depth_small',
    '/camera/camera/depth/camera_info': 'info_depth',
    '/camera/camera/infra1/image_rect_raw/compressed': 'junk',
    '/tf_static': 'tf_static',
}


def test_realsense_recording_picks_colour_aligned_depth_and_colour_info(tmp_path):
    bag = _write_recording(tmp_path / 'rs', REALSENSE)
    gt = D.write_groundtruth(tmp_path / 'gt.txt', [(5, 5, 10, 8)] * 3)
    seq = D.load_sequence(bag, gt)
    frames = list(seq.frames())
    assert len(frames) == 3
    assert frames[0].intrinsics == K  # the colour camera_info, not the depth one (f = 30)
    assert frames[0].depth.shape == (H, W) and frames[0].depth[5, 5] == pytest.approx(1.5)
    assert np.abs(frames[0].color.astype(int) - _frames(1)[0].color).mean() < 3.0


def test_bare_mcap_file_and_named_topics(tmp_path):
    bag = _write_recording(tmp_path / 'rs', REALSENSE)
    gt = D.write_groundtruth(tmp_path / 'gt.txt', [(5, 5, 10, 8)] * 3)
    (mcap,) = bag.glob('*.mcap')
    lone = mcap.rename(tmp_path / 'lone.mcap')  # a bare file, as `ros2 bag play` accepts
    assert D.is_bag(lone)
    seq = B.load_bag(lone, gt)
    assert seq.name == 'lone' and len(list(seq.frames())) == 3
    mcap = lone.rename(mcap)
    seq = B.load_bag(mcap, gt, depth_topic='/camera/camera/depth/image_rect_raw/compressedDepth',
                     info_topic='/camera/camera/depth/camera_info')
    with pytest.raises(D.DatasetError, match='registered'):  # unaligned depth: another size
        list(seq.frames())
    with pytest.raises(D.DatasetError, match='for the depth stream'):
        B.load_bag(bag, gt, depth_topic='/camera/camera/color/image_raw/compressed')
    with pytest.raises(D.DatasetError, match='camera_info'):
        B.load_bag(bag, gt, info_topic='/nope')


def _pick(names, kind):
    topics = {t: (B.COMPRESSED_TYPE if t.endswith(('/compressed', '/compressedDepth'))
                  else B.IMAGE_TYPE) for t in names}
    return B._pick_topic(topics, None, kind, D.Path('bag'))


def test_conventional_names_of_other_drivers():
    azure = ['/rgb/image_raw', '/depth/image_raw', '/depth_to_rgb/image_raw', '/ir/image_raw',
             '/rgb/image_raw/compressed', '/depth_to_rgb/image_raw/compressedDepth']
    assert _pick(azure, 'colour') == '/rgb/image_raw'  # raw preferred over its compressed
    assert _pick(azure, 'depth') == '/depth_to_rgb/image_raw'
    openni2 = ['/camera/rgb/image_raw/compressed', '/camera/depth/image_raw/compressedDepth',
               '/camera/depth_registered/image_raw/compressedDepth',
               '/camera/ir/image/compressed']
    assert _pick(openni2, 'colour') == '/camera/rgb/image_raw/compressed'
    assert _pick(openni2, 'depth') == '/camera/depth_registered/image_raw/compressedDepth'
    kinect_ros2 = ['/kinect/image_raw', '/kinect/depth/image_raw']
    assert _pick(kinect_ros2, 'colour') == '/kinect/image_raw'
    assert _pick(kinect_ros2, 'depth') == '/kinect/depth/image_raw'
    with pytest.raises(D.DatasetError, match='candidates'):  # two cameras: say which
        _pick(['/a/color/image_raw', '/b/color/image_raw', '/a/depth/image_raw'], 'colour')


def test_evaluate_tracks_a_compressed_bag_like_the_raw_bag(tmp_path):
    """
    Track the same success on a raw and on a compressed bag of one generated sequence.

    The real tracker; the compressed bag holds JPEG colour and compressedDepth PNG depth.
    """
    from mmdff_ros.eval import evaluate as E
    from mmdff_ros.eval.generator import generate_sequence, write_vot_rgbd
    seq = D.load_sequence(write_vot_rgbd(generate_sequence('translation', n_frames=10,
                                                           size=(320, 240)), tmp_path / 'vot'))
    gt = D.write_groundtruth(tmp_path / 'gt.txt', seq.groundtruth)
    results = {}
    for name, compressed in (('raw', False), ('compressed', True)):
        bag = tmp_path / name
        write_bag(seq.frames(), bag, namespace='/camera/camera', compressed=compressed)
        summary = E.evaluate([D.load_sequence(bag, gt)], tmp_path / f'out_{name}', 'mmdff',
                             E.build_params(device='cpu'), progress=False, quiet=True)
        results[name] = summary['sequences'][name]
    assert results['raw']['frames'] == results['compressed']['frames'] == 10
    assert results['raw']['success_rate'] > 0.9
    assert results['compressed']['success_rate'] >= results['raw']['success_rate'] - 0.1
