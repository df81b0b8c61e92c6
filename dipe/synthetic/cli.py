"""``python -m dipe synth``: generate the synthetic world of a profile in the real datasets'
formats (skipped when the output is already complete for the same settings)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from dipe.cli import add_common

    add_common(parser, variant=False)
    parser.add_argument("--out", default=None,
                        help="output folder (default: the profile's data.root)")
    parser.add_argument("--workers", type=int, default=None,
                        help="parallel processes (default: one per CPU core)")
    parser.add_argument("--force", action="store_true", help="regenerate even if the output is complete")
    parser.add_argument("--contact-sheet", default=None, metavar="PNG",
                        help="also write a contact sheet (image, depth, labels) of the world to PNG")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def main(args: argparse.Namespace) -> int:
    from dipe.config import ConfigError, load_config
    from dipe.synthetic.generate import generate

    cfg = load_config("dipe", args.profile, args.overrides, args.params)
    if args.out is None and not cfg.data.synthetic:
        raise ConfigError(f"profile {cfg.profile!r} has data.synthetic = false (data.root = "
                          f"{cfg.data.root!r} is real data); pass --out DIR to generate a synthetic world elsewhere")
    root = Path(args.out) if args.out else Path(cfg.base_dir) / cfg.data.root
    result = generate(cfg.synthetic, cfg.data, root, workers=args.workers, force=args.force,
                      progress=not args.quiet)
    m = result.manifest
    if result.skipped:
        print(f"{root}: up to date ({m['files']} files, {m['bytes'] / 1e6:.1f} MB; settings {m['settings_hash'][:12]})")
    else:
        print(f"{root}: wrote {m['files']} files, {m['bytes'] / 1e6:.1f} MB in {result.seconds:.1f} s")
        print("Eigen test pixels per motion pattern (%): "
              + json.dumps(m["summary"]["eigen_test_pattern_percent"]))
    if args.contact_sheet:
        from dipe.synthetic.preview import contact_sheet

        out = contact_sheet(root, args.contact_sheet)
        print(f"contact sheet: {out}")
    return 0
