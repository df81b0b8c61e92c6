"""The torch datasets: one ``FrameDataset`` over any ``FrameSource``, and ``build_dataset(cfg, ...)``.

An item (see docs/contracts.md, "Data"); its images are uint8 (0..255) and become float32 in
[0,1] on the device (``dipe.data.batch_to_device``):

- ``"color"``: list over scales r of (F,3,H/2^r,W/2^r) uint8, frames in ``cfg.method.frames``
  order, flipped with the sample, not jittered; level 0 resized from the image on disk and every
  level from the one above (``data.resize``: Pillow's Lanczos or area);
- ``"color_aug"``: (F,3,H,W) uint8, the network input, colour-jittered identically for every frame
  (the very tensor ``color[0]`` when the sample is not jittered: do not modify it in place);
- ``"K"``: (4,4) float32 pixel intrinsics at network resolution: the normalised K (the sample's
  calibration, or one fixed K per ``method.intrinsics``) times W and H, ``c_x -> 1 - c_x``
  (normalised) when flipped;
- stereo supervision: ``"stereo_color"`` list over scales of (3,h,w) uint8, ``"stereo_T"`` (4,4), the
  target -> partner transform: x translation ``-sign(baseline) * b`` (``-`` for the left camera,
  sign flipped with the sample) with ``b = 0.1`` (``MONODEPTH2_STEREO_BASELINE``, Monodepth2's
  convention, ``method.stereo_baseline: monodepth2``) or the calibrated baseline (``metric``);
- depth supervision: ``"depth_target"`` (1,H,W) sparse metric depth, 0 = none;
- ``with_depth``: ``"depth_gt"`` (1,H0,W0) metres, 0 = none;
- ``oracle`` (the synthetic world's truth, ``method.masks`` ``oracle``): ``"oracle_keep"``
  (S,H,W) bool, per source the pixels neither moving nor hidden in it (:func:`dipe.data.truth.oracle_keep`),
  flipped with the sample;
- ``with_truth`` (validation on the synthetic world): the target's exact ``"truth_depth"``
  (1,H0,W0) float32 metres (0 = sky) and motion-pattern labels ``"motion_gt"`` (1,H0,W0) uint8;
- ``"index"``: int; ``"flipped"``: bool.

OpenCV threads are off in this process and in every worker (``worker_init_fn``), so several
DataLoader workers use one core each.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset

from dipe.data.augment import build_pyramid, jitter_uint8, flip_intrinsics, resize_sparse_depth, sample_jitter
from dipe.data.calib import Camera, normalised_intrinsics
from dipe.data.cityscapes import NOMINAL_K_NORMALISED, CityscapesSource, crop_bottom
from dipe.data.errors import DataError, dataset_missing, split_missing
from dipe.data.frame_cache import FrameCache
from dipe.data.images import read_bgr, resize_image
from dipe.data.kitti import KittiRawSource
from dipe.data.odometry import OdometrySource
from dipe.data.source import FrameSource
from dipe.data.splits import SPLIT_FILES, read_split_file, split_files
from dipe.data.truth import DriveTruth, oracle_keep

cv2.setNumThreads(0)

__all__ = ["FrameDataset", "DatasetOptions", "MONODEPTH2_STEREO_BASELINE", "build_dataset", "build_source", "worker_init_fn",
           "averaged_intrinsics", "fixed_intrinsics", "has_truth", "DATASET_ROOTS"]

MONODEPTH2_STEREO_BASELINE = 0.1
"""Monodepth2 trains stereo with this nominal baseline (its evaluation multiplies depth by 5.4)."""

# cfg.method.dataset -> the data folder (cfg.data_path name) it reads
DATASET_ROOTS = {"kitti_eigen_zhou": "kitti_raw", "kitti_eigen_full": "kitti_raw", "kitti_benchmark": "kitti_raw",
                 "kitti_odometry": "kitti_odometry", "cityscapes": "cityscapes"}


def worker_init_fn(worker_id: int) -> None:
    """DataLoader ``worker_init_fn``: one thread per worker for OpenCV and torch, numpy seeded
    from the worker's torch seed (DataLoader seeds torch and ``random`` per worker)."""
    cv2.setNumThreads(0)
    torch.set_num_threads(1)
    np.random.seed(torch.initial_seed() % 2**32)


