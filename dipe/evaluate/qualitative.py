"""Predictions of several trained variants on the same test images, for the qualitative grids
(the paper's Figs. 4, 5, 7): pick images, run every variant's depth network on them.

Picking is deterministic: the first ``count`` images in split order, or, with ``prefer_label``
(a motion-pattern label, e.g. 2 = dissimilar/oncoming), the ``count`` images with the most
pixels of that label (ties in split order).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ["QualitativeSample", "pick_samples", "predict_samples"]


@dataclass(frozen=True)
class QualitativeSample:
    """One test image with ``predictions`` label -> (h,w) depth at network resolution."""

    name: str
    image: np.ndarray
    depth_gt: np.ndarray
    predictions: Mapping[str, np.ndarray]
    label_pixels: int | None = None


def pick_samples(samples: Sequence[Any], count: int, prefer_label: int | None = None) -> list[Any]:
    """``count`` samples (see the module docstring); ``samples`` are :class:`EvalSample` s."""
    if count < 1:
        raise ValueError(f"count must be >= 1, got {count}")
    if prefer_label is None:
        return list(samples[:count])
    scored = []
    for index, sample in enumerate(samples):
        if sample.motion_labels is None:
            raise ValueError(f"{sample.name}: no motion labels to pick label {prefer_label} by")
        scored.append((-int((sample.motion_labels == prefer_label).sum()), index))
    return [samples[i] for _, i in sorted(scored)[:count]]


def predict_samples(cfgs: Mapping[str, Any], protocol: str = "eigen", count: int = 3,
                    prefer_label: int | None = None) -> list[QualitativeSample]:
    """Run each variant (label -> resolved config, all on the same test split) on the picked
    images. A variant without a checkpoint raises FileNotFoundError naming it."""
    from dipe.data import eval_samples
    from dipe.evaluate.predict import load_variant, predict_depths

    if not cfgs:
        raise ValueError("predict_samples: no variants given")
    first = next(iter(cfgs.values()))
    picked = pick_samples(list(eval_samples(first, protocol)), count, prefer_label)
    predictions: dict[str, list[np.ndarray]] = {}
    for label, cfg in cfgs.items():
        loaded = load_variant(cfg, "cpu")
        predictions[label] = predict_depths(loaded.depth, [s.image for s in picked],
                                            loaded.height, loaded.width, loaded.device)
    out = []
    for i, sample in enumerate(picked):
        pixels = (None if prefer_label is None or sample.motion_labels is None
                  else int((sample.motion_labels == prefer_label).sum()))
        out.append(QualitativeSample(sample.name, sample.image, sample.depth_gt,
                                     {label: preds[i] for label, preds in predictions.items()},
                                     pixels))
    return out
