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
