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


def castel_frames():
    """The 30 castel frames as Frames: the grey image as RGB, SR300 depth (the depth camera is
    ~2.5 cm beside the colour one and not registered: depth is only roughly aligned)."""
    import cv2

    from mmdff_ros.frame import Frame, Intrinsics
    k = Intrinsics(615.1674804688, 615.1675415039, 312.1889953613, 243.4373779297)  # chateau.xml
    images = sorted(CASTEL.glob('image_*.pgm'))
    frames = []
    for i, (image, depth) in enumerate(zip(images, castel_depth_files())):
        grey = cv2.imread(str(image), cv2.IMREAD_GRAYSCALE)
        frames.append(Frame(cv2.cvtColor(grey, cv2.COLOR_GRAY2RGB), read_visp_depth(depth), k,
                            i / 30.0))
    return frames
