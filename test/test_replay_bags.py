# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""replay on a camera-like recording: /tf_static, compressed images, a type not installed here."""
import time
from types import SimpleNamespace

from mmdff_ros.compressed import compressed_depth_to_metres, compressed_to_rgb, \
    depth_to_compressed_depth, rgb_to_compressed
from mmdff_ros.ros.replay import BagPlayer, publisher_qos, ReplayError
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, \
    QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores
from sensor_msgs.msg import CompressedImage
from built_interfaces import require  # noqa: I100
from test_replay import _play

require('tf2_msgs')  # a camera recording's /tf_static: the test environment must have it
N = 4
COLOR = '/camera/color/image_raw/compressed'
DEPTH = '/camera/depth/image_raw/compressedDepth'
_ZERO = QosTime(0, 0)


def _qos(reliability, durability, depth=5):
    return Qos(QosHistory.KEEP_LAST, depth, reliability, durability, _ZERO, _ZERO,
               QosLiveliness.AUTOMATIC, _ZERO, False)


LATCHED = _qos(QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, 7)
SENSOR = _qos(QosReliability.BEST_EFFORT, QosDurability.VOLATILE)


def _rgb(i):
    y, x = np.mgrid[0:24, 0:32]
    return np.stack([x * 8, y * 10, np.full_like(x, 40 * i)], -1).astype(np.uint8)


