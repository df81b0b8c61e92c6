"""The learning probes of ``experiments/results/`` (written by ``experiments/probe_learning.py``): short
trainings that measured, every few steps, validation abs rel on the same weights, so that the
``mini`` recipe is chosen from measurement. Each probe is ``<name>.json`` with its settings
(variant, overrides) and rows ``{"step", "val40_eval", "valall_eval", "train_loss", ...}``."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from matplotlib.figure import Figure

from dipe.report.results import load_metrics, metric_value

__all__ = ["Probe", "load_probe", "load_probes", "probes_figure", "probes_markdown", "depth_bands_markdown",
           "headline_metrics", "run_comparison_markdown"]


@dataclass(frozen=True)
class Probe:
    """One probe: its file stem, variant, ``--set`` overrides and the (step, value) curve of
    validation abs rel on the loop's validation subset (BatchNorm in eval mode)."""

    name: str
    variant: str
    overrides: tuple[str, ...]
    steps: tuple[int, ...]
    abs_rel: tuple[float, ...]

    @property
    def final(self) -> float:
        return self.abs_rel[-1]

    @property
    def peak(self) -> float:
        """The worst value after step 0 (how far the curve swung up)."""
        return max(self.abs_rel[1:]) if len(self.abs_rel) > 1 else self.abs_rel[0]


def load_probe(path: str | Path) -> Probe:
    """The probe in ``path`` (a ``experiments/probe_learning.py`` JSON); a clear error otherwise."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
        rows = data["rows"]
        steps = tuple(int(r["step"]) for r in rows)
        values = tuple(float(r["val40_eval"]) for r in rows)
        variant = str(data["variant"])
        overrides = tuple(str(o) for o in data.get("overrides", []))
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{path}: not a probe written by experiments/probe_learning.py ({err})") from None
    if not rows or any(math.isnan(v) for v in values):
        raise ValueError(f"{path}: a probe needs at least one finite val40_eval row")
    return Probe(path.stem, variant, overrides, steps, values)


def load_probes(folder: str | Path, names: Sequence[str]) -> list[Probe]:
    """The probes ``<folder>/<name>.json`` in the order of ``names``; missing ones are an error
    naming the file."""
    folder = Path(folder)
    missing = [n for n in names if not (folder / f"{n}.json").is_file()]
    if missing:
        raise FileNotFoundError(f"{folder}: no probe file(s) " + ", ".join(f"{n}.json" for n in missing))
    return [load_probe(folder / f"{n}.json") for n in names]


def probes_figure(groups: dict[str, Sequence[Probe]], labels: dict[str, str] | None = None,
                  columns: int = 3) -> Figure:
    """One panel per group (title -> probes), ``columns`` panels a row, one line per probe
    (``labels[name]`` or its name): validation abs rel against the training step."""
    labels = labels or {}
    columns = max(1, min(columns, len(groups)))
    rows = -(-len(groups) // columns)
    fig = Figure(figsize=(4.2 * columns, 3.4 * rows), layout="constrained")
    axes = fig.subplots(rows, columns, squeeze=False).ravel()
    for ax in axes[len(groups):]:
        ax.set_visible(False)
    for ax, (title, probes) in zip(axes, groups.items()):
        for probe in probes:
            ax.plot(probe.steps, probe.abs_rel, marker="o", markersize=3,
                    label=labels.get(probe.name, probe.name))
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("training step")
        ax.set_ylabel("validation abs rel (40 samples)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return fig


def probes_markdown(probes: Sequence[Probe], labels: dict[str, str] | None = None) -> str:
    """A Markdown table: probe, variant, settings, abs rel at the start, the worst after it and
    at the end."""
    labels = labels or {}
    lines = ["| probe | variant | settings | start | worst after start | end (step) |",
             "|---|---|---|---|---|---|"]
    for p in probes:
        settings = ", ".join(o for o in p.overrides if not o.startswith("data.root=")) or "the profile's"
        lines.append(f"| {labels.get(p.name, p.name)} | `{p.variant}` | {settings} | {p.abs_rel[0]:.3f} "
                     f"| {p.peak:.3f} | {p.final:.3f} ({p.steps[-1]}) |")
    return "\n".join(lines)


def depth_bands_markdown(results: dict) -> str:
    """A Markdown table of ``experiments/probe_depth_bands.py``'s JSON: per run, the Eigen abs rel, each
    ground-truth depth band's contribution to it (they add up to it) with the band's median
    ``log(pred/gt)`` in brackets, and the raw depth of the bottom tenth of the rows against the
    whole image's median."""
    bands = results["bands_m"]
    names = [f"{bands[i]:g}-{bands[i + 1]:g} m" for i in range(len(bands) - 1)]
    lines = ["| run | abs rel | " + " | ".join(names) + " | raw depth: bottom rows / median |",
             "|---|---|" + "---|" * len(names) + "---|"]
    for run in results["runs"]:
        cells = [f"{b['abs_rel_contribution']:.3f} ({b['median_log_pred_over_gt']:+.2f})"
                 if b["median_log_pred_over_gt"] is not None else "-" for b in run["bands"]]
        lines.append(f"| `{run['variant']}` {run.get('label', '')} | {run['abs_rel']:.3f} | "
                     + " | ".join(cells)
                     + f" | {run['raw_depth_median_bottom_tenth']:.3g} / {run['raw_depth_median']:.3g} |")
    return "\n".join(lines)


