"""The synthetic world's truth of a KITTI-format drive, for training and validation items.

The world writes one truth file per drive, ``<data root>/truth/kitti_raw/<drive>.npz``: for every
frame of the left (``image_02``) and the right (``image_03``) camera the exact depth (metres, 0 =
no surface: the sky), the motion-pattern label of every pixel (0 static, 1 similar, 2 dissimilar,
3 slow, 4 pedestrian, 5 cyclist) and the camera's pose ``T_world_cam``; plus ``K`` (3,3) in pixels
of the stored image size. Real datasets have no truth.

Two things are built from it here:

- :func:`oracle_keep`: the pixels an ideal mask keeps in the photometric loss (``method.masks``
  ``oracle``): neither moving (labels 1-5, dilated by one pixel at the network's resolution) nor
  hidden in the source view (:func:`occluded_in_source`), for each source of a sample;
- the target frame's exact depth and motion labels for validation per motion pattern
  (``truth_depth``, ``motion_gt`` of a validation item).
"""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from dipe.data.errors import DataError

__all__ = ["CAMERA_KEYS", "MOVING_LABELS", "OCCLUSION_TOLERANCE", "DriveTruth",
           "occluded_in_source", "moving_pixels", "oracle_keep"]

CAMERA_KEYS: dict[str, dict[str, str]] = {
    "l": {"depth": "depth", "motion": "motion", "pose": "pose"},
    "r": {"depth": "depth_right", "motion": "motion_right", "pose": "pose_right"},
}
"""The truth file's array names of each camera (split lines' side ``l`` / ``r``)."""

MOVING_LABELS = (1, 2, 3, 4, 5)
"""Motion-pattern labels of moving pixels (similar, dissimilar, slow, pedestrian, cyclist)."""

OCCLUSION_TOLERANCE = 0.05
"""A target point counts as hidden in a source view where every source pixel around its
reprojection is nearer than the point by more than this share of its depth."""


