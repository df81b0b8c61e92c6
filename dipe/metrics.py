"""The public metric functions (DESIGN.md's "Public API"), re-exported from ``dipe.evaluate``.

``depth_errors(gt, pred)``, ``benchmark_errors(gt, pred)``, ``ate(gt_xyz, pred_xyz)`` and
``rotation_error(gt_poses, pred_poses)``; definitions in ``dipe.evaluate.metrics``.
"""

from dipe.evaluate.metrics import (BENCHMARK_METRICS, DEPTH_METRICS, align_scale, ate,
                                   benchmark_errors, depth_errors, rotation_angle, rotation_error)

__all__ = ["DEPTH_METRICS", "BENCHMARK_METRICS", "depth_errors", "benchmark_errors", "ate",
           "align_scale", "rotation_angle", "rotation_error"]
