"""``python -m dipe repro``: ``dvc repro`` with the per-variant stages run side by side.

DVC runs one stage at a time. A ``mini`` training step (192x64, batch 8) does not keep two cores
busy: one training on two threads gave 7.3 samples/s, two trainings on one core each 4.7 samples/s
apiece, 9.4 together (README, "Performance"). So on a machine with cores to spare this

1. reproduces what every training depends on (``dvc repro pretrain``: the data, the shared start; the study adds its worlds' data);
2. asks DVC once which ``train@<variant>`` and ``eval_<protocol>@<variant>`` stages are stale
   (``dvc status --json``: a stage whose dependencies, outputs, parameters or command differ from
   ``dvc.lock``, or whose outputs are missing) and adds those downstream of a stale one in DVC's
   graph (an evaluation whose training is stale: its checkpoints change once the training has
   run); ``--force`` among the options makes every one stale. The rest would only be checked and
   skipped, at about 2 s of DVC start-up each;
3. runs the stale ones in ``jobs`` lanes, each lane pinned to its own share of the cores and
   taking the next stage that is ready when it finishes one: an evaluation is ready once the stages it depends on in DVC's graph (its
   variant's training) have run, and goes before the trainings still waiting, so evaluations run
   beside the trainings instead of one by one after them. Each stage is ``dvc --wait-for-lock
   repro --single-item <stage>``, DVC's documented way to run independent stages in parallel (a
   stage releases the repository lock while its command runs and takes it back to write
   ``dvc.lock``; ``--single-item``: a lane neither checks nor locks the stages upstream, which
   step 1 or an earlier lane reproduced, and whose outputs another lane's DVC may hold locked);
4. runs ``dvc repro`` for the rest (the tables' notebooks, the README's blocks);
5. records the machine that made ``results/`` where they changed (``results/machine.json``) and
   compares them with git ``HEAD``'s (``python -m dipe compare``: a few lines, the full report in
   ``runs/compare/report.md``).

It is the pipeline ``dvc repro`` runs, with the same stages, commands and ``dvc.lock``; a stage
whose inputs did not change is skipped, as ``dvc repro`` would. The numbers do not depend on the
number of lanes where ``train.cpu_threads`` fixes each training's thread count (``mini``: 1).
Each lane stage's output goes to ``runs/repro-logs/<stage>.log``, when each started and how long it
ran to ``runs/repro-logs/lanes.json`` (left as it was when no lane stage is stale), how long each
other stage ran to ``runs/repro-logs/stages.json``, and the whole run's wall time per phase to
``runs/repro-logs/repro.json`` (``python -m benchmarks pipeline`` reads them).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Collection, Mapping, Sequence

__all__ = ["PIPELINES", "Pipeline", "study_training_order", "stage_log", "lane_cores", "default_jobs", "train_stages", "lane_stages", "stage_needs", "stages_to_run",
           "dvc_upstream", "dvc_stale", "run_lanes", "LaneResult", "REPRO_RECORD", "UsageError",
           "STAGE_TIMES", "REPRO_HISTORY", "record_repro", "stage_times", "run_dvc_timed"]

LOG_DIR = Path("runs") / "repro-logs"
LANES_RECORD = LOG_DIR / "lanes.json"
"""Each lane stage's start and seconds (:meth:`LaneResult.record`), written when the lanes finish
(not written when no lane stage was stale)."""
REPRO_RECORD = LOG_DIR / "repro.json"
REPRO_HISTORY = LOG_DIR / "repro-history.jsonl"
"""Every ``python -m dipe repro`` (one JSON line each, appended, never rewritten): the pipeline,
its :data:`REPRO_RECORD` entry and the machine and kernels it ran on (``dipe.kernels.machine``)."""
"""The last ``python -m dipe repro`` of each pipeline: when it started, its wall seconds in all and
per phase (``inputs``: ``dvc repro`` of the pipeline's inputs; ``lanes``; ``rest``), its exit code."""
STAGE_TIMES = LOG_DIR / "stages.json"
"""Each stage that ``dvc repro`` ran outside the lanes (the data, the shared start, the notebooks):
when DVC said it was running it (UTC, ISO 8601) and the wall seconds until the next stage or the
end, DVC's own checks included; entries of stages a later run skipped are kept."""
RUNNING_STAGE = re.compile(r"^Running stage '(?P<stage>[^']+)':")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--jobs", type=int, default=None,
                        help="training stages at once (default: the usable cores divided by "
                             "train.cpu_threads; 1 when that is unset or a GPU is present)")
    parser.add_argument("--study", action="store_true",
                        help="run the study (study/dvc.yaml: DiPE against its ablation at 4x the "
                             "length, paired by seed) instead of the default pipeline")
    parser.add_argument("dvc_options", nargs=argparse.REMAINDER,
                        help="after `--`: options for every `dvc repro` call, e.g. -- --no-commit")


