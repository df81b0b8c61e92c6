"""The dose-response: DiPE − DiPE w/o outlier masking against how much of the traffic moves.

The study's paired contrast (:func:`dipe.report.study.paired_differences`) on several worlds that
differ only in their traffic (``study.worlds``, beside mini's KITTI-like world), each difference
set against the world's moving share of the training pixels (its traffic record,
``dipe.evaluate.traffic``). And the validation curves of the vehicles' bias over the training
steps, per world and row, mean over the seeds: whether the ablation ever puts oncoming vehicles
too near (a negative bias), as the paper's Fig. 1 shows on KITTI.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any, Mapping, Sequence

from dipe.report.curves import load_curve
from dipe.report.study import MEASURES, STUDY_REGIONS, verdict

__all__ = ["DOSE_SHARES", "world_shares", "dose_rows", "dose_markdown", "dose_csv", "dose_figure",
           "mean_curves", "bias_curves_figure", "CURVE_PATTERNS", "summary_sentences"]

DOSE_SHARES = ("dynamic", "dissimilar", "similar")
"""The moving shares of a world's training pixels the table gives (percent)."""
CURVE_PATTERNS = ("similar", "dissimilar")


def world_shares(traffic: Mapping[str, Any], split: str = "train") -> dict[str, float]:
    """A world's moving shares of ``split``'s pixels (percent), from its traffic record."""
    pixels = traffic["splits"][split]["pixels"]
    return {name: float(pixels[name]) for name in DOSE_SHARES}


def dose_rows(worlds: Sequence[tuple[str, Mapping[str, float], Mapping[str, Any]]]) -> list[dict[str, Any]]:
    """One row per world, region and measure: the world's name and shares, the paired
    difference's mean, 95 % interval, seeds, the seeds DiPE is better in, and the verdict.
    ``worlds``: (name, :func:`world_shares`, paired differences) in order of the dose."""
    rows = []
    for name, shares, paired in worlds:
        for region in STUDY_REGIONS:
            for measure in MEASURES:
                entry = paired[region][measure]
                rows.append({"world": name, **{f"share_{k}": v for k, v in shares.items()},
                             "region": region, "measure": measure, "mean": entry["mean"],
                             "low": entry["low"], "high": entry["high"], "n": entry["n"],
                             "better": entry["better"], "verdict": verdict(entry)})
    return rows


def _signed(value: float | None) -> str:
    return "—" if value is None else f"{value:+.3f}"


def dose_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The dose-response table: per world (its moving shares of the training pixels) and region,
    DiPE − ablation in abs rel and in |bias|, mean [95 % interval], seeds better, verdict."""
    lines = ["| World | moving / dissimilar / similar, % of training pixels | Region | abs rel: mean [95 %] | "
             "better in | verdict | \\|bias\\|: mean [95 %] | better in | verdict |",
             "|---|---|---|---|---|---|---|---|---|"]
    by_key = {(r["world"], r["region"], r["measure"]): r for r in rows}
    worlds = list(dict.fromkeys(r["world"] for r in rows))
    for world in worlds:
        for region in STUDY_REGIONS:
            cells = []
            for measure in MEASURES:
                r = by_key[(world, region, measure)]
                interval = "" if r["low"] is None else f" [{r['low']:+.3f}, {r['high']:+.3f}]"
                cells += [f"{_signed(r['mean'])}{interval}", f"{r['better']} of {r['n']}", r["verdict"]]
            first = by_key[(world, region, MEASURES[0])]
            shares = (f"{first['share_dynamic']:.2f} / {first['share_dissimilar']:.2f} / "
                      f"{first['share_similar']:.2f}")
            lines.append(f"| {world} | {shares} | {region} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def dose_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    """The dose-response rows as CSV (a header, then one line per world, region and measure)."""
    if not rows:
        return ""
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return out.getvalue()


def dose_figure(rows: Sequence[Mapping[str, Any]], regions: Sequence[str] = ("all", "dynamic", "similar", "dissimilar"),
                share: str = "dissimilar") -> Any:
    """Per measure a panel: per region DiPE − ablation (mean, 95 % interval) against the worlds'
    ``share`` of the training pixels (log axis); below 0 DiPE is better. A matplotlib Figure."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(MEASURES), figsize=(5.0 * len(MEASURES), 3.4), squeeze=False)
    for ax, measure in zip(axes[0], MEASURES):
        for k, region in enumerate(regions):
            points = [r for r in rows if r["region"] == region and r["measure"] == measure and r["mean"] is not None]
            if not points:
                continue
            x = [r[f"share_{share}"] * (1 + 0.03 * (k - len(regions) / 2)) for r in points]
            y = [r["mean"] for r in points]
            low = [r["mean"] - (r["low"] if r["low"] is not None else r["mean"]) for r in points]
            high = [(r["high"] if r["high"] is not None else r["mean"]) - r["mean"] for r in points]
            ax.errorbar(x, y, yerr=[low, high], fmt="o-", capsize=3, label=region, color=f"C{k}")
        ax.axhline(0.0, color="black", linewidth=0.8)
        ax.set_xscale("log")
        ax.set_xlabel(f"{share} vehicles, % of the training pixels")
        name = "abs rel" if measure == "abs_rel" else "|median log ratio|"
        ax.set_title(f"DiPE − DiPE w/o Ol. m.: {name}", fontsize=9)
    axes[0][-1].legend(fontsize=7)
    fig.suptitle("Mean and 95 % interval over paired seeds; below 0: outlier masking helps", fontsize=9)
    fig.tight_layout()
    return fig


