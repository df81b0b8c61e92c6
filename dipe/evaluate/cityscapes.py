"""The Cityscapes protocol (Table VI): objects and background from the ``gtFine`` label ids.

The path of one test image, as the paper and the authors' code do it:

* ``dipe.data.eval_samples(cfg, "cityscapes")`` yields the image and GT with the bottom quarter
  (the ego car's bonnet and the logo; 256 of 1024 rows on the real data) already removed, so the
  crop is 768×2048 on real data;
* the network sees the crop resized to ``cfg.train.width × cfg.train.height`` (512×192 on the paper
  profile) through ``dipe.data.prepare_image``;
* the predicted depth is upsampled to the crop size (the GT size) as in the Eigen protocol
  (through disparity, bilinear);
* GT depth comes from the disparity PNG (``d = (p − 1)/256`` for p > 0, depth = baseline · f_x / d),
  computed by the reader; valid pixels: ``min_depth < gt < max_depth`` (1e-3, 80 m), **no** Eigen
  crop (the authors' Cityscapes evaluation has none);
* objects = label ids 24–32 by default (person, rider, car, truck, bus, caravan, trailer, train,
  motorcycle: the authors' released code tests ``23 < id < 33`` and so leaves out bicycle, 33 —
  what the paper's table measured); ``evaluate.cityscapes_objects: text`` takes the paper's list,
  24–33. The metrics JSON records the ids used. Background = every other id;
* the monocular scale per image from background pixels only (as Table IV), then the region
  machinery of ``dipe.evaluate.regions``.
"""

from __future__ import annotations

import numpy as np

from dipe.data.cityscapes import OBJECT_LABEL_IDS

__all__ = ["OBJECT_LABEL_IDS", "CITYSCAPES_REGIONS", "object_labels"]

CITYSCAPES_REGIONS: dict[str, tuple[int, ...]] = {"background": (0,), "objects": (1,)}
"""Table VI's regions over the labels of ``object_labels``."""


def object_labels(semantic: np.ndarray, object_ids: tuple[int, ...] = OBJECT_LABEL_IDS["code"]) -> np.ndarray:
    """(H,W) uint8: 1 where ``semantic`` (labelIds) is one of ``object_ids``, 0 elsewhere."""
    semantic = np.asarray(semantic)
    if semantic.ndim != 2:
        raise ValueError(f"object_labels: expected a (H,W) labelIds map, got shape {semantic.shape}")
    return np.isin(semantic, object_ids).astype(np.uint8)
