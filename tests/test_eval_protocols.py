"""dipe.evaluate protocols: each rule of docs/protocols.md, checked on cases worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dipe.evaluate.benchmark import BenchmarkProtocol, global_scale
from dipe.evaluate.bootstrap import bootstrap_intervals, resample_counts
from dipe.evaluate.cityscapes import CITYSCAPES_REGIONS, OBJECT_LABEL_IDS, object_labels
from dipe.evaluate.eigen import (EigenProtocol, eigen_crop, median_ratio, ratio_stats,
                                 resize_prediction, scale_and_clamp, scaling_for, valid_mask)
from dipe.evaluate.odometry import (OdometryProtocol, Window, average_poses, fuse_windows, pose_windows,
                                    relative_to_first, snippet_errors)
from dipe.evaluate.postprocess import flip_post_process
from dipe.evaluate.regions import KITTI_REGIONS, RegionProtocol, weighted_region_mean


# ---------------------------------------------------------------- Eigen
def test_eigen_crop_on_a_kitti_sized_map_keeps_exactly_its_rows_and_columns():
    rows, cols = eigen_crop(375, 1242)
    assert (rows.start, rows.stop, cols.start, cols.stop) == (153, 371, 44, 1197)
    mask = valid_mask(np.full((375, 1242), 10.0, np.float32), 1e-3, 80.0, crop=True)
    assert mask.sum() == (371 - 153) * (1197 - 44)
    assert mask[153, 44] and mask[370, 1196]
    assert not mask[152, 500] and not mask[371, 500] and not mask[200, 43] and not mask[200, 1197]


def test_valid_mask_range_is_open_on_both_ends():
    gt = np.array([[0.0, 1e-3, 0.5, 79.99, 80.0, 95.0]], np.float32)
    assert valid_mask(gt, 1e-3, 80.0, crop=False).tolist() == [[False, False, True, True, False, False]]


def test_resize_goes_through_disparity():
    # disparity (1, 0.25) resized 2 -> 4 columns (bilinear, half-pixel centres) samples the source
    # at x = -0.25, 0.25, 0.75, 1.25 -> (1, 0.8125, 0.4375, 0.25); depth is its inverse
    out = resize_prediction(np.array([[1.0, 4.0]]), (1, 4))
    np.testing.assert_allclose(out[0], [1.0, 1 / 0.8125, 1 / 0.4375, 4.0], rtol=1e-6)
    np.testing.assert_allclose(resize_prediction(np.full((6, 20), 7.0), (375, 1242)), 7.0, rtol=1e-6)


def test_scaling_follows_supervision():
    assert scaling_for("mono") == "median"
    assert scaling_for("stereo") == "none" and scaling_for("depth") == "none"
    with pytest.raises(ValueError, match="supervision"):
        scaling_for("lidar")


def test_median_scaling_of_a_constant_multiple_of_gt_gives_zero_error():
    rng = np.random.default_rng(0)
    dense = rng.uniform(2.0, 70.0, (375, 1242)).astype(np.float32)
    gt = np.where(rng.random((375, 1242)) < 0.05, dense, 0.0).astype(np.float32)  # sparse like velodyne
    protocol = EigenProtocol(scaling="median")
    errors = protocol.add(gt, dense * 3.7)
    np.testing.assert_allclose(errors[:4], 0.0, atol=1e-5)
    np.testing.assert_allclose(errors[4:], 1.0)
    assert protocol.ratios[0] == pytest.approx(1 / 3.7, rel=1e-5)


def test_clamp_comes_after_scaling():
    # median(gt) = 1, median(pred) = 0.5 -> ratio 2 -> (1, 1, 1, 200) -> clamped (1, 1, 1, 80):
    # abs rel = (0 + 0 + 0 + 20/60) / 4. Clamping before scaling would give 160, not 80.
    gt = np.array([[1.0, 1.0, 1.0, 60.0]], np.float32)
    pred = np.array([[0.5, 0.5, 0.5, 100.0]], np.float32)
    protocol = EigenProtocol(scaling="median", crop=False)
    errors = protocol.add(gt, pred)
    assert errors[0] == pytest.approx(20 / 60 / 4)
    np.testing.assert_allclose(scale_and_clamp(np.array([0.5, 100.0]), 2.0, 1e-3, 80.0), [1.0, 80.0])


def test_no_scaling_for_metric_models_and_mean_over_images():
    protocol = EigenProtocol(scaling="none", crop=False)
    protocol.add(np.array([[2.0, 2.0]], np.float32), np.array([[1.0, 1.0]], np.float32), "a")  # abs rel 0.5
    protocol.add(np.array([[4.0]], np.float32), np.array([[5.0]], np.float32), "b")  # abs rel 0.25
    protocol.add(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32), "no-gt")
    out = protocol.summary()
    assert out["metrics"]["abs_rel"] == pytest.approx((0.5 + 0.25) / 2)  # per image, not per pixel
    assert out["num_images"] == 2 and out["num_pixels"] == 3
    assert out["images_without_gt"] == ["no-gt"] and out["ratios"] is None


def test_ratio_stats_report_median_and_normalised_spread():
    stats = ratio_stats(np.array([1.0, 2.0, 3.0]))
    assert stats["median"] == 2.0 and stats["count"] == 3
    assert stats["std"] == pytest.approx(math.sqrt(2 / 3))
    assert stats["std_normalized"] == pytest.approx(math.sqrt(2 / 3) / 2)
    assert median_ratio(np.array([2.0, 4.0, 6.0]), np.array([1.0, 1.0, 2.0])) == 4.0


# ---------------------------------------------------------------- regions
def _two_image_regions():
    protocol = RegionProtocol(regions=KITTI_REGIONS, scaling="median", crop=False)
    # A: background gt (2, 2) pred (1, 1) -> ratio 2 (all pixels would give 3/1 = 3);
    #    dynamic (label 1) gt (4, 4) pred (1, 3) -> scaled (2, 6): abs rel (0.5 + 0.5)/2 = 0.5, 2 px
    protocol.add(np.array([[2, 2, 4, 4]], np.float32), np.array([[1, 1, 1, 3]], np.float32),
                 np.array([[0, 0, 1, 1]]), "A")
    # B: background gt 1, pred 1 -> ratio 1; dynamic gt 2 pred 4: abs rel 1.0, 1 px
    protocol.add(np.array([[1, 1, 1, 2]], np.float32), np.array([[1, 1, 1, 4]], np.float32),
                 np.array([[0, 0, 0, 1]]), "B")
    # C: no dynamic pixel at all; background gt 3, pred 1 -> ratio 3, error 0
    protocol.add(np.full((1, 4), 3.0, np.float32), np.ones((1, 4), np.float32),
                 np.zeros((1, 4), int), "C")
    return protocol


def test_region_average_skips_empty_images_and_weights_by_pixel_count():
    protocol = _two_image_regions()
    assert protocol.ratios == pytest.approx([2.0, 1.0, 3.0])  # scale from background pixels only
    out = protocol.summary()
    dynamic = out["regions"]["dynamic"]
    # weighted by pixel count: (2 * 0.5 + 1 * 1.0) / 3; C (no pixels) skipped, not counted as 0
    assert dynamic["metrics"]["abs_rel"] == pytest.approx(2 / 3)
    assert dynamic["num_images"] == 2 and dynamic["amount"] == 3
    assert out["regions"]["similar"]["metrics"]["abs_rel"] == pytest.approx(2 / 3)
    assert out["regions"]["background"]["metrics"]["abs_rel"] == pytest.approx(0.0)
    assert out["regions"]["background"]["amount"] == 9
    assert out["total_pixels"] == 12
    assert dynamic["percent"] == pytest.approx(25.0)
    assert out["regions"]["background"]["percent"] == pytest.approx(75.0)
    assert out["regions"]["dissimilar"]["metrics"] is None
    assert out["regions"]["dissimilar"]["amount"] == 0


def test_weighted_region_mean_by_hand():
    e = [np.array([0.5]), None, np.array([1.0]), np.array([9.0])]
    assert weighted_region_mean(e, [2, 0, 1, 0])[0] == pytest.approx(2 / 3)
    assert weighted_region_mean([None, None], [0, 0]) is None


def test_region_scale_falls_back_to_all_pixels_without_background():
    protocol = RegionProtocol(scaling="median", crop=False)
    protocol.add(np.array([[2.0, 4.0, 6.0]], np.float32), np.ones((1, 3), np.float32),
                 np.array([[1, 2, 3]]), "all-dynamic")
    assert protocol.ratios == [4.0] and protocol.scale_fallback == ["all-dynamic"]


def test_region_labels_must_match_gt_size():
    with pytest.raises(ValueError, match="region labels"):
        RegionProtocol().add(np.ones((4, 4), np.float32), np.ones((4, 4)), np.zeros((4, 5)), "x")


def test_cityscapes_objects_are_label_ids_24_to_32_by_default_and_24_to_33_as_the_text():
    semantic = np.array([[7, 23, 24, 26, 32, 33, 34, 0]])
    assert object_labels(semantic).tolist() == [[0, 0, 1, 1, 1, 0, 0, 0]]  # authors' code: 23 < id < 33
    assert object_labels(semantic, OBJECT_LABEL_IDS["text"]).tolist() == [[0, 0, 1, 1, 1, 1, 0, 0]]
    assert set(CITYSCAPES_REGIONS) == {"background", "objects"}


# ---------------------------------------------------------------- benchmark
def test_benchmark_uses_one_scale_the_median_of_the_first_n_ratios():
    protocol = BenchmarkProtocol(scaling="median", scale_images=2)
    gt = np.array([[10.0, 0.0, 20.0, 30.0]], np.float32)  # 0 = no GT; no crop, no depth cap
    for k in (2.0, 4.0, 100.0):  # per-image ratios 2, 4, 100
        protocol.add(gt, np.where(gt > 0, gt / k, 1.0).astype(np.float32))
    out = protocol.summary()
    assert out["scale"] == pytest.approx(3.0) and out["scale_images"] == 2  # median of (2, 4)
    # scaled predictions are gt * 1.5, gt * 0.75, gt * 0.03: absErrorRel 50, 25 and 97 per cent
    assert out["metrics"]["abs_rel"] == pytest.approx((50 + 25 + 97) / 3, rel=1e-5)
    assert out["depth_metrics"]["abs_rel"] == pytest.approx((0.5 + 0.25 + 0.97) / 3, rel=1e-5)
    assert out["num_pixels"] == 9
    assert global_scale(np.array([2.0, 4.0, 100.0]), 1000) == 4.0


def test_benchmark_without_scaling_keeps_metric_depth():
    protocol = BenchmarkProtocol(scaling="none")
    protocol.add(np.array([[2.0, 4.0]], np.float32), np.array([[1.0, 8.0]], np.float32))
    out = protocol.summary()
    assert out["scale"] == 1.0 and out["metrics"]["silog"] == pytest.approx(100 * math.log(2), rel=1e-6)


# ---------------------------------------------------------------- odometry
def _pose(rng, step):
    angle = rng.normal(scale=0.05, size=3)
    theta = np.linalg.norm(angle)
    k = np.array([[0, -angle[2], angle[1]], [angle[2], 0, -angle[0]], [-angle[1], angle[0], 0]]) / theta
    t = np.eye(4)
    t[:3, :3] = np.eye(3) + math.sin(theta) * k + (1 - math.cos(theta)) * k @ k
    t[:3, 3] = [0.1 * rng.normal(), 0.05 * rng.normal(), step]
    return t


def _trajectory(length, seed=0):
    rng = np.random.default_rng(seed)
    poses = [np.eye(4)]
    for _ in range(length - 1):
        poses.append(poses[-1] @ _pose(rng, 1.0))
    return np.array(poses)


def _edges(poses_c2w, windows, scale=1.0):
    """True T_{c->s} = inv(P_s) P_c for every (center, center + offset), translation scaled."""
    edges = []
    for w in windows:
        for o in w.offsets:
            if o == 0:
                continue
            c, s = w.center, w.center + o
            t = np.linalg.inv(poses_c2w[s]) @ poses_c2w[c]
            t[:3, 3] *= scale
            edges.append((c, s, t))
    return edges


def test_pose_windows_cover_the_snippet():
    assert pose_windows(5, [0, -1, 1], "pairs") == [Window(k, (0, 1)) for k in range(4)]
    # the authors: a window centred on every frame whose window fits in the snippet
    assert [w.center for w in pose_windows(5, [0, -1, 1], "all")] == [1, 2, 3]
    assert [w.center for w in pose_windows(5, [0, -2, -1, 1, 2], "all")] == [2]
    assert [w.center for w in pose_windows(6, [0, -1, 1], "all")] == [1, 2, 3, 4]
    with pytest.raises(ValueError, match="spans 5 frames"):
        pose_windows(3, [0, -2, -1, 1, 2], "all")
    with pytest.raises(ValueError, match="consecutive"):
        pose_windows(5, [0, -2, 2], "all")


def _translation(x: float, angle_z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(angle_z), math.sin(angle_z)
    T[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    T[0, 3] = x
    return T


def test_three_frame_windows_average_their_overlapping_steps_by_hand():
    """Windows centred on frames 1, 2, 3 of a 5-frame snippet, pure x translations. As local
    steps (pose of k+1 in k's frame): window 1 says 0->1: 1.0, 1->2: 1.2; window 2 says 1->2:
    0.8, 2->3: 1.0; window 3 says 2->3: 1.4, 3->4: 1.0. Averaged: 1.0, 1.0, 1.2, 1.0, so the
    camera-to-first x positions are 0, 1, 2, 3.2, 4.2. Edges are T_{c->s} = inv(pose of s in c)."""
    steps = {1: {-1: 1.0, 1: 1.2}, 2: {-1: 0.8, 1: 1.0}, 3: {-1: 1.4, 1: 1.0}}
    edges = []
    for c, d in steps.items():
        edges.append((c, c - 1, _translation(d[-1])))  # pose of c-1 in c: -d, so T = inv = +d
        edges.append((c, c + 1, _translation(-d[1])))  # pose of c+1 in c: +d, so T = -d
    poses = fuse_windows(5, edges)
    np.testing.assert_allclose(poses[:, 0, 3], [0, 1, 2, 3.2, 4.2], atol=1e-12)
    np.testing.assert_allclose(poses[:, :3, :3], np.broadcast_to(np.eye(3), (5, 3, 3)), atol=1e-12)
    with pytest.raises(ValueError, match="3->4"):
        fuse_windows(5, edges[:4])


def test_pose_average_means_translations_and_rotations_about_one_axis():
    # two rotations about z by 0.1 and 0.3 rad average to 0.2 rad; translations to their mean
    avg = average_poses(np.stack([_translation(1.0, 0.1), _translation(2.0, 0.3)]))
    np.testing.assert_allclose(avg, _translation(1.5, 0.2), atol=1e-9)
    single = _translation(0.7, -0.4)
    np.testing.assert_allclose(average_poses(single[None]), single, atol=1e-12)


@pytest.mark.parametrize("frames,pose_input", [([0, -1, 1], "pairs"), ([0, -1, 1], "all"),
                                               ([0, -2, -1, 1, 2], "all")])
def test_chained_true_relative_poses_reproduce_the_snippet(frames, pose_input):
    origin = np.linalg.inv(_pose(np.random.default_rng(5), 3.0))  # any world frame
    world = origin[None] @ _trajectory(5, seed=3)
    windows = pose_windows(5, frames, pose_input)
    chained = fuse_windows(5, _edges(world, windows))
    np.testing.assert_allclose(chained, relative_to_first(world), atol=1e-10)
    # every translation scaled by one factor: ATE and rotation error stay zero
    scaled = fuse_windows(5, _edges(world, windows, scale=0.02))
    ate_value, re_value = snippet_errors(relative_to_first(world), scaled)
    assert ate_value == pytest.approx(0.0, abs=1e-10) and re_value == pytest.approx(0.0, abs=1e-7)


def test_odometry_summary_mean_and_std_over_snippets():
    protocol = OdometryProtocol()
    world = _trajectory(5, seed=1)
    rel = relative_to_first(world)
    protocol.add(world, rel)  # perfect: ATE 0
    off = rel.copy()
    off[1:, :3, :3] = off[1:, :3, :3] @ np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])  # +90 deg
    a, r = protocol.add(world, off)
    assert a == pytest.approx(0.0, abs=1e-10) and r == pytest.approx(math.pi / 2 * 4 / 5)
    out = protocol.summary(bootstrap_samples=20)
    assert out["re_mean"] == pytest.approx(math.pi / 2 * 4 / 5 / 2)
    assert out["re_std"] == pytest.approx(math.pi / 2 * 4 / 5 / 2)  # population std of (0, x)
    assert out["num_snippets"] == 2 and len(out["intervals"]["ate_mean"]) == 2


def test_fusion_reports_steps_in_no_window():
    with pytest.raises(ValueError, match=r"1->2"):
        fuse_windows(3, [(0, 1, np.eye(4))])


# ---------------------------------------------------------------- bootstrap, post-processing
def test_bootstrap_weighted_resample_by_hand():
    values = np.array([[0.5], [7.0], [1.0]])
    counts = np.array([[2, 0, 1], [0, 3, 0]])  # resample 1 draws image 0 twice and image 2 once
    weights = np.array([2.0, 0.0, 1.0])  # image 1 has no region pixels
    iv = bootstrap_intervals(values, weights, 2, 0.95, counts=counts)
    # resample 1: (2*2*0.5 + 1*1*1.0)/(2*2 + 1) = 3/5; resample 2 has zero weight and is left out
    np.testing.assert_allclose(iv, [[0.6, 0.6]])


def test_bootstrap_interval_is_reproducible_and_brackets_the_mean():
    rng = np.random.default_rng(0)
    values = rng.normal(1.0, 0.2, size=(200, 2))
    a = bootstrap_intervals(values, None, 500, 0.95, seed=7)
    b = bootstrap_intervals(values, None, 500, 0.95, seed=7)
    np.testing.assert_array_equal(a, b)
    mean = values.mean(axis=0)
    assert np.all(a[:, 0] < mean) and np.all(mean < a[:, 1])
    # the half width is about 1.96 standard errors
    np.testing.assert_allclose((a[:, 1] - a[:, 0]) / 2, 1.96 * values.std(axis=0) / math.sqrt(200),
                               rtol=0.2)
    assert resample_counts(10, 4).sum(axis=1).tolist() == [10] * 4


def test_eigen_summary_has_an_interval_per_metric():
    protocol = EigenProtocol(scaling="none", crop=False)
    for k in range(10):
        protocol.add(np.full((2, 2), 10.0, np.float32), np.full((2, 2), 10.0 + k, np.float32))
    out = protocol.summary(bootstrap_samples=100)
    lo, hi = out["intervals"]["abs_rel"]
    assert lo <= out["metrics"]["abs_rel"] <= hi and lo < hi


def test_flip_post_process_blend():
    d = np.tile(np.linspace(1, 2, 41, dtype=np.float32), (3, 1))
    f = d + 1.0
    out = flip_post_process(d, f)
    np.testing.assert_allclose(out[:, 0], f[:, 0])  # left border: the mirrored prediction
    np.testing.assert_allclose(out[:, -1], d[:, -1])  # right border: the plain one
    np.testing.assert_allclose(out[:, 20], 0.5 * (d[:, 20] + f[:, 20]))  # middle: the mean
    np.testing.assert_allclose(flip_post_process(d, d), d, rtol=1e-6)
