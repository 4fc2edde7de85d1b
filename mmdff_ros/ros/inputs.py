# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The node's inputs: stamps, lazy decoding of the pair the worker takes, and the Frame.

Callbacks keep each message with its stamp and feed the synchronizer; only the pair the worker
takes is decoded (:func:`pair_to_frame`), so pairs dropped while the tracker is busy cost no
pixel work. One decoder per input, each ``message -> numpy`` raising ImageConversionError with a
problem kind: :func:`decode_color`, :func:`decode_depth`; each takes a raw sensor_msgs/Image or
a CompressedImage (image_transport's compressed / compressedDepth, ``mmdff_ros.compressed``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional

from mmdff_ros.compressed import compressed_depth_to_metres, compressed_to_rgb
from mmdff_ros.frame import Frame, InputError, Intrinsics
from mmdff_ros.image_encodings import check_color, check_depth
from mmdff_ros.ros.image_conversion import camera_info_to_intrinsics, color_to_rgb, \
    depth_to_metres, ImageConversionError
from mmdff_ros.ros.topics import COLOR_TOPIC, DEPTH_TOPIC, INFO_TOPIC, PAIR
import numpy as np
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import QoSPolicyKind

# report(topic, kind, detail, action): ProblemLog.report's signature
Report = Callable[[str, str, str, str], Any]


def stamp_ns(stamp) -> int:
    """Convert a builtin_interfaces/Time to integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class StampCheck:
    """
    The colour stream's stamp checks (the only work its callback does on a message).

    A zero stamp cannot be matched with depth; a stamp that jumps back means the source
    restarted (a bag loop): the caller resets the synchronizer and the tracker.
    """

    def __init__(self, topic: str, report: Report):
        self.topic, self.report = topic, report
        self._last: Optional[int] = None

    def jumped_back(self, stamp: int) -> bool:
        """Report a zero or backward ``stamp`` (ns); True when it jumped back."""
        if stamp == 0:
            self.report(self.topic, 'zero_stamp', 'header stamp is zero, so it cannot be '
                        'matched with depth (driver bug?)', 'frame kept')
            return False
        last, self._last = self._last, stamp
        if last is None or stamp >= last:
            return False
        self.report(self.topic, 'stamp_backwards', f'stamp jumped back by '
                    f'{(last - stamp) / 1e9:.3f} s (bag loop or restarted source)',
                    'synchronizer and tracker reset')
        return True


def _compressed(msg) -> bool:
    return hasattr(msg, 'format')  # CompressedImage; a raw Image has encoding, step instead


class Arrivals:
    """
    What the colour and depth callbacks do with a message before it takes a queue place.

    A raw Image whose header does not fit its data, or whose encoding is not the input's, is
    reported and dropped on arrival (``check_color`` / ``check_depth``: no pixel work), so it
    cannot take the place of a good message in the synchronizer; a second message with a stamp
    already queued or just matched is reported and ignored (``ApproximateTimeSync``). A
    CompressedImage is checked when decoded.
    """

    def __init__(self, labels: tuple[str, str], report: Report):
        self.labels, self.report = labels, report

    def admit(self, index: int, msg) -> bool:
        """Return True when ``msg`` of input ``index`` (0 colour, 1 depth) may be queued."""
        if _compressed(msg):
            return True
        try:
            (check_color if index == 0 else check_depth)(msg)
        except ImageConversionError as exc:
            self.report(self.labels[index], exc.problem, str(exc), 'frame dropped')
            return False
        return True

    def duplicate(self, index: int, stamp: int) -> None:
        """Report a second message of ``stamp`` on input ``index`` (the sync's on_duplicate)."""
        self.report(self.labels[index], 'duplicate_stamp', f'a second message stamped '
                    f'{stamp / 1e9:.6f} s came after the first; the first is the frame',
                    'message ignored')


def decode_color(msg) -> np.ndarray:
    """Decode a colour Image or CompressedImage to H x W x 3 uint8 RGB."""
    return compressed_to_rgb(msg) if _compressed(msg) else color_to_rgb(msg)


def decode_depth(msg) -> np.ndarray:
    """
    Decode a depth Image or compressedDepth CompressedImage to H x W float32 metres.

    NaN marks invalid pixels. A depth with (almost) every pixel invalid is a frame without
    depth, which the tracker decides and tracks on colour alone (``mmdff_ros.frame.has_depth``).
    """
    return compressed_depth_to_metres(msg) if _compressed(msg) else depth_to_metres(msg)


# Why raw frames get lost between processes, and the remedies (README, "Input reliability").
LOST_HINT = ('for raw frames between processes under Fast DDS raise net.core.rmem_max to 4194304 '
             '(the tracker receives over UDP: config/fastdds_tracker.xml), or give the driver '
             'FASTRTPS_DEFAULT_PROFILES_FILE=<mmdff_ros share>/config/fastdds_large_frames.xml '
             '(the default 512 KiB shared-memory segment is smaller than one frame), or let the '
             'driver publish RELIABLE, or use compressed transport')


def input_events(topic: str, count_lost: Callable[[str, int], Any], report: Report,
                 hint: Callable[[], str], warn: Report) -> SubscriptionEventCallbacks:
    """
    Event callbacks of an input subscription: count lost messages, report QoS mismatches.

    ``hint()``: what to do about an incompatible publisher (``InputSubscription.hint``).
    ``warn``: ``report``'s log without its count (lost messages are no error of the input; they
    have their own counter).
    """
    def lost(info) -> None:
        count_lost(f'lost {topic}', int(info.total_count_change))
        warn(topic, 'messages_lost', f'the middleware lost {info.total_count_change} '
             f'message(s) before the node got them ({info.total_count} in all)', LOST_HINT)

    def incompatible(info) -> None:
        policy = QoSPolicyKind(info.last_policy_kind).name
        report(topic, 'incompatible_qos', f'a publisher offers incompatible QoS (policy '
               f'{policy}); {hint()}', 'no messages from it')
    return SubscriptionEventCallbacks(message_lost=lost, incompatible_qos=incompatible)


@dataclass(frozen=True)
class CameraModel:
    """The colour camera of the latest valid camera_info (size 0 x 0: not given)."""

    intrinsics: Intrinsics
    width: int
    height: int

    @classmethod
    def from_msg(cls, msg) -> 'CameraModel':
        """Read a CameraInfo; raises ImageConversionError when its K is unusable."""
        return cls(camera_info_to_intrinsics(msg), int(msg.width), int(msg.height))


@dataclass
class Pair:
    """A synchronized colour + depth message pair, not decoded yet."""

    color: Any
    depth: Any
    synced_at: float  # time.perf_counter() when the pair was formed
    generation: int = 0  # the node's count of colour stamp jumps when the pair was formed


def pair_to_frame(pair: Pair, camera: CameraModel, report: Report,
                  topics: tuple[str, str] = (COLOR_TOPIC, DEPTH_TOPIC)) -> Optional[Frame]:
    """
    Decode and check a pair with the latest valid camera model; None (reported) if unusable.

    ``topics``: the colour and depth topics as problem reports name them.
    """
    decoded = []
    for topic, decode, msg in ((topics[0], decode_color, pair.color),
                               (topics[1], decode_depth, pair.depth)):
        try:
            decoded.append(decode(msg))
        except ImageConversionError as exc:
            report(topic, exc.problem, str(exc), 'frame dropped')
            return None
    rgb, depth = decoded
    h, w = rgb.shape[:2]
    if depth.shape != (h, w):
        dh, dw = depth.shape
        report(PAIR, 'size_mismatch', f'colour {w}x{h} and depth {dw}x{dh} differ: use depth '
               'registered (aligned) to colour', 'frame dropped')
        return None
    color_id, depth_id = pair.color.header.frame_id, pair.depth.header.frame_id
    if color_id != depth_id:
        report(PAIR, 'frame_id_mismatch', f'colour frame_id {color_id!r} != depth frame_id '
               f'{depth_id!r}: is the depth registered?', 'frame kept')
    if (camera.width, camera.height) not in ((0, 0), (w, h)):
        report(INFO_TOPIC, 'size_mismatch', f'camera_info is for {camera.width}x'
               f'{camera.height} but the colour image is {w}x{h}', 'frame dropped')
        return None
    try:
        return Frame(rgb, depth, camera.intrinsics, stamp=stamp_ns(pair.color.header.stamp) / 1e9)
    except InputError as exc:
        report(PAIR, 'invalid_frame', str(exc), 'frame dropped')
        return None
