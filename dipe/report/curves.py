"""Validation curves of trained runs, read from their dvclive logs
(``<run_dir>/dvclive/plots/metrics/<name>.tsv``, tab-separated with the columns ``step <leaf>``;
they are read by name, so a ``timestamp`` column, where dvclive writes one, does no harm)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Mapping

from matplotlib.figure import Figure

__all__ = ["curve_path", "load_curve", "curves_figure", "figure_png"]


def curve_path(run_dir: str | Path, metric: str) -> Path:
    """``metric`` as the trainer logs it, e.g. ``val/abs_rel`` -> ``.../val/abs_rel.tsv``."""
    return Path(run_dir) / "dvclive" / "plots" / "metrics" / f"{metric}.tsv"


def load_curve(run_dir: str | Path, metric: str) -> list[tuple[int, float]] | None:
    """(step, value) pairs in file order, or None if the run has no such curve."""
    path = curve_path(run_dir, metric)
    if not path.is_file():
        return None
    with path.open(newline="") as handle:
        rows = list(csv.DictReader(handle, delimiter="\t"))
    leaf = metric.rsplit("/", 1)[-1]
    if rows and ("step" not in rows[0] or leaf not in rows[0]):
        raise ValueError(f"{path}: expected the columns 'step' and {leaf!r}, got {list(rows[0])}")
    return [(int(r["step"]), float(r[leaf])) for r in rows]


def curves_figure(runs: Mapping[str, str | Path], metric: str = "val/abs_rel",
                  ylabel: str | None = None) -> tuple[Figure | None, list[str]]:
    """One line per run (label -> run folder); returns (figure or None if no run has the
    curve, the labels of runs without it)."""
    fig = Figure(figsize=(6.4, 3.6), layout="constrained")
    ax = fig.subplots()
    absent = []
    for label, run_dir in runs.items():
        curve = load_curve(run_dir, metric)
        if not curve:
            absent.append(label)
            continue
        steps, values = zip(*curve)
        ax.plot(steps, values, marker="o", markersize=3, label=label)
    if len(absent) == len(runs):
        return None, absent
    ax.set_xlabel("training step")
    ax.set_ylabel(ylabel or metric)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig, absent


def figure_png(fig: Figure, dpi: int = 110) -> bytes:
    """The figure as PNG bytes (for ``IPython.display.Image(data=...)`` in the notebooks)."""
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()
