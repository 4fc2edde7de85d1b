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
from pathlib import Path
import subprocess
import sys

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
    from mmdff_ros.eval.realsources import cache_dir
    return cache_dir() / PACKAGE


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


def read_visp_depth(path):
    """Read a ViSP depth .bin as metres (NaN = missing)."""
    from mmdff_ros.eval.realsources import read_visp_bin
    d = read_visp_bin(Path(path).read_bytes()).astype(np.float32) * SR300_DEPTH_SCALE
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
        from mmdff_ros.eval.realsources import fetch_debian_package
        print(f'{PACKAGE}: unpacked into {fetch_debian_package(cache_root(), PACKAGE)}')
    except (OSError, ValueError, subprocess.SubprocessError) as exc:
        sys.exit(f'could not fetch {PACKAGE} ({exc}); {HOW}')
