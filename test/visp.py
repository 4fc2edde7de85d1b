"""Real RealSense SR300 depth frames from the Debian package visp-images-data (ViSP mbt-depth)."""
from pathlib import Path

import numpy as np
import pytest

CASTEL = Path('/usr/share/visp-images-data/ViSP-images/mbt-depth/castel/castel')
SR300_DEPTH_SCALE = 0.000124986647  # m per unit (ViSP testGenericTrackerDepth.cpp, "SR300")


def read_visp_depth(path):
    """ViSP .bin: uint32 LE height, width, then height*width uint16 LE raw depth (0 = missing)."""
    raw = Path(path).read_bytes()
    h, w = np.frombuffer(raw[:8], '<u4')
    d = np.frombuffer(raw[8:8 + 2 * h * w], '<u2').reshape(h, w).astype(np.float32)
    d *= SR300_DEPTH_SCALE
    d[d == 0] = np.nan
    return d


def castel_depth_files():
    """The castel depth frames in order; skips the test when the package is not installed."""
    files = sorted(CASTEL.glob('depth_image_*.bin')) if CASTEL.is_dir() else []
    if not files:
        pytest.skip(f'{CASTEL} (Debian visp-images-data) not installed')
    return files
