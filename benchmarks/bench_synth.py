"""Benchmark of the synthetic world: frames per second of each format at the `mini` profile's
resolution, the time and size on disk of the whole `mini` world, and its photometric consistency.

    .venv/bin/python benchmarks/bench_synth.py                 # everything (generates mini in a temp dir)
    .venv/bin/python benchmarks/bench_synth.py --skip-mini     # per-format figures only
    .venv/bin/python benchmarks/bench_synth.py --mini-out data/synthetic/mini

Per-format figures are single-process; the `mini` world runs one process per core (--workers).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from dipe.config import load_config  # noqa: E402
from dipe.synthetic import generate  # noqa: E402
from dipe.synthetic.consistency import photometric_consistency, warp_to_target  # noqa: E402
from dipe.synthetic.jobs import (KittiDriveJob, OdometryJob, SnippetJob, drive_rig, drive_world,  # noqa: E402
                                 kitti_camera_poses)
from dipe.synthetic.plan import SNIPPET_LENGTH, Layout, make_plan  # noqa: E402
from dipe.synthetic.render import render_camera  # noqa: E402


def _timed(fn) -> tuple[float, float]:
    w0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w0, time.process_time() - c0


def per_format(cfg, frames: int) -> None:
    syn = dataclasses.replace(cfg.synthetic, kitti=dataclasses.replace(cfg.synthetic.kitti, frames_per_drive=frames),
                              odometry=dataclasses.replace(cfg.synthetic.odometry, frames_per_sequence=frames))
    plan = make_plan(syn)
    k, o, c = syn.kitti, syn.odometry, syn.cityscapes
    with tempfile.TemporaryDirectory() as tmp:
        layout = Layout.from_data(cfg.data, Path(tmp))
        drive = next(d for d in plan.drives if d.role == "test")
        rows = [
            (f"KITTI raw + depth GT ({k.width}x{k.height}, stereo pair + 64-beam scan per frame)",
             KittiDriveJob(syn, layout, drive, plan.crop), frames),
            (f"KITTI odometry ({o.width}x{o.height}, stereo pair per frame)", OdometryJob(syn, layout, plan.odometry[9]),
             frames),
            (f"Cityscapes ({c.width}x{c.height}, stereo pair per frame, 30-frame snippet)",
             SnippetJob(syn, layout, plan.snippets[-1]), SNIPPET_LENGTH),
        ]
        print(f"{'format':<78} {'frames/s':>9} {'CPU ms/frame':>13}")
        for name, job, n in rows:
            wall, cpu = _timed(job.run)
            print(f"{name:<78} {n / wall:9.1f} {1e3 * cpu / n:13.1f}")
        # one camera image alone (the renderer, without sensors effects and writing)
        world = drive_world(syn, drive)
        rig = drive_rig(syn, drive.date_index, drive.width, drive.height)
        cam = rig.camera()
        wall, cpu = _timed(lambda: [render_camera(world, world.prims(i), cam, kitti_camera_poses(world, rig, i)[1])
                                    for i in range(frames)])
        print(f"{f'render only, one {k.width}x{k.height} camera image':<78} {frames / wall:9.1f} {1e3 * cpu / frames:13.1f}")


def clean_consistency(cfg, pairs: int = 8) -> dict:
    """Photometric consistency of noise-free renders (no blur, exposure change or noise)."""
    syn = cfg.synthetic
    plan = make_plan(syn)
    static, moving = [], []
    for drive in [d for d in plan.drives if d.role == "test"]:
        world = drive_world(syn, drive)
        rig = drive_rig(syn, drive.date_index, drive.width, drive.height)
        cam = rig.camera()
        for t in np.linspace(0, drive.frames - 2, pairs).round().astype(int):
            out = []
            for i in (t, t + 1):
                T = kitti_camera_poses(world, rig, i)[1]
                out.append((render_camera(world, world.prims(i), cam, T), T))
            (f0, T0), (f1, T1) = out
            d0 = np.where(np.isfinite(f0.depth), f0.depth, 0)
            d1 = np.where(np.isfinite(f1.depth), f1.depth, 0)
            rec, valid = warp_to_target(f1.rgb, d0, rig.K, np.linalg.inv(T1) @ T0, d1)
            err = np.abs(rec - f0.rgb).mean(-1)
            static.append(err[valid & (f0.motion == 0)])
            moving.append(err[valid & (f0.motion > 0)])
    return {"static_median": float(np.median(np.concatenate(static))),
            "moving_median": float(np.median(np.concatenate(moving)))}


def du(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default="mini")
    parser.add_argument("--frames", type=int, default=20, help="frames per drive/sequence in the per-format runs")
    parser.add_argument("--skip-mini", action="store_true", help="do not generate the whole world")
    parser.add_argument("--mini-out", default=None, help="where to generate it (default: a temporary folder)")
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    cfg = load_config("dipe", args.profile, params_path=REPO / "params.yaml")
    print(f"dipe synthetic world, profile {args.profile!r}, {os.cpu_count()} CPU cores")
    per_format(cfg, args.frames)
    c = clean_consistency(cfg)
    print(f"noise-free renders, warp t+1 -> t with exact depth and pose: median |error| static "
          f"{c['static_median']:.4f}, moving objects {c['moving_median']:.4f}")
    if args.skip_mini:
        return 0
    tmp = None
    out = Path(args.mini_out) if args.mini_out else Path(tempfile.mkdtemp()) / args.profile
    tmp = out.parent if not args.mini_out else None
    try:
        result = generate(cfg.synthetic, cfg.data, out, workers=args.workers, progress=False)
        size = du(out)
        state = "already complete (skipped)" if result.skipped else f"generated in {result.seconds:.1f} s"
        print(f"{args.profile} world: {state}, {result.manifest['files']} files, {size / 1e9:.2f} GB on disk "
              f"({size / 2**30:.2f} GiB)")
        summary = result.manifest["summary"]
        print(f"Eigen test pixels (< 80 m) per motion pattern, %: {summary['eigen_test_pattern_percent']}")
        print(f"Cityscapes object pixels, %: {summary['cityscapes_object_percent']}")
        pc = photometric_consistency(out, cfg.data.image_ext)
        print(f"written images, warp t+1 -> t with exact depth and pose: median |error| static "
              f"{pc['static_median']:.4f} ({pc['static_pixels']} px), moving objects {pc['moving_median']:.4f} "
              f"({pc['moving_pixels']} px); per pattern {pc['pattern_median']}")
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
