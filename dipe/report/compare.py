"""``python -m dipe compare``: this checkout's results against the committed ones, row by row.

A rerun of the pipeline on another machine gives the committed digits where its CPU runs the same
kernels (``dipe.kernels``: pinned to AVX2, the default, on any x86-64 CPU with AVX2, with the same
torch), and otherwise another run: float rounding differs and a training amplifies it as it
amplifies a change of seed. So each row's headline figures (Eigen abs rel; per motion pattern abs
rel and bias; the benchmark's SILog; odometry's ATE; Cityscapes' objects' abs rel) are classed

- ``identical``: the same number, digit for digit;
- ``within the seed spread``: differs by at most twice the sample standard deviation over the
  row's seeds (the rows trained at several seeds: ``pipeline.seeds``, the study's);
- ``outside the seed spread``: differs by more;
- ``differs (no seed spread)``: differs, and the row has one seed, so no yardstick;

and each claim's verdict the same or not. The committed side is a git ref (default ``HEAD``) or a
folder; which machine made it is in its ``machine.json`` (:func:`record_machine`), and the report
says up front whether identical digits are to be expected here. Pure functions over two loaded
result folders, plus the git extraction and the command.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import shutil
import tarfile
import tempfile
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from dipe.config.seeds import SEED_RUN
from dipe.report.results import metric_value
from dipe.report.tables import seed_statistics

__all__ = ["FIGURES", "Figure", "RowComparison", "load_figures", "seed_spreads", "compare_figures",
           "compare_claims", "expectation", "report_markdown", "summary_lines", "results_digest",
           "record_machine", "MACHINE_FILE", "extract_ref", "add_arguments", "main"]

MACHINE_FILE = "machine.json"
"""``<results>/machine.json``: the machine and kernels that made the results, and their digest."""
SPREAD_FACTOR = 2.0


@dataclass(frozen=True)
class Figure:
    """One compared number: ``protocol``, ``run`` (a variant or ``<variant>_seed<N>``), ``name``
    (e.g. ``abs_rel``, ``dissimilar/bias``, ``09/ate_mean``)."""

    protocol: str
    run: str
    name: str


FIGURES: dict[str, tuple[tuple[str, str | None, str | None], ...]] = {
    "eigen": (("abs_rel", None, None),),
    "regions": tuple((metric, region, None) for region in ("background", "dynamic", "similar", "dissimilar")
                     for metric in ("abs_rel", "bias")),
    "benchmark": (("silog", None, None), ("abs_rel", None, None)),
    "odometry": (("ate_mean", None, "09"), ("ate_mean", None, "10")),
    "cityscapes": (("abs_rel", "objects", None), ("abs_rel", "background", None)),
}
"""Per protocol the (metric, region, sequence) of each row that is compared."""


def _name(metric: str, region: str | None, sequence: str | None) -> str:
    return "/".join(x for x in (sequence, region, metric) if x)


def load_figures(results: str | Path) -> dict[Figure, float]:
    """Every figure of :data:`FIGURES` in ``<results>/metrics/<protocol>/<run>.json``."""
    out = {}
    for protocol, specs in FIGURES.items():
        folder = Path(results) / "metrics" / protocol
        for path in sorted(folder.glob("*.json")) if folder.is_dir() else []:
            data = json.loads(path.read_text())
            for metric, region, sequence in specs:
                value = metric_value(data, metric, region, sequence)
                if value is not None and math.isfinite(value):
                    out[Figure(protocol, path.stem, _name(metric, region, sequence))] = float(value)
    return out


def seed_spreads(figures: Mapping[Figure, float]) -> dict[tuple[str, str, str], float]:
    """(protocol, base variant, name) -> the sample standard deviation over the variant's seeds
    (the variant itself as seed 0, ``<variant>_seed<N>`` the others), where it has two or more."""
    groups: dict[tuple[str, str, str], list[float]] = {}
    for figure, value in figures.items():
        groups.setdefault((figure.protocol, _base(figure.run), figure.name), []).append(value)
    spreads = {key: seed_statistics(values)[1] for key, values in groups.items()}
    return {key: std for key, std in spreads.items() if std is not None}


@dataclass(frozen=True)
class RowComparison:
    figure: Figure
    committed: float | None
    ours: float | None
    spread: float | None
    status: str  # identical | within the seed spread | outside the seed spread | differs (no seed spread) | missing here | new here

    @property
    def difference(self) -> float | None:
        return None if self.committed is None or self.ours is None else self.ours - self.committed


def _base(run: str) -> str:
    match = SEED_RUN.match(run)
    return match["variant"] if match else run


def compare_figures(committed: Mapping[Figure, float], ours: Mapping[Figure, float]) -> list[RowComparison]:
    """Each figure of either side, classed (module docstring); the yardstick is the committed
    results' seed spread of the row."""
    spreads = seed_spreads(committed)
    rows = []
    for figure in sorted(set(committed) | set(ours), key=lambda f: (f.protocol, f.run, f.name)):
        a, b = committed.get(figure), ours.get(figure)
        spread = spreads.get((figure.protocol, _base(figure.run), figure.name))
        if a is None:
            status = "new here"
        elif b is None:
            status = "missing here"
        elif a == b:
            status = "identical"
        elif spread is None:
            status = "differs (no seed spread)"
        else:
            status = "within the seed spread" if abs(b - a) <= SPREAD_FACTOR * spread else "outside the seed spread"
        rows.append(RowComparison(figure, a, b, spread, status))
    return rows


