"""``python -m dipe truth``: measure the paper's mechanism on the synthetic world's truth
(``dipe.truth.run``) into ``results/metrics/truth/<profile>.json``."""

from __future__ import annotations

import argparse

from dipe.cli import add_common


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser, variant=False)
    parser.add_argument("--train-frames", type=int, default=None,
                        help="frames of the training split to measure (default: 120)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def main(args: argparse.Namespace) -> int:
    from dipe.config import load_config
    from dipe.truth.run import TRAIN_FRAMES, measure, truth_metrics_path

    cfg = load_config("dipe", args.profile, args.overrides, args.params)
    frames = TRAIN_FRAMES if args.train_frames is None else args.train_frames
    result = measure(cfg, progress=not args.quiet, train_frames=frames)
    if result.get("skipped"):
        print(f"[truth {cfg.profile}] {result['reason']}: nothing measured")
    else:
        test = result["mechanism"]["test"]
        print(f"[truth {cfg.profile}] {test['frames']} test frames; photometric optimum s* "
              + ", ".join(f"{p} {o['median']:.2f}" for p, o in test["optimum"].items()
                          if o["median"] is not None)
              + f" -> {truth_metrics_path(cfg)}")
    return 0
