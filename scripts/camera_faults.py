# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
camera_faults: what a faulty camera sends, for benchmark_node's camera process (issue 31).

A :class:`Fault` decides, for the k-th frame of the stream, when it is sent, with which stamp,
and which serialized messages go out (in ``benchmark_node.INPUTS`` order: 0 camera_info,
1 colour, 2 depth). The frame's own messages come first; a fault only adds to them, leaves
some out or replaces them. Faults that last (gaps, stretches, a stall) start a third into the
stream and last ``WINDOW_S`` seconds: ``window`` is that span in sending order, so the
benchmark can score the frames after it apart.

  none         the clean stream
  malformed    after every third frame, the seven malformed kinds with its stamp
  malformed:K  only kind K (MALFORMED_KINDS) after every third frame
  dropout      every third depth frame all zero (an emitter off, IR interference)
  depth_gap    the window's depth frames all zero
  color_only   no depth in the window
  depth_only   no colour in the window
  info_resize  the window's camera_info says twice the resolution
  loop         stamps jump back at the window's start and the sequence starts again (a bag
               looping); the window is the frame of the jump
  duplicate    every frame's messages sent twice
  stall        nothing for WINDOW_S s at the window's start, then BURST frames at once
"""
from __future__ import annotations

from copy import deepcopy
from typing import Any, Callable, Sequence

import numpy as np

WINDOW_S = 2.0
BURST = 30
MALFORMED_EVERY = 3
MALFORMED_KINDS = ('colour_encoding', 'colour_truncated', 'zero_size', 'depth_step',
                   'depth_half_size', 'depth_all_nan', 'info_zero_k')
FAULTS = ('none', 'malformed', *(f'malformed:{k}' for k in MALFORMED_KINDS), 'dropout',
          'depth_gap', 'color_only', 'depth_only', 'info_resize', 'loop', 'duplicate', 'stall')


def _image(template, **fields):
    msg = deepcopy(template)
    for key, value in fields.items():
        setattr(msg, key, value)
    return msg


def malformed_messages(color, depth, info) -> dict[str, tuple[int, Any]]:
    """
    Return kind -> (input index, message): the seven malformed kinds, built from good ones.

    An unknown colour encoding, a truncated colour image, a 0 x 0 image, a depth image whose
    step is 7 bytes too long for its data, a half-size 16UC1 depth, an all-NaN 32FC1 depth of
    the right size and a camera_info whose K is all zero.
    """
    from sensor_msgs.msg import Image
    w, h = int(depth.width), int(depth.height)
    half = np.zeros((h // 2, w // 2), np.uint16)
    nan = np.full((h, w), np.nan, np.float32)
    return {
        'colour_encoding': (1, _image(color, encoding='yuv9')),
        'colour_truncated': (1, _image(color, data=bytes(color.data)[: len(color.data) // 2])),
        'zero_size': (1, _image(color, width=0, height=0, step=0, data=b'')),
        'depth_step': (2, _image(depth, step=int(depth.step) + 7)),
        'depth_half_size': (2, _image(Image(header=depth.header), width=w // 2, height=h // 2,
                                      encoding='16UC1', step=w, data=half.tobytes())),
        'depth_all_nan': (2, _image(Image(header=depth.header), width=w, height=h,
                                    encoding='32FC1', step=4 * w, data=nan.tobytes())),
        'info_zero_k': (0, _image(info, k=[0.0] * 9)),
    }


class Fault:
    """One fault of FAULTS over a stream of ``count`` frames at ``rate`` Hz."""

    def __init__(self, name: str, count: int, rate: float, templates: Sequence[Any],
                 serialize: Callable[[Any], bytes]):
        """``templates``: a good frame's (camera_info, colour, depth) messages."""
        if name not in FAULTS:
            raise ValueError(f'unknown fault {name!r} (one of {", ".join(FAULTS)})')
        self.name, self.rate = name, rate
        start = count // 3
        span = 1 if name == 'loop' else BURST if name == 'stall' else int(round(WINDOW_S * rate))
        self.window = (start, min(start + span, count))
        info, color, depth = templates
        kinds = malformed_messages(color, depth, info)
        if name.startswith('malformed:'):
            kinds = {name.split(':', 1)[1]: kinds[name.split(':', 1)[1]]}
        self._extra = [(i, bytearray(serialize(m))) for i, m in kinds.values()]
        zero = _image(depth, data=bytes(len(depth.data)))  # 16UC1 0 = invalid
        big = _image(info, width=2 * int(info.width), height=2 * int(info.height))
        self._zero_depth, self._big_info = bytearray(serialize(zero)), bytearray(serialize(big))

    def in_window(self, k: int) -> bool:
        """Whether send ``k`` lies in the fault's window."""
        return self.window[0] <= k < self.window[1]

    def send_time(self, k: int) -> float:
        """Seconds after the stream's start at which send ``k`` goes out."""
        if self.name != 'stall' or k < self.window[0]:
            return k / self.rate
        stalled = self.window[0] / self.rate + WINDOW_S
        if k < self.window[1]:
            return stalled  # the burst: all at once
        return stalled + (k - self.window[1] + 1) / self.rate

    def index(self, k: int, order: Sequence[int]) -> int:
        """Return the sequence frame of send ``k`` (a loop starts the sequence again)."""
        return order[k - self.window[0]] if self.name == 'loop' and k >= self.window[0] \
            else order[k]

    def stamp(self, k: int, now_ns: int, first_ns: int) -> int:
        """Return the stamp of send ``k``: its capture time; a loop's go back to the first."""
        if self.name == 'loop' and k >= self.window[0]:
            return first_ns + int((k - self.window[0]) * 1e9 / self.rate) + 1_000_000
        return now_ns

    def messages(self, k: int, blobs: Sequence[bytearray]) -> list[tuple[int, bytearray]]:
        """(input index, serialized message) of send ``k``, in sending order."""
        name, out = self.name, list(enumerate(blobs))
        window = self.in_window(k)
        if name == 'dropout' and k % 3 == 2 or name == 'depth_gap' and window:
            out[2] = (2, self._zero_depth)
        if name == 'info_resize' and window:
            out[0] = (0, self._big_info)
        if name == 'color_only' and window:
            del out[2]
        if name == 'depth_only' and window:
            del out[1]
        if name == 'duplicate':
            out += list(enumerate(blobs))
        if name.startswith('malformed') and k % MALFORMED_EVERY == MALFORMED_EVERY - 1:
            out += self._extra
        return out
