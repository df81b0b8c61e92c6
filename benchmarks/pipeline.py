"""The pipeline's wall time per stage, read from the last ``dvc repro`` (nothing is rerun).

``dvc.lock`` records no times, so they come from what the stages leave behind:

- the whole ``python -m dipe repro`` (world, shared start, trainings, evaluations, notebooks):
  ``runs/repro-logs/repro.json``, its wall seconds in all and per phase, per pipeline;
- notebook stages (every stage whose ``cmd`` in ``dvc.yaml`` writes a
  ``results/notebooks/*.ipynb``): papermill's times in the executed notebook
  (``metadata.papermill``: ``duration`` in seconds, ``start_time``, ``end_time``) where it still
  has them; the stages scrub them (``dipe.report.scrub``), and then they come from
  ``runs/repro-logs/stages.json``, where ``python -m dipe repro`` timed every stage that
  ``dvc repro`` ran outside its lanes (``duration``: DVC's checks of the stage included);
- training runs: ``seconds`` (and ``samples_per_second``, ``peak_memory_mb``) in each
  ``<paths.runs>/<profile>/<variant>/timing.json`` of the active profile (in ``done.json`` for runs
  older than that file), ``steps`` from its ``done.json``, and when that was written
  (its modification time). ``training_span_seconds``: from the earliest start (written minus
  ``seconds``) to the latest write; ``training_concurrency``: the runs' seconds over that span
  (about 2 when ``python -m dipe repro`` kept two lanes busy, 1 for ``dvc repro``; stage
  overheads between runs lower it).

- the stages ``python -m dipe repro`` ran in its lanes (trainings and evaluations):
  ``runs/repro-logs/lanes.json`` (start and seconds per stage, written when the lanes finish;
  a ``dipe repro`` that finds no lane stage stale runs no lane and leaves it as it was);
  ``evaluation_seconds``: the evaluations' seconds among them.

A stage whose times are in neither is listed with ``duration`` null (not run yet here).
``span_seconds``: from the earliest start to the latest end among the notebooks.
"""

from __future__ import annotations

import json
import re
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any, Mapping

import yaml

from benchmarks.common import REPO, Settings, table
from dipe.repro import LANES_RECORD, REPRO_RECORD, STAGE_TIMES

NAME = "pipeline"
NOTEBOOK = re.compile(r"results/notebooks/[\w.-]+\.ipynb")


def notebook_stages(dvc_yaml: Path) -> dict[str, str]:
    """stage name -> the executed notebook its command writes (the last ``.ipynb`` of the command
    under results/notebooks/)."""
    if not dvc_yaml.is_file():
        raise FileNotFoundError(f"{dvc_yaml}: no such file (the pipeline definition)")
    stages = (yaml.safe_load(dvc_yaml.read_text()) or {}).get("stages") or {}
    out = {}
    for name, stage in stages.items():
        body = stage.get("do", stage) if isinstance(stage, dict) else {}
        found = NOTEBOOK.findall(str(body.get("cmd", "")))
        if found:
            out[name] = found[-1]
    return out


def papermill_timing(path: Path) -> dict[str, Any]:
    """``{"duration", "start_time", "end_time"}`` of an executed notebook (papermill metadata)."""
    try:
        meta = json.loads(path.read_text())["metadata"]["papermill"]
    except (KeyError, json.JSONDecodeError) as err:
        raise ValueError(f"{path}: no papermill metadata ({err})") from None
    return {"duration": meta.get("duration"), "start_time": meta.get("start_time"),
            "end_time": meta.get("end_time"), "exception": meta.get("exception")}


def read_record(path: Path) -> dict[str, Any]:
    """A JSON record of ``runs/repro-logs`` ({} where there is none: not run here)."""
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not JSON ({err})") from None


def notebook_timing(root: Path, stage: str, notebook: str, timed: Mapping[str, Any]) -> dict[str, Any]:
    """The times of ``stage``, which writes ``notebook`` (relative to ``root``): papermill's, where
    the executed notebook still has them, else those ``python -m dipe repro`` took of the stage
    (``timed``: :data:`STAGE_TIMES`); ``duration`` None where neither has them."""
    path = root / notebook
    timing = papermill_timing(path) if path.is_file() else {"duration": None}
    if timing.get("duration") is None and stage in timed:
        seconds, started = timed[stage]["seconds"], timed[stage]["started"]
        ended = datetime.fromisoformat(started) + timedelta(seconds=seconds)
        timing = {**timing, "duration": seconds, "start_time": started, "end_time": ended.isoformat()}
    return timing


def training_runs(runs: Path) -> list[dict[str, Any]]:
    """Every finished run under ``runs`` (one ``<variant>/done.json`` each, with its
    ``timing.json`` where there is one), sorted by variant."""
    rows = []
    for done in sorted(runs.glob("*/done.json")):
        data = json.loads(done.read_text())
        timing_path = done.with_name("timing.json")
        timing = json.loads(timing_path.read_text()) if timing_path.is_file() else data
        rows.append({"variant": data.get("variant", done.parent.name), "seconds": timing.get("seconds"),
                     "steps": data.get("steps"), "samples_per_second": timing.get("samples_per_second"),
                     "peak_memory_mb": timing.get("peak_memory_mb"), "path": f"{done.parent.name}/{done.name}",
                     "written": done.stat().st_mtime})
    return rows


