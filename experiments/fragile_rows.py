"""The rows that failed to train on one CPU or seed and not on another: each at several seeds under
two kernel settings (the pinned AVX2 kernels and the machine's own), with the pipeline's trainer.

A run learned when the tables' rule says so (``dipe.report.runs``: its final validation abs rel
at least 10 % below its value before training). Each run's first validation, its curve and the
check go to ``experiments/results/fragile_rows.json``; ``report`` prints the table per row,
setting and seed.

    python experiments/fragile_rows.py train --row monodepth2_s --seeds 0 1 2 3 4 --kernels avx2
    python experiments/fragile_rows.py train --row monodepth2_s --seeds 0 1 2 3 4 --kernels native
    python experiments/fragile_rows.py train --row monodepth2_s --seeds 0 --set train.initial_depth=null --tag nofix
    python experiments/fragile_rows.py report

Runs go to ``runs/fragile/<profile>/<row>_seed<N>[_<tag>]_<kernels>/`` (resumable); two at a time
on two cores (``--core``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Sequence

REPO = Path(__file__).resolve().parents[1]
RUNS = REPO / "runs" / "fragile"
OUT = REPO / "experiments" / "results" / "fragile_rows.json"


def run_name(row: str, seed: int, kernels: str, tag: str = "") -> str:
    return f"{row}_seed{seed}" + (f"_{tag}" if tag else "") + f"_{kernels}"


def train(row: str, seed: int, kernels: str, profile: str, overrides: Sequence[str], tag: str,
          core: int | None) -> int:
    """One run of ``row`` at ``seed`` under ``kernels`` (``avx2`` | ``native``)."""
    name = run_name(row, seed, kernels, tag)
    sets = [f"paths.runs={RUNS / name}", *overrides]
    command = [sys.executable, "-m", "dipe", "train", "--profile", profile, "--variant",
               f"{row}_seed{seed}", "--restart-if-changed", *[x for s in sets for x in ("--set", s)]]
    if core is not None:
        command = ["taskset", "-c", str(core), *command]
    env = {**os.environ, "DIPE_KERNELS": kernels}
    for key in ("ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "MKL_CBWR", "NPY_DISABLE_CPU_FEATURES",
                "OPENCV_CPU_DISABLE"):
        env.pop(key, None)  # the child pins (or not) by DIPE_KERNELS alone
    return subprocess.run(command, cwd=REPO, env=env).returncode


def collect(profile: str = "mini") -> dict:
    """Every run under :data:`RUNS`: its check, first and last validation abs rel, curve."""
    sys.path.insert(0, str(REPO))
    from dipe.report.curves import load_curve
    from dipe.report.runs import check_run

    out = {}
    for folder in sorted(RUNS.glob("*")):
        run_dirs = list(folder.glob(f"{profile}/*"))
        if not run_dirs:
            continue
        run_dir = run_dirs[0]
        check = check_run(folder.name, run_dir)
        curve = load_curve(run_dir, "val/abs_rel") or []
        timing = run_dir / "timing.json"
        out[folder.name] = {"status": check.status, "initial": check.initial, "final": check.final,
                            "curve": curve,
                            "seconds": json.loads(timing.read_text()).get("seconds") if timing.is_file() else None}
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("train")
    run.add_argument("--row", required=True)
    run.add_argument("--seeds", type=int, nargs="+", default=[0])
    run.add_argument("--kernels", choices=("avx2", "native"), default="avx2")
    run.add_argument("--profile", default="mini")
    run.add_argument("--set", dest="overrides", action="append", default=[])
    run.add_argument("--tag", default="")
    run.add_argument("--core", type=int, default=None)
    rep = sub.add_parser("report")
    rep.add_argument("--profile", default="mini")
    args = parser.parse_args(argv)
    if args.command == "train":
        codes = [train(args.row, seed, args.kernels, args.profile, args.overrides, args.tag, args.core)
                 for seed in args.seeds]
        return max(codes)
    runs = collect(args.profile)
    OUT.write_text(json.dumps(runs, indent=1) + "\n")
    for name, entry in runs.items():
        initial, final = entry["initial"], entry["final"]
        print(f"{name:45s} {entry['status']:11s} " + (f"{initial:.3f}" if initial is not None else "—")
              + " -> " + (f"{final:.3f}" if final is not None else "—")
              + (f"  ({entry['seconds']:.0f} s)" if entry.get("seconds") else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
