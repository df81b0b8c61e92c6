"""``python -m dipe summary``: the headline numbers (:mod:`dipe.report.headline`) as plain text
of at most 80 columns, read from ``results/tables/``, and where the full tables are."""

from __future__ import annotations

import argparse
from pathlib import Path

from dipe.report.headline import headline_text, load_headline
from dipe.report.readme import CLAIMS_FILE

__all__ = ["add_arguments", "main", "summary_text"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--results", default="results", metavar="DIR",
                        help="the results folder (default: %(default)s)")
    parser.add_argument("--width", type=int, default=80, help="at most this many columns (default: %(default)s)")


def summary_text(results_dir: str | Path, width: int = 80) -> str:
    results_dir = Path(results_dir)
    text = headline_text(load_headline(results_dir), width)
    claims = results_dir / "tables" / CLAIMS_FILE
    tail = [f"Every table: {results_dir / 'tables'}/ (Markdown, CSV, LaTeX).",
            (f"The paper's claims, scored: {claims}" if claims.is_file()
             else "The scorecard of the paper's claims: after ./run.sh repro.")]
    return text + "\n" + "\n".join(line[:width] for line in tail) + "\n"


def main(args: argparse.Namespace) -> int:
    if not (Path(args.results) / "tables").is_dir():
        raise FileNotFoundError(f"{args.results}/tables: no tables yet; ./run.sh repro renders them")
    print(summary_text(args.results, args.width), end="")
    return 0
