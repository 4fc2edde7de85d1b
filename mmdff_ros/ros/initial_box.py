# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The node's box inputs: ``initial_bbox`` (start-up) and ``~/init_roi``, and the frame each is for.

``initial_bbox`` belongs to the first synchronized pair, and after a stamp jump (a bag loop) to
the first pair of the new loop. If a later pair reaches the tracker first (that frame was
dropped), the box is not applied to it: the target may have moved (a replay whose first pair
was dropped gave a success of 0.12). The node then warns (``initial_bbox: frame_missed``) and
waits for ``~/init_roi``. A box on ``~/init_roi`` applies to the next frame and replaces a
pending ``initial_bbox``; so does ``~/reset`` (which forgets it). Thread-safe: the executor
forms the pairs and the worker hands their boxes over.
"""
from __future__ import annotations

from dataclasses import dataclass
import threading
from typing import Any, Callable, Optional, Sequence

from mmdff_ros.ros.inputs import Report, stamp_ns
from mmdff_ros.ros.topics import ROI_TOPIC

SOURCE = 'initial_bbox'   # the request's source (log lines) and the problem reports' topic


@dataclass(frozen=True)
class _Pending:
    """The start-up box and the frame it belongs to (``stamp`` None until that pair forms)."""

    box: list
    generation: int  # stamp jumps back so far: pairs of an earlier one are not its frame
    stamp: Optional[int] = None  # ns: colour stamp of the generation's first pair


def configured_box(initial_bbox: Sequence[float]) -> Optional[list]:
    """Return ``initial_bbox`` as a list, None when it is empty (w or h 0: wait for a box)."""
    box = list(initial_bbox)
    return None if box[2] == 0 or box[3] == 0 else box


class InitialBox:
    """
    Hands ``initial_bbox`` to the controller with its own frame, and ``~/init_roi`` boxes.

    ``request_init(box, source)``: the controller's (False when it refuses the box at once);
    ``report``: ProblemLog.report; ``log``: the node's info log.
    """

    def __init__(self, initial_bbox: Sequence[float], request_init: Callable[[Any, str], bool],
                 report: Report, log: Callable[[str], Any]):
        self.box = configured_box(initial_bbox)
        self._request_init, self._report, self._log = request_init, report, log
        self._lock = threading.Lock()   # _pending: set by the executor, taken by the worker
        self._pending = None if self.box is None else _Pending(self.box, 0)

    def describe(self, roi_topic: str) -> str:
        """Say what the node starts with (``roi_topic``: ~/init_roi's resolved name)."""
        if self.box is None:
            return f'waiting for a box on {roi_topic}'
        return f'initial box {self.box} for the first synchronized frame'

    def restart(self, generation: int) -> None:
        """Give the box to the first pair of ``generation`` (the stamps jumped back: a loop)."""
        with self._lock:
            self._pending = None if self.box is None else _Pending(self.box, generation)

    def forget(self) -> None:
        """Drop a pending start-up box (a newer box or a reset wins)."""
        with self._lock:
            self._pending = None

    def pair_formed(self, stamp: int) -> bool:
        """Note a synchronized pair's colour ``stamp`` (ns); True when it is the box's frame."""
        with self._lock:   # the first pair formed is the box's frame
            pending = self._pending
            first = pending is not None and pending.stamp is None
            if first:
                self._pending = _Pending(pending.box, pending.generation, stamp)
        return first

    def give(self, pair) -> None:
        """
        Hand the pending box to the controller when ``pair`` (a ``Pair``) is its frame.

        Called for each pair the tracker takes, before it is tracked. When another pair comes
        first (the box's frame was dropped), the box is reported and not applied.
        """
        with self._lock:
            pending = self._pending
            if pending is None or pending.generation != pair.generation:
                return  # no box pending, or a pair from before the stamp jump
            self._pending = None
        stamp = stamp_ns(pair.color.header.stamp)
        if stamp == pending.stamp:
            self._request_init(pending.box, SOURCE)
            return
        self._report(
            SOURCE, 'frame_missed', f'the box is for the first synchronized frame '
            f'(stamp {pending.stamp / 1e9:.6f} s), which never reached the tracker (see the '
            f'warnings before); the first frame that did is stamped {stamp / 1e9:.6f} s',
            f'box not applied (the target may have moved); send one on {ROI_TOPIC}')

    def on_roi(self, msg) -> None:
        """Track the box of a RegionOfInterest from the next frame on."""
        box = [int(msg.x_offset), int(msg.y_offset), int(msg.width), int(msg.height)]
        self.forget()  # the user's newer box wins
        if self._request_init(box, ROI_TOPIC):
            self._log(f'{ROI_TOPIC}: box {box} applies to the next frame')
