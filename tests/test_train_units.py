"""Unit tests of the trainer's parts (dipe.train), and of its loop on small stand-in networks and
data defined here (the end-to-end tests on the real modules are in test_train_e2e.py)."""

from __future__ import annotations

import dataclasses
import json
import random
from pathlib import Path

import numpy as np
import pytest
import torch
from torch import nn

import dipe.train.loop as loop
from dipe.config import TrainConfig, load_config, to_dict
from dipe.io import load_checkpoint
from dipe.train import NonFiniteLossError, RunConflictError, train
from dipe.train.guards import first_non_finite
from dipe.train.logger import truncate_curves
from dipe.train.sampling import epoch_indices, validation_indices
from dipe.config import ConfigError
from dipe.optim import adam
from dipe.train.schedule import (learning_rate, per_rank_batch, snapshot_epochs, step_learning_rate,
                                 steps_per_epoch)
from dipe.train.state import capture_rng, config_differences, restore_rng, run_identity
from dipe.train.tasks import TrainingModule
from dipe.train.validate import collate, image_depth_errors

REPO = Path(__file__).resolve().parents[1]


# ------------------------------------------------------------------------------ schedule
def test_adam_is_fused_on_the_cpu_and_takes_adams_first_step():
    """Adam's first step from zero moments is lr * g / (|g| + eps) (bias-corrected m = g, v = g^2),
    whatever form computes it; the trainer's optimiser is the fused form on the CPU, and later steps
    agree with PyTorch's per-parameter loop to float rounding."""
    torch.manual_seed(0)
    start = [torch.randn(5, 3), torch.randn(7)]
    fused = [nn.Parameter(t.clone()) for t in start]
    looped = [nn.Parameter(t.clone()) for t in start]
    optimiser, reference = adam(fused, lr=0.01), torch.optim.Adam(looped, lr=0.01, foreach=False)
    assert optimiser.param_groups[0]["fused"] is True
    assert reference.param_groups[0]["fused"] is None
    grads = [[torch.randn_like(t) for t in start] for _ in range(20)]
    for k, step_grads in enumerate(grads):
        for p, q, g in zip(fused, looped, step_grads):
            p.grad, q.grad = g.clone(), g.clone()
        optimiser.step()
        reference.step()
        if k == 0:
            for p, t, g in zip(fused, start, step_grads):
                torch.testing.assert_close(p.detach(), t - 0.01 * g / (g.abs() + 1e-8))
    for p, q in zip(fused, looped):
        torch.testing.assert_close(p.detach(), q.detach(), rtol=1e-6, atol=1e-6)


def test_learning_rate_is_the_papers_multistep_schedule():
    paper = TrainConfig(epochs=20, learning_rate=1e-4, lr_milestones=[15, 18], lr_gamma=0.2)
    rates = [learning_rate(paper, e) for e in range(20)]
    assert rates[:15] == [1e-4] * 15  # epochs 1..15
    assert rates[15:18] == pytest.approx([2e-5] * 3)  # after epoch 15: / 5
    assert rates[18:] == pytest.approx([4e-6] * 2)  # after epoch 18: / 25
    with pytest.raises(ValueError, match="epoch"):
        learning_rate(paper, -1)


def test_step_learning_rate_ramps_linearly_then_follows_the_epochs():
    cfg = TrainConfig(epochs=3, learning_rate=1e-3, lr_milestones=[2], lr_gamma=0.2, lr_warmup_steps=4)
    ramp = [step_learning_rate(cfg, 0, k) for k in range(6)]
    assert ramp == pytest.approx([2.5e-4, 5e-4, 7.5e-4, 1e-3, 1e-3, 1e-3])
    assert step_learning_rate(cfg, 2, 50) == pytest.approx(2e-4)  # the milestone still applies
    assert step_learning_rate(cfg, 2, 1) == pytest.approx(2e-4 * 2 / 4)  # warm-up scales any epoch
    none = dataclasses.replace(cfg, lr_warmup_steps=0)
    assert [step_learning_rate(none, 0, k) for k in range(3)] == [1e-3] * 3  # the authors' code
    with pytest.raises(ValueError, match="step"):
        step_learning_rate(cfg, 0, -1)


