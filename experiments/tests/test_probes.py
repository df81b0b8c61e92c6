"""The learning probes' reader and renderers (experiments/probes.py), on probe files written here in
experiments/probe_learning.py's format, and the committed probes that experiments/plot_probes.py shows."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from probes import (depth_bands_markdown, headline_metrics, load_probe, load_probes,
                                probes_figure, probes_markdown, run_comparison_markdown)

REPO = Path(__file__).resolve().parents[2]


def _write(path: Path, values, overrides=("train.learning_rate=3e-4", "data.root=/somewhere")) -> Path:
    rows = [{"step": 24 * i, "val40_eval": v, "valall_eval": float("nan"), "train_loss": 0.1}
            for i, v in enumerate(values)]
    path.write_text(json.dumps({"variant": "dipe", "overrides": list(overrides), "rows": rows}))
    return path


def test_a_probe_reads_back_with_its_start_worst_and_end(tmp_path):
    probe = load_probe(_write(tmp_path / "p.json", [0.5, 0.6, 0.4, 0.35]))
    assert probe.steps == (0, 24, 48, 72)
    assert (probe.abs_rel[0], probe.peak, probe.final) == (0.5, 0.6, 0.35)
    table = probes_markdown([probe], {"p": "my probe"})
    # the machine-specific data root is not a setting worth showing
    assert "| my probe | `dipe` | train.learning_rate=3e-4 | 0.500 | 0.600 | 0.350 (72) |" in table
    fig = probes_figure({"one panel": [probe]})
    assert len(fig.axes) == 1 and len(fig.axes[0].lines) == 1
    fig = probes_figure({f"panel {i}": [probe] * i for i in range(1, 6)}, columns=3)  # 2 rows of 3
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert len(fig.axes) == 6 and [len(ax.lines) for ax in shown] == [1, 2, 3, 4, 5]
    assert [ax.get_title() for ax in shown] == [f"panel {i}" for i in range(1, 6)]


def test_missing_and_malformed_probes_name_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match=re.escape("absent.json")):
        load_probes(tmp_path, ["absent"])
    (tmp_path / "bad.json").write_text(json.dumps({"rows": [{"step": 0}]}))
    with pytest.raises(ValueError, match="bad.json"):
        load_probe(tmp_path / "bad.json")
    _write(tmp_path / "nan.json", [float("nan")])
    with pytest.raises(ValueError, match="finite"):
        load_probe(tmp_path / "nan.json")


def test_the_probes_the_figure_shows_are_committed():
    names = re.findall(r'"([utr]_[A-Za-z0-9_.\-]+)"', (REPO / "experiments" / "plot_probes.py").read_text())
    assert len(names) >= 10
    for probe in load_probes(REPO / "experiments" / "results", names):
        assert probe.steps[0] == 0 and probe.steps[-1] >= 72


def test_depth_band_sums_by_hand_add_up_to_the_image_abs_rel():
    import importlib.util

    import numpy as np

    spec = importlib.util.spec_from_file_location("probe_depth_bands", REPO / "experiments" / "probe_depth_bands.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    band_sums, sigmoid_of_depth = tool.band_sums, tool.sigmoid_of_depth

    gt = np.array([2.0, 4.0, 10.0, 20.0, 40.0, 80.0])
    pred = np.array([3.0, 4.0, 5.0, 20.0, 20.0, 40.0])
    sums, counts = band_sums(gt, pred, edges=(0, 8, 15, 30, 80))
    # |3-2|/2 = 0.5 and 0 in 0-8 m; 0.5 in 8-15; 0 in 15-30; 0.5 + 0.5 in 30-80 (80 m is the cap)
    assert sums.tolist() == [0.5, 0.5, 0.0, 1.0] and counts.tolist() == [2, 1, 1, 2]
    assert sums.sum() / gt.size == pytest.approx(np.mean(np.abs(pred - gt) / gt))
    # the sigmoid of the range ends and of the midpoint disparity
    assert sigmoid_of_depth(np.array([0.1, 100.0]), 0.1, 100.0) == pytest.approx([1.0, 0.0])
    assert sigmoid_of_depth(np.array([1 / (0.01 + 0.5 * 9.99)]), 0.1, 100.0) == pytest.approx([0.5])


def test_depth_bands_table_has_a_row_per_run_and_a_cell_per_band():
    band = {"abs_rel_contribution": 0.1, "median_log_pred_over_gt": -0.5}
    empty = {"abs_rel_contribution": 0.0, "median_log_pred_over_gt": None}
    table = depth_bands_markdown({"bands_m": [0, 8, 80], "runs": [
        {"variant": "dipe", "abs_rel": 0.2, "bands": [band, empty],
         "raw_depth_median_bottom_tenth": 0.114, "raw_depth_median": 0.302}]})
    lines = table.splitlines()
    assert lines[0] == "| run | abs rel | 0-8 m | 8-80 m | raw depth: bottom rows / median |"
    assert lines[2] == "| `dipe`  | 0.200 | 0.100 (-0.50) | - | 0.114 / 0.302 |"


def test_the_committed_depth_band_probes_add_up():
    for name in ("depth_bands_committed.json", "depth_bands_72x8.json", "depth_bands_decpt.json"):
        results = json.loads((REPO / "experiments" / "results" / name).read_text())
        assert results["runs"]
        for run in results["runs"]:
            total = sum(b["abs_rel_contribution"] for b in run["bands"])
            assert total == pytest.approx(run["abs_rel"], abs=1e-9), (name, run["variant"])


def _metrics(abs_rel: float, a1: float = 0.5) -> dict:
    return {"metrics": {"abs_rel": abs_rel, "a1": a1, "rmse": 9.0}}


def _regions(background: float, dynamic: float) -> dict:
    return {"regions": {"background": _metrics(background), "dynamic": _metrics(dynamic),
                        "similar": _metrics(0.9)}}


def test_a_run_compares_with_an_earlier_runs_snapshot_variant_by_variant(tmp_path):
    root = tmp_path / "metrics"  # <results>/metrics/<protocol>/<variant>.json
    (root / "eigen").mkdir(parents=True)
    (root / "regions").mkdir()
    (root / "eigen" / "a.json").write_text(json.dumps(_metrics(0.30, 0.6)))
    (root / "regions" / "a.json").write_text(json.dumps(_regions(0.21, 0.70)))
    (root / "eigen" / "b.json").write_text(json.dumps(_metrics(0.25)))
    assert headline_metrics(_metrics(0.30, 0.6), _regions(0.21, 0.70)) == {
        "eigen_abs_rel": 0.30, "eigen_a1": 0.6, "background_abs_rel": 0.21, "dynamic_abs_rel": 0.70}
    earlier = {"commit": "0123456789abcdef", "machine": "another CPU", "rows": [
        {"variant": "a", **headline_metrics(_metrics(0.26), _regions(0.20, 0.60))},
        {"variant": "b", **headline_metrics(_metrics(0.27))},
        {"variant": "gone", **headline_metrics(_metrics(0.5))}]}  # not in this run: left out
    table = run_comparison_markdown(earlier, tmp_path)
    assert "| variant | Eigen abs rel: this run | 0123456 | difference |" in table
    assert "| `a` | 0.300 | 0.260 | +0.040 | 0.210 / 0.200 | 0.700 / 0.600 |" in table
    assert "| `b` | 0.250 | 0.270 | -0.020 | - | - |" in table
    assert "gone" not in table
    # mean of |+0.04| and |-0.02|; the largest is a's
    assert "Over 2 variants the Eigen abs rel moved by 0.030 on average (absolute), at most by +0.040 (`a`)." in table
    with pytest.raises(ValueError, match="no Eigen metrics for any variant of 0123456"):
        run_comparison_markdown({**earlier, "rows": earlier["rows"][2:]}, tmp_path)


def test_the_earlier_run_snapshot_is_committed():
    earlier = json.loads((REPO / "experiments" / "results" / "pipeline_run_fb27643.json").read_text())
    assert earlier["commit"].startswith("fb27643") and "Intel Xeon" in earlier["machine"]
    rows = {row["variant"]: row for row in earlier["rows"]}
    assert rows["dipe"]["eigen_abs_rel"] == pytest.approx(0.275, abs=5e-4)
    assert set(rows["dipe"]) == {"variant", "eigen_abs_rel", "eigen_a1", "background_abs_rel", "dynamic_abs_rel"}
