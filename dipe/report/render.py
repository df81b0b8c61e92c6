"""Rendering a built :class:`~dipe.report.tables.Table` as Markdown, CSV and LaTeX.

Layout (the same in all three): a reproduced row of the paper is two lines, ours then the
paper's, so that ours-vs-paper reads down a column::

    | Method      | Row                    | Abs Rel ↓           |
    | DiPE (Ours) | ours: `dipe` DiPE      | 0.234 (0.200–0.250) |
    |             | paper                  | 0.112               |

In Markdown the rows of other methods (the paper's reported numbers only) follow in a second,
short table below ours; LaTeX keeps the paper's order in one table, and the CSV has every row.
A row whose training failed (:mod:`dipe.report.runs`) says so after its label.

Ours is ``value (95 % interval)``, followed by ``; mean ± std over N seeds`` where the variant
has seed runs (params.yaml ``pipeline.seeds``); Table V's is ``mean ± std (interval of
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


FAILED_MARK = "⚠ failed training"


def _ours_label(row: TableRow) -> str:
    label = f"ours: `{row.variant}`"
    if row.variant_label and row.variant_label != row.variant:
        label += f" {row.variant_label}"
    label += " (no metrics)" if row.status == "missing" else ""
    return label + (f" {FAILED_MARK}" if row.failed else "")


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


def _value_headers(table: Table) -> list[str]:
    return ([f"Seq. {s} ATE (m)" for s in table.sequences] if table.sequences
            else [_header(table, m) for m in table.metrics])


def table_grid(table: Table, paper_only: bool | None = None) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of text cells: ours and the paper's on separate lines (module docstring).
    ``paper_only``: None every row in the paper's order; False without the rows of other methods;
    True only those."""
    header = (["Region"] if table.regions else []) + ["Method", "Row"]
    header += [_COLUMN_HEADERS.get(c, c) for c in table.columns]
    header += _value_headers(table)
    region_info = {r.name: r for r in table.regions}
    seen: set[str | None] = set()
    rows: list[list[str]] = []
    for row in table.rows:
        if paper_only is not None and (row.variant is None) != paper_only:
            continue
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
            paper = row.paper_columns if row.paper_columns is not None else row.columns
            printed = [_column_text(c, paper.get(c)) if paper.get(c) != row.columns.get(c) else ""
                       for c in table.columns]
            rows.append(blank + ["", PAPER_ROW] + printed + _values(table, row, False))
    return header, rows


def _interval_text(table: Table) -> str:
    """What our cells are, with what the bootstrap resampled (the metrics files say)."""
    unit = table.resampled
    if table.sequences:
        over = f", over the test {unit}" if unit else ""
        return ("Our rows: ATE mean ± std over the test snippets (95 % bootstrap interval of the "
                f"mean{over})")
    over = f" over the test {unit}" if unit else ""
    return f"Our rows: value (95 % bootstrap interval{over})"


def _notes(table: Table) -> list[str]:
    seeds = any(c.seed_mean is not None for r in table.rows for c in r.cells.values())
    lines = [_interval_text(table)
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


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(_md_escape(c) for c in row) + " |" for row in rows]


def _other_methods(table: Table) -> list[str]:
    """The rows of other methods as a short Markdown table (no "Row" column: all are the
    paper's reported numbers), or nothing where the table has none."""
    header, rows = table_grid(table, paper_only=True)
    if not rows:
        return []
    drop = header.index("Row")
    return (["", "Other methods, as the paper reports them (not reproduced):", ""]
            + _md_table(header[:drop] + header[drop + 1:], [r[:drop] + r[drop + 1:] for r in rows]))


def render_markdown(table: Table) -> str:
    """The table as Markdown: a title, the grid of our rows (each with the paper's value below
    it), the other methods' reported rows in a short table of their own, and notes."""
    header, rows = table_grid(table, paper_only=False)
    lines = [f"# {table.title}", ""] + _md_table(header, rows) + _other_methods(table)
    lines.append("")
    lines += [f"{note}\n" for note in _notes(table)]
    return "\n".join(lines).rstrip("\n") + "\n"


def render_csv(table: Table) -> str:
    """One line per row and source (``ours`` / ``paper``), full precision, empty where absent;
    columns: table, region, method, source, variant, then ``<key>, <key>_lo, <key>_hi`` and the
    seed statistics for every value (Table V's keys are ``<sequence>/<metric>``), and last
    ``training`` (an ``ours`` line's run check: learned, failed, not checked; empty where none
    was made)."""
    keys = ([f"{s}/{m}" for s in table.sequences for m in table.metrics] if table.sequences
            else list(table.metrics))
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["table", "region", "method", "source", "variant", *table.columns]
                    + [f"{k}{suffix}" for k in keys
                       for suffix in ("", "_lo", "_hi", "_seed_mean", "_seed_std", "_seeds")]
                    + ["training"])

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
            check = row.check.status if row.check is not None else ""
            writer.writerow(base + ["ours", row.variant] + columns + values + [check])
        if _has_paper_values(table, row):
            values = []
            for k in keys:
                values += [num(row.cells[k].paper), "", "", "", "", ""]
            paper = row.paper_columns if row.paper_columns is not None else row.columns
            printed = ["" if paper.get(c) is None else str(paper.get(c)) for c in table.columns]
            writer.writerow(base + ["paper", row.variant or ""] + printed + values + [""])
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

