# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
rosbag2 recordings as RGB-D sequences (ROS-free): :func:`load_bag`.

Read with ``rosbags`` (pure Python, typestore ``Stores.ROS2_JAZZY``), never rclpy; the colour and
depth topics are picked by the drivers' conventional names (or named), paired by the node's
ApproximateTime rule (``mmdff_ros.sync``) and decoded by ``mmdff_ros.image_encodings`` /
``mmdff_ros.compressed``, the code the node uses. ``datasets.load_sequence`` dispatches here.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Iterator, Optional
import warnings

import numpy as np

from .datasets import _bag_root, _first_box, _make_frame, DatasetError, read_groundtruth, \
    RGBDSequence
from ..compressed import compressed_depth_to_metres, compressed_to_rgb
from ..frame import Frame, Intrinsics
from ..image_encodings import color_to_rgb, depth_to_metres, ImageConversionError
from ..sync import pair_stamps

IMAGE_TYPE = 'sensor_msgs/msg/Image'
COMPRESSED_TYPE = 'sensor_msgs/msg/CompressedImage'
INFO_TYPE = 'sensor_msgs/msg/CameraInfo'
# image_transport transports read for each stream, the preferred (lossless) first.
COLOR_TRANSPORTS = ('raw', 'compressed')
DEPTH_TRANSPORTS = ('raw', 'compressedDepth')
# Depth streams registered to colour: RealSense (align_depth.enable), Azure Kinect, openni2.
REGISTERED_DEPTH_STREAMS = ('aligned_depth_to_color', 'depth_to_rgb', 'depth_registered')


def _stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _transport(topic: str, msgtype: str) -> tuple[str, str]:
    """
    Split an image topic into (base topic, transport), image_transport style.

    Raw is on the base name, ``<base>/compressed`` and ``<base>/compressedDepth`` are
    CompressedImage.
    """
    if msgtype == COMPRESSED_TYPE:
        base, _, suffix = topic.rpartition('/')
        return base, suffix
    return topic, 'raw'


def _stream_rank(base: str, kind: str) -> Optional[int]:
    """
    How conventionally ``base`` names a ``kind`` stream (lower is better, None: it is not).

    Colour: ``.../color/<image>`` (RealSense, Astra) or ``.../rgb/<image>`` (Azure Kinect,
    openni2), else any other image topic whose name has no depth/infrared word (rank 1).
    Depth: registered to colour first (``aligned_depth_to_color`` RealSense, ``depth_to_rgb``
    Azure Kinect, ``depth_registered`` openni2), then ``.../depth/<image>`` (unregistered on
    those drivers unless registration is on; seq2bag writes registered depth there).
    """
    parts = base.lower().strip('/').split('/')
    stream = parts[-2] if len(parts) >= 2 else ''
    if kind == 'colour':
        if stream in ('color', 'rgb'):
            return 0
        if any(p.startswith(('depth', 'ir', 'infra', 'disparity', 'confidence')) for p in parts):
            return None
        return 1 if any(w in base.lower() for w in ('color', 'rgb', 'image')) else None
    if stream in REGISTERED_DEPTH_STREAMS:
        return 0
    if stream == 'depth':
        return 1
    return 2 if 'depth' in base.lower() else None


def _pick_topic(topics: dict[str, str], wanted: Optional[str], kind: str, root: Path) -> str:
    """
    Pick the colour or depth image topic of a bag: ``wanted``, or the most conventional name.

    Raw ``Image`` topics and their image_transport ``CompressedImage`` topics (``/compressed``
    for colour, ``/compressedDepth`` for depth) are candidates; for one base topic the raw one
    is taken (lossless). Several equally conventional streams are an error that lists them.
    """
    transports = COLOR_TRANSPORTS if kind == 'colour' else DEPTH_TRANSPORTS
    if wanted:
        if topics.get(wanted) not in (IMAGE_TYPE, COMPRESSED_TYPE) or \
                _transport(wanted, topics[wanted])[1] not in transports:
            raise DatasetError(f'{root}: no {IMAGE_TYPE} topic {wanted!r} (or its '
                               f'{"/".join(transports[1:])} transport) for the {kind} stream '
                               f'(topics: {sorted(topics)})')
        return wanted
    ranked: dict[str, tuple[int, int, str]] = {}  # base -> (rank, transport order, topic)
    for topic, msgtype in topics.items():
        if msgtype not in (IMAGE_TYPE, COMPRESSED_TYPE):
            continue
        base, transport = _transport(topic, msgtype)
        rank = _stream_rank(base, kind)
        if rank is None or transport not in transports:
            continue
        entry = (rank, transports.index(transport), topic)
        ranked[base] = min(ranked.get(base, entry), entry)
    best = min((rank for rank, _, _ in ranked.values()), default=None)
    found = sorted(topic for rank, _, topic in ranked.values() if rank == best)
    if len(found) != 1:
        raise DatasetError(f'{root}: cannot tell which {IMAGE_TYPE} topic is the {kind} stream '
                           f'(candidates: {found or sorted(topics)}); name it explicitly')
    return found[0]