@dataclass(frozen=True)
class DatasetOptions:
    """What a FrameDataset returns. ``K_normalised``: one (3,3) normalised K for every sample
    (``intrinsics: averaged``), else each sample's calibration."""

    height: int
    width: int
    offsets: tuple[int, ...] = (0, -1, 1)
    num_scales: int = 4
    augment: bool = False
    jitter: bool = True
    flip: bool = True
    stereo: bool = False
    depth_target: bool = False
    with_depth: bool = False
    stereo_baseline: float | None = MONODEPTH2_STEREO_BASELINE  # None: the calibrated baseline
    resize: str = "lanczos"  # data.resize: lanczos | area
    K_normalised: tuple[tuple[float, ...], ...] | None = None
    oracle: bool = False  # "oracle_keep" from the world's truth
    with_truth: bool = False  # "truth_depth", "motion_gt" from the world's truth


def _channels_first(images: np.ndarray) -> torch.Tensor:
    """(F,H,W,3) uint8 -> contiguous (F,3,H,W) uint8 tensor."""
    return torch.from_numpy(np.ascontiguousarray(images.transpose(0, 3, 1, 2)))


class FrameDataset(Dataset):
    """Training/validation items of one split, from any FrameSource (one code path for every
    format, the synthetic world included)."""

    def __init__(self, source: FrameSource, options: DatasetOptions, cache_bytes: int = 0,
                 truth: DriveTruth | None = None) -> None:
        """``cache_bytes``: memory for frames read once and kept as their network-size pyramids
        (``dipe.data.frame_cache``; items are the same bytes with or without it; 0: off).
        ``truth``: the world's truth reader, needed by ``options.oracle`` and ``with_truth``."""
        if options.offsets[0] != 0:
            raise ValueError(f"FrameDataset: the first frame must be the target 0, got {options.offsets}")
        if (options.oracle or options.with_truth) and truth is None:
            raise ValueError("FrameDataset: options.oracle / with_truth need the world's truth reader")
        self.source = source
        self.options = options
        self.cache = FrameCache(cache_bytes)
        self.truth = truth

    def __len__(self) -> int:
        return len(self.source)

    def _read(self, path: Path, camera: Camera, index: int) -> np.ndarray:
        """One frame as (H0,W0,3) uint8 BGR after the dataset's crop, its size checked."""
        image = read_bgr(path)
        if self.source.crop_bottom_quarter:
            image = crop_bottom(image)
        if camera.check_size and (image.shape[1], image.shape[0]) != tuple(camera.size):
            raise DataError(
                f"{path}: image is {image.shape[1]}x{image.shape[0]} but its calibration "
                f"{camera.source} says {camera.size[0]}x{camera.size[1]} "
                f"(split line {self.source.line(index).where()})")
        return image

    def _frame_pyramid(self, path: Path, camera: Camera, index: int, flip: bool
                       ) -> tuple[tuple[np.ndarray, ...], tuple[int, int]]:
        """One frame's pyramid, per scale r (H/2^r,W/2^r,3) uint8 RGB (mirrored if ``flip``), and
        its on-disk size (W0,H0): from the cache, or built and offered to it. Building it is
        what an uncached item does to each of its frames: read, check, resize to network size,
        BGR -> RGB, mirror, the pyramid; the cached mirror image of the frame, if any, saves the
        read and the resize (mirroring commutes with both)."""
        cached = self.cache.get((path, flip))
        if cached is not None:
            return cached
        opts = self.options
        mirror = self.cache.peek((path, not flip))
        if mirror is not None:
            frame, size = mirror[0][0][:, ::-1], mirror[1]
        else:
            image = self._read(path, camera, index)
            frame = cv2.cvtColor(resize_image(image, opts.height, opts.width, opts.resize), cv2.COLOR_BGR2RGB)
            size = (image.shape[1], image.shape[0])
            if flip:
                frame = frame[:, ::-1]
        levels = build_pyramid(np.ascontiguousarray(frame)[None], opts.num_scales, opts.resize)
        pyramid = tuple(level[0] for level in levels)
        self.cache.put((path, flip), pyramid, size)
        return pyramid, size

    def _pyramid(self, paths: Sequence[Path], camera: Camera, index: int, flip: bool
                 ) -> tuple[list[np.ndarray], tuple[int, int]]:
        """The frames at ``paths`` as a pyramid, per scale r (F,H/2^r,W/2^r,3) uint8 RGB
        (mirrored if ``flip``; every level resized from the one above, ``build_pyramid``), and
        the on-disk size (W0,H0), the same for every frame."""
        size = None
        pyramids = []
        for path in paths:
            pyramid, frame_size = self._frame_pyramid(path, camera, index, flip)
            if size is None:
                size = frame_size
            elif frame_size != size:
                raise DataError(f"{path}: image is {frame_size[0]}x{frame_size[1]}, the target "
                                f"frame of {self.source.line(index).where()} is {size[0]}x{size[1]}")
            pyramids.append(pyramid)
        return [np.stack([pyramid[r] for pyramid in pyramids]) for r in range(self.options.num_scales)], size

    def __getitem__(self, index: int) -> dict[str, Any]:
        opts, source = self.options, self.source
        flip = bool(opts.augment and opts.flip and torch.rand(()) < 0.5)
        jitter = sample_jitter() if opts.augment and opts.jitter and torch.rand(()) < 0.5 else None

        camera = source.camera(index)
        paths = [source.frame_path(index, offset) for offset in opts.offsets]
        pyramid, size = self._pyramid(paths, camera, index, flip)
        images = pyramid[0]

        if opts.K_normalised is not None:
            K_norm = np.array(opts.K_normalised, np.float64)
        else:
            K_norm = normalised_intrinsics(camera.K, size)
        if flip:
            K_norm = flip_intrinsics(K_norm)
        K = np.eye(4, dtype=np.float32)
        K[0, :3] = K_norm[0] * opts.width
        K[1, :3] = K_norm[1] * opts.height

        color = [_channels_first(level) for level in pyramid]
        item: dict[str, Any] = {
            "color": color,
            # not jittered: the very tensor color[0] (batching copies it anyway)
            "color_aug": _channels_first(jitter_uint8(images, jitter)) if jitter is not None else color[0],
            "K": torch.from_numpy(K),
            "index": index,
            "flipped": flip,
        }

        if opts.stereo:
            partner_camera = source.camera(index, partner=True)
            partner, _ = self._pyramid([source.frame_path(index, 0, partner=True)], partner_camera, index, flip)
            item["stereo_color"] = [_channels_first(level)[0] for level in partner]
            T = np.eye(4, dtype=np.float32)
            baseline = camera.baseline if opts.stereo_baseline is None else \
                float(np.copysign(opts.stereo_baseline, camera.baseline))
            T[0, 3] = -baseline * (-1.0 if flip else 1.0)
            item["stereo_T"] = torch.from_numpy(T)

        if opts.depth_target or opts.with_depth:
            depth = source.depth(index)
            if depth.shape != (size[1], size[0]):
                raise DataError(f"{source.line(index).where()}: depth ground truth is "
                                f"{depth.shape[1]}x{depth.shape[0]}, the image {size[0]}x{size[1]}")
            if flip:
                depth = np.ascontiguousarray(depth[:, ::-1])
            if opts.depth_target:
                target = resize_sparse_depth(depth, opts.height, opts.width)
                item["depth_target"] = torch.from_numpy(target[None])
            if opts.with_depth:
                item["depth_gt"] = torch.from_numpy(np.ascontiguousarray(depth, np.float32)[None])

        if opts.oracle or opts.with_truth:
            item.update(self._truth_entries(index, size, flip))
        return item

    def _truth_entries(self, index: int, size: tuple[int, int], flip: bool) -> dict[str, torch.Tensor]:
        """The item's ``oracle_keep`` and / or ``truth_depth``, ``motion_gt`` (module docstring)."""
        opts, line = self.options, self.source.line(index)
        folder, frame, side = line.fields[0], int(line.fields[1]), line.fields[-1]
        offsets = opts.offsets if opts.oracle else (0,)
        depth, motion, poses, K = self.truth.frames(folder, side, [frame + o for o in offsets], line.where())
        if depth.shape[1:] != (size[1], size[0]):
            raise DataError(f"{self.truth.path(folder)}: truth is {depth.shape[2]}x{depth.shape[1]}, "
                            f"the image of {line.where()} {size[0]}x{size[1]}")
        out: dict[str, torch.Tensor] = {}
        if opts.oracle:
            out["oracle_keep"] = torch.from_numpy(
                oracle_keep(depth, motion, poses, K, opts.height, opts.width, flip))
        if opts.with_truth:
            target_depth, target_motion = depth[0], motion[0]
            if flip:
                target_depth, target_motion = target_depth[:, ::-1], target_motion[:, ::-1]
            out["truth_depth"] = torch.from_numpy(np.ascontiguousarray(target_depth)[None])
            out["motion_gt"] = torch.from_numpy(np.ascontiguousarray(target_motion)[None])
        return out


