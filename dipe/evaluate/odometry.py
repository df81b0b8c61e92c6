"""The odometry protocol (Table V), pure numpy: 5-frame snippets of KITTI odometry 09 and 10.

Per snippet of ``L`` (5) consecutive frames:

* GT: the camera-to-world poses ``P_k`` re-expressed relative to the snippet's first camera,
  ``inv(P_0) @ P_k`` (so the first pose is the identity and the first position the origin).
* Prediction: the pose network runs on *windows* of the snippet, each giving ``T_{c→s}`` (the
  transform taking points from the window's target camera c to camera s, the convention of
  ``dipe.nets.predict_poses`` and of the warping ``p_s ~ K T_{t→s} D K⁻¹ p_t``). The windows
  (``pose_windows``): for a pair network, every consecutive pair ``(k, k+1)``, chained — the
  Monodepth2 "pairs" evaluation; for an all-frames network with offsets ``O`` (e.g. {−1,0,1} or
  {−2..2}), windows centred so that consecutive windows share one frame and together cover the
  snippet (3 frames: centres 1 and 3; 5 frames: the single centre 2). ``chain_snippet`` then
  composes the camera-to-first poses ``C_s = C_c @ inv(T_{c→s})``.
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
           "chain_snippet", "snippet_errors", "OdometryProtocol"]

TEST_SEQUENCES: tuple[int, ...] = (9, 10)
SNIPPET_LENGTH = 5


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
    """The windows that cover a snippet of ``length`` frames for a pose network.

    ``pose_input == "pairs"``: ``Window(k, (0, 1))`` for k = 0 … length−2 (consecutive pairs).
    ``"all"``: the network takes every frame of ``frame_ids`` (offsets around the target);
    windows with one shared frame between neighbours, the last shifted inside the snippet.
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
    windows, center = [], -lo
    while True:
        windows.append(Window(center, offsets))
        if center + hi >= length - 1:
            return windows
        center = min(center + (hi - lo), length - 1 - hi)


def chain_snippet(length: int, edges: Sequence[tuple[int, int, np.ndarray]]) -> np.ndarray:
    """Camera-to-first poses (length,4,4) from relative transforms.

    ``edges``: ``(c, s, T)`` with T (4,4) taking points from camera c to camera s (``T_{c→s}``).
    Starting from ``C_0 = I``: ``C_s = C_c @ inv(T)`` when c is known, ``C_c = C_s @ T`` when s is.
    The first edge that reaches a frame decides it. Raises if a frame is not reached.
    """
    poses: dict[int, np.ndarray] = {0: np.eye(4)}
    adjacency: dict[int, list[tuple[int, np.ndarray]]] = {}
    for c, s, t in edges:
        t = np.asarray(t, dtype=np.float64)
        adjacency.setdefault(c, []).append((s, np.linalg.inv(t)))  # pose of s in c's frame
        adjacency.setdefault(s, []).append((c, t))  # pose of c in s's frame
    queue = deque([0])
    while queue:
        a = queue.popleft()
        for b, pose_b_in_a in adjacency.get(a, []):
            if b not in poses:
                poses[b] = poses[a] @ pose_b_in_a
                queue.append(b)
    missing = [k for k in range(length) if k not in poses]
    if missing:
        raise ValueError(f"chain_snippet: frames {missing} are not connected to frame 0")
    return np.stack([poses[k] for k in range(length)])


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
