# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT

import math

from mmdff_ros.eval import metrics as M
import numpy as np
import pytest

A = (0.0, 0.0, 10.0, 10.0)
SHIFT5 = (5.0, 5.0, 10.0, 10.0)     # IoU with A: 25 / 175 = 1/7, centre error sqrt(50)
SHIFT15 = (15.0, 15.0, 10.0, 10.0)  # disjoint, centre error 21.2 px


def test_iou_hand_values():
    assert M.iou(A, A) == 1.0
    assert M.iou(A, SHIFT5) == pytest.approx(1 / 7)
    assert M.iou(A, (2, 2, 5, 5)) == pytest.approx(0.25)
    assert M.iou(A, SHIFT15) == 0.0
    assert M.iou(A, None) == 0.0
    assert list(M.overlaps([None, A, None], [None, None, A])) == [1.0, 0.0, 0.0]
    assert np.isnan(M.as_array([(1, 2, math.nan, 4)])).all()  # any NaN coordinate = absent


def test_ptb_success_rate_counts_absent_only_when_both_absent():
    gt = [A, None, A, A, None]
    pred = [A, None, None, SHIFT5, A]
    # u = [1 (IoU 1), 1 (both absent), 0 (missed), 0 (IoU 1/7), 0 (box on absent target)]
    assert M.success_rate(pred, gt) == pytest.approx(2 / 5)
    assert M.success_rate([(0, 0, 10, 9)], [A]) == 1.0     # IoU 0.9 > 0.5
    assert M.success_rate([(0, 0, 10, 5)], [A]) == 0.0     # IoU exactly 0.5 is not > 0.5


def test_otb_success_curve_and_auc():
    gt = [A, A, A, None]
    pred = [A, None, SHIFT5, A]  # visible-GT IoUs: 1, 0, 1/7; the last frame is left out
    curve = M.success_curve(pred, gt)
    assert len(curve) == 21
    assert np.allclose(curve[:3], 2 / 3)        # tau = 0, 0.05, 0.10 < 1/7
    assert np.allclose(curve[3:20], 1 / 3)      # tau = 0.15 .. 0.95
    assert curve[20] == 0.0                     # IoU > 1 never
    assert M.auc(pred, gt) == pytest.approx((3 * 2 / 3 + 17 / 3) / 21)  # = 23/63


def test_centre_error_precision():
    gt = [A, A, A, None]
    pred = [A, SHIFT5, SHIFT15, None]
    errors = M.centre_errors(pred, gt)
    assert errors == pytest.approx([0.0, math.sqrt(50), math.sqrt(450)])
    assert M.precision(pred, gt) == pytest.approx(2 / 3)
    assert M.precision([None], [A]) == 0.0


def test_vot_longterm_precision_recall_f():
    gt = [A, A, A, None]
    pred = [A, SHIFT5, None, A]
    scores = [0.9, 0.5, 0.1, 0.3]      # the absent prediction's score is irrelevant
    thresholds, pr, re = M.longterm_curves(pred, gt, scores)
    assert list(thresholds) == [math.inf, 0.9, 0.5, 0.3, -math.inf]
    # tau=inf: nothing kept; 0.9: {A}; 0.5: {A, 1/7}; 0.3 and -inf: {A, 1/7, box on absent GT}
    assert pr == pytest.approx([1, 1, 4 / 7, 8 / 21, 8 / 21])
    assert re == pytest.approx([0, 1 / 3, 8 / 21, 8 / 21, 8 / 21])
    p, r, f = M.f_score(pred, gt, scores)
    assert (p, r, f) == pytest.approx((1.0, 1 / 3, 0.5))   # F at 0.5 is 64/140 = 0.457 < 0.5
    # A perfect tracker that reports absence correctly has F = 1.
    assert M.f_score(gt, gt, [1, 1, 1, 0])[2] == pytest.approx(1.0)


def test_fps_summary_and_errors():
    assert M.fps([0.1, 0.1, 0.2]) == pytest.approx(7.5)
    s = M.summarize([A, None], [A, None], [1.0, 0.0], [0.05, 0.05])
    assert s == {'frames': 2, 'success_rate': 1.0, 'auc': pytest.approx(20 / 21),
                 'precision_20px': 1.0, 'f_score': 1.0, 'fps': pytest.approx(20.0)}
    with pytest.raises(M.MetricsError, match='2 predictions for 1'):
        M.success_rate([A, A], [A])
    with pytest.raises(M.MetricsError, match='scores'):
        M.f_score([A], [A], [1.0, 2.0])
