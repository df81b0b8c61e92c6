"""The study's paired differences against hand computation: per seed DiPE − ablation, the mean,
the Student-t interval over seeds, the seeds in which DiPE is better and the verdict; the
``study`` block's checks name the key."""

from __future__ import annotations

import json
import math

import pytest

from dipe.config import ConfigError, study_runs
from dipe.report.study import (load_study, paired_differences, run_name, study_rows, t_interval,
                               verdict, write_study)


def _evaluation(abs_rel: float, dissimilar: float, bias: float) -> dict:
    region = lambda a, b: {"metrics": {"abs_rel": a}, "bias": {"median_log_ratio": b}}  # noqa: E731
    return {"eigen": {"label": "x", "metrics": {"abs_rel": abs_rel}, "bias": {"median_log_ratio": 0.0}},
            "regions": {"regions": {"background": region(abs_rel, 0.0), "dynamic": region(dissimilar, bias),
                                    "similar": {"metrics": None, "bias": None},
                                    "dissimilar": region(dissimilar, bias)}}}


def test_t_interval_by_hand():
    mean, low, high = t_interval([1.0, 2.0, 3.0])
    # mean 2, sd 1, n 3: half width t(0.975, 2) = 4.303 times 1 / sqrt(3)
    assert mean == 2.0 and high - mean == pytest.approx(4.303 / math.sqrt(3))
    assert low == pytest.approx(2.0 - 4.303 / math.sqrt(3))
    assert t_interval([1.0]) is None


def test_paired_differences_by_hand():
    evaluations = {}
    ablation = [0.30, 0.32, 0.28]
    dipe = [0.25, 0.29, 0.27]  # better by 0.05, 0.03, 0.01
    for seed, (a, d) in enumerate(zip(ablation, dipe)):
        evaluations[run_name("abl", seed)] = _evaluation(0.2, a, bias=0.4)
        evaluations[run_name("dipe", seed)] = _evaluation(0.2 + 0.01 * seed, d, bias=-0.1 * (seed + 1))
    paired = paired_differences(evaluations, "dipe", "abl", [0, 1, 2, 3])  # seed 3 missing: skipped
    entry = paired["dissimilar"]["abs_rel"]
    assert entry["seeds"] == [0, 1, 2] and entry["n"] == 3
    assert entry["differences"] == pytest.approx([-0.05, -0.03, -0.01])
    assert entry["mean"] == pytest.approx(-0.03)
    half = 4.303 * 0.02 / math.sqrt(3)  # sd of (-0.05, -0.03, -0.01) is 0.02
    assert (entry["low"], entry["high"]) == pytest.approx((-0.03 - half, -0.03 + half))
    assert entry["better"] == 3 and verdict(entry) == "no difference shown"  # the interval spans 0
    # |bias|: 0.1, 0.2, 0.3 against 0.4 -> -0.3, -0.2, -0.1: better, and the interval below 0
    bias = paired["dissimilar"]["bias"]
    assert bias["differences"] == pytest.approx([-0.3, -0.2, -0.1]) and bias["better"] == 3
    assert verdict(bias) == "no difference shown"  # high = -0.2 + 0.248 > 0
    assert bias["high"] == pytest.approx(-0.2 + 4.303 * 0.1 / math.sqrt(3))
    # the Eigen abs rel: DiPE worse by 0, 0.01, 0.02
    assert paired["all"]["abs_rel"]["differences"] == pytest.approx([0.0, 0.01, 0.02])
    assert paired["all"]["abs_rel"]["better"] == 0
    # a region without pixels has no differences
    assert paired["similar"]["abs_rel"]["n"] == 0 and verdict(paired["similar"]["abs_rel"]) == "too few seeds"
    assert verdict({"low": 0.01, "high": 0.2}) == "worse" and verdict({"low": -0.2, "high": -0.01}) == "better"


def test_rows_and_files(tmp_path):
    for run, value in (("abl_seed0", 0.3), ("abl_seed1", 0.5), ("dipe_seed0", 0.2), ("dipe_seed1", 0.4)):
        for protocol in ("eigen", "regions"):
            path = tmp_path / "metrics" / protocol / f"{run}.json"
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(_evaluation(value, value, 0.1)[protocol]))
    runs = ["abl_seed0", "dipe_seed0", "abl_seed1", "dipe_seed1", "oracle_seed0"]
    evaluations = load_study(tmp_path, runs)
    assert evaluations["oracle_seed0"] == {"eigen": None, "regions": None}
    rows = study_rows(evaluations, {"abl": ["abl_seed0", "abl_seed1"], "dipe": ["dipe_seed0", "dipe_seed1"]})
    mean, std, n = rows[0]["dissimilar/abs_rel"]
    assert (mean, n) == (pytest.approx(0.4), 2) and std == pytest.approx(math.sqrt(0.02))
    paired = paired_differences(evaluations, "dipe", "abl", [0, 1])
    written = write_study(tmp_path, rows, paired, "DiPE", "ablation")
    assert [p.name for p in written] == ["study_table_4.md", "study_table_4.csv", "study_paired.md",
                                         "study_paired.csv", "paired.json"]
    compact = json.loads((tmp_path / "metrics" / "paired.json").read_text())
    assert compact["dissimilar"]["abs_rel"]["mean"] == pytest.approx(-0.1)
    assert "| dissimilar | abs rel | -0.100 |" in (tmp_path / "tables" / "study_paired.md").read_text()


def _params(**study):
    study.setdefault("worlds", {"profiles": [], "seeds": []})
    return {"variants": {"a": {}, "b": {}, "c": {}}, "profiles": {"study": {}, "dense": {}}, "study": study}


def test_the_study_block_is_checked():
    study = study_runs(_params(paired=["a", "b"], seeds=[0, 2], single=["c"]))
    assert study.runs == ["a_seed0", "b_seed0", "a_seed2", "b_seed2", "c_seed0"]
    assert study.groups() == {"a": ["a_seed0", "a_seed2"], "b": ["b_seed0", "b_seed2"], "c": ["c_seed0"]}
    assert study.worlds == () and study.world_groups() == {"a": [], "b": []}
    worlds = study_runs(_params(paired=["a", "b"], seeds=[0], worlds={"profiles": ["dense"], "seeds": [1, 2]}))
    assert worlds.worlds == ("dense",) and worlds.world_groups() == {"a": ["a_seed1", "a_seed2"], "b": ["b_seed1", "b_seed2"]}
    for bad, match in (({"paired": ["a"], "seeds": [0]}, "study.paired: expected"),
                       ({"paired": ["a", "x"], "seeds": [0]}, "study.paired: unknown variant 'x'"),
                       ({"paired": ["a", "b"], "seeds": [0, 0]}, "study.seeds: expected a list of distinct"),
                       ({"paired": ["a", "b"], "seeds": [0], "single": ["a"]}, "listed twice"),
                       ({"paired": ["a", "b"], "seeds": [0], "sead": 1}, "unknown key 'sead' in study"),
                       ({"paired": ["a", "b"], "seeds": [0], "worlds": {"profiles": ["dens"], "seeds": [0]}},
                        "study.worlds.profiles: unknown profile 'dens'.*dense"),
                       ({"paired": ["a", "b"], "seeds": [0], "worlds": {"profiles": ["dense"], "seeds": []}},
                        "study.worlds.seeds: expected a list"),
                       ({"paired": ["a", "b"], "seeds": [0], "worlds": {"profile": ["dense"]}},
                        r"study.worlds: expected \{profiles")):
        with pytest.raises(ConfigError, match=match):
            study_runs(_params(**bad))
