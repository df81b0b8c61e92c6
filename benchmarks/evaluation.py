"""Evaluation throughput per protocol, network inference excluded (name: ``eval``).

Random ground truth and predictions of the real datasets' sizes go through each protocol's
``add`` and its ``summary`` with the profile's 1000 bootstrap resamples; only those are timed
(generating the inputs is not; a pool of 8 inputs is cycled, the cost does not depend on values):

- ``eigen``: 375x1242 sparse GT (about 5 % valid, like projected velodyne), 192x640 predictions;
  resize through disparity, crop, depth range, per-image median scaling, clamp, metrics;
- ``regions``: the same plus a motion-pattern label map (Table IV's regions);
- ``benchmark``: 352x1216 semi-dense GT (about 30 % valid), one global median scale;
- ``cityscapes``: 768x2048 dense GT (about 80 % valid) with an object-label map (Table VI);
- ``odometry``: 5-frame snippets of random poses, ATE and rotation error (Table V).
"""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np

from benchmarks.common import Settings, table

NAME = "eval"


def _gt(rng: np.random.Generator, shape: tuple[int, int], valid: float) -> np.ndarray:
    rows = np.linspace(1.0, 60.0, shape[0], dtype=np.float32)[:, None]
    dense = rows + rng.uniform(0, 20, shape).astype(np.float32)
    return np.where(rng.random(shape, dtype=np.float32) < valid, dense, 0).astype(np.float32)


def _pred(rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(0.1, 10.0, (192, 640)).astype(np.float32)


def _random_pose_snippet(rng: np.random.Generator, length: int = 5) -> np.ndarray:
    """(L,4,4) camera-to-world poses: small random rotations about y, forward steps."""
    poses = np.repeat(np.eye(4)[None], length, axis=0)
    for i in range(length):
        a = rng.normal(0, 0.02) * i
        poses[i, :3, :3] = [[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]]
        poses[i, :3, 3] = [rng.normal(0, 0.05), 0.0, 1.0 * i]
    return poses


def cases(rng: np.random.Generator, quick: bool) -> dict[str, tuple[int, Callable[[], Any], Callable[[Any, int], None]]]:
    """protocol -> (images, make protocol, add the i-th input)."""
    from dipe.evaluate.benchmark import BenchmarkProtocol
    from dipe.evaluate.cityscapes import CITYSCAPES_REGIONS, object_labels
    from dipe.evaluate.eigen import EigenProtocol
    from dipe.evaluate.odometry import OdometryProtocol, relative_to_first
    from dipe.evaluate.regions import KITTI_REGIONS, RegionProtocol

    pool = 2 if quick else 8
    sparse = [(_gt(rng, (375, 1242), 0.05), _pred(rng)) for _ in range(pool)]
    labels = [rng.integers(0, 6, (375, 1242)).astype(np.uint8) for _ in range(pool)]
    semi = [(_gt(rng, (352, 1216), 0.30), _pred(rng)) for _ in range(pool)]
    dense = [(_gt(rng, (768, 2048), 0.80), _pred(rng)) for _ in range(pool)]
    semantic = [object_labels(rng.integers(0, 34, (768, 2048))) for _ in range(pool)]
    snippets = [(_random_pose_snippet(rng), relative_to_first(_random_pose_snippet(rng))) for _ in range(pool)]
    n = (lambda k: 4) if quick else (lambda k: k)
    return {
        "eigen": (n(200), lambda: EigenProtocol(scaling="median"),
                  lambda p, i: p.add(*sparse[i % pool], str(i))),
        "regions": (n(200), lambda: RegionProtocol(regions=dict(KITTI_REGIONS), scaling="median"),
                    lambda p, i: p.add(*sparse[i % pool], labels[i % pool], str(i))),
        "benchmark": (n(200), lambda: BenchmarkProtocol(scaling="median", scale_images=1000),
                      lambda p, i: p.add(*semi[i % pool], str(i))),
        "cityscapes": (n(40), lambda: RegionProtocol(regions=dict(CITYSCAPES_REGIONS), scaling="median",
                                                     crop=False),
                       lambda p, i: p.add(*dense[i % pool], semantic[i % pool], str(i))),
        "odometry": (n(1000), OdometryProtocol, lambda p, i: p.add(*snippets[i % pool])),
    }


def run(settings: Settings) -> dict:
    rng = np.random.default_rng(0)
    bootstrap = 20 if settings.quick else 1000
    rows = []
    for name, (images, make, add) in cases(rng, settings.quick).items():
        protocol = make()
        start, cpu = time.perf_counter(), time.process_time()
        for i in range(images):
            add(protocol, i)
        add_wall, add_cpu = time.perf_counter() - start, time.process_time() - cpu
        start, cpu = time.perf_counter(), time.process_time()
        protocol.summary(bootstrap_samples=bootstrap)
        sum_wall, sum_cpu = time.perf_counter() - start, time.process_time() - cpu
        rows.append({"protocol": name, "images": images, "bootstrap_samples": bootstrap,
                     "add_images_per_second": images / add_wall,
                     "add_images_per_cpu_second": images / add_cpu,
                     "summary_seconds": sum_wall, "summary_cpu_seconds": sum_cpu,
                     "images_per_second": images / (add_wall + sum_wall),
                     "images_per_cpu_second": images / (add_cpu + sum_cpu)})
    return {"rows": rows, "note": " ".join(__doc__.split("\n\n")[1].split())}


def report(result: dict) -> str:
    rows = [[r["protocol"], r["images"], f"{r['add_images_per_cpu_second']:.1f}",
             f"{r['summary_cpu_seconds']:.2f}", f"{r['images_per_cpu_second']:.1f}",
             f"{r['images_per_second']:.1f}"] for r in result["rows"]]
    return ("evaluation protocols, inference excluded (snippets for odometry)\n"
            + table(rows, ["protocol", "images", "add /CPU-s", f"summary CPU s", "overall /CPU-s", "overall /s"]))
