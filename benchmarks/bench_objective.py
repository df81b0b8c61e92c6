"""The objective's share of a training step, per multi-scale scheme (CPU by default).

One training step of a monocular variant at the paper's 640x192: depth network on the target,
pose network on the two pairs (frames 0, -1, +1), the objective, backward through everything.
The objective's own cost is timed separately: forward and backward of the objective alone, from
detached copies of the networks' outputs (disparities and transforms as leaf tensors). Its share
is that time over the full step. Masks: DiPE's four (principled, auto, minimum reprojection,
outlier) for every scheme, so the schemes differ only in where they warp and compare; the
Monodepth2 set (identity automasking + minimum reprojection) is added for full resolution.
Random images and scratch weights (the cost does not depend on the values).

    .venv/bin/python benchmarks/bench_objective.py [--height 192] [--width 640] [--batch 2]
                                                   [--repeats 3] [--device cpu]

The paper's point (Sec. III-C): the full-resolution scheme costs more than warping at each
scale's own resolution; the weighted scheme costs the same as the standard one.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import torch
import torch.nn.functional as F
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from dipe.config import MethodConfig  # noqa: E402
from dipe.nets import build_models, predict_poses  # noqa: E402
from dipe.objective import DiPEObjective  # noqa: E402

DIPE_MASKS = ["principled", "auto", "min_reprojection", "outlier"]
MONODEPTH2_MASKS = ["identity_automask", "min_reprojection"]


def make_batch(batch: int, height: int, width: int, frames, device):
    gen = torch.Generator().manual_seed(0)
    images = {f: torch.rand(batch, 3, height, width, generator=gen).to(device) for f in frames}
    pyramids = {f: [img if r == 0 else F.interpolate(img, scale_factor=0.5 ** r, mode="area")
                    for r in range(4)] for f, img in images.items()}
    K = torch.eye(4).repeat(batch, 1, 1)
    K[:, 0, 0], K[:, 1, 1] = 0.58 * width, 1.92 * height
    K[:, 0, 2], K[:, 1, 2] = 0.5 * width - 0.5, 0.5 * height - 0.5
    return images, pyramids, K.to(device)


def sync(device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize()


def timed(fn, device) -> float:
    sync(device)
    start = time.perf_counter()
    fn()
    sync(device)
    return time.perf_counter() - start


def prepare(method: MethodConfig, args, device):
    """(full training step, objective alone) as two callables for ``method``."""
    torch.manual_seed(0)
    models = build_models(method, weights="scratch")
    models.depth.to(device).train()
    models.pose.to(device).train()
    params = list(models.depth.parameters()) + list(models.pose.parameters())
    objective = DiPEObjective(method)
    frames = list(method.frames)
    images, pyramids, K = make_batch(args.batch, args.height, args.width, frames, device)
    sources = {f: pyramids[f] for f in frames if f != 0}

    def step():
        for p in params:
            p.grad = None
        disps = models.depth(images[0])
        transforms = predict_poses(models.pose, images, frames, method.pose_input)
        out = objective(pyramids[0], sources, disps, transforms, K)
        out.loss.backward()
        return disps, transforms

    disps, transforms = step()  # also the warm-up
    disps = [d.detach().requires_grad_() for d in disps]
    transforms = {s: t.detach().requires_grad_() for s, t in transforms.items()}

    def objective_only():
        out = objective(pyramids[0], sources, disps, transforms, K)
        out.loss.backward()

    objective_only()
    return step, objective_only


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--height", type=int, default=192)
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--batch", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=5, help="interleaved rounds; best kept")
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args(argv)
    device = torch.device(args.device)
    print(f"device {device}, torch {torch.__version__}, threads {torch.get_num_threads()}, "
          f"{args.width}x{args.height}, batch {args.batch}, best of {args.repeats}")
    print(f"{'scheme':<16} {'masks':<11} {'step s':>8} {'objective s':>12} {'share':>7}")
    base = MethodConfig()
    cases = [("standard", DIPE_MASKS), ("full_resolution", DIPE_MASKS), ("weighted", DIPE_MASKS),
             ("full_resolution", MONODEPTH2_MASKS)]
    prepared = [prepare(dataclasses.replace(base, multiscale=scheme, masks=list(masks)), args, device)
                for scheme, masks in cases]
    best = [[float("inf"), float("inf")] for _ in cases]
    # rounds interleave the cases, and each keeps its best time, so that a burst of load from
    # another process on a shared machine does not land on one scheme only
    for _ in tqdm(range(args.repeats), desc="rounds", leave=False):
        for i, (step, objective_only) in enumerate(prepared):
            best[i][0] = min(best[i][0], timed(step, device))
            best[i][1] = min(best[i][1], timed(objective_only, device))
    for (scheme, masks), (step, obj) in zip(cases, best):
        label = "DiPE" if masks is DIPE_MASKS else "Monodepth2"
        print(f"{scheme:<16} {label:<11} {step:8.3f} {obj:12.3f} {obj / step:7.1%}")

if __name__ == "__main__":
    main()
