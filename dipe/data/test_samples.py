"""What the evaluation protocols read: test images with ground truth, and odometry snippets.

- ``eval_samples(cfg, "eigen")``: the 697 (on KITTI) lines of ``eigen/test_files.txt`` with the
  velodyne ground truth (from ``<splits>/eigen/gt_depths.npz`` when exported, else projected on
  the fly) and, when ``<motion_labels>/eigen/`` exists, the motion-pattern labels.
- ``eval_samples(cfg, "benchmark")``: ``depth_selection/val_selection_cropped`` (1000 images).
- ``eval_samples(cfg, "cityscapes")``: our Cityscapes test split (the official val set), the
  bottom quarter already dropped, with depth from disparity and the labelIds.
- ``odometry_snippets(cfg, sequence, length)``: every run of ``length`` consecutive frames.

``export_eigen_gt`` writes ``gt_depths.npz`` without pickles: key ``names`` (the split lines) and
one key ``depth_<index:04d>`` per line.
"""

from __future__ import annotations

import re
import zipfile
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from dipe.data.cityscapes import (CityscapesSource, cityscapes_path, crop_bottom, read_disparity_depth)
from dipe.data.datasets import _require_folder, build_source
from dipe.data.errors import DataError, dataset_missing
from dipe.data.images import read_label_png, read_rgb
from dipe.data.kitti import KittiRawSource
from dipe.data.kitti_depth import read_depth_png, read_intrinsics_txt, val_selection_images
from dipe.data.odometry import load_odometry_calibration, odometry_image_path, read_poses, sequence_dir
from dipe.data.source import DirectoryListing

__all__ = ["EvalSample", "OdometrySnippet", "eval_samples", "odometry_snippets", "export_eigen_gt",
           "eigen_gt_path", "load_motion_labels_index", "MOTION_PATTERNS"]

MOTION_PATTERNS = {0: "background", 1: "similar", 2: "dissimilar", 3: "slow", 4: "pedestrian",
                   5: "cyclist"}


@dataclass(frozen=True)
class EvalSample:
    """One test image: ``image`` (H0,W0,3) uint8 RGB, ``depth_gt`` (H0,W0) float32 metres
    (0 = none), ``K`` (3,3) pixel intrinsics of the image, ``motion_labels`` (H0,W0) uint8 or
    None, ``semantic`` (H0,W0) uint8 Cityscapes labelIds or None."""

    name: str
    image: np.ndarray
    depth_gt: np.ndarray
    K: np.ndarray
    motion_labels: np.ndarray | None = None
    semantic: np.ndarray | None = None


@dataclass(frozen=True)
class OdometrySnippet:
    """``images`` (L,H0,W0,3) uint8, ``poses`` (L,4,4) float64 camera-to-world, ``K`` (3,3);
    ``start``: the first frame's index in the sequence."""

    images: np.ndarray
    poses: np.ndarray
    K: np.ndarray
    start: int = 0


def eigen_gt_path(cfg: Any) -> Path:
    return cfg.data_path("splits") / "eigen" / "gt_depths.npz"


def _eigen_source(cfg: Any) -> KittiRawSource:
    source = build_source(cfg, "test", "kitti_eigen_zhou")
    assert isinstance(source, KittiRawSource)
    source.check((0,), depth=False)
    return source