def headline_metrics(eigen: dict, regions: dict | None = None) -> dict[str, float | None]:
    """A variant's headline figures from its metrics JSONs (``results/metrics/eigen/<v>.json``
    and, where it has one, ``results/metrics/regions/<v>.json``): ``eigen_abs_rel``,
    ``eigen_a1`` and ``background_abs_rel`` / ``dynamic_abs_rel``."""
    row = {"eigen_abs_rel": metric_value(eigen, "abs_rel"), "eigen_a1": metric_value(eigen, "a1")}
    if regions is not None:
        for region in ("background", "dynamic"):
            row[f"{region}_abs_rel"] = metric_value(regions, "abs_rel", region)
    return row


def run_comparison_markdown(earlier: dict, results_dir: str | Path) -> str:
    """This run's headline figures (read from ``<results_dir>/metrics/``) beside
    an earlier run's (``experiments/snapshot_run_metrics.py``'s JSON: ``commit``, ``machine``, ``rows``)
    for every variant both have: Eigen abs rel (this, earlier, this - earlier) and the regions'
    background and dynamic abs rel; a last line with the mean and the largest absolute Eigen
    difference."""
    lines = [f"| variant | Eigen abs rel: this run | {earlier['commit'][:7]} | difference "
             "| background: this / earlier | dynamic: this / earlier |",
             "|---|---|---|---|---|---|"]
    differences: dict[str, float] = {}
    for old in earlier["rows"]:
        variant = old["variant"]
        eigen = load_metrics(results_dir, "eigen", variant)
        if eigen.problem == "missing":
            continue
        if eigen.data is None:
            raise ValueError(f"{eigen.path}: {eigen.problem}")
        new = headline_metrics(eigen.data, load_metrics(results_dir, "regions", variant).data)
        differences[variant] = new["eigen_abs_rel"] - old["eigen_abs_rel"]
        cells = []
        for region in ("background", "dynamic"):
            key = f"{region}_abs_rel"
            cells.append(f"{new[key]:.3f} / {old[key]:.3f}" if key in new and key in old else "-")
        lines.append(f"| `{variant}` | {new['eigen_abs_rel']:.3f} | {old['eigen_abs_rel']:.3f} "
                     f"| {differences[variant]:+.3f} | " + " | ".join(cells) + " |")
    if not differences:
        raise ValueError(f"{Path(results_dir) / 'metrics'}: no Eigen metrics for any variant "
                         f"of {earlier['commit'][:7]}")
    worst = max(differences, key=lambda v: abs(differences[v]))
    mean = sum(abs(d) for d in differences.values()) / len(differences)
    lines.append(f"\nOver {len(differences)} variants the Eigen abs rel moved by {mean:.3f} on average "
                 f"(absolute), at most by {differences[worst]:+.3f} (`{worst}`).")
    return "\n".join(lines)
