# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""The tracker process's own Fast DDS profile (ros/fastdds.py, config/fastdds_tracker.xml)."""
import os
from pathlib import Path
import random
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

from mmdff_ros.ros import fastdds
from mmdff_ros.ros.image_conversion import numpy_to_image
import numpy as np
import pytest
from test_node import _run_main, make_header

NS = {'p': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def test_the_profile_is_applied_only_when_the_user_chose_none(tmp_path):
    path, why = fastdds.choose_profile({}, tmp_path)
    assert path == fastdds.profile_path() and path.is_file() and 'UDP' in why
    assert 'rmem_max' not in why  # unknown: nothing to say
    assert fastdds.choose_profile({'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp'}, tmp_path)[0] == path
    for env in ({'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'},
                {'FASTRTPS_DEFAULT_PROFILES_FILE': '/my/profile.xml'},
                {'FASTDDS_DEFAULT_PROFILES_FILE': '/my/profile.xml'},
                {'RMW_FASTRTPS_USE_QOS_FROM_XML': '1'}):
        chosen, why = fastdds.choose_profile(env, tmp_path)
        assert chosen is None and next(iter(env)) in why, (env, why)
    capped = fastdds.choose_profile({}, tmp_path, rmem_max=212992)[1]
    assert 'net.core.rmem_max = 212992' in capped and 'sysctl' in capped
    assert 'rmem_max' not in fastdds.choose_profile({}, tmp_path, rmem_max=8 * 2**20)[1]
    (tmp_path / 'DEFAULT_FASTRTPS_PROFILES.xml').write_text('<profiles/>')
    assert fastdds.choose_profile({}, tmp_path)[0] is None
    environ = {'FASTRTPS_DEFAULT_PROFILES_FILE': '/my/profile.xml'}
    fastdds.apply_default_profile(environ)
    assert environ == {'FASTRTPS_DEFAULT_PROFILES_FILE': '/my/profile.xml'}  # left alone


def test_the_profile_offers_udp_locators_only_with_a_large_receive_buffer():
    """Only UDP locators: a default-profile camera cannot use its too small shared memory."""
    root = ET.parse(fastdds.profile_path()).getroot()
    transports = root.findall('p:transport_descriptors/p:transport_descriptor', NS)
    assert [t.findtext('p:type', namespaces=NS) for t in transports] == ['UDPv4']
    assert int(transports[0].findtext('p:receiveBufferSize',
                                      namespaces=NS)) == fastdds.RECEIVE_BUFFER
    participant = root.find('p:participant', NS)
    assert participant.get('is_default_profile') == 'true'
    rtps = participant.find('p:rtps', NS)
    assert rtps.findtext('p:useBuiltinTransports', namespaces=NS) == 'false'
    locators = rtps.findall('p:defaultUnicastLocatorList/p:locator/*', NS)
    assert [(loc.tag.split('}')[1], loc.findtext('p:address', namespaces=NS))
            for loc in locators] == [('udpv4', '0.0.0.0')]  # every interface


@pytest.mark.parametrize('user_profile', [False, True], ids=['none', 'user_profile'])
def test_main_says_which_profile_applies(monkeypatch, tmp_path, user_profile):
    for name in fastdds.USER_ENV:
        monkeypatch.delenv(name, raising=False)
    if user_profile:
        mine = tmp_path / 'mine.xml'
        mine.write_text('<profiles xmlns="http://www.eprosima.com/XMLSchemas/'
                        'fastRTPS_Profiles"/>')
        monkeypatch.setenv('FASTRTPS_DEFAULT_PROFILES_FILE', str(mine))
    rc, out = _run_main('-r', '__node:=tracker_profile', until='tracking on')
    assert rc == 0, out
    expected = (f'FASTRTPS_DEFAULT_PROFILES_FILE={mine} is set' if user_profile
                else f'Fast DDS profile {fastdds.profile_path()}')
    assert expected in out, out


LISTEN = """
from mmdff_ros.ros.fastdds import apply_default_profile
print(apply_default_profile(), flush=True)
import sys, time
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
rclpy.init()
node = rclpy.create_node('profile_listener')
got = []
node.create_subscription(Image, '/profile/rgb', lambda m: got.append(m.header.stamp.nanosec),
                         QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE))
import re  # the shared-memory ports mapped (Linux); before any peer came, its own
ports = re.findall(r'/dev/shm/(fastrtps_port\\d+)$', open('/proc/self/maps').read(), re.M)
print('ready', *sorted(set(ports)), flush=True)
deadline = time.monotonic() + 40
while len(got) < int(sys.argv[1]) and time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.05)
print(' '.join(map(str, got)), flush=True)
"""


@pytest.mark.parametrize('profile', ['tracker', 'fastdds_default'])
def test_a_process_with_the_profile_gets_camera_frames_over_udp_only(
        monkeypatch, tmp_path, profile):
    """
    640x480 rgb8 frames, larger than a UDP datagram, reach the profile's process whole, by UDP.

    This test process is the camera, with Fast DDS's default profile; localhost discovery on a
    random domain keeps the two processes to themselves. The listener with the tracker's
    profile listens on no shared-memory port (a /dev/shm/fastrtps_port* segment it maps
    before any peer exists: later it also maps the camera's, to answer it), so the camera's
    frames came over the loopback. The control: the same listener given Fast DDS's defaults
    (a profile of its own that changes nothing) gets the frames too, but listens on
    shared-memory ports: the port check fails without the tracker's profile.
    """
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Image
    for name in fastdds.USER_ENV:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    monkeypatch.setenv('ROS_DOMAIN_ID', str(random.SystemRandom().randint(101, 200)))
    env = dict(os.environ)
    if profile == 'fastdds_default':
        (tmp_path / 'default.xml').write_text(
            f'<profiles xmlns="{NS["p"]}"><participant profile_name="defaults" '
            'is_default_profile="true"><rtps/></participant></profiles>')
        env[fastdds.PROFILE_ENV] = str(tmp_path / 'default.xml')
    n = 10
    listener = subprocess.Popen([sys.executable, '-c', LISTEN, str(n)], text=True, env=env,
                                stdout=subprocess.PIPE, cwd=Path(__file__).parent)
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        said = listener.stdout.readline()
        assert (str(fastdds.profile_path()) in said) == (profile == 'tracker'), said
        ready, *ports = listener.stdout.readline().split()
        assert ready == 'ready'
        assert (ports == []) == (profile == 'tracker'), ports
        node = rclpy.create_node('profile_camera', context=context)
        pub = node.create_publisher(Image, '/profile/rgb', QoSProfile(
            depth=5, reliability=ReliabilityPolicy.RELIABLE))
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)  # the reader matches the writer a moment after the writer sees it
        pixels = np.random.default_rng(0).integers(0, 256, (480, 640, 3), np.uint8)
        for k in range(n):
            pub.publish(numpy_to_image(pixels, 'rgb8', make_header(k + 1)))
            time.sleep(1 / 30)
        out, _ = listener.communicate(timeout=60)
        node.destroy_node()
    finally:
        listener.kill()
        rclpy.try_shutdown(context=context)
    assert out.split() == [str(k + 1) for k in range(n)]
