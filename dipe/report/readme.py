"""README.md's generated blocks: the text between ``<!-- generated:NAME -->`` and
``<!-- /generated:NAME -->`` is rendered from ``results/tables/`` and nothing else, so the README
quotes no number by hand. ``python -m dipe report readme`` rewrites the blocks;
``tests/test_readme.py`` fails when the committed README differs from what the committed results
render (rerun the command after the pipeline).

Blocks: ``headline`` (:mod:`dipe.report.headline`: DiPE and its main comparisons, ours beside
the paper's) and ``claims`` (``results/tables/claims.csv``, the scorecard of the paper's claims,
compact: each claim with its verdict; the figures behind each are in ``claims.md``). Where the
study (``results/study/tables/claims.csv``) scores a claim, its verdict replaces the default
run's: it decides the same contrast over more seeds and a longer training.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Callable

from dipe.io import atomic_write_text
from dipe.report.headline import headline_markdown, load_headline

__all__ = ["BLOCKS", "block_pattern", "render_block", "render_readme", "update_readme",
           "CLAIMS_FILE", "CLAIMS_MISSING", "STUDY_DIR"]

CLAIMS_FILE = "claims.csv"
STUDY_DIR = "study"
"""The study's results, under the results folder (``results/study/tables/claims.csv``)."""
CLAIMS_MISSING = ("The scorecard of the paper's claims appears here after `./run.sh repro` "
                  "(`results/tables/claims.md`), followed by `./run.sh python -m dipe report readme`.")


def block_pattern() -> re.Pattern[str]:
    return re.compile(r"(<!-- generated:(?P<name>[a-z_]+) -->\n)(?P<body>.*?)(<!-- /generated:(?P=name) -->)",
                      re.S)


def _headline(results_dir: Path) -> str:
    return headline_markdown(load_headline(results_dir), seed_sentences=False)


def _claims(results_dir: Path) -> str:
    from dipe.report.claims import VERDICTS, merge_scorecards, read_scorecard

    path = results_dir / "tables" / CLAIMS_FILE
    if not path.is_file():
        return CLAIMS_MISSING + "\n"
    study_path = results_dir / STUDY_DIR / "tables" / CLAIMS_FILE
    study = read_scorecard(study_path) if study_path.is_file() else []
    rows = merge_scorecards(read_scorecard(path), study)
    counts = ", ".join(f"{sum(r.verdict == v for r, _ in rows)} {v}" for v in VERDICTS)
    links = "[the default run's scorecard with our figures](results/tables/claims.md)"
    if study:
        links += (f"; on {sum(s for _, s in rows)} of them the study's verdict, which tests DiPE "
                  "against its ablation over more seeds and a longer training: "
                  "[its scorecard](results/study/tables/claims.md)")
    lines = [f"{counts} ({links}).", "",
             "| The paper's claim | Where | Verdict (evidence) |", "|---|---|---|"]
    lines += [f"| {r.claim} | {r.source} | **{r.verdict}** ({r.evidence}{', the study' if s else ''}) |"
              for r, s in rows]
    return "\n".join(lines) + "\n"


BLOCKS: dict[str, Callable[[Path], str]] = {"headline": _headline, "claims": _claims}


def render_block(name: str, results_dir: str | Path) -> str:
    if name not in BLOCKS:
        raise ValueError(f"unknown README block {name!r}; blocks: {', '.join(BLOCKS)}")
    return BLOCKS[name](Path(results_dir))


def render_readme(text: str, results_dir: str | Path) -> str:
    """``text`` with every generated block's body rendered afresh from ``results_dir``."""
    return block_pattern().sub(
        lambda m: m.group(1) + "\n" + render_block(m.group("name"), results_dir) + "\n" + m.group(4),
        text)


def update_readme(readme: str | Path, results_dir: str | Path) -> bool:
    """Rewrite the README's blocks; True if it changed."""
    readme = Path(readme)
    old = readme.read_text()
    new = render_readme(old, results_dir)
    if new != old:
        atomic_write_text(readme, new)
    return new != old
