"""The units a trained depth network predicts in, and the factor that makes them metres.

A stereo network trained with Monodepth2's baseline of 0.1 (``method.stereo_baseline:
monodepth2``) predicts depth in units of 0.1 / 0.54 m: KITTI's (and the synthetic rig's) 0.54 m
baseline is 0.1 there, so metres are its depth times 5.4, as Monodepth2's evaluation scales it.
A depth-supervised network predicts metres; a monocular one an unknown scale per sequence. The
evaluator, the predictor and the exporter all take the factor from here, so the depth a user is
given as metres is the depth the tables score.
"""

from __future__ import annotations

__all__ = ["STEREO_SCALE_FACTOR", "depth_scale_factor", "is_metric"]

STEREO_SCALE_FACTOR = 5.4
"""Monodepth2's evaluate_depth.py: stereo models trained with baseline 0.1 have their depth
multiplied by 5.4 (KITTI's 0.54 m / 0.1; the synthetic KITTI rig has the same 0.54 m baseline),
after the ground-truth mask and before the clamp, with median scaling off."""


def depth_scale_factor(supervision: str, stereo_baseline: str = "monodepth2") -> float:
    """The fixed factor a model's predicted depth is multiplied by to be metres (or, monocular,
    before any protocol's scaling): 5.4 for stereo trained with Monodepth2's 0.1 baseline
    (``method.stereo_baseline: monodepth2``), else 1."""
    if supervision == "stereo" and stereo_baseline == "monodepth2":
        return STEREO_SCALE_FACTOR
    return 1.0


def is_metric(supervision: str) -> bool:
    """Whether a model of ``supervision`` predicts metric depth (stereo, depth) or relative (mono)."""
    return supervision in ("stereo", "depth")
