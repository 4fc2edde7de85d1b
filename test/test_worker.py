# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""NewestWorker: newest-item slot, drop counting, error survival and the thread's niceness."""
import contextlib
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


class _Gated:
    """A process() that records items and blocks on each until released (the tracker busy)."""

    def __init__(self, catch_up_on=None, items=0):
        self.seen, self.started = [], threading.Semaphore(0)
        self.gate = threading.Semaphore(0)
        self.catch_up_on, self.items, self.worker = catch_up_on, items, None
        self.drops = 0

    def __call__(self, item):
        self.seen.append(item)
        if item == self.catch_up_on:
            self.worker.catch_up(self.items)
        self.started.release()
        assert self.gate.acquire(timeout=10.0)

    @contextlib.contextmanager
    def running(self, backlog, every=False):
        """Run a NewestWorker around this process(); stop (and release) it afterwards."""
        def drop():
            self.drops += 1
        self.worker = NewestWorker(self, drop, lambda exc: None, 'test', backlog=backlog,
                                   every=every)
        try:
            yield self.worker
        finally:
            self.gate.release()
            self.worker.stop()

    def meanwhile(self, items=()):
        """Wait until the worker is inside process(), offer ``items``, let that item finish."""
        assert self.started.acquire(timeout=10.0)
        for item in items:
            self.worker.offer(item)
        self.gate.release()


def test_a_busy_worker_takes_the_newest_item_and_counts_the_others_dropped():
    g = _Gated()
    with g.running(backlog=4) as worker:
        worker.offer('a')
        g.meanwhile('bcdef')   # busy with 'a'; 'f' replaces 'e' in the full backlog
        g.meanwhile()          # the next one taken
        assert g.seen == ['a', 'f'] and g.drops == 4


def test_catch_up_takes_the_items_that_came_during_a_long_item_in_order():
    g = _Gated(catch_up_on='init', items=3)
    with g.running(backlog=4) as worker:
        worker.offer('init')
        g.meanwhile(range(1, 7))   # initialising: 1, 2, 3 kept; 6 replaces 4, then 5
        g.meanwhile()
        g.meanwhile()
        g.meanwhile((7, 8))        # busy with 3, the last one caught up: 6, 7, 8 wait
        g.meanwhile()              # the newest-item policy again: 8; 6 and 7 dropped
        assert g.seen == ['init', 1, 2, 3, 8] and g.drops == 4


def test_catch_up_ends_once_the_worker_has_caught_up():
    g = _Gated(catch_up_on='init', items=5)
    with g.running(backlog=6) as worker:
        worker.offer('init')
        g.meanwhile([1])
        g.meanwhile((2, 3, 4))   # busy with 1: nothing waited, caught up
        g.meanwhile()
        assert g.seen == ['init', 1, 4] and g.drops == 2


def test_every_item_in_order_dropping_only_beyond_the_backlog():
    g = _Gated()
    with g.running(backlog=4, every=True) as worker:
        worker.offer('a')
        g.meanwhile('bcd')     # busy with 'a': all three wait
        g.meanwhile('efg')     # busy with 'b': c d e f fill the backlog, 'g' replaces 'f'
        for _ in 'cdeg':
            g.meanwhile()
        assert g.seen == list('abcdeg') and g.drops == 1
