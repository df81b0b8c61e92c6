"""Tables from reproduced metrics: the metrics JSON as dipe.evaluate writes it, missing files,
the Markdown rendering and the files written."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from dipe.io import atomic_write_json, read_json
from dipe.report.paper import load_paper_numbers
from dipe.report.results import (load_metrics, metric_interval, metric_value, metrics_path,
                                 region_amount, region_percent)
from dipe.report.render import (render_csv, render_latex, render_markdown, table_filename,
                                table_grid, write_tables)
from dipe.report.tables import DASH, build_table, build_tables

from dipe.evaluate.benchmark import BenchmarkProtocol
from dipe.evaluate.eigen import EigenProtocol
from dipe.evaluate.odometry import OdometryProtocol
from dipe.evaluate.regions import KITTI_REGIONS, RegionProtocol


@pytest.fixture(scope="module")
def paper():
    return load_paper_numbers()


def _header(protocol: str, variant: str) -> dict:
    """The top-level keys ``dipe.evaluate.run.evaluate`` writes around a protocol's summary."""
    return {"protocol": protocol, "variant": variant, "label": variant, "profile": "smoke",
            "supervision": "mono", "scaling": "median: per image",
            "checkpoint": {"path": "runs/smoke/x/checkpoints/best.pt", "kind": "best",
                           "epoch": 1, "step": 2}}


def _images(seed: int, n: int = 6, shape=(30, 40)):
    rng = np.random.default_rng(seed)
    for i in range(n):
        gt = rng.uniform(2.0, 60.0, shape).astype(np.float32)
        gt[rng.random(shape) < 0.3] = 0.0
        pred = gt * rng.uniform(0.7, 1.4, shape).astype(np.float32) + 0.1
        labels = np.zeros(shape, np.uint8)
        labels[10:20, 5 + i:15 + i] = 1 + i % 5
        yield gt, pred, labels


def eigen_json(variant: str, seed: int = 0) -> dict:
    protocol = EigenProtocol(crop=False)
    for gt, pred, _ in _images(seed):
        protocol.add(gt, pred)
    return {**_header("eigen", variant), **protocol.summary(bootstrap_samples=30)}


def regions_json(variant: str, seed: int = 0) -> dict:
    protocol = RegionProtocol(KITTI_REGIONS, crop=False)
    for gt, pred, labels in _images(seed):
        protocol.add(gt, pred, labels)
    return {**_header("regions", variant), **protocol.summary(bootstrap_samples=30)}


def benchmark_json(variant: str) -> dict:
    protocol = BenchmarkProtocol(scale_images=3)
    for gt, pred, _ in _images(1):
        protocol.add(gt, pred)
    return {**_header("benchmark", variant), **protocol.summary(bootstrap_samples=30)}


def odometry_json(variant: str) -> dict:
    rng = np.random.default_rng(2)
    sequences = {}
    for seq in (9, 10):
        protocol = OdometryProtocol()
        for _ in range(4):
            poses = np.tile(np.eye(4), (5, 1, 1))
            poses[:, 2, 3] = np.arange(5) * 1.0
            pred = poses.copy()
            pred[:, :3, 3] += rng.normal(0, 0.05, (5, 3)) * (np.arange(5) > 0)[:, None]
            protocol.add(poses, pred)
        sequences[f"{seq:02d}"] = protocol.summary(bootstrap_samples=30)
    return {**_header("odometry", variant), "sequences": sequences, "snippet_length": 5}


def write_metrics(results: Path, protocol: str, variant: str, data: dict) -> dict:
    atomic_write_json(metrics_path(results, protocol, variant), data)
    return read_json(metrics_path(results, protocol, variant))  # what the report will read


# ------------------------------------------------------------------------------------------
# The accessors on the evaluator's JSON
# ------------------------------------------------------------------------------------------
def test_accessors_read_the_evaluators_eigen_json(tmp_path):
    written = eigen_json("dipe")
    data = write_metrics(tmp_path, "eigen", "dipe", written)
    for metric in ("abs_rel", "a1", "rmse_log"):
        assert metric_value(data, metric) == pytest.approx(written["metrics"][metric])
        lo, hi = metric_interval(data, metric)
        assert (lo, hi) == pytest.approx(tuple(written["intervals"][metric]))
        assert lo <= metric_value(data, metric) <= hi
    assert metric_value(data, "silog") is None and metric_interval(data, "silog") is None


