# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The target as a TF frame (``tf.*``): tf2 users consume it without a subscriber of their own.

At every processed frame where the 3-D target point is known (the point of ``~/target``), one
transform ``tf.parent_frame`` ('' = the colour image's frame_id, the colour optical frame) ->
``tf.child_frame``, stamped with the image, translation = the point, rotation identity (the
tracker estimates no orientation). Nothing is sent while the target is absent: a listener's
lookup then fails after its own timeout instead of returning a stale position.

tf2_ros and tf2_msgs are not wheels. With tf2_ros importable its TransformBroadcaster sends;
else, with tf2_msgs importable, a TFMessage publisher on /tf with the QoS TransformBroadcaster
uses (reliable, volatile, keep last 100: what tf2 listeners expect); with neither, a one-time
notice and no TF.
"""
from __future__ import annotations

from typing import Callable, Optional

from geometry_msgs.msg import TransformStamped
from mmdff_ros.params import Params
from rclpy.node import Node
from rclpy.qos import QoSProfile

TF_TOPIC = '/tf'
TF_QOS = QoSProfile(depth=100)


def _sender(node: Node) -> tuple[Optional[Callable[[TransformStamped], None]], str]:
    """Return (send one transform, what sends) for the best available way; (None, why not)."""
    try:
        from tf2_ros import TransformBroadcaster
    except ImportError:
        pass
    else:
        broadcaster = TransformBroadcaster(node, TF_QOS)
        return broadcaster.sendTransform, 'tf2_ros TransformBroadcaster'
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        return None, ('neither tf2_ros nor tf2_msgs is installed (ros-jazzy-tf2-ros): no TF '
                      'frame for the target; ~/target carries the same point')
    publisher = node.create_publisher(TFMessage, TF_TOPIC, TF_QOS)
    return (lambda t: publisher.publish(TFMessage(transforms=[t]))), f'a TFMessage on {TF_TOPIC}'


def target_transform(header, point, child_frame: str, parent_frame: str = '') -> TransformStamped:
    """
    Build the transform of the target point (x, y, z metres in the colour optical frame).

    ``header``: the colour image's; its frame_id is the parent unless ``parent_frame`` is given.
    """
    t = TransformStamped()
    t.header.stamp = header.stamp
    t.header.frame_id = parent_frame or header.frame_id
    t.child_frame_id = child_frame
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (
        float(v) for v in point)
    t.transform.rotation.w = 1.0
    return t


class TargetFrame:
    """
    Broadcasts the target frame for ``node``; :meth:`send` once per processed frame.

    ``info``: logs the one-time notice (what sends, or why nothing can).
    """

    def __init__(self, node: Node, info: Callable[[str], object]):
        self._node, self._info = node, info
        self._send: Optional[Callable[[TransformStamped], None]] = None
        self._tried = False

    def send(self, params: Params, header, point) -> bool:
        """Send the target at ``point`` (None: absent, nothing sent); True when sent."""
        tf = params.tf
        if not tf.enabled or point is None:
            return False
        if not self._tried:  # created on first use: tf.enabled may be switched on at run time
            self._tried = True
            self._send, how = _sender(self._node)
            self._info(f'TF: {tf.child_frame} sent with {how}' if self._send else f'TF: {how}')
        if self._send is None:
            return False
        self._send(target_transform(header, point, tf.child_frame, tf.parent_frame))
        return True
