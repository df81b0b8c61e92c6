"""The public metric functions: depth (Eigen), the KITTI depth devkit's benchmark metrics,
trajectory and rotation errors.

This is their one home (``dipe.evaluate`` and ``dipe.train.validate`` import them from here): a
pure numpy module that depends on nothing of the project. Every function takes the
already-selected pixels (or positions) and returns plain floats. Which pixels are selected, how
predictions are scaled and how images are averaged is the business of the protocol modules
(``dipe.evaluate.eigen``, ``regions``, ``benchmark``, ``odometry``).

Definitions (facts from the literature, written out so a reader can check them):

* ``depth_errors`` (Eigen et al. 2014; the form every self-supervised paper since SfMLearner
  reports): with ``g`` the ground truth and ``p`` the prediction, both in metres,
  ``abs_rel = mean(|g - p| / g)``, ``sq_rel = mean((g - p)^2 / g)`` (metres, not dimensionless),
  ``rmse = sqrt(mean((g - p)^2))``, ``rmse_log = sqrt(mean((log g - log p)^2))`` and
  ``a_k = mean(max(g/p, p/g) < 1.25^k)`` for k = 1, 2, 3.
* ``benchmark_errors`` (the KITTI depth prediction devkit, ``evaluate_depth.cpp``, per image;
  the server reports the mean over images, scaled as below): with ``d = log g - log p``,
  ``silog = 100 * sqrt(mean(d^2) - mean(d)^2)``; ``sq_rel = 100 * mean(((g - p) / g)^2)``
  (squared *relative* error, dimensionless, unlike the Eigen ``sq_rel``);
  ``abs_rel = 100 * mean(|g - p| / g)``; ``irmse = 1000 * sqrt(mean((1/g - 1/p)^2))`` in 1/km
  (depths in metres). These magnitudes match the paper's Table II (DiPE: 14.84, 4.04, 12.28, 15.69).
* ``ate`` (SfMLearner, Zhou et al. 2017, also used by Monodepth2 and the DiPE authors): both
  trajectories are translated so that their first positions coincide, the prediction is scaled by
  the least-squares factor ``s = sum(g . p) / sum(p . p)``, and
  ``ATE = sqrt(sum_k |s p_k - g_k|^2) / N`` over the N positions of the snippet. Note the division
  by N *outside* the square root: this is the published definition (it equals the RMSE of the
  aligned positions divided by sqrt(N)) and the one the paper's Table V numbers use.
* ``rotation_angle`` / ``rotation_error`` (SfmLearner-Pytorch, the code the DiPE authors use):
  the angle of the residual rotation ``R_gt R_pred^T`` from ``atan2(|v|, trace - 1)`` with
  ``v = (R01 - R10, R12 - R21, R02 - R20)``, in radians; per snippet the mean over its N poses
  (each expressed relative to the snippet's first frame, so the first contributes zero).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = [
    "DEPTH_METRICS",
    "BENCHMARK_METRICS",
    "depth_errors",
    "depth_errors_array",
    "benchmark_errors",
    "benchmark_errors_array",
    "align_scale",
    "ate",
    "rotation_angle",
    "rotation_error",
]

DEPTH_METRICS: tuple[str, ...] = ("abs_rel", "sq_rel", "rmse", "rmse_log", "a1", "a2", "a3")
"""The seven standard metrics, in the order the tables print them."""

BENCHMARK_METRICS: tuple[str, ...] = ("silog", "sq_rel", "abs_rel", "irmse")
"""The KITTI depth benchmark metrics (Table II): SILog, sqErrorRel, absErrorRel, iRMSE."""


def _pair(gt: np.ndarray, pred: np.ndarray, what: str) -> tuple[np.ndarray, np.ndarray]:
    gt = np.asarray(gt, dtype=np.float64).ravel()
    pred = np.asarray(pred, dtype=np.float64).ravel()
    if gt.shape != pred.shape:
        raise ValueError(f"{what}: gt has {gt.size} values but pred has {pred.size}")
    if gt.size == 0:
        raise ValueError(f"{what}: no pixels to evaluate (empty gt/pred)")
    if not (np.all(gt > 0) and np.all(np.isfinite(gt))):
        raise ValueError(f"{what}: gt must be finite and > 0 (select the valid pixels first); "
                         f"min = {gt.min()}")
    if not (np.all(pred > 0) and np.all(np.isfinite(pred))):
        raise ValueError(f"{what}: pred must be finite and > 0 (clamp to the depth range first); "
                         f"min = {pred.min()}")
    return gt, pred


def depth_errors_array(gt: np.ndarray, pred: np.ndarray) -> np.ndarray:
    """The seven Eigen metrics of ``DEPTH_METRICS`` as a float64 array of shape (7,).

    ``gt`` and ``pred``: any shape, same number of values, all > 0 (metres).
    """
    gt, pred = _pair(gt, pred, "depth_errors")
    ratio = np.maximum(gt / pred, pred / gt)
    diff = gt - pred
    sq = diff * diff
    log_diff = np.log(gt) - np.log(pred)
    return np.array([
        np.mean(np.abs(diff) / gt),
        np.mean(sq / gt),
        np.sqrt(np.mean(sq)),
        np.sqrt(np.mean(log_diff * log_diff)),
        np.mean(ratio < 1.25),
        np.mean(ratio < 1.25 ** 2),
        np.mean(ratio < 1.25 ** 3),
    ])


def depth_errors(gt: np.ndarray, pred: np.ndarray) -> dict[str, float]:
    """Eigen metrics ``abs_rel, sq_rel, rmse, rmse_log, a1, a2, a3`` of valid pixels.

    ``gt``, ``pred``: arrays of the same size, metres, > 0 (the caller selects valid GT pixels and
    clamps the prediction). See the module docstring for the definitions.
    """
    return dict(zip(DEPTH_METRICS, depth_errors_array(gt, pred).tolist()))


def benchmark_errors_array(gt: np.ndarray, pred: np.ndarray) -> np.ndarray:
    """The KITTI devkit metrics of ``BENCHMARK_METRICS`` as a float64 array of shape (4,)."""
    gt, pred = _pair(gt, pred, "benchmark_errors")
    log_diff = np.log(gt) - np.log(pred)
    silog_var = max(np.mean(log_diff * log_diff) - np.mean(log_diff) ** 2, 0.0)
    rel = (gt - pred) / gt
    inv = 1.0 / gt - 1.0 / pred
    return np.array([
        100.0 * np.sqrt(silog_var),
        100.0 * np.mean(rel * rel),
        100.0 * np.mean(np.abs(rel)),
        1000.0 * np.sqrt(np.mean(inv * inv)),
    ])


def benchmark_errors(gt: np.ndarray, pred: np.ndarray) -> dict[str, float]:
    """KITTI depth devkit metrics of one image: ``silog`` (100·sqrt(mean d² − (mean d)²),
    d = log gt − log pred), ``sq_rel`` (100·mean(((gt−pred)/gt)²)), ``abs_rel``
    (100·mean(|gt−pred|/gt)) and ``irmse`` (sqrt(mean((1/gt − 1/pred)²)) in 1/km).

    ``gt``, ``pred``: same size, metres, > 0. The benchmark reports the mean of these over images.
    """
    return dict(zip(BENCHMARK_METRICS, benchmark_errors_array(gt, pred).tolist()))


def _xyz(a: np.ndarray, what: str) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < 1:
        raise ValueError(f"{what}: expected positions of shape (N,3), got {a.shape}")
    return a


def align_scale(gt_xyz: np.ndarray, pred_xyz: np.ndarray) -> tuple[np.ndarray, float]:
    """First-frame alignment and the least-squares scale of SfMLearner's ATE.

    ``gt_xyz``, ``pred_xyz``: (N,3) positions. Returns ``(aligned (N,3), s)`` where ``aligned`` is
    ``s · (pred + gt[0] − pred[0])`` with ``s = argmin_s Σ|gt − s·(pred + offset)|²`` (0 when the
    shifted prediction is all zero).
    """
    gt = _xyz(gt_xyz, "ate gt_xyz")
    pred = _xyz(pred_xyz, "ate pred_xyz")
    if gt.shape != pred.shape:
        raise ValueError(f"ate: gt_xyz {gt.shape} and pred_xyz {pred.shape} differ in shape")
    shifted = pred + (gt[0] - pred[0])
    denom = float(np.sum(shifted * shifted))
    scale = float(np.sum(gt * shifted)) / denom if denom > 0 else 0.0
    return scale * shifted, scale


def ate(gt_xyz: np.ndarray, pred_xyz: np.ndarray) -> float:
    """Absolute trajectory error of one snippet (SfMLearner's definition), in gt's units.

    ``gt_xyz``, ``pred_xyz``: (N,3) camera positions, normally relative to the snippet's first
    frame. ``ATE = sqrt(Σ_k |s·p'_k − g_k|²) / N`` with ``p'`` the prediction shifted so that its
    first position is ``g_0`` and ``s`` the least-squares scale (see the module docstring).
    """
    aligned, _ = align_scale(gt_xyz, pred_xyz)
    gt = np.asarray(gt_xyz, dtype=np.float64)
    return float(np.sqrt(np.sum((aligned - gt) ** 2)) / gt.shape[0])


def rotation_angle(r_gt: np.ndarray, r_pred: np.ndarray) -> np.ndarray:
    """Angle in radians, in [0, π], of the residual rotation ``r_gt @ r_pred^T``.

    ``r_gt``, ``r_pred``: (...,3,3) rotation matrices (or 4×4 poses, whose 3×3 block is used).
    Computed as ``atan2(|v|, trace(R) − 1)`` with v the skew part, which stays accurate near 0 and π.
    """
    a = np.asarray(r_gt, dtype=np.float64)[..., :3, :3]
    b = np.asarray(r_pred, dtype=np.float64)[..., :3, :3]
    r = a @ np.swapaxes(b, -1, -2)
    v = np.stack([r[..., 0, 1] - r[..., 1, 0], r[..., 1, 2] - r[..., 2, 1],
                  r[..., 0, 2] - r[..., 2, 0]], axis=-1)
    return np.arctan2(np.linalg.norm(v, axis=-1), np.trace(r, axis1=-2, axis2=-1) - 1.0)


def rotation_error(gt_poses: Sequence[np.ndarray] | np.ndarray,
                   pred_poses: Sequence[np.ndarray] | np.ndarray) -> float:
    """Rotation error of one snippet: the mean over its N poses of ``rotation_angle``.

    ``gt_poses``, ``pred_poses``: (N,4,4) or (N,3,3), each pose relative to the snippet's first
    frame (the authors' ``compute_pose_error``: the first, identity pose is included in the mean).
    """
    gt = np.asarray(gt_poses, dtype=np.float64)
    pred = np.asarray(pred_poses, dtype=np.float64)
    if gt.shape[0] != pred.shape[0] or gt.shape[0] < 1:
        raise ValueError(f"rotation_error: {gt.shape[0]} gt poses but {pred.shape[0]} predicted")
    return float(np.mean(rotation_angle(gt, pred)))
