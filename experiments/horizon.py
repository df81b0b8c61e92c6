"""The learning horizon: when does a row stop seeing through the moving vehicles?

Trains four rows (the DORN-style depth-supervised row, Monodepth2-M, DiPE w/o outlier masking,
DiPE; seed 0) to 16x the default length, 2,304 steps of batch 4, validating every 144 steps on 240
validation samples (one epoch of 144 steps, the rate x0.2 after epoch 11), on a profile's world
and shared start (``--profile``, default ``mini``), with the pipeline's own trainer. The trainer logs, per motion pattern of the validation
drives, abs rel and the bias (median log ratio, + = too far) against the world's exact depth
(``val/<pattern>/abs_rel``, ``val/<pattern>/bias``). The report gives each row's first validation
step at which it has learned the vehicles (|bias| <= 0.10 on similarly and dissimilarly moving
ones and dynamic abs rel <= 0.30), or that it has not by the last one, and draws the curves.

    python experiments/horizon.py train --row dipe          # one row, resumable (40 to 45 min of a core)
    python experiments/horizon.py train --row dipe --seed 1 # another seed (paired with the ablation's)
    python experiments/horizon.py evaluate --row dipe       # its test metrics (Eigen and per motion pattern)
    python experiments/horizon.py report                    # experiments/results/horizon_mini.json, horizon_mini/tables/, figures/
    python experiments/horizon.py --profile traffic_dense train --row dipe   # on another world

Run two rows at a time on two cores (``taskset -c 0`` / ``-c 1``). The runs go to
``runs/horizon/<profile>/<row>_seed<N>/`` and resume bit for bit after an interruption; their test
metrics to ``experiments/results/horizon_<profile>/metrics/``. (``experiments/results/horizon/``,
``horizon.json`` and ``figures/horizon*.png`` hold the measurement on the earlier, dense world, at
40 validation samples: experiments/README.md, items 19 and 21.) A seed's two rows share initial weights and
data order (as in the study), so DiPE against its ablation at this length is paired by seed. The
report's curves and learned steps are seed 0's; its tables are the test metrics of every evaluated
run (``horizon/tables/horizon_table_4.md``: mean ± std over seeds, the study's Table IV) and DiPE −
DiPE w/o outlier masking per seed with a 95 % interval (``horizon/tables/horizon_paired.md``, beside
the study's 576-step differences where ``results/study`` has them).
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path
from typing import Mapping, Sequence

REPO = Path(__file__).resolve().parents[1]
RUNS = REPO / "runs" / "horizon"
ROWS = ("dorn", "monodepth2_m", "baseline2_weighted", "dipe")
OVERRIDES = ("train.epochs=16", "train.steps_per_epoch=144", "train.lr_milestones=[11]",
             "train.val_max_samples=240", f"paths.runs={RUNS}")
PROFILE = "mini"  # the world and shared start (main's --profile)
BIAS_LIMIT = 0.10
DYNAMIC_ABS_REL_LIMIT = 0.30
CURVES = ("dynamic/abs_rel", "similar/bias", "dissimilar/bias", "background/abs_rel", "abs_rel")


def results_dir(profile: str | None = None) -> Path:
    """Where the horizon's test metrics and tables of ``profile``'s world go."""
    return REPO / "experiments" / "results" / f"horizon_{profile or PROFILE}"
STUDY_PAIRED = REPO / "results" / "study" / "metrics" / "paired.json"
METHOD, ABLATION = "dipe", "baseline2_weighted"


def run_folder(row: str, seed: int = 0) -> Path:
    return RUNS / PROFILE / f"{row}_seed{seed}"


def read_curve(path: Path) -> list[tuple[int, float]]:
    """A dvclive ``.tsv`` (``step<TAB>value``) as [(step, value)]."""
    with open(path) as handle:
        reader = csv.reader(handle, delimiter="\t")
        next(reader)
        return [(int(step), float(value)) for step, value in reader]


def read_curves(folder: Path) -> dict[str, list[tuple[int, float]]]:
    """A run's validation curves of :data:`CURVES` that exist."""
    base = folder / "dvclive" / "plots" / "metrics" / "val"
    return {name: read_curve(base / f"{name}.tsv") for name in CURVES if (base / f"{name}.tsv").is_file()}


