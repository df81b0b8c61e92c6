"""The odometry protocol (Table V), pure numpy: 5-frame snippets of KITTI odometry 09 and 10.

Per snippet of ``L`` (5) consecutive frames:

* GT: the camera-to-world poses ``P_k`` re-expressed relative to the snippet's first camera,
  ``inv(P_0) @ P_k`` (so the first pose is the identity and the first position the origin).
* Prediction: the pose network runs on *windows* of the snippet, each giving ``T_{c→s}`` (the
  transform taking points from the window's target camera c to camera s, the convention of
  ``dipe.nets.predict_poses`` and of the warping ``p_s ~ K T_{t→s} D K⁻¹ p_t``). The windows
  (``pose_windows``), as the authors' evaluation (``evaluate_kitti.py``): for a pair network,
  every consecutive pair ``(k, k+1)``; for an all-frames network with offsets ``O`` (e.g.
  {−1,0,1} or {−2..2}), a window centred on *every* frame whose window fits in the snippet
  (3 frames: centres 1, 2, 3; 5 frames: the single centre 2). ``fuse_windows`` turns each
  window into the local poses of its consecutive frames, averages the estimates that several
  windows give of one step (translations by their mean, rotations by the authors' iterative mean
  on SO(3): from the first, five steps of ``R ← R exp(mean_i log(Rᵀ R_i))``) and chains them
  into the camera-to-first poses — the authors' ``local_poses_to_odometry`` / ``average_poses``.
* Snippets: the ones starting at frames ``0 … N−6`` of an N-frame sequence (the authors'
  ``range(N − 5)``; the last possible one is not used).
* Errors: ``dipe.metrics.ate`` of the positions (first-frame alignment and one
  least-squares scale per snippet) and ``rotation_error`` of the rotations; mean ± std (population
  std, as the reference code prints it) over the snippets of a sequence.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from dipe.evaluate.bootstrap import bootstrap_intervals
from dipe.metrics import ate, rotation_error

__all__ = ["TEST_SEQUENCES", "SNIPPET_LENGTH", "Window", "relative_to_first", "pose_windows",
           "average_rotations", "average_poses", "fuse_windows", "snippet_errors",
           "OdometryProtocol"]

TEST_SEQUENCES: tuple[int, ...] = (9, 10)
SNIPPET_LENGTH = 5
ROTATION_MEAN_ITERATIONS = 5  # the authors' average_rotations



def relative_to_first(poses: np.ndarray) -> np.ndarray:
    """(L,4,4) camera-to-world poses -> (L,4,4) camera-to-first-camera poses ``inv(P_0) @ P_k``."""
    poses = np.asarray(poses, dtype=np.float64)
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise ValueError(f"relative_to_first: expected (L,4,4) poses, got {poses.shape}")
    return np.linalg.inv(poses[0])[None] @ poses


@dataclass(frozen=True)
class Window:
    """One pose-network input inside a snippet: target index ``center``; ``offsets`` relative to it
    (0 included), the frame ids the network is fed, in the order of ``frame_ids``."""

    center: int
    offsets: tuple[int, ...]


def pose_windows(length: int, frame_ids: Sequence[int], pose_input: str) -> list[Window]:
    """The windows of a snippet of ``length`` frames for a pose network.

    ``pose_input == "pairs"``: ``Window(k, (0, 1))`` for k = 0 … length−2 (consecutive pairs).
    ``"all"``: the network takes every frame of ``frame_ids`` (offsets around the target, which
    must be consecutive integers); one window centred on every frame whose window fits inside
    the snippet.
    """
    if pose_input == "pairs":
        return [Window(k, (0, 1)) for k in range(length - 1)]
    if pose_input != "all":
        raise ValueError(f"method.pose_input = {pose_input!r}: expected 'pairs' or 'all'")
    offsets = tuple(int(o) for o in frame_ids)
    lo, hi = min(offsets), max(offsets)
    if hi - lo + 1 > length:
        raise ValueError(f"method.frames = {list(frame_ids)}: spans {hi - lo + 1} frames, more than "
                         f"the {length}-frame snippet")
    if hi == lo:
        raise ValueError(f"method.frames = {list(frame_ids)}: a pose network needs a source frame")
    if sorted(offsets) != list(range(lo, hi + 1)):
        raise ValueError(f"method.frames = {list(frame_ids)}: the odometry protocol needs consecutive "
                         "frames (every step of the snippet inside a window)")
    return [Window(center, offsets) for center in range(-lo, length - hi)]


def _so3_exp(w: np.ndarray) -> np.ndarray:
    """(3,) axis-angle -> (3,3) rotation (Rodrigues)."""
    theta = float(np.linalg.norm(w))
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if theta < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + np.sin(theta) / theta * k + (1 - np.cos(theta)) / theta**2 * k @ k


def _so3_log(R: np.ndarray) -> np.ndarray:
    """(3,3) rotation -> (3,) axis-angle (angle in [0, pi))."""
    cos = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    theta = float(np.arccos(cos))
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if theta < 1e-12:
        return 0.5 * v
    return theta / (2.0 * np.sin(theta)) * v


def average_rotations(rotations: np.ndarray) -> np.ndarray:
    """(n,3,3) -> (3,3): the authors' mean on SO(3), starting from the first rotation, five steps
    of ``R <- R exp(mean_i log(R^T R_i))``; one rotation is returned as it is."""
    rotations = np.asarray(rotations, dtype=np.float64)
    R = rotations[0]
    if len(rotations) == 1:
        return R
    for _ in range(ROTATION_MEAN_ITERATIONS):
        R = R @ _so3_exp(np.mean([_so3_log(R.T @ Ri) for Ri in rotations], axis=0))
    return R


def average_poses(poses: np.ndarray) -> np.ndarray:
    """(n,4,4) -> (4,4): translations averaged, rotations by ``average_rotations``."""
    poses = np.asarray(poses, dtype=np.float64)
    out = np.eye(4)
    out[:3, 3] = poses[:, :3, 3].mean(axis=0)
    out[:3, :3] = average_rotations(poses[:, :3, :3])
    return out


def fuse_windows(length: int, edges: Sequence[tuple[int, int, np.ndarray]]) -> np.ndarray:
    """Camera-to-first poses (length,4,4) from every window's transforms, the authors' fusion.

    ``edges``: ``(c, s, T)`` with T (4,4) taking points from a window's centre c to camera s
    (``T_{c→s}``); the edges of one centre form one window. In each window the pose of frame s
    in the centre's frame is ``C_s = inv(T_{c→s})`` (``C_c = I``) and the local pose of each step
    k → k+1 between its frames is ``inv(C_k) C_{k+1}``; every step's estimates are averaged
    (``average_poses``) and chained from ``I``. Raises naming a step no window covers.
    """
    windows: dict[int, dict[int, np.ndarray]] = {}
    for c, s, t in edges:
        windows.setdefault(int(c), {int(c): np.eye(4)})[int(s)] = np.linalg.inv(np.asarray(t, np.float64))
    steps: dict[int, list[np.ndarray]] = {}
    for poses in windows.values():
        frames = sorted(poses)
        for a, b in zip(frames[:-1], frames[1:]):
            if b == a + 1:
                steps.setdefault(a, []).append(np.linalg.inv(poses[a]) @ poses[b])
    missing = [f"{k}->{k + 1}" for k in range(length - 1) if k not in steps]
    if missing:
        raise ValueError(f"fuse_windows: steps {', '.join(missing)} are in no window")
    out = [np.eye(4)]
    for k in range(length - 1):
        out.append(out[-1] @ average_poses(np.stack(steps[k])))
    return np.stack(out)


def snippet_errors(gt_relative: np.ndarray, pred_relative: np.ndarray) -> tuple[float, float]:
    """``(ATE, RE)`` of one snippet from (L,4,4) camera-to-first poses (gt and prediction)."""
    gt_relative = np.asarray(gt_relative, dtype=np.float64)
    pred_relative = np.asarray(pred_relative, dtype=np.float64)
    if gt_relative.shape != pred_relative.shape:
        raise ValueError(f"snippet_errors: gt {gt_relative.shape} and prediction "
                         f"{pred_relative.shape} differ")
    return (ate(gt_relative[:, :3, 3], pred_relative[:, :3, 3]),
            rotation_error(gt_relative, pred_relative))


@dataclass
class OdometryProtocol:
    """Accumulates the snippets of one sequence: ``add(gt_poses (L,4,4) camera-to-world,
    pred_relative (L,4,4) camera-to-first)``; ``summary()`` gives ATE and RE mean ± std."""

    ates: list[float] = field(default_factory=list)
    res: list[float] = field(default_factory=list)

    def add(self, gt_poses: np.ndarray, pred_relative: np.ndarray) -> tuple[float, float]:
        errors = snippet_errors(relative_to_first(gt_poses), pred_relative)
        self.ates.append(errors[0])
        self.res.append(errors[1])
        return errors

    def summary(self, bootstrap_samples: int = 0, confidence: float = 0.95,
                seed: int = 0) -> dict:
        if not self.ates:
            raise ValueError("odometry protocol: no snippet was evaluated")
        a, r = np.array(self.ates), np.array(self.res)
        out = {"ate_mean": float(a.mean()), "ate_std": float(a.std()),
               "re_mean": float(r.mean()), "re_std": float(r.std()),
               "re_mean_deg": float(np.degrees(r.mean())), "num_snippets": int(a.size)}
        if bootstrap_samples > 0:
            iv = bootstrap_intervals(np.stack([a, r], axis=1), None, bootstrap_samples,
                                     confidence, seed)
            out["intervals"] = {"ate_mean": iv[0].tolist(), "re_mean": iv[1].tolist()}
        return out