def test_steps_per_epoch_one_pass_or_fixed():
    assert steps_per_epoch(TrainConfig(), 39810, 16) == 2488  # the paper's split, batch 16
    assert steps_per_epoch(TrainConfig(), 100, 8, world_size=2) == 6  # 50 per rank, 6 batches
    assert steps_per_epoch(TrainConfig(steps_per_epoch=60), 5, 8) == 60  # cycles the split
    with pytest.raises(ValueError, match="fewer than one batch"):
        steps_per_epoch(TrainConfig(), 7, 8)
    with pytest.raises(ValueError, match="empty"):
        steps_per_epoch(TrainConfig(), 0, 8)


def test_monodepth2_rows_step_at_epoch_15_of_20_scaled_to_every_profile():
    """Monodepth2's schedule (lr x0.1 after epoch 15 of 20) is data: lr_milestone_fractions
    [0.75] in the variants' train block, floor(0.75 * epochs) on each profile."""
    for variant in ("monodepth2_m", "monodepth2_s", "benchmark_monodepth2", "cs_monodepth2"):
        expected = {"paper": [15], "mini": [4], "smoke": [1]}  # 20, 6 and 2 epochs
        for profile, milestones in expected.items():
            cfg = load_config(variant, profile, (), REPO / "params.yaml")
            assert cfg.train.lr_milestones == milestones and cfg.train.lr_gamma == 0.1, (variant, profile)
    paper = load_config("monodepth2_m", "paper", (), REPO / "params.yaml").train
    rates = [learning_rate(paper, e) for e in range(20)]
    assert rates[:15] == [1e-4] * 15 and rates[15:] == pytest.approx([1e-5] * 5)
    dipe = load_config("dipe", "paper", (), REPO / "params.yaml").train
    assert dipe.lr_milestones == [15, 18] and dipe.lr_gamma == 0.2  # the DiPE authors' own
    with pytest.raises(ConfigError, match="lr_milestone_fractions"):
        load_config("dipe", "smoke", ["train.lr_milestone_fractions=[0.9, 0.5]"], REPO / "params.yaml")


def test_evaluation_uses_the_last_checkpoint_by_default():
    assert load_config("dipe", "mini", (), REPO / "params.yaml").evaluate.checkpoint == "last"


def test_the_configured_batch_is_the_global_batch_under_torchrun():
    assert per_rank_batch(16, 1) == 16
    assert per_rank_batch(16, 4) == 4 and per_rank_batch(12, 2) == 6
    with pytest.raises(ConfigError, match="batch of 16 .* among 3 ranks"):
        per_rank_batch(16, 3)


def test_snapshot_epochs_scale_the_papers_epoch_2_of_20():
    assert snapshot_epochs(TrainConfig(epochs=20)) == [0, 2, 20]
    assert snapshot_epochs(TrainConfig(epochs=40)) == [0, 4, 40]
    assert snapshot_epochs(TrainConfig(epochs=4)) == [0, 1, 4]  # at least one epoch in
    assert snapshot_epochs(TrainConfig(epochs=1)) == [0, 1]


