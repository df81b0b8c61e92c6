"""The study: DiPE against its ablation per seed, paired, with the oracle mask and two references.

Each seed's DiPE and DiPE w/o outlier masking start from the same weights and see the same data
order (``train.seed`` draws both), so their difference per seed is the effect with the seed's
luck taken out. Per region and measure (abs rel; the bias, the signed median log ratio, + = too
far) :func:`paired_differences` gives the per-seed differences DiPE − ablation, their mean, a 95 %
Student-t interval over seeds and the number of seeds in which DiPE is better (a lower abs rel, a
bias nearer 0). :func:`verdict` reads the interval: better, worse, or no difference shown.

Runs are named ``<variant>_seed<N>`` (``study.paired`` × ``study.seeds``; ``study.single`` rows at
seed 0); their evaluations are ``<results>/metrics/{eigen,regions}/<run>.json``. Pure functions
on loaded JSON, plus :func:`load_study` and :func:`write_study`.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

__all__ = ["STUDY_REGIONS", "MEASURES", "T_975", "run_name", "t_interval", "region_value",
           "paired_differences", "verdict", "load_study", "study_rows", "paired_markdown",
           "rows_markdown", "paired_csv", "rows_csv", "write_study"]

STUDY_REGIONS = ("all", "background", "dynamic", "similar", "dissimilar")
"""The regions the study compares: ``all`` is the Eigen protocol's, the others Table IV's."""

MEASURES = ("abs_rel", "bias")
"""abs rel (lower is better) and the median log ratio ``log(pred/gt)`` (nearer 0 is better)."""

T_975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
         2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086)
"""The 0.975 quantile of Student's t with 1..20 degrees of freedom (a two-sided 95 % interval)."""

Z_975 = 1.960  # beyond 20 degrees of freedom


def run_name(variant: str, seed: int) -> str:
    """The study's run of ``variant`` at ``seed``: ``<variant>_seed<seed>``."""
    return f"{variant}_seed{int(seed)}"


def t_interval(values: Sequence[float]) -> tuple[float, float, float] | None:
    """``(mean, low, high)``: the mean and its two-sided 95 % Student-t interval; None for fewer
    than two values."""
    n = len(values)
    if n < 2:
        return None
    mean = sum(values) / n
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    quantile = T_975[n - 2] if n - 1 <= len(T_975) else Z_975
    half = quantile * std / math.sqrt(n)
    return mean, mean - half, mean + half


def region_value(eigen: Mapping[str, Any] | None, regions: Mapping[str, Any] | None,
                 region: str, measure: str) -> float | None:
    """One number of a run: ``region`` ``all`` from its Eigen evaluation, the others from its
    region evaluation; ``measure`` abs_rel or bias (median log ratio). None where missing."""
    if region == "all":
        if not eigen:
            return None
        if measure == "abs_rel":
            return float(eigen["metrics"]["abs_rel"])
        return float(eigen["bias"]["median_log_ratio"]) if eigen.get("bias") else None
    entry = (regions or {}).get("regions", {}).get(region)
    if not entry or entry.get("metrics") is None:
        return None
    if measure == "abs_rel":
        return float(entry["metrics"]["abs_rel"])
    return float(entry["bias"]["median_log_ratio"]) if entry.get("bias") else None


def _better(measure: str, difference: float, dipe: float, ablation: float) -> bool:
    if measure == "abs_rel":
        return difference < 0
    return abs(dipe) < abs(ablation)


