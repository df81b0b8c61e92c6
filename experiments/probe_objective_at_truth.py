"""Probe: does the training objective prefer the true depth on the synthetic world?

On ``--samples`` left-camera training samples (no augmentation), evaluate the variant's objective
(``dipe.objective``, exactly as training calls it) for

- ``truth``: the world's exact depth (``truth/kitti_raw/<drive>.npz``, clamped to the method's
  depth range, area-resized) with the exact relative poses ``T_{t->s} = pose_s^-1 pose_t``;
- ``constant``: one constant disparity (sigmoid 0.5) with the same exact poses;
- ``truth_far_sky``: the exact depth, but every pixel farther than 50 m set to the range limit;
- ``--checkpoint``: a trained depth and pose network (its own depth and poses), if given.

If a trained network reaches a lower loss than the truth while its depth is worse, the objective's
minimum on this world is not the true depth: the swings are the objective's, not the optimiser's.
Prints and writes JSON: ``python experiments/probe_objective_at_truth.py --out experiments/results/x.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np
import torch

from dipe.config import load_config
from dipe.data import build_dataset
from dipe.objective import DiPEObjective
from dipe.train.validate import collate


def _disparity_pyramid(depth: np.ndarray, height: int, width: int, scales: int, lo: float, hi: float):
    depth = np.where(np.isfinite(depth) & (depth > 0), depth, hi).astype(np.float32)
    inv = 1.0 / np.clip(depth, lo, hi)
    sig = (inv - 1.0 / hi) / (1.0 / lo - 1.0 / hi)
    return [torch.from_numpy(cv2.resize(sig, (width >> r, height >> r), interpolation=cv2.INTER_AREA))[None]
            for r in range(scales)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--variant", default="dipe")
    parser.add_argument("--samples", type=int, default=32)
    parser.add_argument("--checkpoint", default=None)
    parser.add_argument("--out", required=True)
    parser.add_argument("--set", action="append", default=[], dest="overrides")
    args = parser.parse_args()
    cfg = load_config(args.variant, "mini", args.overrides)
    m = cfg.method
    data = build_dataset(cfg, "train", augment=False)
    source = data.source
    left = [i for i, line in enumerate(source.lines) if line.side == "l"]
    picks = [left[k * len(left) // args.samples] for k in range(args.samples)]
    truth_dir = cfg.data_path("truth") / "kitti_raw"
    cache: dict[str, dict] = {}
    items, disp_truth, transforms_truth = [], [], {f: [] for f in m.frames if f != 0}
    for i in picks:
        line = source.lines[i]
        name = line.folder.split("/")[-1]
        if name not in cache:
            with np.load(truth_dir / f"{name}.npz") as t:
                cache[name] = {"depth": t["depth"].astype(np.float32), "pose": t["pose"]}
        t = cache[name]
        items.append(data[i])
        disp_truth.append(_disparity_pyramid(t["depth"][line.frame], cfg.train.height,
                                             cfg.train.width, m.num_scales, m.min_depth, m.max_depth))
        for f in transforms_truth:
            T = np.linalg.inv(t["pose"][line.frame + f]) @ t["pose"][line.frame]
            transforms_truth[f].append(torch.from_numpy(T.astype(np.float32)))
    batch = collate(items)
    target = [c[:, 0] for c in batch["color"]]
    sources = {f: [c[:, k] for c in batch["color"]] for k, f in enumerate(m.frames) if f != 0}
    T_truth = {f: torch.stack(v) for f, v in transforms_truth.items()}
    D_truth = [torch.stack([d[r] for d in disp_truth]) for r in range(m.num_scales)]
    objective = DiPEObjective(m)

    def loss(disparities, transforms) -> dict[str, float]:
        with torch.no_grad():
            out = objective(target=target, sources=sources, disparities=disparities,
                            transforms=transforms, K=batch["K"], outlier_enabled=True)
        return {k: float(v) for k, v in out.terms.items() if "/" not in k} | {
            f"kept_{k}": float(v) for k, v in (out.mask_fraction or {}).items()}

    results = {"variant": args.variant, "samples": len(picks), "overrides": args.overrides,
               "truth": loss(D_truth, T_truth),
               "constant": loss([torch.full_like(d, 0.5) for d in D_truth], T_truth)}
    far = [torch.where(d < (1 / 50 - 1 / m.max_depth) / (1 / m.min_depth - 1 / m.max_depth),
                       torch.zeros_like(d), d) for d in D_truth]
    results["truth_far_sky"] = loss(far, T_truth)
    if args.checkpoint:
        from dipe.io import load_checkpoint
        from dipe.nets import build_models, predict_poses

        ckpt = load_checkpoint(args.checkpoint)
        models = build_models(m, weights="scratch")
        models.depth.load_state_dict(ckpt["depth"])
        models.pose.load_state_dict(ckpt["pose"])
        models.depth.eval(), models.pose.eval()
        with torch.no_grad():
            color = batch["color_aug"]
            disps = models.depth(color[:, 0])
            frames = {f: color[:, k] for k, f in enumerate(m.frames)}
            poses = predict_poses(models.pose, frames, list(m.frames), m.pose_input)
        results["trained"] = loss(disps, poses)
        results["trained_depth_truth_pose"] = loss(disps, T_truth)
        results["checkpoint"] = str(args.checkpoint)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(results, indent=1))
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
