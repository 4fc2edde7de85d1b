# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""ClickInput alone: its topics, and a click as a box request for the next frame (no node)."""
from geometry_msgs.msg import Point, PointStamped
from mmdff_ros.click import box_at_point
from mmdff_ros.params import load_params
from mmdff_ros.ros.click_input import ClickInput


def rig():
    requests, logs = [], []
    params = load_params()
    click = ClickInput(lambda box, source: requests.append((box, source)) or True,
                       lambda: params, logs.append)
    return click, requests, logs, params


def test_the_clicks_come_on_init_point_and_on_point_topic_when_one_is_set():
    click, *_ = rig()
    assert [(t, name) for t, name, _ in click.topics('')] == [(PointStamped, '~/init_point')]
    assert [(t, name) for t, name, _ in click.topics('color/image_raw_mouse_left')] == [
        (PointStamped, '~/init_point'), (Point, 'color/image_raw_mouse_left')]


def test_a_click_requests_the_box_under_the_point_with_the_parameters_of_its_time():
    click, requests, logs, params = rig()
    stamped, bare = (callback for _, _, callback in click.topics('mouse'))
    stamped(PointStamped(point=Point(x=12.0, y=7.5)))
    bare(Point(x=3.0, y=4.0))
    assert [source for _, source in requests] == ['~/init_point', 'mouse']
    find = requests[0][0]
    assert find.func is box_at_point and find.keywords == {'u': 12.0, 'v': 7.5, 'params': params}
    assert requests[1][0].keywords['u'] == 3.0 and requests[1][0].keywords['v'] == 4.0
    assert logs == ['~/init_point: point (12, 7.5) applies to the next frame',
                    'mouse: point (3, 4) applies to the next frame']
