"""The Cityscapes protocol (Table VI) by hand: labelIds -> objects/background, the monocular scale
from background pixels only, the 80 m cap, pixel-count-weighted region means over images."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dipe.evaluate.cityscapes import CITYSCAPES_REGIONS, object_labels
from dipe.evaluate.regions import RegionProtocol

ROAD, VEGETATION, PERSON, CAR = 7, 21, 24, 26  # official Cityscapes labelIds


def _protocol_on_two_images() -> RegionProtocol:
    protocol = RegionProtocol(CITYSCAPES_REGIONS, scaling="median", min_depth=1e-3, max_depth=80.0,
                              crop=False)
    # image A: background road, road, vegetation (gt 10, 10, 20; pred 5, 5, 10: median ratio 10/5 = 2),
    # a car (gt 8, pred 2 -> scaled 4: abs rel 0.5), a person (gt 5, pred 5 -> 10: abs rel 1.0),
    # and a road pixel at gt 90 m, beyond the 80 m cap: not evaluated
    semantic = np.array([[ROAD, ROAD, VEGETATION, CAR, PERSON, ROAD]])
    gt = np.array([[10.0, 10.0, 20.0, 8.0, 5.0, 90.0]], np.float32)
    pred = np.array([[5.0, 5.0, 10.0, 2.0, 5.0, 40.0]], np.float32)
    protocol.add(gt, pred, object_labels(semantic), "A")
    # image B: road only, gt 3 and pred 1 everywhere: ratio 3, no error, no object pixel
    protocol.add(np.full((1, 6), 3.0, np.float32), np.ones((1, 6), np.float32),
                 object_labels(np.full((1, 6), ROAD)), "B")
    return protocol


def test_cityscapes_objects_and_background_by_hand():
    protocol = _protocol_on_two_images()
    assert protocol.ratios == pytest.approx([2.0, 3.0])  # from background pixels only
    out = protocol.summary()
    objects, background = out["regions"]["objects"], out["regions"]["background"]
    m = objects["metrics"]
    assert m["abs_rel"] == pytest.approx((0.5 + 1.0) / 2)
    assert m["sq_rel"] == pytest.approx((4.0 ** 2 / 8 + 5.0 ** 2 / 5) / 2)
    assert m["rmse"] == pytest.approx(math.sqrt((4.0 ** 2 + 5.0 ** 2) / 2))
    assert m["rmse_log"] == pytest.approx(math.log(2.0))  # both are off by a factor of 2
    assert (m["a1"], m["a2"], m["a3"]) == (0.0, 0.0, 0.0)  # 2 > 1.25 ** 3
    assert objects["amount"] == 2 and objects["num_images"] == 1  # B has no object: skipped
    assert background["metrics"]["abs_rel"] == pytest.approx(0.0)
    assert background["amount"] == 3 + 6  # the 90 m pixel is not counted
    assert out["total_pixels"] == 11
    assert objects["percent"] == pytest.approx(100 * 2 / 11)

