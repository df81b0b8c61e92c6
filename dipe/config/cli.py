"""``python -m dipe config``: print the resolved configuration of a variant as YAML."""

from __future__ import annotations

import argparse

import yaml

from dipe.config import list_variants, load_config, load_params, to_dict, validate_all


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from dipe.cli import add_common

    add_common(parser)
    parser.add_argument("--list", action="store_true", help="list the variants and exit")
    parser.add_argument("--check", action="store_true",
                        help="validate every variant under every profile and exit")


def main(args: argparse.Namespace) -> int:
    if args.list:
        params = load_params(args.params)
        for name in list_variants(params):
            print(name)
        return 0
    if args.check:
        configs = validate_all(load_params(args.params))
        print(f"ok: {len(configs)} profile x variant combinations are valid")
        return 0
    cfg = load_config(args.variant, args.profile, args.overrides, args.params)
    out = {"profile": cfg.profile, "variant": cfg.variant, "run_dir": str(cfg.run_dir),
           "batch_size": cfg.batch_size}
    for section in ("method", "train", "pretrain", "data", "evaluate", "synthetic", "paths"):
        out[section] = to_dict(getattr(cfg, section))
    print(yaml.safe_dump(out, sort_keys=False), end="")
    return 0