def _pick_info(topics: dict[str, str], wanted: Optional[str], color_topic: str,
               root: Path) -> Optional[str]:
    """Pick the camera_info beside the colour (``<ns>/color/camera_info``), else the only one."""
    infos = sorted(t for t, ty in topics.items() if ty == INFO_TYPE)
    if wanted:
        if wanted not in infos:
            raise DatasetError(f'{root}: no {INFO_TYPE} topic {wanted!r} (topics: {infos})')
        return wanted
    beside = _transport(color_topic, topics[color_topic])[0].rpartition('/')[0] + '/camera_info'
    if beside in infos:
        return beside
    not_depth = [t for t in infos if 'depth' not in t]
    return (not_depth or infos or [None])[0]


def _decoder(msgtype: str, kind: str) -> Callable:
    if msgtype == COMPRESSED_TYPE:
        return compressed_to_rgb if kind == 'colour' else compressed_depth_to_metres
    return color_to_rgb if kind == 'colour' else depth_to_metres


def _open(root: Path):
    """Open the recording with rosbags' Reader (a DatasetError if it cannot)."""
    from rosbags.rosbag2 import Reader
    try:
        return Reader(root)
    except Exception as exc:  # rosbags raises its own ReaderError and OSError variants
        raise DatasetError(f'{root}: cannot open rosbag2: {exc}') from None


def _scan(root: Path, store, color_topic: Optional[str], depth_topic: Optional[str],
          info_topic: Optional[str]):
    """
    Pass 1 over the bag: pick the topics, read the image stamps in recorded order.

    Returns the topics' types, the colour, depth and info topics, the (0 colour | 1 depth,
    header stamp ns) arrivals and the first camera_info's intrinsics (None: none).
    """
    with _open(root) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        ct = _pick_topic(topics, color_topic, 'colour', root)
        dt = _pick_topic(topics, depth_topic, 'depth', root)
        it = _pick_info(topics, info_topic, ct, root)
        arrivals: list[tuple[int, int]] = []
        K = None
        for conn, _, raw in reader.messages([c for c in reader.connections
                                             if c.topic in (ct, dt, it)]):
            msg = store.deserialize_cdr(raw, conn.msgtype)
            if conn.topic == it:
                if K is None and any(msg.k):
                    K = Intrinsics.from_k(msg.k)
            else:
                stamp = msg.header.stamp
                arrivals.append((int(conn.topic == dt), stamp.sec * 10**9 + stamp.nanosec))
    return topics, ct, dt, it, arrivals, K


def _pairs(root: Path, arrivals: list[tuple[int, int]], queue_size: int, slop: float,
           topics: tuple[str, str]) -> list[tuple[int, int]]:
    """Pair colour with depth by the node's rule: (colour index, depth index), colour order."""
    try:
        pairs = sorted(pair_stamps(arrivals, 2, queue_size, slop))
    except ValueError as exc:  # a bad slop or queue_size
        raise DatasetError(f'{root}: cannot pair colour with depth: {exc}') from None
    if not pairs:
        raise DatasetError(f'{root}: no colour/depth pair within {slop} s on {topics[0]} and '
                           f'{topics[1]}')
    n_colour = sum(1 for index, _ in arrivals if index == 0)
    if len(pairs) < n_colour:
        warnings.warn(f'{root}: {n_colour - len(pairs)} colour images have no depth '
                      f'image within {slop} s and are skipped', stacklevel=3)
    return pairs


