# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
A worker thread that processes only the newest item (ROS-free).

The camera_calibration design: callbacks hand items to a slot and return at once; the worker
takes the newest one when it is free, and an item passed over is dropped (and counted by
``on_drop``), so no backlog builds up when processing is slower than the input.

One exception, :meth:`NewestWorker.catch_up`: after a long item (the tracker's initialisation
takes several camera frames) the worker takes the items that came meanwhile in order, a bounded
number of them (``backlog``). A tracker that jumps over the first frames after its
initialisation has no velocity yet to predict where a fast target went; a few frames in order
give it one.

With ``every=True`` the worker takes every item in order, oldest first, and drops only when
``backlog`` items wait (a recording played back: every frame matters, latency does not).
"""
from __future__ import annotations

from collections import deque
import os
from pathlib import Path
import threading
import traceback
from typing import Any, Callable


def describe_exception(exc: BaseException) -> str:
    """``Type: message (at file:line in function)``, naming where it was raised."""
    where = traceback.extract_tb(exc.__traceback__)[-1]
    return (f'{type(exc).__name__}: {exc} (at {Path(where.filename).name}:{where.lineno} in '
            f'{where.name})')


class NewestWorker:
    """
    Runs ``process(item)`` on a thread for the newest offered item.

    ``on_drop()``: an item was replaced before the worker took it. ``on_error(exc)``: ``process``
    raised; the worker goes on with the next item. ``niceness``: added to the thread's nice value
    (Linux: per thread; thread pools it starts, such as torch's OpenMP team, inherit it), so that
    on a busy CPU the camera driver, the middleware's receive threads and the executor preempt
    the processing instead of waiting behind it. ``niceness_error(exc)``: the OS refused it.
    ``backlog``: items kept waiting at most (the first ones and the newest), for ``catch_up``;
    1 = a plain newest-item slot. ``every``: take every waiting item oldest first, not the newest.
    """

    def __init__(self, process: Callable[[Any], Any], on_drop: Callable[[], Any],
                 on_error: Callable[[Exception], Any], name: str = 'worker',
                 niceness: int = 0,
                 niceness_error: Callable[[OSError], Any] = lambda exc: None,
                 backlog: int = 1, every: bool = False):
        self._process, self._on_drop, self._on_error = process, on_drop, on_error
        self._niceness, self._niceness_error = int(niceness), niceness_error
        self._cond = threading.Condition()
        self._backlog, self._every = max(1, int(backlog)), bool(every)
        self._queue: deque = deque()   # waiting items, oldest first
        self._in_order = 0               # items the worker may still take oldest first
        self._stopping = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def offer(self, item: Any) -> None:
        """Hand ``item`` to the worker (never waits for the processing)."""
        with self._cond:
            if len(self._queue) >= self._backlog:
                self._queue.pop()   # the newest waiting item is replaced, the first ones kept
                self._on_drop()
            self._queue.append(item)
            self._cond.notify()

    def catch_up(self, items: int) -> None:
        """
        Take the next ``items`` waiting items oldest first, then only the newest again.

        Call it from ``process`` (the items that arrive while it runs are the ones caught up),
        or before offering items that must be taken in order; once nothing is waiting, the
        newest-item policy is back at once.
        """
        with self._cond:
            self._in_order = max(0, int(items))

    def _run(self) -> None:
        if self._niceness:
            tid = threading.get_native_id()
            try:
                os.setpriority(os.PRIO_PROCESS, tid, os.getpriority(os.PRIO_PROCESS, tid)
                               + self._niceness)
            except OSError as exc:  # e.g. a negative value without the privilege
                self._niceness_error(exc)
        while True:
            with self._cond:
                while not self._queue and not self._stopping:
                    self._cond.wait()
                if self._stopping:
                    return
                item = self._take()
            try:
                self._process(item)
            except Exception as exc:  # the worker must survive anything process raises
                self._on_error(exc)

    def _take(self) -> Any:
        """Return the oldest waiting item while catching up, else the newest (others dropped)."""
        if self._in_order > 0:
            self._in_order -= 1
        elif not self._every:
            while len(self._queue) > 1:
                self._queue.popleft()
                self._on_drop()
        item = self._queue.popleft()
        if not self._queue:
            self._in_order = 0   # caught up
        return item

    def is_alive(self) -> bool:
        return self._thread.is_alive()

    def stop(self, timeout: float = 10.0) -> None:
        """Stop after the item in progress (the slot is abandoned); waits up to ``timeout`` s."""
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=timeout)
