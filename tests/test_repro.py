"""``python -m dipe repro``'s lanes: how cores are shared, which stages run, that lanes really run
side by side, and that a failure stops new stages. The whole command runs end to end in
``tests/test_pipeline_e2e.py`` (two lanes on the smoke pipeline)."""

from __future__ import annotations

import threading

import pytest

from dipe.repro import default_jobs, lane_cores, run_lanes, train_stages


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


def test_a_failing_stage_stops_new_stages_and_is_reported():
    ran = []

    def run_stage(stage, cores):
        ran.append(stage)
        return 3 if stage == "b" else 0

    result = run_lanes(["a", "b", "c", "d"], [[0]], run_stage)
    assert ran == ["a", "b"]
    assert list(result.failed) == ["b"] and result.failed["b"].name == "b.log"


def test_more_lanes_than_cores_is_a_one_line_error(capsys):
    from dipe.cli import main
    from dipe.repro import usable_cores

    too_many = len(usable_cores()) + 1
    assert main(["repro", "--jobs", str(too_many)]) == 2
    err = capsys.readouterr().err
    assert f"--jobs {too_many}" in err and "more lanes than the" in err
