"""The synthetic world: frames per second of each on-disk format at the ``mini`` profile's sizes.

One job per format, single process, into a temporary folder: a KITTI raw test drive (stereo pair,
64-beam velodyne scan and the depth benchmark's maps per frame), a KITTI odometry sequence
(stereo pair per frame), a Cityscapes snippet (30 frames, stereo pair, disparity, labels); and the
renderer alone (one camera image, no sensor effects, nothing written). The whole ``mini`` world's
time is the ``data_prep`` stage of the ``pipeline`` benchmark.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
from pathlib import Path

from benchmarks.common import Settings, mini_config, table

NAME = "synth"


def _timed(fn) -> tuple[float, float]:
    wall, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - wall, time.process_time() - cpu


def run(settings: Settings) -> dict:
    from dipe.synthetic.jobs import (KittiDriveJob, OdometryJob, SnippetJob, drive_rig, drive_world,
                                     kitti_camera_poses)
    from dipe.synthetic.plan import SNIPPET_LENGTH, Layout, make_plan
    from dipe.synthetic.render import render_camera

    cfg = mini_config()
    frames = 6 if settings.quick else 20
    syn = dataclasses.replace(
        cfg.synthetic, kitti=dataclasses.replace(cfg.synthetic.kitti, frames_per_drive=frames),
        odometry=dataclasses.replace(cfg.synthetic.odometry, frames_per_sequence=frames))
    plan = make_plan(syn)
    k, o, c = syn.kitti, syn.odometry, syn.cityscapes
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_synth_") as tmp:
        layout = Layout.from_data(cfg.data, Path(tmp))
        drive = next(d for d in plan.drives if d.role == "test")
        jobs = [(f"KITTI raw + depth GT {k.width}x{k.height}", KittiDriveJob(syn, layout, drive, plan.crop), frames),
                (f"KITTI odometry {o.width}x{o.height}", OdometryJob(syn, layout, plan.odometry[9]), frames)]
        if not settings.quick:
            jobs.append((f"Cityscapes {c.width}x{c.height} (30-frame snippet)",
                         SnippetJob(syn, layout, plan.snippets[-1]), SNIPPET_LENGTH))
        for name, job, n in jobs:
            wall, cpu = _timed(job.run)
            rows.append({"format": name, "frames": n, "frames_per_second": n / wall,
                         "cpu_ms_per_frame": 1e3 * cpu / n})
        world = drive_world(syn, drive)
        rig = drive_rig(syn, drive.date_index, drive.width, drive.height)
        cam = rig.camera()
        wall, cpu = _timed(lambda: [render_camera(world, world.prims(i), cam, kitti_camera_poses(world, rig, i)[1])
                                    for i in range(frames)])
        rows.append({"format": f"render only, one {k.width}x{k.height} camera image", "frames": frames,
                     "frames_per_second": frames / wall, "cpu_ms_per_frame": 1e3 * cpu / frames})
    return {"rows": rows, "note": " ".join(__doc__.split("\n\n")[1].split())}


def report(result: dict) -> str:
    rows = [[r["format"], r["frames"], f"{r['frames_per_second']:.1f}", f"{r['cpu_ms_per_frame']:.0f}"]
            for r in result["rows"]]
    return "synthetic world, one process\n" + table(rows, ["format", "frames", "frames/s", "CPU ms/frame"])
