"""``python -m dipe traffic``: each motion pattern's share per split of the profile's data, beside
KITTI's; ``--labels DIR``: the figures of a folder of label PNGs (how KITTI's were computed from
the authors' labels)."""

from __future__ import annotations

import argparse
import json
import sys

from dipe.cli import add_common
from dipe.errors import DipeInputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser, variant=False)
    parser.add_argument("--labels", default=None, metavar="DIR",
                        help="a folder of motion-label PNGs (e.g. the authors' splits/kitti_eigen/labels) "
                             "instead of the profile's splits")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")


def main(args: argparse.Namespace) -> int:
    from dipe.config import load_config
    from dipe.evaluate.traffic import label_folder_statistics, traffic_statistics
    from dipe.report.traffic import traffic_markdown

    try:
        if args.labels:
            stats = label_folder_statistics(args.labels)
            print(json.dumps(stats, indent=2))
            return 0
        cfg = load_config("dipe", args.profile, args.overrides, args.params)
        record = traffic_statistics(cfg)
    except (DipeInputError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(json.dumps(record, indent=2) if args.json else traffic_markdown({cfg.profile: record}), end="")
    return 0