def _claims(path: Path) -> dict[str, tuple[str, str]]:
    if not path.is_file():
        return {}
    with open(path, newline="") as handle:
        return {r["id"]: (r["claim"], r["verdict"]) for r in csv.DictReader(handle)}


def compare_claims(committed: str | Path, ours: str | Path, tables: str = "tables"
                   ) -> list[tuple[str, str, str | None, str | None]]:
    """(claim id, claim, committed verdict, our verdict) for each claim of either scorecard."""
    a = _claims(Path(committed) / tables / "claims.csv")
    b = _claims(Path(ours) / tables / "claims.csv")
    return [(cid, (a.get(cid) or b.get(cid))[0], a.get(cid, (None, None))[1], b.get(cid, (None, None))[1])
            for cid in list(dict.fromkeys([*a, *b]))]


def results_digest(results: str | Path) -> str:
    """SHA-256 over every metrics JSON under ``<results>/metrics`` (path and bytes, sorted)."""
    import hashlib

    digest = hashlib.sha256()
    root = Path(results) / "metrics"
    for path in sorted(root.rglob("*.json")) if root.is_dir() else []:
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def record_machine(results: str | Path) -> bool:
    """Write ``<results>/machine.json`` (this machine, its kernels, the results' digest) when the
    results differ from those it records (a rerun that reproduced them digit for digit leaves it,
    and so ``git status``, as it was). Returns whether it wrote."""
    from dipe import kernels
    from dipe.io import atomic_write_json

    path = Path(results) / MACHINE_FILE
    digest = results_digest(results)
    if path.is_file():
        try:
            if json.loads(path.read_text()).get("results_digest") == digest:
                return False
        except ValueError:
            pass
    atomic_write_json(path, {"results_digest": digest, "machine": kernels.machine()})
    return True


def expectation(committed_machine: Mapping[str, Any] | None, here: Mapping[str, Any]) -> str:
    """Whether identical digits are to be expected here, in a sentence."""
    if not committed_machine:
        return "The committed results record no machine: whether the digits can match is unknown."
    made = committed_machine.get("machine", committed_machine)
    same = (made.get("kernels") == here.get("kernels") == "avx2"
            and made.get("torch_cpu_capability") == here.get("torch_cpu_capability") == "AVX2"
            and made.get("torch") == here.get("torch"))
    where = (f"made on {made.get('cpu')} (torch {made.get('torch')}, {made.get('torch_cpu_capability')} "
             f"kernels, kernels setting {made.get('kernels')})")
    if same:
        return (f"The committed results were {where}; this machine runs the same kernels and torch "
                f"({here.get('cpu')}), so identical digits are expected.")
    return (f"The committed results were {where}; this machine runs torch {here.get('torch')} with "
            f"{here.get('torch_cpu_capability')} kernels (setting {here.get('kernels')}), so the "
            "trainings are other runs: compare against the seed spread, not digit by digit.")


def summary_lines(rows: Sequence[RowComparison], claims: Sequence[tuple[str, str, str | None, str | None]]
                  ) -> list[str]:
    """A few lines: how many figures fall in each class, which claims changed their verdict."""
    counts: dict[str, int] = {}
    for row in rows:
        counts[row.status] = counts.get(row.status, 0) + 1
    lines = [f"{len(rows)} figures: " + ", ".join(f"{n} {status}" for status, n in counts.items())]
    moved = [r for r in rows if r.status in ("outside the seed spread", "differs (no seed spread)")]
    for row in sorted(moved, key=lambda r: -abs(r.difference or 0.0))[:5]:
        lines.append(f"  {row.figure.protocol} {row.figure.run} {row.figure.name}: {row.committed:.4f} -> "
                     f"{row.ours:.4f} ({row.status}" + (f", spread {row.spread:.4f}" if row.spread else "") + ")")
    changed = [c for c in claims if c[2] != c[3]]
    lines.append(f"{len(claims)} claims: {len(claims) - len(changed)} with the same verdict"
                 + (", changed: " + "; ".join(f"{cid} {a} -> {b}" for cid, _, a, b in changed) if changed else ""))
    return lines


