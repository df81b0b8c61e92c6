"""python -m dipe compare: figures classed against the committed seed spread, claims compared,
the machine record written only when the results change, the expectation stated."""

from __future__ import annotations

import json

import pytest

from dipe.report.compare import (Figure, compare_figures, expectation, load_figures, record_machine,
                                 results_digest, seed_spreads, summary_lines)


def _eigen(path, run, abs_rel):
    path.mkdir(parents=True, exist_ok=True)
    (path / f"{run}.json").write_text(json.dumps({"metrics": {"abs_rel": abs_rel}}))


def test_rows_are_classed_by_the_committed_seed_spread(tmp_path):
    committed, ours = tmp_path / "committed", tmp_path / "ours"
    for run, value in (("dipe", 0.30), ("dipe_seed1", 0.32), ("dipe_seed2", 0.28), ("dorn", 0.25), ("old", 0.4)):
        _eigen(committed / "metrics" / "eigen", run, value)
    for run, value in (("dipe", 0.33), ("dipe_seed1", 0.32), ("dipe_seed2", 0.40), ("dorn", 0.26), ("new", 0.1)):
        _eigen(ours / "metrics" / "eigen", run, value)
    a, b = load_figures(committed), load_figures(ours)
    assert a[Figure("eigen", "dipe", "abs_rel")] == 0.30
    assert seed_spreads(a)[("eigen", "dipe", "abs_rel")] == pytest.approx(0.02)  # std of .30 .32 .28
    status = {r.figure.run: r.status for r in compare_figures(a, b)}
    assert status == {"dipe": "within the seed spread",          # 0.03 <= 2 x 0.02
                      "dipe_seed1": "identical",
                      "dipe_seed2": "outside the seed spread",   # 0.12 > 0.04
                      "dorn": "differs (no seed spread)", "old": "missing here", "new": "new here"}
    lines = summary_lines(compare_figures(a, b), [("c", "a claim", "reproduced", "inconclusive")])
    assert lines[0].startswith("6 figures: ") and "1 identical" in lines[0]
    assert lines[-1] == "1 claims: 0 with the same verdict, changed: c reproduced -> inconclusive"


def test_the_machine_record_changes_only_with_the_results(tmp_path):
    _eigen(tmp_path / "metrics" / "eigen", "dipe", 0.3)
    assert record_machine(tmp_path)
    record = json.loads((tmp_path / "machine.json").read_text())
    assert record["results_digest"] == results_digest(tmp_path) and "torch_cpu_capability" in record["machine"]
    before = (tmp_path / "machine.json").stat().st_mtime_ns
    assert not record_machine(tmp_path)  # the same results: the record stays as it was
    assert (tmp_path / "machine.json").stat().st_mtime_ns == before
    _eigen(tmp_path / "metrics" / "eigen", "dipe", 0.31)
    assert record_machine(tmp_path)


def test_the_expectation_says_whether_digits_can_match():
    pinned = {"cpu": "AMD EPYC", "torch": "2.13.0+cpu", "torch_cpu_capability": "AVX2", "kernels": "avx2"}
    assert "identical digits are expected" in expectation({"machine": pinned}, dict(pinned, cpu="Intel Xeon"))
    native = dict(pinned, torch_cpu_capability="AVX512", kernels="native")
    assert "compare against the seed spread" in expectation({"machine": pinned}, native)
    assert "record no machine" in expectation(None, pinned)
