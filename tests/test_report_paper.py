"""The paper's numbers (dipe/report/paper_numbers.yaml) against the paper's tables
(tests/data/paper_tables.tex, cut out of its .tex), against each other, and against params.yaml's
variants."""

from __future__ import annotations

import copy
import dataclasses
import re
from pathlib import Path

import pytest
import yaml

from dipe.config import load_params, resolve
from dipe.report.paper import (TABLE_IDS, load_paper_numbers, parse_paper_numbers,
                               unknown_variants)

REPO = Path(__file__).resolve().parents[1]
# the paper's six result tables, cut verbatim out of its .tex (see the file's header)
TEX = Path(__file__).resolve().parent / "data" / "paper_tables.tex"
YAML_PATH = REPO / "dipe" / "report" / "paper_numbers.yaml"
DEPTH = ["abs_rel", "sq_rel", "rmse", "rmse_log", "a1", "a2", "a3"]


@pytest.fixture(scope="module")
def paper():
    return load_paper_numbers()


@pytest.fixture(scope="module")
def params():
    return load_params(REPO / "params.yaml")


# ------------------------------------------------------------------------------------------
# An independent reader of the .tex tables (shares nothing with dipe.report.paper)
# ------------------------------------------------------------------------------------------
def _table_env(tex: str, label: str) -> str:
    at = tex.index(f"\\label{{{label}}}")
    start = max(tex.rfind("\\begin{table}", 0, at), tex.rfind("\\begin{table*}", 0, at))
    end = tex.find("\\end{table", at)
    return tex[start:end]


def _strip_comments(text: str) -> str:
    return "\n".join(re.sub(r"(?<!\\)%.*$", "", line) for line in text.splitlines())


def _tex_rows(label: str) -> list[dict]:
    """Data rows of the table labelled ``label``: {"region", "cells"} with the raw cells."""
    env = _strip_comments(_table_env(TEX.read_text(), label))
    # nested one-column tabulars (header and region cells) -> <<text>>
    env = re.sub(r"\\begin\{tabular\}\{@\{\}[c@{}]*\}(.*?)\\end\{tabular\}",
                 lambda m: "<<" + m.group(1).replace("\\\\", " ") + ">>", env, flags=re.S)
    body = env[env.index("\\begin{tabular}"):env.index("\\end{tabular}")]
    body = body[body.index("}", body.index("}") + 1) + 1:]  # drop \begin{tabular}{spec}
    rows, region = [], None
    for chunk in body.split("\\\\"):
        chunk = re.sub(r"\\(toprule|midrule|bottomrule|hline|clinegray\w+)", " ", chunk)
        chunk = re.sub(r"\\cline\{[^}]*\}", " ", chunk)
        if "&" not in chunk:
            continue
        cells = [c.strip() for c in chunk.split("&")]
        if re.search(r"\\delta|Method|metric", chunk, flags=re.I) or not re.search(r"\d", cells[-1] + cells[-2]):
            continue  # a header row
        found = re.search(r"<<(.*?)>>", cells[0])
        if found:
            region = found.group(1)
        rows.append({"region": region, "cells": cells})
    return rows


def _numbers(cell: str) -> list[str]:
    return re.findall(r"\d+(?:\.\d+)?", re.sub(r"\\cite\{[^}]*\}", "", cell))


def _norm(label: str) -> str:
    label = re.sub(r"\\cite\{[^}]*\}", "", label)
    label = re.sub(r"\\multicolumn\{\d+\}\{[^}]*\}", "", label)
    label = label.replace("\\etal", "et al.").replace("\\textdagger", "")
    label = re.sub(r"\\(textbf|bf)", "", label)
    return re.sub(r"[^a-z0-9+]", "", label.lower())


def _value(cell: str) -> float:
    nums = _numbers(cell)
    assert len(nums) == 1, cell
    return float(nums[0])


@pytest.mark.parametrize("table_id, label_col, value_cols", [
    ("I", 0, slice(3, 10)), ("II", 0, slice(2, 6)), ("III", 1, slice(5, 12)),
    ("IV", 1, slice(2, 9)), ("VI", 1, slice(2, 9))])
