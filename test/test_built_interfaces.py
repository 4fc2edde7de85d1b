# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The test-only interface packages have the released packages' type hashes (RIHS01).

So they are the same types on the wire as ros-jazzy-vision-msgs and tf2_msgs.
"""
import json

from built_interfaces import INSTALL
import pytest
from rosbags.typesys import get_typestore, Stores

# RIHS01 of the released vision_msgs 4.1.1 definitions (ros-perception/vision_msgs, tag 4.1.1),
# computed by rosbags' hash_rihs01 from those .msg files, independently of rosidl.
VISION_MSGS_4_1_1 = {
    'Detection2DArray': 'RIHS01_214274120007f4a683866481336b70310268cfa107aebe9d594a6acf75bda968',
    'Detection2D': 'RIHS01_0d12b69df5c593b3455b7346fac8205437a7d4bcb09b9e0e0b2dde787ded38ea',
    'BoundingBox2D': 'RIHS01_008eacbb0cf8f26e83795547bed013eec3675485ef386ec056d80eaaf1c1ce2f',
    'ObjectHypothesisWithPose':
        'RIHS01_41c12344c0396c48b81df12467c192d99b2a0eb1463c5c37194e4223251c80bc',
}


def _built_hash(package, name):
    path = INSTALL / 'share' / package / 'msg' / f'{name}.json'
    if not path.is_file():
        pytest.fail(f'{package} not built: run scripts/build_test_interfaces.sh (./run.sh test '
                    'does)', pytrace=False)
    hashes = json.loads(path.read_text())['type_hashes']
    return next(h['hash_string'] for h in hashes if h['type_name'] == f'{package}/msg/{name}')


@pytest.mark.parametrize('name', sorted(VISION_MSGS_4_1_1))
def test_vision_msgs_hashes_match_the_release(name):
    assert _built_hash('vision_msgs', name) == VISION_MSGS_4_1_1[name]


def test_tf2_msgs_hash_matches_rosbags_jazzy_typestore():
    expected = get_typestore(Stores.ROS2_JAZZY).hash_rihs01('tf2_msgs/msg/TFMessage')
    assert _built_hash('tf2_msgs', 'TFMessage') == expected
