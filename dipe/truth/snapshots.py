"""The paper's Fig. 3 decomposed by motion pattern: where the outlier band's bounds fall on each
pattern's errors as training goes.

The DiPE run saves, for one fixed validation sample, its scale-0 photometric-error maps and the
band's bounds before training, early and at the end (``<run>/snapshots/pe_epochEEE.npz``, see
``dipe.train.snapshots``). The world's truth labels that sample's pixels, so each snapshot splits
into the motion patterns: the share of each pattern's (pixel, source) pairs inside the band, above
its upper bound, and the pattern's median error.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import cv2
import numpy as np

from dipe.data.datasets import build_source
from dipe.truth.frames import read_drive_truth

__all__ = ["snapshot_files", "snapshot_patterns"]


def snapshot_files(run_dir: str | Path) -> list[Path]:
    """The run's Fig. 3 snapshots in epoch order."""
    return sorted((Path(run_dir) / "snapshots").glob("pe_epoch*.npz"))


def _sample_labels(cfg: Any, index: int, height: int, width: int) -> tuple[str, np.ndarray | None]:
    """The sample's split line and its motion labels at ``height x width`` (None for a right-camera
    line: the world's truth labels the left camera only)."""
    source = build_source(cfg, "val", "kitti_eigen_zhou")
    line = source.line(index)
    folder, frame, side = line.fields[0], int(line.fields[1]), line.fields[-1]
    if side != "l":
        return line.text, None
    motion = read_drive_truth(cfg, folder.split("/")[-1], ("motion",), line.where())["motion"][frame]
    return line.text, cv2.resize(motion.astype(np.uint8), (width, height), interpolation=cv2.INTER_NEAREST)


def snapshot_patterns(cfg: Any, run_dir: str | Path,
                      patterns: Mapping[str, tuple[int, ...]]) -> dict | None:
    """Per snapshot (epoch order) and pattern: ``inside`` (share of the pattern's pairs with
    ``lower bound < P_s < upper bound``), ``above`` (``P_s >= upper bound``), ``median_error``,
    ``pairs``; None when the run saved no snapshot; no snapshots and a ``reason`` when the
    sample is a right-camera frame (``train.snapshot_index`` picks another)."""
    files = snapshot_files(run_dir)
    if not files:
        return None
    rows, sample = [], None
    for path in files:
        with np.load(path, allow_pickle=False) as npz:
            errors, bounds = npz["errors"], npz["bounds"]
            epoch, step, index = int(npz["epoch"]), int(npz["step"]), int(npz["index"])
        if sample is None:
            name, labels = _sample_labels(cfg, index, errors.shape[-2], errors.shape[-1])
            sample = {"index": index, "name": name}
            if labels is None:
                return {"sample": sample, "snapshots": [],
                        "reason": "a right-camera frame: the world's truth labels the left camera"}
        per_pattern = {}
        for pattern, values in patterns.items():
            member = np.isin(labels, values)
            e = errors[:, member]  # (S, pixels of the pattern)
            if e.size == 0:
                per_pattern[pattern] = None
                continue
            per_pattern[pattern] = {"inside": float(((e > bounds[0]) & (e < bounds[1])).mean()),
                                    "above": float((e >= bounds[1]).mean()),
                                    "median_error": float(np.median(e)), "pairs": int(e.size)}
        rows.append({"epoch": epoch, "step": step, "bounds": [float(b) for b in bounds],
                     "patterns": per_pattern})
    return {"sample": sample, "snapshots": rows}
