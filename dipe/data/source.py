"""``FrameSource``: the samples of one split and where each one's files are.

A source knows one on-disk format (KITTI raw, KITTI odometry, Cityscapes); the dataset in
``dipe.data.datasets`` turns any source into training items the same way. ``check`` verifies,
before training starts, that every frame a sample needs exists, and names the split line and the
file that is missing.
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Hashable, Sequence

import numpy as np

from dipe.data.calib import Camera
from dipe.data.errors import DataError
from dipe.data.splits import SplitLine

__all__ = ["FrameSource", "DirectoryListing"]


class DirectoryListing:
    """Cached ``os.listdir`` of folders, so that checking 40k lines costs set lookups."""

    def __init__(self) -> None:
        self._cache: dict[str, frozenset[str]] = {}

    def names(self, folder: str | Path) -> frozenset[str]:
        key = str(folder)
        names = self._cache.get(key)
        if names is None:
            try:
                names = frozenset(os.listdir(key))
            except (FileNotFoundError, NotADirectoryError):
                names = frozenset()
            self._cache[key] = names
        return names

    def exists(self, path: str | Path) -> bool:
        folder, name = os.path.split(str(path))
        return name in self.names(folder)

    def pick_extension(self, folder: Path, preferred: str, others: Sequence[str]) -> str:
        """``preferred`` if the folder holds such files, else the first of ``others`` it holds."""
        names = self.names(folder)
        for ext in (preferred, *others):
            if any(n.endswith(ext) for n in names):
                return ext
        return preferred


class FrameSource(ABC):
    """The samples of one split of one dataset."""

    dataset: str = ""
    crop_bottom_quarter: bool = False  # Cityscapes drops the bottom quarter of every image

    lines: list  # parsed split lines, one per sample, each with a ``.line`` (SplitLine)

    def __len__(self) -> int:
        return len(self.lines)

    def line(self, index: int) -> SplitLine:
        """The split line of sample ``index`` (for messages)."""
        return self.lines[index].line

    @abstractmethod
    def frame_location(self, index: int, offset: int = 0, partner: bool = False) -> tuple[str, str]:
        """(folder, file name) of the image of frame ``offset`` (0 = target) of sample
        ``index``; ``partner``: the stereo partner's camera instead."""

    def frame_path(self, index: int, offset: int = 0, partner: bool = False) -> Path:
        """The image of frame ``offset`` (0 = target) of sample ``index`` (or of its partner)."""
        folder, name = self.frame_location(index, offset, partner)
        return Path(folder) / name

    @abstractmethod
    def camera(self, index: int, partner: bool = False) -> Camera:
        """The camera of sample ``index`` (or of its stereo partner)."""

    def depth(self, index: int) -> np.ndarray:
        """Ground-truth depth (H0,W0) float32 metres (0 = none) of the target frame."""
        raise DataError(f"{self.dataset}: no depth ground truth for {self.line(index).where()}")

    def group(self, index: int) -> Hashable:
        """Samples of one group share one calibration (a date, a sequence, a city)."""
        return index

    def depth_files(self, index: int) -> list[Path]:
        """Files ``depth(index)`` needs (checked before training starts)."""
        return []

    def check(self, offsets: Sequence[int], stereo: bool = False, depth: bool = False) -> None:
        """Raise a DataError naming the first line whose frame, neighbour, partner or ground
        truth file does not exist."""
        listing = DirectoryListing()
        for index in range(len(self)):
            for offset in offsets:
                folder, name = self.frame_location(index, offset)
                if name not in listing.names(folder):
                    what = "frame" if offset == 0 else f"neighbour {offset:+d}"
                    raise self.line(index).error(f"{what} is missing: {Path(folder) / name}")
            if stereo:
                folder, name = self.frame_location(index, 0, partner=True)
                if name not in listing.names(folder):
                    raise self.line(index).error(f"stereo partner is missing: {Path(folder) / name}")
            if depth:
                for path in self.depth_files(index):
                    if not listing.exists(path):
                        raise self.line(index).error(f"depth ground truth is missing: {path}")