def test_accessors_read_regions_and_sequences(tmp_path):
    regions = write_metrics(tmp_path, "regions", "dipe", regions_json("dipe"))
    for region in ("background", "dynamic", "cyclist"):
        entry = regions["regions"][region]
        assert metric_value(regions, "abs_rel", region=region) == pytest.approx(entry["metrics"]["abs_rel"])
        assert region_amount(regions, region) == entry["amount"]
        assert region_percent(regions, region) == pytest.approx(entry["percent"])
    total = region_amount(regions, "background") + region_amount(regions, "dynamic")
    assert total == regions["total_pixels"]
    assert metric_value(regions, "abs_rel", region="nowhere") is None
    odometry = write_metrics(tmp_path, "odometry", "odom_dipe_2", odometry_json("odom_dipe_2"))
    for seq in ("09", "10", "9"):  # "9" is another spelling of the sequence
        expected = odometry["sequences"][seq.zfill(2)]
        assert metric_value(odometry, "ate_mean", sequence=seq) == pytest.approx(expected["ate_mean"])
        assert metric_value(odometry, "ate_std", sequence=seq) == pytest.approx(expected["ate_std"])
    assert metric_interval(odometry, "ate_mean", sequence="09") == pytest.approx(
        tuple(odometry["sequences"]["09"]["intervals"]["ate_mean"]))
    assert metric_value(odometry, "ate_mean", sequence="11") is None


def test_null_and_non_numbers_read_as_missing():
    data = {"metrics": {"abs_rel": None, "rmse": "3.0", "a1": True, "a2": float("nan")},
            "intervals": {"abs_rel": [0.1], "rmse": [None, 1.0]},
            "regions": {"slow": {"metrics": None, "amount": 0}}}
    for metric in ("abs_rel", "rmse", "a1", "a2", "a3"):
        assert metric_value(data, metric) is None
    assert metric_interval(data, "abs_rel") is None and metric_interval(data, "rmse") is None
    assert metric_value(data, "abs_rel", region="slow") is None
    assert region_amount(data, "slow") == 0


def test_load_metrics_reports_missing_and_unreadable(tmp_path):
    missing = load_metrics(tmp_path, "eigen", "dipe")
    assert missing.data is None and missing.problem == "missing"
    path = metrics_path(tmp_path, "eigen", "dipe")
    path.parent.mkdir(parents=True)
    path.write_text("{not json")
    broken = load_metrics(tmp_path, "eigen", "dipe")
    assert broken.data is None and broken.problem.startswith("unreadable")
    path.write_text("[1, 2]")
    assert load_metrics(tmp_path, "eigen", "dipe").problem == "not a JSON object"


# ------------------------------------------------------------------------------------------
# Building tables
# ------------------------------------------------------------------------------------------
def test_table_i_puts_the_reproduced_value_beside_the_papers(tmp_path, paper):
    data = write_metrics(tmp_path, "eigen", "dipe", eigen_json("dipe"))
    table = build_table(paper.table("I"), {"dipe": data}, {"dipe": "DiPE"})
    row = table.row(variant="dipe")
    assert row.status == "reproduced"
    cell = row.cells["abs_rel"]
    assert cell.reproduced == pytest.approx(data["metrics"]["abs_rel"])
    assert cell.interval == pytest.approx(tuple(data["intervals"]["abs_rel"]))
    assert cell.paper == 0.112
    assert table.row(label="Eigen et al.").status == "paper only"
    assert table.row(variant="monodepth2_m").status == "missing"
    lines = [ln for ln in render_markdown(table).splitlines() if ln.startswith("|")]
    lo, hi = data["intervals"]["abs_rel"]
    ours = next(i for i, ln in enumerate(lines) if "ours: `dipe`" in ln)
    abs_rel = lines[0].split("|").index(" Abs Rel ↓ ")
    assert lines[ours].split("|")[abs_rel].strip() == (
        f"{data['metrics']['abs_rel']:.3f} ({lo:.3f}–{hi:.3f})")
    # the paper's value on the next line, in the same column
    assert lines[ours + 1].split("|")[2].strip() == "paper"
    assert lines[ours + 1].split("|")[abs_rel].strip() == "0.112"
    m2 = next(i for i, ln in enumerate(lines) if "ours: `monodepth2_m`" in ln)
    assert lines[m2].split("|")[abs_rel].strip() == DASH  # Monodepth2 (M): no metrics
    assert lines[m2 + 1].split("|")[abs_rel].strip() == "0.115"
    # other methods: a short table of their own below ours, without the "Row" column
    text = render_markdown(table)
    ours_block, others_block = text.split("Other methods, as the paper reports them (not reproduced):")
    assert "Eigen et al." not in ours_block and "`dipe`" not in others_block
    others = [ln for ln in others_block.splitlines() if ln.startswith("|")]
    assert others[0].split("|")[1:4] == [" Method ", " Train ", " Resolution "]
    eigen = next(ln for ln in others if ln.startswith("| Eigen et al."))
    assert eigen.split("|")[others[0].split("|").index(" Abs Rel ↓ ")].strip() == "0.203"
    assert len(others) == 2 + sum(1 for r in table.rows if r.variant is None)