def test_every_row_matches_the_tex(paper, table_id, label_col, value_cols):
    table = paper.table(table_id)
    tex_rows = _tex_rows(table.label)
    ours = [r for r in table.rows]
    assert len(tex_rows) == len(ours), (table_id, len(tex_rows), len(ours))
    for tex_row, row in zip(tex_rows, ours):
        cells = tex_row["cells"]
        assert _norm(cells[label_col]) == _norm(row.label), (cells[label_col], row.label)
        for metric, cell in zip(table.metrics, cells[value_cols]):
            if cell.strip() == "0959":  # the .tex's typo, recorded as 0.959 with a note
                assert row.values[metric] == pytest.approx(0.959)
                assert "0959" in (row.note or "")
            else:
                assert row.values[metric] == pytest.approx(_value(cell), abs=1e-12), (row.label, metric)
        assert ("textdagger" in cells[0]) == bool(row.extra.get("dagger", False)), row.label
        if table_id in ("I", "II"):
            assert cells[1].strip() == row.extra["train"]
        if table_id == "I":
            assert cells[2].replace("$\\times$", "x").strip() == row.extra["resolution"]
        if table_id == "III":
            assert [("\\checkmark" in c) for c in cells[2:5]] == [
                row.extra["full_res"], row.extra["weighted"], row.extra["outlier"]]
            assert (cells[0].strip() or None) in (None, f"({row.group})")
        if table_id in ("IV", "VI"):
            region = table.region(row.region)
            text = tex_row["region"]
            assert _norm(region.label) in _norm(text)
            pixels, percent = re.search(r"(\d+)k,\s*([\d.]+)\\%", text).groups()
            assert (region.pixels_k, region.percent) == (float(pixels), float(percent))


def test_table_v_matches_the_tex(paper):
    table = paper.table("V")
    tex_rows = _tex_rows(table.label)
    printed = sorted({r.index for r in table.rows})
    assert len(tex_rows) == len(printed) == 12
    for tex_row, index in zip(tex_rows, printed):
        label, seq09, seq10, frames = tex_row["cells"]
        rows = {r.sequence: r for r in table.rows if r.index == index}
        assert _norm(label) == _norm(rows["09"].label)
        for seq, cell in (("09", seq09), ("10", seq10)):
            mean, std = map(float, _numbers(cell))
            assert rows[seq].values == {"ate_mean": mean, "ate_std": std}
        assert rows["09"].extra["frames"] == (None if frames.strip() == "-" else int(frames))


def test_the_tex_reader_sees_the_commented_rows_as_absent():
    """Table V has two commented-out rows (Struct2Depth, Gordon et al.): not part of the table."""
    labels = [_norm(r["cells"][0]) for r in _tex_rows("tab:odom")]
    assert "struct2depth" not in labels and not any("gordon" in x for x in labels)


# ------------------------------------------------------------------------------------------
# Internal consistency
# ------------------------------------------------------------------------------------------
def test_metric_names(paper):
    for table_id in ("I", "III", "VI", "f_sweep"):
        assert list(paper.table(table_id).metrics) == DEPTH
    # Table IV adds the errors' direction, which the paper does not report
    assert list(paper.table("IV").metrics) == DEPTH + ["bias"]
    assert all(r.values["bias"] is None for r in paper.table("IV").rows)
    assert list(paper.table("II").metrics) == ["silog", "sq_rel", "abs_rel", "irmse"]
    assert list(paper.table("V").metrics) == ["ate_mean", "ate_std"]
    assert list(paper.table("V").sequences) == ["09", "10"]


def test_row_counts(paper):
    counts = {t: len({(r.index, r.region) for r in paper.table(t).rows}) for t in TABLE_IDS}
    assert counts == {"I": 22, "II": 10, "III": 10, "IV": 35, "V": 12, "VI": 10}


@pytest.mark.parametrize("table_id", ["IV", "VI"])
def test_regions_have_the_same_methods(paper, table_id):
    table = paper.table(table_id)
    per_region = [[(r.label, r.variant) for r in table.select(region=g.name)] for g in table.regions]
    assert all(methods == per_region[0] for methods in per_region)
    assert len(per_region[0]) == 5


