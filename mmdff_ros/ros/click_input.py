# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Click to track over ROS: a clicked colour pixel becomes a box request for the next frame.

Two inputs: ``~/init_point`` (geometry_msgs/PointStamped) and ``click.point_topic``, a bare
geometry_msgs/Point as rqt_image_view publishes on ``<image topic>_mouse_left`` ('' = none).
The box is found in the next frame (:func:`mmdff_ros.click.box_at_point`, the depth segment
under the point); a point that gives none is refused there with the reason.
"""
from __future__ import annotations

from functools import partial
from typing import Any, Callable

from geometry_msgs.msg import Point, PointStamped
from mmdff_ros.click import box_at_point
from mmdff_ros.params import Params
from mmdff_ros.ros.topics import POINT_TOPIC


class ClickInput:
    """
    Turns clicks into the controller's box requests.

    ``request_init(box, source)``: the controller's; ``params()``: the node's parameters now
    (``click.*`` and the segmentation's, read when the click comes); ``log``: the node's info log.
    """

    def __init__(self, request_init: Callable[[Any, str], bool], params: Callable[[], Params],
                 log: Callable[[str], Any]):
        self._request_init, self._params, self._log = request_init, params, log

    def topics(self, point_topic: str) -> list[tuple[Any, str, Callable[[Any], None]]]:
        """List (message type, topic, callback) of the click inputs to subscribe to."""
        topics = [(PointStamped, POINT_TOPIC, lambda msg: self.on_point(msg.point, POINT_TOPIC))]
        if point_topic:  # rqt_image_view's clicks: a bare Point
            topics.append((Point, point_topic, lambda msg: self.on_point(msg, point_topic)))
        return topics

    def on_point(self, point, topic: str) -> None:
        """Track the object under colour pixel (point.x, point.y), clicked on ``topic``."""
        u, v = float(point.x), float(point.y)
        self._request_init(partial(box_at_point, u=u, v=v, params=self._params()), topic)
        self._log(f'{topic}: point ({u:g}, {v:g}) applies to the next frame')
