"""The claims scorecard's verdict rule (dipe.report.claims) on hand-made metrics: each verdict is
reached, by the rule its docstring states."""

from __future__ import annotations

import pytest

from dipe.report.claims import (CLAIMS, Evidence, build_scorecard, claims_section,
                                interval_verdict, paired_verdict, read_scorecard,
                                scorecard_markdown, t_quantile, threshold_verdict, write_scorecard)


def test_paired_verdicts_take_the_t_interval_of_the_mean_difference():
    verdict, mean, interval = paired_verdict([0.20, 0.22, 0.21], [0.25, 0.26, 0.27], -1)
    assert verdict == "reproduced" and mean == pytest.approx(-0.05)
    # sd of (-0.05, -0.04, -0.06) = 0.01; half width t(2) * 0.01 / sqrt(3)
    assert interval[1] - mean == pytest.approx(4.303 * 0.01 / 3 ** 0.5)
    assert paired_verdict([0.30, 0.31], [0.25, 0.255], -1)[0] == "contradicted"
    assert paired_verdict([0.20, 0.30, 0.25], [0.25, 0.25, 0.25], -1)[0] == "inconclusive"
    assert paired_verdict([0.2], [0.3], -1)[0] == "not testable"
    with pytest.raises(ValueError):
        paired_verdict([0.1, 0.2], [0.1], -1)


def test_interval_and_threshold_verdicts():
    assert interval_verdict((0.1, 0.2), (0.3, 0.4), -1) == "reproduced"
    assert interval_verdict((0.1, 0.2), (0.3, 0.4), +1) == "contradicted"
    assert interval_verdict((0.1, 0.35), (0.3, 0.4), -1) == "inconclusive"
    assert interval_verdict(None, (0.3, 0.4), -1) == "not testable"
    assert threshold_verdict((0.4, 0.6), 1.0, -1) == "reproduced"
    assert threshold_verdict((1.2, 4.0), 1.0, -1) == "contradicted"
    assert threshold_verdict((0.8, 1.2), 1.0, -1) == "inconclusive"
    assert t_quantile(2) == pytest.approx(4.303) and t_quantile(100) == pytest.approx(1.96)


def _eigen(abs_rel: float, lo: float, hi: float) -> dict:
    return {"metrics": {"abs_rel": abs_rel}, "intervals": {"abs_rel": [lo, hi]}}


def _evidence(dipe: list[float], ablation: list[float]) -> Evidence:
    eigen = {}
    seeds = {"dipe": [], "baseline2_weighted": []}
    for seed, (a, b) in enumerate(zip(dipe, ablation)):
        name_a = "dipe" if seed == 0 else f"dipe_seed{seed}"
        name_b = "baseline2_weighted" if seed == 0 else f"baseline2_weighted_seed{seed}"
        eigen[name_a], eigen[name_b] = _eigen(a, a - 0.02, a + 0.02), _eigen(b, b - 0.02, b + 0.02)
        seeds["dipe"].append((seed, name_a))
        seeds["baseline2_weighted"].append((seed, name_b))
    eigen["baseline2_fullres_outlier"] = _eigen(0.40, 0.38, 0.42)
    return Evidence(metrics={"eigen": eigen}, seeds=seeds)


def _verdict(rows, claim_id: str) -> str:
    return next(r.verdict for r in rows if r.id == claim_id)


