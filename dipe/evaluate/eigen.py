"""The Eigen-split protocol (Tables I and III), pure numpy.

Per test image, in this order (the protocol of Monodepth2 / the DiPE authors, to the letter):

1. the predicted depth is resized to the ground-truth size — as *disparity*: ``1/depth`` is resized
   bilinearly (OpenCV ``INTER_LINEAR``) and inverted back, as those evaluations resize the
   network's disparity;
2. pixels count where ``min_depth < gt < max_depth`` (1e-3 and 80 m) inside the Garg/Eigen crop,
   rows ``int(0.40810811·H) : int(0.99189189·H)`` and columns ``int(0.03594771·W) :
   int(0.96405229·W)`` (on 375×1242: rows 153:371, columns 44:1197);
3. monocular models are scaled per image by ``median(gt) / median(pred)`` over those pixels
   (stereo- and depth-trained models are not scaled, see ``scaling_for``);
4. the scaled prediction is clamped to ``[min_depth, max_depth]``;
5. the seven metrics of ``dipe.metrics.depth_errors`` per image, then the plain mean
   over images. The per-image ratios' median and spread are reported.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np

from dipe.evaluate.bootstrap import bootstrap_intervals
from dipe.metrics import DEPTH_METRICS, depth_errors_array
from dipe.nets.units import STEREO_SCALE_FACTOR, depth_scale_factor  # re-exported

__all__ = [
    "EIGEN_CROP",
    "Scaling",
    "scaling_for",
    "STEREO_SCALE_FACTOR",
    "depth_scale_factor",
    "eigen_crop",
    "resize_prediction",
    "valid_mask",
    "median_ratio",
    "scale_and_clamp",
    "ratio_stats",
    "EigenProtocol",
]

EIGEN_CROP: tuple[float, float, float, float] = (0.40810811, 0.99189189, 0.03594771, 0.96405229)
"""Garg/Eigen crop as fractions of the image: top, bottom, left, right."""

Scaling = Literal["median", "none"]


def scaling_for(supervision: str) -> Scaling:
    """How predictions of a model trained with ``supervision`` are scaled before evaluation.

    ``mono``: per-image median scaling (monocular video has no metric scale). ``stereo``: none,
    the depth is multiplied by the fixed ``depth_scale_factor`` instead. ``depth``: none, the model
    regresses metric depth.
    """
    if supervision == "mono":
        return "median"
    if supervision in ("stereo", "depth"):
        return "none"
    raise ValueError(f"method.supervision = {supervision!r}: expected mono, stereo or depth")


def eigen_crop(height: int, width: int) -> tuple[slice, slice]:
    """Row and column slices of the Garg/Eigen crop of an ``height``×``width`` map."""
    top, bottom, left, right = EIGEN_CROP
    return (slice(int(top * height), int(bottom * height)),
            slice(int(left * width), int(right * width)))


def resize_prediction(depth: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Resize a depth map (h,w) to ``shape`` (H,W) through its disparity; float32 (H,W).

    ``1/depth`` is resized bilinearly and inverted back (how the reference evaluations resize the
    network's disparity). ``depth`` must be > 0.
    """
    depth = np.asarray(depth, dtype=np.float32)
    if depth.ndim != 2:
        raise ValueError(f"resize_prediction: expected a (h,w) depth map, got shape {depth.shape}")
    height, width = int(shape[0]), int(shape[1])
    if depth.shape == (height, width):
        return depth
    disparity = cv2.resize(np.ascontiguousarray(1.0 / depth), (width, height),
                           interpolation=cv2.INTER_LINEAR)
    return 1.0 / disparity


def valid_mask(gt: np.ndarray, min_depth: float, max_depth: float, crop: bool = True) -> np.ndarray:
    """Boolean (H,W): ground truth in ``(min_depth, max_depth)`` and, if ``crop``, in the Eigen crop."""
    mask = (gt > min_depth) & (gt < max_depth)
    if crop:
        rows, cols = eigen_crop(*gt.shape)
        cropped = np.zeros_like(mask)
        cropped[rows, cols] = mask[rows, cols]
        mask = cropped
    return mask


