"""dipe.data on Cityscapes: the bottom-quarter crop and resize, intrinsics, disparity decoding,
the object/background masks, the split lists, and bad input."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import torch

from dipe.data import DataError, build_dataset, eval_samples, object_background_masks
from dipe.data.cityscapes import depth_from_disparity, read_camera_json
from dipe.data.splits import cityscapes_split_lines
from tests.data_fixtures import (CS_CAMERA, CS_SIZE, NET_H, NET_W, cityscapes_labels, make_cfg,
                                 write_cityscapes_snippet, write_lines)

CITY = "aachen"


@pytest.fixture()
def world(tmp_path):
    root = tmp_path / "cityscapes"
    write_cityscapes_snippet(root, "train", CITY, 0)
    write_cityscapes_snippet(root, "val", "lindau", 3, first_frame=0)
    write_cityscapes_snippet(root, "test", "berlin", 0, first_frame=100)
    write_lines(tmp_path / "splits" / "cityscapes" / "train_files.txt",
                [f"train {CITY} 000000 {f:06d}" for f in (3, 10, 26)])
    write_lines(tmp_path / "splits" / "cityscapes" / "val_files.txt", ["test berlin 000000 000119"])
    write_lines(tmp_path / "splits" / "cityscapes" / "test_files.txt", ["val lindau 000003 000019"])
    return tmp_path


def cfg_for(root, *extra, variant="cs_dipe"):
    return make_cfg(root, *extra, variant=variant)


def test_crop_drops_the_bottom_quarter_then_resizes(world):
    item = build_dataset(cfg_for(world), "train", augment=False)[0]
    color = item["color"][0]
    assert color.shape == (3, 3, NET_H, NET_W)
    # the bonnet rows are magenta (255, 0, 255), the kept rows have blue 200: no magenta survives
    assert color.dtype == torch.uint8 and (color[:, 2] == 200).all()
    frames = [round(float(c[0].float().mean()) / 10) for c in color]
    assert frames == [3, 1, 5]  # frames {0, -2, +2} of frame 3


def test_cs_variants_use_the_authors_fixed_nominal_K(world):
    """Every cs_* variant: K = [[2262.52/2048, 0, 0.5], [0, 2265.30/768, 513.137/768]] times the
    network size, whatever the sample's own camera file says (hand-computed: 1.10474609 * W,
    2.94961171 * H, 0.66814714 * H)."""
    for variant in ("cs_dipe", "cs_monodepth2", "cs_baseline2", "cs_dipe_no_weighted", "cs_dipe_no_outlier"):
        cfg = cfg_for(world, variant=variant)
        assert cfg.method.intrinsics == "nominal", variant
    K = build_dataset(cfg_for(world), "train", augment=False)[0]["K"].numpy()
    expect = [[1.10474609375 * NET_W, 0, 0.5 * NET_W],
              [0, 2.9496117065 * NET_H, 0.6681471354 * NET_H], [0, 0, 1]]
    np.testing.assert_allclose(K[:3, :3], expect, rtol=1e-6)
    flipped = [item for item in (build_dataset(cfg_for(world), "train", augment=True)[0] for _ in range(40))
               if item["flipped"]]
    assert flipped, "no flipped sample in 40 draws"
    np.testing.assert_allclose(flipped[0]["K"].numpy()[:3, :3], expect, rtol=1e-6)  # c_x 0.5 -> 0.5


def test_the_synthetic_worlds_cameras_are_the_nominal_camera_within_their_variation():
    import subprocess
    import sys

    from dipe.data.cityscapes import NOMINAL_K_NORMALISED, crop_rows, read_camera_json
    from dipe.config import load_config
    from tests.data_fixtures import REPO
    subprocess.run([sys.executable, "-m", "dipe", "synth", "--params", str(REPO / "params.yaml"),
                    "--profile", "smoke", "--quiet"], cwd=REPO, check=True,
                   stdout=subprocess.DEVNULL)  # the smoke world (a complete one is skipped)
    cfg = load_config("cs_dipe", "smoke", params_path=REPO / "params.yaml")
    root = cfg.data_path("cityscapes")
    files = sorted(root.glob("camera/*/*/*_camera.json"))
    assert files, f"no camera files under {root}"
    w, h = 256, 128  # the smoke world's Cityscapes size (params.yaml)
    for path in files:
        cam = read_camera_json(path)
        fx, fy, cy = cam["fx"] / w, cam["fy"] / crop_rows(h), cam["v0"] / crop_rows(h)
        np.testing.assert_allclose([fx, fy], [NOMINAL_K_NORMALISED[0][0], NOMINAL_K_NORMALISED[1][1]], rtol=0.006)
        assert abs(cy - NOMINAL_K_NORMALISED[1][2]) < 2.5 / crop_rows(h)


def test_calibrated_intrinsics_follow_the_crop_and_the_resize(world):
    K = build_dataset(cfg_for(world, "method.intrinsics=calibrated"), "train", augment=False)[0]["K"].numpy()
    w, h = CS_SIZE[0], CS_SIZE[1] - CS_SIZE[1] // 4  # 128 x 48 after the crop
    expect = [[CS_CAMERA["fx"] * NET_W / w, 0, CS_CAMERA["u0"] * NET_W / w],
              [0, CS_CAMERA["fy"] * NET_H / h, CS_CAMERA["v0"] * NET_H / h], [0, 0, 1]]
    np.testing.assert_allclose(K[:3, :3], expect, rtol=1e-6)


def test_frames_without_their_own_camera_file_use_their_snippets(world):
    train = build_dataset(cfg_for(world), "train")
    assert train.source.camera(0).source.endswith("aachen_000000_000019_camera.json")


def test_disparity_decoding():
    p = np.array([[0, 1, 257, 2561, 513]], np.uint16)
    depth = depth_from_disparity(p, baseline=0.2, fx=100.0)
    # d = (p - 1) / 256: none, 0 (none), 1, 10, 2 -> depth = 0.2 * 100 / d
    np.testing.assert_allclose(depth, [[0, 0, 20.0, 2.0, 10.0]], rtol=1e-6)
    assert depth.dtype == np.float32


def test_eval_samples_come_cropped_with_depth_labels_and_K(world):
    samples = list(eval_samples(cfg_for(world), "cityscapes"))
    assert len(samples) == 1
    s = samples[0]
    h = CS_SIZE[1] - CS_SIZE[1] // 4
    assert s.image.shape == (h, CS_SIZE[0], 3) and s.image.dtype == np.uint8
    assert s.depth_gt.shape == (h, CS_SIZE[0]) and s.semantic.shape == (h, CS_SIZE[0])
    bf = CS_CAMERA["baseline"] * CS_CAMERA["fx"]
    assert s.depth_gt[0, 0] == 0 and s.depth_gt[0, 40] == 0  # p = 0 and p = 1: no ground truth
    assert s.depth_gt[5, 60] == pytest.approx(bf / 1.0) and s.depth_gt[5, 100] == pytest.approx(bf / 10.0)
    np.testing.assert_array_equal(s.semantic, cityscapes_labels()[:h])
    np.testing.assert_allclose(s.K, [[CS_CAMERA["fx"], 0, CS_CAMERA["u0"]], [0, CS_CAMERA["fy"], CS_CAMERA["v0"]],
                                     [0, 0, 1]])
    assert s.name == "val lindau 000003 000019" and s.motion_labels is None


def test_object_and_background_masks():
    labels = np.array([[7, 24, 25, 26], [27, 28, 29, 30], [31, 32, 33, 11], [23, 34, 0, 26]], np.uint8)
    objects, background = object_background_masks(labels)  # the authors' code: 24-32, bicycle out
    expect = np.array([[0, 1, 1, 1], [1, 1, 1, 1], [1, 1, 0, 0], [0, 0, 0, 1]], bool)
    np.testing.assert_array_equal(objects, expect)
    np.testing.assert_array_equal(background, ~expect)
    objects_text, _ = object_background_masks(labels, objects_from="text")  # the paper: 24-33
    expect[2, 2] = True
    np.testing.assert_array_equal(objects_text, expect)
    with pytest.raises(ValueError, match="objects_from"):
        object_background_masks(labels, objects_from="paper")
    valid = np.zeros_like(expect)
    valid[0] = True
    objects, background = object_background_masks(labels, valid)
    assert objects.sum() == 3 and background.sum() == 1


def test_label_png_of_the_wrong_size_is_named(world):
    path = world / "cityscapes" / "gtFine" / "val" / "lindau" / "lindau_000003_000019_gtFine_labelIds.png"
    cv2.imwrite(str(path), np.zeros((10, 20), np.uint8))
    with pytest.raises(DataError, match=r"lindau_000003_000019_gtFine_labelIds.png: label map \(cropped\) "
                                        r"is 20x8, the image is 128x48"):
        list(eval_samples(cfg_for(world), "cityscapes"))


def test_camera_file_with_a_missing_key_is_named(world):
    path = world / "cityscapes" / "camera" / "train" / CITY / f"{CITY}_000000_000019_camera.json"
    data = json.loads(path.read_text())
    del data["intrinsic"]["fy"]
    path.write_text(json.dumps(data))
    with pytest.raises(DataError, match=r"aachen_000000_000019_camera.json: key 'intrinsic.fy' is missing"):
        build_dataset(cfg_for(world), "train")[0]
    path.write_text("{not json")
    with pytest.raises(DataError, match="camera.json: not valid JSON"):
        read_camera_json(path)


def test_missing_neighbour_names_the_line(world):
    write_lines(world / "splits" / "cityscapes" / "train_files.txt", [f"train {CITY} 000000 000001"])
    with pytest.raises(DataError, match=r"train_files.txt:1 \('train aachen 000000 000001'\): "
                                        r"neighbour -2 is missing: .*leftImg8bit_sequence/train/aachen/"):
        build_dataset(cfg_for(world), "train")


def test_the_authors_line_format_is_read_too(world):
    write_lines(world / "splits" / "cityscapes" / "train_files.txt", [f"train/{CITY} 000000000010 l"])
    item = build_dataset(cfg_for(world), "train", augment=False)[0]
    assert [round(float(c[0].float().mean()) / 10) for c in item["color"][0]] == [10, 8, 12]


def test_split_lines_from_the_folder_follow_the_paper(world):
    lines = cityscapes_split_lines(world / "cityscapes")
    assert lines["train"] == [f"train {CITY} 000000 {f:06d}" for f in range(3, 27)]  # 24 of 30
    assert lines["val"] == ["test berlin 000000 000119"]  # the official test set validates
    assert lines["test"] == ["val lindau 000003 000019"]  # the official val set tests


def test_split_lines_command(world, capsys):
    from dipe.cli import main

    rc = main(["data", "splits", "--from-cityscapes", "--profile", "smoke", "--set", f"data.root={world}"])
    assert rc == 0
    written = (world / "splits" / "cityscapes" / "train_files.txt").read_text().splitlines()
    assert len(written) == 24 and written[0] == f"train {CITY} 000000 000003"


def test_nominal_intrinsics_outside_cityscapes_is_a_config_error(tmp_path):
    from dipe.config import ConfigError
    with pytest.raises(ConfigError, match=r"intrinsics = 'nominal'.*kitti_eigen_zhou"):
        make_cfg(tmp_path, "method.intrinsics=nominal", variant="dipe")
