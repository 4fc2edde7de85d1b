# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
One command from an RGB-D camera to tracked boxes: the driver's own launch file and the tracker.

    ros2 launch mmdff_ros camera_tracker.launch.py initial_bbox:='[300, 200, 80, 120]'
    ros2 launch mmdff_ros camera_tracker.launch.py camera:=openni2

``camera``: realsense (realsense2_camera ``rs_launch.py`` with ``align_depth.enable:=true``),
openni2 (openni2_camera ``camera_with_cloud.launch.py``: registration on, depth_registered
topics) or astra (ros2_astra_camera ``astra.launch.xml`` with ``depth_registration:=true``).
The tracker is launch/tracker.launch.py on that driver's registered topics (the README's remap
table). Every process started here gets the large-frames Fast DDS profile
(config/fastdds_large_frames.xml) unless FASTRTPS_DEFAULT_PROFILES_FILE or
FASTDDS_DEFAULT_PROFILES_FILE is set already; then that one is kept. The driver gets only the
arguments below (its other arguments keep their defaults: for more, start it yourself and use
tracker.launch.py).
"""
import os

from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, IncludeLaunchDescription, \
    LogInfo, OpaqueFunction, SetEnvironmentVariable
from launch.launch_description_sources import AnyLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.substitutions import FindPackageShare

# camera -> the driver package, its launch file, the arguments it gets, how to install it, and
# tracker.launch.py's arguments for its registered colour, depth and camera_info topics.
CAMERAS = {
    'realsense': {
        'package': 'realsense2_camera', 'launch': 'rs_launch.py',
        'arguments': {'align_depth.enable': 'true'},
        'install': 'sudo apt install ros-jazzy-realsense2-camera',
        'topics': {'camera': '/camera/camera', 'color_topic': 'color/image_raw',
                   'depth_topic': 'aligned_depth_to_color/image_raw',
                   'camera_info_topic': 'color/camera_info'},
    },
    'openni2': {
        'package': 'openni2_camera', 'launch': 'camera_with_cloud.launch.py',
        'arguments': {'namespace': 'camera'},
        'install': 'sudo apt install ros-jazzy-openni2-camera ros-jazzy-depth-image-proc',
        'topics': {'camera': '/camera', 'color_topic': 'rgb/image_raw',
                   'depth_topic': 'depth_registered/image_raw',
                   'camera_info_topic': 'rgb/camera_info'},
    },
    'astra': {
        'package': 'astra_camera', 'launch': 'astra.launch.xml',
        'arguments': {'camera_name': 'camera', 'depth_registration': 'true'},
        'install': 'build orbbec/ros2_astra_camera in your workspace (it has no binary package)',
        'topics': {'camera': '/camera', 'color_topic': 'color/image_raw',
                   'depth_topic': 'depth/image_raw', 'camera_info_topic': 'color/camera_info'},
    },
}
PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')
# this package's share/mmdff_ros (or the source tree): launch/ and config/ are beside each other
HERE = os.path.dirname(os.path.abspath(__file__))
# (name, default, description), handed on to tracker.launch.py
TRACKER_ARGUMENTS = [
    ('initial_bbox', '[0, 0, 0, 0]',
     'target box [x, y, w, h] in colour pixels, top-left corner; [0, 0, 0, 0] waits for '
     '~/init_roi'),
    ('namespace', '', 'namespace of the tracker node'),
    ('node_name', 'tracker', 'name of the tracker node'),
]


def _bring_up(context):
    """Choose the driver, the profile and the tracker's topics once the arguments are known."""
    name = LaunchConfiguration('camera').perform(context)
    if name not in CAMERAS:
        raise RuntimeError(f'camera:={name} is not one of {" | ".join(CAMERAS)}')
    camera = CAMERAS[name]
    try:
        share = get_package_share_directory(camera['package'])
    except PackageNotFoundError:
        raise RuntimeError(f'camera:={name} needs the {camera["package"]} package, which is not '
                           f'installed (or not sourced): {camera["install"]}') from None
    given = [(var, os.environ[var]) for var in PROFILE_VARIABLES if os.environ.get(var)]
    if given:
        log = LogInfo(msg=f'keeping your Fast DDS profile {given[0][0]}={given[0][1]}')
        profile = []
    else:
        path = os.path.join(os.path.dirname(HERE), 'config', 'fastdds_large_frames.xml')
        log = LogInfo(msg=f'Fast DDS profile for the driver and the tracker: {path}')
        profile = [SetEnvironmentVariable(PROFILE_VARIABLES[0], path)]
    driver = IncludeLaunchDescription(
        AnyLaunchDescriptionSource(os.path.join(share, 'launch', camera['launch'])),
        launch_arguments=camera['arguments'].items())
    tracker = IncludeLaunchDescription(
        AnyLaunchDescriptionSource(os.path.join(HERE, 'tracker.launch.py')),
        launch_arguments=camera['topics'].items())
    # Scoped: the driver sees only its own arguments (openni2's `namespace` is not the
    # tracker's), and neither include's arguments leak into the other. Without forwarding the
    # group also starts from the environment launch started with: the profile is set again.
    return [log] + profile + [GroupAction(profile + [driver], forwarding=False),
                              GroupAction([tracker])]


def generate_launch_description():
    """Declare the arguments; the rest is decided at launch time (_bring_up)."""
    declared = [DeclareLaunchArgument('camera', default_value='realsense',
                                      description='RGB-D driver: ' + ' | '.join(CAMERAS))]
    declared += [DeclareLaunchArgument(name, default_value=default, description=description)
                 for name, default, description in TRACKER_ARGUMENTS]
    declared.append(DeclareLaunchArgument(
        'params_file',
        default_value=PathJoinSubstitution([FindPackageShare('mmdff_ros'), 'config',
                                            'tracker.yaml']),
        description='tracker parameter file (default: the installed config/tracker.yaml)'))
    return LaunchDescription(declared + [OpaqueFunction(function=_bring_up)])
