# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

from glob import glob

from setuptools import find_packages, setup

package_name = 'mmdff_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    # The distilled depth/motion stream trunks (train_streams) and their sha256 side file.
    package_data={package_name: ['data/*.pt', 'data/*.sha256']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    extras_require={
        # OpenCV's CSRT/KCF for side-by-side runs; replaces opencv-python-headless (same cv2
        # module).
        'peers': ['opencv-contrib-python-headless==5.1.0.95'],
    },
    zip_safe=False,   # the weight file in mmdff_ros/data/ is read by path
    maintainer='mmdff_ros maintainers',
    maintainer_email='maintainers@mmdff-ros.dev',
    description='MMDFF RGB-D tracker (multimodal deep feature fusion + C-COT) as a ROS 2 node',
    license='MIT',
    entry_points={
        'console_scripts': [
            'tracker = mmdff_ros.ros.node:main',
            'replay = mmdff_ros.ros.replay:main',
            'seq2bag = mmdff_ros.ros.seq2bag:main',
            'demo = mmdff_ros.ros.demo:main',
            'evaluate = mmdff_ros.eval.evaluate:main',
            'benchmark_report = mmdff_ros.eval.report:main',
            'generate_sequences = mmdff_ros.eval.generator:main',
            'fetch_weights = mmdff_ros.features.weights:main',
            'train_streams = mmdff_ros.eval.distill:main',
            'real_set = mmdff_ros.eval.realset:main',
            'label_sequence = mmdff_ros.eval.labelling:main',
        ],
    },
)
