"""Whether each training learned: a check of a run's ``done.json`` that the tables flag.

The rule (stated in every table that shows a checked row): a run **failed** when its validation
abs rel at the end of training is not at least :data:`MIN_GAIN` (a tenth) below its value before
training (step 0), or is not a finite number. Both values are the trainer's own, written to
``runs/<profile>/<variant>/done.json`` (``initial_val``, ``final_val``); the evaluated checkpoint
is the last one, so the final validation value is that of the weights in the tables. A run without
``done.json`` here (``runs/`` is not in git), or whose validation has no abs rel (the odometry
rows validate on the loss), is "not checked".
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

__all__ = ["MIN_GAIN", "LEARNED", "FAILED", "NOT_CHECKED", "RunCheck", "check_done", "check_run",
           "check_runs", "rule_text", "check_notes"]

MIN_GAIN = 0.10
LEARNED, FAILED, NOT_CHECKED = "learned", "failed", "not checked"


@dataclass(frozen=True)
class RunCheck:
    """``status`` LEARNED | FAILED | NOT_CHECKED, the validation abs rel before (``initial``) and
    after (``final``) training where known, and ``reason`` (why not checked)."""

    variant: str
    status: str
    initial: float | None = None
    final: float | None = None
    reason: str = ""

    @property
    def failed(self) -> bool:
        return self.status == FAILED


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value)


def check_done(variant: str, done: Mapping[str, Any] | None, metric: str = "abs_rel") -> RunCheck:
    """The check of one run from its parsed ``done.json`` (None: no such file)."""
    if done is None:
        return RunCheck(variant, NOT_CHECKED, reason="no done.json here")
    initial = _number((done.get("initial_val") or {}).get(metric))
    final_raw = (done.get("final_val") or {}).get(metric)
    final = _number(final_raw)
    if initial is None or (final is None and final_raw is None):
        return RunCheck(variant, NOT_CHECKED, initial, final, reason=f"no validation {metric}")
    if final is None or not math.isfinite(final) or final > (1.0 - MIN_GAIN) * initial:
        return RunCheck(variant, FAILED, initial, final)
    return RunCheck(variant, LEARNED, initial, final)


def check_run(variant: str, run_dir: str | Path) -> RunCheck:
    """The check of the run in ``run_dir`` (its ``done.json``)."""
    path = Path(run_dir) / "done.json"
    if not path.is_file():
        return check_done(variant, None)
    try:
        done = json.loads(path.read_text())
    except (OSError, ValueError) as err:
        return RunCheck(variant, NOT_CHECKED, reason=f"done.json unreadable ({err})")
    return check_done(variant, done if isinstance(done, Mapping) else None)


def check_runs(run_dirs: Mapping[str, str | Path]) -> dict[str, RunCheck]:
    """variant -> its check, for every ``variant -> run folder``."""
    return {variant: check_run(variant, folder) for variant, folder in run_dirs.items()}


def rule_text() -> str:
    return (f"a run failed when its validation abs rel at the end of training is not at least "
            f"{MIN_GAIN * 100:.0f} % below its value before training "
            "(`runs/<profile>/<variant>/done.json`: `initial_val`, `final_val`)")


def check_notes(variants: Iterable[str], checks: Mapping[str, RunCheck] | None) -> list[str]:
    """The table notes on the runs of ``variants`` (None: no check was asked for, no note):
    one line per failed run, then what was checked."""
    if checks is None:
        return []
    shown = [checks[v] for v in dict.fromkeys(variants) if v in checks]
    if not shown:
        return []
    notes = [f"⚠ `{c.variant}` failed to train: validation abs rel {c.initial:.3f} before "
             f"training, {c.final:.3f} at the end." if c.final is not None and math.isfinite(c.final)
             else f"⚠ `{c.variant}` failed to train: validation abs rel {c.initial:.3f} before "
                  "training, not a number at the end."
             for c in shown if c.failed]
    learned = [c.variant for c in shown if c.status == LEARNED]
    failed = [c.variant for c in shown if c.failed]
    unchecked = [c for c in shown if c.status == NOT_CHECKED]
    parts = []
    if learned or failed:
        parts.append(f"{len(learned)} of {len(learned) + len(failed)} checked runs learned")
    if unchecked:
        reasons = sorted({c.reason for c in unchecked})
        parts.append(f"not checked: {len(unchecked)} run{'s' if len(unchecked) > 1 else ''} "
                     f"({'; '.join(reasons)})")
    notes.append(f"Training check ({rule_text()}): " + ", ".join(parts) + ".")
    return notes
