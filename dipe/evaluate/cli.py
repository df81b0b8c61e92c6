"""``python -m dipe evaluate --variant NAME --protocol eigen|benchmark|regions|cityscapes|odometry``.

Evaluates a trained variant (its ``best``/``last`` checkpoint per ``evaluate.checkpoint``) and
writes ``results/metrics/<protocol>/<variant>.json``. Several protocols may be named; the
checkpoint is loaded once. Evaluation settings live in params.yaml (``evaluate:``); change them
with ``--set evaluate.flip_post_process=true`` and the like.

On the CPU it runs with the training's intra-op thread count (``train.cpu_threads``, where the
profile fixes one; ``mini``: 1), so that its numbers do not depend on how many cores the process
may use: a float sum's order follows the thread count, and ``python -m dipe repro`` pins each
stage to its lane's cores while a plain ``dvc repro`` gives it the machine's (before, the odometry
metrics moved in the eighth digit between the two).
"""

from __future__ import annotations

import argparse

from dipe.evaluate.run import PROTOCOLS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from dipe.cli import add_common

    add_common(parser)
    parser.add_argument("--protocol", nargs="+", required=True, choices=PROTOCOLS,
                        metavar="PROTOCOL", help=f"one or more of: {', '.join(PROTOCOLS)}")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def _headline(result: dict) -> str:
    if "metrics" in result:
        return ", ".join(f"{k} {v:.4g}" for k, v in result["metrics"].items())
    if "regions" in result:
        parts = []
        for name, region in result["regions"].items():
            abs_rel = (region.get("metrics") or {}).get("abs_rel")
            parts.append(f"{name} abs_rel {abs_rel:.4g}" if abs_rel is not None else f"{name} -")
        return ", ".join(parts)
    if "sequences" in result:
        return ", ".join(f"{seq}: ATE {s['ate_mean']:.4g} ± {s['ate_std']:.3g}"
                         for seq, s in result["sequences"].items())
    return ""


def main(args: argparse.Namespace) -> int:
    import torch

    from dipe.config import load_config
    from dipe.evaluate.predict import load_variant
    from dipe.evaluate.run import evaluate

    cfg = load_config(args.variant, args.profile, args.overrides, args.params)
    if cfg.train.cpu_threads:  # the process is this command's: no need to restore it
        torch.set_num_threads(cfg.train.cpu_threads)
    loaded = load_variant(cfg)
    for protocol in dict.fromkeys(args.protocol):
        result = evaluate(cfg, protocol, write=True, progress=not args.quiet, loaded=loaded)
        print(f"{protocol} / {cfg.variant}: {_headline(result)}")
        print(f"  -> {result['path']}")
    return 0