def test_missing_metrics_never_crash_nor_invent(tmp_path, paper):
    tables = build_tables(tmp_path, paper)  # nothing under results/metrics at all
    assert [t.id for t in tables] == list(paper.tables)
    for table in tables:
        spec = paper.table(table.id)
        assert all(c.reproduced is None for r in table.rows for c in r.cells.values())
        assert {r.status for r in table.rows if r.variant} == {"missing"}
        assert len(table.missing) == len(spec.variants())
        for variant in spec.variants():
            assert any(f"metrics/{spec.protocol}/{variant}.json (missing)" in m for m in table.missing)
        text = render_markdown(table)
        assert "Missing metrics" in text
        # every reproduced-by row shows the dash, never a number of ours
        for row in table.rows:
            if row.variant:
                line = next(ln for ln in text.splitlines() if f"`{row.variant}`" in ln)
                assert DASH in line


def test_partial_region_metrics_are_named(tmp_path, paper):
    data = regions_json("dipe")
    data["regions"] = {"background": data["regions"]["background"]}  # only the background
    table = build_table(paper.table("IV"), {"dipe": data})
    assert table.row(variant="dipe", region="background").status == "reproduced"
    assert table.row(variant="dipe", region="dynamic").status == "missing"
    note = next(m for m in table.missing if "dipe.json" in m and "baseline2" not in m)
    assert "lacks dynamic: all metrics" in note and "background" not in note


def test_table_iv_regions_carry_the_reproduced_amounts(tmp_path, paper):
    data = write_metrics(tmp_path, "regions", "dipe", regions_json("dipe"))
    table = build_table(paper.table("IV"), {"dipe": data})
    info = {r.name: r for r in table.regions}
    assert info["background"].paper_pixels_k == 11379 and info["background"].paper_percent == 96.29
    assert info["dynamic"].pixels == data["regions"]["dynamic"]["amount"]
    assert info["dynamic"].percent == pytest.approx(data["regions"]["dynamic"]["percent"])
    row = table.row(variant="dipe", region="similar")
    assert row.cells["rmse"].reproduced == pytest.approx(data["regions"]["similar"]["metrics"]["rmse"])
    assert row.cells["rmse"].paper == 10.956
    text = render_markdown(table)
    assert f"ours {data['regions']['dynamic']['amount']:,} px" in text
    assert "paper 11379k, 96.29%" in text


def test_table_v_shows_mean_and_std_per_sequence(tmp_path, paper):
    data = write_metrics(tmp_path, "odometry", "odom_dipe_5", odometry_json("odom_dipe_5"))
    table = build_table(paper.table("V"), {"odom_dipe_5": data})
    row = table.row(variant="odom_dipe_5")
    s09 = data["sequences"]["09"]
    assert row.cells["09/ate_mean"].reproduced == pytest.approx(s09["ate_mean"])
    assert row.cells["10/ate_std"].paper == 0.008
    text = render_markdown(table)
    assert f"{s09['ate_mean']:.3f} ± {s09['ate_std']:.3f}" in text
    ours = next(ln for ln in text.splitlines() if "ours: `odom_dipe_5`" in ln)
    paper_line = text.splitlines()[text.splitlines().index(ours) + 1]
    assert "| paper |" in paper_line and "0.012 ± 0.006" in paper_line
    assert table.row(label="Monodepth2").variant is None


