"""bf16 against fp32 before anyone relies on it: DiPE and DiPE w/o outlier masking at the study's
length (profile ``study``), trained in bf16 autocast with channels-last (``train.precision: bf16``,
``train.channels_last: true``) on the machine's native kernels (``DIPE_KERNELS=native``: bf16 is
native only there), paired by seed with the study's fp32 runs (the same initial weights and data
order; ``results/study/metrics``).

Per row and seed the difference bf16 − fp32 in test abs rel (Eigen, and per motion pattern) and in
|bias|, their mean and 95 % t interval over the seeds; and DiPE − ablation under bf16 beside the
same contrast under fp32 (does the precision change the study's answer?). The fp32 runs use the
pipelines' pinned AVX2 kernels, so each bf16 − fp32 difference also holds a change of kernels: a
seed's worth of noise, which is the yardstick the verdicts are read against.

    python experiments/precision_validation.py train --row dipe --seed 0     # resumable; ~30 min of a core
    python experiments/precision_validation.py evaluate --row dipe --seed 0
    python experiments/precision_validation.py report   # experiments/results/precision/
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
RUNS = REPO / "runs" / "precision"
RESULTS = REPO / "experiments" / "results" / "precision"
STUDY = REPO / "results" / "study"
ROWS = ("baseline2_weighted", "dipe")
OVERRIDES = ("train.precision=bf16", "train.channels_last=true", f"paths.runs={RUNS}")


def _dipe(command: str, row: str, seed: int, *args: str, overrides: Sequence[str] = OVERRIDES) -> int:
    env = {k: v for k, v in os.environ.items() if k not in (
        "ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "MKL_CBWR", "NPY_DISABLE_CPU_FEATURES", "OPENCV_CPU_DISABLE")}
    env["DIPE_KERNELS"] = "native"
    return subprocess.run([sys.executable, "-m", "dipe", command, "--profile", "study", "--variant",
                           f"{row}_seed{seed}", *args, *[x for o in overrides for x in ("--set", o)]],
                          cwd=REPO, env=env).returncode


def train(row: str, seed: int) -> int:
    return _dipe("train", row, seed, "--restart-if-changed")


def evaluate(row: str, seed: int) -> int:
    results = f"paths.results={RESULTS.relative_to(REPO).as_posix()}"
    return _dipe("evaluate", row, seed, "--protocol", "eigen", "regions", "--quiet", overrides=(*OVERRIDES, results))


def report() -> dict:
    sys.path.insert(0, str(REPO))
    from dipe.io import atomic_write_json, atomic_write_text
    from dipe.report.study import (MEASURES, STUDY_REGIONS, load_study, paired_differences, region_value,
                                   t_interval, verdict)

    runs = [f"{row}_seed{seed}" for row in ROWS for seed in range(10)]
    bf16 = {run: e for run, e in load_study(RESULTS, runs).items() if e["eigen"] and e["regions"]}
    fp32 = {run: e for run, e in load_study(STUDY, runs).items() if e["eigen"] and e["regions"]}
    seeds = sorted({int(r.rsplit("_seed", 1)[1]) for r in bf16} & {int(r.rsplit("_seed", 1)[1]) for r in fp32})
    lines = ["| Row | Region | Measure | bf16 − fp32: mean [95 %] | seeds | verdict |", "|---|---|---|---|---|---|"]
    out: dict = {"seeds": seeds, "precision": {}, "contrast": {}}
    for row in ROWS:
        out["precision"][row] = {}
        for region in STUDY_REGIONS:
            for measure in MEASURES:
                diffs = []
                for seed in seeds:
                    run = f"{row}_seed{seed}"
                    if run not in bf16 or run not in fp32:
                        continue
                    a = region_value(bf16[run]["eigen"], bf16[run]["regions"], region, measure)
                    b = region_value(fp32[run]["eigen"], fp32[run]["regions"], region, measure)
                    if a is not None and b is not None:
                        diffs.append(a - b if measure == "abs_rel" else abs(a) - abs(b))
                interval = t_interval(diffs)
                entry = {"n": len(diffs), "differences": diffs,
                         "mean": sum(diffs) / len(diffs) if diffs else None,
                         "low": interval[1] if interval else None, "high": interval[2] if interval else None}
                out["precision"][row].setdefault(region, {})[measure] = entry
                name = "abs rel" if measure == "abs_rel" else "|bias|"
                cell = ("—" if entry["mean"] is None else f"{entry['mean']:+.3f}"
                        + ("" if entry["low"] is None else f" [{entry['low']:+.3f}, {entry['high']:+.3f}]"))
                sign = verdict({**entry, "low": entry["low"], "high": entry["high"]})
                sign = {"better": "bf16 lower", "worse": "bf16 higher"}.get(sign, sign)
                lines.append(f"| {row} | {region} | {name} | {cell} | {entry['n']} | {sign} |")
    contrast = ["", "| Region | Measure | DiPE − ablation, fp32 | DiPE − ablation, bf16 | same verdict |",
                "|---|---|---|---|---|"]
    under = {"fp32": paired_differences(fp32, "dipe", "baseline2_weighted", seeds),
             "bf16": paired_differences(bf16, "dipe", "baseline2_weighted", seeds)}
    for region in STUDY_REGIONS:
        for measure in MEASURES:
            cells = []
            for precision in ("fp32", "bf16"):
                e = under[precision][region][measure]
                cells.append("—" if e["mean"] is None else f"{e['mean']:+.3f}"
                             + ("" if e["low"] is None else f" [{e['low']:+.3f}, {e['high']:+.3f}]")
                             + f" ({verdict(e)})")
            same = verdict(under["fp32"][region][measure]) == verdict(under["bf16"][region][measure])
            out["contrast"].setdefault(region, {})[measure] = {p: under[p][region][measure] for p in under}
            name = "abs rel" if measure == "abs_rel" else "|bias|"
            contrast.append(f"| {region} | {name} | {cells[0]} | {cells[1]} | {'yes' if same else '**no**'} |")
    text = (f"# bf16 (autocast, channels-last, native kernels) against fp32 (pinned AVX2), paired over seeds "
            f"{', '.join(map(str, seeds)) or '—'}\n\n" + "\n".join(lines) + "\n" + "\n".join(contrast) + "\n")
    atomic_write_text(RESULTS / "precision_validation.md", text)
    atomic_write_json(RESULTS / "precision_validation.json", out)
    print(text)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name in ("train", "evaluate"):
        p = sub.add_parser(name)
        p.add_argument("--row", choices=ROWS, required=True)
        p.add_argument("--seed", type=int, default=0)
    sub.add_parser("report")
    args = parser.parse_args(argv)
    if args.command == "train":
        return train(args.row, args.seed)
    if args.command == "evaluate":
        return evaluate(args.row, args.seed)
    report()
    return 0


if __name__ == "__main__":
    sys.exit(main())
