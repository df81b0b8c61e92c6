"""dipe.data on KITTI raw: velodyne ground truth, neighbours, stereo, intrinsics, flips, and every
bad-input case naming its file and key or line."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from dipe.data import DataError, DatasetNotFoundError, build_dataset, images_to_float, prepare_image
from dipe.data.datasets import DatasetOptions, FrameDataset, build_source
from dipe.data.kitti import depth_from_velodyne, load_kitti_calibration
from tests.data_fixtures import (CAM2_X, CAM3_X, CX, CY, DATE, DRIVE, FX, FY, KITTI_SIZE, NET_H, NET_W,
                                 frame_image, kitti_world, make_cfg, write_kitti_calibration,
                                 write_kitti_drive, write_lines, write_rgb, write_velodyne)

FOLDER = f"{DATE}/{DRIVE}"


@pytest.fixture()
def world(tmp_path):
    kitti_world(tmp_path)
    return tmp_path


# ------------------------------------------------------------------------------------------
# Velodyne ground truth
# ------------------------------------------------------------------------------------------
def test_hand_placed_velodyne_point_lands_at_its_pixel_and_depth(tmp_path):
    write_kitti_calibration(tmp_path)
    # velodyne (10, 1, 0.5) -> camera 0 (x=-1+0.1, y=-0.5-0.2, z=10-0.3) = (-0.9, -0.7, 9.7)
    # camera 2: u = (72*-0.9 + 61*9.7 + 72*0.06)/9.7 = 54.765, v = (70*-0.7 + 18*9.7)/9.7 = 12.948
    scan = write_velodyne(tmp_path / "scan.bin", [[10.0, 1.0, 0.5, 0.9]])
    depth = depth_from_velodyne(tmp_path, scan, cam=2)
    assert depth.shape == (KITTI_SIZE[1], KITTI_SIZE[0]) and depth.dtype == np.float32
    rows, cols = np.nonzero(depth)
    # devkit convention: round(u) - 1, round(v) - 1; depth = velodyne x
    assert (rows.tolist(), cols.tolist()) == ([12], [54])
    assert depth[12, 54] == pytest.approx(10.0)
    camera = depth_from_velodyne(tmp_path, scan, cam=2, velodyne_depth=False, devkit_offset=False)
    assert np.nonzero(camera)[0].tolist() == [13] and np.nonzero(camera)[1].tolist() == [55]
    assert camera[13, 55] == pytest.approx(9.7)
    # camera 3 sits 0.53 m to the right: u = (72*-0.9 + 61*9.7 - 72*0.47)/9.7 = 50.832
    right = depth_from_velodyne(tmp_path, scan, cam=3)
    assert np.nonzero(right)[1].tolist() == [50]


def test_velodyne_keeps_the_nearest_point_and_drops_points_behind_or_outside(tmp_path):
    write_kitti_calibration(tmp_path)
    scan = write_velodyne(tmp_path / "scan.bin", [
        [10.0, 1.0, 0.5, 0], [10.0 * 1.0005, 1.0005, 0.5 * 1.0005, 0],  # same pixel, further
        [-10.0, 1.0, 0.5, 0],  # behind the scanner
        [5.0, 20.0, 0.0, 0],  # far left, outside the image
    ])
    depth = depth_from_velodyne(tmp_path, scan)
    assert np.count_nonzero(depth) == 1 and depth[12, 54] == pytest.approx(10.0)


def test_velodyne_chain_includes_the_rectifying_rotation(tmp_path):
    a = 0.05  # R_rect_00: a rotation about y
    R_rect = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    write_kitti_calibration(tmp_path, R_rect=R_rect)
    point = np.array([12.0, -0.5, 0.3])
    scan = write_velodyne(tmp_path / "scan.bin", [[*point, 0]])
    # independent composition of the chain
    cam0 = np.array([[0, -1, 0], [0, 0, -1], [1, 0, 0]]) @ point + [0.1, -0.2, -0.3]
    rect = R_rect @ cam0
    P = np.array([[FX, 0, CX, -FX * CAM2_X], [0, FY, CY, 0], [0, 0, 1, 0]])
    u, v, w = P @ np.r_[rect, 1.0]
    depth = depth_from_velodyne(tmp_path, scan, velodyne_depth=False, devkit_offset=False)
    assert np.nonzero(depth)[0].tolist() == [round(v / w)] and np.nonzero(depth)[1].tolist() == [round(u / w)]
    assert depth[round(v / w), round(u / w)] == pytest.approx(w, rel=1e-6)


def test_velodyne_file_of_the_wrong_length_is_named(tmp_path):
    write_kitti_calibration(tmp_path)
    bad = tmp_path / "bad.bin"
    np.zeros(6, np.float32).tofile(bad)
    with pytest.raises(DataError, match="bad.bin.*16-byte points"):
        depth_from_velodyne(tmp_path, bad)


# ------------------------------------------------------------------------------------------
# Calibration
# ------------------------------------------------------------------------------------------
def test_intrinsics_are_P_rect_normalised_by_S_rect_then_scaled_to_the_network(world):
    item = build_dataset(make_cfg(world), "val")[0]
    K = item["K"].numpy()
    assert K.shape == (4, 4) and K.dtype == np.float32
    expect = [[FX / KITTI_SIZE[0] * NET_W, 0, CX / KITTI_SIZE[0] * NET_W],
              [0, FY / KITTI_SIZE[1] * NET_H, CY / KITTI_SIZE[1] * NET_H], [0, 0, 1]]
    np.testing.assert_allclose(K[:3, :3], expect, rtol=1e-6)
    np.testing.assert_array_equal(K[3], [0, 0, 0, 1])


def test_baseline_from_the_rectified_projections(world):
    calib = load_kitti_calibration(world / "kitti_raw" / DATE)
    assert calib.camera(2).baseline == pytest.approx(CAM3_X - CAM2_X)
    assert calib.camera(3).baseline == pytest.approx(CAM2_X - CAM3_X)


def test_averaged_intrinsics_average_the_focal_length_and_centre_the_principal_point(tmp_path):
    kitti_world(tmp_path)
    other = "2011_09_28"
    write_kitti_calibration(tmp_path / "kitti_raw" / other, fx=84.0, fy=77.0)
    write_kitti_drive(tmp_path / "kitti_raw", date=other, drive=f"{other}_drive_0002_sync")
    lines = [f"{FOLDER} 1 l", f"{FOLDER} 2 l", f"{other}/{other}_drive_0002_sync 1 l"]
    write_lines(tmp_path / "splits" / "eigen_zhou" / "train_files.txt", lines)
    cfg = make_cfg(tmp_path, "method.intrinsics=averaged")
    K = build_dataset(cfg, "val")[0]["K"].numpy()
    fx = (2 * FX + 84.0) / 3 / KITTI_SIZE[0]
    fy = (2 * FY + 77.0) / 3 / KITTI_SIZE[1]
    np.testing.assert_allclose(K[:3, :3], [[fx * NET_W, 0, NET_W / 2], [0, fy * NET_H, NET_H / 2], [0, 0, 1]],
                               rtol=1e-6)


@pytest.mark.parametrize("drop,key", [("P_rect_02", "P_rect_02"), ("S_rect_03", "S_rect_03"),
                                      ("R_rect_00", "R_rect_00")])
def test_missing_calibration_key_names_file_and_key(world, drop, key):
    write_kitti_calibration(world / "kitti_raw" / DATE, drop=(drop,))
    with pytest.raises(DataError, match=rf"calib_cam_to_cam.txt: missing key '{key}'"):
        build_dataset(make_cfg(world), "train")[0]


def test_malformed_calibration_key_names_file_and_key(world):
    write_kitti_calibration(world / "kitti_raw" / DATE, replace={"P_rect_02": "7.2e+01 0 6.1e+01 oops"})
    with pytest.raises(DataError, match=r"calib_cam_to_cam.txt: key 'P_rect_02' is malformed"):
        build_dataset(make_cfg(world), "val")[0]
    write_kitti_calibration(world / "kitti_raw" / DATE, replace={"S_rect_02": "1.24e+02"})
    with pytest.raises(DataError, match=r"key 'S_rect_02' is malformed: expected 2 finite numbers"):
        build_dataset(make_cfg(world), "val")[0]


def test_malformed_velodyne_calibration_names_its_key(world):
    (world / "kitti_raw" / DATE / "calib_velo_to_cam.txt").write_text("R: 1 0 0 0 1 0 0 0 1\nT: 0 0\n")
    with pytest.raises(DataError, match=r"calib_velo_to_cam.txt: key 'T' is malformed"):
        build_dataset(make_cfg(world), "val", with_depth=True)[0]


def test_image_whose_size_disagrees_with_its_calibration_names_both(world):
    write_rgb(world / "kitti_raw" / FOLDER / "image_02" / "data" / f"{4:010d}.png", frame_image(100, 30, 4))
    with pytest.raises(DataError, match=r"0000000004.png: image is 100x30 but its calibration "
                                        r".*calib_cam_to_cam.txt says 124x38"):
        build_dataset(make_cfg(world), "val")[0]


# ------------------------------------------------------------------------------------------
# Samples: neighbours, stereo, sides
# ------------------------------------------------------------------------------------------
def _frame_ids(color: torch.Tensor, right: bool = False) -> list[int]:
    """Frame number of each (3,h,w) uint8 image from its red channel (10 x frame, +100 on the right)."""
    red = color[:, 0].float().mean(dim=(1, 2)).numpy()
    return [int(round((r - (100 if right else 0)) / 10)) for r in red]


def test_neighbours_are_the_right_frames_in_the_configured_order(world):
    dataset = build_dataset(make_cfg(world), "train", augment=False)
    assert _frame_ids(dataset[0]["color"][0]) == [1, 0, 2]  # line "1 l", frames [0, -1, 1]
    assert _frame_ids(dataset[1]["color"][0], right=True) == [2, 1, 3]  # line "2 r": image_03
    assert _frame_ids(dataset[2]["color"][0]) == [3, 2, 4]

def test_missing_neighbour_names_the_split_line_and_file(world):
    # val line "4 l" with frames +-2 needs frame 6, which the 6-frame drive (0..5) lacks
    with pytest.raises(DataError, match=r"val_files.txt:1 \('.* 4 l'\): neighbour \+2 is missing: "
                                        r".*image_02/data/0000000006.png"):
        build_dataset(make_cfg(world, "method.frames=[0,-2,-1,1,2]"), "val")
    write_lines(world / "splits" / "eigen_zhou" / "val_files.txt", [f"{FOLDER} 3 l", f"{FOLDER} 9 l"])
    with pytest.raises(DataError, match=r"val_files.txt:2 .*: frame is missing: .*0000000009.png"):
        build_dataset(make_cfg(world), "val")


def test_five_frames(world):
    write_lines(world / "splits" / "eigen_zhou" / "val_files.txt", [f"{FOLDER} 2 l", f"{FOLDER} 3 r"])
    dataset = build_dataset(make_cfg(world, "method.frames=[0,-2,-1,1,2]"), "val")
    assert _frame_ids(dataset[0]["color"][0]) == [2, 0, 1, 3, 4]
    assert _frame_ids(dataset[1]["color"][0], right=True) == [3, 1, 2, 4, 5]


def test_stereo_partner_and_transform(world):
    cfg = make_cfg(world, variant="monodepth2_s")  # supervision: stereo, frames [0]
    dataset = build_dataset(cfg, "train", augment=False)
    left, right = dataset[0], dataset[1]  # lines "1 l" and "2 r"
    assert _frame_ids(left["color"][0]) == [1]
    assert _frame_ids(left["stereo_color"][0][None], right=True) == [1]
    assert _frame_ids(right["stereo_color"][0][None]) == [2]  # side r: the partner is image_02
    # Monodepth2's convention (its mono_dataset.py): side l -> -0.1, side r -> +0.1, whatever the rig
    assert left["stereo_T"][0, 3].item() == pytest.approx(-0.1)
    assert right["stereo_T"][0, 3].item() == pytest.approx(0.1)
    np.testing.assert_array_equal(left["stereo_T"].numpy()[:3, :3], np.eye(3))
    metric = build_dataset(make_cfg(world, "method.stereo_baseline=metric", variant="monodepth2_s"),
                           "train", augment=False)
    baseline = CAM3_X - CAM2_X
    assert metric[0]["stereo_T"][0, 3].item() == pytest.approx(-baseline)
    assert metric[1]["stereo_T"][0, 3].item() == pytest.approx(baseline)
    assert [s.shape for s in left["stereo_color"]] == [(3, NET_H >> r, NET_W >> r) for r in range(4)]


def test_stereo_variants_train_on_eigen_full_when_the_profile_says_so(world):
    cfg = make_cfg(world, "data.stereo_train_split=eigen_full", variant="monodepth2_s")
    with pytest.raises(DatasetNotFoundError, match=r"eigen_full/train_files.txt"):
        build_dataset(cfg, "train")
    write_lines(world / "splits" / "eigen_full" / "train_files.txt", [f"{FOLDER} 4 l", f"{FOLDER} 2 r"])
    dataset = build_dataset(cfg, "train", augment=False)
    assert len(dataset) == 2 and _frame_ids(dataset[0]["color"][0]) == [4]
    # a monocular variant under the same setting keeps Eigen-Zhou (3 lines)
    assert len(build_dataset(make_cfg(world, "data.stereo_train_split=eigen_full"), "train")) == 3
    from dipe.config import load_config
    from tests.data_fixtures import REPO
    assert load_config("monodepth2_s", "paper", params_path=REPO / "params.yaml").data.stereo_train_split == "eigen_full"
    assert load_config("monodepth2_s", "mini", params_path=REPO / "params.yaml").data.stereo_train_split == "eigen_zhou"


def test_missing_stereo_partner_is_named(world):
    (world / "kitti_raw" / FOLDER / "image_03" / "data" / f"{1:010d}.png").unlink()
    with pytest.raises(DataError, match=r"train_files.txt:1 .*stereo partner is missing: .*image_03"):
        build_dataset(make_cfg(world, variant="monodepth2_s"), "train")


def test_item_layout(world):
    item = build_dataset(make_cfg(world), "train")[0]
    assert [c.shape for c in item["color"]] == [(3, 3, NET_H >> r, NET_W >> r) for r in range(4)]
    assert item["color_aug"].shape == (3, 3, NET_H, NET_W)
    assert all(c.dtype == torch.uint8 for c in (*item["color"], item["color_aug"]))  # crosses workers as uint8
    assert item["index"] == 0
    test = build_dataset(make_cfg(world), "test")
    assert len(test) == 3 and test[0]["color"][0].shape[0] == 1  # targets only


def test_jpeg_frames_and_a_dataloader_with_workers(tmp_path):
    from torch.utils.data import DataLoader

    from dipe.data import worker_init_fn

    kitti_world(tmp_path, ext=".jpg")
    cfg = make_cfg(tmp_path, "data.image_ext=.jpg")
    loader = DataLoader(build_dataset(cfg, "train"), batch_size=3, num_workers=2, worker_init_fn=worker_init_fn)
    batch = next(iter(loader))
    assert batch["color_aug"].shape == (3, 3, 3, NET_H, NET_W)
    assert batch["K"].shape == (3, 4, 4)


def test_depth_supervision_target_lands_where_the_point_projects(world):
    cfg = make_cfg(world, variant="dorn")  # supervision: depth
    item = build_dataset(cfg, "val", augment=False)[0]  # frame 4: velodyne point (14, 1, 0.5)
    target = item["depth_target"]
    assert target.shape == (1, NET_H, NET_W)
    rows, cols = np.nonzero(target[0].numpy())
    full = depth_from_velodyne(world / "kitti_raw" / DATE,
                               world / "kitti_raw" / FOLDER / "velodyne_points" / "data" / f"{4:010d}.bin")
    r0, c0 = (x[0] for x in np.nonzero(full))
    assert rows.tolist() == [int((r0 + 0.5) * NET_H / KITTI_SIZE[1])]
    assert cols.tolist() == [int((c0 + 0.5) * NET_W / KITTI_SIZE[0])]
    assert target[0, rows[0], cols[0]].item() == pytest.approx(14.0)
    gt = build_dataset(cfg, "val", with_depth=True)[0]["depth_gt"]
    assert gt.shape == (1, KITTI_SIZE[1], KITTI_SIZE[0]) and gt[0, r0, c0].item() == pytest.approx(14.0)


def test_benchmark_ground_truth_is_the_annotated_depth_and_a_missing_map_is_an_error(world):
    import cv2

    from dipe.data.kitti_depth import read_depth_png

    folder = world / "splits" / "benchmark"
    write_lines(folder / "train_files.txt", [f"{FOLDER} 1 l"])
    write_lines(folder / "val_files.txt", [f"{FOLDER} 4 l", f"{FOLDER} 3 l"])
    png = np.zeros((KITTI_SIZE[1], KITTI_SIZE[0]), np.uint16)
    png[20, 30] = 5 * 256 + 128  # 5.5 m
    path = (world / "kitti_depth" / "data_depth_annotated" / "val" / DRIVE / "proj_depth" / "groundtruth" /
            "image_02" / f"{4:010d}.png")
    path.parent.mkdir(parents=True)
    cv2.imwrite(str(path), png)
    assert read_depth_png(path)[20, 30] == pytest.approx(5.5)
    cfg = make_cfg(world, "method.dataset=kitti_benchmark")
    # frame 3 has no annotated map: named, not silently replaced by its velodyne scan
    with pytest.raises(DataError, match=r"val_files.txt:2 .*: no annotated depth map .*image_02/0000000003.png"):
        build_dataset(cfg, "val", with_depth=True)
    write_lines(folder / "val_files.txt", [f"{FOLDER} 4 l"])
    annotated = build_dataset(cfg, "val", with_depth=True)[0]["depth_gt"][0]
    assert annotated[20, 30].item() == pytest.approx(5.5) and np.count_nonzero(annotated.numpy()) == 1
    # without depth the missing map does not matter
    write_lines(folder / "val_files.txt", [f"{FOLDER} 4 l", f"{FOLDER} 3 l"])
    assert len(build_dataset(cfg, "val")) == 2


# ------------------------------------------------------------------------------------------
# Flip
# ------------------------------------------------------------------------------------------
def _item_with_flip(dataset, index: int, flipped: bool) -> dict:
    for seed in range(64):
        torch.manual_seed(seed)
        item = dataset[index]
        if item["flipped"] == flipped:
            return item
    raise AssertionError("no seed gave the wanted flip")


def test_flip_mirrors_every_frame_and_moves_the_principal_point(world):
    cfg = make_cfg(world, "train.jitter=false")
    dataset = build_dataset(cfg, "train", augment=True)
    plain, flipped = _item_with_flip(dataset, 0, False), _item_with_flip(dataset, 0, True)
    for a, b in zip(plain["color"], flipped["color"]):
        torch.testing.assert_close(b, torch.flip(a, dims=[3]))
    torch.testing.assert_close(flipped["color_aug"], torch.flip(plain["color_aug"], dims=[3]))
    green = flipped["color"][0][0, 1].float().mean(0)  # the ramp now falls from left to right
    assert green[0] > green[-1]
    cx = CX / KITTI_SIZE[0]
    assert plain["K"][0, 2].item() == pytest.approx(cx * NET_W)
    assert flipped["K"][0, 2].item() == pytest.approx((1 - cx) * NET_W)
    torch.testing.assert_close(flipped["K"][[0, 1, 1], [0, 1, 2]], plain["K"][[0, 1, 1], [0, 1, 2]])


def test_flip_reverses_the_stereo_direction_and_mirrors_depth(world):
    cfg = make_cfg(world, "train.jitter=false", variant="monodepth2_s")
    dataset = build_dataset(cfg, "train", augment=True, with_depth=True)
    plain, flipped = _item_with_flip(dataset, 0, False), _item_with_flip(dataset, 0, True)
    assert flipped["stereo_T"][0, 3].item() == pytest.approx(-plain["stereo_T"][0, 3].item())
    torch.testing.assert_close(flipped["stereo_color"][0], torch.flip(plain["stereo_color"][0], dims=[2]))
    torch.testing.assert_close(flipped["depth_gt"], torch.flip(plain["depth_gt"], dims=[2]))


def test_no_augmentation_outside_training(world):
    dataset = build_dataset(make_cfg(world), "val")
    for seed in range(8):
        torch.manual_seed(seed)
        item = dataset[0]
        assert not item["flipped"]
        torch.testing.assert_close(item["color_aug"], item["color"][0])


def test_prepare_image_is_the_training_resize(world):
    image = frame_image(*KITTI_SIZE, 4)
    tensor = prepare_image(image, NET_H, NET_W)
    assert tensor.shape == (1, 3, NET_H, NET_W) and tensor.dtype == torch.float32
    item = images_to_float(build_dataset(make_cfg(world), "val")[0])
    torch.testing.assert_close(tensor[0], item["color"][0][0])


# ------------------------------------------------------------------------------------------
# Bad split lines, missing data
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("line,message", [
    (f"{FOLDER} 3", r"expected 3 fields, got 2"),
    (f"{FOLDER} three l", r"frame 'three' is not a non-negative integer"),
    (f"{FOLDER} 3 x", r"side 'x' is not 'l' or 'r'"),
    ("drive_only 3 l", r"folder 'drive_only' is not '<date>/<drive>'"),
])
def test_malformed_split_line_names_file_and_line(world, line, message):
    write_lines(world / "splits" / "eigen_zhou" / "val_files.txt", [f"{FOLDER} 3 l", line])
    with pytest.raises(DataError, match=rf"val_files.txt:2.*{message}"):
        build_dataset(make_cfg(world), "val")


def test_missing_dataset_says_where_it_was_expected_and_how_to_get_it(tmp_path):
    with pytest.raises(DatasetNotFoundError, match=rf"kitti_raw: expected the dataset at {tmp_path}/kitti_raw"
                                                   r".*cvlibs.net"):
        build_dataset(make_cfg(tmp_path), "train")
    with pytest.raises(DatasetNotFoundError, match=r"python -m dipe synth --profile smoke"):
        build_dataset(make_cfg(tmp_path, synthetic=True), "train")
    (tmp_path / "kitti_raw").mkdir()
    (tmp_path / "splits").mkdir()
    with pytest.raises(DatasetNotFoundError, match=r"eigen_zhou/train_files.txt: no such split list; "
                                                   r"run `python -m dipe data splits --download"):
        build_dataset(make_cfg(tmp_path), "train")


def test_missing_dataset_is_one_line_from_the_command_line(tmp_path, capsys):
    from dipe.cli import main

    rc = main(["data", "check", "--profile", "smoke", "--set", f"data.root={tmp_path}",
               "--set", "data.synthetic=false"])
    assert rc == 2
    assert f"expected the dataset at {tmp_path}/kitti_raw" in capsys.readouterr().err


def test_check_command_counts_samples(world, capsys):
    from dipe.cli import main

    rc = main(["data", "check", "--profile", "smoke", "--set", f"data.root={world}", "--set",
               "data.synthetic=false", "--set", "data.image_ext=.png"])
    out = capsys.readouterr().out
    assert rc == 0 and "train: 3 samples" in out and "test: 3 samples" in out


def test_build_source_rejects_a_test_split_the_benchmark_does_not_have(world):
    with pytest.raises(DataError, match="eval_samples"):
        build_source(make_cfg(world, "method.dataset=kitti_benchmark"), "test")


def test_frame_dataset_needs_the_target_first(world):
    source = build_source(make_cfg(world), "val")
    with pytest.raises(ValueError, match="target 0"):
        FrameDataset(source, DatasetOptions(NET_H, NET_W, offsets=(-1, 0)))


def test_check_command_reports_every_split_then_fails(world, capsys):
    from dipe.cli import main

    (world / "splits" / "eigen_zhou" / "val_files.txt").unlink()
    rc = main(["data", "check", "--profile", "smoke", "--set", f"data.root={world}", "--set",
               "data.synthetic=false", "--set", "data.image_ext=.png"])
    captured = capsys.readouterr()
    assert rc == 2 and "train: 3 samples" in captured.out and "test: 3 samples" in captured.out
    assert "val: " in captured.err and "val_files.txt" in captured.err
