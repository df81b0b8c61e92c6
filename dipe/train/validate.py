"""Validation during training: depth metrics on the fixed validation subset, for model selection
and the curves; where the split has no depth ground truth (KITTI odometry), the objective's loss
there instead.

Metrics follow the evaluator's Eigen rules, imported from it (``dipe.evaluate.eigen`` and
``dipe.metrics``), not re-implemented: the prediction is resized to the ground truth's size through
its disparity, pixels count where ``min_depth < gt < max_depth`` (``evaluate.min_depth``,
``evaluate.max_depth``: 1e-3 and 80 m) inside the Garg/Eigen crop (KITTI; the Cityscapes
evaluation has no crop), monocular predictions are median-scaled per image (stereo and
depth-supervised ones are metric already), then clamped to [min_depth, max_depth]; the per-image
metrics are averaged over images.

On the synthetic world the validation items also carry the exact depth and the motion-pattern
labels of the target (``truth_depth``, ``motion_gt``): the curves then show, per motion pattern
of :data:`VALIDATION_PATTERNS`, the abs rel and the signed median log ratio (+ = too far) against
the exact depth, scaled as the region protocol scales (one median ratio per image over the
background; :class:`dipe.evaluate.regions.RegionProtocol`), as ``<pattern>/abs_rel`` and
``<pattern>/bias``. These are logged, never used to select a checkpoint.
"""

from __future__ import annotations

from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import torch
from torch.utils.data import default_collate
from tqdm import tqdm

__all__ = ["VALIDATION_PATTERNS", "collate", "image_depth_errors", "pattern_metrics", "validate"]

VALIDATION_PATTERNS = ("background", "dynamic", "similar", "dissimilar")
"""The motion patterns of Table IV whose curves validation logs (regions of ``KITTI_REGIONS``)."""


def collate(items: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """``default_collate``, except that tensors whose shapes differ between items (``depth_gt`` of
    different calibration days) stay a list of tensors."""
    out: dict[str, Any] = {}
    for key in items[0]:
        values = [item[key] for item in items]
        if (isinstance(values[0], torch.Tensor)
                and any(v.shape != values[0].shape for v in values[1:])):
            out[key] = values
        else:
            out[key] = default_collate(values)
    return out


def image_depth_errors(depth_gt: torch.Tensor, pred: torch.Tensor, median_scaling: bool,
                       min_depth: float = 1e-3, max_depth: float = 80.0,
                       crop: bool = True, depth_scale: float = 1.0) -> dict[str, float] | None:
    """Metrics of one image by the evaluator's Eigen rules: ``depth_gt`` (H0,W0) metres (0 =
    none), ``pred`` (H,W) depth at network resolution (resized here), multiplied by the model's
    fixed ``depth_scale`` first (:func:`dipe.evaluate.eigen.depth_scale_factor`: 5.4 for
    Monodepth2-convention stereo). None when the image has no valid ground truth."""
    from dipe.evaluate.eigen import median_ratio, resize_prediction, scale_and_clamp, valid_mask
    from dipe.metrics import depth_errors

    gt = depth_gt.reshape(depth_gt.shape[-2:]).double().cpu().numpy()
    depth = resize_prediction(pred.reshape(pred.shape[-2:]).float().cpu().numpy(), gt.shape)
    valid = valid_mask(gt, min_depth, max_depth, crop=crop)
    if not valid.any():
        return None
    g, p = gt[valid], depth[valid].astype(np.float64) * depth_scale
    scale = median_ratio(g, p) if median_scaling else 1.0
    return depth_errors(g, scale_and_clamp(p, scale, min_depth, max_depth))


def pattern_metrics(protocol: Any) -> dict[str, float]:
    """``<pattern>/abs_rel`` and ``<pattern>/bias`` (median log ratio) of a fed RegionProtocol;
    a pattern without pixels is left out."""
    out: dict[str, float] = {}
    for name, entry in protocol.summary()["regions"].items():
        if entry["metrics"] is None:
            continue
        out[f"{name}/abs_rel"] = float(entry["metrics"]["abs_rel"])
        out[f"{name}/bias"] = float(entry["bias"]["median_log_ratio"])
    return out


@torch.no_grad()
def validate(module: Any, batches: Iterable[Mapping[str, Any]], device: torch.device, *,
             median_scaling: bool, min_depth: float = 1e-3, max_depth: float = 80.0,
             crop: bool = True, depth_scale: float = 1.0, total: int | None = None,
             progress: bool = True) -> dict[str, float]:
    """Mean depth metrics over ``batches`` (collated validation items with ``"depth_gt"``, list or
    (B,1,H0,W0)), or the mean objective ``"loss"`` where items have no ``"depth_gt"``.
    ``module`` is the unwrapped training module; it is put in eval mode and back in train mode
    afterwards. Items with ``truth_depth`` and ``motion_gt`` add the per-pattern metrics
    (:func:`pattern_metrics`)."""
    from dipe.evaluate.regions import KITTI_REGIONS, RegionProtocol
    from dipe.train.tasks import to_device

    was_training = module.training
    module.eval()
    sums: dict[str, float] = {}
    images = 0
    loss_sum, loss_count = 0.0, 0
    patterns = RegionProtocol(regions={name: KITTI_REGIONS[name] for name in VALIDATION_PATTERNS},
                              scaling="median" if median_scaling else "none",
                              min_depth=min_depth, max_depth=max_depth, crop=crop)
    try:
        for batch in tqdm(batches, total=total, desc="validate", leave=False, disable=not progress):
            batch = to_device(batch, device)
            n = batch["color_aug"].shape[0]
            if "depth_gt" not in batch:  # no ground truth: the objective is the measure
                loss_sum += float(module(batch, outlier_enabled=True).loss) * n
                loss_count += n
                continue
            pred = module.depth.predict_depth(batch["color_aug"][:, 0])
            for b in range(n):
                errors = image_depth_errors(batch["depth_gt"][b], pred[b], median_scaling,
                                            min_depth, max_depth, crop, depth_scale)
                if errors is None:
                    continue
                images += 1
                for key, value in errors.items():
                    sums[key] = sums.get(key, 0.0) + value
                if "motion_gt" in batch:
                    depth = pred[b].reshape(pred.shape[-2:]).float().cpu().numpy() * depth_scale
                    patterns.add(batch["truth_depth"][b][0].cpu().numpy(), depth,
                                 batch["motion_gt"][b][0].cpu().numpy())
    finally:
        module.train(was_training)
    metrics = {key: value / images for key, value in sums.items()}
    if patterns.names:
        metrics.update(pattern_metrics(patterns))
    if loss_count:
        metrics["loss"] = loss_sum / loss_count
    return metrics
