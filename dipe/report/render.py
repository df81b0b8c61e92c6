"""Rendering a built :class:`~dipe.report.tables.Table` as Markdown, CSV and LaTeX.

Layout (the same in all three): a reproduced row of the paper is two lines, ours then the
paper's, so that ours-vs-paper reads down a column::

    | Method      | Row                    | Abs Rel ↓           |
    | DiPE (Ours) | ours: `dipe` DiPE      | 0.234 (0.200–0.250) |
    |             | paper                  | 0.112               |
    | Eigen et al.| paper (reported only)  | 0.203               |

Ours is ``value (95 % interval)``, followed by ``; mean ± std over N seeds`` where the variant
has seed replicates (params.yaml ``pipeline.replicates``); Table V's is ``mean ± std (interval of
the mean)`` over snippets. A missing value is "—". The CSV keeps full precision and one column
per bound (``<metric>_lo``, ``<metric>_hi``) and per seed statistic (``<metric>_seed_mean``,
``<metric>_seed_std``, ``<metric>_seeds``) for programs; Markdown and LaTeX round to the paper's
decimals.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any, Iterable, Sequence

from dipe.io import atomic_write_text
from dipe.report.tables import DASH, Cell, RegionInfo, Table, TableRow

__all__ = [
    "METRIC_HEADERS",
    "table_grid",
    "render_markdown",
    "render_csv",
    "render_latex",
    "table_filename",
    "write_table",
    "write_tables",
]

METRIC_HEADERS: dict[str, str] = {
    "abs_rel": "Abs Rel ↓", "sq_rel": "Sq Rel ↓", "rmse": "RMSE ↓", "rmse_log": "RMSE log ↓",
    "a1": "δ<1.25 ↑", "a2": "δ<1.25² ↑", "a3": "δ<1.25³ ↑",
    "silog": "SILog ↓", "irmse": "iRMSE ↓", "ate_mean": "ATE mean", "ate_std": "ATE std",
    "bias": "Bias (+ far)",
}
_BENCHMARK_HEADERS = {"sq_rel": "sqErrorRel ↓", "abs_rel": "absErrorRel ↓"}
_COLUMN_HEADERS = {"train": "Train", "resolution": "Resolution", "frames": "# frames",
                   "full_res": "F.r. m.s.", "weighted": "Wt. m.s.", "outlier": "Ol. m.", "f": "f"}
_ROMAN_TO_NUMBER = {"I": 1, "II": 2, "III": 3, "IV": 4, "V": 5, "VI": 6}
PAPER_ROW = "paper"
PAPER_ONLY_ROW = "paper (other method, reported only)"


# ------------------------------------------------------------------------------------------
# The grid: header + rows of text cells, shared by Markdown and LaTeX
# ------------------------------------------------------------------------------------------
def _fmt(value: float | None, decimals: int) -> str:
    return DASH if value is None else f"{value:.{decimals}f}"


def _seed_text(cell: Cell, decimals: int) -> str:
    if cell.seed_mean is None:
        return ""
    return (f"; {_fmt(cell.seed_mean, decimals)} ± {_fmt(cell.seed_std, decimals)} "
            f"over {cell.seed_count} seeds")


def _ours_text(cell: Cell, decimals: int) -> str:
    text = _fmt(cell.reproduced, decimals)
    if cell.reproduced is not None and cell.interval is not None:
        text += f" ({_fmt(cell.interval[0], decimals)}–{_fmt(cell.interval[1], decimals)})"
    return text + _seed_text(cell, decimals)


def _column_text(name: str, value: Any) -> str:
    if isinstance(value, bool):
        return "✓" if value else ""
    if value is None:
        return "-"
    return str(value).replace("x", "×") if name == "resolution" else str(value)


def _header(table: Table, metric: str) -> str:
    if table.protocol == "benchmark" and metric in _BENCHMARK_HEADERS:
        return _BENCHMARK_HEADERS[metric]
    return METRIC_HEADERS.get(metric, metric)


def _ours_label(row: TableRow) -> str:
    label = f"ours: `{row.variant}`"
    if row.variant_label and row.variant_label != row.variant:
        label += f" {row.variant_label}"
    return label + (" (no metrics)" if row.status == "missing" else "")


def _region_text(region: RegionInfo) -> str:
    text = f"**{region.label}** (paper {region.paper_pixels_k:g}k, {region.paper_percent:.2f}%"
    if region.pixels is not None:
        percent = "" if region.percent is None else f", {region.percent:.2f}%"
        text += f"; ours {region.pixels:,.0f} px{percent}"
    return text + ")"


def _odometry_values(table: Table, row: TableRow, ours: bool) -> list[str]:
    d, out = table.decimals, []
    for seq in table.sequences:
        mean, std = row.cells[f"{seq}/ate_mean"], row.cells[f"{seq}/ate_std"]
        if not ours:
            out.append(DASH if mean.paper is None
                       else f"{_fmt(mean.paper, d)} ± {_fmt(std.paper, d)}")
            continue
        text = _fmt(mean.reproduced, d)
        if mean.reproduced is not None:
            text += f" ± {_fmt(std.reproduced, d)}"
            if mean.interval is not None:
                text += f" ({_fmt(mean.interval[0], d)}–{_fmt(mean.interval[1], d)})"
        out.append(text)
    return out


def _values(table: Table, row: TableRow, ours: bool) -> list[str]:
    if table.sequences:
        return _odometry_values(table, row, ours)
    return [(_ours_text(row.cells[m], table.decimals) if ours
             else _fmt(row.cells[m].paper, table.decimals)) for m in table.metrics]


def _has_paper_values(table: Table, row: TableRow) -> bool:
    return any(c.paper is not None for c in row.cells.values())


def table_grid(table: Table) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of text cells: ours and the paper's on separate lines (module docstring)."""
    header = (["Region"] if table.regions else []) + ["Method", "Row"]
    header += [_COLUMN_HEADERS.get(c, c) for c in table.columns]
    header += ([f"Seq. {s} ATE (m)" for s in table.sequences] if table.sequences
               else [_header(table, m) for m in table.metrics])
    region_info = {r.name: r for r in table.regions}
    seen: set[str | None] = set()
    rows: list[list[str]] = []
    for row in table.rows:
        lead: list[str] = []
        if table.regions:
            first = row.region not in seen
            seen.add(row.region)
            lead = [_region_text(region_info[row.region])
                    if first and row.region in region_info else ""]
        label = row.label + (" †" if row.dagger else "") + (" ‡" if row.note else "")
        columns = [_column_text(c, row.columns.get(c)) for c in table.columns]
        if row.variant is None:
            rows.append(lead + [label, PAPER_ONLY_ROW] + columns + _values(table, row, False))
            continue
        rows.append(lead + [label, _ours_label(row)] + columns + _values(table, row, True))
        if _has_paper_values(table, row):
            blank = [""] * len(lead)
            rows.append(blank + ["", PAPER_ROW] + [""] * len(columns)
                        + _values(table, row, False))
    return header, rows


