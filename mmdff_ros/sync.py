# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Approximate-time synchronization of several message streams (ROS-free).

One rule for live and recorded input: the node feeds arriving messages to
:class:`ApproximateTimeSync`, and the bag loader replays a recording's stamps, in their recorded
order, through the same class (:func:`pair_stamps`), so offline pairs are the node's pairs.

Semantics of ``message_filters.ApproximateTimeSynchronizer`` (ros2/message_filters, Jazzy, Python),
re-implemented because message_filters has no wheel:

- one queue per input, keyed by stamp; a message with a stamp already queued replaces it (here:
  not, see below);
- ``queue_size`` bounds each queue: the oldest stamp is evicted while the queue is longer;
- on each arrival at time t, every other queue contributes its stamps within ``slop`` of t, sorted
  by distance to t (no candidates in some queue: nothing happens); the candidate combinations are
  walked in that order (Cartesian product) and the first whose spread max - min is < ``slop``
  fires the callback with one message per input, in input order; only those messages are removed,
  older unmatched ones stay until evicted.

Deviations, on purpose: a second message with a stamp already queued, or matched among the
input's last ``queue_size`` matches, is a duplicate and ignored (counted in ``duplicates``,
``on_duplicate`` told): message_filters lets it replace the queued one, so a malformed or
all-invalid message sent after a good one with the same header would pair in its place (a
camera sends one image per stamp and topic, so the first is the real one); a combination
with identical stamps always matches, also with slop = 0 (message_filters' strict ``<`` would
never pair RealSense's exactly-stamped aligned depth at slop 0); stamps are integer
nanoseconds, so no float rounding decides a match; the callback runs after the lock is
released (message_filters holds it, and leaves it held if the callback raises); evicted
unmatched messages are counted per input (``dropped``) for diagnostics.
"""
from __future__ import annotations

from collections import deque
import itertools
import threading
from typing import Any, Callable, Iterable, Sequence


class ApproximateTimeSync:
    """Match one message per input whose stamps lie within ``slop`` seconds of each other."""

    def __init__(self, n_inputs: int, queue_size: int, slop: float,
                 callback: Callable[..., Any],
                 on_duplicate: Callable[[int, int], Any] = lambda index, stamp: None):
        if n_inputs < 1:
            raise ValueError(f'need at least one input, got {n_inputs}')
        if queue_size < 1:
            raise ValueError(f'queue_size must be >= 1, got {queue_size}')
        if not slop >= 0:
            raise ValueError(f'slop must be >= 0 s, got {slop}')
        self.queue_size = int(queue_size)
        self.slop_ns = int(round(slop * 1e9))
        self.callback, self.on_duplicate = callback, on_duplicate
        self._queues: list[dict[int, Any]] = [{} for _ in range(n_inputs)]
        self._matched = [deque(maxlen=self.queue_size) for _ in range(n_inputs)]
        self.dropped = [0] * n_inputs  # evicted before being matched
        self.duplicates = [0] * n_inputs  # a stamp queued or just matched came again: ignored
        self.matched = 0
        self._lock = threading.Lock()

    def add(self, index: int, stamp_ns: int, msg: Any) -> bool:
        """Queue ``msg`` of input ``index``; returns True when a match fired the callback."""
        stamp = int(stamp_ns)
        with self._lock:
            duplicate = stamp in self._queues[index] or stamp in self._matched[index]
            if duplicate:
                self.duplicates[index] += 1
            match = None if duplicate else self._add_locked(index, stamp, msg)
        if duplicate:
            self.on_duplicate(index, stamp)
        if match is None:
            return False
        self.callback(*match)
        return True

    def _add_locked(self, index: int, stamp: int, msg: Any) -> Sequence[Any] | None:
        queue = self._queues[index]
        queue[stamp] = msg
        while len(queue) > self.queue_size:
            del queue[min(queue)]
            self.dropped[index] += 1
        if stamp not in queue:  # older than everything in a full queue: evicted at once
            return None
        candidates = []
        for j, other in enumerate(self._queues):
            if j == index:
                candidates.append([stamp])
                continue
            near = sorted((s for s in other if abs(s - stamp) <= self.slop_ns),
                          key=lambda s: abs(s - stamp))
            if not near:
                return None
            candidates.append(near)
        for combo in itertools.product(*candidates):
            spread = max(combo) - min(combo)
            if spread < self.slop_ns or spread == 0:
                msgs = [self._queues[j].pop(s) for j, s in enumerate(combo)]
                for matched, s in zip(self._matched, combo):
                    matched.append(s)
                self.matched += 1
                return msgs
        return None

    def reset(self) -> None:
        """Forget every queued message (e.g. when stamps jump backwards: a bag loops)."""
        with self._lock:
            for queue in self._queues + self._matched:
                queue.clear()

    def queued(self) -> list[int]:
        """Count the messages waiting in each input queue."""
        with self._lock:
            return [len(q) for q in self._queues]


def pair_stamps(arrivals: Iterable[tuple[int, int]], n_inputs: int, queue_size: int,
                slop: float) -> list[tuple[int, ...]]:
    """
    Replay ``(input, stamp_ns)`` arrivals through :class:`ApproximateTimeSync`.

    Returns, for each match in the order it fired, the position of each matched message within
    its own input stream (0 for the first message of that input, and so on).
    """
    matches: list[tuple[int, ...]] = []
    sync = ApproximateTimeSync(n_inputs, queue_size, slop, lambda *m: matches.append(m))
    seen = [0] * n_inputs
    for index, stamp in arrivals:
        sync.add(index, stamp, seen[index])
        seen[index] += 1
    return matches
