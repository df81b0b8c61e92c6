"""Every evaluated variant lands in a table: the variants no paper row maps, beside the base row,
with their params.yaml overrides (hand-made metrics)."""

from __future__ import annotations

import csv
import io

import pytest

from dipe.io import atomic_write_json
from dipe.report.paper import load_paper_numbers
from dipe.report.runs import check_done
from dipe.report.variants import (NO_OVERRIDES, base_variant, build_variants_table, load_variant_metrics,
                                  overrides_text, render_variants_csv, render_variants_markdown,
                                  unmapped_variants, write_variants_table)

PARAMS = {
    "method": {"label": "DiPE", "outlier_upper": 0.5},
    "variants": {
        "dipe": {"label": "DiPE"},
        "baseline2": {"multiscale": "standard", "label": "Baseline II"},
        "dipe_u1": {"outlier_upper": 1.0, "label": "DiPE, u = 1.0"},
        "dipe_seed1": {"label": "DiPE", "train": {"seed": 1}},
        "cs_dipe": {"dataset": "cityscapes", "frames": [0, -2, 2], "label": "DiPE"},
        "odom_dipe_5": {"dataset": "kitti_odometry", "pose_input": "all", "label": "DiPE (5)"},
        "odom_dipe_3": {"dataset": "kitti_odometry", "label": "DiPE (3)"},
    },
}


def _eigen(abs_rel: float) -> dict:
    return {"metrics": {"abs_rel": abs_rel, "sq_rel": 1.0, "rmse": 5.0, "rmse_log": 0.3, "a1": 0.7,
                        "a2": 0.9, "a3": 0.95},
            "intervals": {"abs_rel": [abs_rel - 0.01, abs_rel + 0.01]}}


@pytest.fixture(scope="module")
def paper():
    return load_paper_numbers()


def test_unmapped_variants_and_the_base_row(paper):
    assert unmapped_variants(paper, "eigen", ["dipe", "dipe_u1", "baseline2", "dipe_seed1"]) == [
        "dipe_u1", "dipe_seed1"]
    assert unmapped_variants(paper, "cityscapes", ["cs_dipe"]) == []
    assert base_variant(paper, "eigen", PARAMS) == "dipe"          # no overrides at all
    assert base_variant(paper, "cityscapes", PARAMS) == "cs_dipe"
    assert base_variant(paper, "odometry", PARAMS) == "odom_dipe_3"  # the fewest overrides
    assert overrides_text(PARAMS, "dipe") == NO_OVERRIDES
    assert overrides_text(PARAMS, "dipe_u1") == "outlier_upper: 1.0"
    assert overrides_text(PARAMS, "dipe_seed1") == "train: {seed: 1}"
    assert overrides_text(PARAMS, "gone") == "not in params.yaml"


def test_a_new_ablation_is_shown_beside_the_base_row(paper):
    metrics = {"dipe": _eigen(0.295), "dipe_u1": _eigen(0.271), "dipe_seed1": None}
    checks = {"dipe_u1": check_done("dipe_u1", {"initial_val": {"abs_rel": 0.5},
                                               "final_val": {"abs_rel": 0.49}})}
    table = build_variants_table(paper, "eigen", PARAMS, metrics, ["dipe", "dipe_u1", "dipe_seed1"],
                                 {"dipe": "DiPE", "dipe_u1": "DiPE, u = 1.0"},
                                 {"dipe": ["dipe_seed1"]}, checks)
    assert [r.variant for r in table.rows] == ["dipe", "dipe_u1", "dipe_seed1"]
    assert [r.role for r in table.rows] == ["base", "variant", "seed replicate of `dipe`"]
    text = render_variants_markdown(table)
    lines = [ln for ln in text.splitlines() if ln.startswith("|")]
    abs_rel = lines[0].split("|").index(" Abs Rel ↓ ")
    u1 = next(ln for ln in lines if "`dipe_u1`" in ln)
    assert u1.split("|")[abs_rel].strip() == "0.271 (0.261–0.281)"
    assert "`outlier_upper: 1.0`" in u1 and "⚠ failed training" in u1
    assert next(ln for ln in lines if "`dipe_seed1`" in ln).split("|")[abs_rel].strip() == "—"
    assert "Table I, Table III, the f-sweep table" in text
    rows = list(csv.DictReader(io.StringIO(render_variants_csv(table))))
    assert float(rows[1]["abs_rel"]) == 0.271 and rows[1]["abs_rel_lo"] == repr(0.261)
    assert rows[1]["training"] == "failed" and rows[2]["abs_rel"] == ""


def test_region_and_odometry_protocols(paper):
    regions = {"regions": {"background": {"metrics": {"abs_rel": 0.2}, "intervals": {}},
                           "dynamic": {"metrics": {"abs_rel": 0.5}, "intervals": {"abs_rel": [0.4, 0.6]}}}}
    table = build_variants_table(paper, "regions", PARAMS, {"dipe_u1": regions}, ["dipe_u1"])
    text = render_variants_markdown(table)
    row = next(ln for ln in text.splitlines() if "`dipe_u1`" in ln)
    assert "| 0.200 | 0.500 (0.400–0.600) |" in row and "Dynamic Objects: Abs Rel ↓" in text
    odometry = {"sequences": {"09": {"ate_mean": 0.4, "ate_std": 0.05, "intervals": {"ate_mean": [0.38, 0.42]}}}}
    table = build_variants_table(paper, "odometry", PARAMS, {"odom_dipe_x": odometry},
                                 ["odom_dipe_3", "odom_dipe_x"])
    row = next(ln for ln in render_variants_markdown(table).splitlines() if "`odom_dipe_x`" in ln)
    assert "0.400 ± 0.050 (0.380–0.420)" in row and "not in params.yaml" in row
    assert "09/ate_mean_std" in render_variants_csv(table).splitlines()[0]


def test_nothing_unmapped_says_so_and_files_are_written(tmp_path, paper):
    atomic_write_json(tmp_path / "metrics" / "cityscapes" / "cs_dipe.json", _eigen(0.3))
    atomic_write_json(tmp_path / "metrics" / "eigen" / "dipe_u1.json", _eigen(0.27))
    names, files = load_variant_metrics(tmp_path, "eigen", ["dipe"])
    assert names == ["dipe", "dipe_u1"]  # a metrics file of the protocol counts as evaluated
    assert files["dipe"].data is None and files["dipe_u1"].data is not None
    table = build_variants_table(paper, "cityscapes", PARAMS, {}, ["cs_dipe"])
    assert "Every variant evaluated under `cityscapes` is a row of Table VI." in render_variants_markdown(table)
    paths = write_variants_table(table, tmp_path / "tables")
    assert [p.name for p in paths] == ["variants_cityscapes.md", "variants_cityscapes.csv"]