def _notes(table: Table) -> list[str]:
    seeds = any(c.seed_mean is not None for r in table.rows for c in r.cells.values())
    lines = [f"Our rows: value (95 % bootstrap interval over test images)"
             + ("; mean ± std over the seeds where a variant was trained with several" if seeds
                else "")
             + f"; {DASH} where not available. "
             f"Our numbers: `results/metrics/{table.protocol}/<variant>.json`."]
    lines += [f"‡ {row.label}: {row.note}." for row in table.rows if row.note]
    lines += list(table.notes)
    if table.missing:
        lines.append(f"Missing metrics (their rows show {DASH}): "
                     + "; ".join(f"`{m}`" for m in table.missing))
    return lines


# ------------------------------------------------------------------------------------------
# Formats
# ------------------------------------------------------------------------------------------
def _md_escape(text: str) -> str:
    return text.replace("|", "\\|")


def render_markdown(table: Table) -> str:
    """The table as Markdown: a title, the grid, and notes (cell format, missing metrics)."""
    header, rows = table_grid(table)
    lines = [f"# {table.title}", "", "| " + " | ".join(header) + " |",
             "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(_md_escape(c) for c in row) + " |" for row in rows]
    lines.append("")
    lines += [f"{note}\n" for note in _notes(table)]
    return "\n".join(lines).rstrip("\n") + "\n"


def render_csv(table: Table) -> str:
    """One line per row and source (``ours`` / ``paper``), full precision, empty where absent;
    columns: table, region, method, source, variant, then ``<key>, <key>_lo, <key>_hi`` for every
    value (Table V's keys are ``<sequence>/<metric>``)."""
    keys = ([f"{s}/{m}" for s in table.sequences for m in table.metrics] if table.sequences
            else list(table.metrics))
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["table", "region", "method", "source", "variant", *table.columns]
                    + [f"{k}{suffix}" for k in keys
                       for suffix in ("", "_lo", "_hi", "_seed_mean", "_seed_std", "_seeds")])

    def num(value: float | None) -> str:
        return "" if value is None else repr(float(value))

    for row in table.rows:
        columns = ["" if row.columns.get(c) is None else str(row.columns.get(c))
                   for c in table.columns]
        base = [table.id, row.region or "", row.label]
        if row.variant is not None:
            values = []
            for k in keys:
                cell = row.cells[k]
                lo, hi = cell.interval if cell.interval is not None else (None, None)
                values += [num(cell.reproduced), num(lo), num(hi), num(cell.seed_mean),
                           num(cell.seed_std), str(cell.seed_count) if cell.seed_count else ""]
            writer.writerow(base + ["ours", row.variant] + columns + values)
        if _has_paper_values(table, row):
            values = []
            for k in keys:
                values += [num(row.cells[k].paper), "", "", "", "", ""]
            writer.writerow(base + ["paper", row.variant or ""] + columns + values)
    return out.getvalue()


_TEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
                "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
                "^": r"\textasciicircum{}"}
_TEX_UNICODE = {"—": "---", "–": "--", "±": r"$\pm$", "✓": r"\checkmark", "×": r"$\times$",
                "↓": r"$\downarrow$", "↑": r"$\uparrow$", "δ": r"$\delta$", "²": r"$^2$",
                "³": r"$^3$", "†": r"$^\dagger$", "‡": r"$^\ddagger$"}


def _tex(text: str) -> str:
    text = text.replace("**", "").replace("`", "")
    out = "".join(_TEX_SPECIAL.get(ch, ch) for ch in text)
    for char, macro in _TEX_UNICODE.items():
        out = out.replace(char, macro)
    return out


def render_latex(table: Table) -> str:
    """A ``table`` environment with a ``tabular`` (booktabs rules) and the notes as caption."""
    header, rows = table_grid(table)
    spec = "l" * (len(header) - len(table.metrics or ())) + "r" * len(table.metrics or ())
    if table.sequences:
        spec = "l" * (len(header) - len(table.sequences)) + "r" * len(table.sequences)
    caption = _tex(table.title) + ". " + " ".join(_tex(n) for n in _notes(table))
    lines = [r"\begin{table}[t]", r"\centering", rf"\caption{{{caption}}}",
             rf"\begin{{tabular}}{{{spec}}}", r"\toprule",
             " & ".join(_tex(h) for h in header) + r" \\", r"\midrule"]
    lines += [" & ".join(_tex(c) for c in row) + r" \\" for row in rows]
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------
# Writing
# ------------------------------------------------------------------------------------------
_RENDERERS = {"md": render_markdown, "csv": render_csv, "tex": render_latex}


def table_filename(table_id: str, ext: str = "md") -> str:
    """``table_1.md`` ... ``table_6.md`` for Tables I-VI; ``table_<id>.<ext>`` for the others."""
    return f"table_{_ROMAN_TO_NUMBER.get(table_id, table_id)}.{ext}"


def write_table(table: Table, tables_dir: str | Path,
                formats: Sequence[str] = ("md", "csv", "tex")) -> list[Path]:
    """Write ``table`` in each format atomically; returns the paths in ``formats``' order."""
    unknown = [f for f in formats if f not in _RENDERERS]
    if unknown:
        raise ValueError(f"unknown table format(s) {unknown}: choose from {sorted(_RENDERERS)}")
    return [atomic_write_text(Path(tables_dir) / table_filename(table.id, ext),
                              _RENDERERS[ext](table)) for ext in formats]


def write_tables(results_dir: str | Path, tables: Iterable[Table],
                 formats: Sequence[str] = ("md", "csv", "tex")) -> list[Path]:
    """Write every table to ``<results_dir>/tables/``."""
    tables_dir = Path(results_dir) / "tables"
    return [p for t in tables for p in write_table(t, tables_dir, formats)]

