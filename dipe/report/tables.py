"""The paper's tables with the reproduced numbers beside the reported ones.

Pure builders: :func:`build_table` takes one :class:`~dipe.report.paper.PaperTable` and the
reproduced metrics of its variants (``dipe.report.results.MetricsFile`` or plain dicts) and gives
a :class:`Table` (a list of :class:`TableRow`, no pandas); :func:`render_markdown` turns it into
Markdown, each cell ``reproduced [95% interval] (paper value)``. A variant without metrics shows
"—" and the table's notes name the missing files; nothing is ever filled in.

The I/O wrappers :func:`build_tables` / :func:`write_tables` read ``results/metrics/`` and write
``results/tables/table_<n>.md`` atomically.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from dipe.io import atomic_write_text
from dipe.report.paper import PaperNumbers, PaperRow, PaperTable, load_paper_numbers
from dipe.report.results import (MetricsFile, load_protocol, metric_interval, metric_value,
                                 region_amount, region_percent)

__all__ = [
    "Cell",
    "TableRow",
    "RegionInfo",
    "Table",
    "METRIC_HEADERS",
    "build_table",
    "render_markdown",
    "table_filename",
    "write_table",
    "build_tables",
    "write_tables",
]

DASH = "—"

METRIC_HEADERS: dict[str, str] = {
    "abs_rel": "Abs Rel ↓", "sq_rel": "Sq Rel ↓", "rmse": "RMSE ↓", "rmse_log": "RMSE log ↓",
    "a1": "δ<1.25 ↑", "a2": "δ<1.25² ↑", "a3": "δ<1.25³ ↑",
    "silog": "SILog ↓", "irmse": "iRMSE ↓", "ate_mean": "ATE mean", "ate_std": "ATE std",
}
_BENCHMARK_HEADERS = {"sq_rel": "sqErrorRel ↓", "abs_rel": "absErrorRel ↓"}
_COLUMN_HEADERS = {"train": "Train", "resolution": "Resolution", "frames": "# frames",
                   "full_res": "F.r. m.s.", "weighted": "Wt. m.s.", "outlier": "Ol. m.", "f": "f"}
_ROMAN_TO_NUMBER = {"I": 1, "II": 2, "III": 3, "IV": 4, "V": 5, "VI": 6}


@dataclass(frozen=True)
class Cell:
    """One value: ``reproduced`` (None: not available), its ``interval`` and the ``paper``'s."""

    reproduced: float | None = None
    interval: tuple[float, float] | None = None
    paper: float | None = None


@dataclass(frozen=True)
class TableRow:
    """One row: the paper's ``label``, the ``variant`` reproducing it (None: paper only) with its
    params.yaml ``variant_label``, ``status`` "reproduced" | "missing" | "paper only",
    ``columns`` (train, resolution, ...), and ``cells`` keyed by metric, or for Table V by
    ``"<sequence>/<metric>"``."""

    label: str
    variant: str | None
    variant_label: str
    status: str
    group: str | None
    region: str | None
    columns: Mapping[str, Any]
    cells: Mapping[str, Cell]
    note: str | None = None
    dagger: bool = False  # the paper's †: newer results from the respective implementation


@dataclass(frozen=True)
class RegionInfo:
    """A region of Tables IV/VI: the paper's amount (thousands of pixels) and percent, and the
    reproduced ones (pixel count and percent; None where no metrics file has them)."""

    name: str
    label: str
    paper_pixels_k: float
    paper_percent: float
    pixels: float | None
    percent: float | None


@dataclass(frozen=True)
class Table:
    id: str
    title: str
    protocol: str
    metrics: tuple[str, ...]
    decimals: int
    columns: tuple[str, ...]
    rows: tuple[TableRow, ...]
    regions: tuple[RegionInfo, ...] = ()
    sequences: tuple[str, ...] = ()
    missing: tuple[str, ...] = ()  # "path (problem)" of every metrics file that was not there
    notes: tuple[str, ...] = field(default_factory=tuple)

    def row(self, label: str | None = None, variant: str | None = None,
            region: str | None = None) -> TableRow:
        rows = [r for r in self.rows if (label is None or r.label == label)
                and (variant is None or r.variant == variant)
                and (region is None or r.region == region)]
        if len(rows) != 1:
            raise KeyError(f"table {self.id}: {len(rows)} rows match label={label!r}, "
                           f"variant={variant!r}, region={region!r}")
        return rows[0]


