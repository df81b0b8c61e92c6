"""``python -m dipe repro``: ``dvc repro`` with the training stages run side by side.

DVC runs one stage at a time. A ``mini`` training step (192x64, batch 8) does not keep two cores
busy: one training on two threads gave 7.3 samples/s, two trainings on one core each 4.7 samples/s
apiece, 9.4 together (README, "Performance"). So on a machine with cores to spare this

1. reproduces what every training depends on (``dvc repro pretrain``: the data, the shared start);
2. runs the ``train@<variant>`` stages in ``jobs`` lanes, each lane pinned to its own share of the
   cores and taking the next stage when it finishes one; each stage is ``dvc --wait-for-lock
   repro --single-item train@<variant>``, DVC's documented way to run independent stages in parallel (a stage
   releases the repository lock while its command runs and takes it back to write ``dvc.lock``;
   ``--single-item``: a lane neither checks nor locks the stages upstream, reproduced in step 1,
   whose outputs another lane's DVC holds locked while its stage runs);
3. runs ``dvc repro`` for the rest (evaluation, reports, notebooks).

It is the pipeline ``dvc repro`` runs, with the same stages, commands and ``dvc.lock``; a stage
whose inputs did not change is skipped, as ``dvc repro`` would. The numbers do not depend on the
number of lanes where ``train.cpu_threads`` fixes each training's thread count (``mini``: 1).
Each stage's output goes to ``runs/repro-logs/<stage>.log``.
"""

from __future__ import annotations

import argparse
import os
import queue
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

__all__ = ["lane_cores", "default_jobs", "train_stages", "run_lanes", "LaneResult"]

LOG_DIR = Path("runs") / "repro-logs"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--jobs", type=int, default=None,
                        help="training stages at once (default: the usable cores divided by "
                             "train.cpu_threads; 1 when that is unset or a GPU is present)")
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


def train_stages(stage_names: Sequence[str]) -> list[str]:
    """The ``train@<variant>`` stages among ``dvc stage list --name-only``'s lines, in order."""
    return [name.strip() for name in stage_names if name.strip().startswith("train@")]


@dataclass
class LaneResult:
    """What the lanes did: ``seconds`` per stage run, the ``failed`` stages (with their logs)."""

    seconds: dict[str, float] = field(default_factory=dict)
    failed: dict[str, Path] = field(default_factory=dict)


def run_lanes(stages: Sequence[str], shares: Sequence[Sequence[int]],
              run_stage: Callable[[str, Sequence[int]], int],
              on_done: Callable[[str, int, float], None] = lambda *_: None) -> LaneResult:
    """Run ``run_stage(stage, cores) -> exit code`` for every stage, one lane per share of cores,
    each lane taking the next stage from a shared queue. After a failure no lane starts a new
    stage (those running finish), as ``dvc repro`` stops at its first failing stage."""
    pending: "queue.Queue[str]" = queue.Queue()
    for stage in stages:
        pending.put(stage)
    result, lock, stop = LaneResult(), threading.Lock(), threading.Event()

    def lane(cores: Sequence[int]) -> None:
        while not stop.is_set():
            try:
                stage = pending.get_nowait()
            except queue.Empty:
                return
            start = time.perf_counter()
            code = run_stage(stage, cores)
            seconds = time.perf_counter() - start
            with lock:
                result.seconds[stage] = seconds
                if code != 0:
                    result.failed[stage] = LOG_DIR / f"{stage}.log"
                    stop.set()
                on_done(stage, code, seconds)

    threads = [threading.Thread(target=lane, args=(list(c),), daemon=True) for c in shares]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return result


def _dvc(*args: str) -> list[str]:
    return [sys.executable, "-m", "dvc", *args]


def _pin(cores: Sequence[int]) -> Callable[[], None] | None:
    if not hasattr(os, "sched_setaffinity"):
        return None
    return lambda: os.sched_setaffinity(0, set(cores))


def _stage_runner(dvc_options: Sequence[str], pin: bool) -> Callable[[str, Sequence[int]], int]:
    LOG_DIR.mkdir(parents=True, exist_ok=True)

    def run_stage(stage: str, cores: Sequence[int]) -> int:
        log = LOG_DIR / f"{stage}.log"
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


def main(args: argparse.Namespace) -> int:
    import torch
    from tqdm import tqdm

    from dipe.config import load_config

    options = [a for a in args.dvc_options if a != "--"]
    cfg = load_config("dipe")  # params.yaml's profile: the one dvc repro runs
    cores = usable_cores()
    jobs = args.jobs or default_jobs(len(cores), cfg.train.cpu_threads, torch.cuda.is_available())
    try:
        shares = lane_cores(cores, jobs)
    except ValueError as err:
        print(f"error: --jobs {jobs}: {err}", file=sys.stderr)
        return 2

    print("repro: the trainings' inputs (dvc repro pretrain)", flush=True)
    if subprocess.run(_dvc("repro", *options, "pretrain")).returncode:
        return 1
    listed = subprocess.run(_dvc("stage", "list", "--name-only"), capture_output=True, text=True)
    if listed.returncode:
        print(listed.stderr, file=sys.stderr)
        return 1
    stages = train_stages(listed.stdout.splitlines())
    print(f"repro: {len(stages)} training stages in {jobs} lane(s), cores "
          + " | ".join(",".join(map(str, s)) for s in shares) + f"; logs in {LOG_DIR}/", flush=True)
    bar = tqdm(total=len(stages), desc="training stages", unit="stage")

    def on_done(stage: str, code: int, seconds: float) -> None:
        bar.update(1)
        state = "ok" if code == 0 else f"FAILED (exit {code})"
        bar.write(f"  {stage}: {state} in {seconds:.0f} s")

    lanes = run_lanes(stages, shares, _stage_runner(options, pin=jobs > 1), on_done)
    bar.close()
    if lanes.failed:
        for stage, log in lanes.failed.items():
            print(f"error: {stage} failed; the end of {log}:\n{_tail(log)}", file=sys.stderr)
        return 1
    print("repro: the rest (dvc repro)", flush=True)
    return 1 if subprocess.run(_dvc("repro", *options)).returncode else 0
