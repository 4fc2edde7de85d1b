"""The tracker node's topic and service names: one home for the node, demo, seq2bag and replay.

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
PAIR = f'{COLOR_TOPIC} + {DEPTH_TOPIC}'  # names problems of a colour/depth pair
# outputs
BBOX_TOPIC = '~/bbox'
TARGET_TOPIC = '~/target'
STATUS_TOPIC = '~/status'
DEBUG_TOPIC = '~/debug_image'
DIAGNOSTICS_TOPIC = '/diagnostics'
RESET_SERVICE = '~/reset'
# simulated time, published by replay
CLOCK_TOPIC = '/clock'


def input_topics(namespace: str = '') -> dict[str, str]:
    """Absolute input names {'color', 'depth', 'info'} under ``namespace`` ('' or '/camera')."""
    ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
    return {'color': f'{ns}/{COLOR_TOPIC}', 'depth': f'{ns}/{DEPTH_TOPIC}',
            'info': f'{ns}/{INFO_TOPIC}'}
