"""``python -m dipe claims``: the claims scorecard (``dipe.report.claims``) from ``results/`` into
``results/tables/claims.{md,csv}``."""

from __future__ import annotations

import argparse
from typing import Any, Mapping

from dipe.cli import add_common

__all__ = ["add_arguments", "main", "seed_groups"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser, variant=False)


def seed_groups(params: Mapping[str, Any], profile: str | None,
                params_path: str) -> dict[str, list[tuple[int, str]]]:
    """variant -> [(its training seed, the run)] for every variant with seed replicates
    (``pipeline.seeds``): the base run and each seed run, by seed."""
    from dipe.config import load_config, pipeline_replicates

    groups = {}
    for base, replicates in pipeline_replicates(params).items():
        runs = [(int(load_config(v, profile, params_path=params_path).train.seed), v)
                for v in [base, *replicates]]
        groups[base] = sorted(runs)
    return groups


def main(args: argparse.Namespace) -> int:
    from dipe.config import load_config, load_params
    from dipe.report.claims import build_scorecard, load_evidence, write_scorecard

    params = load_params(args.params)
    cfg = load_config("dipe", args.profile, args.overrides, args.params)
    evidence = load_evidence(cfg.results_dir, cfg.profile,
                             seed_groups(params, args.profile, args.params))
    rows = build_scorecard(evidence)
    for path in write_scorecard(rows, cfg.results_dir / "tables", cfg.profile):
        print(f"wrote {path}")
    width = max(len(r.id) for r in rows)
    for r in rows:
        print(f"{r.id:<{width}}  {r.verdict}")
    return 0
