"""The traffic figures (dipe.evaluate.traffic, dipe.report.traffic) on hand-made label maps, and
KITTI's reference figures."""

from __future__ import annotations

import numpy as np
import pytest

from dipe.evaluate.traffic import LabelCounts, kitti_reference, label_statistics, ratio_to_kitti
from dipe.report.traffic import kitti_like, table_4_shares, traffic_markdown, worst_factor


def test_shares_frames_gt_vehicles_and_position_by_hand():
    a = np.zeros((4, 6), np.uint8)
    a[0, 0:2] = 2   # dissimilar: two pixels in the left third (columns 0, 1), row 0
    a[3, 5] = 1     # similar: one pixel
    b = np.zeros((4, 6), np.uint8)
    b[1, 4] = 2     # dissimilar: right third (column 4), row 1
    b[2, :] = 3     # slow: a whole row (6 pixels)
    valid_a = np.zeros((4, 6), bool)
    valid_a[0, 0] = valid_a[3, 5] = valid_a[1, 1] = True  # dissimilar, similar, background
    semantic = np.zeros((4, 6), np.uint8)
    semantic[3, 4:6] = 26   # a car: one parked pixel (label 0) and one moving (label 1)
    counts = LabelCounts()
    counts.add(a, valid_a, semantic)
    counts.add(b, np.zeros((4, 6), bool), None)
    s = counts.summary()
    assert s["frames_counted"] == 2
    assert s["pixels"]["dissimilar"] == pytest.approx(100 * 3 / 48)
    assert s["pixels"]["slow"] == pytest.approx(100 * 6 / 48)
    assert s["pixels"]["dynamic"] == pytest.approx(100 * 10 / 48)
    assert s["frames"] == {"background": 100.0, "similar": 50.0, "dissimilar": 100.0, "slow": 50.0,
                           "pedestrian": 0.0, "cyclist": 0.0}
    assert s["gt_pixels"]["dissimilar"] == pytest.approx(100 / 3) and s["gt_amount"]["similar"] == 1
    # only the frame with semantics counts for the vehicles: 1 parked, 1 moving, of 24 pixels
    assert s["vehicles"] == {"parked": 50.0, "moving": 50.0, "percent_of_pixels": pytest.approx(100 * 2 / 24)}
    place = s["dissimilar_position"]
    assert (place["left"], place["centre"], place["right"]) == pytest.approx((200 / 3, 0.0, 100 / 3))
    assert place["mean_row"] == pytest.approx(((0.5 + 0.5 + 1.5) / 4) / 3)
    assert place["mean_column"] == pytest.approx(((0.5 + 1.5 + 4.5) / 6) / 3)


def test_label_maps_out_of_range_are_refused():
    with pytest.raises(ValueError, match="labels up to 7"):
        label_statistics([np.full((2, 2), 7, np.uint8)])


def test_kitti_reference_and_ratios():
    kitti = kitti_reference()
    assert kitti["source"]["repository"] == "HalleyJiang/DiPE" and kitti["labels"]["frames_counted"] == 697
    pixels = kitti["labels"]["pixels"]
    assert sum(v for k, v in pixels.items() if k != "dynamic") == pytest.approx(100.0, abs=1e-3)
    assert pixels["dynamic"] == pytest.approx(100.0 - pixels["background"], abs=1e-3)
    doubled = {k: 2 * v for k, v in pixels.items()}
    assert all(r == pytest.approx(2.0) for r in ratio_to_kitti(doubled).values())
    assert table_4_shares()["dynamic"] == 3.71 and table_4_shares()["dissimilar"] == 0.42


def test_kitti_like_takes_the_worst_pattern_either_way():
    near = {"similar": 1.2, "dissimilar": 0.8, "slow": 1.0, "pedestrian": 1.4, "cyclist": 0.7, "dynamic": 1.0}
    assert worst_factor(near) == pytest.approx(1 / 0.7)
    record = {"ratio_to_kitti": {"train": near, "val": dict(near, cyclist=0.6)}}
    assert not kitti_like(record)  # val's cyclists: 1 / 0.6 = 1.67 > 1.5
    assert kitti_like({"ratio_to_kitti": {"train": near, "val": near}})
    assert worst_factor(dict(near, slow=None)) is None


def test_the_table_names_every_split_and_kitti():
    counts = LabelCounts()
    counts.add(np.array([[0, 2], [1, 3]], np.uint8), np.ones((2, 2), bool))
    stats = counts.summary()
    record = {"splits": {"train": stats, "test": stats},
              "ratio_to_kitti": {"train": ratio_to_kitti(stats["pixels"]), "test": ratio_to_kitti(stats["pixels"])}}
    text = traffic_markdown({"mini": record})
    assert "KITTI: labels, all pixels %" in text and "mini: train %" in text and "mini: test, GT pixels %" in text
    assert "| dissimilar | 0.39 | 0.42 | 25.00 (63.8×)" in text
