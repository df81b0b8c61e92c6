"""The claims scorecard: each of the paper's claims, the measurement that tests it, our figures
and a verdict computed by a stated rule.

Verdicts (:data:`VERDICTS`):

- ``reproduced`` / ``contradicted``: the measurement's 95 % interval lies wholly on the claimed /
  the opposite side (of zero for a difference, of the threshold for a measured quantity);
- ``inconclusive``: the interval holds both sides (within the seed spread or the interval);
- ``not testable``: this profile's results lack a row or a measurement the claim needs.

A claim about a region of moving objects is judged only where the rows have learned that region:
the depth-supervised (DORN-style) row's bias there (median log ratio) within ±:data:`LEARNED_BIAS`
on the test split; otherwise it is ``not testable`` and says why (a verdict from rows that still
see through the moving vehicles would be about the training's length, not the method).

Where the intervals come from, by evidence:

- *seeds*: rows trained with several seeds that share initial weights and data order across
  rows are compared **paired**, seed by seed; the interval is the mean paired difference ± the
  t quantile (95 %, n - 1 degrees of freedom) times its standard error. Two or more pairs needed;
- *single runs*: one run per row. A run's bootstrap interval over test images holds no training
  noise, and a change of seed (or of CPU kernels) moves these rows as far as the claims' effects,
  so one run per row decides nothing: the scorecard gives the direction the two runs point in
  (as claimed, or against the claim) and the verdict ``inconclusive``;
- *truth*: measurements on the synthetic world's truth (``results/metrics/truth``), free of
  training noise; intervals are bootstrap intervals over frames, or the pixel-weighted quartiles
  of the photometric optimum over object instances.

:func:`build_scorecard` takes the loaded results (:class:`Evidence`); :func:`scorecard_markdown`
and :func:`write_scorecard` render ``results/tables/claims.{md,csv}``.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from dipe.report.results import load_metrics, metric_interval, metric_value

__all__ = ["VERDICTS", "Claim", "Evidence", "paired_verdict", "interval_verdict",
           "threshold_verdict", "CLAIMS", "build_scorecard", "scorecard_markdown",
           "scorecard_csv", "write_scorecard", "load_evidence", "read_scorecard", "claims_section",
           "CLAIM_VARIANTS", "merge_scorecards"]

VERDICTS = ("reproduced", "contradicted", "inconclusive", "not testable")
LEARNED_BIAS = 0.10
"""The rows have learned a region when the depth-supervised row's |bias| there is at most this
(0.10: within about 10 % of the true depth)."""
SUPERVISED = "dorn"  # the depth-supervised row whose bias says whether a region is learned

# two-sided 95 % quantiles of Student's t for 1..10 degrees of freedom; beyond, the normal's
_T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
         9: 2.262, 10: 2.228}


def t_quantile(dof: int) -> float:
    """The 97.5 % quantile of Student's t with ``dof`` degrees of freedom (1.96 beyond 30)."""
    if dof < 1:
        raise ValueError(f"{dof} degrees of freedom: need at least 1")
    if dof in _T975:
        return _T975[dof]
    return 2.042 if dof <= 30 else 1.96


def _side(low: float, high: float, expected: int) -> str:
    """The verdict of an interval ``[low, high]`` of a quantity whose claimed sign is ``expected``."""
    if low > 0:
        return "reproduced" if expected > 0 else "contradicted"
    if high < 0:
        return "reproduced" if expected < 0 else "contradicted"
    return "inconclusive"


def paired_verdict(a: Sequence[float], b: Sequence[float],
                   expected: int) -> tuple[str, float | None, tuple[float, float] | None]:
    """Verdict on ``mean(a_i - b_i)`` having the sign ``expected`` (+1 / -1), paired by index:
    (verdict, mean difference, 95 % t interval). Fewer than two pairs: ``not testable``."""
    if len(a) != len(b):
        raise ValueError(f"paired samples of different sizes ({len(a)} and {len(b)})")
    diffs = [float(x) - float(y) for x, y in zip(a, b)]
    n = len(diffs)
    if n < 2:
        return "not testable", (diffs[0] if diffs else None), None
    mean = sum(diffs) / n
    sd = math.sqrt(sum((d - mean) ** 2 for d in diffs) / (n - 1))
    half = t_quantile(n - 1) * sd / math.sqrt(n)
    interval = (mean - half, mean + half)
    return _side(*interval, expected), mean, interval


