"""``python -m dipe report`` end to end on a temporary results folder."""

from __future__ import annotations

import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from dipe.cli import main  # noqa: E402
from dipe.config import ConfigError  # noqa: E402
from dipe.io import atomic_write_json  # noqa: E402
from dipe.report.cli import profile_note, training_notes, variant_labels  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
METRICS = {"abs_rel": 0.2345, "sq_rel": 1.5, "rmse": 5.0, "rmse_log": 0.3, "a1": 0.7, "a2": 0.9,
           "a3": 0.95}


def _setup(tmp_path: Path) -> Path:
    params = tmp_path / "params.yaml"
    shutil.copy(REPO / "params.yaml", params)
    atomic_write_json(tmp_path / "results" / "metrics" / "eigen" / "dipe.json",
                      {"protocol": "eigen", "variant": "dipe", "profile": "smoke",
                       "metrics": METRICS, "intervals": {"abs_rel": [0.2, 0.25]}})
    return params


def test_report_renders_every_table_and_fig3(tmp_path, capsys):
    params = _setup(tmp_path)
    snapshots = tmp_path / "runs" / "smoke" / "dipe" / "snapshots"
    snapshots.mkdir(parents=True)
    for epoch in (0, 1, 2):
        errors = np.random.default_rng(epoch).random((2, 4, 6)).astype(np.float32)
        np.savez(snapshots / f"pe_epoch{epoch:03d}.npz", errors=errors, mu=errors.mean(),
                 sigma=errors.std(), bounds=np.array([0.2, 0.6]), epoch=epoch)
    assert main(["report", "--params", str(params), "--profile", "smoke"]) == 0
    tables = tmp_path / "results" / "tables"
    assert sorted(p.name for p in tables.iterdir()) == sorted(
        [f"table_{n}.{ext}" for n in [*range(1, 7), "f_sweep"] for ext in ("md", "csv", "tex")]
        + [f"variants_{p}.{ext}" for p in ("eigen", "benchmark", "regions", "odometry", "cityscapes")
           for ext in ("md", "csv")])
    table1 = (tables / "table_1.md").read_text()
    assert "| 0.234 (0.200–0.250) |" in table1
    assert "Reproduced under the `smoke` profile on the embedded synthetic world" in table1
    assert "Monodepth2-M (our re-implementation)" in table1  # the label from params.yaml
    assert (tmp_path / "results" / "figures" / "fig3_error_distribution.png").is_file()
    out = capsys.readouterr().out
    assert "table_4.md" in out and "fig3_error_distribution.png" in out


def test_report_without_snapshots_says_so(tmp_path, capsys):
    params = _setup(tmp_path)
    assert main(["report", "--params", str(params), "--profile", "smoke", "--tables", "I", "V"]) == 0
    assert sorted(p.name for p in (tmp_path / "results" / "tables").iterdir()) == [
        "table_1.csv", "table_1.md", "table_1.tex", "table_5.csv", "table_5.md", "table_5.tex",
        "variants_eigen.csv", "variants_eigen.md", "variants_odometry.csv", "variants_odometry.md"]
    assert "Fig. 3 skipped: no snapshots" in capsys.readouterr().out
    assert not (tmp_path / "results" / "figures").exists()


def test_report_with_a_missing_params_file_is_a_clear_error(tmp_path, capsys):
    assert main(["report", "--params", str(tmp_path / "none.yaml")]) == 2
    assert "none.yaml" in capsys.readouterr().err


def test_variant_labels_and_profile_note():
    params = {"method": {"label": "DiPE"},
              "variants": {"dipe": {}, "m2": {"label": "Monodepth2 (ours)"}, "x": None}}
    assert variant_labels(params) == {"dipe": "DiPE", "m2": "Monodepth2 (ours)", "x": "DiPE"}
    assert "synthetic" not in profile_note("paper", False)
    assert "synthetic" in profile_note("mini", True)


def test_training_notes_name_each_variants_own_settings_under_the_profile():
    params = {"method": {"label": "DiPE"}, "profiles": {"mini": {}, "paper": {}},
              "variants": {"dipe": {}, "m2s": {"label": "Monodepth2-S",
                                               "train_by_profile": {"mini": {"learning_rate": 1e-3}}}}}
    assert training_notes(params, "paper") == {}
    assert training_notes(params, "mini") == {
        "m2s": "Monodepth2-S (`m2s`) trains under `mini` with learning_rate 0.001 "
               "(variants.m2s.train_by_profile)."}
    # checked as the trainer's config checks them
    params["variants"]["m2s"]["train_by_profile"]["mini"] = {"learning_rat": 1e-3}
    with pytest.raises(ConfigError, match="variants.m2s.train_by_profile.mini.*learning_rat"):
        training_notes(params, "mini")
