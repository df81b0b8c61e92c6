"""The training data loader: samples per second per worker, and the cost of the float conversion.

Two worlds: the ``mini`` synthetic world as the pipeline trains on it (416x128 PNG frames ->
192x64, frames {0,-1,+1}, colour jitter and flips, 4 scales) and a KITTI-sized one written here into
a temporary folder (one drive of 1242x375 JPEG frames, quality 92, photo-like texture) read at
640x192 as the paper profile does. For each:

- ``in_process``: ``dataset[i]`` in this process, samples per CPU-second (= per worker: a
  DataLoader worker runs one sample at a time on one core) and wall-clock samples/s;
- ``dataloader``: a DataLoader of W workers, batch 8, over exactly N samples: wall samples/s, and
  samples per worker CPU-second (the workers' CPU from ``RUSAGE_CHILDREN`` once they exited,
  start-up and the shared-memory hand-over included);
- what crosses the worker boundary: the images' dtype (whatever the dataset returns: float32, or
  uint8 where the conversion happens on the device) and bytes per sample;
- ``training_order`` (the ``mini`` world): every sample of one whole ``mini`` training in the
  trainer's order (``train.epochs`` epochs), from a fresh dataset, with the frame cache off
  (``data.frame_cache_mib: 0``) and at the profile's budget: CPU ms per sample, and the cache's
  hits and misses (frames read from disk);
- ``to_device``: the cost per sample of ``dipe.train.tasks.to_device`` on a collated batch of 8
  (on the CPU: the uint8 -> float conversion where the loader hands over uint8, else ~ nothing).
"""

from __future__ import annotations

import resource
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.common import REPO, Settings, batch_to_device, mini_config, table, timed, training_epochs

NAME = "loader"
KITTI_SIZE = (1242, 375)


def textured_frame(rng: np.random.Generator, shift: int) -> np.ndarray:
    """A photo-like (375,1242,3) uint8 frame: smooth structure plus fine texture (JPEG cost
    depends on content); ``shift`` moves it sideways (consecutive frames differ)."""
    import cv2

    coarse = rng.integers(0, 255, (48, 160, 3), dtype=np.uint8)
    image = cv2.resize(coarse, KITTI_SIZE, interpolation=cv2.INTER_CUBIC).astype(np.int16)
    image = np.roll(image, shift, axis=1)
    image += rng.integers(-12, 12, image.shape, dtype=np.int16)
    return np.clip(image, 0, 255).astype(np.uint8)


def write_kitti_world(root: Path, frames: int) -> None:
    """One KITTI raw drive of ``frames`` stereo JPEG frames and its Eigen-Zhou split files."""
    import sys

    import cv2

    sys.path.insert(0, str(REPO))
    from tests.data_fixtures import DATE, DRIVE, write_kitti_calibration, write_lines

    raw = root / "kitti_raw"
    write_kitti_calibration(raw / DATE, size=KITTI_SIZE, fx=721.5, fy=721.5)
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


def kitti_config(root: Path) -> Any:
    import sys

    sys.path.insert(0, str(REPO))
    from tests.data_fixtures import make_cfg

    return make_cfg(root, "train.height=192", "train.width=640", "data.image_ext=.jpg")


def sample_bytes(item: Any) -> int:
    """Bytes of the tensors in one dataset item (what a worker hands over)."""
    import torch

    if isinstance(item, torch.Tensor):
        return item.numel() * item.element_size()
    if isinstance(item, dict):
        return sum(sample_bytes(v) for v in item.values())
    if isinstance(item, (list, tuple)):
        return sum(sample_bytes(v) for v in item)
    return 0


def in_process(dataset: Any, samples: int) -> dict:
    n = len(dataset)
    for i in range(3):  # warm-up: calibration caches, allocator
        dataset[i % n]
    start, cpu = time.perf_counter(), time.process_time()
    for i in range(samples):
        dataset[(7 * i) % n]
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    return {"samples": samples, "samples_per_cpu_second": samples / cpu, "samples_per_second": samples / wall}


def dataloader(dataset: Any, samples: int, workers: int) -> dict:
    """One epoch of exactly ``samples`` samples with ``workers`` workers (they exit at its end, so
    RUSAGE_CHILDREN then holds exactly their CPU time)."""
    import torch
    from torch.utils.data import DataLoader, RandomSampler

    from dipe.data import worker_init_fn
    from dipe.train.validate import collate

    sampler = RandomSampler(dataset, replacement=True, num_samples=samples,
                            generator=torch.Generator().manual_seed(0))
    loader = DataLoader(dataset, batch_size=8, sampler=sampler, num_workers=workers,
                        collate_fn=collate, worker_init_fn=worker_init_fn)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start, cpu = time.perf_counter(), time.process_time()
    seen = sum(batch["color_aug"].shape[0] for batch in loader)
    wall, main_cpu = time.perf_counter() - start, time.process_time() - cpu
    del loader
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    worker_cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return {"workers": workers, "samples": seen, "samples_per_second": seen / wall,
            "samples_per_second_per_worker": seen / wall / workers,
            "samples_per_worker_cpu_second": seen / worker_cpu if worker_cpu > 0 else None,
            "main_process_cpu_ms_per_sample": 1e3 * main_cpu / seen}


