"""Every evaluated variant in a table: those that no row of the paper's tables maps.

A variant evaluated under a protocol (``pipeline.evaluate.<protocol>``, or with a metrics file in
``results/metrics/<protocol>/``) that ``paper_numbers.yaml`` maps to no row (a new ablation, the
seed replicates) lands in ``results/tables/variants_<protocol>.{md,csv}``: one row per variant
beside the **base** row (the variant of the protocol's paper rows that overrides the fewest
settings of params.yaml's ``method:``, e.g. ``dipe`` for eigen, ``cs_dipe`` for cityscapes), with
its overrides as params.yaml's ``variants:`` writes them. The values are the first metric of each
region (region protocols), every metric (whole-image protocols), or ATE mean ± std per sequence
(odometry), with the same 95 % intervals as the paper's tables.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import yaml

from dipe.config.seeds import is_run, seed_run
from dipe.io import atomic_write_text
from dipe.report.paper import PaperNumbers, PaperTable
from dipe.report.render import METRIC_HEADERS
from dipe.report.results import MetricsFile, load_metrics, metric_interval, metric_value
from dipe.report.runs import RunCheck, check_notes

__all__ = ["VariantRow", "VariantsTable", "unmapped_variants", "base_variant", "overrides_text",
           "build_variants_table", "render_variants_markdown", "render_variants_csv",
           "write_variants_table", "variants_filename", "load_variant_metrics"]

DASH = "—"
_IGNORED_KEYS = ("label",)  # what names a variant, not what it changes
NO_OVERRIDES = "none: the method block itself"
NOT_DEFINED = "not in params.yaml"


@dataclass(frozen=True)
class Column:
    """One value column: ``metric`` (in ``region`` / ``sequence``) and its header."""

    key: str
    header: str
    metric: str
    region: str | None = None
    sequence: str | None = None


@dataclass(frozen=True)
class VariantRow:
    variant: str
    label: str
    role: str          # "base" | "variant" | "seed replicate of `<base>`"
    overrides: str
    values: Mapping[str, float | None]
    intervals: Mapping[str, tuple[float, float] | None]
    spread: Mapping[str, float | None]  # odometry: the ATE std beside its mean
    check: RunCheck | None = None


@dataclass(frozen=True)
class VariantsTable:
    protocol: str
    base: str | None
    columns: tuple[Column, ...]
    rows: tuple[VariantRow, ...]
    decimals: int
    tables: tuple[str, ...]   # the paper tables of the protocol (whose rows are not repeated)
    notes: tuple[str, ...] = ()


def _protocol_tables(paper: PaperNumbers, protocol: str) -> list[PaperTable]:
    return [t for t in paper.tables.values() if t.protocol == protocol]


def unmapped_variants(paper: PaperNumbers, protocol: str, evaluated: Sequence[str]) -> list[str]:
    """The variants of ``evaluated`` that no table of ``protocol`` maps to a row, in order."""
    mapped = {v for t in _protocol_tables(paper, protocol) for v in t.variants()}
    return [v for v in dict.fromkeys(evaluated) if v not in mapped]


def _changes(params: Mapping[str, Any], variant: str) -> dict[str, Any]:
    """The variant's overrides; a seed run ``<variant>_seed<N>``'s are its variant's and
    ``train: {seed: N}``."""
    variants = params.get("variants") or {}
    if variant not in variants:
        base, seed = seed_run(variant, variants)
        changes = _changes(params, base)
        return {**changes, "train": {**(changes.get("train") or {}), "seed": seed}}
    block = variants.get(variant) or {}
    return {k: v for k, v in block.items() if k not in _IGNORED_KEYS}


def base_variant(paper: PaperNumbers, protocol: str, params: Mapping[str, Any]) -> str | None:
    """The protocol's mapped variant (defined in params.yaml) with the fewest overrides."""
    known = params.get("variants") or {}
    mapped = [v for t in _protocol_tables(paper, protocol) for v in t.variants() if v in known]
    if not mapped:
        return None
    return min(dict.fromkeys(mapped), key=lambda v: len(_changes(params, v)))


def overrides_text(params: Mapping[str, Any], variant: str) -> str:
    """The variant's params.yaml overrides of ``method:`` in YAML's flow style ("none": the base
    method itself; "not in params.yaml" where the variant is not defined, nor a seed run of one)."""
    if not is_run(variant, params.get("variants") or {}):
        return NOT_DEFINED
    changes = _changes(params, variant)
    if not changes:
        return NO_OVERRIDES
    text = yaml.safe_dump(changes, default_flow_style=True, sort_keys=False, width=10_000).strip()
    return text[1:-1] if text.startswith("{") else text


def _columns(paper: PaperNumbers, protocol: str) -> tuple[tuple[Column, ...], int]:
    """The value columns of the protocol's first table (its metrics, regions, sequences)."""
    spec = _protocol_tables(paper, protocol)[0]
    if spec.sequences:
        return tuple(Column(f"{s}/{spec.metrics[0]}", f"Seq. {s} ATE (m)", spec.metrics[0],
                            sequence=s) for s in spec.sequences), spec.decimals
    if spec.regions:
        metric = spec.metrics[0]
        return tuple(Column(f"{r.name}/{metric}", f"{r.label}: {METRIC_HEADERS.get(metric, metric)}",
                            metric, region=r.name) for r in spec.regions), spec.decimals
    return tuple(Column(m, METRIC_HEADERS.get(m, m), m) for m in spec.metrics), spec.decimals


def _role(variant: str, base: str | None, replicates: Mapping[str, Sequence[str]]) -> str:
    if variant == base:
        return "base"
    of = next((b for b, reps in replicates.items() if variant in reps), None)
    return f"seed replicate of `{of}`" if of else "variant"