def interval_verdict(a_interval: tuple[float, float] | None, b_interval: tuple[float, float] | None,
                     expected: int) -> str:
    """Verdict on ``a - b`` having the sign ``expected`` from two intervals: disjoint ones decide
    by their order, overlapping ones are ``inconclusive``; a missing one: ``not testable``."""
    if a_interval is None or b_interval is None:
        return "not testable"
    if a_interval[0] > b_interval[1]:
        return "reproduced" if expected > 0 else "contradicted"
    if a_interval[1] < b_interval[0]:
        return "reproduced" if expected < 0 else "contradicted"
    return "inconclusive"


def threshold_verdict(interval: tuple[float, float] | None, threshold: float, expected: int) -> str:
    """Verdict on a quantity lying above (``expected`` +1) or below (-1) ``threshold``, from its
    interval."""
    if interval is None:
        return "not testable"
    return _side(interval[0] - threshold, interval[1] - threshold, expected)


@dataclass(frozen=True)
class Claim:
    """One scorecard row."""

    id: str
    claim: str       # the paper's claim, in a sentence
    source: str      # where the paper makes it
    measurement: str  # what tests it here
    ours: str        # our figures
    verdict: str
    evidence: str    # seeds | single runs | truth | benchmark


@dataclass
class Evidence:
    """What the scorecard reads: metrics per protocol and variant (parsed JSON or None), the
    seeds of each seeded row (variant -> [(seed, variant)], the base first), the truth metrics
    and the efficiency benchmark (None where absent)."""

    metrics: Mapping[str, Mapping[str, Any]]
    seeds: Mapping[str, Sequence[tuple[int, str]]] = field(default_factory=dict)
    truth: Mapping[str, Any] | None = None
    efficiency: Mapping[str, Any] | None = None
    profile: str = ""

    def data(self, protocol: str, variant: str) -> Mapping[str, Any] | None:
        return (self.metrics.get(protocol) or {}).get(variant)

    def value(self, protocol: str, variant: str, metric: str, region: str | None = None,
              sequence: str | None = None) -> float | None:
        return metric_value(self.data(protocol, variant), metric, region, sequence)

    def interval(self, protocol: str, variant: str, metric: str, region: str | None = None,
                 sequence: str | None = None) -> tuple[float, float] | None:
        return metric_interval(self.data(protocol, variant), metric, region, sequence)

    def paired(self, protocol: str, a: str, b: str, metric: str,
               region: str | None = None) -> tuple[list[float], list[float], list[int]]:
        """The values of ``a`` and ``b`` on their shared seeds (seed order)."""
        seeds_a = dict(self.seeds.get(a, [(0, a)]))
        seeds_b = dict(self.seeds.get(b, [(0, b)]))
        xs, ys, used = [], [], []
        for seed in sorted(set(seeds_a) & set(seeds_b)):
            x = self.value(protocol, seeds_a[seed], metric, region)
            y = self.value(protocol, seeds_b[seed], metric, region)
            if x is not None and y is not None:
                xs.append(x), ys.append(y), used.append(seed)
        return xs, ys, used


def _fmt(value: float | None, digits: int = 3) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def _interval_text(interval: tuple[float, float] | None, digits: int = 3) -> str:
    return "" if interval is None else f" [{_fmt(interval[0], digits)}, {_fmt(interval[1], digits)}]"


# ------------------------------------------------------------------------------------------
# The claims
# ------------------------------------------------------------------------------------------
def _truth_test(ev: Evidence) -> Mapping[str, Any] | None:
    return ((ev.truth or {}).get("mechanism") or {}).get("test")


def _kept(ev: Evidence, mask: str, pattern: str) -> tuple[float | None, tuple[float, float] | None]:
    node = (((_truth_test(ev) or {}).get("kept") or {}).get(mask) or {}).get(pattern) or {}
    interval = node.get("interval")
    return node.get("share"), (tuple(interval) if interval else None)