def test_region_amounts_add_up(paper):
    iv = paper.table("IV")
    background, dynamic = iv.region("background"), iv.region("dynamic")
    assert background.percent + dynamic.percent == pytest.approx(100.0, abs=0.01)
    # the percents are the amounts' shares (to the printed precision)
    total = background.pixels_k + dynamic.pixels_k
    assert 100 * dynamic.pixels_k / total == pytest.approx(dynamic.percent, abs=0.01)
    patterns = [iv.region(n) for n in ("similar", "dissimilar", "slow", "pedestrian", "cyclist")]
    assert sum(p.percent for p in patterns) == pytest.approx(dynamic.percent, abs=0.05)
    assert sum(p.pixels_k for p in patterns) == pytest.approx(dynamic.pixels_k, abs=3)
    vi = paper.table("VI")
    assert sum(r.percent for r in vi.regions) == pytest.approx(100.0, abs=0.01)


def test_dipe_rows_of_tables_i_and_iii_agree(paper):
    """The paper reports the same DiPE model in Table I and Table III (b)."""
    assert paper.table("I").row(variant="dipe").values == paper.table("III").row(variant="dipe").values


def test_gordon_typo_is_recorded(paper):
    row = paper.table("I").row(label="Gordon et al.")
    assert row.values["sq_rel"] == 0.959 and "0959" in row.note


# ------------------------------------------------------------------------------------------
# The mapping to params.yaml's variants
# ------------------------------------------------------------------------------------------
EXPECTED_MAPPING = {
    "I": {"DORN": "dorn", "Monodepth2/S": "monodepth2_s", "Monodepth2/M": "monodepth2_m",
          "DiPE (Ours)": "dipe"},
    "II": {"Monodepth2": "benchmark_monodepth2", "DiPE (Ours)": "benchmark_dipe"},
    "III": {"a/Baseline I": "baseline1", "a/w/o Wt. m.s.": "baseline1_outlier",
            "a/w/o Ol. m.": "baseline1_weighted", "a/DiPE": "baseline1_dipe",
            "b/Baseline II": "baseline2", "b/+ F.r. m.s.": "baseline2_fullres",
            "b/+ F.r. m.s. + Ol. m.": "baseline2_fullres_outlier",
            "b/w/o Wt. m.s.": "baseline2_outlier", "b/w/o Ol. m.": "baseline2_weighted",
            "b/DiPE": "dipe"},
    "IV": {"DORN": "dorn", "Monodepth2-S": "monodepth2_s", "Monodepth2-M": "monodepth2_m",
           "w/o outlier masking": "baseline2_weighted", "DiPE": "dipe"},
    "V": {"5/DiPE (Ours)": "odom_dipe_5", "3/DiPE (Ours)": "odom_dipe_3",
          "2/DiPE (Ours)": "odom_dipe_2"},
    "VI": {"Monodepth2": "cs_monodepth2", "Baseline II": "cs_baseline2",
           "DiPE w/o weighted multi-scale": "cs_dipe_no_weighted",
           "DiPE w/o outlier masking": "cs_dipe_no_outlier", "DiPE": "cs_dipe"},
}


def _mapping(table) -> dict[str, str]:
    out = {}
    for row in table.rows:
        if not row.variant:
            continue
        key = row.label
        if table.id == "I" and row.label == "Monodepth2":
            key = f"Monodepth2/{row.extra['train']}"
        if table.id in ("III", "V"):
            key = f"{row.group}/{row.label}"
        assert out.setdefault(key, row.variant) == row.variant
    return out


@pytest.mark.parametrize("table_id", list(EXPECTED_MAPPING))
def test_variant_mapping(paper, table_id):
    assert _mapping(paper.table(table_id)) == EXPECTED_MAPPING[table_id]


def test_monodepth2_odometry_row_is_unmapped(paper):
    rows = paper.table("V").select(label="Monodepth2")
    assert rows and all(r.variant is None for r in rows)


def test_every_mapped_variant_is_in_params(paper, params):
    assert unknown_variants(paper, params["variants"]) == []
    assert unknown_variants(paper, ["dipe"])  # and the check can fail


