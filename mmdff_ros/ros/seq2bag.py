# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
seq2bag: write an RGB-D sequence (PTB or VOT-RGBD folder) as a rosbag2 recording.

The bag looks like a registered RGB-D driver recording (REP 118; docs/reference.md): colour
``rgb8``, depth registered to colour as ``16UC1`` millimetres with 0 = invalid (or ``32FC1``
metres with NaN), a ``camera_info`` per frame with the same stamp, all in one optical frame.
Topics are the tracker node's default subscriptions under ``--namespace``, so
``replay BAG`` (or ``ros2 bag play BAG``) feeds the node without remapping.

With ``--compressed`` the images go as image_transport's compressed transports instead, as a
RealSense recording of ``.../image_raw/compressed`` and ``.../compressedDepth`` holds them: JPEG
colour (``"rgb8; jpeg compressed bgr8"``) and compressedDepth PNG depth (lossless for 16UC1;
32FC1 is quantised as inverse depth), on ``<topic>/compressed`` and ``<topic>/compressedDepth``.

Messages are serialised with rclpy (byte-identical to rosbags' CDR; docs/reference.md) and
written by ``rosbags`` as MCAP (the rosbag2 Jazzy default, metadata version 9) or sqlite3.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
import math
from pathlib import Path
import shutil
import sys
from typing import Iterable, Optional, Sequence

from mmdff_ros.compressed import depth_to_compressed_depth, JPEG_QUALITY, rgb_to_compressed
from mmdff_ros.frame import Frame, InputError
from mmdff_ros.ros.image_conversion import DEPTH_ENCODINGS, intrinsics_to_camera_info, \
    numpy_to_image
from mmdff_ros.ros.topics import input_topics
import numpy as np
from rclpy.serialization import serialize_message
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, \
    QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores
from sensor_msgs.msg import CompressedImage
from std_msgs.msg import Header

DEFAULT_FRAME_ID = 'camera_color_optical_frame'
IMAGE_TYPE = 'sensor_msgs/msg/Image'
COMPRESSED_TYPE = 'sensor_msgs/msg/CompressedImage'
PNG_LEVEL = 1  # fast: the level changes only the size, any decoder reads every level
INFO_TYPE = 'sensor_msgs/msg/CameraInfo'
STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
STAMP_MODES = ('auto', 'sequence', 'synthetic')
MAX_16UC1_M = 65.535  # largest distance a 16UC1 millimetre pixel can hold

_ZERO = QosTime(0, 0)


def _offer(depth: int, reliability: QosReliability) -> Qos:
    return Qos(QosHistory.KEEP_LAST, depth, reliability, QosDurability.VOLATILE, _ZERO, _ZERO,
               QosLiveliness.AUTOMATIC, _ZERO, False)


# The driver's offer, recorded per topic (offered_qos_profiles, as ros2 bag record writes it) so
# that `replay` and `ros2 bag play` re-offer it (docs/reference.md, 'rosbag2'): reliable, as
# realsense2_camera, openni2 and astra publish by default (rclpy's QoSProfile(depth=10)), or
# sensor data (rclpy qos_profile_sensor_data).
OFFERED_QOS = {'reliable': _offer(10, QosReliability.RELIABLE),
               'sensor_data': _offer(5, QosReliability.BEST_EFFORT)}


class Seq2BagError(ValueError):
    """A sequence or option that cannot be written as a bag; the text says why."""


@dataclass(frozen=True)
class BagSummary:
    """What `write_bag` wrote: the bag folder, frame count, topic names, first/last stamp (ns)."""

    path: Path
    frames: int
    topics: dict[str, str]
    start_ns: int
    end_ns: int


def encode_depth(depth_m: np.ndarray, encoding: str = '16UC1') -> np.ndarray:
    """
    Depth in metres (NaN invalid) as REP 118 pixels: uint16 mm with 0 invalid, or float32 m.

    16UC1 rounds to the nearest millimetre (halves up); distances a uint16 cannot hold
    (> 65.535 m) become invalid (0) rather than saturating to a wrong value.
    """
    if encoding == '32FC1':
        out = np.array(depth_m, dtype=np.float32)
        with np.errstate(invalid='ignore'):
            out[~(np.isfinite(out) & (out > 0))] = np.nan
        return out
    if encoding != '16UC1':
        raise Seq2BagError(f'depth encoding must be one of {DEPTH_ENCODINGS}, got {encoding!r}')
    with np.errstate(invalid='ignore'):
        valid = np.isfinite(depth_m) & (depth_m > 0) & (depth_m <= MAX_16UC1_M)
    mm = np.zeros(depth_m.shape, dtype=np.uint16)
    mm[valid] = np.floor(depth_m[valid].astype(np.float64) * 1000.0 + 0.5).astype(np.uint16)
    return mm


def frame_messages(frame: Frame, stamp_ns: int, frame_id: str = DEFAULT_FRAME_ID,
                   depth_encoding: str = '16UC1', compressed: bool = False,
                   jpeg_quality: int = JPEG_QUALITY):
    """
    Build (colour, depth, CameraInfo) of one frame, all with one header.

    The images are Images, or CompressedImages (JPEG colour, compressedDepth PNG depth) with
    ``compressed``.
    """
    header = Header(frame_id=frame_id)
    header.stamp.sec, header.stamp.nanosec = divmod(int(stamp_ns), 10**9)
    pixels = encode_depth(frame.depth, depth_encoding)
    if compressed:
        fmt, data = rgb_to_compressed(frame.color, 'jpeg', jpeg_quality=jpeg_quality)
        color = CompressedImage(header=header, format=fmt, data=data)
        fmt, data = depth_to_compressed_depth(pixels, depth_encoding, 'png',
                                              png_level=PNG_LEVEL)
        depth = CompressedImage(header=header, format=fmt, data=data)
    else:
        color = numpy_to_image(frame.color, 'rgb8', header)
        depth = numpy_to_image(pixels, depth_encoding, header)
    info = intrinsics_to_camera_info(frame.intrinsics, frame.width, frame.height, header)
    return color, depth, info


def _check_options(storage: str, depth_encoding: str, stamps: str, rate: float, path: Path,
                   qos: str, jpeg_quality: int) -> None:
    """Raise Seq2BagError for an option write_bag cannot use (the text says which)."""
    if storage not in STORAGES:
        raise Seq2BagError(f'storage must be one of {", ".join(STORAGES)}, got {storage!r}')
    if depth_encoding not in DEPTH_ENCODINGS:
        raise Seq2BagError(f'depth encoding must be one of {DEPTH_ENCODINGS}, '
                           f'got {depth_encoding!r}')
    if stamps not in STAMP_MODES:
        raise Seq2BagError(f'stamps must be one of {", ".join(STAMP_MODES)}, got {stamps!r}')
    if not (rate > 0 and math.isfinite(rate)):
        raise Seq2BagError(f'rate must be a positive number of frames per second, got {rate}')
    if path.exists():
        raise Seq2BagError(f'{path} exists; rosbag2 writes a new folder')
    if qos not in OFFERED_QOS:
        raise Seq2BagError(f'qos must be one of {", ".join(OFFERED_QOS)}, got {qos!r}')
    if not 1 <= jpeg_quality <= 100:
        raise Seq2BagError(f'JPEG quality must be 1..100, got {jpeg_quality}')


def write_bag(frames: Iterable[Frame], path: str | Path, *, storage: str = 'mcap',
              namespace: str = '', frame_id: str = DEFAULT_FRAME_ID,
              depth_encoding: str = '16UC1', stamps: str = 'auto', rate: float = 30.0,
              start: float = 1.0, compressed: bool = False,
              jpeg_quality: int = JPEG_QUALITY, qos: str = 'reliable') -> BagSummary:
    """
    Write ``frames`` (streamed: any iterable) as a rosbag2 folder at ``path`` (must not exist).

    Header stamps: ``stamps='sequence'`` keeps the frames' timestamps (they must increase
    strictly), 'synthetic' uses ``start + i / rate`` seconds, 'auto' keeps them when the first
    is > 0 (a zero stamp means "not set" in ROS; VOT-RGBD and generated sequences start at 0)
    and synthesises otherwise. Bag receive times equal the header stamps. ``compressed``: the
    images as image_transport's compressed / compressedDepth (see the module docstring).
    ``qos``: the offer recorded for every topic (``OFFERED_QOS``).
    Raises Seq2BagError on bad options, an empty sequence or stamps going backwards (nothing is
    left at ``path``).
    """
    path = Path(path)
    _check_options(storage, depth_encoding, stamps, rate, path, qos, jpeg_quality)
    topics = input_topics(namespace, compressed)
    image_type = COMPRESSED_TYPE if compressed else IMAGE_TYPE
    typestore = get_typestore(Stores.ROS2_JAZZY)
    written: list[int] = []
    try:
        with Writer(path, version=9, storage_plugin=STORAGES[storage]) as writer:
            conns = {key: writer.add_connection(topics[key], msgtype, typestore=typestore,
                                                offered_qos_profiles=[OFFERED_QOS[qos]])
                     for key, msgtype in (('info', INFO_TYPE), ('color', image_type),
                                          ('depth', image_type))}
            for i, frame in enumerate(frames):
                if i == 0 and stamps == 'auto':
                    stamps = 'sequence' if frame.stamp > 0 else 'synthetic'
                if stamps == 'sequence':
                    t_ns = int(round(frame.stamp * 1e9))
                    if written and t_ns <= written[-1]:
                        raise Seq2BagError(f'frame {i}: timestamp {frame.stamp} s is not after '
                                           f'the previous one; use --stamps synthetic')
                else:
                    t_ns = int(round(start * 1e9)) + int(round(i * 1e9 / rate))
                color, depth, info = frame_messages(frame, t_ns, frame_id, depth_encoding,
                                                    compressed, jpeg_quality)
                # camera_info first: a node pairing colour + depth has it for the first frame.
                for key, msg in (('info', info), ('color', color), ('depth', depth)):
                    writer.write(conns[key], t_ns, serialize_message(msg))
                written.append(t_ns)
            if not written:
                raise Seq2BagError('the sequence has no frames')
    except BaseException:
        shutil.rmtree(path, ignore_errors=True)  # the writer aborted: no usable bag
        raise
    return BagSummary(path, len(written), topics, written[0], written[-1])


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='seq2bag', description=__doc__.split('\n\n')[0],
        epilog='Example: seq2bag data/vot/box_room box_room_bag --namespace /camera; '
               'the ground truth is copied to OUTPUT/groundtruth.txt (one row per frame).')
    p.add_argument('input', help='sequence folder: PTB (frames.json, rgb/, depth/) or '
                                 'VOT-RGBD (color/, depth/, groundtruth.txt)')
    p.add_argument('output', help='rosbag2 folder to create (must not exist)')
    p.add_argument('--groundtruth', help='ground-truth file, if not in the sequence folder')
    p.add_argument('--storage', choices=tuple(STORAGES), default='mcap',
                   help='rosbag2 storage plugin (default mcap, the Jazzy default)')
    p.add_argument('--namespace', default='', help="topic namespace, e.g. /camera (default '')")
    p.add_argument('--frame-id', default=DEFAULT_FRAME_ID,
                   help=f'header frame_id of all messages (default {DEFAULT_FRAME_ID})')
    p.add_argument('--depth-encoding', choices=DEPTH_ENCODINGS, default='16UC1',
                   help='16UC1 mm with 0 invalid (default, what drivers publish) or 32FC1 m')
    p.add_argument('--stamps', choices=STAMP_MODES, default='auto',
                   help='header stamps: the sequence timestamps, synthetic start + i/rate, or '
                        'auto (sequence timestamps unless they start at 0)')
    p.add_argument('--compressed', action='store_true',
                   help='write the images as image_transport compressed (JPEG colour on '
                        '<topic>/compressed) and compressedDepth (PNG depth on '
                        '<topic>/compressedDepth), as camera recordings usually hold them')
    p.add_argument('--jpeg-quality', type=int, default=JPEG_QUALITY, metavar='Q',
                   help=f'JPEG quality 1..100 with --compressed (default {JPEG_QUALITY}, '
                        "compressed_image_transport's)")
    p.add_argument('--qos', choices=tuple(OFFERED_QOS), default='reliable',
                   help="the publishers' offer recorded in the bag, which replay and ros2 bag "
                        "play re-offer: reliable (default, RGB-D drivers' default) or "
                        'sensor_data (best effort)')
    p.add_argument('--rate', type=float, default=30.0, help='synthetic frame rate (Hz)')
    p.add_argument('--start-time', type=float, default=1.0, metavar='S',
                   help='first synthetic stamp (s)')
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    from mmdff_ros.eval.datasets import DatasetError, load_sequence, write_groundtruth
    from tqdm import tqdm
    try:
        seq = load_sequence(args.input, args.groundtruth)
        frames = tqdm(seq.frames(), total=len(seq), unit='frame', desc=seq.name)
        summary = write_bag(frames, args.output, storage=args.storage,
                            namespace=args.namespace, frame_id=args.frame_id,
                            depth_encoding=args.depth_encoding, stamps=args.stamps,
                            rate=args.rate, start=args.start_time,
                            compressed=args.compressed, jpeg_quality=args.jpeg_quality,
                            qos=args.qos)
    except (DatasetError, InputError, Seq2BagError) as exc:
        print(f'seq2bag: error: {exc}', file=sys.stderr)
        return 2
    gt_path = write_groundtruth(summary.path / 'groundtruth.txt', seq.groundtruth[:summary.frames])
    span = (summary.end_ns - summary.start_ns) / 1e9
    images = 'compressed' if args.compressed else 'raw'
    print(f'{summary.path}: {summary.frames} frames ({args.storage}, {span:.2f} s, {images}, '
          f'depth {args.depth_encoding}) on {", ".join(summary.topics.values())}; '
          f'ground truth {gt_path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
