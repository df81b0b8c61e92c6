"""Consistency checks of a generated world against its own ground truth: warping a frame into
its neighbour with the exact depth and pose must reproduce the static background and fail on the
moving objects the labels mark. Used by the tests, the benchmark and the data-prep notebook."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from dipe.synthetic.labels import MOTION_NAMES
from dipe.synthetic.plan import Layout

__all__ = ["warp_to_target", "photometric_consistency"]


def warp_to_target(source: np.ndarray, depth_t: np.ndarray, K: np.ndarray, T_s_t: np.ndarray,
                   depth_s: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Reconstruct the target view from ``source`` (H,W,3) with the target's depth (H,W) (0 =
    none), intrinsics K (3,3) and the target->source transform T_s_t (4,4): each target pixel is
    back-projected, moved into the source camera, projected and sampled bilinearly.

    Returns the reconstruction (H,W,3) float32 and a validity mask (H,W): depth known, projection
    inside the source image and, if ``depth_s`` is given, not hidden behind a nearer surface
    there (the projected depth is within 3 % of the source depth or in front of it)."""
    H, W = depth_t.shape
    v, u = np.mgrid[0:H, 0:W].astype(np.float64)
    rays = np.stack([u, v, np.ones_like(u)], -1) @ np.linalg.inv(K).T
    pts = rays * depth_t[..., None]
    ps = pts @ T_s_t[:3, :3].T + T_s_t[:3, 3]
    z = ps[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = ps @ K.T
        us, vs = uv[..., 0] / z, uv[..., 1] / z
    valid = (depth_t > 0) & (z > 0.1) & (us >= 0) & (us <= W - 1) & (vs >= 0) & (vs <= H - 1)
    mx = np.where(valid, us, -1).astype(np.float32)
    my = np.where(valid, vs, -1).astype(np.float32)
    out = cv2.remap(source.astype(np.float32), mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    if depth_s is not None:
        ds = cv2.remap(depth_s.astype(np.float32), mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
        valid &= (ds <= 0) | (z <= ds * 1.03)
    return out, valid


def photometric_consistency(root: str | Path, image_ext: str = ".png", max_pairs: int = 40) -> dict:
    """Warp frame t+1 into frame t for pairs of every drive that has truth (left camera), with the
    exact depth and poses; the per-pixel error is the mean absolute RGB difference in [0,1].

    Returns the median error on static background pixels (motion label 0) and on moving-object
    pixels (label > 0), both restricted to pixels visible in both frames, and their counts."""
    root = Path(root)
    layout = Layout(root, root / "kitti_raw", root, root, root, root, root, root / "truth", image_ext)
    static, moving = [], []
    per_pattern: dict[int, list] = {p: [] for p in range(1, 6)}
    files = sorted((layout.truth / "kitti_raw").glob("*.npz"))
    if not files:
        raise FileNotFoundError(f"{layout.truth / 'kitti_raw'}: no truth files (generate with synthetic.truth: true)")
    per_drive = max(1, max_pairs // len(files))
    for path in files:
        drive = path.stem
        date = drive[:10]
        truth = np.load(path)
        n = len(truth["pose"])
        for t in np.linspace(0, n - 2, min(per_drive, n - 1)).round().astype(int):
            img_dir = layout.kitti_raw / date / drive / "image_02" / "data"
            it = cv2.imread(str(img_dir / f"{t:010d}{image_ext}"))[..., ::-1].astype(np.float32) / 255.0
            is_ = cv2.imread(str(img_dir / f"{t + 1:010d}{image_ext}"))[..., ::-1].astype(np.float32) / 255.0
            T_s_t = np.linalg.inv(truth["pose"][t + 1]) @ truth["pose"][t]
            rec, valid = warp_to_target(is_, truth["depth"][t], truth["K"], T_s_t, truth["depth"][t + 1])
            err = np.abs(rec - it).mean(-1)
            motion = truth["motion"][t]
            static.append(err[valid & (motion == 0)])
            moving.append(err[valid & (motion > 0)])
            for p in per_pattern:
                per_pattern[p].append(err[valid & (motion == p)])
    static_e = np.concatenate(static)
    moving_e = np.concatenate(moving)
    return {"static_median": float(np.median(static_e)) if static_e.size else float("nan"),
            "moving_median": float(np.median(moving_e)) if moving_e.size else float("nan"),
            "static_pixels": int(static_e.size), "moving_pixels": int(moving_e.size),
            "pattern_median": {MOTION_NAMES[p]: (float(np.median(np.concatenate(v))) if sum(map(len, v)) else None)
                               for p, v in per_pattern.items()}}