def paired_differences(evaluations: Mapping[str, Mapping[str, Any]], method: str, ablation: str,
                       seeds: Sequence[int]) -> dict[str, dict[str, dict[str, Any]]]:
    """region -> measure -> ``{"seeds", "differences", "mean", "low", "high", "better", "n"}``
    of ``method`` − ``ablation`` over the seeds where both were evaluated.

    ``evaluations``: run name -> ``{"eigen": json | None, "regions": json | None}``. For the
    bias the difference is of the absolute values, ``|bias(method)| − |bias(ablation)|`` (negative:
    the method errs less in either direction), and ``better`` counts seeds with a smaller one."""
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for region in STUDY_REGIONS:
        out[region] = {}
        for measure in MEASURES:
            used, differences, better = [], [], 0
            for seed in seeds:
                a = evaluations.get(run_name(method, seed), {})
                b = evaluations.get(run_name(ablation, seed), {})
                value_a = region_value(a.get("eigen"), a.get("regions"), region, measure)
                value_b = region_value(b.get("eigen"), b.get("regions"), region, measure)
                if value_a is None or value_b is None:
                    continue
                difference = value_a - value_b if measure == "abs_rel" else abs(value_a) - abs(value_b)
                used.append(int(seed))
                differences.append(difference)
                better += _better(measure, difference, value_a, value_b)
            interval = t_interval(differences)
            out[region][measure] = {
                "seeds": used, "differences": differences, "n": len(used), "better": better,
                "mean": (sum(differences) / len(differences)) if differences else None,
                "low": interval[1] if interval else None, "high": interval[2] if interval else None,
            }
    return out


def verdict(entry: Mapping[str, Any]) -> str:
    """``better`` (the interval lies below 0), ``worse`` (above 0), ``no difference shown``
    (it spans 0), or ``too few seeds``."""
    if entry.get("low") is None:
        return "too few seeds"
    if entry["high"] < 0:
        return "better"
    if entry["low"] > 0:
        return "worse"
    return "no difference shown"


def load_study(results_dir: str | Path, runs: Sequence[str]) -> dict[str, dict[str, Any]]:
    """run -> ``{"eigen": json | None, "regions": json | None}`` from ``results_dir/metrics``."""
    base = Path(results_dir) / "metrics"
    out: dict[str, dict[str, Any]] = {}
    for run in runs:
        entry: dict[str, Any] = {}
        for protocol in ("eigen", "regions"):
            path = base / protocol / f"{run}.json"
            entry[protocol] = json.loads(path.read_text()) if path.is_file() else None
        out[run] = entry
    return out


def study_rows(evaluations: Mapping[str, Mapping[str, Any]], groups: Mapping[str, Sequence[str]]
               ) -> list[dict[str, Any]]:
    """One row per study variant: per region and measure the mean and the sample standard
    deviation over its evaluated runs (``groups``: variant -> its run names)."""
    rows = []
    for variant, runs in groups.items():
        row: dict[str, Any] = {"variant": variant, "runs": 0}
        label = None
        for region in STUDY_REGIONS:
            for measure in MEASURES:
                values = []
                for run in runs:
                    entry = evaluations.get(run, {})
                    value = region_value(entry.get("eigen"), entry.get("regions"), region, measure)
                    if value is not None:
                        values.append(value)
                    label = label or (entry.get("eigen") or entry.get("regions") or {}).get("label")
                n = len(values)
                mean = sum(values) / n if n else None
                std = (math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else None)
                row[f"{region}/{measure}"] = (mean, std, n)
                row["runs"] = max(row["runs"], n)
        row["label"] = label or variant
        rows.append(row)
    return rows


def _cell(mean: float | None, std: float | None, signed: bool = False) -> str:
    if mean is None:
        return "—"
    text = f"{mean:+.3f}" if signed else f"{mean:.3f}"
    return text + (f" ± {std:.3f}" if std is not None else "")


def rows_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The study's Table IV: abs rel and bias per region, mean ± std over each row's seeds."""
    head = ["Method", "seeds"] + [f"{r} abs rel" for r in STUDY_REGIONS] + \
        [f"{r} bias" for r in STUDY_REGIONS if r != "all"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        cells = [row["label"], str(row["runs"])]
        cells += [_cell(*row[f"{r}/abs_rel"][:2]) for r in STUDY_REGIONS]
        cells += [_cell(*row[f"{r}/bias"][:2], signed=True) for r in STUDY_REGIONS if r != "all"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def paired_markdown(paired: Mapping[str, Mapping[str, Mapping[str, Any]]], method_label: str,
                    ablation_label: str) -> str:
    """The paired-difference table: per region and measure the mean difference, its 95 % interval
    over seeds, the seeds where the method is better, and the verdict."""
    lines = [f"| Region | Measure | {method_label} − {ablation_label} (mean) | 95 % interval | "
             "better in | verdict |", "|---|---|---|---|---|---|"]
    for region, measures in paired.items():
        for measure, entry in measures.items():
            name = "abs rel" if measure == "abs_rel" else "|bias|"
            interval = ("—" if entry["low"] is None else f"[{entry['low']:+.3f}, {entry['high']:+.3f}]")
            mean = "—" if entry["mean"] is None else f"{entry['mean']:+.3f}"
            lines.append(f"| {region} | {name} | {mean} | {interval} | {entry['better']} of "
                         f"{entry['n']} | {verdict(entry)} |")
    return "\n".join(lines) + "\n"


def _csv(rows: Sequence[Sequence[Any]]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows(rows)
    return buffer.getvalue()


def paired_csv(paired: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> str:
    """The paired differences with every seed's value."""
    rows: list[list[Any]] = [["region", "measure", "n", "mean", "low", "high", "better", "verdict",
                              "seeds", "differences"]]
    for region, measures in paired.items():
        for measure, e in measures.items():
            rows.append([region, measure, e["n"], e["mean"], e["low"], e["high"], e["better"],
                         verdict(e), " ".join(map(str, e["seeds"])),
                         " ".join(f"{d:.6f}" for d in e["differences"])])
    return _csv(rows)


