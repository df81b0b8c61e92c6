"""``python -m dipe status``: stale stages grouped by family, the study in one line."""

from __future__ import annotations

from dipe.status import group_stale, render


def test_stale_stages_are_grouped_by_family():
    stale = ["train@dipe_u1", "eval_eigen@dipe_u1", "ablations", "train@dorn",
             "study/dvc.yaml:study_train@dipe-0"]
    assert group_stale(stale) == {"ablations": [], "eval_eigen@*": ["dipe_u1"], "study_train@*": ["dipe-0"],
                                  "train@*": ["dipe_u1", "dorn"]}
    lines = render("default pipeline (dvc.yaml)", ["train@dipe_u1", "eval_eigen@dipe_u1", "ablations"])
    assert lines == ["default pipeline (dvc.yaml): 3 stages not up to date (what `dvc repro` would run)",
                     "  ablations", "  eval_eigen@* (1): dipe_u1", "  train@* (1): dipe_u1"]
    assert render("the study", []) == ["the study: up to date"]
    long = render("x", [f"train@variant_{i:02d}" for i in range(30)], width=60)
    assert len(long) == 2 and len(long[1]) == 60 and long[1].endswith("...")