def _claim_outlier_band(ev: Evidence) -> tuple[str, str, str]:
    bg, bg_i = _kept(ev, "outlier", "background")
    dis, dis_i = _kept(ev, "outlier", "dissimilar")
    dyn, _ = _kept(ev, "outlier", "dynamic")
    verdict = interval_verdict(dis_i, bg_i, -1)
    ours = (f"the band keeps {_fmt(bg, 2)}{_interval_text(bg_i, 2)} of the background's pairs, "
            f"{_fmt(dyn, 2)} of dynamic and {_fmt(dis, 2)}{_interval_text(dis_i, 2)} of "
            "dissimilarly moving vehicles'")
    return ours, verdict, "truth"


def _optimum(ev: Evidence, pattern: str) -> Mapping[str, Any]:
    return ((_truth_test(ev) or {}).get("optimum") or {}).get(pattern) or {}


def _claim_optimum(pattern: str, expected: int) -> Callable[[Evidence], tuple[str, str, str]]:
    def claim(ev: Evidence) -> tuple[str, str, str]:
        node = _optimum(ev, pattern)
        if node.get("median") is None:
            return "no truth measurement", "not testable", "truth"
        quartiles = (node["q25"], node["q75"])
        ours = (f"s* median {node['median']:.2f} (quartiles {node['q25']:.2f}–{node['q75']:.2f}, "
                f"{node['regions']} instances)")
        return ours, threshold_verdict(quartiles, 1.0, expected), "truth"
    return claim


def _claim_automask_similar(ev: Evidence) -> tuple[str, str, str]:
    auto, auto_i = _kept(ev, "auto", "similar")
    band, band_i = _kept(ev, "outlier", "similar")
    ours = (f"on similarly moving vehicles the auto-mask keeps {_fmt(auto, 2)}{_interval_text(auto_i, 2)} "
            f"of the pairs, the outlier band {_fmt(band, 2)}{_interval_text(band_i, 2)}")
    return ours, interval_verdict(auto_i, band_i, -1), "truth"


ONE_RUN = "one run per row decides nothing (a seed moves these rows as far)"


def _direction(difference: float, expected: int) -> str:
    """Which way a single run's difference points: as claimed or against the claim."""
    if difference == 0:
        return "no difference"
    return "points as claimed" if (difference > 0) == (expected > 0) else "points against the claim"


def learned(ev: Evidence, region: str) -> tuple[bool, str]:
    """Whether the rows have learned ``region``: the depth-supervised row's |bias| there at most
    :data:`LEARNED_BIAS` (test split); and the sentence saying so."""
    bias = ev.value("regions", SUPERVISED, "bias", region)
    if bias is None:
        return False, (f"the depth-supervised row ({SUPERVISED}) is not evaluated on the regions, "
                       f"so whether the rows have learned the {region} region is unknown")
    if abs(bias) > LEARNED_BIAS:
        return False, (f"not learned: even the depth-supervised row's {region} bias is {bias:+.3f} "
                       f"(|bias| > {LEARNED_BIAS:.2f}), so no row has learned that region yet")
    return True, f"the depth-supervised row's {region} bias {bias:+.3f}"


def _if_learned(region: str, measure: Callable[[Evidence], tuple[str, str, str]]
                ) -> Callable[[Evidence], tuple[str, str, str]]:
    """``measure``'s row where the rows have learned ``region`` (:func:`learned`), else ``not
    testable`` with the measurement and the reason."""
    def claim(ev: Evidence) -> tuple[str, str, str]:
        ours, verdict, kind = measure(ev)
        ok, why = learned(ev, region)
        if ok or verdict == "not testable":
            return (f"{ours}; {why}" if ok else ours), verdict, kind
        return f"{ours}; {why}", "not testable", kind
    return claim


def _seeded_claim(protocol: str, a: str, b: str, metric: str, region: str | None,
                  expected: int, what: str) -> Callable[[Evidence], tuple[str, str, str]]:
    """``a`` better than ``b`` (``expected`` the sign of a - b), paired over seeds, falling back
    to the two runs' bootstrap intervals when there is one seed."""
    def claim(ev: Evidence) -> tuple[str, str, str]:
        xs, ys, seeds = ev.paired(protocol, a, b, metric, region)
        if len(xs) >= 2:
            verdict, mean, interval = paired_verdict(xs, ys, expected)
            ours = (f"{what}: {a} − {b} = {mean:+.3f}{_interval_text(interval)} "
                    f"(mean over {len(xs)} paired seeds)")
            return ours, verdict, "seeds"
        va, vb = ev.value(protocol, a, metric, region), ev.value(protocol, b, metric, region)
        if va is None or vb is None:
            return f"{what}: {a} or {b} not evaluated", "not testable", "single runs"
        ours = (f"{what}: {a} {va:.3f}, {b} {vb:.3f}: {_direction(va - vb, expected)}; "
                f"{ONE_RUN}")
        return ours, "inconclusive", "single runs"
    return claim