def median_ratio(gt_values: np.ndarray, pred_values: np.ndarray) -> float:
    """``median(gt) / median(pred)`` of the selected pixels (SfMLearner's median scaling)."""
    if len(gt_values) == 0:
        raise ValueError("median_ratio: no valid pixels to take the medians of")
    return float(np.median(gt_values) / np.median(pred_values))


def scale_and_clamp(pred_values: np.ndarray, scale: float, min_depth: float,
                    max_depth: float) -> np.ndarray:
    """``clip(pred · scale, min_depth, max_depth)`` — the clamp comes *after* the scaling."""
    return np.clip(np.asarray(pred_values, dtype=np.float64) * scale, min_depth, max_depth)


def ratio_stats(ratios: np.ndarray) -> dict[str, float | int]:
    """Median and spread of per-image scale ratios: ``median``, ``std`` and ``std_normalized``
    (``std(ratios / median)``, the figure Monodepth2 prints), ``mean``, ``count``."""
    ratios = np.asarray(ratios, dtype=np.float64)
    if ratios.size == 0:
        return {"count": 0}
    med = float(np.median(ratios))
    return {"median": med, "mean": float(np.mean(ratios)), "std": float(np.std(ratios)),
            "std_normalized": float(np.std(ratios / med)), "count": int(ratios.size)}


@dataclass
class EigenProtocol:
    """Accumulates images under the Eigen protocol; ``summary()`` gives the table's numbers.

    ``scaling``: ``"median"`` (per-image) or ``"none"``; ``crop``: apply the Garg/Eigen crop.
    Feed images with ``add(gt (H,W) metres 0 = none, pred (h,w) depth)``.
    """

    scaling: Scaling = "median"
    min_depth: float = 1e-3
    max_depth: float = 80.0
    crop: bool = True
    errors: list[np.ndarray] = field(default_factory=list)
    ratios: list[float] = field(default_factory=list)
    pixels: list[int] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    without_gt: list[str] = field(default_factory=list)

    def add(self, gt: np.ndarray, pred: np.ndarray, name: str = "") -> np.ndarray | None:
        """Evaluate one image; returns its (7,) metrics, or None when it has no valid GT pixel
        (such an image is recorded in ``without_gt`` and left out of the mean)."""
        gt = np.asarray(gt, dtype=np.float32)
        if gt.ndim != 2:
            raise ValueError(f"{name or 'image'}: expected a (H,W) ground-truth map, got {gt.shape}")
        mask = valid_mask(gt, self.min_depth, self.max_depth, self.crop)
        if not mask.any():
            self.without_gt.append(name)
            return None
        gt_values = gt[mask].astype(np.float64)
        pred_values = resize_prediction(pred, gt.shape)[mask].astype(np.float64)
        scale = 1.0
        if self.scaling == "median":
            scale = median_ratio(gt_values, pred_values)
            self.ratios.append(scale)
        pred_values = scale_and_clamp(pred_values, scale, self.min_depth, self.max_depth)
        errors = depth_errors_array(gt_values, pred_values)
        self.errors.append(errors)
        self.pixels.append(int(mask.sum()))
        self.names.append(name)
        return errors

    def summary(self, bootstrap_samples: int = 0, confidence: float = 0.95,
                seed: int = 0) -> dict:
        """``metrics`` (mean over images), ``intervals`` (bootstrap over images, [lo, hi]),
        ``num_images``, ``num_pixels``, ``ratios`` (median and spread) and ``images_without_gt``."""
        if not self.errors:
            raise ValueError("Eigen protocol: no image with valid ground truth was evaluated")
        per_image = np.stack(self.errors)
        out = {
            "metrics": dict(zip(DEPTH_METRICS, per_image.mean(axis=0).tolist())),
            "num_images": len(self.errors),
            "num_pixels": int(sum(self.pixels)),
            "images_without_gt": list(self.without_gt),
            "ratios": ratio_stats(np.array(self.ratios)) if self.scaling == "median" else None,
        }
        if bootstrap_samples > 0:
            intervals = bootstrap_intervals(per_image, None, bootstrap_samples, confidence, seed)
            out["intervals"] = {k: intervals[i].tolist() for i, k in enumerate(DEPTH_METRICS)}
        return out
