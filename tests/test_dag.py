"""``python -m dipe dag``: stage families from DVC's dot graph, upstream first, their upstream
transitively reduced, in the asked width."""

from __future__ import annotations

import pytest

from dipe.dag import family, family_graph, parse_dot, render

DOT = """strict digraph {
"data_prep";
"pretrain";
"train@dipe";
"train@dorn";
"eval_eigen@dipe";
"eval_eigen@dorn";
"claims";
"data_prep" -> "pretrain";
"data_prep" -> "train@dipe";
"pretrain" -> "train@dipe";
"pretrain" -> "train@dorn";
"train@dipe" -> "eval_eigen@dipe";
"train@dorn" -> "eval_eigen@dorn";
"data_prep" -> "eval_eigen@dipe";
"eval_eigen@dipe" -> "claims";
"eval_eigen@dorn" -> "claims";
"study/dvc.yaml:study_train@dipe-0" -> "study/dvc.yaml:study_eval@dipe-0";
}
"""


def test_families_and_their_direct_upstream():
    assert family("train@dipe") == "train@*" and family("claims") == "claims"
    assert family("study/dvc.yaml:study_train@dipe-0") == "study/dvc.yaml:study_train@*"
    nodes, edges = parse_dot(DOT)
    assert nodes[:3] == ["data_prep", "pretrain", "train@dipe"] and len(edges) == 10
    rows = family_graph(nodes, edges)
    # data_prep -> train and data_prep -> eval_eigen are implied through pretrain and train
    assert rows == [("data_prep", 1, []), ("pretrain", 1, ["data_prep"]), ("train@*", 2, ["pretrain"]),
                    ("eval_eigen@*", 2, ["train@*"]), ("claims", 1, ["eval_eigen@*"]),
                    ("study/dvc.yaml:study_train@*", 1, []),
                    ("study/dvc.yaml:study_eval@*", 1, ["study/dvc.yaml:study_train@*"])]


def test_render_wraps_the_upstream_list_within_the_width():
    rows = [("a", 1, []), ("claims", 1, [f"eval_{i}@*" for i in range(8)])]
    text = render(rows, width=40)
    assert all(len(line) <= 40 for line in text.splitlines())
    assert text.splitlines()[0] == "a        1"
    assert text.splitlines()[1].startswith("claims   1 <- eval_0@*, eval_1@*")
    assert text.splitlines()[2].startswith(" " * 14 + "eval_")


def test_a_cycle_is_named():
    with pytest.raises(ValueError, match="cycle: a, b"):
        family_graph(["a", "b"], [("a", "b"), ("b", "a")])


def test_the_repositorys_pipelines_fit_80_columns():
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    for extra in ([], ["--study"]):
        proc = subprocess.run([sys.executable, "-m", "dipe", "dag", *extra], cwd=repo, capture_output=True,
                              text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        lines = proc.stdout.splitlines()
        assert max(len(line) for line in lines) <= 80
        assert any(line.startswith("pretrain ") and line.endswith("<- data_prep") for line in lines)
