"""End-to-end tests of the trainer on the real networks, objective and readers and the synthetic
``smoke`` world: every kind of variant trains, a killed run resumes to the same weights, a NaN
stops the run cleanly, and ``torchrun`` trains with two gloo ranks on the CPU."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import torch

import dipe.objective as objective
from dipe.cli import main as cli_main
from dipe.config import load_config
from dipe.io import load_checkpoint
from dipe.train.snapshots import load_snapshot

REPO = Path(__file__).resolve().parents[1]
PARAMS = REPO / "params.yaml"
# the smoke profile made smaller still: 128x64 input, batches of 2, two validation samples
TINY = ["train.height=64", "train.width=128", "train.epochs=2", "train.steps_per_epoch=2",
        "train.batch_size=2", "train.batch_size_full_resolution=2", "train.val_max_samples=2",
        "train.log_every=1"]

pytestmark = pytest.mark.slow


@pytest.fixture(scope="session")
def smoke_world() -> Path:
    """The synthetic smoke world in the profile's data.root (generated once; `dipe synth` skips a
    complete world)."""
    subprocess.run([sys.executable, "-m", "dipe", "synth", "--params", str(PARAMS), "--profile",
                    "smoke", "--quiet"], cwd=REPO, check=True, stdout=subprocess.DEVNULL)
    cfg = load_config("dipe", "smoke", params_path=PARAMS)
    return Path(cfg.base_dir) / cfg.data.root


def _args(variant: str, world: Path, runs: Path, *extra: str) -> list[str]:
    sets = [f"data.root={world}", f"paths.runs={runs}", *TINY, *extra]
    return ["train", "--params", str(PARAMS), "--profile", "smoke", "--variant", variant,
            *[x for s in sets for x in ("--set", s)]]


def _run_dir(runs: Path, variant: str) -> Path:
    return runs / "smoke" / variant


def _curve(run_dir: Path, name: str) -> list[tuple[int, float]]:
    rows = (run_dir / "dvclive" / "plots" / "metrics" / f"{name}.tsv").read_text().splitlines()[1:]
    return [(int(r.split("\t")[0]), float(r.split("\t")[1])) for r in rows]


# variant -> (kind, source maps in the snapshot or None without one)
KINDS = {
    "dipe": ("mono", 2),
    "monodepth2_s": ("stereo", 1),
    "dorn": ("supervised", None),
    "odom_dipe_2": ("odometry, 2 frames", 2),
    "odom_dipe_3": ("odometry, 3 frames", 2),
    "odom_dipe_5": ("odometry, 5 frames", 4),
    "cs_dipe": ("cityscapes", 2),
}


@pytest.mark.parametrize("variant", list(KINDS))
def test_smoke_training_of_every_kind_of_variant(variant, smoke_world, tmp_path):
    kind, sources = KINDS[variant]
    assert cli_main(_args(variant, smoke_world, tmp_path, "train.epochs=1",
                          "train.steps_per_epoch=1")) == 0
    run = _run_dir(tmp_path, variant)
    done = json.loads((run / "done.json").read_text())
    assert done["steps"] == 1 and done["world_size"] == 1, kind
    ckpt = load_checkpoint(run / "checkpoints" / "last.pt")  # weights_only=True
    assert ckpt["epoch"] == 1 and ckpt["step"] == 1 and ckpt["config"]["variant"] == variant
    assert ("pose" in ckpt) == (sources is not None and variant != "monodepth2_s")
    assert load_checkpoint(run / "checkpoints" / "best.pt")["epoch"] == 1
    assert all(torch.isfinite(v).all() for v in ckpt["depth"].values() if v.is_floating_point())
    losses = _curve(run, "train/loss")
    assert [s for s, _ in losses] == [1] and all(math.isfinite(v) for _, v in losses)
    assert all(0.0 <= v <= 1.0 for _, v in _curve(run, "mask/final"))
    metric = done["selection_metric"]
    assert metric == ("loss" if variant.startswith("odom") else "abs_rel")  # odometry: no depth GT
    assert math.isfinite(done["final_val"][metric])
    assert [s for s, _ in _curve(run, f"val/{metric}")] == [0, 1]  # before training, after epoch 1
    if sources is None:
        assert not any((run / "snapshots").iterdir())  # the folder exists (a DVC out), empty
    else:
        names = sorted(p.name for p in (run / "snapshots").glob("*.npz"))
        assert names == ["pe_epoch000.npz", "pe_epoch001.npz"]
        snap = load_snapshot(run / "snapshots" / "pe_epoch001.npz")
        assert snap["errors"].shape == (sources, 64, 128) and int(snap["epoch"]) == 1
        mu, sigma = float(snap["mu"]), float(snap["sigma"])
        assert snap["bounds"] == pytest.approx([mu - sigma, mu + 0.5 * sigma], rel=1e-5)


KILLER = textwrap.dedent("""
    import os, signal, sys
    import torch
    import dipe.objective as objective
    from dipe.cli import main
    original = objective.DiPEObjective.__call__
    calls = [0]
    def dying(self, *args, **kwargs):
        if torch.is_grad_enabled():
            calls[0] += 1
            if calls[0] == 4:  # the second step of epoch 2, after the first checkpoint
                os.kill(os.getpid(), signal.SIGKILL)
        return original(self, *args, **kwargs)
    objective.DiPEObjective.__call__ = dying
    sys.exit(main(sys.argv[1:]))
