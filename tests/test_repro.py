"""``python -m dipe repro``'s lanes: how cores are shared, which stages run (the stale ones and those
downstream of them) and in which order, that lanes really run side by side, that a stage waits for
the ones it depends on in DVC's graph, and that a failure stops new stages. The whole command runs
end to end in ``tests/test_pipeline_e2e.py`` (two lanes on the smoke pipeline, then again with
nothing to do)."""

from __future__ import annotations

import subprocess
import sys
import threading
import time

import pytest
import yaml

from dipe.repro import (default_jobs, dvc_stale, dvc_upstream, lane_cores, lane_stages, run_lanes, stage_needs,
                        stages_to_run, train_stages)


def test_lane_cores_are_disjoint_contiguous_and_cover_every_core():
    assert lane_cores([0, 1], 2) == [[0], [1]]
    assert lane_cores([0, 1, 2], 2) == [[0, 1], [2]]
    assert lane_cores([4, 5, 6, 7, 8], 3) == [[4, 5], [6, 7], [8]]
    assert lane_cores([0, 1], 1) == [[0, 1]]
    with pytest.raises(ValueError, match="jobs = 3: more lanes than the 2"):
        lane_cores([0, 1], 3)
    with pytest.raises(ValueError, match="jobs = 0"):
        lane_cores([0, 1], 0)


def test_default_jobs_follow_the_fixed_thread_count():
    assert default_jobs(2, 1, gpu=False) == 2
    assert default_jobs(16, 4, gpu=False) == 4
    assert default_jobs(3, 2, gpu=False) == 1
    assert default_jobs(16, None, gpu=False) == 1  # each training takes every core
    assert default_jobs(16, 1, gpu=True) == 1  # one GPU, not shared


def test_train_stages_are_the_foreach_training_stages_in_order():
    listed = ["data_prep", "pretrain", "train@dipe", "train@baseline2", "eval_eigen@dipe",
              "ablations", "  train@dorn  ", ""]
    assert train_stages(listed) == ["train@dipe", "train@baseline2", "train@dorn"]


def test_lane_stages_are_the_evaluations_then_the_trainings():
    listed = ["data_prep", "pretrain", "train@dipe", "train@dorn", "eval_eigen@dipe", "eval_regions@dorn",
              "eval_eigen@dorn", "ablations", "eval_notes", ""]
    assert lane_stages(listed) == ["eval_eigen@dipe", "eval_regions@dorn", "eval_eigen@dorn",
                                   "train@dipe", "train@dorn"]


def test_stage_needs_follow_the_graph_through_stages_outside_the_set():
    upstream = {"eval@a": {"train@a", "data"}, "train@a": {"pretrain"}, "pretrain": {"data"},
                "report": {"eval@a"}, "eval@b": {"merge"}, "merge": {"train@a", "train@b"}, "train@b": set()}
    needs = stage_needs(["eval@a", "eval@b", "train@a", "train@b"], upstream)
    assert needs == {"eval@a": {"train@a"}, "eval@b": {"train@a", "train@b"}, "train@a": set(), "train@b": set()}
    with pytest.raises(ValueError, match="'x' depends on itself"):
        stage_needs(["x"], {"x": {"y"}, "y": {"x"}})


# the pipeline's graph in small: two variants, each trained from the shared start and evaluated
# under two protocols, and a notebook that reads the evaluations
PIPELINE_UPSTREAM = {
    "data_prep": set(), "pretrain": {"data_prep"},
    "train@a": {"data_prep", "pretrain"}, "train@b": {"data_prep", "pretrain"},
    "eval_eigen@a": {"train@a", "data_prep"}, "eval_regions@a": {"train@a", "data_prep"},
    "eval_eigen@b": {"train@b", "data_prep"}, "eval_regions@b": {"train@b", "data_prep"},
    "notebook": {"eval_eigen@a", "eval_eigen@b", "train@a"}}
LANES = ["eval_eigen@a", "eval_regions@a", "eval_eigen@b", "eval_regions@b", "train@a", "train@b"]


def test_nothing_stale_runs_no_lane_stage():
    assert stages_to_run(LANES, set(), PIPELINE_UPSTREAM) == []
    assert stages_to_run(LANES, {"notebook"}, PIPELINE_UPSTREAM) == []  # downstream of the lanes only


def test_a_changed_variant_runs_only_its_own_stages():
    # variants.a changed: dvc status names a's training and evaluations (they read variants.a)
    assert stages_to_run(LANES, {"train@a", "eval_eigen@a", "eval_regions@a"}, PIPELINE_UPSTREAM) == \
        ["eval_eigen@a", "eval_regions@a", "train@a"]
    # the trainer's code changed for a only in effect: dvc status names the training, whose
    # evaluations read its checkpoints and must follow it
    assert stages_to_run(LANES, {"train@b"}, PIPELINE_UPSTREAM) == ["eval_eigen@b", "eval_regions@b", "train@b"]
    # the evaluator changed for one protocol's stage: that evaluation alone
    assert stages_to_run(LANES, {"eval_regions@b"}, PIPELINE_UPSTREAM) == ["eval_regions@b"]


