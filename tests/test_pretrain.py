"""The pretraining stage (dipe.pretrain): label mapping and scores against hand-computed values,
the dataset on a hand-made drive, and the stage end to end: it trains (the loss falls), writes an
atomic encoder file that loads with weights_only=True, and the file initialises the depth and pose
encoders that training builds."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from dipe.config import ConfigError, load_config
from dipe.data.errors import DataError
from dipe.pretrain import IGNORE, SegmentationFrames, to_train_ids
from dipe.pretrain.run import pretrain, pretrain_paths, segmentation_scores
from tests.data_fixtures import DATE, DRIVE, NET_H, NET_W, KITTI_SIZE, REPO, kitti_world, make_cfg

PARAMS = REPO / "params.yaml"


def test_train_ids_follow_the_cityscapes_table():
    ids = np.array([[7, 8, 23, 26], [33, 0, 1, 255]], dtype=np.uint8)
    # road 0, sidewalk 1, sky 10, car 13, bicycle 18; unlabeled / ego vehicle / 255 ignored
    assert to_train_ids(ids).tolist() == [[0, 1, 10, 13], [18, IGNORE, IGNORE, IGNORE]]
    with pytest.raises(ValueError, match="uint8"):
        to_train_ids(ids.astype(np.int32))


def test_segmentation_scores_by_hand():
    confusion = np.zeros((19, 19), dtype=np.int64)
    confusion[0, 0], confusion[0, 1], confusion[1, 1], confusion[2, 0] = 6, 2, 2, 2
    accuracy, miou = segmentation_scores(confusion)
    assert accuracy == pytest.approx(8 / 12)
    # IoU road = 6 / (6+2+2) = 0.6, sidewalk = 2 / (2+2) = 0.5, building = 0 / 2 = 0
    assert miou == pytest.approx((0.6 + 0.5 + 0.0) / 3)


def _write_truth(root: Path, frames: int = 6) -> np.ndarray:
    w, h = KITTI_SIZE
    semantic = np.full((frames, h, w), 23, dtype=np.uint8)  # sky
    semantic[:, h // 2:, :] = 7  # road below the middle
    semantic[:, :, : w // 4] = 0  # unlabeled left quarter
    for f in range(frames):
        semantic[f, 0, 0] = f  # nothing but a marker; row 0 is outside the resized check
    path = root / "truth" / "kitti_raw" / f"{DRIVE}.npz"
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, semantic=semantic)
    return semantic


def test_dataset_reads_distinct_left_frames_and_mapped_labels(tmp_path):
    kitti_world(tmp_path)  # train lines: frame 1 l, 2 r, 3 l
    _write_truth(tmp_path)
    data = SegmentationFrames(make_cfg(tmp_path), "train")
    assert data.items == [(f"{DATE}/{DRIVE}", 1), (f"{DATE}/{DRIVE}", 2), (f"{DATE}/{DRIVE}", 3)]
    image, target = data[1]
    assert image.shape == (3, NET_H, NET_W) and target.shape == (NET_H, NET_W)
    assert target.dtype == torch.int64
    # left camera (red = 10 x frame, no +100 of the right camera) for the 'r' line of frame 2
    assert image[0].mean().item() * 255 == pytest.approx(20, abs=1.5)
    assert set(target[NET_H // 4, NET_W // 2:].tolist()) == {10}  # sky
    assert set(target[3 * NET_H // 4, NET_W // 2:].tolist()) == {0}  # road
    assert set(target[NET_H // 2 + 2:, :NET_W // 4 - 1].flatten().tolist()) == {IGNORE}


def test_dataset_names_a_missing_truth_file(tmp_path):
    kitti_world(tmp_path)
    data = SegmentationFrames(make_cfg(tmp_path), "train")
    with pytest.raises(DataError, match=f"{DRIVE}.npz"):
        data[0]


def test_pretrain_config_is_validated():
    with pytest.raises(ConfigError, match="pretrain.steps"):
        load_config("dipe", "smoke", ["pretrain.steps=0"], params_path=PARAMS)
    with pytest.raises(ConfigError, match="stepz"):
        load_config("dipe", "smoke", ["pretrain.stepz=3"], params_path=PARAMS)


@pytest.mark.slow
def test_pretrain_trains_writes_an_encoder_and_decoder_levels_that_the_nets_load(tmp_path):
    kitti_world(tmp_path, frames=6)
    _write_truth(tmp_path)
    runs = f"paths.runs={tmp_path / 'runs'}"
    cfg = make_cfg(tmp_path, runs, "pretrain.steps=16", "pretrain.batch_size=3", "pretrain.log_every=4",
                   "pretrain.learning_rate=1e-3")
    result = pretrain(cfg, progress=False)
    # the same two classes everywhere: the cross-entropy must fall well below its start
    assert result.losses[-1] < 0.5 * result.losses[0]
    assert result.pixel_accuracy > 0.9
    paths = pretrain_paths(cfg)
    state = torch.load(paths["encoder"], weights_only=True)
    assert "conv1.weight" in state and "layer4.1.bn2.running_var" in state
    assert result.decoder is None and not paths["decoder"].exists()  # the skip head: no decoder
    assert not list(paths["dir"].glob("*.tmp*"))  # written through a temporary name
    assert json.loads(paths["metrics"].read_text())["steps"] == 16

    from dipe.nets import build_models

    models = build_models(cfg.method, weights=str(paths["encoder"]))
    depth_state = models.depth.encoder.state_dict()
    for key, value in state.items():
        assert torch.equal(depth_state[key], value), key
    pose_conv1 = models.pose.encoder.conv1.weight
    assert torch.allclose(pose_conv1, state["conv1.weight"].repeat(1, 2, 1, 1) / 2)

    # the decoder head also writes the U-Net's levels, which start the depth decoder
    decoder_cfg = make_cfg(tmp_path, runs, "pretrain.steps=8", "pretrain.batch_size=3",
                           "pretrain.log_every=4", "pretrain.head=decoder",
                           "train.height=64", "train.width=128")  # reflection pads need 2x4 at 1/32
    result = pretrain(decoder_cfg, progress=False)
    assert result.losses[-1] < 0.5 * result.losses[0]
    assert result.decoder == str(paths["decoder"])
    stages = torch.load(paths["decoder"], weights_only=True)
    assert "stages.0.fuse.conv.weight" in stages and not any(k.startswith("heads.") for k in stages)
    models = build_models(cfg.method, weights=str(paths["encoder"]), decoder_weights=str(paths["decoder"]))
    decoder_state = models.depth.decoder.state_dict()
    for key, value in stages.items():
        assert torch.equal(decoder_state[key], value), key
    # a later skip-head pretraining into the same folder leaves no stale decoder behind
    pretrain(make_cfg(tmp_path, runs, "pretrain.steps=1", "pretrain.batch_size=2"), progress=False)
    assert not paths["decoder"].exists()


def test_cli_refuses_decoder_weights_that_a_skip_head_pretraining_would_not_write(tmp_path, capsys):
    from dipe.cli import main as cli_main

    runs = tmp_path / "runs"
    assert cli_main(["pretrain", "--params", str(PARAMS), "--profile", "smoke", "--set",
                     f"paths.runs={runs}", "--set", f"train.decoder_weights={runs}/smoke/pretrain/decoder.pt",
                     "--set", "pretrain.head=skip"]) != 0
    err = capsys.readouterr().err
    assert "train.decoder_weights" in err and "pretrain.head = 'skip'" in err, err
    assert not (runs / "smoke" / "pretrain").exists()


def test_cli_skips_a_profile_that_does_not_start_from_the_pretrained_file(tmp_path, capsys):
    from dipe.cli import main as cli_main

    runs = tmp_path / "runs"
    assert cli_main(["pretrain", "--params", str(PARAMS), "--profile", "smoke", "--set",
                     f"paths.runs={runs}", "--set", "train.weights=scratch"]) == 0
    assert "nothing to pretrain" in capsys.readouterr().out
    metrics = json.loads((runs / "smoke" / "pretrain" / "metrics.json").read_text())
    assert metrics == {"skipped": True, "train_weights": "scratch"}
    assert not (runs / "smoke" / "pretrain" / "encoder.pt").exists()
