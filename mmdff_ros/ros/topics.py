# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The tracker node's topic and service names: one home for the node, demo, seq2bag and replay.

Inputs are relative names, remapped to a driver's topics (the ROS convention for reusable
nodes); outputs are private to the node (``~/``), except the aggregated ``/diagnostics``.
Importing this module needs no ROS installation.
"""
from __future__ import annotations

# inputs
COLOR_TOPIC = 'color/image_raw'
DEPTH_TOPIC = 'depth/image_raw'
INFO_TOPIC = 'color/camera_info'
ROI_TOPIC = '~/init_roi'
POINT_TOPIC = '~/init_point'
PAIR = f'{COLOR_TOPIC} + {DEPTH_TOPIC}'  # names problems of a colour/depth pair
# outputs
DETECTIONS_TOPIC = '~/detections'
BBOX_TOPIC = '~/bbox'
TARGET_TOPIC = '~/target'
STATUS_TOPIC = '~/status'
DEBUG_TOPIC = '~/debug_image'
DIAGNOSTICS_TOPIC = '/diagnostics'
RESET_SERVICE = '~/reset'
# image_transport: the compressed transports publish under <base topic> + suffix
COLOR_SUFFIX = '/compressed'
DEPTH_SUFFIX = '/compressedDepth'
# published by replay: simulated time, and the static transforms a recording carries
CLOCK_TOPIC = '/clock'
TF_STATIC = '/tf_static'


def input_topics(namespace: str = '', compressed: bool = False) -> dict[str, str]:
    """
    Name the absolute inputs {'color', 'depth', 'info'} under ``namespace`` ('' or '/camera').

    With ``compressed``, the topics of the compressed transports.
    """
    ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
    color, depth = (COLOR_SUFFIX, DEPTH_SUFFIX) if compressed else ('', '')
    return {'color': f'{ns}/{COLOR_TOPIC}{color}', 'depth': f'{ns}/{DEPTH_TOPIC}{depth}',
            'info': f'{ns}/{INFO_TOPIC}'}
