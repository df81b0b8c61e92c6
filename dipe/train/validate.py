"""Validation during training: depth metrics on the fixed validation subset, for model selection
and the curves; where the split has no depth ground truth (KITTI odometry), the objective's loss
there instead.

Metrics follow the Eigen protocol's rules without its crop: the prediction is resized to the
ground truth's size, only pixels with GT in (min_depth, max_depth] count, monocular predictions are
median-scaled per image (stereo and depth-supervised ones are metric already), predictions are
clamped to [min_depth, max_depth], and the per-image metrics (``dipe.metrics.depth_errors``, the
evaluator's) are averaged over images.
"""

from __future__ import annotations

from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import torch
import torch.nn.functional as F
from torch.utils.data import default_collate
from tqdm import tqdm

__all__ = ["collate", "image_depth_errors", "validate"]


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
                       min_depth: float = 1e-3, max_depth: float = 80.0) -> dict[str, float] | None:
    """Metrics of one image: ``depth_gt`` (H0,W0) metres (0 = none), ``pred`` (H,W) at network
    resolution (resized here). None when the image has no valid ground truth."""
    gt = depth_gt.reshape(depth_gt.shape[-2:]).float()
    pred = F.interpolate(pred.reshape(1, 1, *pred.shape[-2:]).float(), size=gt.shape,
                         mode="bilinear", align_corners=False)[0, 0]
    valid = (gt > min_depth) & (gt <= max_depth)
    if not bool(valid.any()):
        return None
    from dipe.metrics import depth_errors

    g = gt[valid].double().cpu().numpy()
    p = pred[valid].double().cpu().numpy()
    if median_scaling:
        p = p * (np.median(g) / max(np.median(p), 1e-12))
    return depth_errors(g, np.clip(p, min_depth, max_depth))


@torch.no_grad()
def validate(module: Any, batches: Iterable[Mapping[str, Any]], device: torch.device, *,
             median_scaling: bool, min_depth: float = 1e-3, max_depth: float = 80.0,
             total: int | None = None, progress: bool = True) -> dict[str, float]:
    """Mean depth metrics over ``batches`` (collated validation items with ``"depth_gt"``, list or
    (B,1,H0,W0)), or the mean objective ``"loss"`` where items have no ``"depth_gt"``.
    ``module`` is the unwrapped training module; it is put in eval mode and back in train mode
    afterwards."""
    from dipe.train.tasks import to_device

    was_training = module.training
    module.eval()
    sums: dict[str, float] = {}
    images = 0
    loss_sum, loss_count = 0.0, 0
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
                                            min_depth, max_depth)
                if errors is None:
                    continue
                images += 1
                for key, value in errors.items():
                    sums[key] = sums.get(key, 0.0) + value
    finally:
        module.train(was_training)
    metrics = {key: value / images for key, value in sums.items()}
    if loss_count:
        metrics["loss"] = loss_sum / loss_count
    return metrics