# ------------------------------------------------------------------------------ sampling
def test_epoch_shards_are_disjoint_and_make_up_the_global_order():
    n, world, per_rank = 23, 3, 5
    shards = [epoch_indices(n, seed=7, epoch=2, rank=r, world_size=world, per_rank=per_rank)
              for r in range(world)]
    single = epoch_indices(n, seed=7, epoch=2, rank=0, world_size=1, per_rank=world * per_rank)
    assert all(len(s) == per_rank for s in shards)
    interleaved = [shards[i % world][i // world] for i in range(world * per_rank)]
    assert interleaved == single  # rank r takes every world-th entry of the one global order
    assert len(set(single)) == len(single)  # one pass: no sample twice
    assert epoch_indices(n, 7, 2, 0, 1, 15) == single  # a pure function of (seed, epoch)
    assert epoch_indices(n, 7, 3, 0, 1, 15) != single
    assert epoch_indices(n, 8, 2, 0, 1, 15) != single


def test_epoch_order_cycles_whole_permutations_when_more_steps_than_samples():
    order = epoch_indices(5, seed=0, epoch=0, rank=0, world_size=1, per_rank=12)
    assert sorted(order[:5]) == list(range(5)) and sorted(order[5:10]) == list(range(5))
    assert len(order) == 12
    with pytest.raises(ValueError, match="rank"):
        epoch_indices(5, 0, 0, rank=2, world_size=2, per_rank=1)


def test_validation_subset_is_every_tenth_sample_capped():
    subset = validation_indices(4424, 0.1, None)
    assert len(subset) == 442 and subset[0] == 0
    assert set(np.diff(subset)) <= {10, 11}  # evenly spread, about every tenth
    assert validation_indices(4424, 0.1, 40) == [i * 4424 // 40 for i in range(40)]
    assert validation_indices(3, 0.1, None) == [0]  # at least one
    with pytest.raises(ValueError):
        validation_indices(0, 0.1, None)


# ------------------------------------------------------------------------------ state
def test_rng_states_survive_a_weights_only_checkpoint(tmp_path):
    torch.manual_seed(3), np.random.seed(3), random.seed(3)
    torch.rand(5), np.random.rand(5), random.random()
    state = capture_rng()
    expected = (torch.rand(4), np.random.rand(4), [random.random() for _ in range(4)],
                np.random.randn(3))
    torch.save({"rng": state}, tmp_path / "c.pt")
    loaded = load_checkpoint(tmp_path / "c.pt")["rng"]  # weights_only=True
    torch.manual_seed(99), np.random.seed(99), random.seed(99)
    restore_rng(loaded)
    got = (torch.rand(4), np.random.rand(4), [random.random() for _ in range(4)], np.random.randn(3))
    assert torch.equal(got[0], expected[0])
    assert np.array_equal(got[1], expected[1]) and got[2] == expected[2]
    assert np.array_equal(got[3], expected[3])


def test_run_identity_ignores_logging_and_names_real_differences():
    a = load_config("dipe", "smoke", params_path=REPO / "params.yaml")
    b = load_config("dipe", "smoke", ["train.log_every=7", "data.num_workers=2"], REPO / "params.yaml")
    c = load_config("dipe", "smoke", ["train.epochs=3", "method.scale_factor=0.5"], REPO / "params.yaml")
    assert config_differences(run_identity(a), run_identity(b)) == []
    assert config_differences(run_identity(a), run_identity(c)) == [
        "method.scale_factor: 0.25 -> 0.5", "train.epochs: 2 -> 3"]
    assert run_identity(to_dict(a)) == run_identity(a)  # from a stored plain dict too


# ------------------------------------------------------------------------------ guards, logs
def test_first_non_finite_names_the_term():
    terms = {"photometric/0": torch.tensor(0.3), "smoothness/0": torch.tensor(float("inf"))}
    assert first_non_finite(torch.tensor(float("inf")), terms) == ("smoothness/0", float("inf"))
    assert first_non_finite(torch.tensor(0.5), {"a": torch.tensor(0.1)}) is None
    name, value = first_non_finite(torch.tensor(float("nan")), {"a": torch.tensor(0.1)})
    assert name == "loss" and value != value


def test_truncate_curves_cuts_points_after_the_checkpoint(tmp_path):
    curve = tmp_path / "plots" / "metrics" / "train" / "loss.tsv"
    curve.parent.mkdir(parents=True)
    curve.write_text("step\tloss\n1\t0.9\n2\t0.8\n3\t0.7\n4\t0.6\n")
    (tmp_path / "metrics.json").write_text(json.dumps({"train": {"loss": 0.6}, "step": 4}))
    truncate_curves(tmp_path, 2)
    assert curve.read_text() == "step\tloss\n1\t0.9\n2\t0.8\n"
    assert json.loads((tmp_path / "metrics.json").read_text())["step"] == 2


# ------------------------------------------------------------------------------ validation
def test_image_depth_errors_median_scaling_and_range():
    gt = torch.zeros(1, 4, 6)
    gt[0, :2] = 10.0
    gt[0, 2, :3] = 100.0  # beyond 80 m: ignored
    pred = torch.full((1, 2, 3), 5.0)  # half the depth everywhere, half the resolution
    scaled = image_depth_errors(gt, pred, median_scaling=True, crop=False)
    assert scaled["abs_rel"] == pytest.approx(0.0) and scaled["a1"] == 1.0
    raw = image_depth_errors(gt, pred, median_scaling=False, crop=False)
    assert raw["abs_rel"] == pytest.approx(0.5)  # |10 - 5| / 10
    assert raw["rmse"] == pytest.approx(5.0)
    assert raw["sq_rel"] == pytest.approx(2.5)  # 25 / 10
    assert raw["rmse_log"] == pytest.approx(np.log(2))
    assert raw["a1"] == 0.0 and raw["a3"] == 0.0  # ratio 2 > 1.25^3
    assert image_depth_errors(torch.zeros(1, 4, 6), pred, True, crop=False) is None


def test_stereo_validation_applies_monodepth2s_depth_factor():
    """A Monodepth2-convention stereo model (baseline 0.1) predicts depth / 5.4: validation scales
    it by 5.4 before comparing, unscaled (no median scaling), as the evaluation does."""
    gt = torch.full((1, 4, 6), 10.8)
    pred = torch.full((1, 4, 6), 2.0)  # 10.8 / 5.4
    assert image_depth_errors(gt, pred, False, crop=False, depth_scale=5.4)["abs_rel"] == pytest.approx(0.0, abs=1e-6)
    assert image_depth_errors(gt, pred, False, crop=False)["abs_rel"] == pytest.approx(1 - 2.0 / 10.8)


def test_image_depth_errors_follow_the_evaluators_eigen_rules():
    """On 100x100: the Garg/Eigen crop keeps rows 40:99 and columns 3:96 (int(0.40810811 * 100)
    ...); the range is open at 80 m (the evaluator's ``gt < max_depth``); the prediction is
    resized through its disparity."""
    gt = torch.full((1, 100, 100), 10.0)
    gt[0, :40] = 20.0  # above the crop: ignored
    gt[0, 50, 50] = 80.0  # at max_depth: excluded (open interval)
    pred = torch.full((1, 50, 50), 10.0)
    pred[0, :19] = 1.0  # affects rows 0..38 after resizing: outside the crop
    errors = image_depth_errors(gt, pred, median_scaling=False)  # crop by default
    assert errors["abs_rel"] == pytest.approx(0.0, abs=1e-6)
    uncropped = image_depth_errors(gt, pred, median_scaling=False, crop=False)
    assert uncropped["abs_rel"] > 0.1
    # through disparity: 1/mean(1/d) between the two halves of a 2-pixel prediction
    two = torch.tensor([[[2.0, 4.0]]])
    from dipe.evaluate.eigen import resize_prediction
    assert image_depth_errors(torch.full((1, 1, 3), 8 / 3), two, False, crop=False)["abs_rel"] == \
        pytest.approx(np.mean(np.abs(resize_prediction(np.array([[2.0, 4.0]]), (1, 3)) - 8 / 3)
                              / (8 / 3)), rel=1e-6)


def test_collate_keeps_differently_sized_ground_truth_as_a_list():
    items = [{"x": torch.ones(2), "depth_gt": torch.zeros(1, 4, 5), "index": 0},
             {"x": torch.ones(2), "depth_gt": torch.zeros(1, 6, 5), "index": 1}]
    batch = collate(items)
    assert batch["x"].shape == (2, 2) and batch["index"].tolist() == [0, 1]
    assert isinstance(batch["depth_gt"], list) and batch["depth_gt"][1].shape == (1, 6, 5)


# ------------------------------------------------------------------------------ the loop, on stand-ins
@dataclasses.dataclass
class _Output:
    loss: torch.Tensor
    terms: dict
    mask_fraction: dict
    errors: torch.Tensor
    bounds: torch.Tensor
    mu: torch.Tensor
    sigma: torch.Tensor


class _TinyDepth(nn.Module):
    def __init__(self):
        super().__init__()
        self.conv = nn.Conv2d(3, 1, 3, padding=1)

    def forward(self, image):
        return torch.sigmoid(self.conv(image))

    def predict_depth(self, image):
        return 1.0 / (0.01 + self.forward(image))


class _StandInTask(TrainingModule):
    """Regresses the disparity onto the image's mean colour: a loss with a gradient, an "error
    map" per source and outlier statistics, from a one-layer network."""

    def forward(self, batch, outlier_enabled=True):
        image = batch["color_aug"][:, 0]
        disparity = self.depth(image)
        error = (disparity - image.mean(1, keepdim=True)) ** 2  # (B,1,H,W)
        noise = torch.rand(()) * 1e-6  # draws from the global RNG, like the identity tie-breaker
        loss = error.mean() + noise
        mu, sigma = error.detach().mean((1, 2, 3)), error.detach().std((1, 2, 3))
        return _Output(loss=loss, terms={"fit": error.mean().detach()},
                       mask_fraction={"final": torch.tensor(1.0 if outlier_enabled else 0.5)},
                       errors=error.detach(), bounds=torch.stack([mu - sigma, mu + 0.5 * sigma], 1),
                       mu=mu, sigma=sigma)


class _StandInData(torch.utils.data.Dataset):
    def __init__(self, n, augment):
        self.n, self.augment = n, augment

    def __len__(self):
        return self.n

    def __getitem__(self, i):
        g = torch.Generator().manual_seed(i)
        image = torch.rand(1, 3, 8, 8, generator=g)
        if self.augment:  # jitter from the global RNG, restored on resume
            image = (image * (0.8 + 0.4 * torch.rand(()))).clamp(0, 1)
        image = (image * 255).round().to(torch.uint8)  # images cross the worker boundary as uint8
        return {"color": [image], "color_aug": image, "K": torch.eye(4),
                "depth_gt": torch.rand(1, 8 + i % 2, 8, generator=g) * 50 + 1, "index": i}


@pytest.fixture
def stand_ins(monkeypatch, tmp_path):
    monkeypatch.setattr(loop, "_training_module",
                        lambda method, weights, decoder_weights=None, **_: _StandInTask(method, _TinyDepth(), None, None))
    monkeypatch.setattr(loop, "_datasets", lambda cfg: (_StandInData(10, True), _StandInData(6, False)))

    def config(runs: str = "runs", *extra: str):
        return load_config("dipe", "smoke", ["train.epochs=3", "train.steps_per_epoch=3",
                                             "train.batch_size=2", "train.lr_milestones=[2]",
                                             "train.learning_rate=0.01", "train.outlier_warmup_steps=4",
                                             f"paths.runs={tmp_path / runs}", *extra],
                           REPO / "params.yaml")
    return config


def _weights(run_dir):
    return load_checkpoint(Path(run_dir) / "checkpoints" / "last.pt")


def test_stand_in_run_writes_checkpoints_curves_snapshots_and_is_not_retrained(stand_ins):
    cfg = stand_ins()
    result = train(cfg)
    run = cfg.run_dir
    assert result.steps == 9 and not result.skipped and result.initial_val
    ckpt = _weights(run)
    assert ckpt["epoch"] == 3 and ckpt["step"] == 9 and "pose" not in ckpt
    assert ckpt["scheduler"]["lr"] == pytest.approx(0.002)  # after the milestone
    assert set(ckpt["val"]) == {"abs_rel", "sq_rel", "rmse", "rmse_log", "a1", "a2", "a3"}
    best = load_checkpoint(run / "checkpoints" / "best.pt")
    assert best["epoch"] == result.best_epoch and best["val"] == result.best_val  # not overwritten
    curves = run / "dvclive" / "plots" / "metrics"
    lr_rows = (curves / "train" / "lr.tsv").read_text().splitlines()[1:]
    assert [float(r.split("\t")[1]) for r in lr_rows] == pytest.approx([0.01] * 6 + [0.002] * 3)
    val_steps = [int(r.split("\t")[0]) for r in (curves / "val" / "abs_rel.tsv").read_text().splitlines()[1:]]
    assert val_steps == [0, 3, 6, 9]  # before training, then after each epoch
    switch = [r.split("\t") for r in (curves / "train" / "outlier_enabled.tsv").read_text().splitlines()[1:]]
    assert [float(v) for _, v in switch] == [0.0] * 4 + [1.0] * 5  # on from step 5 (warm-up 4)
    summary = json.loads((run / "dvclive" / "metrics.json").read_text())
    assert summary["step"] == 9 and "abs_rel" in summary["val"]
    assert sorted(p.name for p in (run / "snapshots").iterdir()) == [
        "pe_epoch000.npz", "pe_epoch001.npz", "pe_epoch003.npz"]
    with np.load(run / "snapshots" / "pe_epoch000.npz") as snap:
        assert snap["errors"].shape == (1, 8, 8)
        assert snap["bounds"] == pytest.approx([snap["mu"] - snap["sigma"], snap["mu"] + 0.5 * snap["sigma"]])
    done = json.loads((run / "done.json").read_text())
    assert done["steps"] == 9 and done["config"]["variant"] == "dipe"

    mtime = (run / "checkpoints" / "last.pt").stat().st_mtime_ns
    again = train(cfg)
    assert again.skipped and again.steps == 9
    assert (run / "checkpoints" / "last.pt").stat().st_mtime_ns == mtime
    with pytest.raises(RunConflictError, match=r"train.epochs: 3 -> 4.*--restart"):
        train(stand_ins("runs", "train.epochs=4"))
    redone = train(stand_ins("runs", "train.epochs=4"), restart=True)
    assert redone.steps == 12 and not redone.skipped


def test_stand_in_run_killed_mid_epoch_resumes_to_the_same_weights(stand_ins, monkeypatch):
    reference = train(stand_ins("straight"))
    cfg = stand_ins("killed")
    forward = _StandInTask.forward
    calls = {"n": 0}

    def dies_at_step_5(self, batch, outlier_enabled=True):
        if torch.is_grad_enabled():
            calls["n"] += 1
            if calls["n"] == 5:
                raise KeyboardInterrupt  # the run is killed in its second epoch
        return forward(self, batch, outlier_enabled)

    monkeypatch.setattr(_StandInTask, "forward", dies_at_step_5)
    with pytest.raises(KeyboardInterrupt):
        train(cfg)
    assert _weights(cfg.run_dir)["epoch"] == 1 and not (cfg.run_dir / "done.json").exists()
    monkeypatch.setattr(_StandInTask, "forward", forward)
    resumed = train(cfg)
    assert resumed.resumed_from_epoch == 1 and resumed.steps == reference.steps
    a, b = _weights(Path(reference.run_dir)), _weights(cfg.run_dir)
    for key in a["depth"]:
        assert torch.equal(a["depth"][key], b["depth"][key]), key
    assert a["val"] == b["val"]
    curve = "dvclive/plots/metrics/train/loss.tsv"
    assert (Path(reference.run_dir) / curve).read_text() == (cfg.run_dir / curve).read_text()


def test_stand_in_nan_stops_with_step_and_term_and_keeps_the_checkpoint(stand_ins, monkeypatch):
    forward = _StandInTask.forward
    calls = {"n": 0}

    def nan_at_step_5(self, batch, outlier_enabled=True):
        out = forward(self, batch, outlier_enabled)
        if torch.is_grad_enabled():
            calls["n"] += 1
            if calls["n"] == 5:
                out.terms["fit"] = torch.tensor(float("nan"))
                out.loss = out.loss * float("nan")
        return out

    monkeypatch.setattr(_StandInTask, "forward", nan_at_step_5)
    cfg = stand_ins()
    with pytest.raises(NonFiniteLossError, match=r"step 5: term 'fit' = nan.*last\.pt") as err:
        train(cfg)
    assert err.value.step == 5 and err.value.term == "fit"
    ckpt = _weights(cfg.run_dir)
    assert ckpt["epoch"] == 1 and ckpt["step"] == 3
    assert all(torch.isfinite(v).all() for v in ckpt["depth"].values())
    assert not (cfg.run_dir / "done.json").exists()


DDP_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
import test_train_units as t
import dipe.train.loop as loop
from dipe.config import load_config
from dipe.train import train
loop._training_module = lambda method, weights, decoder_weights=None, **_: t._StandInTask(method, t._TinyDepth(), None, None)
loop._datasets = lambda cfg: (t._StandInData(12, False), t._StandInData(6, False))
train(load_config("dipe", "smoke", sys.argv[1:], {params!r}))
"""


def test_two_ddp_ranks_with_half_batches_equal_one_process_with_the_whole(stand_ins, tmp_path,
                                                                         monkeypatch):
    """Sharding + gradient averaging: 2 gloo ranks sharing the global batch of 4 (2 each) take
    the same steps as 1 process with the whole batch of 4."""
    import os
    import subprocess
    import sys

    monkeypatch.setattr(loop, "_datasets", lambda cfg: (_StandInData(12, False), _StandInData(6, False)))
    common = ["train.epochs=2", "train.steps_per_epoch=3", "train.learning_rate=0.01"]
    single = train(stand_ins("single", *common, "train.batch_size=4"))
    script = tmp_path / "ddp.py"
    script.write_text(DDP_SCRIPT.format(tests=str(REPO / "tests"), params=str(REPO / "params.yaml")))
    env = {k: v for k, v in os.environ.items() if k not in ("RANK", "WORLD_SIZE", "LOCAL_RANK")}
    args = [*common, "train.batch_size=4", "train.outlier_warmup_steps=4",  # the global batch
            "train.lr_milestones=[2]", f"paths.runs={tmp_path / 'ddp'}"]
    proc = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone",
                           "--nproc_per_node", "2", str(script), *args],
                          cwd=REPO, env={**env, "CUDA_VISIBLE_DEVICES": ""}, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    a = _weights(single.run_dir)
    b = _weights(tmp_path / "ddp" / "smoke" / "dipe")
    assert a["step"] == b["step"] == 6 and b["world_size"] == 2
    for key in a["depth"]:
        torch.testing.assert_close(a["depth"][key], b["depth"][key], rtol=1e-5, atol=1e-6)


def test_validation_that_cannot_read_depth_ground_truth_is_an_error(monkeypatch):
    """A dataset with depth ground truth whose validation GT is unreadable stops the run with the
    reader's error; only KITTI odometry (no GT) validates without depth (and selects by loss)."""
    import dipe.data
    from dipe.data.errors import DataError

    calls = []

    class _Unreadable:
        def __getitem__(self, i):
            raise DataError("val/0000.png: no such depth file")

    def build_dataset(cfg, split, augment=True, with_depth=False):
        calls.append((split, with_depth))
        return _Unreadable() if with_depth else object()

    monkeypatch.setattr(dipe.data, "build_dataset", build_dataset)
    with pytest.raises(DataError, match="no such depth file"):
        loop._datasets(load_config("dipe", "smoke", (), REPO / "params.yaml"))
    assert calls == [("train", False), ("val", True)]  # no second try without depth
    calls.clear()
    loop._datasets(load_config("odom_dipe_2", "smoke", (), REPO / "params.yaml"))
    assert calls == [("train", False), ("val", False)]


def test_draws_seed_is_data_seed_or_else_seed():
    assert TrainConfig(seed=3).draws_seed == 3
    assert TrainConfig(seed=3, data_seed=5).draws_seed == 5
    assert TrainConfig(seed=3, data_seed=0).draws_seed == 0  # 0 is a seed, not "unset"


@pytest.mark.parametrize("variant", ["own_folder", "dipe"])
def test_missing_pretrained_encoder_names_the_file_and_how_to_make_it(variant, tmp_path, capsys):
    """The mini profile starts from the pretrain stage's encoder; in a checkout without it the
    trainer stops before training and says how to make the file or do without it."""
    from dipe.cli import main

    (tmp_path / "params.yaml").write_bytes((REPO / "params.yaml").read_bytes())
    code = main(["train", "--params", str(tmp_path / "params.yaml"), "--profile", "mini",
                 "--variant", variant])
    message = capsys.readouterr().err
    assert code == 2
    assert str(tmp_path / "runs" / "mini" / "pretrain" / "encoder.pt") in message
    assert "python -m dipe pretrain" in message and "dvc repro pretrain" in message
    assert "--set train.weights=imagenet" in message
    assert not (tmp_path / "runs" / "mini" / variant / "checkpoints").exists()