def _claim_bias_without_outlier(ev: Evidence) -> tuple[str, str, str]:
    variant = "baseline2_weighted"
    runs = [v for _, v in ev.seeds.get(variant, [(0, variant)])]
    values = [ev.value("regions", v, "bias", "dissimilar") for v in runs]
    values = [v for v in values if v is not None]
    if not values:
        return "DiPE w/o Ol. m. not evaluated on the regions", "not testable", "seeds"
    if len(values) < 2:
        return (f"median log ratio {values[0]:+.3f} (one seed)", "not testable", "single runs")
    verdict, mean, interval = paired_verdict(values, [0.0] * len(values), -1)
    ours = (f"DiPE w/o Ol. m. on dissimilarly moving vehicles: median log(pred/GT) "
            f"{mean:+.3f}{_interval_text(interval)} over {len(values)} seeds (+ = too far)")
    return ours, verdict, "seeds"


def _claim_more_on_moving(ev: Evidence) -> tuple[str, str, str]:
    a, b = "dipe", "baseline2_weighted"
    dis_a, dis_b, seeds = ev.paired("regions", a, b, "a1", "dissimilar")
    bg_a, bg_b, seeds_bg = ev.paired("regions", a, b, "a1", "background")
    if len(seeds) < 2 or seeds != seeds_bg:
        return "needs two or more paired seeds of both rows", "not testable", "seeds"
    gains = [(x - y) - (u - v) for x, y, u, v in zip(dis_a, dis_b, bg_a, bg_b)]
    verdict, mean, interval = paired_verdict(gains, [0.0] * len(gains), +1)
    ours = (f"δ<1.25 gain of DiPE over its ablation on dissimilar minus that on background: "
            f"{mean:+.3f}{_interval_text(interval)} ({len(gains)} paired seeds)")
    return ours, verdict, "seeds"


def _claim_weighted_matches_fullres(ev: Evidence) -> tuple[str, str, str]:
    a, b = "dipe", "baseline2_fullres_outlier"
    va, vb = ev.value("eigen", a, "abs_rel"), ev.value("eigen", b, "abs_rel")
    if va is None or vb is None:
        return f"{a} or {b} not evaluated", "not testable", "single runs"
    ours = (f"Eigen abs rel: weighted (dipe) {va:.3f}, full resolution ({b}) {vb:.3f}: "
            f"{'points as claimed' if va <= vb else 'points against the claim'}; {ONE_RUN}")
    return ours, "inconclusive", "single runs"


def _claim_weighted_cheaper(ev: Evidence) -> tuple[str, str, str]:
    bench = ev.efficiency or {}
    rows = bench.get("rows") or []
    per_batch = bench.get("ratios") or {}
    if not rows or not per_batch:
        return "no efficiency benchmark in results/benchmarks/", "not testable", "benchmark"
    if any((r.get("height"), r.get("width")) != (192, 640) for r in rows):
        return "the efficiency benchmark was not run at 640×192 (--quick?)", "not testable", "benchmark"
    batch = max(per_batch, key=int)
    weighted = per_batch[batch]["weighted_over_full_resolution"]
    step, memory = float(weighted["time"]), float(weighted["memory"])
    verdict = "reproduced" if step < 1 and memory < 1 else (
        "contradicted" if step >= 1 and memory >= 1 else "inconclusive")
    ours = (f"weighted / full resolution at batch {batch}: step time {step:.2f}x, peak memory "
            f"{memory:.2f}x ({bench.get('clock', 'clock')}, medians of repeats)")
    return ours, verdict, "benchmark"


