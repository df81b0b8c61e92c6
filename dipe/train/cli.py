"""``python -m dipe train``: train a variant of ``params.yaml`` (resumes a killed run, skips a
finished one). Under ``torchrun --nproc_per_node N -m dipe train ...`` it trains with DDP."""

from __future__ import annotations

import argparse
import math
import os
import sys

from dipe.cli import add_common


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser)
    parser.add_argument("--restart", action="store_true",
                        help="discard what the run folder holds and train from scratch")
    parser.add_argument("--restart-if-changed", action="store_true",
                        help="discard the run folder only if it holds a run of another configuration "
                             "or other code; otherwise resume or skip it (what `dvc repro` uses)")


def main(args: argparse.Namespace) -> int:
    from dipe.config import load_config
    from dipe.train import NonFiniteLossError, RunConflictError, train

    cfg = load_config(args.variant, args.profile, args.overrides, args.params)
    try:
        result = train(cfg, restart=args.restart, restart_if_changed=args.restart_if_changed)
    except (NonFiniteLossError, RunConflictError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    if int(os.environ.get("RANK", "0")) == 0:
        best = result.best_val.get(result.selection_metric, math.nan)
        state = "already trained" if result.skipped else f"trained {result.steps} steps"
        print(f"{cfg.variant} ({cfg.profile}): {state}; best epoch {result.best_epoch}, "
              f"{result.selection_metric} {best:.4f}; {result.run_dir}")
    return 0
