"""``python -m dipe data ...``: split lists, ground-truth export and dataset checks.

    python -m dipe data splits --download [--group eigen ...] [--force]   (every file checksummed)
    python -m dipe data splits --from-cityscapes     (build the Cityscapes lists from the folder)
    python -m dipe data export-gt                    (<splits>/eigen/gt_depths.npz)
    python -m dipe data check [--split train ...]    (every sample's files exist; counts)
    python -m dipe data video-from-world [--drive N]  (a stand-in phone video + intrinsics YAML)
"""

from __future__ import annotations

import argparse
import sys

from dipe.cli import add_common
from dipe.config import load_config
from dipe.errors import DipeInputError

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="data_command", required=True, metavar="ACTION")
    splits = sub.add_parser("splits", help="fetch the published split lists, or build Cityscapes' lists")
    add_common(splits, variant=False)
    mode = splits.add_mutually_exclusive_group(required=True)
    mode.add_argument("--download", action="store_true",
                      help="fetch Monodepth2's and the DiPE authors' lists and labels (checksummed)")
    mode.add_argument("--from-cityscapes", action="store_true",
                      help="write cityscapes/{train,val,test}_files.txt from the Cityscapes folder")
    splits.add_argument("--group", action="append", default=None,
                        help="only these groups (eigen_zhou, eigen_full, eigen, benchmark, odom, cityscapes, "
                             "motion_labels)")
    splits.add_argument("--force", action="store_true", help="download again files already recorded")

    export = sub.add_parser("export-gt", help="export the Eigen test ground truth (gt_depths.npz)")
    add_common(export, variant=False)

    check = sub.add_parser("check", help="check that every sample of a variant's splits exists")
    add_common(check)
    check.add_argument("--split", action="append", default=None, choices=("train", "val", "test"))

    video = sub.add_parser("video-from-world", help="write one drive of the world as a video + "
                           "intrinsics YAML (the stand-in for your own video, dataset: folder)")
    add_common(video, variant=False)
    video.add_argument("--drive", type=int, default=0, help="which drive, in sorted order (default: 0)")
    video.add_argument("--fps", type=float, default=10.0, help="frame rate (default: %(default)s)")
    video.add_argument("--out", default=None, help="the video (default: data.folder.sequences[0])")
    video.add_argument("--intrinsics", default=None, help="the YAML (default: data.folder.intrinsics)")


def main(args: argparse.Namespace) -> int:
    try:
        return _run(args)
    except DipeInputError as err:  # the project's input errors only: a bug keeps its traceback
        print(f"error: {err}", file=sys.stderr)
        return 2


def _run(args: argparse.Namespace) -> int:
    cfg = load_config(getattr(args, "variant", "dipe"), args.profile, args.overrides, args.params)
    if args.data_command == "splits":
        if args.download:
            from dipe.data.download import download_splits

            result = download_splits(cfg.data_path, args.group, args.force)
            print(f"installed {len(result['installed'])}, already present {len(result['skipped'])}, "
                  f"every SHA-256 matched its pinned value ({cfg.data_path('splits') / 'splits.sha256'})")
            return 0
        from dipe.data.splits import cityscapes_split_lines, write_split_file

        lines = cityscapes_split_lines(cfg.data_path("cityscapes"))
        for split, split_lines in lines.items():
            path = write_split_file(cfg.data_path("splits") / "cityscapes" / f"{split}_files.txt", split_lines)
            print(f"{path}: {len(split_lines)} lines")
        return 0
    if args.data_command == "export-gt":
        from dipe.data.test_samples import export_eigen_gt

        print(export_eigen_gt(cfg))
        return 0
    if args.data_command == "video-from-world":
        from pathlib import Path

        from dipe.data.folder import video_from_world

        out = args.out or (cfg.data.folder.sequences[:1] or [None])[0]
        intrinsics = args.intrinsics or cfg.data.folder.intrinsics
        if not out or not intrinsics:
            raise DataError("give --out and --intrinsics (or set data.folder.sequences and "
                            "data.folder.intrinsics in params.yaml)")
        base = Path(cfg.base_dir)
        video, yaml_path, count = video_from_world(cfg, base / out, base / intrinsics, args.drive, args.fps)
        print(f"{video}: {count} frames; {yaml_path}")
        return 0
    from dipe.data.datasets import build_dataset

    failed = 0
    for split in args.split or ("train", "val", "test"):
        try:
            dataset = build_dataset(cfg, split)
        except DipeInputError as err:  # report every split, then fail
            print(f"{cfg.method.dataset} {split}: {err}", file=sys.stderr)
            failed += 1
            continue
        print(f"{cfg.method.dataset} {split}: {len(dataset)} samples, frames {list(dataset.options.offsets)}")
    return 2 if failed else 0
