"""A whole training run through ``dipe.train.train`` (run when named: minutes of CPU).

Trains the ``mini`` profile's DiPE from scratch into a temporary runs folder (``--quick``: the
``smoke`` profile) and records samples per second (training steps only: validation and checkpoints
excluded) over the run and as the median of its logging windows (robust to bursts of other load),
peak memory (peak resident set on the CPU, peak allocated CUDA memory on a GPU), the wall time, and
the validation abs rel at step 0 and at the end. Needs the profile's world
(``python -m dipe synth --profile mini``).
"""

from __future__ import annotations

import math
import statistics
import tempfile
import time
from pathlib import Path

from benchmarks.common import Settings, mini_config

NAME = "train"


def _curve(path: Path) -> list[tuple[int, float]]:
    rows = path.read_text().splitlines()[1:]
    return [(int(r.split("\t")[0]), float(r.split("\t")[1])) for r in rows]


def run(settings: Settings) -> dict:
    from dipe.io import read_json
    from dipe.train import run_paths, train

    profile = "smoke" if settings.quick else "mini"
    with tempfile.TemporaryDirectory(prefix="bench_train_") as tmp:
        cfg = mini_config(f"paths.runs={Path(tmp) / 'runs'}", profile=profile)
        start = time.perf_counter()
        result = train(cfg, restart=True)
        wall = time.perf_counter() - start
        curves = Path(result.run_dir) / "dvclive" / "plots" / "metrics"
        timing = read_json(run_paths(result.run_dir)["timing"])  # not a curve: machine-dependent
        windows = [w["samples_per_second"] for w in timing["windows"]]
        val_curve = _curve(curves / "val" / "abs_rel.tsv")
    return {"profile": profile, "variant": cfg.variant, "size": f"{cfg.train.width}x{cfg.train.height}",
            "batch": cfg.batch_size, "steps": result.steps, "wall_seconds": wall,
            "samples_per_second": result.samples_per_second,
            "samples_per_second_window_median": statistics.median(windows),
            "peak_memory_mb": result.peak_memory_mb,
            "val_abs_rel_start": result.initial_val.get("abs_rel", math.nan),
            "val_abs_rel_end": result.final_val.get("abs_rel", math.nan), "val_abs_rel_curve": val_curve}


def report(result: dict) -> str:
    return (f"{result['profile']}/{result['variant']} {result['size']} batch {result['batch']}: "
            f"{result['steps']} steps in {result['wall_seconds']:.0f} s, {result['samples_per_second']:.2f} "
            f"samples/s (window median {result['samples_per_second_window_median']:.2f}), peak "
            f"{result['peak_memory_mb']:.0f} MiB, val abs rel {result['val_abs_rel_start']:.4f} -> "
            f"{result['val_abs_rel_end']:.4f}")
