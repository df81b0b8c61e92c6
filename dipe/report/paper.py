"""The paper's reported numbers (Tables I-VI) as typed, validated data.

The numbers live in ``paper_numbers.yaml`` beside this module (package data); this module only
loads and checks them. A :class:`PaperTable` holds the rows of one table in the paper's order; a
:class:`PaperRow` is one printed row (Table V: one row per sequence, so that every row maps a
metric name to one number). Rows we reproduce carry the params.yaml ``variant`` that does it.

Depends on nothing of the project but PyYAML.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

__all__ = [
    "PAPER_NUMBERS_FILE",
    "Region",
    "PaperRow",
    "PaperTable",
    "PaperNumbers",
    "load_paper_numbers",
    "TABLE_IDS",
]

PAPER_NUMBERS_FILE = "paper_numbers.yaml"
TABLE_IDS = ("I", "II", "III", "IV", "V", "VI")

# keys a row may carry besides its values; everything else is an error (a typo would vanish)
_ROW_KEYS = {"label", "values", "sequences", "group", "region", "variant", "note", "train",
             "resolution", "frames", "full_res", "weighted", "outlier", "dagger", "f"}
_TABLE_KEYS = {"label", "caption", "protocol", "metrics", "decimals", "columns", "legend", "rows",
               "regions", "sequences", "ours_only"}


@dataclass(frozen=True)
class Region:
    """A region of Tables IV/VI: ``pixels_k`` pixels with GT (thousands), ``percent`` of all."""

    name: str
    label: str
    pixels_k: float
    percent: float


@dataclass(frozen=True)
class PaperRow:
    """One printed row: ``values`` maps metric name -> the paper's number (``None``: not given).

    ``extra`` holds the table's other columns (``train``, ``resolution``, ``frames``, the Table III
    check-marks ``full_res``/``weighted``/``outlier``, ``f``); ``index`` is the row's position in
    the printed table (Table V's two sequence rows of one printed row share it).
    """

    table: str
    index: int
    label: str
    values: Mapping[str, float | None]
    group: str | None = None
    region: str | None = None
    sequence: str | None = None
    variant: str | None = None
    note: str | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class PaperTable:
    id: str
    label: str
    caption: str
    protocol: str
    metrics: tuple[str, ...]
    decimals: int
    rows: tuple[PaperRow, ...]
    columns: tuple[str, ...] = ()
    legend: str = ""
    regions: tuple[Region, ...] = ()
    sequences: tuple[str, ...] = ()

    def region(self, name: str) -> Region:
        for region in self.regions:
            if region.name == name:
                return region
        raise KeyError(f"table {self.id} has no region {name!r}; regions: "
                       f"{', '.join(r.name for r in self.regions) or 'none'}")

    def select(self, *, region: str | None = None, sequence: str | None = None,
               group: str | None = None, label: str | None = None,
               variant: str | None = None) -> list[PaperRow]:
        """The rows matching every given field, in the paper's order."""
        wanted = {"region": region, "sequence": sequence, "group": group, "label": label,
                  "variant": variant}
        return [row for row in self.rows
                if all(v is None or getattr(row, k) == v for k, v in wanted.items())]

    def row(self, **fields: str) -> PaperRow:
        """The one row matching ``fields`` (see :meth:`select`); an error if none or several."""
        rows = self.select(**fields)
        if len(rows) != 1:
            raise KeyError(f"table {self.id}: {len(rows)} rows match {fields} (need exactly one)")
        return rows[0]

    def variants(self) -> list[str]:
        """The params.yaml variants this table reproduces, in first-appearance order."""
        return list(dict.fromkeys(r.variant for r in self.rows if r.variant))


@dataclass(frozen=True)
class PaperNumbers:
    source: str
    tables: Mapping[str, PaperTable]
    path: str = ""

    def table(self, table_id: str) -> PaperTable:
        try:
            return self.tables[table_id]
        except KeyError:
            raise KeyError(f"no table {table_id!r} in {self.path or PAPER_NUMBERS_FILE}; tables: "
                           f"{', '.join(self.tables)}") from None

    def value(self, table_id: str, metric: str, **fields: str) -> float | None:
        """The paper's value of ``metric`` in the one row of ``table_id`` matching ``fields``."""
        row = self.table(table_id).row(**fields)
        if metric not in row.values:
            raise KeyError(f"table {table_id} row {row.label!r} has no metric {metric!r}")
        return row.values[metric]

    def variants(self) -> list[str]:
        return list(dict.fromkeys(v for t in self.tables.values() for v in t.variants()))


# ------------------------------------------------------------------------------------------
# Loading and validation
# ------------------------------------------------------------------------------------------
def _default_path() -> Path:
    return Path(str(resources.files("dipe.report").joinpath(PAPER_NUMBERS_FILE)))


def _number(value: Any, where: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where} = {value!r}: expected a number")
    return float(value)


def _parse_values(values: Any, metrics: tuple[str, ...], where: str,
                  ours_only: tuple[str, ...] = ()) -> dict[str, float | None]:
    """The paper's value of every metric (``ours_only``: metrics the paper does not report,
    always None and never given)."""
    if not isinstance(values, Mapping):
        raise ValueError(f"{where}: expected a mapping metric -> value")
    printed = [m for m in metrics if m not in ours_only]
    unknown = set(values) - set(printed)
    if unknown:
        raise ValueError(f"{where}: unknown metric(s) {sorted(unknown)}; the table's metrics: "
                         f"{printed}")
    missing = [m for m in printed if m not in values]
    if missing:
        raise ValueError(f"{where}: missing metric(s) {missing}")
    return {m: None if m in ours_only else _number(values[m], f"{where}.{m}") for m in metrics}


def _parse_table(table_id: str, raw: Mapping[str, Any], where: str,
                 paper_values: bool = True) -> PaperTable:
    if not isinstance(raw, Mapping):
        raise ValueError(f"{where}: expected a mapping")
    unknown = set(raw) - _TABLE_KEYS
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {sorted(unknown)}")
    for key in ("label", "protocol", "metrics", "rows"):
        if key not in raw:
            raise ValueError(f"{where}: missing key {key!r}")
    # ours_only: columns of our rows the paper does not report (e.g. the errors' direction)
    ours_only = tuple(str(m) for m in raw.get("ours_only") or ())
    metrics = tuple(str(m) for m in raw["metrics"]) + ours_only
    regions = tuple(
        Region(name=str(r["name"]), label=str(r["label"]), pixels_k=float(r["pixels_k"]),
               percent=float(r["percent"]))
        for r in raw.get("regions") or ())
    region_names = {r.name for r in regions}
    sequences = tuple(str(s) for s in raw.get("sequences") or ())
    rows: list[PaperRow] = []
    for index, row in enumerate(raw["rows"]):
        rwhere = f"{where}.rows[{index}]"
        if not isinstance(row, Mapping) or "label" not in row:
            raise ValueError(f"{rwhere}: expected a mapping with a 'label'")
        unknown = set(row) - _ROW_KEYS
        if unknown:
            raise ValueError(f"{rwhere} ({row['label']!r}): unknown key(s) {sorted(unknown)}")
        region = row.get("region")
        if regions and region not in region_names:
            raise ValueError(f"{rwhere} ({row['label']!r}): region {region!r} is not one of "
                             f"{sorted(region_names)}")
        if not regions and region is not None:
            raise ValueError(f"{rwhere}: table {table_id} declares no regions")
        extra = {k: row[k] for k in ("train", "resolution", "frames", "full_res", "weighted",
                                     "outlier", "dagger", "f") if k in row}
        common = dict(table=table_id, index=index, label=str(row["label"]),
                      group=None if row.get("group") is None else str(row["group"]),
                      region=region, variant=row.get("variant"), note=row.get("note"),
                      extra=extra)
        if sequences:
            per_sequence = row.get("sequences")
            if not isinstance(per_sequence, Mapping) or set(per_sequence) != set(sequences):
                raise ValueError(f"{rwhere} ({row['label']!r}): expected 'sequences' with keys "
                                 f"{list(sequences)}")
            for seq in sequences:
                rows.append(PaperRow(sequence=seq, values=_parse_values(
                    per_sequence[seq], metrics, f"{rwhere}.sequences.{seq}", ours_only), **common))
        elif paper_values:
            rows.append(PaperRow(values=_parse_values(row.get("values"), metrics,
                                                      f"{rwhere}.values", ours_only), **common))
        else:
            if "values" in row:
                raise ValueError(f"{rwhere}: this table has no paper values")
            rows.append(PaperRow(values={m: None for m in metrics}, **common))
    return PaperTable(
        id=table_id, label=str(raw["label"]), caption=str(raw.get("caption", "")),
        protocol=str(raw["protocol"]), metrics=metrics, decimals=int(raw.get("decimals", 3)),
        rows=tuple(rows), columns=tuple(str(c) for c in raw.get("columns") or ()),
        legend=str(raw.get("legend", "")), regions=regions, sequences=sequences)


def parse_paper_numbers(data: Mapping[str, Any], path: str = PAPER_NUMBERS_FILE) -> PaperNumbers:
    """Validate the YAML's content (errors name the file and the key) into :class:`PaperNumbers`."""
    if not isinstance(data, Mapping) or "tables" not in data:
        raise ValueError(f"{path}: expected a mapping with 'tables'")
    tables: dict[str, PaperTable] = {}
    for table_id, raw in (data.get("tables") or {}).items():
        tables[str(table_id)] = _parse_table(str(table_id), raw, f"{path}: tables.{table_id}")
    for table_id, raw in (data.get("extra_tables") or {}).items():
        tables[str(table_id)] = _parse_table(str(table_id), raw, f"{path}: extra_tables.{table_id}",
                                             paper_values=False)
    missing = [t for t in TABLE_IDS if t not in tables]
    if missing:
        raise ValueError(f"{path}: missing table(s) {missing}")
    return PaperNumbers(source=str(data.get("source", "")), tables=tables, path=path)


@functools.lru_cache(maxsize=4)
def _load_cached(path: str) -> PaperNumbers:
    file = Path(path)
    try:
        data = yaml.safe_load(file.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{file}: no such paper-numbers file") from None
    except yaml.YAMLError as err:
        raise ValueError(f"{file}: not valid YAML: {err}") from None
    return parse_paper_numbers(data, str(file))


def load_paper_numbers(path: str | Path | None = None) -> PaperNumbers:
    """Load (once, cached) the paper's numbers; ``path`` defaults to the packaged YAML."""
    return _load_cached(str(Path(path) if path is not None else _default_path()))


def unknown_variants(numbers: PaperNumbers, variant_names: Iterable[str]) -> list[str]:
    """Variants the paper numbers map rows to that params.yaml does not define."""
    known = set(variant_names)
    return [v for v in numbers.variants() if v not in known]