def _claim_odometry_robust(ev: Evidence) -> tuple[str, str, str]:
    rows = ["odom_dipe_2", "odom_dipe_3", "odom_dipe_5"]
    parts, disjoint, missing = [], False, False
    for sequence in ("09", "10"):
        intervals = [ev.interval("odometry", r, "ate_mean", sequence=sequence) for r in rows]
        values = [ev.value("odometry", r, "ate_mean", sequence=sequence) for r in rows]
        if any(i is None for i in intervals):
            missing = True
            continue
        parts.append(f"seq {sequence}: " + ", ".join(f"{v:.3f}" for v in values))
        for i, x in enumerate(intervals):
            for y in intervals[i + 1:]:
                disjoint |= interval_verdict(x, y, +1) != "inconclusive"
    if missing:
        return "an odometry row is not evaluated", "not testable", "single runs"
    direction = ("two rows' snippet intervals are disjoint: points against the claim" if disjoint
                 else "every two rows' snippet intervals overlap: points as claimed")
    return (f"ATE of 2 / 3 / 5 frames, " + "; ".join(parts) + f": {direction}; {ONE_RUN}",
            "inconclusive", "single runs")


@dataclass(frozen=True)
class ClaimSpec:
    id: str
    claim: str
    source: str
    measurement: str
    measure: Callable[[Evidence], tuple[str, str, str]]


CLAIMS: tuple[ClaimSpec, ...] = (
    ClaimSpec("mechanism.outlier_band", "Occluded and moving pixels have larger photometric "
              "errors than the static background, so the outlier band drops them",
              "Sec. III-B", "share of (pixel, source) pairs the band keeps at the true depth and "
              "ego-motion: dissimilarly moving vehicles below the background (test frames)",
              _claim_outlier_band),
    ClaimSpec("mechanism.oncoming_nearer", "The photometric error of an object moving toward "
              "the camera is minimised by a nearer depth", "Sec. III-A, Fig. 2",
              "photometric optimum s* of dissimilarly moving vehicles below 1 (its quartiles)",
              _claim_optimum("dissimilar", -1)),
    ClaimSpec("mechanism.similar_farther", "An object moving with the camera is pushed far "
              "away (\"dark holes\")", "Sec. III-A, Fig. 2",
              "photometric optimum s* of similarly moving vehicles above 1 (its quartiles)",
              _claim_optimum("similar", +1)),
    ClaimSpec("mechanism.automask_similar", "Auto-masking catches objects moving at the "
              "camera's speed, which the outlier band misses", "Sec. III-D",
              "kept share of similarly moving vehicles' pairs: auto-mask below the outlier band",
              _claim_automask_similar),
    ClaimSpec("bias.oncoming_closer_without_outlier", "Without outlier masking, oncoming "
              "vehicles are predicted too close", "Sec. I, Fig. 1",
              "median log(scaled prediction / GT) of DiPE w/o Ol. m. on dissimilarly moving "
              "vehicles below 0", _if_learned("dissimilar", _claim_bias_without_outlier)),
    ClaimSpec("table4.dynamic", "Outlier masking improves δ<1.25 on dynamic objects (+1.8 %)",
              "Table IV", "δ<1.25 on dynamic objects, DiPE − DiPE w/o Ol. m. above 0",
              _if_learned("dynamic", _seeded_claim("regions", "dipe", "baseline2_weighted", "a1",
                                                   "dynamic", +1, "dynamic δ<1.25"))),
    ClaimSpec("table4.dissimilar", "Outlier masking improves δ<1.25 on dissimilarly moving "
              "vehicles most (+2.9 %)", "Table IV",
              "δ<1.25 on dissimilarly moving vehicles, DiPE − DiPE w/o Ol. m. above 0",
              _if_learned("dissimilar", _seeded_claim("regions", "dipe", "baseline2_weighted", "a1",
                                                      "dissimilar", +1, "dissimilar δ<1.25"))),
    ClaimSpec("table4.more_on_moving", "Outlier masking helps dissimilarly moving vehicles "
              "more than the background (+2.9 % against +0.3 %)", "Table IV, Sec. I",
              "DiPE's δ<1.25 gain over its ablation on dissimilar minus on background above 0",
              _if_learned("dissimilar", _claim_more_on_moving)),
    ClaimSpec("table3.outlier", "DiPE beats DiPE w/o outlier masking on the Eigen split",
              "Table III (b)", "Eigen abs rel, DiPE − DiPE w/o Ol. m. below 0",
              _seeded_claim("eigen", "dipe", "baseline2_weighted", "abs_rel", None, -1,
                            "Eigen abs rel")),
    ClaimSpec("table3.weighted_vs_fullres", "The weighted multi-scale scheme matches or beats "
              "the full-resolution one", "Table III (b)",
              "Eigen abs rel of DiPE not above that of + F.r. m.s. + Ol. m. (disjoint intervals "
              "against it contradict)", _claim_weighted_matches_fullres),
    ClaimSpec("efficiency.weighted_cheaper", "... at a lower training cost", "Sec. III-C, IV-A",
              "step time and peak memory of the weighted scheme over the full-resolution one at "
              "640×192 (python -m benchmarks efficiency) below 1", _claim_weighted_cheaper),
    ClaimSpec("table4.stereo_vs_mono", "Stereo training (Monodepth2-S) suffers less from "
              "dynamic objects than monocular (Monodepth2-M)", "Table IV, Sec. IV-D",
              "abs rel on dynamic objects, Monodepth2-S − Monodepth2-M below 0",
              _if_learned("dynamic", _seeded_claim("regions", "monodepth2_s", "monodepth2_m", "abs_rel",
                                                   "dynamic", -1, "dynamic abs rel"))),
    ClaimSpec("table5.pose_inputs", "DiPE's odometry is robust to the pose network's input "
              "(2, 3 or 5 frames)", "Table V",
              "no two of the three rows' ATE intervals (sequences 09 and 10) disjoint",
              _claim_odometry_robust),
    ClaimSpec("table6.objects_vs_monodepth2", "On Cityscapes DiPE beats Monodepth2 remarkably "
              "on the objects", "Table VI", "objects' abs rel, DiPE − Monodepth2 below 0",
              _seeded_claim("cityscapes", "cs_dipe", "cs_monodepth2", "abs_rel", "objects", -1,
                            "objects abs rel")),
    ClaimSpec("table6.outlier", "On Cityscapes outlier masking helps the objects", "Table VI",
              "objects' abs rel, DiPE − DiPE w/o outlier masking below 0",
              _seeded_claim("cityscapes", "cs_dipe", "cs_dipe_no_outlier", "abs_rel", "objects",
                            -1, "objects abs rel")),
)


