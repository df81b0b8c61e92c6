"""The errors' direction (dipe.evaluate.bias) in the region protocol, on hand-made predictions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dipe.evaluate.bias import signed_bias
from dipe.evaluate.regions import RegionProtocol


def _scene():
    gt = np.full((40, 60), 10.0, np.float32)
    gt[:, 30:] = 20.0
    labels = np.zeros((40, 60), np.uint8)
    labels[10:30, 40:50] = 2  # a dissimilarly moving vehicle
    return gt, labels


def test_a_region_twice_too_far_has_a_bias_of_log_two_after_the_background_scale():
    gt, labels = _scene()
    pred = gt * 3.0  # an unknown global scale: the background's median removes it
    pred[labels == 2] *= 2.0  # and the vehicle twice too far on top
    protocol = RegionProtocol({"background": (0,), "dissimilar": (2,)}, crop=False)
    protocol.add(gt, pred, labels)
    regions = protocol.summary()["regions"]
    assert regions["dissimilar"]["bias"]["median_log_ratio"] == pytest.approx(math.log(2), abs=1e-6)
    assert regions["dissimilar"]["bias"]["too_far"] == 1.0
    assert regions["dissimilar"]["bias"]["too_near"] == 0.0
    assert regions["background"]["bias"]["median_log_ratio"] == pytest.approx(0.0, abs=1e-6)
    assert regions["background"]["bias"]["pixels"] == regions["background"]["amount"]


def test_pixels_pool_over_images_so_each_image_weighs_by_its_pixels():
    protocol = RegionProtocol({"background": (0,), "dissimilar": (2,)}, scaling="none", crop=False)
    gt, labels = _scene()
    one = labels.copy()
    one[:] = 0
    one[0:2, 0:2] = 2  # 4 vehicle pixels predicted half as deep
    pred = gt.copy()
    pred[one == 2] *= 0.5
    protocol.add(gt, pred, one)
    pred = gt.copy()
    pred[labels == 2] *= 1.0  # 200 vehicle pixels exact
    protocol.add(gt, pred, labels)
    bias = protocol.summary()["regions"]["dissimilar"]["bias"]
    assert bias["pixels"] == 204
    assert bias["median_log_ratio"] == pytest.approx(0.0)
    assert bias["mean_log_ratio"] == pytest.approx(4 * math.log(0.5) / 204)
    assert bias["too_near"] == pytest.approx(4 / 204)


def test_signed_bias_by_hand():
    ratios = np.log([0.5, 1.0, 1.0, 2.0, 1.2])
    bias = signed_bias(ratios)
    assert bias["median_log_ratio"] == pytest.approx(0.0)
    assert bias["too_near"] == pytest.approx(0.2) and bias["too_far"] == pytest.approx(0.2)
    assert signed_bias(np.zeros(0)) is None
