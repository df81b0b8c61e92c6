"""How much of what the networks see moves: each motion pattern's share of a split, beside KITTI's.

The paper's argument rests on the moving objects being few (Table IV: 3.71 % of the test's
ground-truth pixels), so a world's traffic is measured as KITTI's was, per split:

- ``pixels``: each pattern's share of all pixels of the split's label maps (the target frames);
- ``gt_pixels`` (test split): its share of the pixels the Eigen protocol evaluates (ground truth
  in (1e-3, 80) m inside the Garg/Eigen crop), Table IV's "Amount, Percent" column;
- ``frames``: the share of frames that hold at least one pixel of the pattern;
- ``vehicles`` (synthetic world): of the vehicles' pixels (Cityscapes labelIds car, truck, bus),
  the share that is parked (labelled background) and that moves (similar, dissimilar, slow);
- ``dissimilar_position``: where the dissimilarly moving (oncoming or crossing) vehicles stand,
  their pixels' shares in the image's left, centre and right thirds and their mean row and column
  (fractions of the image height and width).

On the real data only the test split has labels (the authors' PNGs); on the synthetic world the
training and validation splits are read from the world's truth (``<root>/truth/kitti_raw``).
:data:`KITTI_REFERENCE_FILE` holds the same figures computed by :func:`label_statistics` from the
authors' 697 label PNGs (``kitti_traffic.yaml``; Table IV's column is among the paper's numbers,
``dipe/report/paper_numbers.yaml``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np
import yaml

from dipe.data.errors import DataError
from dipe.data.images import read_label_png
from dipe.data.splits import read_split_file, split_files
from dipe.data.test_samples import MOTION_PATTERNS, eval_samples
from dipe.evaluate.eigen import valid_mask

__all__ = ["PATTERNS", "VEHICLE_IDS", "LabelCounts", "label_statistics", "split_statistics",
           "traffic_statistics", "kitti_reference", "KITTI_REFERENCE_FILE", "ratio_to_kitti"]

PATTERNS = tuple(MOTION_PATTERNS[i] for i in sorted(MOTION_PATTERNS))
"""background, similar, dissimilar, slow, pedestrian, cyclist (labels 0-5)."""
MOVING = PATTERNS[1:]
VEHICLE_IDS = (26, 27, 28)
"""Cityscapes labelIds of the world's vehicles: car, truck, bus."""
MOVING_VEHICLE_LABELS = (1, 2, 3)
"""similar, dissimilar and slow: the patterns that are vehicles."""
KITTI_REFERENCE_FILE = Path(__file__).with_name("kitti_traffic.yaml")


