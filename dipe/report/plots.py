"""The training curves a user compares, on one page that works offline (``python -m dipe plots``,
``dipe.report.plots_cli``).

``dvc plots show`` draws every curve of every run as a chart of its own (hundreds) on a page that
loads its chart library from the internet. Here the runs are overlaid per row family, the rows of
one paper table (Table I's references, Table III (a) and (b), the f-sweep, the benchmark,
odometry, Cityscapes) and the study's pairs, for validation abs rel and, where the runs log them,
dynamic abs rel and the similarly and dissimilarly moving vehicles' bias. The page
(``<out>/index.html``, default ``runs/<profile>/plots/``) embeds its figures as PNG: no network,
no JavaScript.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Mapping, Sequence

from dipe.report.curves import curves_figure, figure_png, load_curve

__all__ = ["METRICS", "FAMILIES", "families", "write_page"]

METRICS = (("val/abs_rel", "validation abs rel"), ("val/dynamic/abs_rel", "dynamic objects: abs rel"),
           ("val/similar/bias", "similarly moving vehicles: bias (+ too far)"),
           ("val/dissimilar/bias", "dissimilarly moving vehicles: bias (+ too far)"))
"""The curves drawn, each where at least one run of a family logged it."""
FAMILIES = (("Table I: DiPE and the reference rows", "I", None),
            ("Table III (a): Baseline I", "III", "a"), ("Table III (b): Baseline II", "III", "b"),
            ("f-sweep", "f_sweep", None), ("Table II: the benchmark split", "II", None),
            ("Table V: odometry", "V", None), ("Table VI: Cityscapes", "VI", None))
"""(title, paper table id, the table's group or None): the families of the default pipeline."""


def families(variants: Sequence[str]) -> dict[str, list[str]]:
    """title -> the variants (of ``variants``, in table order) of each family of :data:`FAMILIES`;
    variants that no paper row maps go to ``Other variants``."""
    from dipe.report.paper import load_paper_numbers

    numbers = load_paper_numbers()
    out: dict[str, list[str]] = {}
    placed: set[str] = set()
    for title, table_id, group in FAMILIES:
        rows = numbers.table(table_id).rows
        names = [r.variant for r in rows if r.variant and (group is None or r.group == group)]
        chosen = [v for v in dict.fromkeys(names) if v in variants]
        if chosen:
            out[title] = chosen
            placed.update(chosen)
    rest = [v for v in variants if v not in placed]
    if rest:
        out["Other variants"] = rest
    return out


def _img(fig) -> str:
    return f'<img alt="" src="data:image/png;base64,{base64.b64encode(figure_png(fig)).decode()}">'


def write_page(groups: Mapping[str, Mapping[str, Path]], out: str | Path, title: str) -> Path:
    """``out/index.html``: per group (title -> label -> run folder) one figure per metric of
    :data:`METRICS` that a run of the group has. Returns the page."""
    from dipe.io import atomic_write_text

    parts = [f"<!doctype html><meta charset='utf-8'><title>{html.escape(title)}</title>",
             "<style>body{font-family:sans-serif;margin:2em} img{max-width:49%} h2{margin-top:2em}</style>",
             f"<h1>{html.escape(title)}</h1>"]
    for name, runs in groups.items():
        parts.append(f"<h2>{html.escape(name)}</h2>")
        for metric, label in METRICS:
            if not any(load_curve(run, metric) for run in runs.values()):
                continue
            fig, absent = curves_figure(runs, metric, ylabel=label)
            if fig is not None:
                parts.append(_img(fig))
        missing = [label for label, run in runs.items() if not load_curve(run, "val/abs_rel")]
        if missing:
            parts.append(f"<p>not trained yet: {html.escape(', '.join(missing))}</p>")
    page = Path(out) / "index.html"
    atomic_write_text(page, "\n".join(parts) + "\n")
    return page
