"""The horizon report's reading of the curves, against hand-made curves."""

from __future__ import annotations

import importlib.util
from pathlib import Path

SPEC = importlib.util.spec_from_file_location("horizon", Path(__file__).resolve().parents[1] / "horizon.py")
horizon = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(horizon)


def test_the_learned_step_is_the_first_where_every_condition_holds():
    curves = {"similar/bias": [(0, 0.5), (144, 0.08), (288, 0.05), (432, 0.02)],
              "dissimilar/bias": [(0, 0.6), (144, 0.3), (288, -0.09), (432, -0.05)],
              "dynamic/abs_rel": [(0, 0.6), (144, 0.4), (288, 0.31), (432, 0.29)]}
    assert horizon.learned_step(curves) == 432
    assert horizon.learned_step(curves, dynamic_limit=0.32) == 288
    assert horizon.learned_step({k: v[:3] for k, v in curves.items()}) is None
    assert horizon.learned_step({"similar/bias": curves["similar/bias"]}) is None


def test_curves_are_read_from_the_trainers_tsv(tmp_path):
    folder = tmp_path / "dvclive" / "plots" / "metrics" / "val" / "dynamic"
    folder.mkdir(parents=True)
    (folder / "abs_rel.tsv").write_text("step\tabs_rel\n0\t0.5\n144\t0.25\n")
    assert horizon.read_curves(tmp_path) == {"dynamic/abs_rel": [(0, 0.5), (144, 0.25)]}


def test_evaluated_seeds_need_both_protocols(tmp_path):
    for protocol, names in {"eigen": ["dipe_seed0", "dipe_seed2", "dipe_seed1", "dipe_m_seed3"],
                            "regions": ["dipe_seed0", "dipe_seed2"]}.items():
        folder = tmp_path / "metrics" / protocol
        folder.mkdir(parents=True)
        for name in names:
            (folder / f"{name}.json").write_text("{}")
    assert horizon.evaluated_seeds(tmp_path, "dipe") == [0, 2]
    assert horizon.evaluated_seeds(tmp_path, "baseline2_weighted") == []


def test_the_paired_table_sets_the_horizon_beside_the_study():
    entry = {"mean": -0.05, "low": -0.09, "high": -0.01, "n": 3, "better": 3}
    paired = {"dissimilar": {"abs_rel": entry}}
    study = {"dissimilar": {"abs_rel": {"mean": 0.02, "low": -0.1, "high": 0.14, "n": 4}}}
    table = horizon.paired_beside_study(paired, study, 2304)
    assert "| dissimilar | abs rel | +0.020 | [-0.100, +0.140] | -0.050 | [-0.090, -0.010] | 3 of 3 | better |" in table
    assert "| dissimilar | abs rel | — | — | -0.050 |" in horizon.paired_beside_study(paired, None, 2304)