def test_table_iii_checkmarks_match_the_variants_config(paper, params):
    for row in paper.table("III").rows:
        method = resolve(params, row.variant).method
        assert row.extra["full_res"] == (method.multiscale == "full_resolution"), row.variant
        assert row.extra["weighted"] == (method.multiscale == "weighted"), row.variant
        assert row.extra["outlier"] == ("outlier" in method.masks), row.variant
        baseline2_masks = {"principled", "auto", "min_reprojection"}
        assert baseline2_masks.issubset(method.masks) == (row.group == "b"), row.variant


def test_variants_train_on_the_tables_dataset(paper, params):
    datasets = {"I": "kitti_eigen_zhou", "II": "kitti_benchmark", "III": "kitti_eigen_zhou",
                "IV": "kitti_eigen_zhou", "V": "kitti_odometry", "VI": "cityscapes",
                "f_sweep": "kitti_eigen_zhou"}
    for table_id, dataset in datasets.items():
        for variant in paper.table(table_id).variants():
            assert resolve(params, variant).method.dataset == dataset, (table_id, variant)


def test_odometry_frames_match_the_pose_input(paper, params):
    for row in paper.table("V").rows:
        if row.variant:
            method = resolve(params, row.variant).method
            frames = 2 if method.pose_input == "pairs" else len(method.frames)
            assert frames == row.extra["frames"], row.variant


def test_f_sweep_values_match_params(paper, params):
    table = paper.table("f_sweep")
    assert [r.extra["f"] for r in table.rows] == [1.0, 0.5, 0.25, 0.125]
    dipe = resolve(params, "dipe").method
    for row in table.rows:
        method = resolve(params, row.variant).method
        # w_r = f^r; the standard scheme is f = 1 (f = 1.0 reads baseline2_outlier)
        f = method.scale_factor if method.multiscale == "weighted" else 1.0
        assert f == row.extra["f"], row.variant
        same = {"multiscale": "weighted", "scale_factor": f, "label": dipe.label}
        assert dataclasses.replace(method, **same) == dataclasses.replace(dipe, scale_factor=f), row.variant
        assert all(v is None for v in row.values.values())


# ------------------------------------------------------------------------------------------
# Loading: packaged, validated, clear errors
# ------------------------------------------------------------------------------------------
def test_packaged_file_is_the_one_loaded(paper):
    assert Path(paper.path).resolve() == YAML_PATH.resolve()
    assert load_paper_numbers() is paper  # cached


def test_value_lookup(paper):
    assert paper.value("IV", "rmse", region="similar", label="Monodepth2-M") == 10.173
    assert paper.value("V", "ate_std", sequence="10", variant="odom_dipe_2") == 0.008
    assert paper.value("II", "irmse", variant="benchmark_dipe") == 15.69
    with pytest.raises(KeyError, match="rows match"):
        paper.value("III", "a1", label="DiPE")  # two rows: (a) and (b)


@pytest.fixture(scope="module")
def raw():
    return yaml.safe_load(YAML_PATH.read_text())


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["tables"]["I"]["rows"][0]["values"].pop("a3"), r"tables\.I\.rows\[0\]\.values: missing metric"),
    (lambda d: d["tables"]["II"]["rows"][1]["values"].update(rmse=1.0), r"tables\.II\.rows\[1\]\.values: unknown metric"),
    (lambda d: d["tables"]["IV"]["rows"][2].update(region="moving"), r"tables\.IV\.rows\[2\].*region 'moving'"),
    (lambda d: d["tables"]["III"]["rows"][0].update(varient="x"), r"unknown key.*varient"),
    (lambda d: d["tables"]["V"]["rows"][0]["sequences"].pop("10"), r"tables\.V\.rows\[0\].*sequences"),
    (lambda d: d["tables"]["I"]["rows"][3]["values"].update(rmse="2.7"), r"rmse = '2\.7': expected a number"),
    (lambda d: d["tables"].pop("VI"), r"missing table"),
])
def test_bad_content_is_a_clear_error(raw, edit, message):
    data = copy.deepcopy(raw)
    edit(data)
    with pytest.raises(ValueError, match=message):
        parse_paper_numbers(data, "paper_numbers.yaml")


def test_missing_file_names_itself(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.yaml"):
        load_paper_numbers(tmp_path / "nope.yaml")