def learned_step(curves: Mapping[str, Sequence[tuple[int, float]]], bias_limit: float = BIAS_LIMIT,
                 dynamic_limit: float = DYNAMIC_ABS_REL_LIMIT) -> int | None:
    """The first validation step at which |similar bias| and |dissimilar bias| are at most
    ``bias_limit`` and dynamic abs rel at most ``dynamic_limit`` (None: at no step)."""
    needed = ("similar/bias", "dissimilar/bias", "dynamic/abs_rel")
    if not all(name in curves for name in needed):
        return None
    by_step = [dict(curves[name]) for name in needed]
    for step in sorted(set.intersection(*(set(c) for c in by_step))):
        similar, dissimilar, dynamic = (c[step] for c in by_step)
        if abs(similar) <= bias_limit and abs(dissimilar) <= bias_limit and dynamic <= dynamic_limit:
            return step
    return None


def _dipe(command: str, row: str, seed: int, *args: str, overrides: Sequence[str] = OVERRIDES) -> int:
    """``python -m dipe <command>`` for the run ``<row>_seed<seed>`` at the horizon's length."""
    return subprocess.run([sys.executable, "-m", "dipe", command, "--profile", PROFILE, "--variant",
                           f"{row}_seed{seed}", *args, *[x for o in overrides for x in ("--set", o)]],
                          cwd=REPO).returncode


def train(row: str, seed: int = 0) -> int:
    return _dipe("train", row, seed)


def evaluate(row: str, seed: int = 0) -> int:
    """The run's Eigen and per-motion-pattern test metrics, into :func:`results_dir`."""
    results = f"paths.results={results_dir().relative_to(REPO).as_posix()}"
    return _dipe("evaluate", row, seed, "--protocol", "eigen", "regions", "--quiet",
                 overrides=(*OVERRIDES, results))


def evaluated_seeds(results: Path, row: str) -> list[int]:
    """The seeds of ``row`` with both an Eigen and a region evaluation under ``results/metrics``."""
    seeds = []
    for path in sorted((results / "metrics" / "eigen").glob(f"{row}_seed*.json")):
        seed = path.stem[len(row) + len("_seed"):]
        if seed.isdigit() and (results / "metrics" / "regions" / path.name).is_file():
            seeds.append(int(seed))
    return sorted(seeds)


def paired_beside_study(paired: Mapping[str, Mapping[str, Mapping]], study: Mapping | None,
                        steps: int) -> str:
    """The horizon's paired differences (mean, interval, better in, verdict) beside the study's at
    576 steps (mean, interval), one line per region and measure."""
    from dipe.report.study import verdict

    def cell(e: Mapping | None) -> tuple[str, str]:
        if not e or e.get("mean") is None:
            return "—", "—"
        interval = "—" if e.get("low") is None else f"[{e['low']:+.3f}, {e['high']:+.3f}]"
        return f"{e['mean']:+.3f}", interval

    lines = [f"| Region | Measure | study, 576 steps: mean | its 95 % interval | {steps} steps: mean | "
             "its 95 % interval | better in | verdict |", "|---|---|---|---|---|---|---|---|"]
    for region, measures in paired.items():
        for measure, entry in measures.items():
            name = "abs rel" if measure == "abs_rel" else "|bias|"
            before = cell((study or {}).get(region, {}).get(measure))
            now = cell(entry)
            lines.append(f"| {region} | {name} | {before[0]} | {before[1]} | {now[0]} | {now[1]} | "
                         f"{entry['better']} of {entry['n']} | {verdict(entry)} |")
    return "\n".join(lines) + "\n"


def tables(results: Path, steps: int, figures: Path) -> dict:
    """The evaluated runs' Table IV (mean ± std over seeds), the paired differences of
    :data:`METHOD` − :data:`ABLATION` over their common seeds (markdown, CSV, a figure), and the
    summary's ``paired`` entry."""
    from dipe.io import atomic_write_text
    from dipe.report.study import (load_study, paired_csv, paired_differences, paired_figure,
                                   rows_csv, rows_markdown, study_rows)

    groups = {row: [f"{row}_seed{seed}" for seed in evaluated_seeds(results, row)] for row in ROWS}
    groups = {row: runs for row, runs in groups.items() if runs}
    evaluations = load_study(results, [run for runs in groups.values() for run in runs])
    rows = study_rows(evaluations, groups)
    seeds_of = {row: {int(run.rsplit("_seed", 1)[1]) for run in runs} for row, runs in groups.items()}
    seeds = sorted(seeds_of.get(METHOD, set()) & seeds_of.get(ABLATION, set()))
    paired = paired_differences(evaluations, METHOD, ABLATION, seeds)
    study = json.loads(STUDY_PAIRED.read_text()) if STUDY_PAIRED.is_file() else None
    folder = results / "tables"
    atomic_write_text(folder / "horizon_table_4.md", rows_markdown(rows))
    atomic_write_text(folder / "horizon_table_4.csv", rows_csv(rows))
    atomic_write_text(folder / "horizon_paired.md", paired_beside_study(paired, study, steps))
    atomic_write_text(folder / "horizon_paired.csv", paired_csv(paired))
    if seeds:
        import matplotlib

        matplotlib.use("Agg")
        fig = paired_figure(paired, "DiPE", "DiPE w/o Ol. m.")
        figures.mkdir(parents=True, exist_ok=True)
        fig.savefig(figures / f"horizon_{PROFILE}_paired.png", dpi=120)
    return {"seeds": seeds, "runs": {row: len(runs) for row, runs in groups.items()},
            "paired": {region: {measure: {k: e[k] for k in ("mean", "low", "high", "n", "better")}
                                for measure, e in measures.items()} for region, measures in paired.items()}}


