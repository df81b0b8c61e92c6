"""The dose-response (dipe.report.dose) on hand-made paired differences and curves."""

from __future__ import annotations

import pytest

from dipe.report import dose
from dipe.report.study import MEASURES, STUDY_REGIONS


def _paired(mean: float, low: float | None, high: float | None, n: int = 3, better: int = 2):
    return {region: {measure: {"mean": mean, "low": low, "high": high, "n": n, "better": better,
                               "seeds": list(range(n)), "differences": [mean] * n}
                     for measure in MEASURES} for region in STUDY_REGIONS}


def _traffic(dynamic: float, dissimilar: float, similar: float):
    return {"splits": {"train": {"pixels": {"dynamic": dynamic, "dissimilar": dissimilar, "similar": similar}}}}


def test_rows_table_and_verdicts_per_world():
    worlds = [("mini", dose.world_shares(_traffic(3.3, 0.34, 0.34)), _paired(0.01, -0.02, 0.04)),
              ("traffic_dense", dose.world_shares(_traffic(8.5, 2.9, 1.1)), _paired(-0.05, -0.08, -0.02, better=3))]
    rows = dose.dose_rows(worlds)
    assert len(rows) == 2 * len(STUDY_REGIONS) * len(MEASURES)
    dense = [r for r in rows if r["world"] == "traffic_dense" and r["region"] == "dissimilar"]
    assert {r["verdict"] for r in dense} == {"better"} and dense[0]["share_dissimilar"] == 2.9
    table = dose.dose_markdown(rows)
    assert "| mini | 3.30 / 0.34 / 0.34 | dissimilar | +0.010 [-0.020, +0.040] | 2 of 3 | no difference shown |" in table
    assert dose.dose_csv(rows).splitlines()[0].startswith("world,share_dynamic")
    text = dose.summary_sentences(rows)
    assert text.startswith("At KITTI's traffic (mini: dissimilarly moving vehicles 0.34 %")
    assert "traffic_dense (2.90 %): -0.050 (better)" in text


def test_mean_curves_average_the_common_steps_and_find_too_near(tmp_path):
    runs = []
    for k, values in enumerate(([0.3, -0.2, 0.05], [0.1, -0.1])):
        folder = tmp_path / f"run{k}" / "dvclive" / "plots" / "metrics" / "val" / "dissimilar"
        folder.mkdir(parents=True)
        (folder / "bias.tsv").write_text("step\tbias\n" + "".join(f"{144 * i}\t{v}\n" for i, v in enumerate(values)))
        runs.append(tmp_path / f"run{k}")
    curve = dose.mean_curves(runs, "val/dissimilar/bias")
    assert curve == [(0, pytest.approx(0.2)), (144, pytest.approx(-0.15))]
    assert dose.mean_curves([tmp_path / "none"], "val/dissimilar/bias") is None
    rows = dose.dose_rows([("mini", {"dynamic": 3.0, "dissimilar": 0.4, "similar": 0.3}, _paired(0.0, -0.1, 0.1))])
    text = dose.summary_sentences(rows, {"mini": {"baseline2_weighted": runs}}, {"baseline2_weighted": "w/o Ol. m."})
    assert "put more than 10 % too near by w/o Ol. m. on mini (bias -0.150 at step 144)" in text