def test_a_changed_world_or_shared_start_runs_every_lane_stage():
    # after `dvc repro pretrain` reran the shared start, dvc status names every training (their
    # dependency runs/<profile>/pretrain changed) but no evaluation (their checkpoints did not yet)
    assert stages_to_run(LANES, {"train@a", "train@b"}, PIPELINE_UPSTREAM) == LANES
    # a stale stage upstream of the lanes, outside them, reaches every stage below it
    assert stages_to_run(LANES, {"pretrain"}, PIPELINE_UPSTREAM) == LANES
    assert stages_to_run(LANES, {"data_prep"}, PIPELINE_UPSTREAM) == LANES
    with pytest.raises(ValueError, match="'x' depends on itself"):
        stages_to_run(["x"], {"y"}, {"x": {"y"}, "y": {"x"}})


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # DVC's own, from its graph code
def test_dvc_stale_names_the_stages_a_change_made_stale_in_a_repository(tmp_path):
    (tmp_path / "params.yaml").write_text("weights: {x: 1, y: 2}\n")
    (tmp_path / "dvc.yaml").write_text(
        "stages:\n"
        "  make:\n    cmd: echo 1 > a.txt\n    outs: [a.txt]\n"
        "  use:\n    foreach: [x, y]\n    do:\n      cmd: cat a.txt > '${item}.txt'\n"
        "      deps: [a.txt]\n      params: ['weights.${item}']\n      outs: ['${item}.txt']\n"
        "  join:\n    cmd: cat x.txt y.txt > z.txt\n    deps: [x.txt, y.txt]\n    outs: [z.txt]\n")
    dvc = [sys.executable, "-m", "dvc"]
    subprocess.run([*dvc, "init", "--no-scm", "-q"], cwd=tmp_path, check=True)
    subprocess.run([*dvc, "repro", "-q"], cwd=tmp_path, check=True)
    assert dvc_stale(tmp_path) == set()
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({"weights": {"x": 1, "y": 3}}))
    stale = dvc_stale(tmp_path)
    assert stale == {"use@y"}  # join reads y.txt, which has not changed yet
    assert stages_to_run(["use@x", "use@y", "join"], stale, dvc_upstream(tmp_path)) == ["use@y", "join"]
    (tmp_path / "x.txt").unlink()  # a missing output: its stage and the one that reads it
    assert dvc_stale(tmp_path) == {"use@x", "use@y", "join"}
    (tmp_path / "dvc.yaml").write_text("stages: {broken")
    with pytest.raises(RuntimeError, match="dvc status failed"):
        dvc_stale(tmp_path)


def test_an_evaluation_waits_for_its_training_and_runs_beside_the_next_one():
    events, lock = [], threading.Lock()
    eval_a_started = threading.Event()

    def run_stage(stage, cores):
        with lock:
            events.append(("start", stage))
        if stage == "train@b":  # still running when eval@a starts, or this times out
            assert eval_a_started.wait(timeout=10)
        if stage == "eval@a":
            eval_a_started.set()
        time.sleep(0.01)
        with lock:
            events.append(("end", stage))
        return 0

    stages = ["eval@a", "eval@b", "train@a", "train@b"]
    needs = {"eval@a": {"train@a"}, "eval@b": {"train@b"}}
    result = run_lanes(stages, [[0], [1]], run_stage, needs=needs)
    assert not result.failed and set(result.seconds) == set(stages)
    at = {event: i for i, event in enumerate(events)}
    for evaluation, (training,) in needs.items():
        assert at[("start", evaluation)] > at[("end", training)]
    assert at[("start", "eval@a")] < at[("end", "train@b")]  # side by side
    assert len(events) == 8  # every stage once


def test_stages_that_wait_for_each_other_are_refused_before_any_runs():
    ran = []
    with pytest.raises(ValueError, match="a, b wait for each other"):
        run_lanes(["a", "b", "c"], [[0]], lambda stage, cores: ran.append(stage) or 0,
                  needs={"a": {"b"}, "b": {"a"}})
    assert ran == []


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # DVC's own, from its graph code
def test_dvc_upstream_reads_the_stage_graph_of_a_repository(tmp_path):
    (tmp_path / "dvc.yaml").write_text(
        "stages:\n"
        "  make:\n    cmd: echo 1 > a.txt\n    outs: [a.txt]\n"
        "  use:\n    foreach: [x, y]\n    do:\n      cmd: cat a.txt > '${item}.txt'\n"
        "      deps: [a.txt]\n      outs: ['${item}.txt']\n"
        "  join:\n    cmd: cat x.txt y.txt > z.txt\n    deps: [x.txt, y.txt]\n    outs: [z.txt]\n")
    subprocess.run([sys.executable, "-m", "dvc", "init", "--no-scm", "-q"], cwd=tmp_path, check=True)
    upstream = dvc_upstream(tmp_path)
    assert upstream == {"make": set(), "use@x": {"make"}, "use@y": {"make"}, "join": {"use@x", "use@y"}}