class DriveTruth:
    """Reads drives' truth files, keeping the last ``drives`` drives' arrays in memory.

    ``root``: ``<data root>/truth/kitti_raw``. ``frames(folder, side, indices)`` returns the depth
    (N,H,W) float32, the motion labels (N,H,W) uint8 and the poses (N,4,4) of those frames, and
    ``K`` (3,3); a missing file or array raises a DataError naming the file."""

    def __init__(self, root: str | Path, drives: int = 16) -> None:
        self.root = Path(root)
        self.drives = int(drives)
        self._arrays: OrderedDict[tuple[str, str], dict[str, np.ndarray]] = OrderedDict()

    def path(self, folder: str) -> Path:
        """The truth file of the split line's folder ``<date>/<drive>`` (or ``<drive>``)."""
        return self.root / f"{Path(folder).name}.npz"

    def _camera(self, folder: str, side: str, where: str) -> dict[str, np.ndarray]:
        key = (folder, side)
        if key in self._arrays:
            self._arrays.move_to_end(key)
            return self._arrays[key]
        path = self.path(folder)
        if not path.is_file():
            raise DataError(f"{path}: no truth for {where} (the synthetic world writes it with "
                            "synthetic.truth: true; real datasets have none)")
        names = CAMERA_KEYS.get(side)
        if names is None:
            raise DataError(f"{where}: camera side {side!r}: expected one of {', '.join(CAMERA_KEYS)}")
        with np.load(path) as archive:
            missing = [n for n in (*names.values(), "K") if n not in archive.files]
            if missing:
                raise DataError(f"{path}: the truth file has no {', '.join(missing)} (written by an "
                                "older world generator: regenerate the world, "
                                "`python -m dipe data synth`)")
            arrays = {role: archive[name] for role, name in names.items()}
            arrays["K"] = archive["K"]
        self._arrays[key] = arrays
        while len(self._arrays) > self.drives:
            self._arrays.popitem(last=False)
        return arrays

    def frames(self, folder: str, side: str, indices: Sequence[int], where: str = ""
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(depth (N,H,W) float32, motion (N,H,W) uint8, pose (N,4,4) float64, K (3,3))``."""
        arrays = self._camera(folder, side, where or folder)
        count = len(arrays["pose"])
        for index in indices:
            if not 0 <= index < count:
                raise DataError(f"{self.path(folder)}: frame {index} of {where or folder} is not "
                                f"in the truth file ({count} frames)")
        picked = list(indices)
        return (arrays["depth"][picked].astype(np.float32), arrays["motion"][picked],
                arrays["pose"][picked], arrays["K"])


def occluded_in_source(depth: np.ndarray, source_depth: np.ndarray, K: np.ndarray,
                       transform: np.ndarray, tolerance: float = OCCLUSION_TOLERANCE) -> np.ndarray:
    """Target pixels whose surface the source camera does not see, (H,W) bool.

    ``depth`` (H,W) the target's exact depth, ``source_depth`` (H,W) the source's (0 = sky, which
    hides nothing), ``K`` (3,3) pixels, ``transform`` (4,4) ``T_{t->s}``. A pixel is hidden when
    its point reprojects behind the source camera or outside the source image (its pixels' extent,
    half a pixel beyond the border pixels' centres), or when all four
    source pixels around the reprojection hold a surface nearer than the point's depth in the
    source by more than ``tolerance`` of it (four, so that a slanted surface's own pixels never
    hide it). Sky pixels (depth 0) have no point and are never hidden."""
    height, width = depth.shape
    v, u = np.mgrid[0:height, 0:width].astype(np.float64)
    z = depth.astype(np.float64)
    rays = np.linalg.inv(K) @ np.stack([u.ravel(), v.ravel(), np.ones(u.size)])
    points = rays * z.ravel()
    moved = transform[:3, :3] @ points + transform[:3, 3:4]
    z_source = moved[2]
    in_front = z_source > 1e-6
    pixels = K @ moved
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(in_front, pixels[0] / z_source, -1.0)
        y = np.where(in_front, pixels[1] / z_source, -1.0)
    inside = in_front & (x >= -0.5) & (x <= width - 0.5) & (y >= -0.5) & (y <= height - 0.5)
    x0 = np.clip(np.floor(x), 0, width - 2).astype(int)
    y0 = np.clip(np.floor(y), 0, height - 2).astype(int)
    surface = np.where(source_depth > 0, source_depth, np.inf).astype(np.float64)
    farthest = np.maximum.reduce([surface[y0, x0], surface[y0, x0 + 1],
                                  surface[y0 + 1, x0], surface[y0 + 1, x0 + 1]])
    hidden = farthest < z_source * (1.0 - tolerance)
    has_point = z.ravel() > 0
    return (has_point & (~inside | hidden)).reshape(height, width)


def moving_pixels(motion: np.ndarray) -> np.ndarray:
    """``motion`` labels (H,W) -> (H,W) bool: the pixel belongs to a moving object."""
    return np.isin(motion, MOVING_LABELS)


def _nearest(array: np.ndarray, height: int, width: int) -> np.ndarray:
    return cv2.resize(array, (width, height), interpolation=cv2.INTER_NEAREST)


def oracle_keep(depth: np.ndarray, motion: np.ndarray, poses: np.ndarray, K: np.ndarray,
                height: int, width: int, flip: bool = False) -> np.ndarray:
    """The oracle mask of one sample at network size, (S,height,width) bool (True = kept).

    ``depth`` (F,H,W), ``motion`` (F,H,W), ``poses`` (F,4,4) ``T_world_cam`` of the target (index
    0) and its S = F-1 sources, ``K`` (3,3) at (H,W). A pixel is dropped for source s when it is
    moving in the target (dilated by one pixel at network size) or hidden in source s
    (:func:`occluded_in_source`, at the truth's size, then resized by nearest neighbour).
    ``flip``: mirrored, as the sample's images are."""
    moving = _nearest(moving_pixels(motion[0]).astype(np.uint8), height, width)
    moving = cv2.dilate(moving, np.ones((3, 3), np.uint8)) > 0
    keep = []
    for s in range(1, len(poses)):
        transform = np.linalg.inv(poses[s]) @ poses[0]
        hidden = occluded_in_source(depth[0], depth[s], K, transform)
        hidden = _nearest(hidden.astype(np.uint8), height, width) > 0
        keep.append(~(moving | hidden))
    out = np.stack(keep)
    return np.ascontiguousarray(out[:, :, ::-1]) if flip else out