# ----------------------------------------------------------------------------------------------
# From the configuration
# ----------------------------------------------------------------------------------------------
def _require_folder(cfg: Any, name: str) -> Path:
    path = cfg.data_path(name)
    if not path.is_dir():
        raise dataset_missing(name, path, cfg.data.synthetic, cfg.profile)
    return path


def _split_lines(cfg: Any, dataset: str, split: str) -> list:
    splits_dir = _require_folder(cfg, "splits")
    lines = []
    for path in split_files(dataset, split, splits_dir):
        if not path.is_file():
            raise split_missing(path, cfg.data.synthetic, cfg.profile)
        lines.extend(read_split_file(path, (3, 4) if dataset == "cityscapes" else (3,)))
    if not lines:
        raise DataError(f"{', '.join(map(str, split_files(dataset, split, splits_dir)))}: the split is empty")
    return lines


def split_dataset(cfg: Any) -> str:
    """Whose split lists ``cfg`` trains and validates on: ``cfg.method.dataset``, except that
    stereo-supervised KITTI variants read ``kitti_eigen_full`` when ``data.stereo_train_split``
    says ``eigen_full`` (Monodepth2-S on the paper profile, as Monodepth2 trained it)."""
    dataset = cfg.method.dataset
    if (dataset == "kitti_eigen_zhou" and cfg.method.supervision == "stereo"
            and cfg.data.stereo_train_split == "eigen_full"):
        return "kitti_eigen_full"
    return dataset


