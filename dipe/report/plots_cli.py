"""``python -m dipe plots``: the training curves per row family on one offline page
(``dipe.report.plots``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from dipe.report.plots import families, write_page

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from dipe.cli import add_common

    add_common(parser, variant=False)
    parser.add_argument("--study", action="store_true", help="the study's runs (DiPE and its ablation per seed)")
    parser.add_argument("--out", default=None, help="the page's folder (default: runs/<profile>/plots)")


def main(args: argparse.Namespace) -> int:
    from dipe.config import load_config, load_params, pipeline_training, study_runs

    params = load_params(args.params)
    cfg = load_config("dipe", args.profile, args.overrides, args.params)
    if args.study:
        plan = study_runs(params)
        profile = "study"
        pairs = {f"{plan.method} and {plan.ablation}, seed {seed}":
                 {v: load_config(f"{v}_seed{seed}", profile, params_path=args.params).run_dir
                  for v in (plan.ablation, plan.method)} for seed in plan.seeds}
        rows = {f"{variant}, every seed": {run: load_config(run, profile, params_path=args.params).run_dir
                                           for run in runs} for variant, runs in plan.groups().items()}
        groups = {**pairs, **rows}
        title = "dipe: the study's training curves"
    else:
        trained = pipeline_training(params)
        groups = {name: {v: load_config(v, args.profile, params_path=args.params).run_dir for v in variants}
                  for name, variants in families(trained).items()}
        title = f"dipe: training curves ({cfg.profile})"
    out = Path(args.out) if args.out else Path(cfg.resolve_path(cfg.paths.runs)) / (
        "study" if args.study else cfg.profile) / "plots"
    page = write_page(groups, out, title)
    print(f"{page} (open it in a browser; it works offline)")
    return 0
