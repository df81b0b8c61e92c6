"""The benchmarks: the command runs and writes valid JSON; the pieces that compute figures are
checked on hand-made inputs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from benchmarks import common, efficiency, pipeline

REPO = Path(__file__).resolve().parents[1]


def _run(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "benchmarks", *args], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=300)


def test_quick_step_on_the_smoke_world_reports_the_whole_step(tmp_path):
    """Every phase and the whole-step comparison run (on the smoke world: CI has no mini world)."""
    subprocess.run([sys.executable, "-m", "dipe", "synth", "--profile", "smoke", "--quiet"], cwd=REPO,
                   check=True, stdout=subprocess.DEVNULL,
                   env={**os.environ, "PYTHONPATH": str(REPO)})
    proc = _run("--quick", "--profile", "smoke", "step", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    rows = json.loads((tmp_path / "step.json").read_text())["rows"]
    assert [r["scheme"] for r in rows][:3] == ["standard", "full_resolution", "weighted"]
    for row in rows:
        assert 0 < row["objective_share"] < 1 and row["compute_step_s"] > 0
    whole = [r["whole_step"] for r in rows if "whole_step" in r]
    assert len(whole) == 1
    assert whole[0]["ratio_to_networks"] == pytest.approx(whole[0]["real_loader_s"] / whole[0]["networks_fwd_bwd_s"])
    assert "whole weighted step" in proc.stdout
    over = whole[0]["loader_over_training"]  # smoke: 2 epochs x 2 steps
    assert over["steps"] == 4 and over["per_step"]["cpu"]["n"] == 4
    assert over["loader_overhead"] == pytest.approx(over["mean_cpu_s"] / whole[0]["cached_batch_s"])
    assert "over one whole training (4 steps" in proc.stdout


def test_quick_eval_and_pipeline_write_valid_json(tmp_path):
    proc = _run("--quick", "eval", "pipeline", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    for name in ("eval", "pipeline"):
        record = json.loads((tmp_path / f"{name}.json").read_text())
        assert record["benchmark"] == name
        machine = record["machine"]
        assert machine["cpu_count"] == os.cpu_count()
        assert len(machine["loadavg"]) == 3 and len(record["loadavg_before"]) == 3
        assert record["seconds"] > 0
    protocols = json.loads((tmp_path / "eval.json").read_text())["rows"]
    assert [r["protocol"] for r in protocols] == ["eigen", "regions", "benchmark", "cityscapes", "odometry"]
    assert all(r["images"] == 4 and r["images_per_second"] > 0 for r in protocols)
    assert "== eval" in proc.stdout and "eigen" in proc.stdout


def test_unknown_benchmark_is_a_one_line_error(tmp_path):
    proc = _run("stepp", "--out", str(tmp_path))
    assert proc.returncode == 2
    assert "unknown benchmark 'stepp'" in proc.stderr
    assert not list(tmp_path.iterdir())


def test_summarise_and_timed_count_what_they_should():
    s = common.summarise([3.0, 1.0, 2.0, 10.0])
    assert s["median"] == 2.5 and s["min"] == 1.0 and s["max"] == 10.0 and s["n"] == 4
    calls = []
    t = common.timed(lambda: calls.append(1), repeats=3, warmup=2)
    assert len(calls) == 5 and t["wall"]["n"] == 3 and t["cpu"]["n"] == 3
    with pytest.raises(ValueError, match="repeats = 0"):
        common.timed(lambda: None, repeats=0)


def _notebook(path: Path, duration: float, start: str, end: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {"papermill": {"duration": duration, "start_time": start, "end_time": end, "exception": None}}
    path.write_text(json.dumps({"cells": [], "metadata": meta, "nbformat": 4, "nbformat_minor": 5}))


def test_pipeline_reads_stage_times_from_the_executed_notebooks(tmp_path):
    (tmp_path / "dvc.yaml").write_text(
        "stages:\n"
        "  data_prep:\n"
        "    cmd: papermill notebooks/01_a.ipynb results/notebooks/01_a.ipynb -p profile ${profile}\n"
        "  train:\n"
        "    foreach: [x, y]\n"
        "    do:\n"
        "      cmd: python -m dipe train --variant ${item}\n"
        "  tables:\n"
        "    cmd: >-\n"
        "      papermill notebooks/02_b.ipynb\n"
        "      results/notebooks/02_b.ipynb\n"
        "  figures:\n"
        "    cmd: papermill notebooks/03_c.ipynb results/notebooks/03_c.ipynb\n")
    _notebook(tmp_path / "results/notebooks/01_a.ipynb", 12.5,
              "2026-12-13T14:00:00+00:00", "2026-12-13T14:00:12.500000+00:00")
    _notebook(tmp_path / "results/notebooks/02_b.ipynb", 30.0,
              "2026-12-13T14:05:00+00:00", "2026-12-13T14:05:30+00:00")
    runs = tmp_path / "runs" / "mini"
    # side by side: dipe ran 1000-1100, baseline2 1020-1100.5 (done.json written at the end)
    # dipe: the timing in timing.json; baseline2: a run older than that file, the timing in done.json
    for variant, seconds, written in (("dipe", 100.0, 1100.0), ("baseline2", 80.5, 1100.5)):
        (runs / variant).mkdir(parents=True)
        timing = {"seconds": seconds, "samples_per_second": 9.0}
        if variant == "dipe":
            (runs / variant / "timing.json").write_text(json.dumps(timing))
            timing = {}
        (runs / variant / "done.json").write_text(json.dumps({"variant": variant, "steps": 240, **timing}))
        os.utime(runs / variant / "done.json", (written, written))
    result = pipeline.collect(tmp_path, runs)
    assert [(s["stage"], s["duration"]) for s in result["stages"]] == [
        ("data_prep", 12.5), ("tables", 30.0), ("figures", None)]
    assert result["span_seconds"] == pytest.approx(330.0)  # 14:00:00 to 14:05:30
    assert result["notebook_seconds"] == pytest.approx(42.5)
    assert [r["variant"] for r in result["training_runs"]] == ["baseline2", "dipe"]
    assert result["training_seconds"] == pytest.approx(180.5)
    assert result["training_span_seconds"] == pytest.approx(100.5)  # 1000 to 1100.5
    assert result["training_concurrency"] == pytest.approx(180.5 / 100.5)
    assert result["lane_stages"] == [] and result["evaluations"] == 0  # no lanes ran here
    (tmp_path / "runs" / "repro-logs").mkdir()
    (tmp_path / "runs" / "repro-logs" / "lanes.json").write_text(json.dumps(
        {"train@dipe": {"start": 1000.0, "seconds": 100.0, "ok": True},
         "eval_eigen@dipe": {"start": 1100.0, "seconds": 20.0, "ok": True},
         "eval_regions@dipe": {"start": 1100.5, "seconds": 22.5, "ok": True}}))
    result = pipeline.collect(tmp_path, runs)
    assert [s["stage"] for s in result["lane_stages"]] == ["train@dipe", "eval_eigen@dipe", "eval_regions@dipe"]
    assert result["evaluations"] == 2 and result["evaluation_seconds"] == pytest.approx(42.5)


def test_pipeline_times_scrubbed_notebooks_from_the_repro_records(tmp_path, monkeypatch):
    from dipe import repro

    (tmp_path / "dvc.yaml").write_text(
        "stages:\n  tables:\n    cmd: papermill notebooks/02_b.ipynb results/notebooks/02_b.ipynb\n"
        "  figures:\n    cmd: papermill notebooks/03_c.ipynb results/notebooks/03_c.ipynb\n")
    executed = tmp_path / "results/notebooks/02_b.ipynb"  # scrubbed: papermill's times are gone
    executed.parent.mkdir(parents=True)
    executed.write_text(json.dumps({"cells": [], "metadata": {"papermill": {"exception": None}}}))
    # `dvc repro` as python -m dipe repro runs it: its output passed through, each stage timed
    clock = iter([100.0, 100.5, 130.0])  # the two lines arrive, then the command ends
    monkeypatch.setattr(repro.time, "time", lambda: next(clock))
    script = "print(\"Running stage 'tables':\"); print('> papermill ...')"
    assert repro.run_dvc_timed([sys.executable, "-c", script], tmp_path / repro.STAGE_TIMES) == 0
    repro.record_repro(tmp_path / repro.REPRO_RECORD, "default", 0.0, 3600.04,
                       {"inputs": 300.0, "lanes": 3000.0, "rest": 290.0}, 0)
    result = pipeline.collect(tmp_path, tmp_path / "runs" / "mini")
    # 'tables' ran from its line (100.0) to the end (130.0); 'figures' has no times anywhere
    assert [(s["stage"], s["duration"]) for s in result["stages"]] == [("tables", 30.0), ("figures", None)]
    assert result["stages"][0]["start_time"] == "1970-01-01T00:01:40+00:00"
    assert result["span_seconds"] == pytest.approx(30.0)
    assert result["repro"] == {"default": {"started": "1970-01-01T00:00:00+00:00", "seconds": 3600.0,
                                           "phases": {"inputs": 300.0, "lanes": 3000.0, "rest": 290.0},
                                           "returncode": 0}}
    text = pipeline.report({"profile": "mini", "runs": "runs/mini", **result})
    assert "(default pipeline, started 1970-01-01T00:00:00+00:00): 3600 s (60.0 min; inputs 300 s" in text
    # a rerun that trains nothing keeps the last run that did, twice over
    for start in (4000.0, 5000.0):
        repro.record_repro(tmp_path / repro.REPRO_RECORD, "default", start, 31.0, {"inputs": 5.0, "rest": 26.0}, 0)
    entry = pipeline.collect(tmp_path, tmp_path / "runs" / "mini")["repro"]["default"]
    assert entry["seconds"] == 31.0 and entry["last_with_lanes"]["seconds"] == 3600.0
    text = pipeline.report({"profile": "mini", "runs": "runs/mini", **pipeline.collect(tmp_path, tmp_path / "runs" / "mini")})
    assert "last `python -m dipe repro` (default pipeline, started 1970-01-01T01:23:20+00:00): 31 s" in text
    assert "last that trained: `python -m dipe repro` (default pipeline, started 1970-01-01T00:00:00+00:00): 3600 s" in text
    repro.record_repro(tmp_path / repro.REPRO_RECORD, "default", 6000.0, 100.0, {"inputs": 5.0, "lanes": 90.0}, 0)
    assert "last_with_lanes" not in pipeline.collect(tmp_path, tmp_path / "runs" / "mini")["repro"]["default"]
    # every run is kept in the history, with the machine it ran on
    history = [json.loads(line) for line in (tmp_path / repro.REPRO_HISTORY).read_text().splitlines()]
    assert [h["seconds"] for h in history] == [3600.0, 31.0, 31.0, 100.0]
    assert all(h["pipeline"] == "default" and "torch_cpu_capability" in h["machine"] for h in history)


def test_stage_times_run_from_one_running_line_to_the_next():
    lines = [(10.0, "Running stage 'data_prep':\n"), (11.0, "> papermill ...\n"),
             (40.0, "Stage 'pretrain' didn't change, skipping\n"), (41.0, "Running stage 'claims':\n")]
    from dipe.repro import stage_times

    assert stage_times(lines, 50.0) == {"data_prep": {"start": 10.0, "seconds": 31.0},
                                        "claims": {"start": 41.0, "seconds": 9.0}}
    assert stage_times([], 1.0) == {}


def test_pipeline_names_a_notebook_without_papermill_metadata(tmp_path):
    bad = tmp_path / "x.ipynb"
    bad.write_text(json.dumps({"cells": [], "metadata": {}}))
    with pytest.raises(ValueError, match="x.ipynb: no papermill metadata"):
        pipeline.papermill_timing(bad)
    with pytest.raises(FileNotFoundError, match="dvc.yaml"):
        pipeline.notebook_stages(tmp_path / "dvc.yaml")


def test_efficiency_ratios_are_over_full_resolution_with_dipe_masks():
    def row(scheme, masks, seconds, mb):
        return {"scheme": scheme, "masks": masks, "batch": 2, "peak_memory_mb": mb,
                "step_peak_over_rest_mb": mb / 2, "step": {"cpu": {"median": seconds}}}

    rows = [row("standard", "dipe", 3.0, 600.0), row("full_resolution", "dipe", 4.0, 800.0),
            row("weighted", "dipe", 2.0, 500.0), row("full_resolution", "monodepth2", 8.0, 1600.0)]
    r = efficiency.ratios(rows, "cpu")["2"]
    assert r["weighted_over_full_resolution"] == {"time": 0.5, "memory": 0.625,
                                                  "memory_step_peak_over_rest": 0.625}
    assert r["standard_over_full_resolution"]["time"] == 0.75
    assert r["standard_over_full_resolution"]["memory"] == 0.75


def test_checkpoint_is_the_weights_and_both_adam_moments_and_loads_weights_only(tmp_path):
    """The benchmarked checkpoint is what the trainer writes: float32 weights plus Adam's two
    moments (3 x 4 bytes per parameter, plus buffers, RNG states and the config), written whole,
    loadable with ``weights_only=True``; the per-training figure is epochs x the phases."""
    from benchmarks import checkpoint
    from benchmarks.step import build

    result = checkpoint.run(common.Settings(out=tmp_path, quick=True))
    module, _ = build(common.mini_config(), "cpu")
    parameters = sum(p.numel() for net in module.nets.values() for p in net.parameters())
    assert 12 * parameters < result["bytes"] < 12 * parameters * 1.02
    assert result["written_bytes"] == result["bytes"] and result["loads_weights_only"]
    phases = result["phases"]
    assert result["per_epoch_s"] == pytest.approx(sum(p["wall_s"] for p in phases.values()))
    assert result["per_training_s"] == pytest.approx(result["per_epoch_s"] * result["epochs"])
    assert "MB" in checkpoint.report(result)


def test_quick_inference_times_every_runtime_on_the_same_outputs(tmp_path):
    """Eager, TorchScript and ONNX each get a figure, and the exported ones' depth is eager's."""
    from benchmarks import inference

    result = inference.run(common.Settings(out=tmp_path, quick=True))
    (row,) = result["rows"]  # quick: 192x64, batch 1, one thread
    assert (row["size"], row["batch"], row["threads"]) == ("192x64", 1, 1)
    for name in inference.RUNTIMES:
        assert row[name]["timing"]["wall"]["n"] == 2
        assert row[name]["fps"] == pytest.approx(1 / row[name]["timing"]["wall"]["median"])
    assert row["torchscript"]["max_rel_diff"] < 1e-4 and row["onnx"]["max_rel_diff"] < 1e-4
    text = inference.report(result)
    assert "192x64" in text and "onnx/eager" in text


def test_quick_video_cache_compares_jpeg_with_png_and_measures_the_library_cache(tmp_path):
    subprocess.run([sys.executable, "-m", "dipe", "synth", "--profile", "smoke", "--quiet"], cwd=REPO,
                   check=True, stdout=subprocess.DEVNULL, env={**os.environ, "PYTHONPATH": str(REPO)})
    proc = _run("--quick", "--profile", "smoke", "video_cache", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    record = json.loads((tmp_path / "video_cache.json").read_text())
    rows = {r["format"]: r for r in record["rows"]}
    assert list(rows) == ["png", "jpeg95_420", "jpeg95_444"]
    assert rows["png"]["mean_abs_error"] == 0 and rows["png"]["bytes_vs_png"] == 1
    assert all(r["frames"] == 12 and r["read_fps"] > 0 for r in rows.values())
    assert 0 < rows["jpeg95_444"]["mean_abs_error"] < 5 and rows["jpeg95_444"]["bytes_vs_png"] < 1
    assert record["library"]["same_bytes_as"] == ["jpeg95_444"]  # what extract_video writes
    assert "extract_video (sampling 4:4:4)" in proc.stdout
