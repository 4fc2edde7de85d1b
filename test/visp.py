# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Real RGB-D frames from the Debian package visp-images-data (ViSP test images).

The tests use the RealSense SR300 sequence mbt-depth/castel and two photographs. They come from
the installed package (``/usr/share/visp-images-data``) or, on any machine with apt and no root,
from the same package unpacked into a cache: ``python test/visp.py`` (run by ``./run.sh test``)
does ``apt-get download visp-images-data`` and ``dpkg -x`` into
``$XDG_CACHE_HOME/mmdff_ros/visp-images-data`` (default ``~/.cache``). A test that needs the
frames fails, with these instructions, when neither is there.
"""
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile

import numpy as np

PACKAGE = 'visp-images-data'
DATA = Path('usr/share/visp-images-data')  # the package's data folder, relative to /
SYSTEM = '/' / DATA
SR300_DEPTH_SCALE = 0.000124986647  # m per unit (ViSP testGenericTrackerDepth.cpp, "SR300")
HOW = (f'the tests need the Debian package {PACKAGE}: run `python test/visp.py` (apt-get '
       f'download + dpkg -x into the cache, no root needed; ./run.sh test does it) or '
       f'`apt-get install {PACKAGE}`')


def cache_root() -> Path:
    """Where ``fetch`` unpacks the package (its /usr/share/visp-images-data inside)."""
    base = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    return Path(base) / 'mmdff_ros' / PACKAGE


def data_root() -> Path:
    """Return the package's data folder: installed, else unpacked in the cache (may not exist)."""
    if (SYSTEM / 'ViSP-images').is_dir():
        return SYSTEM
    return cache_root() / DATA


def visp_path(relative: str) -> Path:
    """Return a file or folder under ViSP-images; fail the calling test (with HOW) when missing."""
    path = data_root() / 'ViSP-images' / relative
    if not path.exists():
        import pytest
        pytest.fail(f'{path} missing: {HOW}', pytrace=False)
    return path


def fetch(dest: Path) -> Path:
    """``apt-get download`` the package and ``dpkg -x`` it into ``dest`` (no root needed)."""
    target = dest / DATA
    if (target / 'ViSP-images').is_dir():
        return target
    dest.mkdir(parents=True, exist_ok=True)
    # Download and unpack beside dest, so that the final rename stays on one file system.
    with tempfile.TemporaryDirectory(dir=dest) as tmp:
        subprocess.run(['apt-get', 'download', '-q', PACKAGE], cwd=tmp, check=True,
                       stdout=subprocess.DEVNULL, timeout=600)
        (deb,) = Path(tmp).glob(f'{PACKAGE}_*.deb')
        subprocess.run(['dpkg', '-x', str(deb), str(Path(tmp) / 'root')], check=True,
                       timeout=600)
        shutil.rmtree(dest / 'usr', ignore_errors=True)
        (Path(tmp) / 'root' / 'usr').rename(dest / 'usr')
    return target


def read_visp_depth(path):
    """Read ViSP .bin: uint32 LE height, width, then height*width uint16 LE depth (0 = missing)."""
    raw = Path(path).read_bytes()
    h, w = np.frombuffer(raw[:8], '<u4')
    d = np.frombuffer(raw[8:8 + 2 * h * w], '<u2').reshape(h, w).astype(np.float32)
    d *= SR300_DEPTH_SCALE
    d[d == 0] = np.nan
    return d


def castel_depth_files():
    """List the castel depth frames in order; fail the test when the package cannot be found."""
    files = sorted(visp_path('mbt-depth/castel/castel').glob('depth_image_*.bin'))
    if not files:
        import pytest
        pytest.fail(f'no castel depth frames in {data_root()}: {HOW}', pytrace=False)
    return files


def castel_frames():
    """
    Load the 30 castel frames as Frames: the grey image as RGB, SR300 depth.

    The depth camera is ~2.5 cm beside the colour one and not registered: depth is only roughly
    aligned.
    """
    import cv2
    from mmdff_ros.frame import Frame, Intrinsics
    k = Intrinsics(615.1674804688, 615.1675415039, 312.1889953613, 243.4373779297)  # chateau.xml
    images = sorted(visp_path('mbt-depth/castel/castel').glob('image_*.pgm'))
    frames = []
    for i, (image, depth) in enumerate(zip(images, castel_depth_files())):
        grey = cv2.imread(str(image), cv2.IMREAD_GRAYSCALE)
        frames.append(Frame(cv2.cvtColor(grey, cv2.COLOR_GRAY2RGB), read_visp_depth(depth), k,
                            i / 30.0))
    return frames


if __name__ == '__main__':  # python test/visp.py: make the frames available (./run.sh test)
    if (data_root() / 'ViSP-images').is_dir():
        sys.exit(0)
    try:
        print(f'{PACKAGE}: unpacked into {fetch(cache_root())}')
    except (OSError, ValueError, subprocess.SubprocessError) as exc:
        sys.exit(f'could not fetch {PACKAGE} ({exc}); {HOW}')