def training_span(runs: list[dict[str, Any]]) -> float | None:
    """Seconds from the earliest run's start (``written - seconds``) to the latest ``written``."""
    timed = [r for r in runs if r.get("seconds") is not None and r.get("written") is not None]
    if not timed:
        return None
    return max(r["written"] for r in timed) - min(r["written"] - r["seconds"] for r in timed)


def read_lane_record(record: Path) -> list[dict[str, Any]]:
    """The stages of the last ``python -m dipe repro``'s lanes (``runs/repro-logs/lanes.json``),
    in the order they started; [] where there is no such file (the lanes have not run here)."""
    return [{"stage": stage, **entry} for stage, entry in read_record(record).items()]


def collect(root: Path, runs: Path) -> dict[str, Any]:
    """The timings of the repository at ``root`` (its dvc.yaml and results/notebooks) and ``runs``."""
    timed = read_record(root / STAGE_TIMES)
    stages = [{"stage": name, "notebook": notebook, **notebook_timing(root, name, notebook, timed)}
              for name, notebook in notebook_stages(root / "dvc.yaml").items()]
    stamps = [(s["start_time"], s["end_time"]) for s in stages if s.get("start_time") and s.get("end_time")]
    span = None
    if stamps:
        start = min(datetime.fromisoformat(a) for a, _ in stamps)
        end = max(datetime.fromisoformat(b) for _, b in stamps)
        span = (end - start).total_seconds()
    trained = training_runs(runs)
    training_seconds = sum(r["seconds"] or 0.0 for r in trained)
    training = training_span(trained)
    lanes = read_lane_record(root / LANES_RECORD)
    evaluations = [s for s in lanes if s["stage"].startswith("eval_") and s.get("seconds") is not None]
    return {"repro": read_record(root / REPRO_RECORD), "stages": stages, "span_seconds": span, "lane_stages": lanes,
            "evaluations": len(evaluations), "evaluation_seconds": sum(s["seconds"] for s in evaluations),
            "notebook_seconds": sum(s["duration"] or 0.0 for s in stages),
            "training_runs": trained, "training_seconds": training_seconds,
            "training_span_seconds": training,
            "training_concurrency": training_seconds / training if training else None}


def run(settings: Settings) -> dict:
    from benchmarks.common import mini_config

    cfg = mini_config()
    runs = Path(cfg.paths.runs)
    runs = (runs if runs.is_absolute() else REPO / runs) / cfg.profile
    shown = runs.relative_to(REPO).as_posix() if runs.is_relative_to(REPO) else str(runs)  # no checkout path
    return {"profile": cfg.profile, "runs": shown, **collect(REPO, runs),
            "note": " ".join(__doc__.split("\n\n")[1].split())}


def report(result: dict) -> str:
    lines = []
    for pipeline, entry in (result.get("repro") or {}).items():
        for what, run in (("last", entry), ("last that trained:", entry.get("last_with_lanes"))):
            if run:
                phases = ", ".join(f"{k} {v:.0f} s" for k, v in run.get("phases", {}).items())
                lines.append(f"{what} `python -m dipe repro` ({pipeline} pipeline, started {run['started']}): "
                             f"{run['seconds']:.0f} s ({run['seconds'] / 60:.1f} min; {phases}), "
                             f"exit {run['returncode']}")
    rows = [[s["stage"], "not run" if s["duration"] is None else f"{s['duration']:.1f}",
             s.get("end_time") or ""] for s in result["stages"]]
    lines += [f"pipeline stages (profile {result['profile']}), from the executed notebooks",
              table(rows, ["stage", "seconds", "finished"])]
    if result["span_seconds"] is not None:
        lines.append(f"first start to last end: {result['span_seconds']:.0f} s")
    runs = result["training_runs"]
    if runs:
        lines.append(f"{len(runs)} training runs in {result['runs']}: {result['training_seconds']:.0f} s in all")
        if result.get("training_span_seconds"):
            lines.append(f"first training start to last end: {result['training_span_seconds']:.0f} s "
                         f"({result['training_concurrency']:.2f} runs at a time on average)")
        lines.append(table([[r["variant"], f"{r['seconds'] or 0:.0f}", r["steps"],
                             f"{r['samples_per_second'] or float('nan'):.1f}"] for r in runs],
                           ["variant", "seconds", "steps", "samples/s"]))
    if result.get("evaluations"):
        lines.append(f"{result['evaluations']} evaluation stages in the lanes of the last `dipe repro`: "
                     f"{result['evaluation_seconds']:.0f} s in all ({LANES_RECORD})")
    return "\n".join(lines)