class _BagFrames:
    """Pass 2, per iteration: the paired frames, decoded as they come (frames read lazily)."""

    def __init__(self, root: Path, store, topics: dict[str, str], ct: str, dt: str,
                 pairs: list[tuple[int, int]], K: Optional[Intrinsics]):
        self.root, self.store, self.ct, self.dt, self.pairs, self.K = root, store, ct, dt, \
            pairs, K
        self.depth_for = dict(pairs)
        self.decode_color = _decoder(topics[ct], 'colour')
        self.decode_depth = _decoder(topics[dt], 'depth')

    def __call__(self) -> Iterator[Frame]:
        """Yield the frames in colour order (each once its colour and depth were read)."""
        ct, dt, depth_for = self.ct, self.dt, self.depth_for
        colours: dict[int, tuple] = {}
        depths: dict[int, np.ndarray] = {}
        wanted_depth = set(depth_for.values())
        order = iter(c for c, _ in self.pairs)
        nxt = next(order, None)
        counts = {ct: 0, dt: 0}
        with _open(self.root) as reader:
            conns = [c for c in reader.connections if c.topic in (ct, dt)]
            for conn, _, raw in reader.messages(conns):
                i = counts[conn.topic]
                counts[conn.topic] += 1
                try:
                    if conn.topic == ct and i in depth_for:
                        msg = self.store.deserialize_cdr(raw, conn.msgtype)
                        colours[i] = (self.decode_color(msg), _stamp(msg))
                    elif conn.topic == dt and i in wanted_depth:
                        depths[i] = self.decode_depth(self.store.deserialize_cdr(raw,
                                                                                 conn.msgtype))
                except ImageConversionError as exc:
                    raise DatasetError(f'{self.root}: {conn.topic} message {i}: {exc}') from None
                while nxt is not None and nxt in colours and depth_for[nxt] in depths:
                    yield self._frame(nxt, *colours.pop(nxt), depths.pop(depth_for[nxt]))
                    nxt = next(order, None)

    def _frame(self, index: int, color: np.ndarray, stamp: float, depth: np.ndarray) -> Frame:
        if self.K is None:
            self.K = Intrinsics.default_for(color.shape[1], color.shape[0])
            warnings.warn(f'{self.root}: no camera_info; using Kinect-v1 defaults', stacklevel=3)
        return _make_frame(color, depth, self.K, stamp, f'{self.root} frame {index}')


def load_bag(path: str | Path, groundtruth: str | Path, *, color_topic: Optional[str] = None,
             depth_topic: Optional[str] = None, info_topic: Optional[str] = None,
             slop: Optional[float] = None, queue_size: Optional[int] = None) -> RGBDSequence:
    """
    Load a rosbag2 recording (MCAP or sqlite3) + a GT file with one x,y,w,h row per paired frame.

    Colour and depth may be raw Images or image_transport's compressed / compressedDepth
    CompressedImages; without ``color_topic`` / ``depth_topic`` / ``info_topic`` they are picked
    by the drivers' conventional names (RealSense, Azure Kinect, openni2, seq2bag: see
    :func:`_stream_rank` and :func:`_pick_info`).

    Colour and depth are paired by header stamp with the node's rule: the stamps, in recorded
    order, go through the node's ApproximateTime synchronizer (``mmdff_ros.sync``; ``slop`` s
    and ``queue_size`` default to the node's parameters). Unpaired colour images are dropped with
    a warning. Intrinsics come from the first camera_info (else Kinect-v1 defaults).
    """
    from rosbags.typesys import get_typestore, Stores
    if slop is None or queue_size is None:
        from ..params import load_params
        defaults = load_params()
        slop = float(defaults.slop) if slop is None else slop
        queue_size = int(defaults.queue_size) if queue_size is None else queue_size
    root = _bag_root(Path(path))
    store = get_typestore(Stores.ROS2_JAZZY)
    topics, ct, dt, _, arrivals, K = _scan(root, store, color_topic, depth_topic, info_topic)
    pairs = _pairs(root, arrivals, queue_size, slop, (ct, dt))
    gt = read_groundtruth(Path(groundtruth))
    if len(gt) != len(pairs):
        raise DatasetError(f'{groundtruth}: {len(gt)} ground-truth rows for {len(pairs)} '
                           f'colour/depth pairs in {root}')
    name = root.stem if root.is_file() else root.name  # a bare file: 'rec', not 'rec.mcap'
    return RGBDSequence(name, root, 'bag', gt, _first_box(name, gt),
                        _BagFrames(root, store, topics, ct, dt, pairs, K))
