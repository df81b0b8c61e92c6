"""README.md's generated blocks: what the committed results render, never typed by hand; the
renderer on hand-made tables; and what a new user must find on the first screen."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from dipe.report.headline import headline_text, load_headline
from dipe.report.readme import CLAIMS_MISSING, block_pattern, render_block, render_readme, update_readme

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"


def test_the_committed_readme_blocks_are_what_the_committed_results_render():
    text = README.read_text()
    names = [m.group("name") for m in block_pattern().finditer(text)]
    assert sorted(names) == ["claims", "headline"]
    assert render_readme(text, REPO / "results") == text, (
        "README.md's generated blocks differ from results/tables: run "
        "`./run.sh python -m dipe report readme`")


def test_the_readme_is_short_and_opens_with_what_a_user_needs():
    lines = README.read_text().splitlines()
    assert len(lines) <= 250
    first_screen = "\n".join(lines[:30])
    assert "https://github.com/HalleyJiang/DiPE" in first_screen and "IEEE Sensors" in first_screen
    assert "./run.sh repro" in first_screen and "./run.sh test" in first_screen and "GB" in first_screen
    text = "\n".join(lines)
    assert "issue" not in text.lower()
    import re
    assert not re.search(r"\b(commit|`)[0-9a-f]{7}\b", text), "no commit hashes in the README"


def _write_csv(path: Path, rows: list[dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fields = list(dict.fromkeys(k for r in rows for k in r))
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fields)
        writer.writeheader()
        writer.writerows(rows)


def _row(table, variant, source, abs_rel, region="", **extra):
    return {"table": table, "region": region, "method": "x", "source": source, "variant": variant,
            "abs_rel": abs_rel, **extra}


@pytest.fixture
def results(tmp_path):
    tables = tmp_path / "tables"
    _write_csv(tables / "table_1.csv", [
        _row("I", "dipe", "ours", 0.3, abs_rel_seed_mean=0.29, abs_rel_seed_std=0.02, abs_rel_seeds=3),
        _row("I", "dipe", "paper", 0.112),
        _row("I", "monodepth2_m", "ours", 0.34, training="failed"), _row("I", "monodepth2_m", "paper", 0.115)])
    _write_csv(tables / "table_3.csv", [
        _row("III", "baseline2_weighted", "ours", 0.27, abs_rel_seed_mean=0.25, abs_rel_seed_std=0.01,
             abs_rel_seeds=3),
        _row("III", "baseline2_weighted", "paper", 0.115), _row("III", "dipe", "ours", 0.3)])
    (tables / "table_1.md").write_text("# Table I\n\nReproduced under the `smoke` profile.\n")
    return tmp_path


def test_headline_block_quotes_the_tables(results):
    text = render_block("headline", results)
    assert "Over seeds" not in text  # the README leaves the seed comparisons to the scorecard
    from dipe.report.headline import headline_markdown

    full = headline_markdown(load_headline(results))
    dipe = next(ln for ln in text.splitlines() if ln.startswith("| DiPE (`dipe`)"))
    assert dipe.split(" | ")[1:3] == ["0.300; 0.290 ± 0.020 (3 seeds)", "0.112"]
    assert "⚠ failed training" in next(ln for ln in text.splitlines() if "`monodepth2_m`" in ln)
    # table_4.csv is absent: its cells are dashes and the block says so
    assert "Not rendered yet (their cells show —): `results/tables/table_4.csv`" in text
    assert "Reproduced under the `smoke` profile." in text
    # the seed verdict: 0.290 - 0.250 = 0.040 beyond the larger std 0.020
    assert ("Eigen, outlier masking: DiPE 0.290 ± 0.020 (3 seeds) against DiPE w/o outlier masking "
            "0.250 ± 0.010 (3): DiPE is behind by 0.040, beyond the larger seed std (0.020).") in full
    assert max(len(ln) for ln in headline_text(load_headline(results)).splitlines()) <= 80


def test_claims_block_is_the_scorecard_or_says_when_it_appears(results):
    from dipe.report.claims import Claim, write_scorecard

    assert render_block("claims", results).strip() == CLAIMS_MISSING
    rows = [Claim("table3.outlier", "DiPE beats its ablation", "Table III", "abs rel", "+0.01",
                  "inconclusive", "seeds"),
            Claim("mechanism.x", "Oncoming is nearer", "Sec. III-A", "s*", "0.47", "reproduced",
                  "truth")]
    write_scorecard(rows, results / "tables", "smoke")
    block = render_block("claims", results).splitlines()
    assert block[0].startswith("1 reproduced, 0 contradicted, 1 inconclusive, 0 not testable")
    assert "| DiPE beats its ablation | Table III | **inconclusive** (seeds) |" in block
    assert "| Oncoming is nearer | Sec. III-A | **reproduced** (truth) |" in block
    with pytest.raises(ValueError, match="unknown README block 'nope'"):
        render_block("nope", results)


def test_claims_block_takes_the_studys_verdict_where_the_study_scores_a_claim(results):
    from dipe.report.claims import Claim, write_scorecard

    default = [Claim("mechanism.x", "Oncoming is nearer", "Sec. III-A", "s*", "0.47", "reproduced", "truth"),
               Claim("table3.outlier", "DiPE beats its ablation", "Table III", "abs rel",
                     "0.30, 0.29", "inconclusive", "single runs")]
    study = [Claim("table3.outlier", "DiPE beats its ablation", "Table III", "abs rel",
                   "-0.03 [-0.05, -0.01]", "reproduced", "seeds")]
    write_scorecard(default, results / "tables", "mini")
    write_scorecard(study, results / "study" / "tables", "study")
    block = render_block("claims", results).splitlines()
    assert block[0].startswith("2 reproduced, 0 contradicted, 0 inconclusive, 0 not testable")
    assert "on 1 of them the study's verdict" in block[0] and "results/study/tables/claims.md" in block[0]
    rows = [line for line in block if line.startswith("| ") and "claim |" not in line]
    assert rows == ["| Oncoming is nearer | Sec. III-A | **reproduced** (truth) |",
                    "| DiPE beats its ablation | Table III | **reproduced** (seeds, the study) |"]


def test_update_rewrites_only_the_blocks(results, tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("intro\n<!-- generated:claims -->\nstale\n<!-- /generated:claims -->\noutro\n")
    assert update_readme(readme, results) is True
    assert readme.read_text() == ("intro\n<!-- generated:claims -->\n\n" + CLAIMS_MISSING + "\n\n"
                                  "<!-- /generated:claims -->\noutro\n")
    assert update_readme(readme, results) is False  # idempotent
