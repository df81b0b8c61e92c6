"""Data-loading throughput: training samples per second per worker on KITTI-sized JPEG frames.

Writes a small KITTI raw drive of 1242x375 JPEG frames (quality 92, as Monodepth2's conversion)
with textured content into a temporary folder, builds the training dataset at 640x192 with frames
{0, -1, +1}, colour jitter and flips, and times ``dataset[i]`` in this process (one worker = one
core), then through a DataLoader with several workers. Target: >= 40 samples/s per core.

    .venv/bin/python benchmarks/bench_data.py [--samples 200] [--workers 2] [--rounds 5]
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.data_fixtures import (DATE, DRIVE, make_cfg, write_kitti_calibration, write_lines)  # noqa: E402

SIZE = (1242, 375)


def textured_frame(rng: np.random.Generator, shift: int) -> np.ndarray:
    """A photo-like frame: smooth structure plus fine texture (JPEG cost depends on content)."""
    coarse = rng.integers(0, 255, (48, 160, 3), dtype=np.uint8)
    image = cv2.resize(coarse, SIZE, interpolation=cv2.INTER_CUBIC).astype(np.int16)
    image = np.roll(image, shift, axis=1)
    image += rng.integers(-12, 12, image.shape, dtype=np.int16)
    return np.clip(image, 0, 255).astype(np.uint8)


def write_world(root: Path, frames: int) -> None:
    raw = root / "kitti_raw"
    write_kitti_calibration(raw / DATE, size=SIZE, fx=721.5, fy=721.5)
    rng = np.random.default_rng(0)
    for cam in (2, 3):
        folder = raw / DATE / DRIVE / f"image_0{cam}" / "data"
        folder.mkdir(parents=True, exist_ok=True)
        for f in range(frames):
            cv2.imwrite(str(folder / f"{f:010d}.jpg"), textured_frame(rng, 7 * f),
                        [cv2.IMWRITE_JPEG_QUALITY, 92])
    lines = [f"{DATE}/{DRIVE} {f} l" for f in range(1, frames - 1)]
    write_lines(root / "splits" / "eigen_zhou" / "train_files.txt", lines)
    write_lines(root / "splits" / "eigen_zhou" / "val_files.txt", lines[:2])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        write_world(root, frames=42)
        cfg = make_cfg(root, "train.height=192", "train.width=640", "data.image_ext=.jpg")
        from dipe.data import build_dataset, worker_init_fn

        dataset = build_dataset(cfg, "train")
        n = len(dataset)
        for i in range(5):  # warm up (calibration cache, allocator)
            dataset[i % n]
        torch.manual_seed(0)
        rates, cpu_rates = [], []
        per_round = max(10, args.samples // args.rounds)
        for r in range(args.rounds):  # rounds: other processes on the machine make single runs noisy
            start, cpu = time.perf_counter(), time.process_time()
            for i in range(per_round):
                dataset[(r * per_round + i) % n]
            rates.append(per_round / (time.perf_counter() - start))
            cpu_rates.append(per_round / (time.process_time() - cpu))
        print("KITTI-sized JPEG (1242x375, q92) -> 640x192, frames [0,-1,1], jitter + flip (p=0.5), 4 scales")
        print(f"one worker (this process): {np.median(cpu_rates):.1f} samples per CPU-second (median of "
              f"{args.rounds} rounds of {per_round}; wall clock {np.median(rates):.1f} samples/s, "
              f"{os.getloadavg()[0]:.1f} load average on {os.cpu_count()} cores)")

        from torch.utils.data import DataLoader, RandomSampler

        # one epoch of exactly --samples samples; the workers exit at its end, so their CPU time
        # (RUSAGE_CHILDREN) covers exactly the samples they made
        sampler = RandomSampler(dataset, replacement=True, num_samples=args.samples)
        loader = DataLoader(dataset, batch_size=8, sampler=sampler, num_workers=args.workers,
                            worker_init_fn=worker_init_fn)
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        start, cpu = time.perf_counter(), time.process_time()
        seen = sum(batch["color_aug"].shape[0] for batch in loader)
        rate = seen / (time.perf_counter() - start)
        main_cpu = time.process_time() - cpu
        del loader
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        worker_cpu = (after.ru_utime + after.ru_stime) - (children.ru_utime + children.ru_stime)
        print(f"DataLoader, {args.workers} workers, batch 8: wall clock {rate:.1f} samples/s "
              f"({rate / args.workers:.1f} per worker); {seen / max(worker_cpu, 1e-9):.1f} samples per "
              f"worker CPU-second (incl. start-up and the shared-memory hand-over); main process "
              f"{1000 * main_cpu / seen:.1f} ms CPU per sample")
    return 0


if __name__ == "__main__":
    sys.exit(main())
