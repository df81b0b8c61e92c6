"""``python -m dipe repro``'s lanes: how cores are shared, which stages run and in which order, that
lanes really run side by side, that a stage waits for the ones it depends on in DVC's graph, and
that a failure stops new stages. The whole command runs end to end in
``tests/test_pipeline_e2e.py`` (two lanes on the smoke pipeline)."""

from __future__ import annotations

import subprocess
import sys
import threading
import time

import pytest

from dipe.repro import default_jobs, dvc_upstream, lane_cores, lane_stages, run_lanes, stage_needs, train_stages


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


def test_more_lanes_than_cores_is_a_one_line_error(capsys):
    from dipe.cli import main
    from dipe.repro import usable_cores

    too_many = len(usable_cores()) + 1
    assert main(["repro", "--jobs", str(too_many)]) == 2
    err = capsys.readouterr().err
    assert f"--jobs {too_many}" in err and "more lanes than the" in err
