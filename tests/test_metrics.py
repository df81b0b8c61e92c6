"""dipe.metrics: every metric against numbers worked out by hand (see the comments)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dipe.metrics import (DEPTH_METRICS, align_scale, ate, benchmark_errors, depth_errors,
                          rotation_angle, rotation_error)


def test_depth_errors_hand_computed_unit_gt():
    # gt = 1 everywhere; pred/gt ratios 1, 1.4, 1.8 (pred = 1/1.8) and 2.5 fall below 1.25,
    # between 1.25 and 1.25^2 = 1.5625, between 1.5625 and 1.25^3 = 1.953, and above it.
    gt = np.ones(4)
    pred = np.array([1.0, 1.4, 1 / 1.8, 2.5])
    e = depth_errors(gt, pred)
    assert list(e) == list(DEPTH_METRICS)
    # |gt - pred| = 0, 0.4, 4/9, 1.5
    assert e["abs_rel"] == pytest.approx((0.4 + 4 / 9 + 1.5) / 4)
    assert e["sq_rel"] == pytest.approx((0.16 + 16 / 81 + 2.25) / 4)
    assert e["rmse"] == pytest.approx(math.sqrt((0.16 + 16 / 81 + 2.25) / 4))
    assert e["rmse_log"] == pytest.approx(
        math.sqrt((math.log(1.4) ** 2 + math.log(1.8) ** 2 + math.log(2.5) ** 2) / 4))
    assert (e["a1"], e["a2"], e["a3"]) == (0.25, 0.5, 0.75)


def test_depth_errors_hand_computed_divides_by_gt():
    # gt = (2, 4), pred = (1, 8): |d| = 1, 4; d^2 = 1, 16; both log ratios are ln 2; ratio 2 > 1.953
    e = depth_errors(np.array([2.0, 4.0]), np.array([1.0, 8.0]))
    assert e["abs_rel"] == pytest.approx((1 / 2 + 4 / 4) / 2)
    assert e["sq_rel"] == pytest.approx((1 / 2 + 16 / 4) / 2)  # metres: divided by gt, not gt^2
    assert e["rmse"] == pytest.approx(math.sqrt(8.5))
    assert e["rmse_log"] == pytest.approx(math.log(2))
    assert e["a1"] == e["a2"] == e["a3"] == 0.0


def test_depth_errors_perfect_prediction():
    gt = np.linspace(1, 80, 50)
    e = depth_errors(gt, gt.copy())
    assert e["abs_rel"] == e["sq_rel"] == e["rmse"] == e["rmse_log"] == 0.0
    assert e["a1"] == e["a2"] == e["a3"] == 1.0


def test_depth_errors_rejects_bad_input():
    with pytest.raises(ValueError, match="no pixels"):
        depth_errors(np.array([]), np.array([]))
    with pytest.raises(ValueError, match="gt must be"):
        depth_errors(np.array([0.0, 1.0]), np.array([1.0, 1.0]))
    with pytest.raises(ValueError, match="pred must be"):
        depth_errors(np.array([1.0, 1.0]), np.array([1.0, -1.0]))
    with pytest.raises(ValueError, match="3 values"):
        depth_errors(np.ones(3), np.ones(2))


def test_benchmark_errors_hand_computed_devkit_definitions():
    # gt = (2, 4), pred = (1, 8):
    # d = log gt - log pred = (ln 2, -ln 2): mean 0, mean d^2 = ln^2 2 -> SILog = 100 ln 2
    # (gt - pred)/gt = (0.5, -1): sqErrorRel = 100 (0.25 + 1)/2, absErrorRel = 100 (0.5 + 1)/2
    # 1/gt - 1/pred = (-0.5, 0.125) 1/m -> iRMSE = 1000 sqrt((0.25 + 0.015625)/2) 1/km
    e = benchmark_errors(np.array([2.0, 4.0]), np.array([1.0, 8.0]))
    assert e["silog"] == pytest.approx(100 * math.log(2))
    assert e["sq_rel"] == pytest.approx(62.5)
    assert e["abs_rel"] == pytest.approx(75.0)
    assert e["irmse"] == pytest.approx(1000 * math.sqrt(0.1328125))


def test_benchmark_silog_is_scale_invariant_and_the_rest_are_not():
    rng = np.random.default_rng(0)
    gt = rng.uniform(2, 80, 500)
    pred = gt * rng.uniform(0.8, 1.25, 500)
    a, b = benchmark_errors(gt, pred), benchmark_errors(gt, 3.0 * pred)
    assert a["silog"] == pytest.approx(b["silog"])
    assert b["abs_rel"] > a["abs_rel"]
    # a constant log offset is scale-invariantly perfect
    assert benchmark_errors(gt, 2.5 * gt)["silog"] == pytest.approx(0.0, abs=1e-6)
    # magnitudes like the paper's Table II for a ~12 % relative error
    assert 5 < a["abs_rel"] < 15 and 0.5 < a["sq_rel"] < 3


def test_ate_of_scaled_shifted_copy_is_zero():
    rng = np.random.default_rng(1)
    gt = np.cumsum(rng.normal(size=(5, 3)), axis=0)
    gt -= gt[0]  # snippets are expressed relative to their first frame
    pred = 0.37 * gt + np.array([4.0, -2.0, 7.0])  # another scale and origin
    assert ate(gt, pred) == pytest.approx(0.0, abs=1e-12)
    aligned, scale = align_scale(gt, pred)
    assert scale == pytest.approx(1 / 0.37)
    np.testing.assert_allclose(aligned, gt, atol=1e-12)


def test_ate_of_a_perpendicular_perturbation_is_its_closed_form():
    # gt along x, perturbation p_k along y (p_0 = 0). With G = sum |g|^2 and P = sum |p|^2 the
    # optimal scale is G / (G + P) and sum |s (g + p) - g|^2 = G P / (G + P); ATE = sqrt(that)/N.
    gt = np.zeros((5, 3))
    gt[:, 0] = [0.0, 1.0, 2.0, 3.0, 4.0]
    perturbation = np.zeros((5, 3))
    perturbation[:, 1] = [0.0, 0.1, -0.2, 0.3, 0.0]
    g, p = 30.0, 0.01 + 0.04 + 0.09
    _, scale = align_scale(gt, gt + perturbation)
    assert scale == pytest.approx(g / (g + p))
    assert ate(gt, gt + perturbation) == pytest.approx(math.sqrt(g * p / (g + p)) / 5)


def test_ate_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match="differ"):
        ate(np.zeros((5, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"\(N,3\)"):
        ate(np.zeros((5, 2)), np.zeros((5, 2)))


def _rot(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def test_rotation_angle_recovers_known_angles():
    for angle in (0.0, 1e-4, 0.3, 2.0, math.pi - 1e-6):
        r = _rot([1.0, 2.0, -0.5], angle)
        assert rotation_angle(np.eye(3), r) == pytest.approx(angle, abs=1e-7)
        base = _rot([0.3, -1, 0.2], 0.7)
        assert rotation_angle(base, r @ base) == pytest.approx(angle, abs=1e-7)  # residual r^T


def test_rotation_error_is_the_mean_over_the_snippet_including_the_first_frame():
    gt = np.stack([np.eye(4)] * 4)
    pred = gt.copy()
    pred[2, :3, :3] = _rot([0, 1, 0], 0.2)
    pred[3, :3, :3] = _rot([0, 1, 0], 0.4)
    assert rotation_error(gt, pred) == pytest.approx((0 + 0 + 0.2 + 0.4) / 4)
