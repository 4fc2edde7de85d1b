# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""Box and state drawing (mmdff_ros.viz): one convention for debug image, demo and evaluate."""
from mmdff_ros.frame import LOST, OCCLUDED, TRACKING, TrackResult
from mmdff_ros.viz import annotate, box_pixels, draw_box, GT_COLOUR, render_debug, STATE_COLOURS
import numpy as np
import pytest


def _drawn(image):
    rows, cols = np.nonzero(image.any(axis=2))
    return cols.min(), rows.min(), cols.max(), rows.max()


@pytest.mark.parametrize('box,pixels', [
    ((10, 12, 20, 16), (10, 12, 29, 27)),             # pixel i spans [i, i+1): last is x + w - 1
    ((10.4, 12.6, 19.8, 15.8), (10, 13, 29, 27)),     # float boxes: nearest pixel edges
    ((0, 0, 2, 2), (0, 0, 1, 1)),
])
def test_the_outline_lies_on_the_box_own_border_pixels(box, pixels):
    assert box_pixels(box) == pixels
    image = np.zeros((40, 48, 3), np.uint8)
    draw_box(image, box, (0, 0, 255), thickness=1)
    assert _drawn(image) == pixels
    x0, y0, x1, y1 = pixels
    assert image[y0, x0:x1 + 1, 2].all() and image[y1, x0:x1 + 1, 2].all()
    assert image[y0:y1 + 1, x0, 2].all() and image[y0:y1 + 1, x1, 2].all()
    assert not image[y0 + 1:y1, x0 + 1:x1].any()  # outline only


def test_integer_box_outline_matches_the_mask_of_its_pixels():
    """The drawn outline is the border of exactly the pixels the box covers."""
    x, y, w, h = 5, 7, 9, 4
    covered = np.zeros((20, 20), bool)
    covered[y:y + h, x:x + w] = True
    image = np.zeros((20, 20, 3), np.uint8)
    draw_box(image, (x, y, w, h), (255, 255, 255), thickness=1)
    drawn = image.any(axis=2)
    inner = np.zeros_like(covered)
    inner[y + 1:y + h - 1, x + 1:x + w - 1] = True
    assert np.array_equal(drawn, covered & ~inner)


def test_annotate_draws_ground_truth_and_the_box_in_its_state_colour():
    rgb = np.zeros((60, 80, 3), np.uint8)
    for state in (TRACKING, OCCLUDED, LOST):
        image = annotate(rgb, (40, 30, 20, 20), state, 'caption', groundtruth=(5, 30, 10, 10))
        assert tuple(image[49, 45]) == STATE_COLOURS[state]  # bottom edge of the box
        assert tuple(image[39, 7]) == GT_COLOUR              # bottom edge of the ground truth
        assert image[:8].any()                               # the caption band
    image = annotate(rgb, None, OCCLUDED, 'no box')
    assert not image[20:].any()


def test_debug_image_is_the_frame_and_a_column_of_two_panels():
    rgb = np.full((96, 128, 3), 30, np.uint8)
    result = TrackResult((10, 30, 20, 20), 0.7, TRACKING, debug={
        'features': np.full((8, 8), 200, np.uint8),
        'response': np.linspace(0, 1, 64, dtype=np.float32).reshape(8, 8)})
    image = render_debug(rgb, result)
    assert image.shape == (96, 128 + 48, 3)
    assert tuple(image[49, 20]) == STATE_COLOURS[TRACKING]
    assert (image[25:48, 128:] == 200).all()  # the feature panel below its label
    assert (image[72:, 128:].max(axis=2) > 0).all()  # the JET response panel
    empty = render_debug(rgb, TrackResult(None, 0.0, LOST))
    assert not empty[25:48, 128:].any() and not empty[72:, 128:].any()  # 'n/a': black
