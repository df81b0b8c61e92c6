"""The evaluation floor: the protocols applied to the world's exact depth instead of a network's.

A perfect depth map does not score zero: the Eigen protocol compares with the velodyne ground
truth, which the camera sees from another place (the lidar sits 0.27 m behind and above it, so
it reaches surfaces the camera cannot see, the KITTI effect), and a network's map has the
network's resolution. So the protocols run on the exact depth twice: at full resolution, and
averaged to the network's size (as disparity, ``cv2.INTER_AREA``) and resized back by the
protocol as it resizes every prediction. Each row is the best any model can reach on this test
set under that protocol. The exact depth is clamped to the networks' range
``[cfg.method.min_depth, max_depth]`` (the sky, which has no surface, to ``max_depth``), and
scaled per image by the median as the monocular rows are.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from dipe.data import eval_samples
from dipe.evaluate.eigen import EIGEN_CROP, EigenProtocol, valid_mask
from dipe.evaluate.regions import KITTI_REGIONS, RegionProtocol
from dipe.truth.frames import read_drive_truth

__all__ = ["FLOOR_KINDS", "exact_depth_maps", "network_size", "evaluation_floor"]

FLOOR_KINDS = ("full_resolution", "network_size")

DISAGREEMENT = 1.25
"""The velodyne and the exact depth disagree at a pixel when their ratio leaves [1/1.25, 1.25]."""


def network_size(depth: np.ndarray, height: int, width: int) -> np.ndarray:
    """``depth`` (H,W) > 0 as a ``height x width`` map: disparity area-averaged, inverted back."""
    disparity = cv2.resize((1.0 / depth).astype(np.float32), (width, height),
                           interpolation=cv2.INTER_AREA)
    return (1.0 / disparity).astype(np.float32)


def exact_depth_maps(exact: np.ndarray, cfg: Any) -> dict[str, np.ndarray]:
    """The two predictions of the floor from a frame's exact depth (H,W) (0 = sky)."""
    low, high = float(cfg.method.min_depth), float(cfg.method.max_depth)
    clamped = np.clip(np.where(exact > 0, exact, high), low, high).astype(np.float32)
    return {"full_resolution": clamped,
            "network_size": network_size(clamped, int(cfg.train.height), int(cfg.train.width))}


def evaluation_floor(cfg: Any, bootstrap_samples: int = 0, seed: int = 0) -> dict:
    """The Eigen and region protocols on the exact depth of every Eigen test image: per kind of
    :data:`FLOOR_KINDS` the protocols' summaries (the schema of ``results/metrics/eigen`` and
    ``regions``), plus how often the velodyne ground truth disagrees with the exact depth."""
    ev = cfg.evaluate
    eigen = {kind: EigenProtocol("median", ev.min_depth, ev.max_depth, crop=True) for kind in FLOOR_KINDS}
    regions = {kind: RegionProtocol(KITTI_REGIONS, "median", ev.min_depth, ev.max_depth, crop=True)
               for kind in FLOOR_KINDS}
    disagree = total = 0
    cache: dict[str, np.ndarray] = {}
    for sample in eval_samples(cfg, "eigen"):
        folder, frame = sample.name.split()[:2]
        drive = folder.split("/")[-1]
        if drive not in cache:
            cache.clear()
            cache[drive] = read_drive_truth(cfg, drive, ("depth",), sample.name)["depth"]
        exact = cache[drive][int(frame)].astype(np.float32)
        if exact.shape != sample.depth_gt.shape:
            raise ValueError(f"{sample.name}: exact depth {exact.shape} and ground truth "
                             f"{sample.depth_gt.shape} differ in size")
        for kind, pred in exact_depth_maps(exact, cfg).items():
            eigen[kind].add(sample.depth_gt, pred, sample.name)
            if sample.motion_labels is not None:
                regions[kind].add(sample.depth_gt, pred, sample.motion_labels, sample.name)
        mask = valid_mask(sample.depth_gt, ev.min_depth, ev.max_depth, True) & (exact > 0)
        ratio = exact[mask] / sample.depth_gt[mask]
        disagree += int(((ratio > DISAGREEMENT) | (ratio < 1 / DISAGREEMENT)).sum())
        total += int(mask.sum())
    args = {"bootstrap_samples": bootstrap_samples, "seed": seed}
    return {
        "eigen": {kind: {**eigen[kind].summary(**args), "crop": list(EIGEN_CROP)} for kind in FLOOR_KINDS},
        "regions": {kind: regions[kind].summary(**args) if regions[kind].names else None
                    for kind in FLOOR_KINDS},
        "network_size": [int(cfg.train.height), int(cfg.train.width)],
        "velodyne_disagreement": {"share": disagree / total if total else None, "pixels": total,
                                  "ratio_outside": [1 / DISAGREEMENT, DISAGREEMENT]},
    }
