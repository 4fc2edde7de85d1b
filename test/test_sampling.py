# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""sample_patch against the region convention of features/base.py, written as a direct formula."""
from mmdff_ros.features.base import inside_image
from mmdff_ros.features.sampling import sample_patch
from mmdff_ros.frame import InputError
import numpy as np
import pytest


def ramp(h=120, w=160):
    """Image whose value is its x coordinate (channel 0) and y coordinate (channel 1)."""
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    return np.dstack([xs, ys, xs + ys]).astype(np.float32)


@pytest.mark.parametrize('region,n', [((80.0, 60.0, 40.0), 32), ((50.3, 71.7, 23.5), 17),
                                      ((80.0, 60.0, 10.0), 40)])
def test_ramp_matches_region_convention(region, n):
    cx, cy, side = region
    out = sample_patch(ramp(), region, n, 'linear')
    u = np.arange(n)
    want_x = cx + (u - (n - 1) / 2) * side / n   # base.py: output pixel u sees this coordinate
    want_y = cy + (u - (n - 1) / 2) * side / n
    assert out.shape == (n, n, 3) and out.dtype == np.float32
    # OpenCV quantises sub-pixel positions to 1/32 px.
    np.testing.assert_allclose(out[0, :, 0], want_x, atol=1 / 32)
    np.testing.assert_allclose(out[:, 0, 1], want_y, atol=1 / 32)


def test_borders_are_replicated():
    img = ramp(20, 30)
    out = sample_patch(img, (0.0, 0.0, 40.0), 40, 'linear')  # centred on the top-left corner
    assert out[0, 0, 0] == 0 and out[0, 0, 1] == 0            # outside: edge value, not zero
    assert out[-1, -1, 0] == pytest.approx(19.5, abs=1 / 32)   # inside: 0 + 19.5 * 1
    assert np.all(out[:, :20, 0] == 0)


def test_uint8_colour_identity_and_dtype():
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, (50, 60, 3), dtype=np.uint8)
    # side == n and an integer-aligned centre: the patch is an exact copy of pixels 10..29.
    out = sample_patch(img, (19.5, 24.5, 20.0), 20, 'linear')
    assert out.dtype == np.uint8
    np.testing.assert_array_equal(out, img[15:35, 10:30])


def test_depth_nearest_keeps_nan_without_smearing():
    depth = np.full((40, 40), 2.0, np.float32)
    depth[20, 20] = np.nan
    depth[:, 30:] = 3.0
    out = sample_patch(depth, (20.0, 20.0, 20.0), 40, 'nearest')  # 2x magnification
    vals = out[np.isfinite(out)]
    assert set(np.unique(vals)) <= {2.0, 3.0}          # only input values, nothing blended
    nan = np.isnan(out)
    assert 1 <= nan.sum() <= 4                          # the one NaN pixel covers ~2x2 outputs
    rows, cols = np.nonzero(nan)
    assert abs(rows.mean() - 20) <= 1.5 and abs(cols.mean() - 20) <= 1.5
    lin = sample_patch(depth, (20.0, 20.0, 20.0), 40, 'linear')
    assert np.isnan(lin).sum() > nan.sum()              # what 'nearest' avoids


@pytest.mark.parametrize('bad', [(1.0, 2.0), (1.0, 2.0, 0.0), (np.nan, 1.0, 5.0), 'abc',
                                 (1.0, 2.0, -3.0)])
def test_bad_region_raises(bad):
    with pytest.raises(InputError):
        sample_patch(ramp(), bad, 10)


def test_bad_arguments_raise():
    with pytest.raises(InputError):
        sample_patch(ramp(), (5.0, 5.0, 5.0), 0)
    with pytest.raises(InputError):
        sample_patch(ramp(), (5.0, 5.0, 5.0), 10, 'cubic')
    with pytest.raises(InputError):
        sample_patch(np.zeros((0, 5), np.float32), (5.0, 5.0, 5.0), 10)


def test_outside_value_fills_beyond_the_image_only():
    depth = np.full((20, 20), 2.0, np.float32)
    out = sample_patch(depth, (0.0, 10.0, 20.0), 20, 'nearest', outside=np.nan)
    assert np.isnan(out[:, :9]).all()          # columns left of the image
    assert np.all(out[:, 11:] == 2.0)          # inside: untouched


def test_inside_image_marks_the_cells_centred_on_the_image():
    """Cell centres cx + ((j + 0.5) / W - 0.5) side, inside the pixels' area [-0.5, size - 0.5)."""
    # 10 x 8 image; an 8-cell map over a side-16 region centred on (0, 7.5): cell j is centred
    # on x = 2 j - 7 (-7 .. 7) and y = 2 i + 0.5 (0.5 .. 14.5)
    mask = inside_image([(0.0, 7.5, 16.0), (4.5, 3.5, 4.0)], (8, 8), (8, 10)).numpy()
    assert mask.shape == (2, 1, 8, 8) and mask.dtype == np.float32
    xs, ys = 2 * np.arange(8) - 7.0, 2 * np.arange(8) + 0.5
    want = ((ys >= -0.5) & (ys < 7.5))[:, None] & ((xs >= -0.5) & (xs < 9.5))[None, :]
    np.testing.assert_array_equal(mask[0, 0], want.astype(np.float32))
    assert mask[0, 0].sum() == 4 * 4           # x = 1, 3, 5, 7 and y = 0.5 .. 6.5
    assert mask[1].all()                       # a region wholly inside
