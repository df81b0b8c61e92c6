"""The paper's mechanism measured on the world's frames at the true depth and ego-motion.

Per frame (:class:`dipe.truth.frames.TruthFrame`): the masks' decisions at the truth (what each
keeps of each motion pattern, and how well the outlier band finds the moving and occluded pairs),
and every region's photometric optimum ``s*`` (each moving object instance; the frame's static
background as one region). :class:`MechanismAccumulator` pools frames into the numbers the
motion-pattern stage reports.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from dipe.evaluate.regions import KITTI_REGIONS
from dipe.truth.frames import TruthFrame
from dipe.truth.kept import MASK_NAMES, detection_counts, kept_counts, mask_decisions, share_interval
from dipe.truth.optimum import SCALE_GRID, optimum_scales, region_curves, summarise_optima
from dipe.truth.reprojection import identity_errors, reproject

__all__ = ["SKY_DEPTH", "PATTERNS", "MechanismAccumulator", "frame_regions"]

SKY_DEPTH = 1.0e4
"""Depth (m) given to pixels without a surface (the sky) for warping: a rotation-only warp."""

PATTERNS: dict[str, tuple[int, ...]] = dict(KITTI_REGIONS)
"""Table IV's regions as motion-pattern label values (``dipe.evaluate.regions.KITTI_REGIONS``)."""


def frame_regions(motion: torch.Tensor, instance: torch.Tensor,
                  depth: torch.Tensor) -> tuple[torch.Tensor, list[int]]:
    """The optimum's regions of a frame: (H,W) long region index (-1: none) and each region's
    motion label. Region 0 is the static background with a surface; every (instance, label) of
    a moving pixel is one more region."""
    regions = torch.full_like(motion, -1)
    has_surface = depth > 0
    regions[(motion == 0) & has_surface] = 0
    labels = [0]
    moving = (motion > 0) & has_surface
    keys = torch.unique(instance[moving] * 16 + motion[moving]) if moving.any() else []
    for key in keys.tolist() if len(keys) else []:
        member = moving & (instance * 16 + motion == key)
        regions[member] = len(labels)
        labels.append(int(key % 16))
    return regions, labels


@dataclass
class MechanismAccumulator:
    """Pools frames; ``summary()`` gives per pattern the optimum and the masks' kept shares."""

    lower: float = 1.0
    upper: float = 0.5
    alpha: float = 0.85
    scales: np.ndarray = field(default_factory=lambda: SCALE_GRID.copy())
    kept: dict[str, dict[str, list[tuple[int, int, int, int]]]] = field(default_factory=dict)
    detection: dict[str, list[int]] = field(default_factory=lambda: {
        "above_upper": [0, 0, 0], "outside_band": [0, 0, 0]})
    optima: list[tuple[int, float, int]] = field(default_factory=list)  # (label, s*, pixels)
    frames: int = 0

    @torch.no_grad()
    def add(self, frame: TruthFrame) -> None:
        depth = torch.where(frame.depth > 0, frame.depth, torch.full_like(frame.depth, SKY_DEPTH))
        source_depths = torch.where(frame.source_depths > 0, frame.source_depths,
                                    torch.full_like(frame.source_depths, SKY_DEPTH))
        at_truth = reproject(frame.target, frame.sources, depth, frame.K, frame.transforms,
                             self.alpha, source_depths)
        identity = identity_errors(frame.target, frame.sources, self.alpha)
        decisions = mask_decisions(at_truth.errors, identity, at_truth.grid, self.lower, self.upper)
        for mask, per_pattern in kept_counts(decisions, frame.motion, PATTERNS).items():
            for pattern, counts in per_pattern.items():
                self.kept.setdefault(mask, {}).setdefault(pattern, []).append(counts)
        num_sources = frame.sources.shape[0]
        moving = (frame.motion > 0).expand(1, num_sources, -1, -1)
        inside = decisions["principled"]
        positive = moving | (inside & ~at_truth.visible)
        for name, flagged in (("above_upper", decisions["above_upper"]),
                              ("outside_band", ~decisions["outlier"])):
            counts = detection_counts(flagged, positive, inside)
            self.detection[name] = [a + b for a, b in zip(self.detection[name], counts)]
        regions, labels = frame_regions(frame.motion, frame.instance, frame.depth)
        curves = region_curves(frame.target, frame.sources, depth, frame.K, frame.transforms,
                               regions, len(labels), self.scales, self.alpha)
        best = optimum_scales(curves, self.scales)
        pixels = torch.bincount(regions[regions >= 0], minlength=len(labels)).tolist()
        self.optima += [(label, float(s), int(n)) for label, s, n in zip(labels, best, pixels) if n]
        self.frames += 1

    def summary(self, bootstrap_samples: int = 1000, seed: int = 0) -> dict:
        """Per pattern: ``optimum`` (:func:`summarise_optima`), ``kept`` (per mask the pooled share
        of the pattern's (pixel, source) pairs with its bootstrap interval over frames, and
        ``pixel_share``, the share of its pixels kept for at least one source); ``outlier_detection``:
        precision and recall, against "moving or occluded", of the pairs above the upper bound and
        of all the band drops (pairs outside the source image not counted)."""
        optimum = {}
        for pattern, values in PATTERNS.items():
            rows = [(s, n) for label, s, n in self.optima if label in values]
            s_star = np.array([r[0] for r in rows]) if rows else np.zeros(0)
            pixels = np.array([r[1] for r in rows]) if rows else np.zeros(0)
            optimum[pattern] = summarise_optima(s_star, pixels, self.scales)
        kept: dict[str, dict] = {}
        for mask in MASK_NAMES:
            kept[mask] = {}
            for pattern in PATTERNS:
                counts = np.array(self.kept.get(mask, {}).get(pattern, []),
                                  dtype=np.float64).reshape(-1, 4)
                share, interval = share_interval(counts[:, 0], counts[:, 1], bootstrap_samples, seed)
                pixel_share, _ = share_interval(counts[:, 2], counts[:, 3], 0)
                kept[mask][pattern] = {"share": share, "interval": interval,
                                       "pairs": int(counts[:, 1].sum()),
                                       "pixel_share": pixel_share}
        detection = {}
        for name, (tp, fp, fn) in self.detection.items():
            detection[name] = {"precision": tp / (tp + fp) if tp + fp else None,
                               "recall": tp / (tp + fn) if tp + fn else None,
                               "true_positives": tp, "false_positives": fp, "false_negatives": fn}
        return {"frames": self.frames, "optimum": optimum, "kept": kept,
                "outlier_detection": detection,
                "scale_grid": {"low": float(self.scales[0]), "high": float(self.scales[-1]),
                               "count": int(len(self.scales))},
                "outlier_bounds": {"lower": self.lower, "upper": self.upper}}