# ------------------------------------------------------------------------------------------
# Building
# ------------------------------------------------------------------------------------------
def _as_metrics_file(variant: str, protocol: str, value: Any) -> MetricsFile:
    if isinstance(value, MetricsFile):
        return value
    path = Path("results") / "metrics" / protocol / f"{variant}.json"
    if value is None:
        return MetricsFile(variant, protocol, path, None, "missing")
    if isinstance(value, Mapping):
        return MetricsFile(variant, protocol, path, value)
    raise TypeError(f"metrics for {variant!r}: expected a MetricsFile, a mapping or None, "
                    f"got {type(value).__name__}")


def _cell_keys(table: PaperTable) -> list[tuple[str, str | None, str]]:
    """(key, sequence, metric) of every value column."""
    if table.sequences:
        return [(f"{s}/{m}", s, m) for s in table.sequences for m in table.metrics]
    return [(m, None, m) for m in table.metrics]


def _paper_rows(table: PaperTable) -> list[list[PaperRow]]:
    """Printed rows: Table V's per-sequence rows regrouped by their printed index."""
    grouped: dict[tuple[int, str | None], list[PaperRow]] = {}
    for row in table.rows:
        grouped.setdefault((row.index, row.region), []).append(row)
    return list(grouped.values())


def build_table(table: PaperTable, metrics: Mapping[str, Any],
                labels: Mapping[str, str] | None = None, include_paper_only: bool = True,
                notes: Sequence[str] = ()) -> Table:
    """Build one table from the paper's rows and the reproduced metrics.

    ``metrics``: variant -> MetricsFile | parsed JSON dict | None (a variant absent from the
    mapping counts as missing). ``labels``: variant -> params.yaml label (the honest name of our
    re-implementation). ``include_paper_only``: keep the rows of other methods (paper values only).
    """
    labels = labels or {}
    files = {v: _as_metrics_file(v, table.protocol, metrics.get(v)) for v in table.variants()}
    rows: list[TableRow] = []
    for printed in _paper_rows(table):
        first = printed[0]
        by_sequence = {r.sequence: r for r in printed}
        variant = first.variant
        if variant is None and not include_paper_only:
            continue
        data = files[variant].data if variant else None
        cells: dict[str, Cell] = {}
        for key, sequence, metric in _cell_keys(table):
            paper = by_sequence[sequence].values.get(metric)
            if data is None:
                cells[key] = Cell(paper=paper)
            else:
                cells[key] = Cell(
                    reproduced=metric_value(data, metric, first.region, sequence),
                    interval=metric_interval(data, metric, first.region, sequence), paper=paper)
        if variant is None:
            status = "paper only"
        elif data is None or all(c.reproduced is None for c in cells.values()):
            status = "missing"
        else:
            status = "reproduced"
        rows.append(TableRow(
            label=first.label, variant=variant,
            variant_label=labels.get(variant, variant) if variant else "",
            status=status, group=first.group, region=first.region,
            columns={c: first.extra.get(c) for c in table.columns}, cells=cells,
            note=first.note, dagger=bool(first.extra.get("dagger", False))))

    regions = []
    for region in table.regions:
        pixels = percent = None
        for file in files.values():  # the amount depends on the GT only: any variant's file
            pixels = region_amount(file.data, region.name)
            percent = region_percent(file.data, region.name)
            if pixels is not None:
                break
        regions.append(RegionInfo(region.name, region.label, region.pixels_k, region.percent,
                                  pixels, percent))

    missing = []
    for variant, file in files.items():
        if file.data is None:
            missing.append(f"{file.path} ({file.problem})")
            continue
        lacking: dict[str | None, list[str]] = {}
        for r in rows:
            if r.variant == variant:
                absent = [k for k, c in r.cells.items() if c.reproduced is None]
                if absent:
                    lacking.setdefault(r.region, []).extend(absent)
        if lacking:
            n_keys = len(_cell_keys(table))
            parts = []
            for region, keys in lacking.items():
                what = "all metrics" if len(keys) == n_keys else ", ".join(keys)
                parts.append(f"{region}: {what}" if region else what)
            missing.append(f"{file.path} (lacks {'; '.join(parts)})")
    profiles = sorted({str(f.data["profile"]) for f in files.values()
                       if f.data is not None and f.data.get("profile") is not None})
    if len(profiles) > 1:
        notes = (*notes, "Warning: the metrics files come from different profiles ("
                 + ", ".join(f"`{p}`" for p in profiles) + "); their rows are not comparable.")
    title = (f"Table {table.id}" if table.id in _ROMAN_TO_NUMBER else table.id.replace("_", " ")
             ) + (f": {table.caption}" if table.caption else "")
    return Table(id=table.id, title=title, protocol=table.protocol, metrics=table.metrics,
                 decimals=table.decimals, columns=table.columns, rows=tuple(rows),
                 regions=tuple(regions), sequences=table.sequences, missing=tuple(missing),
                 notes=tuple(notes) + ((table.legend,) if table.legend else ()))