def usable_cores() -> list[int]:
    """The cores this process may run on (all of them where affinity is not supported)."""
    try:
        return sorted(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return list(range(os.cpu_count() or 1))


def default_jobs(cores: int, threads_per_training: int | None, gpu: bool) -> int:
    """How many trainings to run at once: ``cores // threads_per_training``; 1 with a GPU (the
    trainings would share it) or without a fixed thread count (each takes every core)."""
    if gpu or not threads_per_training:
        return 1
    return max(1, cores // threads_per_training)


def lane_cores(cores: Sequence[int], jobs: int) -> list[list[int]]:
    """Split ``cores`` into ``jobs`` contiguous, disjoint, non-empty shares (the first shares take
    the remainder): ``lane_cores([0, 1, 2], 2) == [[0, 1], [2]]``."""
    if jobs < 1:
        raise ValueError(f"jobs = {jobs}: must be >= 1")
    if jobs > len(cores):
        raise ValueError(f"jobs = {jobs}: more lanes than the {len(cores)} usable core(s)")
    size, extra = divmod(len(cores), jobs)
    shares, start = [], 0
    for lane in range(jobs):
        end = start + size + (lane < extra)
        shares.append(list(cores[start:end]))
        start = end
    return shares


@dataclass(frozen=True)
class Pipeline:
    """One of the repository's DVC pipelines: its ``dvc.yaml``, the prefixes of its training
    and evaluation stages as ``dvc stage list --name-only`` names them, and the stages that make
    the trainings' inputs (reproduced first, by one ``dvc repro``)."""

    file: str
    train_prefix: str
    eval_prefix: str
    inputs: tuple[str, ...] = ("pretrain",)


PIPELINES = {
    "default": Pipeline("dvc.yaml", "train", "eval_"),  # train@<variant>, train_seed@<variant>-<seed>
    "study": Pipeline("study/dvc.yaml", "study/dvc.yaml:study_train", "study/dvc.yaml:study_eval",
                      ("pretrain", "study/dvc.yaml:study_world_data")),  # + the dose-response's worlds
}
"""``python -m dipe repro`` runs the default pipeline; ``--study`` the study (``study/dvc.yaml``)."""


def stage_log(stage: str) -> Path:
    """``runs/repro-logs/<stage>.log`` (a study stage's ``/`` and ``:`` as ``_``)."""
    return LOG_DIR / (stage.replace("/", "_").replace(":", "_") + ".log")


def train_stages(stage_names: Sequence[str], pipeline: Pipeline = PIPELINES["default"]) -> list[str]:
    """The training stages (``train@<variant>``, ``train_seed@<variant>-<seed>``; the study's
    ``study_train*``) among ``dvc stage list --name-only``'s lines, in order."""
    return [name.strip() for name in stage_names
            if name.strip().startswith(pipeline.train_prefix) and "@" in name]


def lane_stages(stage_names: Sequence[str], pipeline: Pipeline = PIPELINES["default"]) -> list[str]:
    """The stages the lanes run, in lane order: the evaluations first (a lane takes the first
    *ready* stage, so an evaluation runs as soon as its training has, before the trainings still
    waiting), then the trainings; each group in ``dvc stage list``'s order."""
    names = [name.strip() for name in stage_names if name.strip()]
    evaluations = [n for n in names if n.startswith(pipeline.eval_prefix) and "@" in n]
    return evaluations + train_stages(names, pipeline)


STUDY_FIRST_SEEDS = 3
"""The study trains the pairs of its first three seeds, then its single rows, then the other
pairs: a study cut short (it spans sessions) has whole pairs and its ceiling first."""


def study_training_order(stages: Sequence[str], study: Any) -> list[str]:
    """The study's training stages (``...study_train@<variant>-<seed>``,
    ``...study_train_single@<variant>``, ``...study_train_world@<world>-<variant>-<seed>``) in the
    order they should train: the pairs of the first :data:`STUDY_FIRST_SEEDS` seeds (ablation,
    then method, seed by seed), the single rows, the remaining pairs, then the dose-response's
    pairs seed by seed, world by world; other stages keep their place at the end."""
    pairs = [(seed, variant) for seed in study.seeds for variant in (study.ablation, study.method)]
    first, rest = pairs[:2 * STUDY_FIRST_SEEDS], pairs[2 * STUDY_FIRST_SEEDS:]
    wanted = ([f"study_train@{v}-{s}" for s, v in first] + [f"study_train_single@{v}" for v in study.single]
              + [f"study_train@{v}-{s}" for s, v in rest]
              + [f"study_train_world@{w}-{v}-{s}" for s in study.world_seeds for w in study.worlds
                 for v in (study.ablation, study.method)])
    by_name = {stage.split(":")[-1]: stage for stage in stages}
    order = [by_name[name] for name in wanted if name in by_name]
    return order + [stage for stage in stages if stage not in order]


def stage_needs(stages: Collection[str], upstream: Mapping[str, Collection[str]]) -> dict[str, set[str]]:
    """For each of ``stages``: the other ``stages`` it depends on, directly or through stages
    outside the set (``upstream``: stage -> the stages whose outputs it reads, DVC's graph).
    Raises ValueError on a cycle."""
    wanted = set(stages)
    return {stage: _all_upstream(stage, upstream) & wanted for stage in stages}


def stages_to_run(stages: Sequence[str], stale: Collection[str],
                  upstream: Mapping[str, Collection[str]]) -> list[str]:
    """The ``stages`` (in their order) that are ``stale`` or depend, directly or through other
    stages of DVC's graph ``upstream``, on a stale stage: once that one has run, their inputs
    differ from ``dvc.lock``, though ``dvc status`` does not report them before it has.
    Raises ValueError on a cycle."""
    stale = set(stale)
    return [stage for stage in stages if stage in stale or _all_upstream(stage, upstream) & stale]


def _all_upstream(stage: str, upstream: Mapping[str, Collection[str]]) -> set[str]:
    """Every stage ``stage`` depends on in the graph ``upstream``, directly or not; ValueError
    when it depends on itself."""
    seen: set[str] = set()
    todo = list(upstream.get(stage, ()))
    while todo:
        name = todo.pop()
        if name == stage:
            raise ValueError(f"stage {stage!r} depends on itself through DVC's graph")
        if name not in seen:
            seen.add(name)
            todo.extend(upstream.get(name, ()))
    return seen


def dvc_upstream(root: str | Path = ".") -> dict[str, set[str]]:
    """DVC's stage graph of the repository at ``root``: stage -> the stages it depends on (the
    ones whose outputs are among its dependencies), by stage name (as ``dvc stage list --name-only``
    gives them: ``<name>`` in the root dvc.yaml, ``<file>:<name>`` in another), from
    ``dvc.repo.Repo(root).index.graph``, whose edges run from a stage to its dependencies."""
    from dvc.repo import Repo

    with Repo(str(root)) as repo:
        graph = repo.index.graph

        def address(stage) -> str:
            file = os.path.relpath(stage.dvcfile.path, repo.root_dir)
            return stage.name if file == "dvc.yaml" else f"{file}:{stage.name}"

        upstream: dict[str, set[str]] = {address(stage): set() for stage in graph.nodes}
        for stage, dependency in graph.edges:
            upstream[address(stage)].add(address(dependency))
    return upstream


def dvc_stale(root: str | Path = ".", pipeline_file: str | None = None) -> set[str]:
    """The stages of the repository at ``root`` (of ``pipeline_file`` only, e.g. ``dvc.yaml``)
    that ``dvc status --json`` reports changed (one DVC call; it waits for the repository's
    lock), by name. Raises RuntimeError when DVC fails."""
    targets = [pipeline_file] if pipeline_file else []
    proc = subprocess.run(_dvc("--wait-for-lock", "status", "--json", *targets), cwd=root,
                          capture_output=True, text=True)
    if proc.returncode:
        raise RuntimeError(f"dvc status failed (exit {proc.returncode}): {proc.stderr.strip()}")
    return set(json.loads(proc.stdout or "{}"))


@dataclass
class LaneResult:
    """What the lanes did: ``seconds`` per stage run, when each ``started`` (seconds since the
    epoch), the ``failed`` stages (with their logs)."""

    seconds: dict[str, float] = field(default_factory=dict)
    started: dict[str, float] = field(default_factory=dict)
    failed: dict[str, Path] = field(default_factory=dict)

    def record(self) -> dict[str, dict[str, object]]:
        """stage -> {"start": epoch seconds, "seconds", "ok"}, in the order the stages started
        (what ``runs/repro-logs/lanes.json`` holds; ``python -m benchmarks pipeline`` reads it)."""
        order = sorted(self.started, key=self.started.get)
        return {stage: {"start": self.started[stage], "seconds": self.seconds.get(stage),
                        "ok": stage not in self.failed} for stage in order}


def run_lanes(stages: Sequence[str], shares: Sequence[Sequence[int]],
              run_stage: Callable[[str, Sequence[int]], int],
              on_done: Callable[[str, int, float], None] = lambda *_: None,
              needs: Mapping[str, Collection[str]] | None = None) -> LaneResult:
    """Run ``run_stage(stage, cores) -> exit code`` for every stage, one lane per share of cores.
    A free lane takes the first stage in ``stages`` order that is ready: every stage it
    ``needs`` (among ``stages``) has finished, successfully; a lane with nothing ready waits
    for a running stage to finish. After a failure no lane starts a new stage (those running
    finish), as ``dvc repro`` stops at its first failing stage."""
    listed = set(stages)
    needs = {stage: set((needs or {}).get(stage, ())) & listed for stage in stages}
    _check_order_exists(needs)
    pending = list(stages)
    finished: set[str] = set()
    result, ready_or_done = LaneResult(), threading.Condition()

    def take() -> str | None:
        """The next ready stage (called with the condition held), or None when none is left."""
        while pending and not result.failed:
            for stage in pending:
                if needs[stage] <= finished:
                    pending.remove(stage)
                    return stage
            ready_or_done.wait()
        return None

    def lane(cores: Sequence[int]) -> None:
        while True:
            with ready_or_done:
                stage = take()
            if stage is None:
                return
            with ready_or_done:
                result.started[stage] = time.time()
            start, code = time.perf_counter(), -1
            try:
                code = run_stage(stage, cores)
            finally:
                seconds = time.perf_counter() - start
                with ready_or_done:
                    result.seconds[stage] = seconds
                    if code == 0:
                        finished.add(stage)
                    else:
                        result.failed[stage] = stage_log(stage)
                    on_done(stage, code, seconds)
                    ready_or_done.notify_all()

    threads = [threading.Thread(target=lane, args=(list(c),), daemon=True) for c in shares]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return result


def _check_order_exists(needs: Mapping[str, Collection[str]]) -> None:
    """ValueError naming a stage on a cycle of ``needs`` (lanes would wait for it forever)."""
    left = {stage: set(n) for stage, n in needs.items()}
    while left:
        free = [stage for stage, n in left.items() if not n & left.keys()]
        if not free:
            raise ValueError(f"run_lanes: the stages {', '.join(sorted(left))} wait for each other")
        for stage in free:
            del left[stage]


def _dvc(*args: str) -> list[str]:
    return [sys.executable, "-m", "dvc", *args]


def _pin(cores: Sequence[int]) -> Callable[[], None] | None:
    if not hasattr(os, "sched_setaffinity"):
        return None
    return lambda: os.sched_setaffinity(0, set(cores))


def _stage_runner(dvc_options: Sequence[str], pin: bool) -> Callable[[str, Sequence[int]], int]:
    LOG_DIR.mkdir(parents=True, exist_ok=True)

    def run_stage(stage: str, cores: Sequence[int]) -> int:
        log = stage_log(stage)
        with open(log, "w") as out:
            proc = subprocess.run(_dvc("--wait-for-lock", "repro", "--single-item", *dvc_options, stage),
                                  stdout=out, stderr=subprocess.STDOUT,
                                  preexec_fn=_pin(cores) if pin else None)
        return proc.returncode

    return run_stage


def _tail(path: Path, lines: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return "(no log)"


def _read_record(path: Path) -> dict[str, Any]:
    """A JSON record of ``runs/repro-logs`` to merge into: {} where it is missing or unreadable
    (a record that an interrupted write left behind is rewritten, not fatal)."""
    try:
        record = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return {}
    return record if isinstance(record, dict) else {}


def record_repro(path: Path, pipeline: str, started: float, seconds: float, phases: Mapping[str, float],
                 code: int) -> None:
    """Write ``pipeline``'s entry of the repro record at ``path`` (:data:`REPRO_RECORD`): its
    start (UTC, ISO 8601; ``started`` in seconds since the epoch), wall ``seconds`` in all and per
    phase, exit code; other pipelines' entries are kept. A run whose lanes ran nothing (``phases``
    without ``lanes``: every training was up to date) keeps, as ``last_with_lanes``, the last run
    that trained, so a rerun that checks and skips does not hide how long the whole run took."""
    from datetime import datetime, timezone

    from dipe.io import atomic_write_json

    record = _read_record(path)
    entry = {"started": datetime.fromtimestamp(started, timezone.utc).isoformat(timespec="seconds"),
             "seconds": round(seconds, 1),
             "phases": {k: round(v, 1) for k, v in phases.items()}, "returncode": code}
    previous = record.get(pipeline) or {}
    if "lanes" not in entry["phases"]:  # a run with lanes carries no last_with_lanes of its own
        earlier = previous if "lanes" in previous.get("phases", {}) else previous.get("last_with_lanes")
        if earlier:
            entry["last_with_lanes"] = earlier
    record[pipeline] = entry
    atomic_write_json(path, record)
    history = path.with_name(REPRO_HISTORY.name)
    line = {"pipeline": pipeline, **{k: v for k, v in entry.items() if k != "last_with_lanes"},
            "machine": _machine()}
    with open(history, "a") as handle:
        handle.write(json.dumps(line, sort_keys=True) + "\n")


def _machine() -> dict[str, Any]:
    from dipe import kernels

    try:
        return kernels.machine()
    except Exception as err:  # the record of a run must not fail on a machine query
        return {"error": str(err)}


def stage_times(lines: Sequence[tuple[float, str]], end: float) -> dict[str, dict[str, float]]:
    """stage -> ``{"start", "seconds"}`` from ``dvc repro``'s output lines, each with the time it
    arrived (seconds since the epoch): a stage runs from its ``Running stage '<name>':`` line to
    the next one, or to ``end``."""
    starts = [(t, m["stage"]) for t, line in lines if (m := RUNNING_STAGE.match(line))]
    ends = [t for t, _ in starts[1:]] + [end]
    return {stage: {"start": start, "seconds": round(stop - start, 1)} for (start, stage), stop in zip(starts, ends)}


def run_dvc_timed(command: Sequence[str], record: Path) -> int:
    """Run ``command`` (a ``dvc repro``), passing its output through line by line, and merge the
    wall time of each stage it ran into the JSON ``record`` (:data:`STAGE_TIMES`, atomically);
    the command's exit code."""
    from datetime import datetime, timezone

    from dipe.io import atomic_write_json

    lines = []
    with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          errors="replace", bufsize=1) as proc:
        assert proc.stdout is not None
        for line in proc.stdout:
            lines.append((time.time(), line))
            sys.stdout.write(line)
            sys.stdout.flush()
    times = stage_times(lines, time.time())
    if times:
        entries = _read_record(record)
        for stage, entry in times.items():
            started = datetime.fromtimestamp(entry["start"], timezone.utc).isoformat(timespec="seconds")
            entries[stage] = {"started": started, "seconds": entry["seconds"]}
        atomic_write_json(record, entries)
    return proc.returncode


class UsageError(ValueError):
    """An argument ``dipe repro`` cannot run with: reported before anything runs, never recorded."""


def main(args: argparse.Namespace) -> int:
    name = "study" if args.study else "default"
    started, clock, phases = time.time(), time.perf_counter(), {}
    try:
        code = _reproduce(args, PIPELINES[name], phases)
    except UsageError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2  # nothing ran: the record keeps the last run
    record_repro(REPRO_RECORD, name, started, time.perf_counter() - clock, phases, code)
    return code


def _timed(phases: dict[str, float], phase: str, step: Callable[[], Any]) -> Any:
    start = time.perf_counter()
    try:
        return step()
    finally:
        phases[phase] = time.perf_counter() - start


def _reproduce(args: argparse.Namespace, pipeline: Pipeline, phases: dict[str, float]) -> int:
    import torch

    from dipe.config import load_config

    options = [a for a in args.dvc_options if a != "--"]
    cfg = load_config("dipe")  # params.yaml's profile: the one dvc repro runs
    cores = usable_cores()
    jobs = args.jobs or default_jobs(len(cores), cfg.train.cpu_threads, torch.cuda.is_available())
    try:
        shares = lane_cores(cores, jobs)
    except ValueError as err:
        raise UsageError(f"--jobs {jobs}: {err}") from None

    print(f"repro: the trainings' inputs (dvc repro {' '.join(pipeline.inputs)})", flush=True)
    if _timed(phases, "inputs", lambda: run_dvc_timed(_dvc("repro", *options, *pipeline.inputs), STAGE_TIMES)):
        return 1
    listed = subprocess.run(_dvc("stage", "list", "--name-only", pipeline.file), capture_output=True, text=True)
    if listed.returncode:
        print(listed.stderr, file=sys.stderr)
        return 1
    all_lane_stages = lane_stages(listed.stdout.splitlines(), pipeline)
    if args.study:
        from dipe.config import load_params, study_runs

        trainings = train_stages(all_lane_stages, pipeline)
        evaluations = [s for s in all_lane_stages if s not in trainings]
        all_lane_stages = evaluations + study_training_order(trainings, study_runs(load_params()))
    upstream = dvc_upstream()
    start = time.perf_counter()
    forced = any(option in ("-f", "--force") for option in options)
    try:
        stale = set(all_lane_stages) if forced else dvc_stale(".", pipeline.file)
    except RuntimeError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    stages = stages_to_run(all_lane_stages, stale, upstream)
    print(f"repro: {len(stages)} of {len(all_lane_stages)} training and evaluation stages stale "
          + ("(--force)" if forced else f"(dvc status, {time.perf_counter() - start:.1f} s)"), flush=True)
    if stages:
        lanes = _timed(phases, "lanes", lambda: _run_stale_lanes(stages, stage_needs(stages, upstream), jobs,
                                                                 shares, options))
        if lanes.failed:
            for stage, log in lanes.failed.items():
                print(f"error: {stage} failed; the end of {log}:\n{_tail(log)}", file=sys.stderr)
            return 1
    print(f"repro: the rest (dvc repro {pipeline.file})", flush=True)
    rest = _timed(phases, "rest", lambda: run_dvc_timed(_dvc("repro", *options, pipeline.file), STAGE_TIMES))
    if rest:
        return 1
    # the machine that made results/ (only where they changed) and how they compare with git HEAD's
    print("repro: these results against the committed ones (python -m dipe compare)", flush=True)
    subprocess.run([sys.executable, "-m", "dipe", "compare", "--record-machine"])
    return 0


def _run_stale_lanes(stages: Sequence[str], needs: Mapping[str, Collection[str]], jobs: int,
                     shares: Sequence[Sequence[int]], options: Sequence[str]) -> LaneResult:
    """Run ``stages`` in the lanes with a progress bar; write what they did to ``LANES_RECORD``."""
    from tqdm import tqdm

    from dipe.io import atomic_write_json

    trainings = sum("train" in stage.split("@")[0] for stage in stages)
    print(f"repro: {trainings} training and {len(stages) - trainings} evaluation stages in {jobs} lane(s), "
          "cores " + " | ".join(",".join(map(str, s)) for s in shares) + f"; logs in {LOG_DIR}/", flush=True)
    bar = tqdm(total=len(stages), desc="training and evaluation stages", unit="stage")

    def on_done(stage: str, code: int, seconds: float) -> None:
        bar.update(1)
        state = "ok" if code == 0 else f"FAILED (exit {code})"
        bar.write(f"  {stage}: {state} in {seconds:.0f} s")

    lanes = run_lanes(stages, shares, _stage_runner(options, pin=jobs > 1), on_done, needs=needs)
    bar.close()
    atomic_write_json(LANES_RECORD, lanes.record())
    return lanes
