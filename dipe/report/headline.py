"""The headline numbers: DiPE and its main comparisons, ours beside the paper's, read from the
rendered tables' CSVs (``results/tables/table_{1,3,4}.csv``), so that the README's block and
``python -m dipe summary`` quote exactly what the tables hold.

Each row is a params.yaml variant; each column a (table CSV, region) of abs rel: the Eigen split
(Tables I / III), and Table IV's background and dynamic objects. A cell is our seed-0 value, the
mean ± std over seeds where the row has replicates, and the paper's value.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

__all__ = ["ROWS", "COLUMNS", "COMPARISONS", "Cell", "Headline", "load_headline",
           "seed_verdicts", "headline_markdown", "headline_text"]

# (variant, what it is): DiPE, each of its two changes taken away, both, and the references
ROWS: tuple[tuple[str, str], ...] = (
    ("dipe", "DiPE"),
    ("baseline2_weighted", "DiPE w/o outlier masking"),
    ("baseline2_outlier", "DiPE w/o weighted multi-scale"),
    ("baseline2", "Baseline II (neither)"),
    ("monodepth2_m", "Monodepth2-M"),
    ("monodepth2_s", "Monodepth2-S (stereo)"),
    ("dorn", "DORN-style (depth-supervised)"),
)
# (header, the CSVs that may hold the row, in order, region)
COLUMNS: tuple[tuple[str, tuple[str, ...], str | None], ...] = (
    ("Eigen", ("table_1.csv", "table_3.csv"), None),
    ("Background", ("table_4.csv",), "background"),
    ("Dynamic objects", ("table_4.csv",), "dynamic"),
)
# (variant, the row it is compared with, what the comparison asks): the seed verdicts
COMPARISONS: tuple[tuple[str, str, str], ...] = (
    ("dipe", "baseline2_weighted", "outlier masking"),
    ("dipe", "baseline2", "both changes"),
)
METRIC = "abs_rel"
FAILED_MARK = "⚠"


@dataclass(frozen=True)
class Cell:
    ours: float | None = None
    seed_mean: float | None = None
    seed_std: float | None = None
    seeds: int = 0
    paper: float | None = None


@dataclass(frozen=True)
class Headline:
    rows: tuple[tuple[str, str, bool, tuple[Cell, ...]], ...]  # (variant, name, failed, cells)
    profile_note: str  # the tables' "Reproduced under ..." note ("" where none)
    sources: tuple[str, ...]  # the CSVs read
    missing: tuple[str, ...]  # the CSVs that were not there


def _float(text: str | None) -> float | None:
    if text is None or text == "":
        return None
    value = float(text)
    return value if math.isfinite(value) else None


def _read(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def _cell(rows: Sequence[Mapping[str, str]], variant: str, region: str | None) -> Cell | None:
    """The cell of ``variant`` in ``region`` ("" for whole-image tables), or None."""
    def find(source: str) -> Mapping[str, str] | None:
        return next((r for r in rows if r.get("variant") == variant and r.get("source") == source
                     and (r.get("region") or None) == region), None)

    ours, paper = find("ours"), find("paper")
    if ours is None and paper is None:
        return None
    seeds = (ours or {}).get(f"{METRIC}_seeds") or ""
    return Cell(ours=_float((ours or {}).get(METRIC)),
                seed_mean=_float((ours or {}).get(f"{METRIC}_seed_mean")),
                seed_std=_float((ours or {}).get(f"{METRIC}_seed_std")),
                seeds=int(seeds) if seeds else 0, paper=_float((paper or {}).get(METRIC)))


def _profile_note(tables_dir: Path) -> str:
    path = tables_dir / "table_1.md"
    if not path.is_file():
        return ""
    return next((line.strip() for line in path.read_text().splitlines()
                 if line.startswith("Reproduced under")), "")


def load_headline(results_dir: str | Path) -> Headline:
    """The headline rows from ``<results_dir>/tables/``; a missing CSV leaves its cells empty."""
    tables_dir = Path(results_dir) / "tables"
    names = list(dict.fromkeys(n for _, files, _ in COLUMNS for n in files))
    read = {n: _read(tables_dir / n) for n in names if (tables_dir / n).is_file()}
    rows = []
    for variant, name in ROWS:
        cells, failed = [], False
        for _, files, region in COLUMNS:
            found = next((c for c in (_cell(read[f], variant, region) for f in files if f in read)
                          if c is not None), None)
            cells.append(found or Cell())
            failed |= any(r.get("variant") == variant and r.get("training") == "failed"
                          for f in files if f in read for r in read[f])
        rows.append((variant, name, failed, tuple(cells)))
    return Headline(tuple(rows), _profile_note(tables_dir),
                    tuple(f"results/tables/{n}" for n in names if n in read),
                    tuple(f"results/tables/{n}" for n in names if n not in read))


def _num(value: float | None) -> str:
    return "—" if value is None else f"{value:.3f}"


def _ours(cell: Cell) -> str:
    text = _num(cell.ours)
    if cell.seed_mean is not None:
        text += f"; {_num(cell.seed_mean)} ± {_num(cell.seed_std)} ({cell.seeds} seeds)"
    return text


def seed_verdicts(headline: Headline) -> list[str]:
    """Per comparison and column where both rows have seed statistics: the difference of the seed
    means against the larger seed std (a difference within it is not a finding)."""
    rows = {variant: (name, cells) for variant, name, _, cells in headline.rows}
    out = []
    for a, b, what in COMPARISONS:
        if a not in rows or b not in rows:
            continue
        (name_a, cells_a), (name_b, cells_b) = rows[a], rows[b]
        for (header, _, _), ca, cb in zip(COLUMNS, cells_a, cells_b):
            if ca.seed_mean is None or cb.seed_mean is None:
                continue
            diff = ca.seed_mean - cb.seed_mean
            spread = max(ca.seed_std, cb.seed_std)
            side = "ahead" if diff < 0 else "behind"
            if round(abs(diff), 3) == round(spread, 3):
                verdict = "about as large as"
            else:
                verdict = "beyond" if abs(diff) > spread else "within"
            out.append(f"{header}, {what}: {name_a} {_num(ca.seed_mean)} ± {_num(ca.seed_std)} "
                       f"({ca.seeds} seeds) against {name_b} {_num(cb.seed_mean)} ± "
                       f"{_num(cb.seed_std)} ({cb.seeds}): {name_a} is {side} by {abs(diff):.3f}, "
                       f"{verdict} the larger seed std ({spread:.3f}).")
    return out


def headline_markdown(headline: Headline, seed_sentences: bool = True) -> str:
    """A Markdown table (ours, the paper's, per column) and the notes that go with it
    (``seed_sentences``: with the sentences on the seed spread, which the README leaves to the
    claims scorecard)."""
    header = ["Abs rel ↓"] + [f"{h}: {who}" for h, _, _ in COLUMNS for who in ("ours", "paper")]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for variant, name, failed, cells in headline.rows:
        label = f"{name} (`{variant}`)" + (f" {FAILED_MARK} failed training" if failed else "")
        values = [v for c in cells for v in (_ours(c), _num(c.paper))]
        lines.append("| " + " | ".join([label, *values]) + " |")
    notes = ["Ours: seed 0's value; where a row was trained with several seeds, then the "
             "mean ± std over them. Eigen: the Eigen test split (Tables I and III); background "
             "and dynamic objects: Table IV's regions. From "
             + ", ".join(f"`{s}`" for s in headline.sources) + "."]
    verdicts = seed_verdicts(headline) if seed_sentences else []
    if verdicts:
        notes.append("Over seeds (the paper's claim needs a difference beyond the seed spread):\n\n"
                     + "\n".join(f"- {v}" for v in verdicts))
    if headline.profile_note:
        notes.append(headline.profile_note)
    if headline.missing:
        notes.append("Not rendered yet (their cells show —): "
                     + ", ".join(f"`{m}`" for m in headline.missing) + ".")
    return "\n".join(lines) + "\n\n" + "\n\n".join(notes) + "\n"


def headline_text(headline: Headline, width: int = 80) -> str:
    """The headline as plain text of at most ``width`` columns (``python -m dipe summary``)."""
    name_w, col_w = 30, 15
    lines = ["Abs rel on the test splits, lower is better: ours / the paper's."]
    if headline.profile_note:
        lines.append(headline.profile_note)
    lines.append("")
    lines.append(" " * name_w + "".join(h.split()[0].ljust(col_w) for h, _, _ in COLUMNS))
    lines.append(" " * name_w + "".join("ours   paper".ljust(col_w) for _ in COLUMNS))
    for _, name, failed, cells in headline.rows:
        label = (name + (f" {FAILED_MARK}" if failed else ""))[:name_w - 1]
        lines.append(label.ljust(name_w) + "".join(
            f"{_num(c.ours):<6} {_num(c.paper):<6}".ljust(col_w) for c in cells))
        if any(c.seed_mean is not None for c in cells):
            seeds = max(c.seeds for c in cells)
            lines.append(f"  mean ± std, {seeds} seeds".ljust(name_w) + "".join(
                (f"{_num(c.seed_mean)}±{_num(c.seed_std)}" if c.seed_mean is not None else "")
                .ljust(col_w) for c in cells))
    if any(failed for _, _, failed, _ in headline.rows):
        lines.append(f"{FAILED_MARK}: the training failed (see the table's notes).")
    if headline.missing:
        lines.append("Not rendered yet: " + ", ".join(headline.missing))
    wrapped = []
    for line in lines:
        while len(line) > width:
            cut = line.rfind(" ", 0, width)
            cut = cut if cut > 0 else width
            wrapped.append(line[:cut].rstrip())
            line = line[cut:].lstrip()
        wrapped.append(line.rstrip())
    return "\n".join(wrapped) + "\n"
