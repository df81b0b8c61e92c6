"""``python -m dipe evaluate --variant NAME --protocol eigen|benchmark|regions|cityscapes|odometry``.

Evaluates a trained variant (its ``best``/``last`` checkpoint per ``evaluate.checkpoint``) and
writes ``results/metrics/<protocol>/<variant>.json``. Several protocols may be named; the
checkpoint is loaded once. Evaluation settings live in params.yaml (``evaluate:``); change them
with ``--set evaluate.flip_post_process=true`` and the like.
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
    from dipe.config import load_config
    from dipe.evaluate.predict import load_variant
    from dipe.evaluate.run import evaluate

    cfg = load_config(args.variant, args.profile, args.overrides, args.params)
    loaded = load_variant(cfg)
    for protocol in dict.fromkeys(args.protocol):
        result = evaluate(cfg, protocol, write=True, progress=not args.quiet, loaded=loaded)
        print(f"{protocol} / {cfg.variant}: {_headline(result)}")
        print(f"  -> {result['path']}")
    return 0
