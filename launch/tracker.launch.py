# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Start the MMDFF tracker node on an RGB-D camera's topics (realsense2_camera names by default).

    ros2 launch mmdff_ros tracker.launch.py initial_bbox:='[300, 200, 80, 120]'
    ros2 launch mmdff_ros tracker.launch.py camera:=/camera color_topic:=rgb/image_raw \
        depth_topic:=depth_registered/image_raw camera_info_topic:=rgb/camera_info  # openni2

The node's relative inputs (color/image_raw, depth/image_raw, color/camera_info) are remapped to
``<camera>/<topic>``; with ``image_transport:=compressed`` / ``depth_image_transport:=
compressedDepth`` the node reads ``<that topic>/compressed`` / ``/compressedDepth``.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

# (name, default, description); the defaults are realsense2_camera's with align_depth.enable.
ARGUMENTS = [
    ('camera', '/camera/camera', 'namespace of the camera driver (realsense2_camera: '
     '/camera/camera; openni2 and Astra: /camera; Azure Kinect: empty)'),
    ('color_topic', 'color/image_raw', 'colour image topic under the camera namespace'),
    ('depth_topic', 'aligned_depth_to_color/image_raw',
     'depth topic under the camera namespace, registered to colour'),
    ('camera_info_topic', 'color/camera_info', 'colour camera_info under the camera namespace'),
    ('image_transport', 'raw', 'colour transport: raw or compressed'),
    ('depth_image_transport', 'raw', 'depth transport: raw or compressedDepth'),
    ('initial_bbox', '[0, 0, 0, 0]',
     'target box [x, y, w, h] in colour pixels, top-left corner; [0, 0, 0, 0] waits for '
     '~/init_roi'),
    ('use_sim_time', 'false', 'use /clock (true when playing a bag with replay or ros2 bag play)'),
    ('namespace', '', 'namespace of the tracker node'),
    ('node_name', 'tracker', 'name of the tracker node'),
]


def generate_launch_description():
    """Declare the arguments and the tracker node."""
    config = LaunchConfiguration
    declared = [DeclareLaunchArgument(name, default_value=default, description=description)
                for name, default, description in ARGUMENTS]
    declared.append(DeclareLaunchArgument(
        'params_file',
        default_value=PathJoinSubstitution([FindPackageShare('mmdff_ros'), 'config',
                                            'tracker.yaml']),
        description='parameter file (default: the installed config/tracker.yaml)'))

    def under_camera(topic):
        return [config('camera'), '/', config(topic)]

    tracker = Node(
        package='mmdff_ros', executable='tracker', name=config('node_name'),
        namespace=config('namespace'), output='screen',
        parameters=[config('params_file'), {
            'use_sim_time': config('use_sim_time'),
            'initial_bbox': config('initial_bbox'),
            'image_transport': config('image_transport'),
            'depth_image_transport': config('depth_image_transport'),
        }],
        remappings=[('color/image_raw', under_camera('color_topic')),
                    ('depth/image_raw', under_camera('depth_topic')),
                    ('color/camera_info', under_camera('camera_info_topic'))])
    return LaunchDescription(declared + [tracker])
