"""The synthetic world's traffic against KITTI's, fast: each motion pattern's share of the pixels
per split for a profile's world settings (or overrides of them), from label maps rendered at a
fraction of the resolution, without writing the world.

Used to choose `mini`'s `synthetic.agents` densities; the world the pipeline writes is measured
at full resolution by notebook 01 (`dipe.evaluate.traffic`). Shares are areas, so a quarter of
the resolution changes them by a few per cent of themselves.

    python experiments/traffic_calibration.py --profile mini
    python experiments/traffic_calibration.py --profile mini --set synthetic.agents.oncoming=0.3 \
        --seeds 0 1 2      # the world's seed varies the draws: the shares' spread over worlds
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from dipe.config import load_config  # noqa: E402
from dipe.evaluate.traffic import LabelCounts, kitti_reference, ratio_to_kitti  # noqa: E402
from dipe.synthetic.jobs import drive_rig, drive_world, kitti_camera_poses  # noqa: E402
from dipe.synthetic.plan import EDGE, make_plan  # noqa: E402
from dipe.synthetic.render import render_camera  # noqa: E402
from dipe.synthetic.rig import PinholeCamera  # noqa: E402


def scaled(camera: PinholeCamera, factor: float) -> PinholeCamera:
    """``camera`` at ``factor`` of its size (pixel centres kept: K scaled about (-0.5, -0.5))."""
    K = camera.K.copy()
    K[0, :] *= factor
    K[1, :] *= factor
    K[0, 2] += 0.5 * factor - 0.5
    K[1, 2] += 0.5 * factor - 0.5
    return PinholeCamera(K, int(round(camera.width * factor)), int(round(camera.height * factor)))


def world_shares(syn, factor: float = 0.25) -> dict[str, dict]:
    """Per split the figures of ``LabelCounts`` (left camera, label maps at ``factor`` of the
    size): train and val over their drives' split frames, test over its test frames."""
    counts = {role: LabelCounts() for role in ("train", "val", "test")}
    for drive in make_plan(syn).drives:
        rig = drive_rig(syn, drive.date_index, drive.width, drive.height)
        camera = scaled(rig.camera(), factor)
        world = drive_world(syn, drive)
        frames = drive.test_frames if drive.role == "test" else range(EDGE, drive.frames - EDGE)
        for i in frames:
            _, T_w2, _ = kitti_camera_poses(world, rig, i)
            frame = render_camera(world, world.prims(i), camera, T_w2)
            counts[drive.role].add(frame.motion, semantic=frame.semantic)
    return {role: c.summary() for role, c in counts.items()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--profile", default="mini")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--seeds", type=int, nargs="*", default=None, help="world seeds (default: the profile's)")
    parser.add_argument("--factor", type=float, default=0.25)
    parser.add_argument("--json", type=Path, default=None, help="write every seed's figures here")
    args = parser.parse_args(argv)
    cfg = load_config("dipe", args.profile, params_path=REPO / "params.yaml", overrides=args.overrides)
    kitti = kitti_reference()["labels"]["pixels"]
    seeds = args.seeds if args.seeds is not None else [cfg.synthetic.seed]
    out = {}
    for seed in seeds:
        syn = dataclasses.replace(cfg.synthetic, seed=seed)
        shares = world_shares(syn, args.factor)
        out[seed] = shares
        for role, stats in shares.items():
            ratios = ratio_to_kitti(stats["pixels"])
            print(f"seed {seed} {role:5s} {stats['frames_counted']:4d} frames  "
                  + "  ".join(f"{k} {stats['pixels'][k]:.3f} ({ratios[k]:.2f}x)" for k in ratios)
                  + "  frames " + " ".join(f"{stats['frames'][k]:.0f}" for k in ratios if k != "dynamic")
                  + f"  parked {stats.get('vehicles', {}).get('parked', float('nan')):.0f} % of "
                  f"{stats.get('vehicles', {}).get('percent_of_pixels', float('nan')):.2f} %")
    print("KITTI  " + "  ".join(f"{k} {v:.3f}" for k, v in kitti.items() if k != "background"))
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