def build_variants_table(paper: PaperNumbers, protocol: str, params: Mapping[str, Any],
                         metrics: Mapping[str, MetricsFile | Mapping[str, Any] | None],
                         evaluated: Sequence[str], labels: Mapping[str, str] | None = None,
                         replicates: Mapping[str, Sequence[str]] | None = None,
                         run_checks: Mapping[str, RunCheck] | None = None) -> VariantsTable:
    """The table of ``evaluated``'s unmapped variants beside the base row; ``metrics``:
    variant -> its metrics (a MetricsFile, the parsed JSON or None: "—")."""
    labels, replicates, checks = labels or {}, replicates or {}, run_checks or {}
    columns, decimals = _columns(paper, protocol)
    base = base_variant(paper, protocol, params)
    extra = unmapped_variants(paper, protocol, evaluated)
    rows = []
    for variant in ([base] if base else []) + extra:
        found = metrics.get(variant)
        data = found.data if isinstance(found, MetricsFile) else found
        rows.append(VariantRow(
            variant=variant, label=labels.get(variant, variant), role=_role(variant, base, replicates),
            overrides=overrides_text(params, variant),
            values={c.key: metric_value(data, c.metric, c.region, c.sequence) for c in columns},
            intervals={c.key: metric_interval(data, c.metric, c.region, c.sequence) for c in columns},
            spread={c.key: (metric_value(data, "ate_std", c.region, c.sequence)
                            if c.metric == "ate_mean" else None) for c in columns},
            check=checks.get(variant)))
    tables = tuple(t.id for t in _protocol_tables(paper, protocol))
    notes = check_notes([r.variant for r in rows], run_checks)
    return VariantsTable(protocol, base, columns, tuple(rows), decimals, tables, tuple(notes))


def _cell(row: VariantRow, key: str, decimals: int) -> str:
    value = row.values[key]
    if value is None:
        return DASH
    text = f"{value:.{decimals}f}"
    if row.spread.get(key) is not None:
        text += f" ± {row.spread[key]:.{decimals}f}"
    interval = row.intervals[key]
    if interval is not None:
        text += f" ({interval[0]:.{decimals}f}–{interval[1]:.{decimals}f})"
    return text


def _table_names(ids: Sequence[str]) -> str:
    return ", ".join(f"Table {i}" if i.isupper() else f"the {i.replace('_', '-')} table" for i in ids)


def render_variants_markdown(table: VariantsTable) -> str:
    """A title, the base row and one row per variant, and notes."""
    lines = [f"# Variants evaluated under `{table.protocol}` beyond the paper's rows", ""]
    extra = [r for r in table.rows if r.role != "base"]
    if not extra:
        lines.append(f"Every variant evaluated under `{table.protocol}` is a row of "
                     f"{_table_names(table.tables)}.")
        return "\n".join(lines) + "\n"
    header = ["Variant", "Role", "Overrides of `method:` (params.yaml)"] + [c.header for c in table.columns]
    lines += ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for row in table.rows:
        name = f"`{row.variant}` {row.label}" + (" ⚠ failed training" if row.check and row.check.failed else "")
        cells = [name, row.role, row.overrides if row.overrides in (NO_OVERRIDES, NOT_DEFINED)
                 else f"`{row.overrides}`"] + [_cell(row, c.key, table.decimals) for c in table.columns]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    lines += ["", f"Our rows: value (95 % bootstrap interval); {DASH} where not available. Numbers: "
              f"`results/metrics/{table.protocol}/<variant>.json`; the rows the paper has are in "
              f"{_table_names(table.tables)}.", ""]
    lines += [f"{note}\n" for note in table.notes]
    return "\n".join(lines).rstrip("\n") + "\n"


def render_variants_csv(table: VariantsTable) -> str:
    """One line per row, full precision: variant, role, overrides, then ``<key>, <key>_lo,
    <key>_hi`` per column (odometry also ``<key>_std``), and the training check."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    odometry = any(c.metric == "ate_mean" for c in table.columns)
    suffixes = ("", "_lo", "_hi") + (("_std",) if odometry else ())
    writer.writerow(["protocol", "variant", "label", "role", "overrides"]
                    + [f"{c.key}{s}" for c in table.columns for s in suffixes] + ["training"])

    def num(value: float | None) -> str:
        return "" if value is None else repr(float(value))

    for row in table.rows:
        values = []
        for c in table.columns:
            lo, hi = row.intervals[c.key] or (None, None)
            values += [num(row.values[c.key]), num(lo), num(hi)]
            if odometry:
                values.append(num(row.spread.get(c.key)))
        writer.writerow([table.protocol, row.variant, row.label, row.role, row.overrides] + values
                        + [row.check.status if row.check else ""])
    return out.getvalue()


def variants_filename(protocol: str, ext: str = "md") -> str:
    return f"variants_{protocol}.{ext}"


def write_variants_table(table: VariantsTable, tables_dir: str | Path) -> list[Path]:
    """``variants_<protocol>.md`` and ``.csv`` under ``tables_dir``, atomically."""
    return [atomic_write_text(Path(tables_dir) / variants_filename(table.protocol, ext), render(table))
            for ext, render in (("md", render_variants_markdown), ("csv", render_variants_csv))]


def load_variant_metrics(results_dir: str | Path, protocol: str,
                         evaluated: Sequence[str]) -> tuple[list[str], dict[str, MetricsFile]]:
    """(the variants evaluated: ``evaluated`` then any other metrics file of the protocol, their
    metrics files)."""
    folder = Path(results_dir) / "metrics" / protocol
    on_disk = sorted(p.stem for p in folder.glob("*.json")) if folder.is_dir() else []
    names = list(dict.fromkeys([*evaluated, *on_disk]))
    return names, {v: load_metrics(results_dir, protocol, v) for v in names}
