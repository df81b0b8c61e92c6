"""The offline curves page (python -m dipe plots): families from the paper's tables, figures
embedded, nothing fetched."""

from __future__ import annotations

from dipe.report.plots import families, write_page


def test_families_follow_the_papers_tables():
    groups = families(["dipe", "dorn", "monodepth2_s", "baseline1", "baseline2", "dipe_f0500", "cs_dipe",
                       "my_ablation"])
    assert groups == {"Table I: DiPE and the reference rows": ["dorn", "monodepth2_s", "dipe"],
                      "Table III (a): Baseline I": ["baseline1"], "Table III (b): Baseline II": ["baseline2", "dipe"],
                      "f-sweep": ["dipe_f0500", "dipe"], "Table VI: Cityscapes": ["cs_dipe"],
                      "Other variants": ["my_ablation"]}


def test_the_page_embeds_one_figure_per_logged_metric_and_fetches_nothing(tmp_path):
    runs = {}
    for name, values in (("a", [0.5, 0.3]), ("b", [0.6, 0.4])):
        base = tmp_path / name / "dvclive" / "plots" / "metrics" / "val"
        (base / "dissimilar").mkdir(parents=True)
        (base / "abs_rel.tsv").write_text("step\tabs_rel\n" + "".join(f"{24 * i}\t{v}\n" for i, v in enumerate(values)))
        (base / "dissimilar" / "bias.tsv").write_text("step\tbias\n0\t0.3\n24\t0.1\n")
        runs[name] = tmp_path / name
    runs["c"] = tmp_path / "c"  # not trained
    page = write_page({"Family": runs}, tmp_path / "plots", "curves").read_text()
    assert page.count("<img") == 2  # abs rel and the dissimilar bias; no dynamic or similar curves
    assert "data:image/png;base64," in page and "http" not in page and "<script" not in page
    assert "not trained yet: c" in page
