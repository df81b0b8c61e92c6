"""``python -m dipe truth``: the mechanism, the evaluation floor and Fig. 3 by pattern, one JSON.

Writes ``<results>/metrics/truth/<profile>.json`` (atomically):

- ``mechanism``: per split (``test``: the Eigen test frames; ``train``: frames of the training
  split) the :class:`dipe.truth.mechanism.MechanismAccumulator` summary at the true depth and
  ego-motion;
- ``floor``: :func:`dipe.truth.floor.evaluation_floor`;
- ``training``: :func:`dipe.truth.snapshots.snapshot_patterns` of the ``dipe`` run (None before
  it has trained).

A profile on real data (``data.synthetic: false``) has no truth: the file then says so.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from dipe.truth.floor import evaluation_floor
from dipe.truth.frames import truth_frames
from dipe.truth.mechanism import PATTERNS, MechanismAccumulator
from dipe.truth.snapshots import snapshot_patterns

__all__ = ["TRAIN_FRAMES", "truth_metrics_path", "measure"]

TRAIN_FRAMES = 120
"""Frames of the training split measured (spread evenly over its drives)."""


def truth_metrics_path(cfg: Any) -> Path:
    return Path(cfg.results_dir) / "metrics" / "truth" / f"{cfg.profile}.json"


def _mechanism(cfg: Any, split: str, max_frames: int, progress: bool) -> dict:
    accumulator = MechanismAccumulator(float(cfg.method.outlier_lower), float(cfg.method.outlier_upper),
                                       float(cfg.method.alpha))
    frames = truth_frames(cfg, split, max_frames)
    if progress:
        from tqdm import tqdm

        frames = tqdm(frames, desc=f"truth {split}", unit="frame", leave=False)
    for frame in frames:
        accumulator.add(frame)
    return accumulator.summary(int(cfg.evaluate.bootstrap_samples))


def measure(cfg: Any, write: bool = True, progress: bool = True, train_frames: int = TRAIN_FRAMES) -> dict:
    """Everything of the module docstring for ``cfg``'s profile; written when ``write``."""
    if not cfg.data.synthetic:
        result = {"profile": cfg.profile, "skipped": True,
                  "reason": "data.synthetic is false: real data carry no dense truth"}
    else:
        if cfg.train.cpu_threads:
            torch.set_num_threads(int(cfg.train.cpu_threads))
        run_dir = Path(cfg.base_dir) / cfg.paths.runs / cfg.profile / "dipe"
        result = {
            "profile": cfg.profile,
            "resolution": [int(cfg.train.height), int(cfg.train.width)],
            "frames": [int(f) for f in cfg.method.frames],
            "mechanism": {"test": _mechanism(cfg, "test", 0, progress),
                          "train": _mechanism(cfg, "train", train_frames, progress)},
            "floor": evaluation_floor(cfg, int(cfg.evaluate.bootstrap_samples)),
            "training": snapshot_patterns(cfg, run_dir, PATTERNS),
        }
    if write:
        from dipe.io import atomic_write_json

        atomic_write_json(truth_metrics_path(cfg), result)
    return result