# ------------------------------------------------------------------------------------------
# Rendering
# ------------------------------------------------------------------------------------------
def _fmt(value: float | None, decimals: int) -> str:
    return DASH if value is None else f"{value:.{decimals}f}"


def _value_text(cell: Cell, decimals: int, show_paper: bool) -> str:
    text = _fmt(cell.reproduced, decimals)
    if cell.reproduced is not None and cell.interval is not None:
        text += f" [{_fmt(cell.interval[0], decimals)}, {_fmt(cell.interval[1], decimals)}]"
    if show_paper and cell.paper is not None:
        text += f" (paper {_fmt(cell.paper, decimals)})"
    return text


def _paper_only_text(cell: Cell, decimals: int) -> str:
    return DASH if cell.paper is None else f"(paper {_fmt(cell.paper, decimals)})"


def _column_text(name: str, value: Any) -> str:
    if isinstance(value, bool):
        return "✓" if value else ""
    if value is None:
        return "-"
    return str(value).replace("x", "×") if name == "resolution" else str(value)


def _escape(text: str) -> str:
    return text.replace("|", "\\|")


def _header(table: Table, metric: str) -> str:
    if table.protocol == "benchmark" and metric in _BENCHMARK_HEADERS:
        return _BENCHMARK_HEADERS[metric]
    return METRIC_HEADERS.get(metric, metric)


def _reproduced_by(row: TableRow) -> str:
    if row.variant is None:
        return "not reproduced"
    label = f"`{row.variant}`"
    if row.variant_label and row.variant_label != row.variant:
        label += f" {row.variant_label}"
    return label + (" (no metrics)" if row.status == "missing" else "")


def _odometry_cells(table: Table, row: TableRow) -> list[str]:
    out = []
    d = table.decimals
    for seq in table.sequences:
        mean, std = row.cells[f"{seq}/ate_mean"], row.cells[f"{seq}/ate_std"]
        paper = ("" if mean.paper is None else
                 f"paper {_fmt(mean.paper, d)} ± {_fmt(std.paper, d)}")
        if row.variant is None:
            out.append(f"({paper})" if paper else DASH)
            continue
        text = _fmt(mean.reproduced, d)
        if mean.reproduced is not None:
            text += f" ± {_fmt(std.reproduced, d)}"
            if mean.interval is not None:
                text += f" [{_fmt(mean.interval[0], d)}, {_fmt(mean.interval[1], d)}]"
        out.append(text + (f" ({paper})" if paper else ""))
    return out


