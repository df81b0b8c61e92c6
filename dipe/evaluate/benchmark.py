"""The KITTI single-image depth benchmark protocol (Table II), pure numpy.

* Images: the benchmark's validation selection (``depth_selection/val_selection_cropped``: 1000
  images of 352×1216 with semi-dense annotated GT on real KITTI), from
  ``dipe.data.eval_samples(cfg, "benchmark")``.
* Valid pixels: every annotated pixel (``gt > 0``), no crop and no depth cap, as the devkit
  evaluates them; the prediction is resized to the GT size (through disparity, see ``eigen``) and
  clamped to ``[min_depth, max_depth]`` (the authors clip their submission at 80 m).
* Scale (monocular models): **one** factor for the whole set, the median of the per-image ratios
  ``median(gt)/median(pred)`` over the first ``benchmark_scale_images`` (1000) images — the
  number Monodepth2 and the paper obtain for the server submission. Stereo/depth models: 1.
* Metrics: ``dipe.metrics.benchmark_errors`` per image (SILog, sqErrorRel, absErrorRel,
  iRMSE, scaled as the devkit reports them), mean over images; the seven Eigen metrics too.

The server evaluates the withheld test set; without it, the numbers here are those of the
validation selection (the same images the scale came from), computed exactly as the devkit would.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dipe.evaluate.bootstrap import bootstrap_intervals, resample_counts
from dipe.evaluate.eigen import Scaling, median_ratio, ratio_stats, resize_prediction, scale_and_clamp
from dipe.metrics import (BENCHMARK_METRICS, DEPTH_METRICS, benchmark_errors_array,
                          depth_errors_array)

__all__ = ["global_scale", "BenchmarkProtocol"]


def global_scale(ratios: np.ndarray, num_images: int) -> float:
    """The benchmark's single scale: median of the first ``num_images`` per-image ratios."""
    ratios = np.asarray(ratios, dtype=np.float64)
    if ratios.size == 0:
        raise ValueError("benchmark scale: no per-image ratio to take the median of")
    return float(np.median(ratios[:num_images]))


@dataclass
class BenchmarkProtocol:
    """Collects the valid pixels of each image; ``summary()`` scales once and evaluates.

    Memory: only the valid pixels are kept (gt and resized prediction, float32).
    """

    scaling: Scaling = "median"
    scale_images: int = 1000
    min_depth: float = 1e-3
    max_depth: float = 80.0
    gt_values: list[np.ndarray] = field(default_factory=list)
    pred_values: list[np.ndarray] = field(default_factory=list)
    ratios: list[float] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    without_gt: list[str] = field(default_factory=list)

    def add(self, gt: np.ndarray, pred: np.ndarray, name: str = "") -> None:
        gt = np.asarray(gt, dtype=np.float32)
        mask = gt > 0
        if not mask.any():
            self.without_gt.append(name)
            return
        g = gt[mask]
        p = resize_prediction(pred, gt.shape)[mask]
        self.gt_values.append(g)
        self.pred_values.append(p)
        self.ratios.append(median_ratio(g, p))
        self.names.append(name)

    def summary(self, bootstrap_samples: int = 0, confidence: float = 0.95,
                seed: int = 0) -> dict:
        if not self.names:
            raise ValueError("benchmark protocol: no image with ground truth was evaluated")
        scale = 1.0
        used = 0
        if self.scaling == "median":
            used = min(self.scale_images, len(self.ratios))
            scale = global_scale(np.array(self.ratios), used)
        bench, eigen = [], []
        for g, p in zip(self.gt_values, self.pred_values):
            q = scale_and_clamp(p, scale, self.min_depth, self.max_depth)
            bench.append(benchmark_errors_array(g, q))
            eigen.append(depth_errors_array(g, q))
        bench, eigen = np.stack(bench), np.stack(eigen)
        out = {
            "metrics": dict(zip(BENCHMARK_METRICS, bench.mean(axis=0).tolist())),
            "depth_metrics": dict(zip(DEPTH_METRICS, eigen.mean(axis=0).tolist())),
            "scale": scale,
            "scale_images": used,
            "ratios": ratio_stats(np.array(self.ratios[:used])) if used else None,
            "num_images": len(self.names),
            "num_pixels": int(sum(len(g) for g in self.gt_values)),
            "images_without_gt": list(self.without_gt),
        }
        if bootstrap_samples > 0:
            counts = resample_counts(len(self.names), bootstrap_samples, seed)
            b = bootstrap_intervals(bench, None, bootstrap_samples, confidence, counts=counts)
            e = bootstrap_intervals(eigen, None, bootstrap_samples, confidence, counts=counts)
            out["intervals"] = {k: b[i].tolist() for i, k in enumerate(BENCHMARK_METRICS)}
            out["depth_intervals"] = {k: e[i].tolist() for i, k in enumerate(DEPTH_METRICS)}
        return out
