# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The real set's sources (ROS-free): where each recording's files come from and how they are read.

Public GitHub repositories at a pinned commit (a checkout, a bare mirror, a plain copy, else raw
files from the network, :func:`github_reader`), the Debian package visp-images-data
(:func:`visp_root`); every file checked against the committed ``sources.sha256``
(:class:`Checked`). Per source (``SOURCES``) the frames as (rgb, depth metres registered to
colour): the PIV recordings' PNG + MAT-files (:func:`read_mat`, no SciPy), ViSP's castel
(SR300), Bonn's TUM layout (``tumset``); :func:`register_depth` maps depth into the colour
camera.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path
import shutil
import subprocess
import tempfile
from typing import Callable, Optional
import urllib.request
import zlib

import cv2
import numpy as np

from . import tumset

VISP_PACKAGE = 'visp-images-data'
VISP_DATA = Path('usr/share/visp-images-data')   # the package's data folder, relative to /


class RealSetError(ValueError):
    """A source that cannot be read, a checksum that does not match, a bad sequence file."""


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/mmdff_ros`` (default ``~/.cache/mmdff_ros``)."""
    base = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    return Path(base) / 'mmdff_ros'


# ----------------------------------------------------------------------------- MAT-files

_MI_MATRIX, _MI_COMPRESSED = 14, 15
_MI_DTYPES = {1: '<i1', 2: '<u1', 3: '<i2', 4: '<u2', 5: '<i4', 6: '<u4', 7: '<f4', 9: '<f8',
              12: '<i8', 13: '<u8'}
_MX_STRUCT = 2


def _elements(buf: bytes):
    """Yield (type, payload) of the data elements in ``buf`` (MAT v5 tags, 8-byte aligned)."""
    pos = 0
    while pos + 8 <= len(buf):
        word = int.from_bytes(buf[pos:pos + 4], 'little')
        if word >> 16:  # small data element: type and size in one word, data in the next
            yield word & 0xFFFF, buf[pos + 4:pos + 4 + (word >> 16)]
            pos += 8
            continue
        size = int.from_bytes(buf[pos + 4:pos + 8], 'little')
        yield word, buf[pos + 8:pos + 8 + size]
        pos += 8 + size + (-size % 8 if word != _MI_COMPRESSED else 0)


def _matrix(payload: bytes):
    parts = list(_elements(payload))
    flags, dims = np.frombuffer(parts[0][1], '<u4'), np.frombuffer(parts[1][1], '<i4')
    if flags[0] & 0xFF == _MX_STRUCT:
        length = int(np.frombuffer(parts[3][1], '<i4')[0])
        raw = parts[4][1]
        names = [raw[i:i + length].split(b'\0')[0].decode() for i in range(0, len(raw), length)]
        return {n: _matrix(p) for n, (_, p) in zip(names, parts[5:])}
    dtype, data = parts[3]
    if dtype not in _MI_DTYPES:
        raise RealSetError(f'MAT-file: unsupported data type {dtype}')
    return np.frombuffer(data, _MI_DTYPES[dtype]).reshape(tuple(dims), order='F')


def read_mat(data: bytes) -> dict:
    """
    Read the variables of a MATLAB v5 MAT-file: numeric arrays and structs of them.

    Enough for the PIV recordings (uint16 depth arrays, the camera-parameter struct) without
    SciPy; MATLAB's column-major order is kept (arrays come out as MATLAB shows them).
    """
    if len(data) < 128 or not data.startswith(b'MATLAB 5.0'):
        raise RealSetError('not a MATLAB 5.0 MAT-file')
    out = {}
    for dtype, payload in _elements(data[128:]):
        if dtype == _MI_COMPRESSED:
            dtype, payload = next(_elements(zlib.decompress(payload)))
        if dtype == _MI_MATRIX:
            name_part = list(_elements(payload))[2][1]
            out[name_part.decode()] = _matrix(payload)
    return out


# ----------------------------------------------------------------------------- registration

def register_depth(depth_m: np.ndarray, k_depth: np.ndarray, k_color: np.ndarray,
                   rotation: np.ndarray, translation: np.ndarray,
                   shape: tuple[int, int]) -> np.ndarray:
    """
    Map a depth image (metres, 0 or NaN invalid) into the colour camera (registered depth).

    Each depth pixel is back-projected with ``k_depth``, moved by ``X_c = R X_d + t`` and
    projected with ``k_color`` (3x3, 0-based pixels); where several land on one colour pixel the
    nearest wins. Colour pixels no depth pixel lands on are 0 (invalid), as in a driver's aligned
    depth.
    """
    h, w = depth_m.shape
    v, u = np.mgrid[0:h, 0:w]
    z = np.nan_to_num(depth_m.astype(np.float64), nan=0.0)
    ok = z > 0
    z, u, v = z[ok], u[ok], v[ok]
    pts = np.stack([(u - k_depth[0, 2]) * z / k_depth[0, 0],
                    (v - k_depth[1, 2]) * z / k_depth[1, 1], z])
    pc = rotation @ pts + np.asarray(translation, np.float64).reshape(3, 1)
    zc = pc[2]
    front = zc > 0
    uc = np.round(k_color[0, 0] * pc[0, front] / zc[front] + k_color[0, 2]).astype(np.int64)
    vc = np.round(k_color[1, 1] * pc[1, front] / zc[front] + k_color[1, 2]).astype(np.int64)
    zc = zc[front]
    inside = (uc >= 0) & (uc < shape[1]) & (vc >= 0) & (vc < shape[0])
    out = np.full(shape[0] * shape[1], np.inf)
    np.minimum.at(out, vc[inside] * shape[1] + uc[inside], zc[inside])
    out[np.isinf(out)] = 0.0
    return out.reshape(shape)


# ----------------------------------------------------------------------------- sources

def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def read_checksums(path: Path) -> dict[str, str]:
    """``sha256sum`` format: '<hex>  <name>' per line."""
    out = {}
    for line in path.read_text().splitlines():
        if line.strip():
            digest, name = line.split(maxsplit=1)
            out[name.strip()] = digest
    return out


def _is_git_dir(path: Path) -> bool:
    return (path / 'HEAD').is_file() and (path / 'objects').is_dir()


def github_reader(repository: str, commit: str, local: Optional[Path]) -> Callable[[str], bytes]:
    """
    Return a reader path -> bytes for ``repository`` at ``commit``.

    ``local``: a checkout (its .git is used, so the pinned commit is read whatever is checked
    out), a bare mirror, or a plain copy of the files; None: raw.githubusercontent.com, each file
    cached under ``~/.cache/mmdff_ros/downloads``.
    """
    if local is not None:
        git_dir = local / '.git' if (local / '.git').exists() else local
        if _is_git_dir(git_dir):
            def read_git(name: str) -> bytes:
                proc = subprocess.run(['git', '--git-dir', str(git_dir), 'show',
                                       f'{commit}:{name}'], capture_output=True, timeout=120)
                if proc.returncode != 0:
                    raise RealSetError(f'{git_dir}: cannot read {commit[:10]}:{name}: '
                                       f'{proc.stderr.decode(errors="replace").strip()}')
                return proc.stdout
            return read_git

        def read_plain(name: str) -> bytes:
            try:
                return (local / name).read_bytes()
            except OSError as exc:
                raise RealSetError(f'{local}: {exc}') from None
        return read_plain
    downloads = cache_dir() / 'downloads' / repository.replace('/', '+') / commit

    def read_url(name: str) -> bytes:
        target = downloads / name
        if not target.is_file():
            url = f'https://raw.githubusercontent.com/{repository}/{commit}/{name}'
            try:
                with urllib.request.urlopen(url, timeout=60) as response:
                    data = response.read()
            except OSError as exc:
                raise RealSetError(f'cannot download {url}: {exc} (give a local clone with '
                                   '--source)') from None
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        return target.read_bytes()
    return read_url


def visp_root(local: Optional[Path]) -> Path:
    """
    Return the ViSP-images folder: ``local``, the installed package, else unpacked in the cache.

    Unpacking runs ``apt-get download visp-images-data`` and ``dpkg -x`` (no root needed).
    """
    candidates = [local, local / VISP_DATA] if local is not None else \
        [Path('/') / VISP_DATA, cache_dir() / VISP_PACKAGE / VISP_DATA]
    for c in candidates:
        if (c / 'ViSP-images').is_dir():
            return c / 'ViSP-images'
    if local is not None:
        raise RealSetError(f'{local}: no ViSP-images folder (expected the unpacked '
                           f'{VISP_PACKAGE} root or its {VISP_DATA})')
    return fetch_debian_package(cache_dir() / VISP_PACKAGE) / 'ViSP-images'


def fetch_debian_package(dest: Path, package: str = VISP_PACKAGE) -> Path:
    """Download ``package`` (apt-get download) and unpack it (dpkg -x) into ``dest``."""
    target = dest / VISP_DATA
    if (target / 'ViSP-images').is_dir():
        return target
    dest.mkdir(parents=True, exist_ok=True)
    # Download and unpack beside dest, so that the final rename stays on one file system.
    with tempfile.TemporaryDirectory(dir=dest) as tmp:
        subprocess.run(['apt-get', 'download', '-q', package], cwd=tmp, check=True,
                       stdout=subprocess.DEVNULL, timeout=600)
        (deb,) = Path(tmp).glob(f'{package}_*.deb')
        subprocess.run(['dpkg', '-x', str(deb), str(Path(tmp) / 'root')], check=True,
                       timeout=600)
        shutil.rmtree(dest / 'usr', ignore_errors=True)
        (Path(tmp) / 'root' / 'usr').rename(dest / 'usr')
    return target


# ----------------------------------------------------------------------------- frames

class Checked:
    """A reader that checks every file it returns against the committed sha256 list."""

    def __init__(self, read: Callable[[str], bytes], checksums: dict[str, str], prefix: str,
                 where: Path):
        self.read, self.checksums, self.prefix, self.where = read, checksums, prefix, where

    def __contains__(self, name: str) -> bool:
        """Whether ``name`` is a committed source file (a list may name files a source lacks)."""
        return f'{self.prefix}/{name}' in self.checksums

    def __call__(self, name: str) -> bytes:
        key = f'{self.prefix}/{name}'
        if key not in self.checksums:
            raise RealSetError(f'{key}: not in {self.where}')
        data = self.read(name)
        if sha256(data) != self.checksums[key]:
            raise RealSetError(f'{key}: sha256 {sha256(data)} does not match the committed '
                               f'{self.checksums[key]} (a different or damaged source)')
        return data


def piv_frames(spec: dict, read: Callable[[str], bytes]):
    """
    Yield (rgb, depth metres registered to colour) for a TrackingMovingObjects_PIV recording.

    ``cameraparametersAsus.mat`` holds Kdepth, Krgb (MATLAB 1-based pixels) and R, T (depth
    camera to colour camera, metres); depth is uint16 mm ('depth_array'), as the authors'
    get_xyz_asus.m / get_rgbd.m read them.
    """
    cam = read_mat(read('cameraparametersAsus.mat'))['cam_params']
    one_based = np.array([[0, 0, 1], [0, 0, 1], [0, 0, 0]], np.float64)
    k_depth, k_rgb = cam['Kdepth'] - one_based, cam['Krgb'] - one_based
    folder, camera = spec['folder'], spec['camera']
    for n in spec['frames']:
        png = np.frombuffer(read(f'{folder}/rgb_image{camera}_{n}.png'), np.uint8)
        bgr = cv2.imdecode(png, cv2.IMREAD_COLOR)
        if bgr is None:
            raise RealSetError(f'{folder}/rgb_image{camera}_{n}.png: not an image')
        mat = read_mat(read(f'{folder}/depth{camera}_{n}.mat'))
        depth = mat['depth_array'].astype(np.float64) * 0.001
        yield bgr[..., ::-1], register_depth(depth, k_depth, k_rgb, cam['R'], cam['T'],
                                             bgr.shape[:2])


def piv_intrinsics(read: Callable[[str], bytes]) -> tuple[float, float, float, float]:
    k = read_mat(read('cameraparametersAsus.mat'))['cam_params']['Krgb']
    return float(k[0, 0]), float(k[1, 1]), float(k[0, 2]) - 1.0, float(k[1, 2]) - 1.0


def _visp_camera(xml: str) -> np.ndarray:
    import xml.etree.ElementTree as ElementTree
    cam = ElementTree.fromstring(xml).find('camera')
    px, py, u0, v0 = (float(cam.find(t).text) for t in ('px', 'py', 'u0', 'v0'))
    return np.array([[px, 0, u0], [0, py, v0], [0, 0, 1]])


def read_visp_bin(raw: bytes) -> np.ndarray:
    """Read a ViSP depth .bin: uint32 LE height, width, then uint16 LE depth (0 = missing)."""
    h, w = (int(v) for v in np.frombuffer(raw[:8], '<u4'))
    if len(raw) < 8 + 2 * h * w:
        raise RealSetError(f'ViSP depth file: {len(raw)} bytes for {h} x {w}')
    return np.frombuffer(raw[8:8 + 2 * h * w], '<u2').reshape(h, w)


def visp_frames(spec: dict, read: Callable[[str], bytes]):
    """
    Yield (rgb, depth metres registered to colour) for ViSP's mbt-depth/castel (SR300).

    Grey images (as RGB); depth .bin = uint32 LE height, width, then uint16 LE depth in units of
    ``depth_scale`` m (ViSP's testGenericTrackerDepth: 0.000124986647 for the SR300), in the
    depth camera (chateau_depth.xml) ``depth_M_color.txt`` away from the colour camera
    (chateau.xml).
    """
    k_rgb = _visp_camera(read('mbt-depth/castel/chateau.xml').decode())
    k_depth = _visp_camera(read('mbt-depth/castel/chateau_depth.xml').decode())
    depth_m_color = np.loadtxt(read('mbt-depth/castel/depth_M_color.txt').decode().splitlines())
    color_m_depth = np.linalg.inv(depth_m_color)
    scale = float(spec['depth_scale'])
    for n in spec['frames']:
        grey = cv2.imdecode(np.frombuffer(read(f'mbt-depth/castel/castel/image_{n:04d}.pgm'),
                                          np.uint8), cv2.IMREAD_GRAYSCALE)
        depth = read_visp_bin(read(f'mbt-depth/castel/castel/depth_image_{n:04d}.bin')) * scale
        yield cv2.cvtColor(grey, cv2.COLOR_GRAY2RGB), register_depth(
            depth, k_depth, k_rgb, color_m_depth[:3, :3], color_m_depth[:3, 3], grey.shape)


def visp_intrinsics(read: Callable[[str], bytes]) -> tuple[float, float, float, float]:
    k = _visp_camera(read('mbt-depth/castel/chateau.xml').decode())
    return float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2])


def bonn_frames(spec: dict, read: Checked):
    """Yield (rgb, depth metres) of the Bonn RGB-D Dynamic recording (TUM layout, registered)."""
    return tumset.tum_frames(spec, read, read.__contains__)


def bonn_stamps(spec: dict, read: Checked) -> list[float]:
    return tumset.tum_stamps(spec, read, read.__contains__)


# name -> (frames, intrinsics, stamps or None: i / fps)
SOURCES = {'piv': (piv_frames, piv_intrinsics, None),
           'visp': (visp_frames, visp_intrinsics, None),
           'bonn': (bonn_frames, lambda read: tumset.BONN_INTRINSICS, bonn_stamps)}


def readers(spec: dict, sources: dict[str, Path], checksums: Path) -> Callable[[str], bytes]:
    """
    Return the reader for a sequence's source, checked against the sha256 list ``checksums``.

    ``sources``: local folders by source name (else the network, see the module docstring).
    """
    sums = read_checksums(checksums)
    name = spec['source']
    if name in ('piv', 'bonn'):
        read = github_reader(spec['repository'], spec['commit'], sources.get(name))
    elif name == 'visp':
        root = visp_root(sources.get('visp'))

        def read(rel: str) -> bytes:
            try:
                return (root / rel).read_bytes()
            except OSError as exc:
                raise RealSetError(f'{root}: {exc}') from None
    else:
        raise RealSetError(f'unknown source {name!r} (known: {sorted(SOURCES)})')
    return Checked(read, sums, name, checksums)
