"""Depth evaluation inside region masks (Table IV: motion patterns; Table VI: Cityscapes objects).

Per image (the DiPE authors' protocol):

1. the prediction is resized to the GT size as in ``eigen``; the evaluated pixels are the Eigen
   protocol's (GT in ``(min_depth, max_depth)``, inside the Garg/Eigen crop when ``crop``) — the
   paper's region amounts (11,379k + 438k pixels over 697 images) are those of the Eigen mask;
2. for monocular models, one scale per image: ``median(gt)/median(pred)`` over the **background**
   pixels only (dynamic pixels are unreliable for the scale), applied to every region; an image
   without any valid background pixel falls back to all its valid pixels and is listed in
   ``scale_fallback_images``;
3. clamp to ``[min_depth, max_depth]``, then the seven metrics over each region's pixels;
4. each region's metrics averaged over images **weighted by the image's pixel count in the
   region**; images with no pixel in the region are skipped. ``amount`` is the region's pixel
   count over all images, ``percent`` its share of all evaluated pixels;
5. ``bias``: the direction of the region's errors after the same scaling and clamping
   (:func:`dipe.evaluate.bias.signed_bias`, + = too far), over its pixels pooled across images.

A region is a named set of label values: ``KITTI_REGIONS`` for the motion-pattern labels (0
background with static objects, 1 similar, 2 dissimilar, 3 slow, 4 pedestrian, 5 cyclist;
"dynamic" = 1–5) and ``dipe.evaluate.cityscapes.CITYSCAPES_REGIONS``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from dipe.evaluate.bias import log_ratios, signed_bias
from dipe.evaluate.bootstrap import bootstrap_intervals, resample_counts
from dipe.evaluate.eigen import (Scaling, median_ratio, ratio_stats, resize_prediction,
                                 scale_and_clamp, valid_mask)
from dipe.metrics import DEPTH_METRICS, depth_errors_array

__all__ = ["KITTI_REGIONS", "BACKGROUND", "weighted_region_mean", "RegionProtocol"]

BACKGROUND = "background"

KITTI_REGIONS: dict[str, tuple[int, ...]] = {
    "background": (0,),
    "dynamic": (1, 2, 3, 4, 5),
    "similar": (1,),
    "dissimilar": (2,),
    "slow": (3,),
    "pedestrian": (4,),
    "cyclist": (5,),
}
"""Table IV's regions as sets of motion-pattern label values, in the table's order."""


def weighted_region_mean(errors: Sequence[np.ndarray | None],
                         counts: Sequence[int]) -> np.ndarray | None:
    """Pixel-count-weighted mean of per-image metrics, skipping images without region pixels.

    ``errors``: per image a (M,) metric array, or None when the image has no pixel in the region;
    ``counts``: per image the number of region pixels (its weight). Returns (M,) or None when no
    image has a pixel in the region.
    """
    rows = [(e, c) for e, c in zip(errors, counts) if e is not None and c > 0]
    if not rows:
        return None
    values = np.stack([e for e, _ in rows])
    weights = np.array([c for _, c in rows], dtype=np.float64)
    return (weights[:, None] * values).sum(axis=0) / weights.sum()


@dataclass
class RegionProtocol:
    """Accumulates images for region-wise evaluation; ``summary()`` gives each region's numbers.

    ``regions``: name -> label values (the first must be the background, which sets the scale).
    Feed ``add(gt (H,W) metres 0 = none, pred (h,w) depth, labels (H,W) ints)``.
    """

    regions: Mapping[str, tuple[int, ...]] = field(default_factory=lambda: dict(KITTI_REGIONS))
    scaling: Scaling = "median"
    min_depth: float = 1e-3
    max_depth: float = 80.0
    crop: bool = True
    errors: dict[str, list] = field(default_factory=dict)
    counts: dict[str, list] = field(default_factory=dict)
    ratios: list[float] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    pixels: list[int] = field(default_factory=list)
    scale_fallback: list[str] = field(default_factory=list)
    without_gt: list[str] = field(default_factory=list)
    ratios_log: dict[str, list] = field(default_factory=dict)  # per region, per image log(pred/gt)

    def __post_init__(self) -> None:
        if BACKGROUND not in self.regions:
            raise ValueError(f"regions {list(self.regions)}: need a {BACKGROUND!r} region for the scale")
        self.regions = {k: tuple(int(v) for v in vals) for k, vals in self.regions.items()}
        for name in self.regions:
            self.errors.setdefault(name, [])
            self.counts.setdefault(name, [])
            self.ratios_log.setdefault(name, [])

    def add(self, gt: np.ndarray, pred: np.ndarray, labels: np.ndarray, name: str = "") -> None:
        gt = np.asarray(gt, dtype=np.float32)
        labels = np.asarray(labels)
        if labels.shape != gt.shape:
            raise ValueError(f"{name or 'image'}: region labels {labels.shape} differ from the "
                             f"ground truth's size {gt.shape}")
        mask = valid_mask(gt, self.min_depth, self.max_depth, self.crop)
        if not mask.any():
            self.without_gt.append(name)
            return
        gt_values = gt[mask].astype(np.float64)
        pred_values = resize_prediction(pred, gt.shape)[mask].astype(np.float64)
        label_values = labels[mask]
        scale = 1.0
        if self.scaling == "median":
            background = np.isin(label_values, self.regions[BACKGROUND])
            if background.any():
                scale = median_ratio(gt_values[background], pred_values[background])
            else:
                scale = median_ratio(gt_values, pred_values)
                self.scale_fallback.append(name)
            self.ratios.append(scale)
        pred_values = scale_and_clamp(pred_values, scale, self.min_depth, self.max_depth)
        for region, values in self.regions.items():
            inside = np.isin(label_values, values)
            n = int(inside.sum())
            self.counts[region].append(n)
            self.errors[region].append(
                depth_errors_array(gt_values[inside], pred_values[inside]) if n else None)
            if n:
                self.ratios_log[region].append(log_ratios(gt_values[inside], pred_values[inside]))
        self.names.append(name)
        self.pixels.append(int(mask.sum()))

    def summary(self, bootstrap_samples: int = 0, confidence: float = 0.95,
                seed: int = 0) -> dict:
        """Per region ``metrics``, ``intervals``, ``amount``, ``percent``, ``num_images``, ``bias``;
        plus the scale ratios, ``num_images`` and ``total_pixels``."""
        if not self.names:
            raise ValueError("region protocol: no image with valid ground truth was evaluated")
        n_images = len(self.names)
        total = int(sum(self.pixels))  # every evaluated pixel, whatever its label
        counts_matrix = (resample_counts(n_images, bootstrap_samples, seed)
                         if bootstrap_samples > 0 else None)
        regions = {}
        for region in self.regions:
            errors, counts = self.errors[region], self.counts[region]
            mean = weighted_region_mean(errors, counts)
            amount = int(sum(counts))
            entry = {
                "metrics": None if mean is None else dict(zip(DEPTH_METRICS, mean.tolist())),
                "amount": amount,
                "percent": 100.0 * amount / total if total else 0.0,
                "num_images": int(sum(1 for c in counts if c > 0)),
                "bias": (signed_bias(np.concatenate(self.ratios_log[region]))
                         if self.ratios_log[region] else None),
            }
            if counts_matrix is not None and mean is not None:
                values = np.stack([e if e is not None else np.zeros(len(DEPTH_METRICS))
                                   for e in errors])
                intervals = bootstrap_intervals(values, np.array(counts, dtype=np.float64),
                                                bootstrap_samples, confidence, counts=counts_matrix)
                entry["intervals"] = {k: intervals[i].tolist() for i, k in enumerate(DEPTH_METRICS)}
            regions[region] = entry
        return {
            "regions": regions,
            "num_images": n_images,
            "total_pixels": int(total),
            "ratios": ratio_stats(np.array(self.ratios)) if self.scaling == "median" else None,
            "scale_fallback_images": list(self.scale_fallback),
            "images_without_gt": list(self.without_gt),
        }