def build_scorecard(evidence: Evidence, claims: Sequence[ClaimSpec] = CLAIMS) -> list[Claim]:
    """Every claim's row, in order."""
    rows = []
    for spec in claims:
        ours, verdict, kind = spec.measure(evidence)
        if verdict not in VERDICTS:
            raise ValueError(f"claim {spec.id}: verdict {verdict!r} is not one of {VERDICTS}")
        rows.append(Claim(spec.id, spec.claim, spec.source, spec.measurement, ours, verdict, kind))
    return rows


RULE = ("Verdicts: *reproduced* / *contradicted* when the measurement's 95 % interval lies "
        "wholly on the claimed / the opposite side; *inconclusive* when it holds both, and for "
        "every comparison of single runs (one run per row decides nothing: their direction is "
        "given); *not testable* where this profile lacks the rows, or where a claim about moving "
        "objects meets rows that have not learned them (the depth-supervised row's |bias| on the "
        f"region above {LEARNED_BIAS:.2f}). Intervals: seeds — paired over seeds (t interval of the "
        "mean difference); truth — bootstrap over frames, or the quartiles over object instances, "
        "on the world's exact depth and motion; benchmark — both ratios below 1 (medians of repeats).")


def scorecard_markdown(rows: Sequence[Claim], profile: str = "") -> str:
    """The scorecard as Markdown: one row per claim, the rule below."""
    counts = {v: sum(r.verdict == v for r in rows) for v in VERDICTS}
    title = "# Claims scorecard" + (f" (profile `{profile}`)" if profile else "")
    lines = [title, "", ", ".join(f"{n} {v}" for v, n in counts.items()) + ".", "",
             "| Claim | Paper | Test | Ours | Evidence | Verdict |", "|---|---|---|---|---|---|"]
    for r in rows:
        cells = [r.claim, r.source, r.measurement, r.ours, r.evidence, f"**{r.verdict}**"]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    lines += ["", RULE, ""]
    return "\n".join(lines)