def training_order(cfg: Any, settings: Settings) -> list[dict]:
    """One training's samples in the trainer's order, cache off and on (fresh datasets)."""
    from dipe.data import build_dataset

    rows = []
    for budget in (0.0, cfg.data.frame_cache_mib):
        dataset = build_dataset(mini_config(f"data.frame_cache_mib={budget}"), "train")
        epochs = training_epochs(cfg, dataset)
        order = [i for _ in range(1 if settings.quick else cfg.train.epochs) for i in next(epochs)]
        cpu = time.process_time()
        for i in order:
            dataset[i]
        cpu = time.process_time() - cpu
        rows.append({"frame_cache_mib": budget, "samples": len(order),
                     "cpu_ms_per_sample": 1e3 * cpu / len(order),
                     "cache_hits": dataset.cache.hits, "cache_misses": dataset.cache.misses,
                     "cache_mib_held": dataset.cache.nbytes / 2 ** 20})
    return rows


def conversion(dataset: Any, settings: Settings) -> dict:
    from dipe.train.validate import collate

    batch = collate([dataset[i % len(dataset)] for i in range(8)])
    cost = timed(lambda: batch_to_device(batch, "cpu"), settings.reps(10))
    moved = batch_to_device(batch, "cpu")
    return {"cpu_ms_per_sample": 1e3 * cost["cpu"]["median"] / 8,
            "wall_ms_per_sample": 1e3 * cost["wall"]["median"] / 8,
            "dtype_after": str(moved["color_aug"].dtype)}


def measure(name: str, cfg: Any, settings: Settings) -> dict:
    from dipe.data import build_dataset

    dataset = build_dataset(cfg, "train")
    item = dataset[0]
    samples = 8 if settings.quick else 64
    workers = [1] if settings.quick else [1, 2]
    return {"world": name, "size": f"{cfg.train.width}x{cfg.train.height}", "frames": list(cfg.method.frames),
            "image_dtype": str(item["color_aug"].dtype), "bytes_per_sample": sample_bytes(item),
            "in_process": in_process(dataset, samples),
            "dataloader": [dataloader(dataset, samples, w) for w in workers],
            "to_device": conversion(dataset, settings)}


def run(settings: Settings) -> dict:
    worlds = [measure("mini synthetic (PNG 416x128)", mini_config(), settings)]
    worlds[0]["training_order"] = training_order(mini_config(), settings)
    if not settings.quick:
        with tempfile.TemporaryDirectory(prefix="bench_loader_") as tmp:
            write_kitti_world(Path(tmp), frames=24)
            worlds.append(measure("KITTI-sized JPEG (1242x375, q92)", kitti_config(Path(tmp)), settings))
    return {"worlds": worlds, "note": " ".join(__doc__.split("\n\n")[1].split())}


def report(result: dict) -> str:
    rows = []
    for w in result["worlds"]:
        loaders = "; ".join(f"{d['workers']}w {d['samples_per_second']:.1f}/s "
                            f"({d['samples_per_worker_cpu_second'] or float('nan'):.1f}/worker-CPU-s)"
                            for d in w["dataloader"])
        rows.append([w["world"], w["size"], w["image_dtype"], f"{w['bytes_per_sample'] / 2 ** 20:.2f}",
                     f"{w['in_process']['samples_per_cpu_second']:.1f}", loaders,
                     f"{w['to_device']['cpu_ms_per_sample']:.2f}"])
    order = [[f"{r['frame_cache_mib']:g}", r["samples"], f"{r['cpu_ms_per_sample']:.1f}",
              f"{r['cache_hits']} / {r['cache_misses']}", f"{r['cache_mib_held']:.1f}"]
             for w in result["worlds"] for r in w.get("training_order", [])]
    return ("training samples (frames 0,-1,+1, jitter, flip, 4 scales)\n" + table(
        rows, ["world", "size", "dtype", "MiB/sample", "per CPU-s (1 worker)", "DataLoader",
               "to_device ms/sample"])
            + "\none mini training's samples in the trainer's order (mini world)\n" + table(
                order, ["frame cache MiB", "samples", "CPU ms/sample", "frame hits / misses",
                        "MiB held"]))