def report_markdown(title: str, expected: str, rows: Sequence[RowComparison],
                    claims: Sequence[tuple[str, str, str | None, str | None]]) -> str:
    """The full report of one results folder: the expectation, every figure, every claim."""
    def num(x: float | None) -> str:
        return "—" if x is None else f"{x:.4f}"

    lines = [f"# {title}", "", expected, "", *summary_lines(rows, claims), "",
             "| Protocol | Run | Figure | Committed | Here | Difference | Seed spread (std) | Status |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        diff = r.difference
        lines.append(f"| {r.figure.protocol} | `{r.figure.run}` | {r.figure.name} | {num(r.committed)} | "
                     f"{num(r.ours)} | {'—' if diff is None else f'{diff:+.4f}'} | {num(r.spread)} | {r.status} |")
    lines += ["", "| Claim | Committed verdict | Here | Same |", "|---|---|---|---|"]
    for cid, claim, a, b in claims:
        lines.append(f"| {claim} (`{cid}`) | {a or '—'} | {b or '—'} | {'yes' if a == b else '**no**'} |")
    return "\n".join(lines) + "\n"


def extract_ref(ref: str, paths: Iterable[str], repo: str | Path = ".") -> Path:
    """The folders ``paths`` as git holds them at ``ref``, extracted into a temporary folder."""
    target = Path(tempfile.mkdtemp(prefix="dipe-compare-"))
    proc = subprocess.run(["git", "archive", "--format=tar", ref, *paths], cwd=repo, capture_output=True)
    if proc.returncode:
        from dipe.errors import DipeInputError

        raise DipeInputError(f"git archive {ref} {' '.join(paths)}: {proc.stderr.decode().strip()}")
    with tarfile.open(fileobj=BytesIO(proc.stdout)) as archive:
        archive.extractall(target, filter="data")
    return target


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--against", default="HEAD",
                        help="the committed results: a git ref (default: %(default)s) or a results folder")
    parser.add_argument("--results", default="results", help="this checkout's results (default: %(default)s)")
    parser.add_argument("--report", default="runs/compare/report.md",
                        help="the full report (default: %(default)s)")
    parser.add_argument("--record-machine", action="store_true",
                        help="first write <results>/machine.json (and the study's) where the results "
                             "differ from those it records (what ./run.sh repro does at its end)")


def main(args: argparse.Namespace) -> int:
    ours = Path(args.results)
    folders = [("the default pipeline", Path()), ("the study", Path("study"))]
    if args.record_machine:
        for _, sub in folders:
            if (ours / sub / "metrics").is_dir():
                record_machine(ours / sub)
    extracted = None
    if Path(args.against).is_dir():
        committed, against = Path(args.against), str(args.against)
    else:
        extracted = extract_ref(args.against, [args.results])
        committed, against = extracted / args.results, f"git {args.against}"
    try:
        return _compare(ours, committed, against, folders, args.report)
    finally:
        if extracted is not None:
            shutil.rmtree(extracted, ignore_errors=True)


def _compare(ours: Path, committed: Path, against: str, folders: Sequence[tuple[str, Path]],
             report: str) -> int:
    from dipe import kernels
    from dipe.io import atomic_write_text

    here = kernels.machine()
    sections = []
    for title, sub in folders:
        if not (committed / sub / "metrics").is_dir() or not (ours / sub / "metrics").is_dir():
            continue
        machine_file = committed / sub / MACHINE_FILE
        made = json.loads(machine_file.read_text()) if machine_file.is_file() else None
        expected = expectation(made, here)
        rows = compare_figures(load_figures(committed / sub), load_figures(ours / sub))
        claims = compare_claims(committed / sub, ours / sub)
        sections.append(report_markdown(f"{title}: {ours / sub} against {against}", expected, rows, claims))
        print(f"{title}: {expected}")
        print("\n".join(summary_lines(rows, claims)))
    atomic_write_text(report, "\n".join(sections))
    print(f"full report: {report}")
    return 0
