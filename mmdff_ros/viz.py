# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""
Drawing of boxes, states and feature panels (ROS-free, OpenCV, BGR images).

One home for the node's ``~/debug_image``, the demo video and ``evaluate``'s video. Colours: the
tracker's box in the colour of its state, the ground truth thin white.

Box convention: a box (x, y, w, h) covers the pixels whose squares [i, i+1) lie inside it, so an
integer box covers columns x .. x + w - 1 and rows y .. y + h - 1; cv2.rectangle's corners are
inclusive pixel indices, hence the ``- 1`` of the far corner.
"""
from __future__ import annotations

from typing import Optional

import cv2
import numpy as np

from .frame import IDLE, LOST, OCCLUDED, TRACKING, TrackResult

STATE_COLOURS = {TRACKING: (0, 200, 0), OCCLUDED: (0, 160, 255), LOST: (0, 0, 255),
                 IDLE: (200, 200, 200)}  # BGR
OTHER_COLOUR = (255, 255, 255)  # states outside STATE_COLOURS (e.g. evaluate's 'error')
GT_COLOUR = (255, 255, 255)


def box_pixels(box) -> tuple[int, int, int, int]:
    """Return the first and last pixel (x0, y0, x1, y1), inclusive, of box (x, y, w, h)."""
    x, y, w, h = (float(v) for v in box)
    return (int(round(x)), int(round(y)), int(round(x + w)) - 1, int(round(y + h)) - 1)


def draw_box(image: np.ndarray, box, colour, thickness: int = 2) -> None:
    """Outline ``box`` on ``image`` (in place) along its own border pixels."""
    x0, y0, x1, y1 = box_pixels(box)
    cv2.rectangle(image, (x0, y0), (x1, y1), colour, thickness)


def draw_caption(image: np.ndarray, text: str, colour) -> None:
    """Write ``text`` on a black band across the top of ``image`` (legible on any frame)."""
    scale = max(0.35, image.shape[1] / 900.0)
    (_, text_h), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
    cv2.rectangle(image, (0, 0), (image.shape[1] - 1, text_h + base + 8), (0, 0, 0), -1)
    cv2.putText(image, text, (6, text_h + 4), cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 1,
                cv2.LINE_AA)


def annotate(rgb: np.ndarray, box, state: str, caption: str, groundtruth=None,
             thickness: int = 2) -> np.ndarray:
    """Draw the RGB frame as BGR with the ground truth, the tracker's box and a caption."""
    image = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    colour = STATE_COLOURS.get(state, OTHER_COLOUR)
    if groundtruth is not None:
        draw_box(image, groundtruth, GT_COLOUR, 1)
    if box is not None:
        draw_box(image, box, colour, thickness)
    draw_caption(image, caption, colour)
    return image


def panel(image: Optional[np.ndarray], side: int, label: str) -> np.ndarray:
    """Draw a side x side BGR panel of a uint8 image (grey, RGB) or a float map (min-max, JET)."""
    if image is None or not isinstance(image, np.ndarray) or image.ndim not in (2, 3) \
            or image.size == 0:
        out = np.zeros((side, side, 3), np.uint8)
        label += ': n/a'
    else:
        if image.dtype != np.uint8:
            img = np.nan_to_num(image.astype(np.float32), nan=0.0, posinf=0.0, neginf=0.0)
            span = float(img.max() - img.min())
            img = ((img - img.min()) * (255.0 / span if span > 0 else 0.0)).astype(np.uint8)
            img = cv2.applyColorMap(img if img.ndim == 2 else img[..., 0], cv2.COLORMAP_JET)
        elif image.ndim == 2:
            img = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        else:
            img = cv2.cvtColor(np.ascontiguousarray(image[..., :3]), cv2.COLOR_RGB2BGR)
        out = cv2.resize(img, (side, side), interpolation=cv2.INTER_NEAREST)
    (tw, th), _ = cv2.getTextSize(label, cv2.FONT_HERSHEY_SIMPLEX, 0.4, 1)
    cv2.rectangle(out, (0, 0), (tw + 8, th + 8), (0, 0, 0), -1)  # legible on any panel
    cv2.putText(out, label, (4, th + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1,
                cv2.LINE_AA)
    return out


def render_debug(rgb: np.ndarray, result: TrackResult) -> np.ndarray:
    """
    Draw the debug image: the frame with box, state and score, then two panels.

    The panels show the fused features and the response map of ``result.debug`` (n/a when the
    tracker gave none).
    """
    frame = annotate(rgb, result.box, result.state, f'{result.state} score {result.score:.2f}')
    height = frame.shape[0]
    side = max(height // 2, 1)
    debug = result.debug if isinstance(result.debug, dict) else {}
    column = np.vstack([panel(debug.get('features'), side, 'fused features (eq. 1-2)'),
                        panel(debug.get('response'), side, 'response')])
    if column.shape[0] < height:
        column = np.vstack([column, np.zeros((height - column.shape[0], side, 3), np.uint8)])
    return np.hstack([frame, column[:height]])