def test_table_ii_benchmark(tmp_path, paper):
    data = write_metrics(tmp_path, "benchmark", "benchmark_dipe", benchmark_json("benchmark_dipe"))
    table = build_table(paper.table("II"), {"benchmark_dipe": data})
    row = table.row(variant="benchmark_dipe")
    assert row.cells["silog"].reproduced == pytest.approx(data["metrics"]["silog"])
    text = render_markdown(table)
    assert "| 14.84 |" in text and "sqErrorRel" in text and "iRMSE" in text
    assert "val_selection_cropped" not in text  # build_table alone adds no protocol note
    built = build_tables(tmp_path, paper, table_ids=["II"])[0]
    assert any("val_selection_cropped" in n and "server" in n for n in built.notes)


def test_f_sweep_has_no_paper_values(tmp_path, paper):
    metrics = {v: eigen_json(v, seed=i) for i, v in enumerate(["baseline2_outlier", "dipe", "dipe_f0125"])}
    table = build_table(paper.table("f_sweep"), metrics)
    assert [r.columns["f"] for r in table.rows] == [1.0, 0.5, 0.25, 0.125]
    assert table.row(variant="dipe_f0500").status == "missing"
    text = render_markdown(table)
    assert not any("| paper |" in ln for ln in text.splitlines())  # no paper value to quote
    assert "dipe_f0500.json (missing)" in text


def test_include_paper_only_false_keeps_our_rows(paper):
    table = build_table(paper.table("I"), {}, include_paper_only=False)
    assert [r.variant for r in table.rows] == ["dorn", "monodepth2_s", "monodepth2_m", "dipe"]


def test_labels_name_our_reimplementations(paper):
    table = build_table(paper.table("I"), {}, {"monodepth2_m": "Monodepth2-M (our re-implementation)"})
    text = render_markdown(table)
    assert "`monodepth2_m` Monodepth2-M (our re-implementation)" in text


def test_variant_notes_go_to_the_tables_that_show_the_variant(tmp_path, paper):
    notes = {"monodepth2_s": "M2-S trains with another rate.", "baseline2_weighted_seed1": "seed note."}
    tables = {t.id: t for t in build_tables(tmp_path, paper, table_ids=["I", "II", "III"], variant_notes=notes,
                                            replicates={"baseline2_weighted": ["baseline2_weighted_seed1"]})}
    assert "M2-S trains with another rate." in tables["I"].notes
    assert "seed note." in tables["III"].notes  # a replicate of a row the table shows
    assert not any("M2-S" in n or "seed note" in n for n in tables["II"].notes)
    assert "M2-S trains with another rate." not in tables["III"].notes
    assert "M2-S trains with another rate." in render_markdown(tables["I"])


def test_notes_and_markers(paper):
    text = render_markdown(build_table(paper.table("I"), {}, notes=["Reproduced under `smoke`."]))
    assert "Gordon et al. ‡" in text and 'printed "0959"' in text
    assert "SfMLearner †" in text and "Monodepth R50 †" in text
    assert "Reproduced under `smoke`." in text


@pytest.mark.parametrize("table_id", ["I", "II", "III", "IV", "V", "VI", "f_sweep"])
def test_markdown_rows_have_the_headers_width(paper, table_id):
    table = build_table(paper.table(table_id), {v: eigen_json(v) for v in paper.table(table_id).variants()[:1]})
    blocks = render_markdown(table).split("Other methods, as the paper reports them")
    ours = [ln for ln in blocks[0].splitlines() if ln.startswith("|")]
    others = [ln for ln in blocks[1].splitlines() if ln.startswith("|")] if len(blocks) > 1 else []
    for lines in (ours, others):
        assert len({len(re.findall(r"(?<!\\)\|", ln)) for ln in lines}) <= 1
    paper_lines = sum(1 for r in table.rows if r.variant is not None
                      and any(c.paper is not None for c in r.cells.values()))
    mapped = sum(1 for r in table.rows if r.variant is not None)
    assert len(ours) == 2 + mapped + paper_lines
    assert len(others) == (2 + len(table.rows) - mapped if len(table.rows) > mapped else 0)


