"""Throughput of the Eigen protocol, network inference excluded.

697 random ground-truth/prediction pairs of KITTI size (375×1242 GT, sparse like projected velodyne,
about 5 % of the pixels valid; 192×640 predictions) go through the full protocol of
``dipe.evaluate.eigen.EigenProtocol``: resize through disparity, crop and depth-range mask, per-image
median scaling, clamp, the seven metrics; then the summary with its bootstrap intervals.
Only the protocol is timed (data generation is not), on one core (OpenCV and BLAS threads = 1).

    .venv/bin/python benchmarks/bench_eval.py [--images 697] [--bootstrap 1000]

Target: at least 25 images per second.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from dipe.evaluate.eigen import EigenProtocol  # noqa: E402


def random_pair(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A sparse (375,1242) GT (≈5 % valid, 0 = none) and a (192,640) positive prediction."""
    rows = np.linspace(1.0, 60.0, 375, dtype=np.float32)[:, None]
    dense = rows + rng.uniform(0, 20, (375, 1242)).astype(np.float32)
    gt = np.where(rng.random((375, 1242), dtype=np.float32) < 0.05, dense, 0).astype(np.float32)
    pred = rng.uniform(0.1, 10.0, (192, 640)).astype(np.float32)
    return gt, pred


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=697)
    parser.add_argument("--bootstrap", type=int, default=1000)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    rng = np.random.default_rng(0)
    protocol = EigenProtocol(scaling="median")
    timed = 0.0
    for i in range(args.images):
        gt, pred = random_pair(rng)
        start = time.perf_counter()
        protocol.add(gt, pred, str(i))
        timed += time.perf_counter() - start
    start = time.perf_counter()
    summary = protocol.summary(bootstrap_samples=args.bootstrap)
    summary_s = time.perf_counter() - start
    total = timed + summary_s
    print(f"Eigen protocol, {args.images} frames 375x1242 (GT ~5% valid), predictions 192x640, 1 core")
    print(f"  per-image protocol : {timed:.2f} s  ({args.images / timed:.1f} images/s)")
    print(f"  summary + {args.bootstrap} bootstrap resamples: {summary_s:.3f} s")
    print(f"  overall            : {args.images / total:.1f} images/s (target >= 25)")
    print(f"  abs_rel of random predictions: {summary['metrics']['abs_rel']:.3f} "
          f"(pixels per image: {summary['num_pixels'] / summary['num_images']:.0f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
