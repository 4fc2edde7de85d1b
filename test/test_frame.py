# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

"""The conventions of mmdff_ros.frame: box <-> centre, box and depth checks, scale pyramid, K."""
from mmdff_ros.frame import box_center, box_from_center, check_depth, InputError, Intrinsics, \
    scale_pyramid, validate_box
from mmdff_ros.params import load_params, params_or_default
import numpy as np
import pytest


def test_box_centre_is_the_mean_of_the_pixel_centres_it_covers():
    # pixel i is centred on i: a box (x, y, w, h) covers the pixels x .. x + w - 1
    for box in [(10, 20, 5, 4), (0, 0, 1, 1), (3.5, 7.25, 10.5, 2.0)]:
        x, y, w, h = box
        if float(w).is_integer() and float(h).is_integer():
            assert box_center(box) == (np.arange(x, x + w).mean(), np.arange(y, y + h).mean())
        assert box_from_center(box_center(box), (w, h)) == pytest.approx(box)
    assert box_from_center((12.0, 21.5), (5, 4)) == (10.0, 20.0, 5, 4)


def test_scale_pyramid_is_ccots_scale_set():
    assert scale_pyramid(1, 1.02) == [1.0]
    assert scale_pyramid(3, 1.02) == pytest.approx([1 / 1.02, 1.0, 1.02])
    # even count: exponents -floor((n-1)/2) .. ceil((n-1)/2), 1.0 always among them
    assert scale_pyramid(4, 1.1) == pytest.approx([1 / 1.1, 1.0, 1.1, 1.1 ** 2])
    assert scale_pyramid(5, 1.1) == pytest.approx([1.1 ** e for e in range(-2, 3)])
    for bad in [(0, 1.02), (3, 1.0), (3, float('nan'))]:
        with pytest.raises(ValueError):
            scale_pyramid(*bad)


def test_back_projection_against_the_pinhole_formula():
    k = Intrinsics(fx=525.0, fy=520.0, cx=319.5, cy=239.5)
    rng = np.random.default_rng(3)
    u, v = rng.uniform(-10, 650, 50), rng.uniform(-10, 490, 50)
    z = rng.uniform(0.3, 8.0, 50)
    X, Y, Z = k.back_project(u, v, z)
    for i in range(50):   # one point at a time, the textbook formula in plain floats
        assert X[i] == pytest.approx((u[i] - 319.5) * z[i] / 525.0, rel=1e-12, abs=1e-12)
        assert Y[i] == pytest.approx((v[i] - 239.5) * z[i] / 520.0, rel=1e-12, abs=1e-12)
        assert Z[i] == z[i]
    # the principal point looks straight ahead; the projection inverts the back-projection
    assert k.back_project(319.5, 239.5, 2.0) == (0.0, 0.0, 2.0)
    pu, pv = k.project(X, Y, Z)
    np.testing.assert_allclose(pu, u, rtol=0, atol=1e-9)
    np.testing.assert_allclose(pv, v, rtol=0, atol=1e-9)
    # rays of a row and a column of pixels broadcast to the grid, as the HHA encoder uses them
    rx, ry = k.rays(np.arange(4)[None, :], np.arange(3)[:, None])
    assert (rx + 0 * ry).shape == (3, 4)
    assert rx[0, 2] == pytest.approx((2 - 319.5) / 525.0) and ry[1, 0] == (1 - 239.5) / 520.0


def test_validate_box():
    assert validate_box([1, 2, 3, 4], 10, 10) == (1.0, 2.0, 3.0, 4.0)
    for bad in ['box', [1, 2, 3], [np.nan, 0, 5, 5], [0, 0, 1, 5], [8, 0, 5, 5], [-1, 0, 5, 5]]:
        with pytest.raises(InputError):
            validate_box(bad, 10, 10)
    # without an image: anywhere; min_size 0: any positive size (a candidate box)
    assert validate_box([-4, 50, 0.5, 0.5], min_size=0.0) == (-4.0, 50.0, 0.5, 0.5)
    with pytest.raises(InputError, match='positive'):
        validate_box([0, 0, 0, 5], min_size=0.0)


def test_check_depth():
    d = np.zeros((4, 5), np.float32)
    assert check_depth(d) is d
    for bad in [d[None], np.zeros((0, 5), np.float32), d.astype(np.uint16), 'depth']:
        with pytest.raises(InputError, match='depth crop must be'):
            check_depth(bad, 'depth crop')


def test_params_or_default():
    p = load_params({'ccot.learning_rate': 0.5})
    assert params_or_default(p) is p
    assert params_or_default(None).flat() == load_params().flat()