""")


def test_killed_smoke_run_resumes_to_the_weights_of_an_uninterrupted_one(smoke_world, tmp_path):
    epochs = "train.epochs=2"
    straight, killed = tmp_path / "straight", tmp_path / "killed"
    assert cli_main(_args("dipe", smoke_world, straight, epochs)) == 0

    script = tmp_path / "killer.py"
    script.write_text(KILLER)
    proc = subprocess.run([sys.executable, str(script), *_args("dipe", smoke_world, killed, epochs)],
                          cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == -9, proc.stderr[-2000:]  # SIGKILL
    run = _run_dir(killed, "dipe")
    assert load_checkpoint(run / "checkpoints" / "last.pt")["epoch"] == 1
    assert not (run / "done.json").exists()
    assert max(s for s, _ in _curve(run, "train/loss")) == 3  # logged past the checkpoint

    assert cli_main(_args("dipe", smoke_world, killed, epochs)) == 0  # the same command again
    done = json.loads((run / "done.json").read_text())
    assert done["steps"] == 4 and "resumed_from_epoch" not in done  # history: not in a DVC output
    assert json.loads((run / "timing.json").read_text())["resumed_from_epoch"] == 1
    a = load_checkpoint(_run_dir(straight, "dipe") / "checkpoints" / "last.pt")
    b = load_checkpoint(run / "checkpoints" / "last.pt")
    for net in ("depth", "pose"):
        for key in a[net]:
            assert torch.equal(a[net][key], b[net][key]), f"{net}.{key}"
    assert a["val"] == b["val"]
    assert _curve(_run_dir(straight, "dipe"), "train/loss") == _curve(run, "train/loss")
    for name in ("pe_epoch000.npz", "pe_epoch002.npz"):
        sa = load_snapshot(_run_dir(straight, "dipe") / "snapshots" / name)
        sb = load_snapshot(run / "snapshots" / name)
        assert np.array_equal(sa["errors"], sb["errors"])

    mtime = (run / "checkpoints" / "last.pt").stat().st_mtime_ns
    assert cli_main(_args("dipe", smoke_world, killed, epochs)) == 0  # finished: not retrained
    assert (run / "checkpoints" / "last.pt").stat().st_mtime_ns == mtime


def test_taking_a_snapshot_does_not_change_what_training_draws(smoke_world, tmp_path):
    """The snapshot's objective draws the identity automask's tie-breaking noise: a run with a
    snapshot after epoch 1 ({0, 1, 2}) trains to the same weights as one without it ({0, 2})."""
    runs = {}
    for name, fraction in (("with", "0.1"), ("without", "1.0")):
        runs[name] = tmp_path / name
        assert cli_main(_args("dipe", smoke_world, runs[name], "train.epochs=2",
                              f"train.snapshot_early_fraction={fraction}")) == 0
    snapshots = {name: sorted(p.name for p in (_run_dir(r, "dipe") / "snapshots").glob("*.npz"))
                 for name, r in runs.items()}
    assert snapshots == {"with": ["pe_epoch000.npz", "pe_epoch001.npz", "pe_epoch002.npz"],
                         "without": ["pe_epoch000.npz", "pe_epoch002.npz"]}
    a = load_checkpoint(_run_dir(runs["with"], "dipe") / "checkpoints" / "last.pt")
    b = load_checkpoint(_run_dir(runs["without"], "dipe") / "checkpoints" / "last.pt")
    for net in ("depth", "pose"):
        for key in a[net]:
            assert torch.equal(a[net][key], b[net][key]), f"{net}.{key}"


def test_nan_in_the_loss_stops_the_run_and_keeps_the_last_checkpoint(smoke_world, tmp_path,
                                                                      monkeypatch, capsys):
    original = objective.DiPEObjective.__call__
    calls = [0]

    def poisoned(self, *args, **kwargs):
        out = original(self, *args, **kwargs)
        if torch.is_grad_enabled():
            calls[0] += 1
            if calls[0] == 2:  # the step of epoch 2
                out.terms["photometric/1"] = torch.tensor(float("nan"))
                out.loss = out.loss * float("nan")
        return out

    monkeypatch.setattr(objective.DiPEObjective, "__call__", poisoned)
    one_step = "train.steps_per_epoch=1"
    assert cli_main(_args("dipe", smoke_world, tmp_path, one_step)) == 1
    message = capsys.readouterr().err
    assert "step 2" in message and "'photometric/1' = nan" in message and "last.pt" in message
    run = _run_dir(tmp_path, "dipe")
    ckpt = load_checkpoint(run / "checkpoints" / "last.pt")
    assert ckpt["epoch"] == 1 and ckpt["step"] == 1
    assert all(torch.isfinite(v).all() for net in ("depth", "pose") for v in ckpt[net].values()
               if v.is_floating_point())
    assert not (run / "done.json").exists()
    monkeypatch.setattr(objective.DiPEObjective, "__call__", original)
    assert cli_main(_args("dipe", smoke_world, tmp_path, one_step)) == 0  # resumes from it
    assert json.loads((run / "timing.json").read_text())["resumed_from_epoch"] == 1


def test_restart_if_changed_keeps_a_matching_run_and_retrains_a_stale_one(smoke_world, tmp_path,
                                                                          monkeypatch):
    """What the pipeline's train stages use: a finished run of the same config and code is kept;
    other code (the fingerprint) or another config discards it; without the flag another config is
    a conflict."""
    import dipe.train.state as run_state

    one = ["train.epochs=1", "train.steps_per_epoch=1"]
    run = _run_dir(tmp_path, "dipe")
    assert cli_main(_args("dipe", smoke_world, tmp_path, *one)) == 0
    done = json.loads((run / "done.json").read_text())
    assert done["code"] == run_state.code_fingerprint(load_config("dipe", "smoke", params_path=PARAMS))
    mtime = (run / "done.json").stat().st_mtime_ns

    assert cli_main([*_args("dipe", smoke_world, tmp_path, *one), "--restart-if-changed"]) == 0
    assert (run / "done.json").stat().st_mtime_ns == mtime  # same config and code: kept

    monkeypatch.setattr(run_state, "code_fingerprint", lambda cfg: "other code")
    assert cli_main([*_args("dipe", smoke_world, tmp_path, *one), "--restart-if-changed"]) == 0
    assert json.loads((run / "done.json").read_text())["code"] == "other code"  # retrained
    monkeypatch.undo()

    other = [*one, "train.seed=5"]
    assert cli_main(_args("dipe", smoke_world, tmp_path, *other)) == 1  # a conflict without the flag
    assert cli_main([*_args("dipe", smoke_world, tmp_path, *other), "--restart-if-changed"]) == 0
    assert json.loads((run / "done.json").read_text())["config"]["train"]["seed"] == 5


def test_corrupt_last_checkpoint_met_when_resuming_is_one_line_exit_2(smoke_world, tmp_path,
                                                                     capsys):
    run = _run_dir(tmp_path, "dipe")
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "last.pt").write_bytes(b"PK\x03\x04 cut short")
    assert cli_main(_args("dipe", smoke_world, tmp_path, "train.epochs=1")) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "last.pt" in err[0] and "--restart" in err[0], err


def test_torchrun_two_gloo_ranks_train_a_smoke_variant_on_the_cpu(smoke_world, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("RANK", "WORLD_SIZE", "LOCAL_RANK")}
    env["CUDA_VISIBLE_DEVICES"] = ""
    proc = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone",
                           "--nproc_per_node", "2", "-m", "dipe",
                           *_args("dipe", smoke_world, tmp_path, "train.epochs=1")],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    run = _run_dir(tmp_path, "dipe")
    done = json.loads((run / "done.json").read_text())
    assert done["world_size"] == 2 and done["steps"] == 2
    last = load_checkpoint(run / "checkpoints" / "last.pt")
    assert last["world_size"] == 2
    # what rank 0 saved are the weights rank 1 ended with: the float64 sum of the saved
    # parameters (not the BatchNorm buffers, which each rank updates from its own batch) against
    # the checksums both ranks reported at the end
    saved = sum(float(v.double().sum()) for name in ("depth", "pose") for k, v in last[name].items()
                if not k.endswith(("running_mean", "running_var", "num_batches_tracked")))
    assert len(done["replica_checksums"]) == 2
    assert done["replica_checksums"][1] == pytest.approx(saved, rel=1e-9)
    assert done["replica_checksums"][0] == pytest.approx(saved, rel=1e-9)
    assert [s for s, _ in _curve(run, "train/loss")] == [1, 2]  # rank 0 logs, once


def test_data_seed_sets_the_draws_apart_from_the_initial_weights(smoke_world, tmp_path,
                                                                  monkeypatch):
    """``train.data_seed`` decides what training draws (samples, flips) and ``train.seed`` the
    initial weights: (seed 0, data_seed 1) starts from seed 0's weights and draws seed 1's
    samples; unset, the draws follow ``seed``."""
    from dipe.data.datasets import FrameDataset

    seen: dict[str, dict[str, list]] = {}
    current: dict[str, list] = {}
    original_item, original_adam = FrameDataset.__getitem__, torch.optim.Adam.__init__

    def item(self, index):
        out = original_item(self, index)
        if self.options.augment:  # the training split, not validation
            current["draws"].append((index, out["flipped"]))
        return out

    def adam(self, params, *args, **kwargs):
        params = list(params)
        current["init"] = [p.detach().clone() for p in params]
        original_adam(self, params, *args, **kwargs)

    monkeypatch.setattr(FrameDataset, "__getitem__", item)
    monkeypatch.setattr(torch.optim.Adam, "__init__", adam)
    for name, seeds in (("s0", []), ("s1", ["train.seed=1"]),
                        ("s0_d1", ["train.seed=0", "train.data_seed=1"])):
        current = seen[name] = {"draws": []}
        assert cli_main(_args("dipe", smoke_world, tmp_path / name, "train.epochs=1",
                              "train.steps_per_epoch=2", *seeds)) == 0
    assert len(seen["s0"]["draws"]) == 4  # 2 steps of batch 2
    assert seen["s0_d1"]["draws"] == seen["s1"]["draws"] != seen["s0"]["draws"]
    for a, b, c in zip(seen["s0_d1"]["init"], seen["s0"]["init"], seen["s1"]["init"]):
        assert torch.equal(a, b)
    assert not all(torch.equal(a, c) for a, c in zip(seen["s0_d1"]["init"], seen["s1"]["init"]))


def _tracked_files(run: Path) -> dict[str, bytes]:
    """The bytes of a run folder's DVC outputs (dvc.yaml, stage train) by relative path."""
    paths = [run / "done.json", *sorted((run / "dvclive").rglob("*")),
             *sorted((run / "checkpoints").rglob("*")), *sorted((run / "snapshots").rglob("*"))]
    return {p.relative_to(run).as_posix(): p.read_bytes() for p in paths if p.is_file()}


