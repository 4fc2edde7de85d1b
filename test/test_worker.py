# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""NewestWorker: newest-item slot, drop counting, error survival and the thread's niceness."""
import os
import threading

from mmdff_ros.ros.worker import NewestWorker


def _nice_of_this_thread() -> int:
    return os.getpriority(os.PRIO_PROCESS, threading.get_native_id())


def test_processing_thread_runs_at_the_added_niceness_and_the_caller_does_not():
    before = _nice_of_this_thread()
    seen, done = [], threading.Event()

    def process(item):
        seen.append((item, _nice_of_this_thread()))
        done.set()

    worker = NewestWorker(process, lambda: None, lambda exc: None, 'test', niceness=3)
    try:
        worker.offer('a')
        assert done.wait(10.0)
    finally:
        worker.stop()
    assert seen == [('a', min(before + 3, 19))]
    assert _nice_of_this_thread() == before  # per thread, not the whole process


def test_refused_niceness_is_reported_and_processing_goes_on(monkeypatch):
    def refuse(*args):
        raise PermissionError(13, 'Permission denied')

    monkeypatch.setattr(os, 'setpriority', refuse)
    errors, done = [], threading.Event()
    worker = NewestWorker(lambda item: done.set(), lambda: None, lambda exc: None, 'test',
                          niceness=5, niceness_error=errors.append)
    try:
        worker.offer(1)
        assert done.wait(10.0)
    finally:
        worker.stop()
    assert len(errors) == 1 and isinstance(errors[0], PermissionError)
