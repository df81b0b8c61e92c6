"""dipe's benchmarks: ``python -m benchmarks [NAME ...] [--quick] [--out DIR] [--device cpu|cuda]``.

Each NAME writes ``<out>/<NAME>.json`` (atomically; default ``results/benchmarks/``) and prints a
short table. Without a NAME: the default set ``step loader checkpoint synth eval pipeline efficiency``;
``objective``, ``options``, ``train`` and ``inference`` (eager / TorchScript / ONNX frames per
second) run when named (minutes of CPU each), and ``video_cache`` (training's cache of a video's
frames: JPEG vs PNG, seconds).
``--quick``: smallest sizes and 2 repeats, to check that a benchmark runs (figures meaningless).

    ./run.sh python -m benchmarks                    # the default set
    ./run.sh python -m benchmarks efficiency         # the paper's efficiency claim only
    ./run.sh python -m benchmarks --quick pipeline   # seconds
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import time
from pathlib import Path

from benchmarks.common import REPO, Settings, write_result

MODULES = {"step": "step", "objective": "objective", "efficiency": "efficiency", "loader": "loader",
           "checkpoint": "checkpoint", "synth": "synth", "eval": "evaluation", "pipeline": "pipeline",
           "options": "options", "train": "train",
           "inference": "inference", "video_cache": "video_cache"}
DEFAULT = ["step", "loader", "checkpoint", "synth", "eval", "pipeline", "efficiency"]


def parse(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", metavar="NAME",
                        help=f"benchmarks to run ({', '.join(MODULES)}); default: {' '.join(DEFAULT)}")
    parser.add_argument("--quick", action="store_true", help="tiny sizes, 2 repeats (a smoke check)")
    parser.add_argument("--out", default=str(REPO / "results" / "benchmarks"), help="output folder")
    parser.add_argument("--device", default="cpu", help="cpu or cuda[:N] (step, objective, efficiency)")
    parser.add_argument("--profile", default="mini",
                        help="the params.yaml profile whose synthetic world `step` reads (default mini)")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats per figure (median)")
    parser.add_argument("--threads", type=int, default=1,
                        help="torch CPU threads (default 1: the tables then show CPU time, robust to "
                             "other load on a shared machine; 0 = torch's default, wall time)")
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in MODULES]
    if unknown:
        parser.error(f"unknown benchmark {', '.join(map(repr, unknown))}; expected one of {', '.join(MODULES)}")
    if args.threads < 0:
        parser.error(f"--threads {args.threads}: 0 (torch's default) or more")
    if args.repeats < 1:
        parser.error(f"--repeats {args.repeats}: need at least 1")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    if args.device.startswith("cuda"):
        import torch

        if not torch.cuda.is_available():
            print(f"--device {args.device}: no CUDA device here", file=sys.stderr)
            return 2
    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    settings = Settings(out=Path(args.out), quick=args.quick, device=args.device, repeats=args.repeats,
                        threads=args.threads, profile=args.profile)
    for name in args.names or DEFAULT:
        module = importlib.import_module(f"benchmarks.{MODULES[name]}")
        before = os.getloadavg()
        start = time.perf_counter()
        result = module.run(settings)
        result["seconds"] = time.perf_counter() - start
        path = write_result(settings.out, name, result, device=settings.device, loadavg_before=before)
        print(f"\n== {name} ({result['seconds']:.0f} s; load average {before[0]:.1f} before, "
              f"{os.getloadavg()[0]:.1f} after, {os.cpu_count()} CPUs) -> {path}")
        print(module.report(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
