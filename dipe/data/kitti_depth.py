"""The KITTI depth benchmark: annotated depth PNGs and the ``val_selection_cropped`` images.

On disk (``<kitti_depth>/``)::

    data_depth_annotated/{train,val}/<drive>_sync/proj_depth/groundtruth/image_02|image_03/<10 digits>.png
    depth_selection/val_selection_cropped/image/<drive>_sync_image_<10 digits>_image_0X.png
    depth_selection/val_selection_cropped/groundtruth_depth/<drive>_sync_groundtruth_depth_<10 digits>_image_0X.png
    depth_selection/val_selection_cropped/intrinsics/<drive>_sync_image_<10 digits>_image_0X.txt  (9 numbers, K)

Depth PNGs are uint16 with depth x 256, 0 = no ground truth.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dipe.data.errors import DataError
from dipe.data.images import read_uint16_png

__all__ = ["read_depth_png", "annotated_depth_path", "BenchmarkImage", "val_selection_images",
           "read_intrinsics_txt"]


def read_depth_png(path: str | Path) -> np.ndarray:
    """A KITTI depth PNG as (H,W) float32 metres (uint16 / 256; 0 = none)."""
    return read_uint16_png(path).astype(np.float32) / 256.0


def annotated_depth_path(kitti_depth: Path, folder: str, frame: int, cam: int) -> Path | None:
    """The annotated ground truth of a raw frame, if the benchmark has it (train or val set)."""
    drive = folder.split("/")[-1]
    for subset in ("train", "val"):
        path = (Path(kitti_depth) / "data_depth_annotated" / subset / drive / "proj_depth" /
                "groundtruth" / f"image_0{cam}" / f"{frame:010d}.png")
        if path.is_file():
            return path
    return None


def read_intrinsics_txt(path: str | Path) -> np.ndarray:
    """A ``val_selection_cropped/intrinsics`` file: 9 numbers, the (3,3) K row-major."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such intrinsics file")
    try:
        values = np.array([float(v) for v in path.read_text().split()], np.float64)
    except ValueError:
        raise DataError(f"{path}: malformed intrinsics: expected 9 numbers") from None
    if values.size != 9:
        raise DataError(f"{path}: malformed intrinsics: expected 9 numbers, got {values.size}")
    return values.reshape(3, 3)


_GT_NAME = re.compile(r"^(?P<drive>.+_sync)_groundtruth_depth_(?P<frame>\d{10})_image_0(?P<cam>[23])\.png$")


@dataclass(frozen=True)
class BenchmarkImage:
    """One image of ``val_selection_cropped``: its name and the paths of its three files."""

    name: str
    image: Path
    depth: Path
    intrinsics: Path


def val_selection_images(kitti_depth: Path) -> list[BenchmarkImage]:
    """The images of ``depth_selection/val_selection_cropped`` in name order (1000 on KITTI)."""
    base = Path(kitti_depth) / "depth_selection" / "val_selection_cropped"
    gt_dir = base / "groundtruth_depth"
    if not gt_dir.is_dir():
        raise DataError(f"{gt_dir}: no such folder (KITTI depth's data_depth_selection.zip)")
    out = []
    for gt in sorted(gt_dir.iterdir()):
        m = _GT_NAME.match(gt.name)
        if not m:
            continue
        stem = f"{m['drive']}_image_{m['frame']}_image_0{m['cam']}"
        image, intrinsics = base / "image" / f"{stem}.png", base / "intrinsics" / f"{stem}.txt"
        for path in (image, intrinsics):
            if not path.is_file():
                raise DataError(f"{path}: missing (the partner of {gt})")
        out.append(BenchmarkImage(stem, image, gt, intrinsics))
    if not out:
        raise DataError(f"{gt_dir}: no '<drive>_sync_groundtruth_depth_<frame>_image_0X.png' files")
    return out