def test_write_tables_writes_each_file_atomically(tmp_path, paper):
    write_metrics(tmp_path, "eigen", "dipe", eigen_json("dipe"))
    paths = write_tables(tmp_path, build_tables(tmp_path, paper))
    names = sorted(p.name for p in paths)
    assert names == sorted(f"table_{n}.{ext}" for n in [*range(1, 7), "f_sweep"]
                           for ext in ("md", "csv", "tex"))
    assert table_filename("IV") == "table_4.md" and table_filename("I", "tex") == "table_1.tex"
    folder = tmp_path / "tables"
    assert sorted(p.name for p in folder.iterdir()) == names  # no temporary files left
    assert "| 0.112 |" in (folder / "table_1.md").read_text()
    assert (folder / "table_3.md").read_text().count("`dipe`") == 1


def test_metrics_from_different_profiles_are_flagged(paper):
    a, b = eigen_json("dipe"), eigen_json("monodepth2_m")
    b["profile"] = "mini"
    table = build_table(paper.table("I"), {"dipe": a, "monodepth2_m": b})
    assert any("different profiles" in n and "mini" in n and "smoke" in n for n in table.notes)
    assert not any("different profiles" in n
                   for n in build_table(paper.table("I"), {"dipe": a}).notes)


def test_bad_metrics_argument_is_a_clear_error(paper):
    with pytest.raises(TypeError, match="metrics for 'dipe'"):
        build_table(paper.table("I"), {"dipe": [1, 2, 3]})


def test_csv_keeps_full_precision_and_both_sources(tmp_path, paper):
    import csv
    import io

    data = eigen_json("dipe")
    table = build_table(paper.table("I"), {"dipe": data})
    rows = list(csv.DictReader(io.StringIO(render_csv(table))))
    ours = next(r for r in rows if r["variant"] == "dipe" and r["source"] == "ours")
    theirs = next(r for r in rows if r["variant"] == "dipe" and r["source"] == "paper")
    assert float(ours["abs_rel"]) == data["metrics"]["abs_rel"]  # not rounded
    assert [float(ours["abs_rel_lo"]), float(ours["abs_rel_hi"])] == data["intervals"]["abs_rel"]
    assert float(theirs["abs_rel"]) == 0.112 and theirs["abs_rel_lo"] == ""
    other = next(r for r in rows if r["method"] == "Eigen et al.")
    assert other["source"] == "paper" and other["variant"] == "" and float(other["a1"]) == 0.702
    # every paper row of the table once, plus one line per reproduced variant
    assert sum(r["source"] == "ours" for r in rows) == len(paper.table("I").variants())


def test_latex_has_one_line_per_grid_row_and_escapes(paper):
    table = build_table(paper.table("I"), {}, {"monodepth2_m": "Monodepth2-M (ours)"})
    tex = render_latex(table)
    header, grid = table_grid(table)
    body = tex.split("\\midrule\n")[1].split("\\bottomrule")[0]
    assert body.count("\\\\\n") == len(grid)
    assert "monodepth2\\_m" in tex and "`" not in tex
    assert re.search(r"(?<!\\)[_%#]", tex) is None  # every special character escaped
    assert tex.startswith("\\begin{table}") and tex.rstrip().endswith("\\end{table}")
    assert all(line.count(" & ") == len(header) - 1 for line in body.splitlines())


def test_seed_statistics_by_hand():
    from dipe.report.tables import seed_statistics

    mean, std, n = seed_statistics([0.1, None, 0.2, 0.3])
    assert (mean, n) == (pytest.approx(0.2), 3)
    assert std == pytest.approx(0.1)  # sqrt(((-.1)^2 + 0 + .1^2) / (3 - 1))
    assert seed_statistics([0.1, None]) == (None, None, 1)


def test_replicates_give_mean_and_std_next_to_the_interval(paper):
    runs = {"dipe": eigen_json("dipe", seed=0), "dipe_s1": eigen_json("dipe", seed=1),
            "dipe_s2": eigen_json("dipe", seed=2)}
    values = [r["metrics"]["abs_rel"] for r in runs.values()]
    table = build_table(paper.table("I"), runs, replicates={"dipe": ["dipe_s1", "dipe_s2"]})
    cell = table.row(variant="dipe").cells["abs_rel"]
    assert cell.reproduced == pytest.approx(values[0])  # the base run's own value stays
    assert cell.seed_mean == pytest.approx(np.mean(values))
    assert cell.seed_std == pytest.approx(np.std(values, ddof=1)) and cell.seed_count == 3
    text = render_markdown(table)
    assert f"; {np.mean(values):.3f} ± {np.std(values, ddof=1):.3f} over 3 seeds" in text
    rows = render_csv(table).splitlines()
    assert "abs_rel_seed_mean" in rows[0]
    # a replicate without metrics is named, and the statistics use the runs that have them
    partial = build_table(paper.table("I"), {"dipe": runs["dipe"], "dipe_s1": runs["dipe_s1"]},
                          replicates={"dipe": ["dipe_s1", "dipe_s2"]})
    assert partial.row(variant="dipe").cells["abs_rel"].seed_count == 2
    assert any("dipe_s2.json (missing)" in m for m in partial.missing)


