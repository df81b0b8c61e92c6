"""The synthetic world's frames with their truth, at the network's resolution.

A :class:`TruthFrame` is one target frame of a KITTI split (left camera) with its source frames
``cfg.method.frames``, the exact depth of the target and of each source, the motion-pattern and
instance labels of the target, and the true target -> source transforms, all resized to
``cfg.train.height x width`` as training sees them (images with ``cfg.data.resize``; depth and
labels by nearest neighbour, which keeps every value a true one).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Sequence

import cv2
import numpy as np
import torch

from dipe.data.datasets import build_source
from dipe.data.errors import DataError
from dipe.data.images import prepare_image, read_rgb

__all__ = ["TruthFrame", "truth_file", "read_drive_truth", "truth_frames", "pick_lines"]


@dataclass(frozen=True)
class TruthFrame:
    """``target`` (1,3,h,w), ``sources`` (S,3,h,w) in [0,1]; ``depth`` (h,w), ``source_depths``
    (S,h,w) metres (0 = no surface: the sky); ``motion`` and ``instance`` (h,w) long; ``K`` (3,3);
    ``transforms`` (S,4,4) ``T_{t->s}``; ``name``: the split line."""

    name: str
    target: torch.Tensor
    sources: torch.Tensor
    depth: torch.Tensor
    source_depths: torch.Tensor
    motion: torch.Tensor
    instance: torch.Tensor
    K: torch.Tensor
    transforms: torch.Tensor


def truth_file(cfg: Any, drive: str) -> Path:
    """The world's truth of a KITTI drive: ``<data root>/truth/kitti_raw/<drive>.npz``."""
    return cfg.data_path("truth") / "kitti_raw" / f"{drive}.npz"


def read_drive_truth(cfg: Any, drive: str, keys: Sequence[str], where: str = "") -> dict[str, np.ndarray]:
    """The arrays ``keys`` of a drive's truth file, each decompressed once (an ``.npz`` key
    decompresses its whole array on every access). ``where``: the split line asking, for the
    DataError raised when the world has no truth (``synthetic.truth: false``, or real data)."""
    path = truth_file(cfg, drive)
    if not path.is_file():
        raise DataError(f"{path}: no truth" + (f" for {where}" if where else "")
                        + " (the synthetic world writes it with synthetic.truth: true; real "
                        "datasets have none)")
    with np.load(path) as archive:
        return {key: archive[key] for key in keys}


def pick_lines(count: int, wanted: int) -> list[int]:
    """``wanted`` indices spread evenly over ``range(count)`` (all of them when fewer)."""
    if wanted <= 0 or wanted >= count:
        return list(range(count))
    return sorted(set(np.linspace(0, count - 1, wanted).round().astype(int).tolist()))


def _nearest(array: np.ndarray, height: int, width: int) -> np.ndarray:
    return cv2.resize(array, (width, height), interpolation=cv2.INTER_NEAREST)


def truth_frames(cfg: Any, split: str, max_frames: int = 0,
                 offsets: Sequence[int] | None = None) -> Iterator[TruthFrame]:
    """The left-camera frames of the Eigen-Zhou ``split`` (``"train"``, ``"val"``; ``"test"``:
    the Eigen test lines) with truth, ``max_frames`` of them spread evenly (0: all).

    Raises a DataError naming the file when the world has no truth (``synthetic.truth: false``
    or a real dataset)."""
    dataset = "kitti_eigen_zhou"
    source = build_source(cfg, split, dataset)
    offsets = [int(o) for o in (offsets if offsets is not None else cfg.method.frames) if int(o) != 0]
    height, width = int(cfg.train.height), int(cfg.train.width)
    left = [i for i in range(len(source)) if source.line(i).fields[-1] == "l"]
    cache: dict[str, Any] = {}
    for index in (left[i] for i in pick_lines(len(left), max_frames)):
        line = source.line(index)
        folder, frame = line.fields[0], int(line.fields[1])
        drive = folder.split("/")[-1]
        if drive not in cache:
            cache.clear()
            cache[drive] = read_drive_truth(cfg, drive, ("depth", "motion", "instance", "pose", "K"),
                                            line.where())
        truth = cache[drive]
        count = len(truth["pose"])
        if not all(0 <= frame + o < count for o in offsets):
            continue  # a frame at a drive's end has no neighbour on one side
        image = read_rgb(source.frame_path(index))
        full_h, full_w = image.shape[:2]
        K = truth["K"].astype(np.float64).copy()
        K[0] *= width / full_w
        K[1] *= height / full_h

        def depth_at(k: int) -> torch.Tensor:
            return torch.from_numpy(_nearest(truth["depth"][k].astype(np.float32), height, width))

        sources = [prepare_image(read_rgb(source.frame_path(index, o)), height, width,
                                 cfg.data.resize) for o in offsets]
        pose = truth["pose"]
        transforms = np.stack([np.linalg.inv(pose[frame + o]) @ pose[frame] for o in offsets])
        yield TruthFrame(
            name=line.text,
            target=prepare_image(image, height, width, cfg.data.resize),
            sources=torch.cat(sources),
            depth=depth_at(frame),
            source_depths=torch.stack([depth_at(frame + o) for o in offsets]),
            motion=torch.from_numpy(_nearest(truth["motion"][frame].astype(np.uint8), height, width)).long(),
            instance=torch.from_numpy(_nearest(truth["instance"][frame].astype(np.int32), height, width)).long(),
            K=torch.from_numpy(K).float(),
            transforms=torch.from_numpy(transforms).float())