@dataclass
class LabelCounts:
    """Running counts over label maps (H,W) uint8 of the six patterns."""

    frames: int = 0
    pixels: np.ndarray = field(default_factory=lambda: np.zeros(len(PATTERNS), np.int64))
    frames_with: np.ndarray = field(default_factory=lambda: np.zeros(len(PATTERNS), np.int64))
    gt_pixels: np.ndarray = field(default_factory=lambda: np.zeros(len(PATTERNS), np.int64))
    parked_vehicle: int = 0
    moving_vehicle: int = 0
    semantic_pixels: int = 0
    dissimilar_thirds: np.ndarray = field(default_factory=lambda: np.zeros(3, np.int64))
    dissimilar_row_sum: float = 0.0
    dissimilar_col_sum: float = 0.0
    has_gt: bool = False
    has_vehicles: bool = False

    def add(self, labels: np.ndarray, valid: np.ndarray | None = None,
            semantic: np.ndarray | None = None) -> None:
        """Count one frame: ``labels`` (H,W) motion patterns, ``valid`` (H,W) bool the evaluated
        ground-truth pixels, ``semantic`` (H,W) Cityscapes labelIds."""
        labels = np.asarray(labels)
        if labels.ndim != 2 or (labels.size and int(labels.max()) >= len(PATTERNS)):
            raise ValueError(f"label map of shape {labels.shape} with labels up to "
                             f"{int(labels.max()) if labels.size else None}: expected (H,W) in 0..5")
        counts = np.bincount(labels.ravel(), minlength=len(PATTERNS))
        self.frames += 1
        self.pixels += counts
        self.frames_with += counts > 0
        if valid is not None:
            self.has_gt = True
            self.gt_pixels += np.bincount(labels[valid].ravel(), minlength=len(PATTERNS))
        if semantic is not None:
            self.has_vehicles = True
            vehicle = np.isin(semantic, VEHICLE_IDS)
            self.semantic_pixels += int(vehicle.size)
            self.parked_vehicle += int((vehicle & (labels == 0)).sum())
            self.moving_vehicle += int((vehicle & np.isin(labels, MOVING_VEHICLE_LABELS)).sum())
        rows, cols = np.nonzero(labels == 2)
        if len(cols):
            height, width = labels.shape
            self.dissimilar_thirds += np.bincount(np.minimum(3 * cols // width, 2), minlength=3)
            self.dissimilar_row_sum += float(((rows + 0.5) / height).sum())
            self.dissimilar_col_sum += float(((cols + 0.5) / width).sum())

    def summary(self) -> dict[str, Any]:
        """The figures of the module docstring, percentages of the counts."""
        def shares(counts: np.ndarray) -> dict[str, float]:
            total = int(counts.sum())
            out = {name: 100.0 * int(n) / total if total else 0.0 for name, n in zip(PATTERNS, counts)}
            out["dynamic"] = 100.0 * int(counts[1:].sum()) / total if total else 0.0
            return out

        out: dict[str, Any] = {"frames_counted": self.frames, "pixels": shares(self.pixels),
                               "frames": {name: 100.0 * int(n) / self.frames if self.frames else 0.0
                                          for name, n in zip(PATTERNS, self.frames_with)}}
        if self.has_gt:
            out["gt_pixels"] = shares(self.gt_pixels)
            out["gt_amount"] = {name: int(n) for name, n in zip(PATTERNS, self.gt_pixels)}
        if self.has_vehicles:
            vehicles = self.parked_vehicle + self.moving_vehicle
            out["vehicles"] = {"parked": 100.0 * self.parked_vehicle / vehicles if vehicles else 0.0,
                               "moving": 100.0 * self.moving_vehicle / vehicles if vehicles else 0.0,
                               "percent_of_pixels": 100.0 * vehicles / self.semantic_pixels
                               if self.semantic_pixels else 0.0}
        dissimilar = int(self.dissimilar_thirds.sum())
        out["dissimilar_position"] = (
            {"left": 100.0 * int(self.dissimilar_thirds[0]) / dissimilar,
             "centre": 100.0 * int(self.dissimilar_thirds[1]) / dissimilar,
             "right": 100.0 * int(self.dissimilar_thirds[2]) / dissimilar,
             "mean_row": self.dissimilar_row_sum / dissimilar,
             "mean_column": self.dissimilar_col_sum / dissimilar} if dissimilar else None)
        return out


def label_statistics(label_maps: Iterable[np.ndarray]) -> dict[str, Any]:
    """The figures of :class:`LabelCounts` for label maps (H,W) alone (no ground truth, no
    semantics): how :data:`KITTI_REFERENCE_FILE` was computed from the authors' PNGs."""
    counts = LabelCounts()
    for labels in label_maps:
        counts.add(labels)
    return counts.summary()


def label_folder_statistics(folder: str | Path) -> dict[str, Any]:
    """:func:`label_statistics` of every ``*.png`` in ``folder`` (sorted), e.g. the authors'
    ``splits/kitti_eigen/labels``."""
    files = sorted(Path(folder).glob("*.png"))
    if not files:
        raise FileNotFoundError(f"{folder}: no label PNGs")
    return label_statistics(read_label_png(f, max_label=len(PATTERNS) - 1) for f in files)


class _WorldLabels:
    """The synthetic world's label maps per drive (``<root>/truth/kitti_raw/<drive>.npz``): the
    motion patterns of the left (``l``) and right (``r``) camera and the left camera's
    semantics, one drive kept in memory."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self._drive: tuple[str, dict[str, np.ndarray]] | None = None

    def frame(self, folder: str, index: int, side: str) -> tuple[np.ndarray, np.ndarray | None]:
        """(motion (H,W) uint8, semantic (H,W) uint8 or None: the right camera has none)."""
        name = Path(folder).name
        if self._drive is None or self._drive[0] != name:
            path = self.root / f"{name}.npz"
            if not path.is_file():
                raise DataError(f"{path}: no truth for {folder} (the synthetic world writes it with "
                                "synthetic.truth: true)")
            with np.load(path) as archive:
                missing = [k for k in ("motion", "motion_right", "semantic") if k not in archive.files]
                if missing:
                    raise DataError(f"{path}: the truth file has no {', '.join(missing)}: regenerate "
                                    "the world")
                self._drive = (name, {"l": archive["motion"], "r": archive["motion_right"],
                                      "semantic": archive["semantic"]})
        arrays = self._drive[1]
        if side not in ("l", "r"):
            raise DataError(f"{folder} {index} {side}: camera side {side!r}: expected l or r")
        if not 0 <= index < len(arrays[side]):
            raise DataError(f"{self.root / (name + '.npz')}: no frame {index} ({len(arrays[side])} frames)")
        return arrays[side][index], (arrays["semantic"][index] if side == "l" else None)


def _truth_split(cfg: Any, split: str, world: _WorldLabels) -> LabelCounts:
    """A training or validation split of the synthetic world, from its truth: each line's target
    frame, in the camera the line names (the vehicles' measure: left-camera lines)."""
    counts = LabelCounts()
    for path in split_files("kitti_eigen_zhou", split, cfg.data_path("splits")):
        for line in read_split_file(path, (3,)):
            folder, index, side = line.fields
            motion, semantic = world.frame(folder, int(index), side)
            counts.add(motion, semantic=semantic)
    return counts


def _test_split(cfg: Any, world: _WorldLabels | None) -> LabelCounts:
    """The Eigen test split: the label PNGs and the evaluated ground-truth pixels, and on the
    world the frame's semantics from its truth."""
    counts = LabelCounts()
    for sample in eval_samples(cfg, "eigen"):
        if sample.motion_labels is None:
            return LabelCounts()
        semantic = None
        if world is not None:
            folder, index, side = sample.name.split()
            semantic = world.frame(folder, int(index), side)[1]
        counts.add(sample.motion_labels, valid_mask(sample.depth_gt, 1e-3, 80.0, crop=True), semantic)
    return counts


def split_statistics(cfg: Any) -> dict[str, dict[str, Any]]:
    """Per split (``train``, ``val``: the synthetic world's only; ``test``) the figures of the
    module docstring; a split without labels is left out."""
    world = None
    if cfg.data.synthetic:
        world = _WorldLabels(Path(cfg.resolve_path(cfg.data.root)) / "truth" / "kitti_raw")
    out = {}
    if world is not None:
        for split in ("train", "val"):
            out[split] = _truth_split(cfg, split, world).summary()
    test = _test_split(cfg, world)
    if test.frames:
        out["test"] = test.summary()
    return out


@lru_cache(maxsize=1)
def kitti_reference() -> dict[str, Any]:
    """KITTI's figures from the authors' labels (:data:`KITTI_REFERENCE_FILE`)."""
    return yaml.safe_load(KITTI_REFERENCE_FILE.read_text())


def ratio_to_kitti(shares: Mapping[str, float], reference: Mapping[str, float] | None = None
                   ) -> dict[str, float | None]:
    """Each moving pattern's share over KITTI's (all pixels of the authors' labels by default)."""
    reference = reference if reference is not None else kitti_reference()["labels"]["pixels"]
    return {name: (shares[name] / reference[name] if reference.get(name) else None)
            for name in (*MOVING, "dynamic")}


def traffic_statistics(cfg: Any) -> dict[str, Any]:
    """The record written beside the data's summary: every split's figures, and each moving
    pattern's all-pixel share over KITTI's per split (``ratio_to_kitti``)."""
    splits = split_statistics(cfg)
    return {"splits": splits,
            "ratio_to_kitti": {split: ratio_to_kitti(stats["pixels"]) for split, stats in splits.items()}}
