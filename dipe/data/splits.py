"""Split lists: where each dataset's train/val/test lists live, and reading them line by line.

All lists are plain text, one sample per line, blank-separated fields (the Monodepth2 format):

- KITTI raw (``eigen_zhou``, ``eigen``, ``benchmark``): ``<date>/<date>_drive_<dddd>_sync <frame> <l|r>``
- KITTI odometry (``odom``): ``<seq> <frame> <l|r>``
- Cityscapes (``cityscapes``, ours): ``<official_split> <city> <seq:06d> <frame:06d>``

Every line keeps its file and line number so that a bad or missing sample names both.
``cityscapes_split_lines`` builds the Cityscapes lists from a Cityscapes folder the way the DiPE
authors did (train: the 18 training cities' snippets without 3 frames at each end; val: the
official test set's annotated frames; test: the official val set's annotated frames).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

from dipe.data.errors import DataError

__all__ = ["SplitLine", "SPLIT_FILES", "SPLIT_FOLDERS", "read_split_file", "split_files",
           "cityscapes_split_lines", "write_split_file", "CITYSCAPES_SNIPPET", "CITYSCAPES_ANNOTATED"]

# dataset -> split -> list files under <splits>/ (several files are concatenated in order)
SPLIT_FILES: dict[str, dict[str, tuple[str, ...]]] = {
    "kitti_eigen_zhou": {
        "train": ("eigen_zhou/train_files.txt",),
        "val": ("eigen_zhou/val_files.txt",),
        "test": ("eigen/test_files.txt",),
    },
    # Monodepth2-S's training split on the paper profile (``data.stereo_train_split: eigen_full``)
    "kitti_eigen_full": {
        "train": ("eigen_full/train_files.txt",),
        "val": ("eigen_full/val_files.txt",),
        "test": ("eigen/test_files.txt",),
    },
    "kitti_benchmark": {
        "train": ("benchmark/train_files.txt",),
        "val": ("benchmark/val_files.txt",),
    },
    "kitti_odometry": {
        "train": ("odom/train_files.txt",),
        "val": ("odom/val_files.txt",),
        "test": ("odom/test_files_09.txt", "odom/test_files_10.txt"),
    },
    "cityscapes": {
        "train": ("cityscapes/train_files.txt",),
        "val": ("cityscapes/val_files.txt",),
        "test": ("cityscapes/test_files.txt",),
    },
}
SPLIT_FOLDERS = {"kitti_eigen_zhou": "eigen_zhou", "kitti_eigen_full": "eigen_full", "kitti_benchmark": "benchmark",
                 "kitti_odometry": "odom", "cityscapes": "cityscapes"}

CITYSCAPES_SNIPPET = 30  # frames per leftImg8bit_sequence snippet
CITYSCAPES_ANNOTATED = 19  # index of the annotated (gtFine, disparity, camera) frame in a snippet


@dataclass(frozen=True)
class SplitLine:
    """One line of a split list: its fields, and where it came from (for messages)."""

    fields: tuple[str, ...]
    file: Path
    line_no: int

    @property
    def text(self) -> str:
        return " ".join(self.fields)

    def where(self) -> str:
        return f"{self.file}:{self.line_no} ({self.text!r})"

    def error(self, message: str) -> DataError:
        return DataError(f"{self.where()}: {message}")


def read_split_file(path: str | Path, field_counts: Iterable[int]) -> list[SplitLine]:
    """The non-blank lines of a split list; a line with another number of fields is an error."""
    path = Path(path)
    counts = tuple(field_counts)
    if not path.is_file():
        raise DataError(f"{path}: no such split list")
    lines = []
    for line_no, raw in enumerate(path.read_text().splitlines(), 1):
        fields = tuple(raw.split())
        if not fields:
            continue
        if len(fields) not in counts:
            want = " or ".join(map(str, counts))
            raise DataError(f"{path}:{line_no}: expected {want} fields, got {len(fields)}: {raw.strip()!r}")
        lines.append(SplitLine(fields, path, line_no))
    return lines


def split_files(dataset: str, split: str, splits_dir: Path) -> list[Path]:
    """The list files of ``split`` of ``dataset`` (cfg.method.dataset)."""
    if dataset not in SPLIT_FILES:
        raise DataError(f"unknown dataset {dataset!r}; known: {', '.join(SPLIT_FILES)}")
    files = SPLIT_FILES[dataset]
    if split not in files:
        raise DataError(f"dataset {dataset!r} has no {split!r} split (it has {', '.join(files)})"
                        + ("; its test images are read by eval_samples(cfg, 'benchmark')"
                           if dataset == "kitti_benchmark" and split == "test" else ""))
    return [Path(splits_dir) / name for name in files[split]]


def write_split_file(path: str | Path, lines: Iterable[str]) -> Path:
    """Write split lines atomically, one per line."""
    from dipe.io import atomic_write_text

    return atomic_write_text(path, "".join(f"{line}\n" for line in lines))


_CS_NAME = re.compile(r"^(?P<city>.+)_(?P<seq>\d{6})_(?P<frame>\d{6})_leftImg8bit\.png$")


def cityscapes_split_lines(root: str | Path, edge_frames: int = 3) -> dict[str, list[str]]:
    """Our Cityscapes split lines built from ``<root>/leftImg8bit_sequence`` as the paper uses it.

    train: every frame of every 30-frame snippet of the official training cities except
    ``edge_frames`` at each end (so the ±2 neighbours exist; 2975 x 24 = 71,400 on the real data);
    val: the annotated (20th) frame of each snippet of the official *test* set; test: that of the
    official *val* set. Returns {"train": [...], "val": [...], "test": [...]}.
    """
    root = Path(root) / "leftImg8bit_sequence"
    if not root.is_dir():
        raise DataError(f"{root}: no such folder (expected Cityscapes' leftImg8bit_sequence)")
    out: dict[str, list[str]] = {}
    for ours, official in (("train", "train"), ("val", "test"), ("test", "val")):
        lines: list[str] = []
        split_dir = root / official
        if not split_dir.is_dir():
            raise DataError(f"{split_dir}: no such folder (Cityscapes' official {official} set)")
        for city_dir in sorted(p for p in split_dir.iterdir() if p.is_dir()):
            names = sorted(n for n in (p.name for p in city_dir.iterdir()) if _CS_NAME.match(n))
            if len(names) % CITYSCAPES_SNIPPET:
                raise DataError(f"{city_dir}: {len(names)} frames is not a whole number of "
                                f"{CITYSCAPES_SNIPPET}-frame snippets")
            for start in range(0, len(names), CITYSCAPES_SNIPPET):
                snippet = names[start:start + CITYSCAPES_SNIPPET]
                chosen = (snippet[edge_frames:CITYSCAPES_SNIPPET - edge_frames] if ours == "train"
                          else [snippet[CITYSCAPES_ANNOTATED]])
                for name in chosen:
                    m = _CS_NAME.match(name)
                    lines.append(f"{official} {m['city']} {m['seq']} {m['frame']}")
        out[ours] = lines
    return out