def report(out: Path, figure: Path) -> dict:
    overrides = [o.replace(str(RUNS), RUNS.relative_to(REPO).as_posix()) for o in OVERRIDES]  # no checkout path
    summary = {"profile": PROFILE, "overrides": overrides, "bias_limit": BIAS_LIMIT,
               "dynamic_abs_rel_limit": DYNAMIC_ABS_REL_LIMIT, "rows": {}}
    curves_by_row = {}
    for row in ROWS:
        curves = read_curves(run_folder(row))
        if not curves:
            continue
        curves_by_row[row] = curves
        last = {name: values[-1] for name, values in curves.items()}
        summary["rows"][row] = {"learned_step": learned_step(curves),
                                "last_step": max(step for step, _ in curves["abs_rel"]),
                                "last": {name: value for name, (_, value) in last.items()},
                                "curves": {name: values for name, values in curves.items()}}
    out.parent.mkdir(parents=True, exist_ok=True)
    if curves_by_row:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 3, figsize=(13, 3.4))
        for ax, name in zip(axes, ("dynamic/abs_rel", "similar/bias", "dissimilar/bias")):
            for row, curves in curves_by_row.items():
                if name in curves:
                    steps, values = zip(*curves[name])
                    ax.plot(steps, values, label=row)
            limit = DYNAMIC_ABS_REL_LIMIT if name.endswith("abs_rel") else BIAS_LIMIT
            ax.axhline(limit, color="0.5", linestyle="--", linewidth=0.8)
            if name.endswith("bias"):
                ax.axhline(-limit, color="0.5", linestyle="--", linewidth=0.8)
            ax.set_title(f"validation {name}", fontsize=9)
            ax.set_xlabel("step")
        axes[-1].legend(fontsize=7, loc="upper right")
        fig.tight_layout()
        figure.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(figure, dpi=120)
    steps = max((entry["last_step"] for entry in summary["rows"].values()), default=0)
    summary["test"] = tables(results_dir(), steps, figure.parent)
    out.write_text(json.dumps(summary, indent=1) + "\n")
    return summary


def main(argv: Sequence[str] | None = None) -> int:
    global PROFILE
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--profile", default=PROFILE, help="the world and shared start (default: %(default)s)")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("train", help="train one row to the horizon (resumes)")
    run.add_argument("--row", choices=ROWS, required=True)
    run.add_argument("--seed", type=int, default=0)
    ev = sub.add_parser("evaluate", help="a trained row's test metrics")
    ev.add_argument("--row", choices=ROWS, required=True)
    ev.add_argument("--seed", type=int, default=0)
    rep = sub.add_parser("report", help="the learned steps and the curves")
    rep.add_argument("--out", type=Path, default=None, help="default: experiments/results/horizon_<profile>.json")
    rep.add_argument("--figure", type=Path, default=None, help="default: experiments/figures/horizon_<profile>.png")
    args = parser.parse_args(argv)
    PROFILE = args.profile
    if args.command == "train":
        return train(args.row, args.seed)
    if args.command == "evaluate":
        return evaluate(args.row, args.seed)
    summary = report(args.out or REPO / "experiments" / "results" / f"horizon_{PROFILE}.json",
                     args.figure or REPO / "experiments" / "figures" / f"horizon_{PROFILE}.png")
    for row, entry in summary["rows"].items():
        when = entry["learned_step"]
        print(f"{row}: " + (f"learned the vehicles at step {when}" if when is not None
                            else f"not learned by step {entry['last_step']}"))
    test = summary["test"]
    print(f"test metrics of {test['runs']}; {METHOD} − {ABLATION} paired over seeds {test['seeds']}")
    print((results_dir() / "tables" / "horizon_paired.md").read_text(), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