def rows_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    """The study's rows: per region and measure the mean, std and number of runs."""
    head = ["variant", "label"] + [f"{r}/{m}/{k}" for r in STUDY_REGIONS for m in MEASURES
                                   for k in ("mean", "std", "n")]
    out: list[list[Any]] = [head]
    for row in rows:
        out.append([row["variant"], row["label"]]
                   + [v for r in STUDY_REGIONS for m in MEASURES for v in row[f"{r}/{m}"]])
    return _csv(out)


def write_study(folder: str | Path, rows: Sequence[Mapping[str, Any]],
                paired: Mapping[str, Mapping[str, Mapping[str, Any]]], method_label: str,
                ablation_label: str) -> list[Path]:
    """``study_table_4.{md,csv}``, ``study_paired.{md,csv}`` in ``folder/tables`` and the compact
    ``folder/metrics/paired.json`` (per region and measure: mean, low, high, n), atomically."""
    from dipe.io import atomic_write_text

    folder = Path(folder)
    tables = folder / "tables"
    compact = {region: {measure: {k: e[k] for k in ("mean", "low", "high", "n", "better")}
                        for measure, e in measures.items()} for region, measures in paired.items()}
    written = [
        atomic_write_text(tables / "study_table_4.md", rows_markdown(rows)),
        atomic_write_text(tables / "study_table_4.csv", rows_csv(rows)),
        atomic_write_text(tables / "study_paired.md", paired_markdown(paired, method_label, ablation_label)),
        atomic_write_text(tables / "study_paired.csv", paired_csv(paired)),
        atomic_write_text(folder / "metrics" / "paired.json", json.dumps(compact, indent=1, sort_keys=True) + "\n"),
    ]
    return [Path(p) for p in written]


def paired_figure(paired: Mapping[str, Mapping[str, Mapping[str, Any]]], method_label: str,
                  ablation_label: str) -> Any:
    """Per measure a panel: per region each seed's difference (dots), their mean and 95 %
    interval (bar), and 0 (no effect); below 0 the method is better. A matplotlib Figure."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(MEASURES), figsize=(4.2 * len(MEASURES), 3.2), squeeze=False)
    for ax, measure in zip(axes[0], MEASURES):
        for i, region in enumerate(paired):
            entry = paired[region][measure]
            ax.scatter([i] * entry["n"], entry["differences"], s=14, color="0.45", zorder=3)
            if entry["low"] is not None:
                ax.errorbar([i + 0.18], [entry["mean"]], yerr=[[entry["mean"] - entry["low"]],
                            [entry["high"] - entry["mean"]]], fmt="o", color="C3", capsize=3, zorder=4)
        ax.axhline(0.0, color="black", linewidth=0.8)
        ax.set_xticks(range(len(paired)), list(paired), rotation=30)
        name = "abs rel" if measure == "abs_rel" else "|median log ratio|"
        ax.set_title(f"{name}: {method_label} − {ablation_label}", fontsize=9)
    fig.suptitle("Per seed (grey) and mean with 95 % interval (red); below 0: the method is better",
                 fontsize=9)
    fig.tight_layout()
    return fig