def export_eigen_gt(cfg: Any, path: Path | None = None, progress: bool = True) -> Path:
    """Project the velodyne scans of every Eigen test line and write ``gt_depths.npz``."""
    from tqdm import tqdm

    source = _eigen_source(cfg)
    source.check((0,), depth=True)
    path = Path(path) if path is not None else eigen_gt_path(cfg)
    names = np.array([source.line(i).text for i in range(len(source))])
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    try:  # an .npz written one array at a time (a full real export would not fit in memory at once)
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as archive:
            _write_npy(archive, "names", names)
            for i in tqdm(range(len(source)), desc="eigen ground truth", disable=not progress):
                _write_npy(archive, f"depth_{i:04d}", source.depth(i))
        tmp.replace(path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _write_npy(archive: zipfile.ZipFile, key: str, array: np.ndarray) -> None:
    with archive.open(f"{key}.npy", "w", force_zip64=True) as handle:
        np.lib.format.write_array(handle, np.asarray(array), allow_pickle=False)


class _ExportedGT:
    """Reads an exported gt_depths.npz, checked against the split it must belong to."""

    def __init__(self, path: Path, names: list[str]) -> None:
        self.path = path
        self.npz = np.load(path, allow_pickle=False)
        if "names" not in self.npz.files:
            raise DataError(f"{path}: no 'names' key; re-export it with `python -m dipe data export-gt`")
        stored = [str(n) for n in self.npz["names"]]
        if stored != names:
            raise DataError(f"{path}: exported for another eigen/test_files.txt ({len(stored)} lines, "
                            f"this one has {len(names)}); re-export it with `python -m dipe data export-gt`")

    def __getitem__(self, index: int) -> np.ndarray:
        key = f"depth_{index:04d}"
        if key not in self.npz.files:
            raise DataError(f"{self.path}: missing key {key!r}")
        return self.npz[key].astype(np.float32)


_LABEL_NAME = re.compile(r"^(\d+)\.png$")


def load_motion_labels_index(folder: Path, count: int) -> list[Path] | None:
    """The label PNG of each of ``count`` test lines, in order, or None without the folder.

    Files are ``<index:03d>.png``, numbered from 0 or (as the DiPE authors' files) from 1, one per
    line; anything else is an error naming the folder.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return None
    numbered = {}
    for p in folder.iterdir():
        m = _LABEL_NAME.match(p.name)
        if m:
            numbered[int(m[1])] = p
    if not numbered:
        raise DataError(f"{folder}: no '<index:03d>.png' motion-label files")
    base = min(numbered)
    expected = set(range(base, base + count))
    if base not in (0, 1) or set(numbered) != expected:
        missing = sorted(expected - set(numbered))[:5]
        extra = sorted(set(numbered) - expected)[:5]
        raise DataError(f"{folder}: expected {count} label files numbered {base:03d}..{base + count - 1:03d} "
                        f"(one per line of eigen/test_files.txt), found {len(numbered)}"
                        + (f"; missing e.g. {[f'{i:03d}.png' for i in missing]}" if missing else "")
                        + (f"; unexpected e.g. {[f'{i:03d}.png' for i in extra]}" if extra else ""))
    return [numbered[base + i] for i in range(count)]


def _check_shape(what: np.ndarray, image: np.ndarray, path: Path, kind: str) -> None:
    if what.shape[:2] != image.shape[:2]:
        raise DataError(f"{path}: {kind} is {what.shape[1]}x{what.shape[0]}, the image is "
                        f"{image.shape[1]}x{image.shape[0]}")


def _eigen_samples(cfg: Any) -> Iterator[EvalSample]:
    source = _eigen_source(cfg)
    names = [source.line(i).text for i in range(len(source))]
    gt_file = eigen_gt_path(cfg)
    exported = _ExportedGT(gt_file, names) if gt_file.is_file() else None
    if exported is None:
        source.check((0,), depth=True)
    labels = load_motion_labels_index(cfg.data_path("motion_labels") / "eigen", len(source))
    for i in range(len(source)):
        path = source.frame_path(i)
        image = read_rgb(path)
        camera = source.camera(i)
        if (image.shape[1], image.shape[0]) != tuple(camera.size):
            raise DataError(f"{path}: image is {image.shape[1]}x{image.shape[0]} but its calibration "
                            f"{camera.source} says {camera.size[0]}x{camera.size[1]}")
        depth = exported[i] if exported is not None else source.depth(i)
        _check_shape(depth, image, gt_file if exported is not None else path, "depth ground truth")
        motion = None
        if labels is not None:
            motion = read_label_png(labels[i], max_label=max(MOTION_PATTERNS))
            _check_shape(motion, image, labels[i], "label map")
        yield EvalSample(names[i], image, depth, camera.K.astype(np.float64), motion, None)


def _benchmark_samples(cfg: Any) -> Iterator[EvalSample]:
    root = _require_folder(cfg, "kitti_depth")
    for item in val_selection_images(root):
        image = read_rgb(item.image)
        depth = read_depth_png(item.depth)
        _check_shape(depth, image, item.depth, "depth ground truth")
        yield EvalSample(item.name, image, depth, read_intrinsics_txt(item.intrinsics), None, None)


def _cityscapes_samples(cfg: Any) -> Iterator[EvalSample]:
    source = build_source(cfg, "test", "cityscapes")
    assert isinstance(source, CityscapesSource)
    source.check((0,), depth=True)
    for i in range(len(source)):
        s = source.lines[i]
        path = source.frame_path(i)
        image = crop_bottom(read_rgb(path))
        depth = read_disparity_depth(source.root, s.split, s.city, s.seq, s.frame, crop=True)
        _check_shape(depth, image, cityscapes_path(source.root, "disparity", s.split, s.city, s.seq, s.frame),
                     "disparity (cropped)")
        label_path = cityscapes_path(source.root, "labelIds", s.split, s.city, s.seq, s.frame)
        semantic = None
        if label_path.is_file():
            semantic = crop_bottom(read_label_png(label_path))
            _check_shape(semantic, image, label_path, "label map (cropped)")
        yield EvalSample(s.line.text, np.ascontiguousarray(image), depth,
                         source.camera(i).K.astype(np.float64), None, semantic)


def eval_samples(cfg: Any, protocol: str) -> Iterator[EvalSample]:
    """The test samples of ``protocol`` ("eigen" | "benchmark" | "cityscapes"), in order."""
    readers = {"eigen": _eigen_samples, "benchmark": _benchmark_samples, "cityscapes": _cityscapes_samples}
    if protocol not in readers:
        raise ValueError(f"eval_samples: protocol must be one of {', '.join(readers)}, got {protocol!r}")
    return readers[protocol](cfg)


def odometry_snippets(cfg: Any, sequence: int, length: int = 5) -> Iterator[OdometrySnippet]:
    """The runs of ``length`` consecutive frames of ``sequence`` (image_2) starting at frames
    ``0 … N - length - 1``, with the ground-truth poses (camera-to-world) and the left camera's K:
    N frames give N - length snippets, the authors' ``range(N - length)`` (the run ending on the
    last frame is not evaluated)."""
    if length < 2:
        raise ValueError(f"odometry_snippets: length must be >= 2, got {length}")
    root = _require_folder(cfg, "kitti_odometry")
    pose_file = root / "poses" / f"{sequence:02d}.txt"
    poses = read_poses(pose_file)
    image_dir = sequence_dir(root, sequence) / "image_2"
    if not image_dir.is_dir():
        raise dataset_missing("kitti_odometry", image_dir, cfg.data.synthetic, cfg.profile)
    listing = DirectoryListing()
    ext = listing.pick_extension(image_dir, cfg.data.image_ext, (".png", ".jpg"))
    frames = sorted(n for n in listing.names(image_dir) if n.endswith(ext))
    if len(frames) != len(poses):
        raise DataError(f"{pose_file}: {len(poses)} poses but {image_dir} holds {len(frames)} '{ext}' frames")
    K = load_odometry_calibration(root, sequence)[2][:, :3].copy()
    window: deque[np.ndarray] = deque(maxlen=length)
    for frame in range(len(poses)):
        window.append(read_rgb(odometry_image_path(root, sequence, frame, 2, ext)))
        start = frame - length + 1
        if len(window) == length and start < len(poses) - length:
            yield OdometrySnippet(np.stack(window), poses[start:frame + 1].copy(), K, start)