def _region_text(region: RegionInfo) -> str:
    text = f"**{region.label}** (paper {region.paper_pixels_k:g}k, {region.paper_percent:.2f}%"
    if region.pixels is not None:
        percent = "" if region.percent is None else f", {region.percent:.2f}%"
        text += f"; ours {region.pixels:,.0f} px{percent}"
    return text + ")"


def render_markdown(table: Table) -> str:
    """The table as Markdown: a title, the table, and notes (cell format, missing metrics)."""
    has_paper = any(c.paper is not None for r in table.rows for c in r.cells.values())
    lines = [f"# {table.title}", ""]
    head = (["Region"] if table.regions else []) + ["Method", "Reproduced by"]
    head += [_COLUMN_HEADERS.get(c, c) for c in table.columns]
    if table.sequences:
        head += [f"Seq. {s} ATE (m)" for s in table.sequences]
    else:
        head += [_header(table, m) for m in table.metrics]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "|".join("---" for _ in head) + "|")
    region_info = {r.name: r for r in table.regions}
    seen_regions: set[str] = set()
    for row in table.rows:
        cells: list[str] = []
        if table.regions:
            first = row.region not in seen_regions
            seen_regions.add(row.region or "")
            cells.append(_region_text(region_info[row.region]) if first and row.region in region_info else "")
        label = row.label + (" †" if row.dagger else "")
        label += " ‡" if row.note else ""
        cells += [_escape(label), _escape(_reproduced_by(row))]
        cells += [_escape(_column_text(c, row.columns.get(c))) for c in table.columns]
        if table.sequences:
            cells += _odometry_cells(table, row)
        else:
            for metric in table.metrics:
                cell = row.cells[metric]
                cells.append(_paper_only_text(cell, table.decimals) if row.variant is None
                             else _value_text(cell, table.decimals, has_paper))
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    cell_format = "reproduced [95% interval]" + (" (paper value)" if has_paper else "")
    lines.append(f"Cells: {cell_format}; {DASH} where the reproduced value is not available. "
                 f"Reproduced numbers: `results/metrics/{table.protocol}/<variant>.json`.")
    for row in table.rows:
        if row.note:
            lines.append(f"\n‡ {row.label}: {row.note}.")
    for note in table.notes:
        lines.append(f"\n{note}")
    if table.missing:
        lines.append("\nMissing metrics (their rows show " + DASH + "):")
        lines += [f"- `{m}`" for m in table.missing]
    return "\n".join(lines) + "\n"


def table_filename(table_id: str) -> str:
    """``table_1.md`` ... ``table_6.md`` for Tables I-VI; ``table_<id>.md`` for the others."""
    return f"table_{_ROMAN_TO_NUMBER.get(table_id, table_id)}.md"


def write_table(table: Table, tables_dir: str | Path) -> Path:
    return atomic_write_text(Path(tables_dir) / table_filename(table.id), render_markdown(table))


# ------------------------------------------------------------------------------------------
# I/O wrappers
# ------------------------------------------------------------------------------------------
def build_tables(results_dir: str | Path, paper: PaperNumbers | None = None,
                 labels: Mapping[str, str] | None = None,
                 table_ids: Iterable[str] | None = None,
                 notes: Sequence[str] = ()) -> list[Table]:
    """Every table (or those in ``table_ids``) from ``<results_dir>/metrics/``."""
    paper = paper or load_paper_numbers()
    ids = list(table_ids) if table_ids is not None else list(paper.tables)
    tables = []
    for table_id in ids:
        spec = paper.table(table_id)
        files = load_protocol(results_dir, spec.protocol, spec.variants())
        tables.append(build_table(spec, files, labels, notes=notes))
    return tables


def write_tables(results_dir: str | Path, paper: PaperNumbers | None = None,
                 labels: Mapping[str, str] | None = None,
                 table_ids: Iterable[str] | None = None,
                 notes: Sequence[str] = ()) -> list[Path]:
    """Build and write every table to ``<results_dir>/tables/table_<n>.md``."""
    tables_dir = Path(results_dir) / "tables"
    return [write_table(t, tables_dir)
            for t in build_tables(results_dir, paper, labels, table_ids, notes)]
