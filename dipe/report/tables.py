"""The paper's tables with the reproduced numbers beside the reported ones.

Pure builders: :func:`build_table` takes one :class:`~dipe.report.paper.PaperTable` and the
reproduced metrics of its variants (``dipe.report.results.MetricsFile`` or plain dicts) and gives
a :class:`Table` (a list of :class:`TableRow`, no pandas). A variant without metrics shows "—"
and the table's notes name the missing files; nothing is ever filled in. :func:`build_tables`
reads ``results/metrics/``. Rendering (Markdown, CSV, LaTeX) is :mod:`dipe.report.render`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from dipe.report.paper import PaperNumbers, PaperRow, PaperTable, load_paper_numbers
from dipe.report.results import (MetricsFile, load_protocol, metric_interval, metric_value,
                                 region_amount, region_percent)
from dipe.report.runs import RunCheck, check_notes

__all__ = [
    "Cell",
    "TableRow",
    "RegionInfo",
    "Table",
    "DASH",
    "build_table",
    "build_tables",
    "protocol_notes",
    "seed_statistics",
    "floor_rows",
    "FLOOR_TABLES",
    "FLOOR_ROWS",
]

DASH = "—"

_ROMAN_TO_NUMBER = {"I": 1, "II": 2, "III": 3, "IV": 4, "V": 5, "VI": 6}


@dataclass(frozen=True)
class Cell:
    """One value: ``reproduced`` (None: not available), its ``interval`` and the ``paper``'s;
    where the variant has seed replicates, ``seed_mean`` and ``seed_std`` (sample std, ddof 1)
    over the ``seed_count`` runs (the variant's own included) that have the value."""

    reproduced: float | None = None
    interval: tuple[float, float] | None = None
    paper: float | None = None
    seed_mean: float | None = None
    seed_std: float | None = None
    seed_count: int = 0


def seed_statistics(values: Sequence[float | None]) -> tuple[float | None, float | None, int]:
    """(mean, sample std, count) of the values present; (None, None, n) below two values."""
    present = [float(v) for v in values if v is not None]
    n = len(present)
    if n < 2:
        return None, None, n
    mean = sum(present) / n
    std = (sum((v - mean) ** 2 for v in present) / (n - 1)) ** 0.5
    return mean, std, n


@dataclass(frozen=True)
class TableRow:
    """One row: the paper's ``label``, the ``variant`` reproducing it (None: paper only) with its
    params.yaml ``variant_label``, ``status`` "reproduced" | "missing" | "paper only",
    ``columns`` (train, resolution, ...) of our run (the resolution it was trained at, from its
    metrics file's ``input_size``; the others as the paper prints them), ``paper_columns`` the
    paper's, and ``cells`` keyed by metric, or for Table V by ``"<sequence>/<metric>"``."""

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
    check: RunCheck | None = None  # whether the variant's training learned (dipe.report.runs)
    paper_columns: Mapping[str, Any] | None = None  # None: the same as ``columns``

    @property
    def failed(self) -> bool:
        return self.check is not None and self.check.failed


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
    resampled: str | None = None  # what the bootstrap resampled (the metrics files' "bootstrap")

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


def _row_cells(table: PaperTable, printed: Sequence[PaperRow], data: Mapping[str, Any] | None,
               replicates: Sequence[MetricsFile]) -> dict[str, Cell]:
    """The cells of one printed row: ours (value, interval, seed statistics) and the paper's."""
    first = printed[0]
    by_sequence = {r.sequence: r for r in printed}
    cells: dict[str, Cell] = {}
    for key, sequence, metric in _cell_keys(table):
        paper = by_sequence[sequence].values.get(metric)
        if data is None:
            cells[key] = Cell(paper=paper)
            continue
        value = metric_value(data, metric, first.region, sequence)
        seeds = [value] + [metric_value(f.data, metric, first.region, sequence) for f in replicates]
        mean, std, count = seed_statistics(seeds)
        cells[key] = Cell(reproduced=value,
                          interval=metric_interval(data, metric, first.region, sequence),
                          paper=paper, seed_mean=mean, seed_std=std,
                          seed_count=count if mean is not None else 0)
    return cells


def _row_status(variant: str | None, data: Mapping[str, Any] | None,
                cells: Mapping[str, Cell]) -> str:
    if variant is None:
        return "paper only"
    if data is None or all(c.reproduced is None for c in cells.values()):
        return "missing"
    return "reproduced"


def _build_rows(table: PaperTable, files: Mapping[str, MetricsFile],
                repeat_files: Mapping[str, Sequence[MetricsFile]], labels: Mapping[str, str],
                include_paper_only: bool,
                run_checks: Mapping[str, RunCheck] | None = None) -> list[TableRow]:
    rows: list[TableRow] = []
    for printed in _paper_rows(table):
        first = printed[0]
        variant = first.variant
        if variant is None and not include_paper_only:
            continue
        data = files[variant].data if variant else None
        cells = _row_cells(table, printed, data, repeat_files.get(variant, []) if variant else [])
        paper_columns = {c: first.extra.get(c) for c in table.columns}
        rows.append(TableRow(
            label=first.label, variant=variant,
            variant_label=labels.get(variant, variant) if variant else "",
            status=_row_status(variant, data, cells), group=first.group, region=first.region,
            columns=_our_columns(paper_columns, data), cells=cells,
            note=first.note, dagger=bool(first.extra.get("dagger", False)),
            check=(run_checks or {}).get(variant) if variant else None, paper_columns=paper_columns))
    return rows


def _our_columns(paper: Mapping[str, Any], data: Mapping[str, Any] | None) -> dict[str, Any]:
    """The row's columns for our run: its training resolution (``input_size`` [h, w] of its
    metrics file) in place of the paper's; the rest as printed (supervision, frames)."""
    columns = dict(paper)
    size = (data or {}).get("input_size")
    if "resolution" in columns and size:
        columns["resolution"] = f"{int(size[1])}x{int(size[0])}"
    return columns


def _build_regions(table: PaperTable, files: Mapping[str, MetricsFile]) -> list[RegionInfo]:
    """The paper's pixel amounts per region and ours (any variant's file: they depend on the GT
    only)."""
    regions = []
    for region in table.regions:
        pixels = percent = None
        for file in files.values():
            pixels = region_amount(file.data, region.name)
            percent = region_percent(file.data, region.name)
            if pixels is not None:
                break
        regions.append(RegionInfo(region.name, region.label, region.pixels_k, region.percent,
                                  pixels, percent))
    return regions


def _shown(path: Path) -> str:
    """``metrics/<protocol>/<variant>.json``: the part of a metrics path that is the same on
    every machine (the tables are committed)."""
    return "/".join(Path(path).parts[-3:])


def _missing_notes(table: PaperTable, files: Mapping[str, MetricsFile],
                   repeat_files: Mapping[str, Sequence[MetricsFile]],
                   rows: Sequence[TableRow]) -> list[str]:
    """"<path> (missing)" per absent file, "<path> (lacks ...)" per file without some values."""
    missing = [f"{_shown(f.path)} ({f.problem})" for reps in repeat_files.values() for f in reps
               if f.data is None]
    n_keys = len(_cell_keys(table))
    for variant, file in files.items():
        if file.data is None:
            missing.append(f"{_shown(file.path)} ({file.problem})")
            continue
        lacking: dict[str | None, list[str]] = {}
        for r in rows:
            if r.variant == variant:
                absent = [k for k, c in r.cells.items() if c.reproduced is None]
                if absent:
                    lacking.setdefault(r.region, []).extend(absent)
        if lacking:
            parts = []
            for region, keys in lacking.items():
                what = "all metrics" if len(keys) == n_keys else ", ".join(keys)
                parts.append(f"{region}: {what}" if region else what)
            missing.append(f"{_shown(file.path)} (lacks {'; '.join(parts)})")
    return missing


def _profile_warning(files: Mapping[str, MetricsFile]) -> list[str]:
    profiles = sorted({str(f.data["profile"]) for f in files.values()
                       if f.data is not None and f.data.get("profile") is not None})
    if len(profiles) <= 1:
        return []
    return ["Warning: the metrics files come from different profiles ("
            + ", ".join(f"`{p}`" for p in profiles) + "); their rows are not comparable."]


FLOOR_TABLES = ("I", "IV")
"""The tables that show the evaluation floor where the profile's world has truth."""

FLOOR_ROWS: dict[str, str] = {
    "full_resolution": "Exact depth (the world's own, full resolution)",
    "network_size": "Exact depth at the network's size",
}
"""The floor's rows (``dipe.truth.floor``): the protocol applied to the exact depth."""

FLOOR_VARIANT = "exact_depth"


def floor_rows(table: PaperTable, floor: Mapping[str, Any] | None) -> list[TableRow]:
    """The evaluation floor's rows of ``table`` from the truth metrics' ``floor`` (None or a
    protocol without one: no rows), one pair per region where the table has regions."""
    protocol_floor = (floor or {}).get(table.protocol)
    if not isinstance(protocol_floor, Mapping):
        return []
    rows = []
    for region in [r.name for r in table.regions] or [None]:
        for kind, label in FLOOR_ROWS.items():
            data = protocol_floor.get(kind)
            if not isinstance(data, Mapping):
                continue
            cells = {key: Cell(reproduced=metric_value(data, metric, region, sequence),
                               interval=metric_interval(data, metric, region, sequence))
                     for key, sequence, metric in _cell_keys(table)}
            rows.append(TableRow(label=label, variant=FLOOR_VARIANT,
                                 variant_label="the synthetic world's exact depth: the floor",
                                 status="reproduced", group="floor", region=region,
                                 columns={c: None for c in table.columns}, cells=cells))
    return rows


def _with_floor(rows: list[TableRow], floor: list[TableRow]) -> list[TableRow]:
    """``rows`` with each region's floor rows after that region's last row."""
    if not floor:
        return rows
    out = list(rows)
    for region in dict.fromkeys(r.region for r in floor):
        own = [r for r in floor if r.region == region]
        last = max((i for i, r in enumerate(out) if r.region == region), default=len(out) - 1)
        out[last + 1:last + 1] = own
    return out


def _resampled(files: Iterable[MetricsFile]) -> str | None:
    """What the metrics files' bootstrap resampled ("images", "snippets"), if they agree."""
    found = {str(f.data["bootstrap"]["resampled"]) for f in files
             if f.data is not None and isinstance(f.data.get("bootstrap"), Mapping)
             and f.data["bootstrap"].get("resampled")}
    return found.pop() if len(found) == 1 else None


def _title(table: PaperTable) -> str:
    name = f"Table {table.id}" if table.id in _ROMAN_TO_NUMBER else table.id.replace("_", " ")
    return name + (f": {table.caption}" if table.caption else "")


def build_table(table: PaperTable, metrics: Mapping[str, Any],
                labels: Mapping[str, str] | None = None, include_paper_only: bool = True,
                notes: Sequence[str] = (),
                replicates: Mapping[str, Sequence[str]] | None = None,
                floor: Mapping[str, Any] | None = None,
                run_checks: Mapping[str, RunCheck] | None = None) -> Table:
    """Build one table from the paper's rows and the reproduced metrics.

    ``metrics``: variant -> MetricsFile | parsed JSON dict | None (a variant absent from the
    mapping counts as missing). ``labels``: variant -> params.yaml label (the honest name of our
    re-implementation). ``include_paper_only``: keep the rows of other methods (paper values only).
    ``replicates``: variant -> the variants repeating it with other seeds (their metrics in
    ``metrics`` too); their cells get the mean ± std over seeds. ``run_checks``: variant -> its
    training check (:mod:`dipe.report.runs`); a failed run is flagged in its row, and the notes
    state the rule and what was checked (None: no check, no note). ``floor``: the truth
    metrics' ``floor`` (``dipe.truth``), shown as the exact depth's rows (:func:`floor_rows`).
    """
    files = {v: _as_metrics_file(v, table.protocol, metrics.get(v)) for v in table.variants()}
    repeat_files = {v: [_as_metrics_file(r, table.protocol, metrics.get(r)) for r in reps]
                    for v, reps in (replicates or {}).items() if v in files}
    rows = _build_rows(table, files, repeat_files, labels or {}, include_paper_only, run_checks)
    rows = _with_floor(rows, floor_rows(table, floor))
    shown = [*files, *(f.variant for reps in repeat_files.values() for f in reps)]
    all_notes = (*notes, *_profile_warning(files), *check_notes(shown, run_checks),
                 *((table.legend,) if table.legend else ()))
    return Table(id=table.id, title=_title(table), protocol=table.protocol,
                 metrics=table.metrics, decimals=table.decimals, columns=table.columns,
                 rows=tuple(rows), regions=tuple(_build_regions(table, files)),
                 sequences=table.sequences,
                 missing=tuple(_missing_notes(table, files, repeat_files, rows)),
                 notes=tuple(all_notes),
                 resampled=_resampled([*files.values(),
                                       *(f for reps in repeat_files.values() for f in reps)]))


# ------------------------------------------------------------------------------------------
# I/O wrappers
# ------------------------------------------------------------------------------------------
def build_tables(results_dir: str | Path, paper: PaperNumbers | None = None,
                 labels: Mapping[str, str] | None = None,
                 table_ids: Iterable[str] | None = None,
                 notes: Sequence[str] = (),
                 replicates: Mapping[str, Sequence[str]] | None = None,
                 variant_notes: Mapping[str, str] | None = None,
                 run_checks: Mapping[str, RunCheck] | None = None,
                 floor: Mapping[str, Any] | None = None) -> list[Table]:
    """Every table (or those in ``table_ids``) from ``<results_dir>/metrics/``; ``replicates``
    and ``run_checks`` as in :func:`build_table` (params.yaml's ``pipeline.seeds``);
    ``variant_notes``: variant -> a note that every table showing it (or one of its replicates)
    carries; ``floor``: the truth metrics' ``floor``, shown in :data:`FLOOR_TABLES`."""
    variant_notes = variant_notes or {}
    replicates = replicates or {}
    paper = paper or load_paper_numbers()
    ids = list(table_ids) if table_ids is not None else list(paper.tables)
    tables = []
    for table_id in ids:
        spec = paper.table(table_id)
        own = spec.variants()
        repeats = {v: list(replicates[v]) for v in own if v in replicates}
        shown = own + [r for reps in repeats.values() for r in reps]
        files = load_protocol(results_dir, spec.protocol, shown)
        extra = protocol_notes(spec.protocol, [files[v] for v in own])
        extra += [variant_notes[v] for v in dict.fromkeys(shown) if v in variant_notes]
        shows_floor = floor if table_id in FLOOR_TABLES else None
        if shows_floor:
            extra.append("Exact depth: the protocol applied to the synthetic world's exact depth "
                         "instead of a network's (at full resolution, and averaged to the "
                         "network's size and resized back): the best any model can score here "
                         "(the velodyne ground truth and the camera see the scene from two places).")
        tables.append(build_table(spec, files, labels, notes=(*notes, *extra),
                                  replicates=repeats, run_checks=run_checks,
                                  floor=shows_floor))
    return tables


# Cityscapes' official labelIds of the classes Table VI's objects may include
CITYSCAPES_OBJECT_CLASSES = {24: "person", 25: "rider", 26: "car", 27: "truck", 28: "bus",
                             29: "caravan", 30: "trailer", 31: "train", 32: "motorcycle",
                             33: "bicycle"}


def _id_ranges(ids: Sequence[int]) -> str:
    """"24–32" for a run of consecutive ids, else the ids listed."""
    ids = sorted(ids)
    if len(ids) > 2 and ids == list(range(ids[0], ids[-1] + 1)):
        return f"{ids[0]}–{ids[-1]}"
    return ", ".join(str(i) for i in ids)


def _objects_note(files: Iterable[MetricsFile]) -> str:
    groups = sorted({(tuple(f.data["object_label_ids"]), str(f.data.get("object_label_ids_from") or ""))
                     for f in files if f.data is not None
                     and isinstance(f.data.get("object_label_ids"), list)})
    if not groups:
        return ("Objects: the Cityscapes object labelIds are recorded in the metrics files "
                "(none available).")
    parts = []
    for ids, source in groups:
        names = ", ".join(CITYSCAPES_OBJECT_CLASSES.get(i, str(i)) for i in ids)
        text = f"labelIds {_id_ranges(ids)} ({names})" + (f", from {source}" if source else "")
        left_out = [i for i in CITYSCAPES_OBJECT_CLASSES if i not in ids]
        if left_out:
            text += (". " + ", ".join(f"{CITYSCAPES_OBJECT_CLASSES[i].capitalize()} ({i})"
                                      for i in left_out)
                     + " is not among them: the authors' released evaluation code tests "
                     "23 < id < 33, although the paper's text lists bicycle "
                     "(`evaluate.cityscapes_objects: text` counts it)")
        parts.append(text)
    return ("Objects: Cityscapes " + "; ".join(parts) + ", as the evaluation JSON records. "
            "Background: every other pixel with ground truth.")


def protocol_notes(protocol: str, files: Iterable[MetricsFile]) -> list[str]:
    """What a reader must know about where our numbers come from, per protocol: Table II's
    split (ours: ``val_selection_cropped``; the paper's: the server's withheld test set) and
    Table VI's object classes (the Cityscapes labelIds the evaluation's JSON records, and the
    classes left out)."""
    if protocol == "benchmark":
        return ["Ours: KITTI depth benchmark `val_selection_cropped` (its test ground truth is "
                "withheld); the paper's: the benchmark server's test set."]
    if protocol == "cityscapes":
        return [_objects_note(files)]
    return []
