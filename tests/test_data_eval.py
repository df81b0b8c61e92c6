"""dipe.data evaluation inputs: Eigen ground-truth export and motion labels, the depth benchmark's
val_selection_cropped, KITTI odometry samples and 5-frame snippets."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from dipe.data import DataError, build_dataset, eval_samples, export_eigen_gt, odometry_snippets
from dipe.data.test_samples import eigen_gt_path
from tests.data_fixtures import (CAM2_X, CAM3_X, DATE, DRIVE, FX, FY, CX, CY, KITTI_SIZE, NET_H, NET_W,
                                 ODOM_SIZE, frame_image, kitti_world, make_cfg, odometry_pose,
                                 write_lines, write_odometry_sequence, write_rgb)

FOLDER = f"{DATE}/{DRIVE}"


@pytest.fixture()
def world(tmp_path):
    kitti_world(tmp_path)
    return tmp_path


# ------------------------------------------------------------------------------------------
# Eigen
# ------------------------------------------------------------------------------------------
def test_eigen_samples_project_the_velodyne_when_nothing_is_exported(world):
    samples = list(eval_samples(make_cfg(world), "eigen"))
    assert [s.name for s in samples] == [f"{FOLDER} {f:010d} l" for f in (0, 2, 5)]
    s = samples[1]
    assert s.image.shape == (KITTI_SIZE[1], KITTI_SIZE[0], 3) and s.image.dtype == np.uint8
    np.testing.assert_array_equal(s.image, frame_image(*KITTI_SIZE, 2))
    assert s.depth_gt.shape == (KITTI_SIZE[1], KITTI_SIZE[0]) and s.depth_gt.max() == pytest.approx(12.0)
    np.testing.assert_allclose(s.K, [[FX, 0, CX], [0, FY, CY], [0, 0, 1]])
    assert s.motion_labels is None and s.semantic is None


def test_exported_ground_truth_round_trips_and_is_used(world, monkeypatch):
    cfg = make_cfg(world)
    path = export_eigen_gt(cfg, progress=False)
    assert path == eigen_gt_path(cfg) and path.is_file()
    with np.load(path, allow_pickle=False) as npz:  # no pickles: one key per index
        assert sorted(npz.files) == ["depth_0000", "depth_0001", "depth_0002", "names"]
    projected = [s.depth_gt for s in eval_samples(cfg, "eigen")]
    import dipe.data.kitti as kitti

    def no_projection(*args, **kwargs):
        raise AssertionError("the exported file should have been used")

    monkeypatch.setattr(kitti, "depth_from_velodyne", no_projection)
    exported = [s.depth_gt for s in eval_samples(cfg, "eigen")]
    for a, b in zip(projected, exported):
        np.testing.assert_array_equal(a, b)


def test_stale_exported_ground_truth_is_an_error(world):
    cfg = make_cfg(world)
    export_eigen_gt(cfg, progress=False)
    write_lines(world / "splits" / "eigen" / "test_files.txt", [f"{FOLDER} {f:010d} l" for f in (0, 2)])
    with pytest.raises(DataError, match=r"gt_depths.npz: exported for another eigen/test_files.txt"):
        next(eval_samples(cfg, "eigen"))


def test_export_command(world, capsys):
    from dipe.cli import main

    assert main(["data", "export-gt", "--profile", "smoke", "--set", f"data.root={world}",
                 "--set", "data.synthetic=false"]) == 0
    assert (world / "splits" / "eigen" / "gt_depths.npz").is_file()


def _write_labels(world, count: int, base: int = 1, size=KITTI_SIZE) -> list[np.ndarray]:
    folder = world / "motion_labels" / "eigen"
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for i in range(count):
        labels = np.zeros((size[1], size[0]), np.uint8)
        labels[5:10, 3 + 10 * i:13 + 10 * i] = 1 + i  # similar, dissimilar, slow, ...
        cv2.imwrite(str(folder / f"{base + i:03d}.png"), labels)
        out.append(labels)
    return out


@pytest.mark.parametrize("base", [0, 1])
def test_motion_labels_follow_the_test_lines(world, base):
    written = _write_labels(world, 3, base)
    samples = list(eval_samples(make_cfg(world), "eigen"))
    for labels, sample in zip(written, samples):
        np.testing.assert_array_equal(sample.motion_labels, labels)


def test_palette_motion_labels_give_their_indices(world):
    from PIL import Image

    written = _write_labels(world, 3)
    folder = world / "motion_labels" / "eigen"
    for i, labels in enumerate(written):  # as labelme writes them: palette PNGs
        image = Image.fromarray(labels, mode="P")
        image.putpalette([0, 0, 0, 128, 0, 0, 0, 128, 0, 128, 128, 0] + [0] * (256 * 3 - 12))
        image.save(folder / f"{i + 1:03d}.png")
    samples = list(eval_samples(make_cfg(world), "eigen"))
    np.testing.assert_array_equal(samples[2].motion_labels, written[2])


def test_motion_label_png_of_the_wrong_size_is_named(world):
    _write_labels(world, 3)
    cv2.imwrite(str(world / "motion_labels" / "eigen" / "002.png"), np.zeros((10, 10), np.uint8))
    with pytest.raises(DataError, match=r"eigen/002.png: label map is 10x10, the image is 124x38"):
        list(eval_samples(make_cfg(world), "eigen"))


def test_motion_labels_must_be_one_per_line(world):
    _write_labels(world, 2)
    with pytest.raises(DataError, match=r"motion_labels/eigen: expected 3 label files numbered 001..003.*"
                                        r"missing e.g. \['003.png'\]"):
        next(eval_samples(make_cfg(world), "eigen"))


def test_motion_label_values_out_of_range_are_named(world):
    _write_labels(world, 3)
    cv2.imwrite(str(world / "motion_labels" / "eigen" / "001.png"),
                np.full((KITTI_SIZE[1], KITTI_SIZE[0]), 9, np.uint8))
    with pytest.raises(DataError, match=r"001.png: label value 9 out of range 0..5"):
        next(eval_samples(make_cfg(world), "eigen"))


# ------------------------------------------------------------------------------------------
# The depth benchmark
# ------------------------------------------------------------------------------------------
def _write_val_selection(root, frames=(5, 8), size=(64, 32)):
    base = root / "kitti_depth" / "depth_selection" / "val_selection_cropped"
    for frame, cam in zip(frames, (2, 3)):
        stem = f"{DRIVE}_image_{frame:010d}_image_0{cam}"
        write_rgb(base / "image" / f"{stem}.png", frame_image(*size, frame))
        depth = np.zeros((size[1], size[0]), np.uint16)
        depth[10, 20] = 1000 + frame  # (1000 + frame) / 256 m
        (base / "groundtruth_depth").mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(base / "groundtruth_depth" / f"{DRIVE}_groundtruth_depth_{frame:010d}_image_0{cam}.png"), depth)
        (base / "intrinsics").mkdir(parents=True, exist_ok=True)
        (base / "intrinsics" / f"{stem}.txt").write_text(f"50.0 0.0 31.5 0.0 51.0 15.5 0.0 0.0 1.0\n")
    return base


def test_benchmark_samples_read_the_depth_pngs(tmp_path):
    _write_val_selection(tmp_path)
    samples = list(eval_samples(make_cfg(tmp_path), "benchmark"))
    assert [s.name for s in samples] == [f"{DRIVE}_image_{5:010d}_image_02", f"{DRIVE}_image_{8:010d}_image_03"]
    assert samples[1].depth_gt[10, 20] == pytest.approx(1008 / 256) and np.count_nonzero(samples[1].depth_gt) == 1
    np.testing.assert_allclose(samples[0].K, [[50, 0, 31.5], [0, 51, 15.5], [0, 0, 1]])
    np.testing.assert_array_equal(samples[0].image, frame_image(64, 32, 5))


def test_benchmark_image_and_depth_of_different_sizes_are_named(tmp_path):
    base = _write_val_selection(tmp_path)
    bad = base / "groundtruth_depth" / f"{DRIVE}_groundtruth_depth_{5:010d}_image_02.png"
    cv2.imwrite(str(bad), np.zeros((8, 8), np.uint16))
    with pytest.raises(DataError, match=r"groundtruth_depth_0000000005_image_02.png: depth ground truth is 8x8"):
        list(eval_samples(make_cfg(tmp_path), "benchmark"))
    cv2.imwrite(str(bad), np.zeros((32, 64), np.uint8))
    with pytest.raises(DataError, match=r"expected a single-channel 16-bit PNG"):
        list(eval_samples(make_cfg(tmp_path), "benchmark"))


# ------------------------------------------------------------------------------------------
# Odometry
# ------------------------------------------------------------------------------------------
@pytest.fixture()
def odometry(tmp_path):
    root = tmp_path / "kitti_odometry"
    for seq in (0, 9):
        write_odometry_sequence(root, seq, frames=8)
    write_lines(tmp_path / "splits" / "odom" / "train_files.txt", ["0 1 l", "0 5 r"])
    write_lines(tmp_path / "splits" / "odom" / "val_files.txt", ["0 3 l"])
    write_lines(tmp_path / "splits" / "odom" / "test_files_09.txt", [f"9 {f} l" for f in range(7)])
    write_lines(tmp_path / "splits" / "odom" / "test_files_10.txt", [])
    return tmp_path


def test_odometry_snippets_are_the_authors_range_n_minus_5_with_their_poses(odometry):
    snippets = list(odometry_snippets(make_cfg(odometry), 9, length=5))
    assert len(snippets) == 8 - 5  # starts range(N - 5): the run ending on the last frame is left out
    for start, snippet in enumerate(snippets):
        assert snippet.start == start
        assert snippet.images.shape == (5, ODOM_SIZE[1], ODOM_SIZE[0], 3)
        assert [int(img[0, 0, 0]) // 10 for img in snippet.images] == list(range(start, start + 5))
        np.testing.assert_allclose(snippet.poses, np.stack([odometry_pose(f) for f in range(start, start + 5)]),
                                   atol=1e-9)
    np.testing.assert_allclose(snippets[0].K, [[70, 0, 60], [0, 70, 18], [0, 0, 1]])


def test_odometry_poses_must_match_the_frames(odometry):
    pose_file = odometry / "kitti_odometry" / "poses" / "09.txt"
    pose_file.write_text("\n".join(pose_file.read_text().splitlines()[:-1]) + "\n")
    with pytest.raises(DataError, match=r"09.txt: 7 poses but .*image_2 holds 8"):
        next(odometry_snippets(make_cfg(odometry), 9))
    pose_file.write_text("1 0 0 0 0 1 0 0 0 0 1\n")
    with pytest.raises(DataError, match=r"09.txt:1: expected 12 numbers"):
        next(odometry_snippets(make_cfg(odometry), 9))


def test_odometry_training_samples(odometry):
    cfg = make_cfg(odometry, variant="odom_dipe_5")  # frames [0, -2, -1, 1, 2]
    with pytest.raises(DataError, match=r"odom/train_files.txt:1 \('0 1 l'\): neighbour -2 is missing"):
        build_dataset(cfg, "train")
    dataset = build_dataset(make_cfg(odometry, variant="odom_dipe_3"), "train", augment=False)
    left, right = dataset[0], dataset[1]
    ids = [round(float(c[0].float().mean()) / 10) for c in left["color"][0]]
    assert ids == [1, 0, 2]
    ids = [round((float(c[0].float().mean()) - 100) / 10) for c in right["color"][0]]
    assert ids == [5, 4, 6]  # side r reads image_3
    K = left["K"].numpy()
    np.testing.assert_allclose(K[:3, :3], [[70 / ODOM_SIZE[0] * NET_W, 0, 60 / ODOM_SIZE[0] * NET_W],
                                           [0, 70 / ODOM_SIZE[1] * NET_H, 18 / ODOM_SIZE[1] * NET_H], [0, 0, 1]],
                               rtol=1e-6)
    assert dataset.source.camera(0).baseline == pytest.approx(CAM3_X - CAM2_X)
    test = build_dataset(make_cfg(odometry, variant="odom_dipe_3"), "test")
    assert len(test) == 7


def test_odometry_calibration_with_a_missing_key_is_named(odometry):
    calib = odometry / "kitti_odometry" / "sequences" / "00" / "calib.txt"
    calib.write_text("\n".join(l for l in calib.read_text().splitlines() if not l.startswith("P2")) + "\n")
    with pytest.raises(DataError, match=r"sequences/00/calib.txt: missing key 'P2'"):
        build_dataset(make_cfg(odometry, variant="odom_dipe_3"), "train")[0]


def test_odometry_has_no_depth_ground_truth(odometry):
    dataset = build_dataset(make_cfg(odometry, variant="odom_dipe_3"), "val")
    with pytest.raises(DataError, match=r"kitti_odometry: no depth ground truth for .*val_files.txt:1"):
        dataset.source.depth(0)
