"""The pretraining data: left frames of a KITTI split with their semantic labels.

The synthetic world writes each KITTI drive's per-pixel labels (Cityscapes ``labelIds``, left
camera) to ``<data.root>/<data.truth>/kitti_raw/<drive>.npz`` (key ``semantic``, (N,H,W) uint8).
Labels are mapped to the 19 Cityscapes evaluation classes (``trainId`` 0..18, cityscapesScripts'
table); every other id is :data:`IGNORE`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
import cv2

from dipe.config import Config
from dipe.data.errors import DataError
from dipe.data.images import prepare_image, read_rgb
from dipe.data.kitti import kitti_image_path, parse_kitti_line
from dipe.data.splits import read_split_file, split_files

__all__ = ["CITYSCAPES_TRAIN_IDS", "IGNORE", "to_train_ids", "SegmentationFrames"]

CITYSCAPES_TRAIN_IDS: dict[int, int] = {
    7: 0, 8: 1, 11: 2, 12: 3, 13: 4, 17: 5, 19: 6, 20: 7, 21: 8, 22: 9, 23: 10, 24: 11, 25: 12,
    26: 13, 27: 14, 28: 15, 31: 16, 32: 17, 33: 18,
}
"""Cityscapes ``labelId`` -> ``trainId`` of the 19 evaluation classes (road 7 -> 0 ... bicycle
33 -> 18), from cityscapesScripts' ``labels.py``."""

IGNORE = 255
"""The target value of pixels whose label is none of the 19 classes (cross-entropy skips them)."""

_LOOKUP = np.full(256, IGNORE, dtype=np.uint8)
for _label, _train in CITYSCAPES_TRAIN_IDS.items():
    _LOOKUP[_label] = _train


def to_train_ids(label_ids: np.ndarray) -> np.ndarray:
    """(…) uint8 Cityscapes labelIds -> (…) uint8 trainIds, :data:`IGNORE` for the rest."""
    if label_ids.dtype != np.uint8:
        raise ValueError(f"to_train_ids: expected uint8 labelIds, got {label_ids.dtype}")
    return _LOOKUP[label_ids]


class SegmentationFrames(torch.utils.data.Dataset):
    """The distinct (drive, frame) pairs of ``cfg.method.dataset``'s ``split`` list (both sides of
    a line mean the same left frame), as ``(image (3,H,W) float in [0,1], target (H,W) int64)``
    at the training size ``cfg.train.height`` x ``cfg.train.width`` (labels resized nearest)."""

    def __init__(self, cfg: Config, split: str = "train"):
        self.cfg = cfg
        self.height, self.width = cfg.train.height, cfg.train.width
        self.raw = cfg.data_path("kitti_raw")
        self.truth = cfg.data_path("truth") / "kitti_raw"
        pairs: set[tuple[str, int]] = set()
        for path in split_files(cfg.method.dataset, split, cfg.data_path("splits")):
            for line in read_split_file(path, (3,)):
                parsed = parse_kitti_line(line)
                pairs.add((parsed.folder, parsed.frame))
        if not pairs:
            raise DataError(f"the {cfg.method.dataset} {split} split lists no frames")
        self.items = sorted(pairs)
        self._labels: dict[str, np.ndarray] = {}

    def __len__(self) -> int:
        return len(self.items)

    def labels(self, folder: str) -> np.ndarray:
        """(N,H0,W0) uint8 labelIds of drive ``folder`` (``<date>/<drive>``), cached."""
        if folder not in self._labels:
            path = self.truth / f"{folder.split('/')[-1]}.npz"
            if not path.is_file():
                raise DataError(f"{path}: no semantic truth for drive {folder} (pretraining needs "
                                "the synthetic world's truth/, synthetic.truth: true)")
            with np.load(path) as data:
                if "semantic" not in data:
                    raise DataError(f"{path}: no 'semantic' array")
                self._labels[folder] = data["semantic"]
        return self._labels[folder]

    def __getitem__(self, index: int) -> tuple[torch.Tensor, torch.Tensor]:
        folder, frame = self.items[index]
        labels = self.labels(folder)
        if frame >= len(labels):
            raise DataError(f"{self.truth}: drive {folder} has labels for {len(labels)} frames, "
                            f"not frame {frame}")
        image = read_rgb(kitti_image_path(self.raw, folder, frame, 2, self.cfg.data.image_ext))
        target = cv2.resize(to_train_ids(labels[frame]), (self.width, self.height),
                            interpolation=cv2.INTER_NEAREST)
        return (prepare_image(image, self.height, self.width)[0],
                torch.from_numpy(target.astype(np.int64)))
