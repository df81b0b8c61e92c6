"""The readers on the synthetic smoke world (``python -m dipe synth --profile smoke``): every
dataset, split and protocol reads through the same code as the real data, and the velodyne ground
truth projected by ``dipe.data`` agrees with the renderer's own depth."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dipe.config import load_config

REPO = Path(__file__).resolve().parents[1]
PARAMS = REPO / "params.yaml"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def world(tmp_path_factory) -> Path:
    """The smoke world with the renderer's truth, generated once for this module into its own
    folder: the truth changes the world's settings hash, so generating it into the profile's
    data.root would make the next test that wants the plain smoke world regenerate it (and, were
    tests run in parallel, regenerate it under the feet of a test that reads it)."""
    root = tmp_path_factory.mktemp("smoke_world_with_truth")
    subprocess.run([sys.executable, "-m", "dipe", "synth", "--params", str(PARAMS), "--profile", "smoke",
                    "--set", f"data.root={root}", "--set", "synthetic.truth=true", "--quiet"], cwd=REPO,
                   check=True, stdout=subprocess.DEVNULL)
    return root


def cfg(world: Path, variant: str = "dipe"):
    return load_config(variant, "smoke", [f"data.root={world}"], params_path=PARAMS)


@pytest.mark.parametrize("variant,frames", [("dipe", 3), ("odom_dipe_5", 5), ("cs_dipe", 3),
                                            ("benchmark_dipe", 3), ("monodepth2_s", 1), ("dorn", 1)])
def test_every_training_dataset_builds_and_reads(world, variant, frames):
    from dipe.data import build_dataset

    c = cfg(world, variant)
    for split in ("train", "val"):
        dataset = build_dataset(c, split)
        item = dataset[len(dataset) - 1]
        h, w = c.train.height, c.train.width
        assert item["color_aug"].shape == (frames, 3, h, w)
        assert [x.shape[-2:] for x in item["color"]] == [(h >> r, w >> r) for r in range(c.method.num_scales)]
        K = item["K"].numpy()
        assert 0 < K[0, 2] < w and 0 < K[1, 2] < h and K[0, 0] > 0 and K[1, 1] > 0
        if c.method.supervision == "stereo":
            assert abs(item["stereo_T"][0, 3].item()) > 0.1
        if c.method.supervision == "depth":
            assert (item["depth_target"] > 0).any()


def test_eval_samples_and_the_velodyne_ground_truth(world):
    from dipe.data import eval_samples
    from dipe.data.kitti import depth_from_velodyne

    c = cfg(world)
    eigen = list(eval_samples(c, "eigen"))
    assert eigen and all(s.motion_labels is not None and s.motion_labels.shape == s.image.shape[:2] for s in eigen)
    assert max(int(s.motion_labels.max()) for s in eigen) <= 5
    assert all((s.depth_gt > 0).any() for s in eigen)
    for protocol in ("benchmark", "cityscapes"):
        samples = list(eval_samples(c, protocol))
        assert samples and all(s.depth_gt.shape == s.image.shape[:2] and (s.depth_gt > 0).any() for s in samples)
    cs = samples[0]
    assert cs.semantic is not None and cs.semantic.shape == cs.image.shape[:2]

    # the projection chain against the renderer's depth (camera z at 0-based pixel centres)
    truth_dir = world / "truth" / "kitti_raw"
    folder, frame, _ = eigen[0].name.split()
    truth_file = truth_dir / f"{folder.split('/')[1]}.npz"
    assert truth_file.is_file(), f"{truth_file}: the smoke world was generated without its truth"
    with np.load(truth_file) as npz:
        truth = npz["depth"][int(frame)]
    raw = c.data_path("kitti_raw")
    gt = depth_from_velodyne(raw / folder.split("/")[0], raw / folder / "velodyne_points" / "data" / f"{frame}.bin",
                             velodyne_depth=False, devkit_offset=False)
    both = (gt > 0) & (truth > 0) & (truth < 80)
    assert both.sum() > 100
    assert np.median(gt[both] / truth[both]) == pytest.approx(1.0, abs=0.01)


def test_odometry_snippets(world):
    from dipe.data import odometry_snippets

    c = cfg(world)
    frames = c.synthetic.odometry.frames_per_sequence
    for sequence in (9, 10):
        snippets = list(odometry_snippets(c, sequence, 5))
        assert len(snippets) == frames - 5  # the authors' range(N - 5)
        np.testing.assert_allclose(snippets[0].poses[:, 3], np.tile([0, 0, 0, 1], (5, 1)))


def test_the_stereo_partner_warps_onto_the_target_at_the_true_depth(world):
    """Closed-form check of the stereo path end to end: the partner image, warped into the target
    through ``stereo_T`` (Monodepth2's 0.1 baseline) at the velodyne depth / 5.4 (the convention's
    scale), matches the target far better than unwarped, and better than with the transform's
    sign flipped."""
    import torch

    from dipe.data.datasets import build_dataset
    from dipe.evaluate.eigen import STEREO_SCALE_FACTOR
    from dipe.geometry import backproject, project, sample

    dataset = build_dataset(cfg(world, "monodepth2_s"), "train", augment=False, with_depth=True)
    errors = {"true": [], "flipped": [], "unwarped": []}
    for index in range(len(dataset)):
        item = dataset[index]
        target = item["color"][0][0].float()[None] / 255
        partner = item["stereo_color"][0].float()[None] / 255
        height, width = target.shape[-2:]
        gt = torch.nn.functional.interpolate(item["depth_gt"][None], (height, width), mode="nearest")
        valid = (gt > 0)[:, 0]
        depth = torch.where(gt > 0, gt / STEREO_SCALE_FACTOR, torch.ones_like(gt))
        K = item["K"][None]
        for name, sign in (("true", 1.0), ("flipped", -1.0)):
            T = item["stereo_T"][None].clone()
            T[:, 0, 3] *= sign
            warped = sample(partner, project(backproject(depth, torch.inverse(K)), K, T, height, width).grid)
            errors[name].append((warped - target).abs().mean(1)[valid])
        errors["unwarped"].append((partner - target).abs().mean(1)[valid])
    mean = {name: torch.cat(values).mean().item() for name, values in errors.items()}
    assert mean["true"] < 0.5 * mean["unwarped"], mean
    assert mean["true"] < 0.5 * mean["flipped"], mean