def test_the_scorecard_reaches_every_verdict_on_hand_made_metrics(tmp_path):
    better = build_scorecard(_evidence([0.20, 0.21, 0.19], [0.25, 0.26, 0.24]))
    worse = build_scorecard(_evidence([0.30, 0.31, 0.29], [0.25, 0.26, 0.24]))
    mixed = build_scorecard(_evidence([0.20, 0.30, 0.25], [0.25, 0.25, 0.25]))
    assert _verdict(better, "table3.outlier") == "reproduced"
    assert _verdict(worse, "table3.outlier") == "contradicted"
    assert _verdict(mixed, "table3.outlier") == "inconclusive"
    assert _verdict(better, "table4.dynamic") == "not testable"  # no region metrics at all
    assert _verdict(better, "mechanism.outlier_band") == "not testable"  # no truth
    # weighted (0.20) against full resolution (0.40), one run each: the direction, no verdict
    assert _verdict(better, "table3.weighted_vs_fullres") == "inconclusive"
    assert "points as claimed; one run per row decides nothing" in next(
        r.ours for r in better if r.id == "table3.weighted_vs_fullres")
    # one seed of DiPE and its ablation: disjoint bootstrap intervals decide nothing either
    single = build_scorecard(_evidence([0.20], [0.30]))
    row = next(r for r in single if r.id == "table3.outlier")
    assert row.verdict == "inconclusive" and row.evidence == "single runs" and "points as claimed" in row.ours
    assert len(better) == len(CLAIMS)
    markdown = scorecard_markdown(better, "smoke")
    assert markdown.count("\n| ") == len(CLAIMS) + 1 and "Verdicts:" in markdown
    write_scorecard(better, tmp_path)
    assert read_scorecard(tmp_path / "claims.csv") == better
    section = claims_section(tmp_path / "claims.csv", ["table3."])
    assert section.count("\n") == 2 + 2 and "**reproduced**" in section
    assert "appears after" in claims_section(tmp_path / "absent.csv", ["table3."])


def test_truth_claims_read_the_mechanism():
    truth = {"mechanism": {"test": {
        "kept": {"outlier": {"background": {"share": 0.87, "interval": [0.86, 0.88]},
                             "dynamic": {"share": 0.5, "interval": [0.45, 0.55]},
                             "dissimilar": {"share": 0.47, "interval": [0.40, 0.53]},
                             "similar": {"share": 0.5, "interval": [0.46, 0.52]}},
                 "auto": {"similar": {"share": 0.12, "interval": [0.10, 0.14]}}},
        "optimum": {"dissimilar": {"median": 0.47, "q25": 0.44, "q75": 0.50, "regions": 9},
                    "similar": {"median": 1.1, "q25": 0.9, "q75": 4.0, "regions": 3}}}}}
    rows = build_scorecard(Evidence(metrics={}, truth=truth))
    assert _verdict(rows, "mechanism.outlier_band") == "reproduced"
    assert _verdict(rows, "mechanism.oncoming_nearer") == "reproduced"
    assert _verdict(rows, "mechanism.similar_farther") == "inconclusive"  # quartiles straddle 1
    assert _verdict(rows, "mechanism.automask_similar") == "reproduced"


def _regions(dorn_bias: float, dipe: list[float], ablation: list[float]) -> Evidence:
    """Region metrics: DiPE and its ablation's dissimilar / dynamic δ<1.25 over seeds, the
    depth-supervised row's bias."""
    regions, seeds = {}, {"dipe": [], "baseline2_weighted": []}
    for seed, (a, b) in enumerate(zip(dipe, ablation)):
        for variant, value in (("dipe", a), ("baseline2_weighted", b)):
            name = variant if seed == 0 else f"{variant}_seed{seed}"
            regions[name] = {"regions": {r: {"metrics": {"a1": value}, "bias": {"median_log_ratio": -0.2}}
                                         for r in ("dynamic", "dissimilar", "background")}}
            seeds[variant].append((seed, name))
    regions["dorn"] = {"regions": {r: {"metrics": {"a1": 0.9}, "bias": {"median_log_ratio": dorn_bias}}
                                   for r in ("dynamic", "dissimilar", "background")}}
    return Evidence(metrics={"regions": regions}, seeds=seeds)


def test_claims_on_moving_objects_need_rows_that_learned_them():
    learned = build_scorecard(_regions(0.05, [0.70, 0.72, 0.71], [0.65, 0.66, 0.64]))
    unlearned = build_scorecard(_regions(0.25, [0.70, 0.72, 0.71], [0.65, 0.66, 0.64]))
    assert _verdict(learned, "table4.dissimilar") == "reproduced"
    row = next(r for r in unlearned if r.id == "table4.dissimilar")
    assert row.verdict == "not testable" and "even the depth-supervised row's dissimilar bias is +0.250" in row.ours
    assert _verdict(unlearned, "bias.oncoming_closer_without_outlier") == "not testable"
    assert _verdict(learned, "bias.oncoming_closer_without_outlier") == "reproduced"  # -0.2 in every seed