def test_findings_are_computed_from_the_table(paper):
    from dipe.report.findings import best_row, compare_rows

    a, b = eigen_json("dipe", seed=0), eigen_json("monodepth2_m", seed=3)
    table = build_table(paper.table("I"), {"dipe": a, "monodepth2_m": b},
                        {"dipe": "DiPE", "monodepth2_m": "Monodepth2-M (ours)"})
    va, vb = a["metrics"]["abs_rel"], b["metrics"]["abs_rel"]
    text = compare_rows(table, "dipe", "monodepth2_m")
    assert text.startswith(f"DiPE's abs_rel is {va:.3f} vs {vb:.3f} for Monodepth2-M (ours)")
    winner = "DiPE" if va < vb else "Monodepth2-M (ours)"
    assert f"{winner} is better by {abs(va - vb):.3f}" in text
    assert "No seed spread for DiPE, Monodepth2-M (ours)" in text
    a1 = compare_rows(table, "dipe", "monodepth2_m", "a1")  # higher is better
    winner = "DiPE" if a["metrics"]["a1"] > b["metrics"]["a1"] else "Monodepth2-M (ours)"
    assert f"{winner} is better" in a1 and "higher is better" in a1
    assert "no metrics for dorn" in compare_rows(table, "dipe", "dorn")
    best = "dipe" if va < vb else "monodepth2_m"
    assert f"(`{best}`)" in best_row(table) and "of 2 reproduced rows" in best_row(table)


def test_findings_compare_the_seed_spread(paper):
    from dipe.report.findings import compare_rows

    runs = {f"{v}{s}": eigen_json(v, seed=i)
            for i, (v, s) in enumerate([(v, s) for v in ("dipe", "baseline2") for s in ("", "_s1")])}
    table = build_table(paper.table("III"), runs,
                        replicates={"dipe": ["dipe_s1"], "baseline2": ["baseline2_s1"]})
    mean_a = np.mean([runs["dipe"]["metrics"]["abs_rel"], runs["dipe_s1"]["metrics"]["abs_rel"]])
    mean_b = np.mean([runs["baseline2"]["metrics"]["abs_rel"],
                      runs["baseline2_s1"]["metrics"]["abs_rel"]])
    std = max(np.std([runs["dipe"]["metrics"]["abs_rel"], runs["dipe_s1"]["metrics"]["abs_rel"]], ddof=1),
              np.std([runs["baseline2"]["metrics"]["abs_rel"],
                      runs["baseline2_s1"]["metrics"]["abs_rel"]], ddof=1))
    text = compare_rows(table, "dipe", "baseline2")
    verdict = "exceeds" if abs(mean_a - mean_b) > std else "does not exceed"
    assert f"the difference of the means, {abs(mean_a - mean_b):.3f}, {verdict}" in text


def test_table_iv_shows_each_regions_bias_the_paper_does_not_report(tmp_path, paper):
    data = write_metrics(tmp_path, "regions", "dipe", regions_json("dipe"))
    table = build_table(paper.table("IV"), {"dipe": data})
    assert "bias" in table.metrics
    row = table.row(variant="dipe", region="dissimilar")
    assert row.cells["bias"].reproduced == pytest.approx(
        data["regions"]["dissimilar"]["bias"]["median_log_ratio"])
    assert row.cells["bias"].paper is None
    assert "Bias (+ far)" in render_markdown(table)


