# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
mmdff_ros: MMDFF RGB-D tracking (multimodal deep feature fusion + C-COT) for ROS 2.

The algorithm (``mmdff_ros.features``, ``mmdff_ros.ccot``, ``mmdff_ros.occlusion``,
``mmdff_ros.tracker``) imports neither rclpy nor message types; ``mmdff_ros.ros`` is the node.
"""
__version__ = '0.1.0'