def test_the_same_training_in_two_clones_writes_byte_identical_dvc_outputs(smoke_world, tmp_path):
    """Two checkouts in different folders (params.yaml copied, the smoke world linked in): the
    run folders' DVC outputs are the same bytes and name neither folder; the timing is apart."""
    runs = {}
    for name in ("first", "second"):
        base = tmp_path / name / "clone"
        (base / "data" / "synthetic").mkdir(parents=True)
        (base / "data" / "synthetic" / "smoke").symlink_to(smoke_world, target_is_directory=True)
        (base / "params.yaml").write_bytes(PARAMS.read_bytes())
        sets = [*TINY, "train.epochs=2"]
        assert cli_main(["train", "--params", str(base / "params.yaml"), "--profile", "smoke",
                         "--variant", "dipe", *[x for s in sets for x in ("--set", s)]]) == 0
        runs[name] = base / "runs" / "smoke" / "dipe"
    first, second = (_tracked_files(runs[n]) for n in ("first", "second"))
    assert "checkpoints/last.pt" in first and "dvclive/metrics.json" in first
    assert "snapshots/pe_epoch000.npz" in first and any(k.endswith(".tsv") for k in first)
    assert sorted(first) == sorted(second)
    for key in first:
        assert first[key] == second[key], key
    for name, files in (("first", first), ("second", second)):
        for folder in (runs[name], runs[name].parents[2], tmp_path):
            for key, data in files.items():
                assert str(folder).encode() not in data, (key, folder)
    done = json.loads(first["done.json"])
    assert done["run_dir"] == "runs/smoke/dipe" and "base_dir" not in done["config"]
    assert not {"seconds", "samples_per_second", "peak_memory_mb"} & set(done)
    summary = json.loads(first["dvclive/metrics.json"])
    assert "samples_per_second" not in summary["train"] and "peak_memory_mb" not in summary["train"]
    timing = json.loads((runs["first"] / "timing.json").read_text())
    assert timing["seconds"] > 0 and timing["samples_per_second"] > 0
    assert [w["step"] for w in timing["windows"]] == [1, 2, 3, 4]  # log_every=1
    assert load_checkpoint(runs["first"] / "checkpoints" / "last.pt")["config"]["paths"]["runs"] == "runs"