@pytest.fixture
def bag(tmp_path):
    """
    Write a RealSense-like recording.

    Two /tf_static messages (recorded best effort, as a bad recorder would), compressed colour
    (recorded latched) + compressedDepth, and a topic of a message type no one has installed.
    """
    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    path = tmp_path / 'rec'
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        tf = writer.add_connection('/tf_static', 'tf2_msgs/msg/TFMessage', typestore=store,
                                   offered_qos_profiles=[SENSOR])
        color = writer.add_connection(COLOR, 'sensor_msgs/msg/CompressedImage', typestore=store,
                                      offered_qos_profiles=[LATCHED])
        depth = writer.add_connection(DEPTH, 'sensor_msgs/msg/CompressedImage', typestore=store,
                                      offered_qos_profiles=[SENSOR])
        odd = writer.add_connection('/odd', 'unknown_msgs/msg/Thing', msgdef='int32 x',
                                    rihs01='RIHS01_' + '0' * 64, offered_qos_profiles=[SENSOR])
        for k, child in enumerate(('camera_link', 'camera_color_optical_frame')):
            stamp = T['builtin_interfaces/msg/Time'](sec=1, nanosec=k)
            tfs = T['geometry_msgs/msg/TransformStamped'](
                header=T['std_msgs/msg/Header'](stamp=stamp, frame_id='base_link'),
                child_frame_id=child, transform=T['geometry_msgs/msg/Transform'](
                    translation=T['geometry_msgs/msg/Vector3'](x=0.1 * k, y=0.0, z=0.0),
                    rotation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)))
            writer.write(tf, 10**9 + k, store.serialize_cdr(
                T['tf2_msgs/msg/TFMessage'](transforms=[tfs]), 'tf2_msgs/msg/TFMessage'))
        for i in range(N):
            t_ns = 2 * 10**9 + i * 33_333_333
            header = T['std_msgs/msg/Header'](
                stamp=T['builtin_interfaces/msg/Time'](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
                frame_id='camera_color_optical_frame')
            for conn, (fmt, data) in ((color, rgb_to_compressed(_rgb(i))),
                                      (depth, depth_to_compressed_depth(
                                          np.full((24, 32), 1000 + i, np.uint16)))):
                writer.write(conn, t_ns, store.serialize_cdr(
                    T['sensor_msgs/msg/CompressedImage'](
                        header=header, format=fmt, data=np.frombuffer(data, np.uint8)),
                    'sensor_msgs/msg/CompressedImage'))
            writer.write(odd, t_ns, b'\x00\x01\x00\x00' + i.to_bytes(4, 'little'))
    return path


def test_unknown_types_are_skipped_with_one_warning(ros_context, bag, capfd):
    player = BagPlayer(Node('replay', context=ros_context), bag, clock=False)
    assert player.skipped == {'/odd': 'unknown_msgs/msg/Thing'}
    assert set(player.publishers) == {COLOR, DEPTH, '/tf_static'}
    err = capfd.readouterr().err
    assert err.count('skipping topics whose message type is not installed') == 1
    assert '/odd (unknown_msgs/msg/Thing)' in err
    with pytest.raises(ReplayError, match=r'not installed.*/odd'):
        BagPlayer(Node('replay2', context=ros_context), bag, topics=[COLOR, '/odd'])


def test_bare_mcap_file_is_accepted(ros_context, bag, tmp_path):
    (inside,) = bag.glob('*.mcap')
    folder = BagPlayer(Node('a', context=ros_context), inside)
    assert folder.bag == bag  # a file inside a recording folder means the folder
    lone = inside.rename(tmp_path / 'lone.mcap')
    player = BagPlayer(Node('b', context=ros_context), lone, clock=False)
    assert player.bag == lone and {COLOR, DEPTH} <= set(player.publishers)
    assert player.start_ns == folder.start_ns == 10**9  # the first /tf_static message
    assert sum(1 for _ in player._messages()) == 2 * N + 2
    with pytest.raises(ReplayError, match='not a rosbag2 recording'):
        BagPlayer(Node('c', context=ros_context), tmp_path / 'nothing.txt')


def test_qos_recorded_re_offers_durability_and_tf_static_is_latched(ros_context, bag):
    for mode in ('sensor', 'reliable', 'recorded'):
        player = BagPlayer(Node(f'replay_{mode}', context=ros_context), bag, qos=mode,
                           clock=False)
        color = player.publishers[COLOR].qos_profile
        if mode == 'recorded':
            assert color.durability == DurabilityPolicy.TRANSIENT_LOCAL and color.depth == 7
            assert color.reliability == ReliabilityPolicy.RELIABLE
        else:
            assert color.durability == DurabilityPolicy.VOLATILE
        tf = player.publishers['/tf_static'].qos_profile
        assert tf.durability == DurabilityPolicy.TRANSIENT_LOCAL, mode
        assert tf.reliability == ReliabilityPolicy.RELIABLE and tf.depth == 2, mode


def test_tf_static_qos_without_tf2_msgs_installed():
    """The rule itself, for any install: /tf_static latched with all its messages kept."""
    conn = SimpleNamespace(topic='/tf_static', msgcount=3, ext=SimpleNamespace(
        offered_qos_profiles=[SENSOR]))
    for mode in ('sensor', 'reliable', 'recorded'):
        profile = publisher_qos(mode, conn)
        assert profile.durability == DurabilityPolicy.TRANSIENT_LOCAL and profile.depth == 3
        assert profile.reliability == ReliabilityPolicy.RELIABLE
    two = SimpleNamespace(topic='/x', msgcount=1, ext=SimpleNamespace(
        offered_qos_profiles=[SENSOR, LATCHED]))
    warned = []
    assert publisher_qos('recorded', two, warned.append).durability == \
        DurabilityPolicy.VOLATILE
    assert warned and 'different QoS' in warned[0]


class Receiver(Node):

    def __init__(self, context):
        super().__init__('receiver', context=context)
        self.color, self.depth = [], []
        qos = QoSProfile(depth=20)
        self.create_subscription(CompressedImage, COLOR, self.color.append, qos)
        self.create_subscription(CompressedImage, DEPTH, self.depth.append, qos)


def test_compressed_topics_play_and_decode(ros_context, ros_executor, bag):
    player = BagPlayer(Node('replay', context=ros_context), bag, qos='reliable', rate=2.0,
                       topics=[COLOR, DEPTH], clock=False)
    receiver = Receiver(ros_context)
    _play(ros_executor, player, receiver, None)
    assert len(receiver.color) == len(receiver.depth) == N
    for i, (c, d) in enumerate(zip(receiver.color, receiver.depth)):
        assert np.abs(compressed_to_rgb(c).astype(int) - _rgb(i)).mean() < 3.0
        assert compressed_depth_to_metres(d)[5, 5] == pytest.approx((1000 + i) / 1000.0)


def test_a_late_tf_listener_gets_every_static_transform(ros_context, ros_executor, spin_until,
                                                        bag):
    from tf2_msgs.msg import TFMessage
    player = BagPlayer(Node('replay', context=ros_context), bag, rate=10.0, clock=False,
                       topics=['/tf_static'])
    ros_executor.add_node(player.node)
    player.play()  # nobody listens yet
    late = Node('tf_listener', context=ros_context)
    got = []
    # tf2_ros' static listener QoS: reliable, transient local.
    late.create_subscription(TFMessage, '/tf_static', got.append, QoSProfile(
        depth=100, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    ros_executor.add_node(late)
    assert spin_until(lambda: len(got) >= 2)
    time.sleep(0.1)
    ros_executor.spin_once(timeout_sec=0.05)
    children = sorted(t.child_frame_id for m in got for t in m.transforms)
    assert children == ['camera_color_optical_frame', 'camera_link']