def test_a_table_may_not_give_the_paper_a_value_of_an_ours_only_metric():
    from dipe.report.paper import parse_paper_numbers

    raw = {"label": "x", "protocol": "regions", "metrics": ["abs_rel"], "ours_only": ["bias"],
           "regions": [{"name": "background", "label": "B", "pixels_k": 1, "percent": 100}],
           "rows": [{"region": "background", "label": "DiPE", "variant": "dipe",
                     "values": {"abs_rel": 0.1, "bias": 0.0}}]}
    from dipe.report.paper import _parse_table

    with pytest.raises(ValueError, match="unknown metric"):
        _parse_table("IV", raw, "test")
    raw["rows"][0]["values"] = {"abs_rel": 0.1}
    parsed = _parse_table("IV", raw, "test")
    assert parsed.metrics == ("abs_rel", "bias") and parsed.rows[0].values["bias"] is None
    assert parse_paper_numbers  # the public parser takes the same path


def test_the_exact_depth_floor_follows_each_region_in_table_iv_and_ends_table_i(tmp_path, paper):
    from dipe.report.tables import FLOOR_ROWS, FLOOR_VARIANT

    regions = write_metrics(tmp_path, "regions", "dipe", regions_json("dipe"))
    eigen = write_metrics(tmp_path, "eigen", "dipe", eigen_json("dipe"))
    floor = {"regions": {kind: regions_json(kind, seed=3) for kind in FLOOR_ROWS},
             "eigen": {kind: eigen_json(kind, seed=4) for kind in FLOOR_ROWS}}
    table = build_table(paper.table("IV"), {"dipe": regions}, floor=floor)
    order = [(r.region, r.variant) for r in table.rows]
    for region in [r.name for r in table.regions]:
        block = [v for reg, v in order if reg == region]
        assert block[-2:] == [FLOOR_VARIANT, FLOOR_VARIANT], region
    floor_row = [r for r in table.rows if r.variant == FLOOR_VARIANT and r.region == "slow"][0]
    assert floor_row.cells["abs_rel"].reproduced == pytest.approx(
        floor["regions"]["full_resolution"]["regions"]["slow"]["metrics"]["abs_rel"])
    table_i = build_table(paper.table("I"), {"dipe": eigen}, floor=floor)
    assert [r.variant for r in table_i.rows[-2:]] == [FLOOR_VARIANT, FLOOR_VARIANT]
    assert table_i.rows[-1].label == FLOOR_ROWS["network_size"]
    assert build_table(paper.table("I"), {"dipe": eigen}).rows[-1].variant != FLOOR_VARIANT


# ------------------------------------------------------------------------------------------
# Notes that say what the numbers are, and failed trainings flagged
# ------------------------------------------------------------------------------------------
def test_notes_name_what_the_bootstrap_resampled(paper):
    odometry = odometry_json("odom_dipe_5")
    odometry["bootstrap"] = {"confidence": 0.95, "resampled": "snippets", "samples": 30, "seed": 0}
    text = render_markdown(build_table(paper.table("V"), {"odom_dipe_5": odometry}))
    assert "interval of the mean, over the test snippets" in text
    assert "test images" not in text and "null" not in text
    assert "- for ORB-SLAM" in text
    eigen = eigen_json("dipe")
    eigen["bootstrap"] = {"confidence": 0.95, "resampled": "images", "samples": 30, "seed": 0}
    assert "95 % bootstrap interval over the test images" in render_markdown(
        build_table(paper.table("I"), {"dipe": eigen}))
    # no metrics file says what was resampled: the note does not guess
    assert "bootstrap interval)" in render_markdown(build_table(paper.table("I"), {}))


def test_table_ii_notes_explain_only_the_columns_it_shows(paper):
    table = build_table(paper.table("II"), {})
    header, _ = table_grid(table)
    text = render_markdown(table)
    assert "iRMSE log" not in text and "iRMSE ↓" in header


def test_table_vi_objects_note_names_the_ids_and_the_class_left_out(tmp_path, paper):
    data = regions_json("cs_dipe")
    data["regions"] = {"background": data["regions"]["background"],
                       "objects": data["regions"]["dynamic"]}
    data.update(protocol="cityscapes", object_label_ids=list(range(24, 33)),
                object_label_ids_from="the authors' released code (24-32)")
    write_metrics(tmp_path, "cityscapes", "cs_dipe", data)
    text = render_markdown(build_tables(tmp_path, paper, table_ids=["VI"])[0])
    assert "labelIds 24–32 (person, rider, car, truck, bus, caravan, trailer, train, motorcycle)" in text
    assert "Bicycle (33) is not among them" in text and "23 < id < 33" in text
    # the paper's list (24-33): nothing left out, nothing said about it
    data.update(object_label_ids=list(range(24, 34)), object_label_ids_from="the paper's text (24-33)")
    write_metrics(tmp_path, "cityscapes", "cs_dipe", data)
    text = render_markdown(build_tables(tmp_path, paper, table_ids=["VI"])[0])
    assert "labelIds 24–33" in text and "not among them" not in text