def mean_curves(run_dirs: Sequence[str | Path], metric: str) -> list[tuple[int, float]] | None:
    """``metric``'s validation curve averaged over ``run_dirs`` at the steps all of them logged
    (None when none has it)."""
    curves = [dict(c) for c in (load_curve(d, metric) for d in run_dirs) if c]
    if not curves:
        return None
    steps = sorted(set.intersection(*(set(c) for c in curves)))
    return [(step, sum(c[step] for c in curves) / len(curves)) for step in steps]


def bias_curves_figure(worlds: Mapping[str, Mapping[str, Sequence[str | Path]]],
                       labels: Mapping[str, str]) -> Any:
    """One panel per world and vehicle pattern: the validation bias over the training steps of
    each row (mean over its runs), 0 and ±0.10 marked; below 0: predicted too near.
    ``worlds``: world -> row -> its run folders; ``labels``: row -> label."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(CURVE_PATTERNS), len(worlds), figsize=(3.6 * len(worlds), 5.0),
                             squeeze=False, sharex=True)
    for j, (world, rows) in enumerate(worlds.items()):
        for i, pattern in enumerate(CURVE_PATTERNS):
            ax = axes[i][j]
            for k, (row, run_dirs) in enumerate(rows.items()):
                curve = mean_curves(run_dirs, f"val/{pattern}/bias")
                if curve:
                    steps, values = zip(*curve)
                    ax.plot(steps, values, color=f"C{k}", label=f"{labels.get(row, row)} ({len(run_dirs)} seeds)")
            ax.axhline(0.0, color="black", linewidth=0.8)
            for limit in (-0.10, 0.10):
                ax.axhline(limit, color="0.6", linestyle="--", linewidth=0.7)
            ax.set_title(f"{world}: {pattern}ly moving, validation bias", fontsize=8)
            if i == len(CURVE_PATTERNS) - 1:
                ax.set_xlabel("step")
    axes[0][0].legend(fontsize=6)
    fig.suptitle("Median log(predicted / true depth) on validation: + too far, − too near", fontsize=9)
    fig.tight_layout()
    return fig


def _phrase(row: Mapping[str, Any]) -> str:
    if row["mean"] is None:
        return "not measured yet (no seed with both runs learned)"
    interval = "" if row["low"] is None else f" [{row['low']:+.3f}, {row['high']:+.3f}]"
    return f"{row['mean']:+.3f}{interval} ({row['verdict']}, DiPE better in {row['better']} of {row['n']} seeds)"


def summary_sentences(rows: Sequence[Mapping[str, Any]],
                      curves: Mapping[str, Mapping[str, Sequence[str | Path]]] | None = None,
                      labels: Mapping[str, str] | None = None) -> str:
    """A few plain sentences from the dose-response rows: the contrast at the first (KITTI-like)
    world, how it moves with the dissimilarly moving share, and whether the ablation ever put the
    oncoming vehicles too near on validation. Every number is read from ``rows`` and the curves."""
    by_key = {(r["world"], r["region"], r["measure"]): r for r in rows}
    worlds = list(dict.fromkeys(r["world"] for r in rows))
    if not worlds:
        return "No world has paired runs yet."
    first = worlds[0]
    out = []
    share = by_key[(first, "all", "abs_rel")]["share_dissimilar"]
    out.append(f"At KITTI's traffic ({first}: dissimilarly moving vehicles {share:.2f} % of the training "
               f"pixels), DiPE − DiPE w/o outlier masking is, in abs rel, "
               f"{_phrase(by_key[(first, 'dissimilar', 'abs_rel')])} on the dissimilarly moving vehicles, "
               f"{_phrase(by_key[(first, 'dynamic', 'abs_rel')])} on the dynamic objects and "
               f"{_phrase(by_key[(first, 'all', 'abs_rel')])} on the Eigen pixels; in |bias| on the "
               f"dissimilarly moving vehicles {_phrase(by_key[(first, 'dissimilar', 'bias')])}.")
    if len(worlds) > 1:
        parts = []
        for region in ("dissimilar", "dynamic", "all"):
            trail = "; ".join(f"{w} ({by_key[(w, region, 'abs_rel')]['share_dissimilar']:.2f} %): "
                              f"{by_key[(w, region, 'abs_rel')]['mean']:+.3f} "
                              f"({by_key[(w, region, 'abs_rel')]['verdict']})" for w in worlds)
            parts.append(f"{region}: {trail}")
        out.append("As more of the traffic moves, the abs rel difference goes " + "; and ".join(
            f"on {part}" for part in parts) + ".")
        bias = "; ".join(f"{w}: {by_key[(w, 'dissimilar', 'bias')]['mean']:+.3f} "
                         f"({by_key[(w, 'dissimilar', 'bias')]['verdict']})" for w in worlds)
        out.append(f"In |bias| on the dissimilarly moving vehicles: {bias}.")
    if curves:
        near = []
        for world, rows_of in curves.items():
            for row, dirs in rows_of.items():
                curve = mean_curves(dirs, "val/dissimilar/bias")
                if curve and min(v for _, v in curve) < -0.10:
                    low = min(curve, key=lambda point: point[1])
                    near.append(f"{(labels or {}).get(row, row)} on {world} (bias {low[1]:+.3f} at step {low[0]})")
        out.append("On validation, the dissimilarly moving vehicles were put more than 10 % too near by "
                   + ", ".join(near) + "." if near else
                   "On validation, no row put the dissimilarly moving vehicles more than 10 % too near "
                   "at any step (mean over its seeds), in any world.")
    return " ".join(out)