def build_source(cfg: Any, split: str, dataset: str | None = None) -> FrameSource:
    """The FrameSource of ``split`` of ``split_dataset(cfg)`` (or ``dataset``)."""
    dataset = dataset or split_dataset(cfg)
    if dataset == "folder":  # your own frames: dipe.data.folder generates its split lists
        from dipe.data.folder import build_folder_source

        return build_folder_source(cfg, split)
    if dataset not in DATASET_ROOTS:
        raise DataError(f"unknown dataset {dataset!r}; known: {', '.join(DATASET_ROOTS)}")
    root = _require_folder(cfg, DATASET_ROOTS[dataset])
    lines = _split_lines(cfg, dataset, split)
    if dataset in ("kitti_eigen_zhou", "kitti_eigen_full", "kitti_benchmark"):
        # the benchmark's ground truth is the annotated depth, the Eigen splits' the velodyne scan
        return KittiRawSource(root, lines, cfg.data.image_ext,
                              annotated_depth=cfg.data_path("kitti_depth") if dataset == "kitti_benchmark" else None)
    if dataset == "kitti_odometry":
        return OdometrySource(root, lines, cfg.data.image_ext)
    return CityscapesSource(root, lines)


_AVERAGED: dict[tuple, tuple[tuple[float, ...], ...]] = {}


