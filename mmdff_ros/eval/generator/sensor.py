# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
The generator's sensor model (ROS-free).

Kinect-like depth, the colour camera's blur and noise.
"""
from __future__ import annotations

import math
from typing import Optional

import cv2
import numpy as np

from .scene import DEPTH_RANGE
from ...occlusion.depth import depth_noise_std


def sensor_depth(z: np.ndarray, rng: np.random.Generator, noise_model,
                 depth_range: tuple[float, float] = DEPTH_RANGE) -> np.ndarray:
    """
    Return Kinect-like measured depth (float32 m, NaN invalid) from the exact camera-z image.

    ``noise_model``: the sigma(z) coefficients (occlusion.noise_model); ``depth_range`` (m):
    the valid measured depth.
    """
    z = z.astype(np.float32)
    sigma = depth_noise_std(z, noise_model)
    measured = z + rng.standard_normal(z.shape).astype(np.float32) * sigma
    kernel = np.ones((3, 3), np.uint8)
    spread = cv2.dilate(z, kernel) - cv2.erode(z, kernel)
    holes = (spread > 0.04 * z) & (rng.random(z.shape) < 0.7)   # flying pixels at edges
    # Projector shadow: background pixels with a much nearer surface a few pixels to the right.
    right_min = cv2.erode(z, np.ones((1, 7), np.uint8), anchor=(0, 0))
    holes |= (z - right_min) > 0.15 * z
    holes |= rng.random(z.shape) < 0.001                         # random dropouts
    holes = cv2.dilate(holes.astype(np.uint8), np.ones((2, 2), np.uint8)).astype(bool)
    measured[holes] = np.nan
    with np.errstate(invalid='ignore'):
        measured[(measured < depth_range[0]) | (measured > depth_range[1])] = np.nan
    return (np.round(measured * 1000.0) / 1000.0).astype(np.float32)  # millimetre quantisation


def motion_blur_kernel(dx: float, dy: float) -> Optional[np.ndarray]:
    """Normalised box filter along the segment (0, 0) -> (dx, dy) px; None if under a pixel."""
    length = math.hypot(dx, dy)
    if length < 1.0:
        return None
    r = int(math.ceil(length / 2.0))
    kernel = np.zeros((2 * r + 1, 2 * r + 1), np.float32)
    for t in np.linspace(-0.5, 0.5, 4 * r + 1):   # dense points on the centred segment
        # pixel i spans [i - 0.5, i + 0.5)
        kernel[math.floor(r + t * dy + 0.5), math.floor(r + t * dx + 0.5)] = 1.0
    return kernel / kernel.sum()


def sensor_colour(colour: np.ndarray, rng: np.random.Generator,
                  blur: tuple[float, float] = (0.0, 0.0), noise: float = 2.0) -> np.ndarray:
    """
    Apply the sensor's blur and noise; returns uint8 RGB.

    Motion blur of ``blur`` px (image motion during the exposure), slight optical blur and
    sensor noise of std ``noise``.
    """
    colour = colour.astype(np.float32)
    kernel = motion_blur_kernel(*blur)
    if kernel is not None:
        colour = cv2.filter2D(colour, -1, kernel, borderType=cv2.BORDER_REPLICATE)
    blurred = cv2.GaussianBlur(colour, (0, 0), 0.6)
    noisy = blurred + rng.normal(0, noise, colour.shape).astype(np.float32)
    return np.clip(np.round(noisy), 0, 255).astype(np.uint8)