def test_two_lanes_run_side_by_side_and_every_stage_runs_once():
    both_running = threading.Barrier(2, timeout=10)  # breaks (and fails the test) if serial
    calls, lock = [], threading.Lock()

    def run_stage(stage, cores):
        with lock:
            calls.append((stage, tuple(cores)))
        if stage in ("a", "b"):
            both_running.wait()
        return 0

    done = []
    result = run_lanes(["a", "b", "c", "d", "e"], [[0], [1]], run_stage,
                       on_done=lambda stage, code, seconds: done.append((stage, code)))
    assert sorted(s for s, _ in calls) == ["a", "b", "c", "d", "e"]
    assert {cores for _, cores in calls} == {(0,), (1,)}
    assert {c for s, c in calls if s in ("a", "b")} == {(0,), (1,)}  # one lane each
    assert sorted(done) == [(s, 0) for s in "abcde"]
    assert not result.failed and set(result.seconds) == set("abcde")
    record = result.record()  # what runs/repro-logs/lanes.json holds
    starts = [entry["start"] for entry in record.values()]
    assert set(record) == set("abcde") and starts == sorted(starts)
    assert all(entry["ok"] and entry["seconds"] == result.seconds[stage] for stage, entry in record.items())


def test_a_failing_stage_stops_new_stages_and_is_reported():
    ran = []

    def run_stage(stage, cores):
        ran.append(stage)
        return 3 if stage == "b" else 0

    result = run_lanes(["a", "b", "c", "d"], [[0]], run_stage)
    assert ran == ["a", "b"]
    assert list(result.failed) == ["b"] and result.failed["b"].name == "b.log"
    assert {stage: entry["ok"] for stage, entry in result.record().items()} == {"a": True, "b": False}


def test_more_lanes_than_cores_is_a_one_line_error_and_no_run(capsys, monkeypatch, tmp_path):
    import dipe.repro
    from dipe.cli import main
    from dipe.repro import usable_cores

    record = tmp_path / "repro-logs" / "repro.json"
    monkeypatch.setattr(dipe.repro, "REPRO_RECORD", record)
    too_many = len(usable_cores()) + 1
    assert main(["repro", "--jobs", str(too_many)]) == 2
    err = capsys.readouterr().err
    assert f"--jobs {too_many}" in err and "more lanes than the" in err
    assert not record.parent.exists()  # an argument error is not a run: nothing recorded


def test_the_study_pipeline_has_its_own_lane_stages():
    from dipe.repro import PIPELINES, stage_log

    listed = ["data_prep", "pretrain", "train@dipe", "eval_eigen@dipe",
              "study/dvc.yaml:study_train@dipe-0", "study/dvc.yaml:study_train_single@dorn",
              "study/dvc.yaml:study_eval@dipe-0", "study/dvc.yaml:study_report"]
    assert lane_stages(listed) == ["eval_eigen@dipe", "train@dipe"]
    assert lane_stages(listed, PIPELINES["study"]) == [
        "study/dvc.yaml:study_eval@dipe-0", "study/dvc.yaml:study_train@dipe-0",
        "study/dvc.yaml:study_train_single@dorn"]
    assert stage_log("study/dvc.yaml:study_train@dipe-0").name == "study_dvc.yaml_study_train@dipe-0.log"


def test_the_study_trains_whole_pairs_and_its_ceiling_first():
    from dipe.config import study_runs
    from dipe.repro import study_training_order

    study = study_runs({"variants": {"abl": {}, "dipe": {}, "oracle": {}}, "profiles": {"w1": {}, "w2": {}},
                        "study": {"paired": ["abl", "dipe"], "seeds": [0, 1, 2, 3], "single": ["oracle"],
                                  "worlds": {"profiles": ["w1", "w2"], "seeds": [0, 1]}}})
    listed = [f"study/dvc.yaml:study_train_world@{w}-{v}-{s}" for w in ("w1", "w2") for v in ("abl", "dipe")
              for s in range(2)]
    listed += [f"study/dvc.yaml:study_train@{v}-{s}" for v in ("abl", "dipe") for s in range(4)]
    listed.append("study/dvc.yaml:study_train_single@oracle")
    names = [s.split("@")[1] for s in study_training_order(listed, study)]
    assert names == ["abl-0", "dipe-0", "abl-1", "dipe-1", "abl-2", "dipe-2", "oracle", "abl-3", "dipe-3",
                     "w1-abl-0", "w1-dipe-0", "w2-abl-0", "w2-dipe-0", "w1-abl-1", "w1-dipe-1",
                     "w2-abl-1", "w2-dipe-1"]