def scorecard_csv(rows: Sequence[Claim]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["id", "claim", "source", "measurement", "ours", "evidence", "verdict"])
    for r in rows:
        writer.writerow([r.id, r.claim, r.source, r.measurement, r.ours, r.evidence, r.verdict])
    return buffer.getvalue()


CLAIM_VARIANTS: dict[str, tuple[str, ...]] = {
    "eigen": ("dipe", "baseline2_weighted", "baseline2_fullres_outlier"),
    "regions": ("dipe", "baseline2_weighted", "monodepth2_s", "monodepth2_m", "dorn"),
    "odometry": ("odom_dipe_2", "odom_dipe_3", "odom_dipe_5"),
    "cityscapes": ("cs_dipe", "cs_monodepth2", "cs_dipe_no_outlier"),
}
"""The rows the claims read, per protocol (with the seed replicates of any of them)."""


def load_evidence(results_dir: str | Path, profile: str,
                  seeds: Mapping[str, Sequence[tuple[int, str]]]) -> Evidence:
    """Read the metrics files of :data:`CLAIM_VARIANTS` and their seed replicates from
    ``<results_dir>/metrics`` (and the truth and ``<results_dir>/benchmarks/efficiency.json``
    where present); an absent file reads as None (its claims: not testable)."""
    results_dir = Path(results_dir)
    metrics: dict[str, dict[str, Any]] = {}
    for protocol, variants in CLAIM_VARIANTS.items():
        wanted = set(variants) | {run for v in variants for _, run in seeds.get(v, [])}
        metrics[protocol] = {v: load_metrics(results_dir, protocol, v).data for v in sorted(wanted)}
    truth_path = results_dir / "metrics" / "truth" / f"{profile}.json"
    truth = json.loads(truth_path.read_text()) if truth_path.is_file() else None
    if truth is not None and truth.get("skipped"):
        truth = None
    efficiency_path = results_dir / "benchmarks" / "efficiency.json"
    efficiency = json.loads(efficiency_path.read_text()) if efficiency_path.is_file() else None
    return Evidence(metrics=metrics, seeds=seeds, truth=truth, efficiency=efficiency, profile=profile)


def read_scorecard(path: str | Path) -> list[Claim]:
    """The rows of a ``claims.csv`` (:func:`scorecard_csv`)."""
    with open(path, newline="") as handle:
        return [Claim(r["id"], r["claim"], r["source"], r["measurement"], r["ours"], r["verdict"],
                      r["evidence"]) for r in csv.DictReader(handle)]


def merge_scorecards(default: Sequence[Claim], study: Sequence[Claim]) -> list[tuple[Claim, bool]]:
    """The default run's claims in order, each that ``study`` also scored replaced by the study's
    row: ``[(claim, from_study)]``. The study's claims the default run lacks come last."""
    by_id = {claim.id: claim for claim in study}
    merged = [(by_id.get(claim.id, claim), claim.id in by_id) for claim in default]
    seen = {claim.id for claim in default}
    return merged + [(claim, True) for claim in study if claim.id not in seen]


def claims_section(path: str | Path, prefixes: Sequence[str]) -> str:
    """Markdown of the scorecard's claims whose id starts with one of ``prefixes`` (a notebook's
    opening), or a line saying the scorecard is not there yet."""
    path = Path(path)
    if not path.is_file():
        return f"The claims scorecard ({path.name}) appears after `python -m dipe claims`."
    rows = [r for r in read_scorecard(path) if r.id.startswith(tuple(prefixes))]
    lines = ["| Claim (paper) | Ours | Verdict |", "|---|---|---|"]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in (f"{r.claim} ({r.source})", r.ours))
              + f" | **{r.verdict}** ({r.evidence}) |" for r in rows]
    return "\n".join(lines) + "\n"


def write_scorecard(rows: Sequence[Claim], folder: str | Path, profile: str = "") -> list[Path]:
    """``claims.md`` and ``claims.csv`` in ``folder`` (atomically)."""
    from dipe.io import atomic_write_bytes

    folder = Path(folder)
    paths = [folder / "claims.md", folder / "claims.csv"]
    atomic_write_bytes(paths[0], scorecard_markdown(rows, profile).encode())
    atomic_write_bytes(paths[1], scorecard_csv(rows).encode())
    return paths