def averaged_intrinsics(cfg: Any, dataset: str | None = None) -> tuple[tuple[float, ...], ...]:
    """One normalised (3,3) K for the whole dataset (``intrinsics: averaged``, as Monodepth2):
    focal lengths averaged over the training samples' calibrations, principal point at the
    centre. Falls back to the test split's samples when there is no training list."""
    dataset = dataset or split_dataset(cfg)
    key = (dataset, str(cfg.data_path("splits")), str(cfg.data_path(DATASET_ROOTS[dataset])))
    if key not in _AVERAGED:
        available = [s for s in ("train", "val", "test") if s in SPLIT_FILES[dataset]]
        source, last_error = None, None
        for split in available:
            try:
                source = build_source(cfg, split, dataset)
                break
            except DataError as err:
                last_error = err
        if source is None:
            raise last_error  # type: ignore[misc]
        counts: dict[Any, list[int]] = {}
        for index in range(len(source)):
            counts.setdefault(source.group(index), []).append(index)
        fx = fy = 0.0
        for members in counts.values():
            K = source.camera(members[0]).normalised()
            fx += K[0, 0] * len(members)
            fy += K[1, 1] * len(members)
        n = len(source)
        _AVERAGED[key] = ((fx / n, 0.0, 0.5), (0.0, fy / n, 0.5), (0.0, 0.0, 1.0))
    return _AVERAGED[key]


def fixed_intrinsics(cfg: Any) -> tuple[tuple[float, ...], ...] | None:
    """The one normalised (3,3) K of every sample, or None for each sample's calibration
    (``method.intrinsics``: ``nominal`` = Cityscapes' nominal camera, ``averaged``, ``calibrated``)."""
    if cfg.method.intrinsics == "nominal":
        return NOMINAL_K_NORMALISED
    if cfg.method.intrinsics == "averaged":
        return averaged_intrinsics(cfg)
    return None


def has_truth(cfg: Any, dataset: str | None = None) -> bool:
    """Whether ``cfg`` reads the synthetic world's KITTI drives with their truth files."""
    dataset = dataset or split_dataset(cfg)
    return (bool(cfg.data.synthetic) and bool(cfg.synthetic.truth)
            and dataset in ("kitti_eigen_zhou", "kitti_eigen_full", "kitti_benchmark"))


def build_dataset(cfg: Any, split: str, augment: bool | None = None, with_depth: bool = False) -> FrameDataset:
    """The torch Dataset of ``split`` ("train" | "val" | "test") for ``cfg``.

    ``augment`` defaults to True for "train" only (``cfg.train.jitter`` / ``cfg.train.flip`` say
    which). The test split gives target frames only. Every frame, neighbour and partner a sample
    needs is checked to exist before this returns. Training items carry ``oracle_keep`` where
    ``method.masks`` has ``oracle``; validation items with depth on the synthetic world's KITTI
    drives carry the truth (``truth_depth``, ``motion_gt``) for the per-pattern curves.
    """
    if split not in ("train", "val", "test"):
        raise ValueError(f"build_dataset: split must be train, val or test, got {split!r}")
    method = cfg.method
    source = build_source(cfg, split)
    test = split == "test"
    options = DatasetOptions(
        height=cfg.train.height,
        width=cfg.train.width,
        offsets=(0,) if test else tuple(method.frames),
        num_scales=method.num_scales,
        augment=(split == "train") if augment is None else bool(augment),
        jitter=cfg.train.jitter,
        flip=cfg.train.flip,
        stereo=method.supervision == "stereo" and not test,
        depth_target=method.supervision == "depth" and not test,
        with_depth=with_depth,
        resize=cfg.data.resize,
        stereo_baseline=MONODEPTH2_STEREO_BASELINE if method.stereo_baseline == "monodepth2" else None,
        K_normalised=fixed_intrinsics(cfg),
        oracle="oracle" in method.masks and not test,  # validation too: its loss and snapshots
        with_truth=split == "val" and with_depth and has_truth(cfg),
    )
    if options.oracle and not has_truth(cfg):
        raise DataError(f"variant {cfg.variant!r}: method.masks has 'oracle', which needs the synthetic "
                        f"world's KITTI drives with truth (data.synthetic and synthetic.truth: true; "
                        f"dataset {split_dataset(cfg)!r}, profile {cfg.profile!r})")
    truth = DriveTruth(cfg.data_path("truth") / "kitti_raw") if options.oracle or options.with_truth else None
    source.check(options.offsets, stereo=options.stereo, depth=options.depth_target or with_depth)
    # each process that reads (the main one, or every DataLoader worker) has its own cache
    cache_bytes = int(cfg.data.frame_cache_mib * 2**20) // max(1, cfg.data.num_workers)
    return FrameDataset(source, options, cache_bytes=cache_bytes, truth=truth)
