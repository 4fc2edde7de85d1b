# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Shared fixtures. ROS isolation: every rclpy test runs in its own private Context.

At import (before any test module touches rclpy) discovery is limited to this process
(``ROS_AUTOMATIC_DISCOVERY_RANGE=OFF``, Jazzy) and a random ``ROS_DOMAIN_ID`` is chosen, so tests
neither see nor disturb other ROS processes on the machine; nodes inside the process still match.

The test-only interface packages of scripts/build_test_interfaces.sh (vision_msgs, tf2_msgs)
are made importable when they have been built (test/built_interfaces.py).

Fixtures:
  ros_context   a fresh initialised ``rclpy.Context`` (shut down afterwards)
  ros_executor  a ``SingleThreadedExecutor`` on it; nodes added to it are destroyed afterwards
  spin_until    ``spin_until(predicate, timeout=5.0) -> bool``: spins ros_executor in 10 ms steps
                until ``predicate()`` is true or the timeout passes (bounded, never hangs)
  one_torch_thread  (module scope) one torch intra-op thread: small tensors run faster without
                thread-pool contention on a 2-core CPU; opt in with
                ``pytestmark = pytest.mark.usefixtures('one_torch_thread')``
"""
import os
import random
import time

from built_interfaces import use_built_interfaces
import pytest

use_built_interfaces()
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'OFF'
os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 100)))


@pytest.fixture
def ros_context():
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


@pytest.fixture
def ros_executor(ros_context):
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=ros_context)
    try:
        yield executor
    finally:
        nodes = executor.get_nodes()
        executor.shutdown(timeout_sec=1.0)
        for node in nodes:
            node.destroy_node()


@pytest.fixture
def spin_until(ros_executor):
    def spin(predicate, timeout: float = 5.0) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            ros_executor.spin_once(timeout_sec=0.01)
        return bool(predicate())
    return spin


@pytest.fixture(scope='module')
def one_torch_thread():
    import torch
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
