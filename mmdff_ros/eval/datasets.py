# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
RGB-D sequence loaders (ROS-free): PTB folders, VOT-RGBD folders, rosbag2 recordings + GT.

Every loader returns an :class:`RGBDSequence`; iterating it yields ``(Frame, gt_box or None)``
with frames read lazily (one at a time), so long sequences do not fill the memory.

Bags are read with ``rosbags`` (pure Python, typestore ``Stores.ROS2_JAZZY``), never rclpy; their
Image messages are decoded by ``mmdff_ros.image_encodings``, the same code the node uses.
"""
from __future__ import annotations

from dataclasses import dataclass
import json
from pathlib import Path
import re
from typing import Callable, Iterator, Optional
import warnings

import cv2
import numpy as np

from ..compressed import compressed_depth_to_metres, compressed_to_rgb
from ..frame import Frame, InputError, Intrinsics
from ..image_encodings import color_to_rgb, depth_to_metres, ImageConversionError, \
    millimetres_to_metres
from ..sync import pair_stamps

Box = tuple[float, float, float, float]

VOT_FPS = 30.0  # VOT-RGBD folders carry no timestamps: stamps are i / VOT_FPS
IMAGE_TYPE = 'sensor_msgs/msg/Image'
COMPRESSED_TYPE = 'sensor_msgs/msg/CompressedImage'
INFO_TYPE = 'sensor_msgs/msg/CameraInfo'
# image_transport transports read for each stream, the preferred (lossless) first.
COLOR_TRANSPORTS = ('raw', 'compressed')
DEPTH_TRANSPORTS = ('raw', 'compressedDepth')
# Depth streams registered to colour: RealSense (align_depth.enable), Azure Kinect, openni2.
REGISTERED_DEPTH_STREAMS = ('aligned_depth_to_color', 'depth_to_rgb', 'depth_registered')


class DatasetError(ValueError):
    """A sequence folder, bag or ground-truth file that cannot be read; the text says why."""


@dataclass
class RGBDSequence:
    """A sequence with ground truth. ``len()`` frames; iterate for ``(Frame, box or None)``."""

    name: str
    path: Path
    layout: str                          # 'ptb' | 'vot' | 'bag'
    groundtruth: list[Optional[Box]]
    init_box: Box                        # the box to initialise the tracker with (frame 0)
    _frames: Callable[[], Iterator[Frame]]
    left_out: int = 0                    # trailing frames without ground truth, not scored

    def __len__(self) -> int:
        return len(self.groundtruth)

    def frames(self) -> Iterator[Frame]:
        return self._frames()

    def __iter__(self) -> Iterator[tuple[Frame, Optional[Box]]]:
        return zip(self._frames(), self.groundtruth)


def ptb_depth_to_metres(raw: np.ndarray) -> np.ndarray:
    """
    Convert a PTB depth PNG to metres: undo the 3-bit circular shift.

    d = (d >> 3) | (d << 13) (16-bit rotation, docs/reference.md 'PTB') gives millimetres, 0
    invalid.
    """
    raw = raw.astype(np.uint16)
    return millimetres_to_metres((raw >> 3) | (raw << 13))


# ----------------------------------------------------------------------------- files

def write_groundtruth(path: str | Path, boxes) -> Path:
    """
    Write one ``x,y,w,h`` row per box, ``nan,nan,nan,nan`` for None (absent).

    This is what :func:`read_groundtruth` reads, and the ``predictions.txt`` format of
    ``evaluate``.
    """
    path = Path(path)
    path.write_text(''.join(('nan,nan,nan,nan' if b is None else
                             ','.join(f'{v:.4f}' for v in b)) + '\n' for b in boxes))
    return path


def read_groundtruth(path: Path) -> list[Optional[Box]]:
    """
    Read x,y,w,h per line (comma, tab or space separated; extra columns ignored).

    A line with NaN (or w/h <= 0) is absent. 8 numbers (VOT polygon) become its axis-aligned
    bounding box.
    """
    if not path.is_file():
        raise DatasetError(f'ground-truth file {path} not found')
    boxes: list[Optional[Box]] = []
    for n, line in enumerate(path.read_text().splitlines(), start=1):
        line = line.strip()
        if not line:
            continue
        if line.startswith('m'):
            raise DatasetError(f'{path}:{n}: VOT mask ground truth is not supported (boxes only)')
        try:
            vals = [float(v) for v in re.split(r'[,\s]+', line)]
        except ValueError:
            raise DatasetError(f'{path}:{n}: expected numbers x,y,w,h, got {line!r}') from None
        if len(vals) == 8 and not any(np.isnan(vals)):
            xs, ys = vals[0::2], vals[1::2]
            vals = [min(xs), min(ys), max(xs) - min(xs), max(ys) - min(ys)]
        if len(vals) < 4:
            raise DatasetError(f'{path}:{n}: expected 4 values x,y,w,h, got {line!r}')
        x, y, w, h = vals[:4]
        ok = all(np.isfinite(v) for v in (x, y, w, h)) and w > 0 and h > 0
        boxes.append((x, y, w, h) if ok else None)
    if not boxes:
        raise DatasetError(f'ground-truth file {path} is empty')
    return boxes


def _imread(path: Path, flags: int) -> np.ndarray:
    img = cv2.imread(str(path), flags)
    if img is None:
        raise DatasetError(f'cannot read image {path}')
    return img


def _read_color(path: Path) -> np.ndarray:
    return np.ascontiguousarray(_imread(path, cv2.IMREAD_COLOR)[..., ::-1])


def _read_depth_png(path: Path) -> np.ndarray:
    raw = _imread(path, cv2.IMREAD_UNCHANGED)
    if raw.dtype != np.uint16 or raw.ndim != 2:
        raise DatasetError(f'{path}: depth must be a single-channel 16-bit PNG, got '
                           f'{raw.dtype} with shape {raw.shape}')
    return raw


def _make_frame(color, depth, K, stamp, where) -> Frame:
    try:
        return Frame(color, depth, K, stamp)
    except InputError as exc:
        raise DatasetError(f'{where}: {exc}') from None


def _first_box(name: str, gt: list[Optional[Box]]) -> Box:
    if gt[0] is None:
        raise DatasetError(f'{name}: the first frame has no ground-truth box, so the '
                           'tracker cannot start')
    return gt[0]


def _numbered(folder: Path, exts: tuple[str, ...]) -> list[Path]:
    files = [p for p in folder.iterdir() if p.suffix.lower() in exts] if folder.is_dir() else []

    def number(p: Path) -> int:
        found = re.findall(r'\d+', p.stem)
        return int(found[-1]) if found else -1
    return sorted(files, key=lambda p: (number(p), p.name))


def load_vot(path: str | Path, groundtruth: str | Path | None = None) -> RGBDSequence:
    """
    Load a VOT-RGBD folder.

    color/00000001.jpg|png, depth/00000001.png (uint16 mm, 0 invalid), groundtruth.txt, optional
    intrinsics.txt 'fx fy cx cy' (else Kinect-v1 defaults), optional timestamps.txt, one stamp (s)
    per line (not VOT's; the generator writes it; else i / 30).
    """
    path = Path(path)
    colors = _numbered(path / 'color', ('.jpg', '.jpeg', '.png'))
    depths = _numbered(path / 'depth', ('.png',))
    if not colors or not depths:
        raise DatasetError(f'{path}: not a VOT-RGBD sequence (needs color/*.jpg|png and '
                           'depth/*.png)')
    if len(colors) != len(depths):
        raise DatasetError(f'{path}: {len(colors)} colour images but {len(depths)} depth images')
    gt = read_groundtruth(Path(groundtruth) if groundtruth else path / 'groundtruth.txt')
    if len(gt) != len(colors):
        raise DatasetError(f'{path}: {len(gt)} ground-truth rows for {len(colors)} frames')
    first = _read_color(colors[0])
    K_file = path / 'intrinsics.txt'
    if K_file.is_file():
        try:
            fx, fy, cx, cy = (float(v) for v in K_file.read_text().split()[:4])
            K = Intrinsics(fx, fy, cx, cy)
        except (ValueError, InputError) as exc:
            raise DatasetError(f'{K_file}: expected "fx fy cx cy": {exc}') from None
    else:
        K = Intrinsics.default_for(first.shape[1], first.shape[0])
        warnings.warn(f'{path}: no intrinsics.txt; using Kinect-v1 defaults fx=fy={K.fx} '
                      f'cx={K.cx} cy={K.cy}', stacklevel=2)

    stamps = [i / VOT_FPS for i in range(len(colors))]
    stamp_file = path / 'timestamps.txt'
    if stamp_file.is_file():
        try:
            stamps = [float(v) for v in stamp_file.read_text().split()]
        except ValueError as exc:
            raise DatasetError(f'{stamp_file}: expected one stamp (s) per line: {exc}') from None
        if len(stamps) != len(colors):
            raise DatasetError(f'{stamp_file}: {len(stamps)} stamps for {len(colors)} frames')

    def frames() -> Iterator[Frame]:
        for c, d, t in zip(colors, depths, stamps):
            yield _make_frame(_read_color(c), millimetres_to_metres(_read_depth_png(d)), K, t, c)
    return RGBDSequence(path.name, path, 'vot', gt, _first_box(path.name, gt), frames)


def load_ptb(path: str | Path, groundtruth: str | Path | None = None) -> RGBDSequence:
    """
    Load a PTB folder.

    rgb/r-<ts>-<n>.png, depth/d-<ts>-<n>.png (3-bit circular shift), frames.json
    (K, imageTimestamp/imageFrameID, depthTimestamp/depthFrameID), <name>.txt GT, init.txt.
    """
    path = Path(path)
    meta_file = path / 'frames.json'
    try:
        meta = json.loads(meta_file.read_text())
    except (OSError, ValueError) as exc:
        raise DatasetError(f'{path}: not a PTB sequence (cannot read frames.json: {exc})'
                           ) from None
    try:
        K = Intrinsics.from_k(meta['K'])
    except (KeyError, InputError) as exc:
        raise DatasetError(f'{meta_file}: K must be a 3x3 camera matrix ({exc})') from None
    keys = ('imageTimestamp', 'imageFrameID', 'depthTimestamp', 'depthFrameID')
    if all(key in meta for key in keys):
        its, ids, dts, dids = (list(meta[key]) for key in keys)
        if not len(its) == len(ids) == len(dts) == len(dids):
            raise DatasetError(f'{meta_file}: timestamp and frame-id lists differ in length')
        colors = [path / 'rgb' / f'r-{t}-{n}.png' for t, n in zip(its, ids)]
        depths = [path / 'depth' / f'd-{t}-{n}.png' for t, n in zip(dts, dids)]
        # Timestamps are taken as microseconds (Kinect/OpenNI clock) -- an assumption.
        stamps = [(t - its[0]) * 1e-6 for t in its]
    else:
        colors = _numbered(path / 'rgb', ('.png',))
        depths = _numbered(path / 'depth', ('.png',))
        stamps = [i / VOT_FPS for i in range(len(colors))]
    if len(colors) != len(depths):
        raise DatasetError(f'{path}: {len(colors)} colour images but {len(depths)} depth images')
    gt_file = Path(groundtruth) if groundtruth else path / f'{path.name}.txt'
    gt = read_groundtruth(gt_file)
    if len(gt) > len(colors):
        raise DatasetError(f'{path}: {len(gt)} ground-truth rows for {len(colors)} frames')
    # PTB's own folders may list more frames than they label (bear_front: 281 rows for 295
    # frames): the trailing frames cannot be scored and are left out, not refused.
    left_out = len(colors) - len(gt)
    if left_out:
        warnings.warn(f'{path}: {len(gt)} ground-truth rows for {len(colors)} frames; the last '
                      f'{left_out} frames have no ground truth and are left out', stacklevel=2)
        colors, depths, stamps = colors[:len(gt)], depths[:len(gt)], stamps[:len(gt)]
    missing = [p for p in colors + depths if not p.is_file()]
    if missing or not colors:
        raise DatasetError(f'{path}: {len(missing)} of the PTB images listed in frames.json are '
                           f'missing (first: {missing[0] if missing else "rgb/ is empty"})')
    init_file = path / 'init.txt'
    init = read_groundtruth(init_file)[0] if init_file.is_file() else _first_box(path.name, gt)
    if init is None:
        raise DatasetError(f'{init_file}: the initial box is not a valid x,y,w,h')

    def frames() -> Iterator[Frame]:
        for c, d, t in zip(colors, depths, stamps):
            yield _make_frame(_read_color(c), ptb_depth_to_metres(_read_depth_png(d)), K, t, c)
    return RGBDSequence(path.name, path, 'ptb', gt, init, frames, left_out)


# ----------------------------------------------------------------------------- rosbag2

def _stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _bag_root(path: Path) -> Path:
    """Return what rosbags opens: the recording's folder, or a bare .mcap / .db3 (no metadata)."""
    return path.parent if path.is_file() and (path.parent / 'metadata.yaml').is_file() else path


def is_bag(path: str | Path) -> bool:
    path = Path(path)
    root = _bag_root(path)
    return (root / 'metadata.yaml').is_file() or path.suffix in ('.mcap', '.db3')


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
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores
    if slop is None or queue_size is None:
        from ..params import load_params
        defaults = load_params()
        slop = float(defaults.slop) if slop is None else slop
        queue_size = int(defaults.queue_size) if queue_size is None else queue_size
    root = _bag_root(Path(path))
    store = get_typestore(Stores.ROS2_JAZZY)

    def open_reader():
        try:
            return Reader(root)
        except Exception as exc:  # rosbags raises its own ReaderError and OSError variants
            raise DatasetError(f'{root}: cannot open rosbag2: {exc}') from None

    with open_reader() as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        ct = _pick_topic(topics, color_topic, 'colour', root)
        dt = _pick_topic(topics, depth_topic, 'depth', root)
        it = _pick_info(topics, info_topic, ct, root)
        # Pass 1: stamps only, in recorded order, to pair colour with depth.
        arrivals: list[tuple[int, int]] = []  # (0 colour | 1 depth, header stamp ns)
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
    try:
        pairs = sorted(pair_stamps(arrivals, 2, queue_size, slop))
    except ValueError as exc:  # a bad slop or queue_size
        raise DatasetError(f'{root}: cannot pair colour with depth: {exc}') from None
    if not pairs:
        raise DatasetError(f'{root}: no colour/depth pair within {slop} s on {ct} and {dt}')
    n_colour = sum(1 for index, _ in arrivals if index == 0)
    if len(pairs) < n_colour:
        warnings.warn(f'{root}: {n_colour - len(pairs)} colour images have no depth '
                      f'image within {slop} s and are skipped', stacklevel=2)
    gt = read_groundtruth(Path(groundtruth))
    if len(gt) != len(pairs):
        raise DatasetError(f'{groundtruth}: {len(gt)} ground-truth rows for {len(pairs)} '
                           f'colour/depth pairs in {root}')
    depth_for = dict(pairs)
    decode_color, decode_depth = _decoder(topics[ct], 'colour'), _decoder(topics[dt], 'depth')

    def frames() -> Iterator[Frame]:
        nonlocal K
        colours: dict[int, tuple] = {}
        depths: dict[int, np.ndarray] = {}
        wanted_depth = set(depth_for.values())
        order = iter(c for c, _ in pairs)
        nxt = next(order, None)
        counts = {ct: 0, dt: 0}
        with open_reader() as reader:
            conns = [c for c in reader.connections if c.topic in (ct, dt)]
            for conn, _, raw in reader.messages(conns):
                i = counts[conn.topic]
                counts[conn.topic] += 1
                try:
                    if conn.topic == ct and i in depth_for:
                        msg = store.deserialize_cdr(raw, conn.msgtype)
                        colours[i] = (decode_color(msg), _stamp(msg))
                    elif conn.topic == dt and i in wanted_depth:
                        depths[i] = decode_depth(store.deserialize_cdr(raw, conn.msgtype))
                except ImageConversionError as exc:
                    raise DatasetError(f'{root}: {conn.topic} message {i}: {exc}') from None
                while nxt is not None and nxt in colours and depth_for[nxt] in depths:
                    color, stamp = colours.pop(nxt)
                    depth = depths.pop(depth_for[nxt])
                    if K is None:
                        K = Intrinsics.default_for(color.shape[1], color.shape[0])
                        warnings.warn(f'{root}: no camera_info; using Kinect-v1 defaults',
                                      stacklevel=2)
                    yield _make_frame(color, depth, K, stamp, f'{root} frame {nxt}')
                    nxt = next(order, None)
    name = root.stem if root.is_file() else root.name  # a bare file: 'rec', not 'rec.mcap'
    return RGBDSequence(name, root, 'bag', gt, _first_box(name, gt), frames)


# ----------------------------------------------------------------------------- dispatch

def load_sequence(path: str | Path, groundtruth: str | Path | None = None,
                  **bag_options) -> RGBDSequence:
    """Detect the layout of ``path`` (PTB folder, VOT-RGBD folder, rosbag2) and load it."""
    path = Path(path)
    if not path.exists():
        raise DatasetError(f'{path} does not exist')
    if is_bag(path):
        if groundtruth is None:
            raise DatasetError(f'{path} is a rosbag2 recording: pass its ground-truth file '
                               '(--groundtruth)')
        return load_bag(path, groundtruth, **bag_options)
    if (path / 'frames.json').is_file():
        return load_ptb(path, groundtruth)
    if (path / 'color').is_dir():
        return load_vot(path, groundtruth)
    raise DatasetError(f'{path}: not a sequence: expected a PTB folder (frames.json, rgb/, '
                       'depth/), a VOT-RGBD folder (color/, depth/, groundtruth.txt) or a rosbag2 '
                       'recording (metadata.yaml)')


def find_sequences(root: str | Path) -> list[Path]:
    """Sequence folders directly under ``root`` (or ``root`` itself if it is one), sorted."""
    root = Path(root)

    def is_seq(p: Path) -> bool:
        return (p / 'frames.json').is_file() or (p / 'color').is_dir() or is_bag(p)
    if is_seq(root):
        return [root]
    return sorted(p for p in root.iterdir() if p.is_dir() and is_seq(p)) if root.is_dir() else []