def test_a_failed_training_is_flagged_in_its_row_and_the_rule_is_stated(tmp_path, paper):
    import csv
    import io

    from dipe.report.runs import FAILED, LEARNED, NOT_CHECKED, check_done, check_run

    failed = check_done("monodepth2_m", {"initial_val": {"abs_rel": 0.565}, "final_val": {"abs_rel": 0.548}})
    learned = check_done("dipe", {"initial_val": {"abs_rel": 0.50}, "final_val": {"abs_rel": 0.30}})
    assert (failed.status, learned.status) == (FAILED, LEARNED)
    assert check_run("dorn", tmp_path / "no_run").status == NOT_CHECKED
    checks = {"dipe": learned, "monodepth2_m": failed, "dorn": check_run("dorn", tmp_path / "no_run")}
    table = build_table(paper.table("I"), {"dipe": eigen_json("dipe"), "monodepth2_m": eigen_json("m", 1)},
                        run_checks=checks)
    text = render_markdown(table)
    m2 = next(ln for ln in text.splitlines() if "ours: `monodepth2_m`" in ln)
    assert "⚠ failed training" in m2
    assert "⚠" not in next(ln for ln in text.splitlines() if "ours: `dipe`" in ln)
    assert "`monodepth2_m` failed to train: validation abs rel 0.565 before training, 0.548 at the end" in text
    assert "not at least 10 % below its value before training" in text
    assert "1 of 2 checked runs learned" in text and "not checked: 1 run (no done.json here)" in text
    rows = {r["variant"]: r for r in csv.DictReader(io.StringIO(render_csv(table))) if r["source"] == "ours"}
    assert rows["monodepth2_m"]["training"] == FAILED and rows["dorn"]["training"] == NOT_CHECKED
    # without checks the table says nothing about training
    assert "Training check" not in render_markdown(build_table(paper.table("I"), {}))


def test_run_check_rule_by_hand(tmp_path):
    from dipe.io import atomic_write_json
    from dipe.report.runs import FAILED, LEARNED, NOT_CHECKED, check_done, check_run

    def status(initial, final):
        return check_done("v", {"initial_val": {"abs_rel": initial}, "final_val": {"abs_rel": final}}).status

    assert status(0.50, 0.449) == LEARNED      # more than 10 % lower
    assert status(0.50, 0.451) == FAILED       # less than 10 % lower
    assert status(0.50, 0.60) == FAILED        # worse than before
    assert status(0.50, float("nan")) == FAILED  # diverged
    assert check_done("v", {"initial_val": {"loss": 0.2}, "final_val": {"loss": 0.1}}).status == NOT_CHECKED
    atomic_write_json(tmp_path / "done.json", {"initial_val": {"abs_rel": 0.5}, "final_val": {"abs_rel": 0.2}})
    assert check_run("v", tmp_path).status == LEARNED
    (tmp_path / "done.json").write_text("{not json")
    assert "unreadable" in check_run("v", tmp_path).reason


def test_our_rows_give_the_resolution_our_run_trained_at(tmp_path, paper):
    data = write_metrics(tmp_path, "eigen", "dipe", {**eigen_json("dipe"), "input_size": [64, 192]})
    table = build_table(paper.table("I"), {"dipe": data}, {"dipe": "DiPE"})
    row = table.row(variant="dipe")
    assert row.columns["resolution"] == "192x64" and row.paper_columns["resolution"] == "640x192"
    assert row.columns["train"] == row.paper_columns["train"] == "M"
    lines = [ln for ln in render_markdown(table).splitlines() if ln.startswith("|")]
    column = lines[0].split("|").index(" Resolution ")
    ours = next(i for i, ln in enumerate(lines) if "ours: `dipe`" in ln)
    assert lines[ours].split("|")[column].strip() == "192×64"
    assert lines[ours + 1].split("|")[column].strip() == "640×192"  # the paper's, on its line
    csv_rows = [ln for ln in render_csv(table).splitlines() if ",dipe," in ln]
    assert "192x64" in csv_rows[0] and "640x192" in csv_rows[1]
