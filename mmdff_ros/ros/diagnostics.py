"""A small stand-in for diagnostic_updater (not a wheel): status messages, rates, problems."""
from __future__ import annotations

import threading
import time
from typing import Any, Callable, Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
STALE = DiagnosticStatus.STALE


def _text(value: Any) -> str:
    if isinstance(value, float):
        return f'{value:.4g}'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_text(v) for v in value) + ']'
    return 'none' if value is None else str(value)


def make_status(name: str, level: bytes, message: str, values: Mapping[str, Any],
                hardware_id: str = '') -> DiagnosticStatus:
    """Build a DiagnosticStatus; ``values`` become key/value strings (floats: 4 digits)."""
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=str(k), value=_text(v))
                                    for k, v in values.items()])


def make_array(header, statuses) -> DiagnosticArray:
    return DiagnosticArray(header=header, status=list(statuses))


class RateMeter:
    """Events per second between two ``rate()`` calls (thread-safe)."""

    def __init__(self, clock: Callable[[], float] = time.monotonic):
        self._clock = clock
        self._lock = threading.Lock()
        self._count = 0
        self.total = 0
        self._since = clock()

    def tick(self, n: int = 1) -> None:
        with self._lock:
            self._count += n
            self.total += n

    def rate(self) -> float:
        with self._lock:
            now = self._clock()
            elapsed = now - self._since
            rate = self._count / elapsed if elapsed > 0 else 0.0
            self._count, self._since = 0, now
            return rate


class ProblemLog:
    """Counts bad-input problems per (topic, kind) and logs each kind at most once per period.

    One line per kind and period keeps a 30 Hz stream of bad frames from flooding the log while
    still naming the topic and the problem; the counts go to /diagnostics.
    """

    def __init__(self, log: Callable[[str], Any], throttle_s: float,
                 clock: Callable[[], float] = time.monotonic):
        self.log = log
        self.throttle_s = float(throttle_s)
        self._clock = clock
        self._lock = threading.Lock()
        self.counts: dict[str, int] = {}
        self._last_logged: dict[str, float] = {}
        self._unlogged: dict[str, int] = {}

    def report(self, topic: str, kind: str, detail: str, action: str) -> None:
        """Count one problem; log ``topic: detail; action`` unless this kind was logged lately."""
        key = f'{topic}: {kind}'
        with self._lock:
            self.counts[key] = self.counts.get(key, 0) + 1
            now = self._clock()
            last = self._last_logged.get(key)
            if last is not None and now - last < self.throttle_s:
                self._unlogged[key] = self._unlogged.get(key, 0) + 1
                return
            self._last_logged[key] = now
            skipped = self._unlogged.pop(key, 0)
        more = f' ({skipped} more since the last report)' if skipped else ''
        self.log(f'{topic}: {detail}; {action}{more}')

    def snapshot(self) -> dict[str, int]:
        with self._lock:
            return dict(self.counts)

    def total(self) -> int:
        with self._lock:
            return sum(self.counts.values())
