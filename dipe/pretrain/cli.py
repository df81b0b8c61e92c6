"""``python -m dipe pretrain``: the encoder's shared start for a profile (``dipe.pretrain``)."""

from __future__ import annotations

import argparse

from dipe.cli import add_common


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser, variant=False)


def main(args: argparse.Namespace) -> int:
    from dipe.config import load_config
    from dipe.pretrain.run import pretrain

    # the segmentation task reads the KITTI Eigen-Zhou split, whichever variant is default
    cfg = load_config("dipe", args.profile, args.overrides, args.params)
    pretrain(cfg)
    return 0
