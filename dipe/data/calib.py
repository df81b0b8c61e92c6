"""KITTI-style ``key: values`` calibration files, and the camera a sample was taken with.

KITTI raw (``calib_cam_to_cam.txt``, ``calib_velo_to_cam.txt``) and KITTI odometry
(``calib.txt``) share one text format: one ``key: value`` per line, numbers separated by blanks.
``read_calib_file`` keeps the raw strings; ``calib_array`` turns one key into an array of the
expected size, or raises a ``DataError`` naming the file and the key.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from dipe.data.errors import DataError

__all__ = ["read_calib_file", "calib_array", "Camera", "camera_centre_x", "normalised_intrinsics"]


@lru_cache(maxsize=256)
def _read_calib_cached(path: str, mtime_ns: int) -> dict[str, str]:
    values: dict[str, str] = {}
    try:
        text = Path(path).read_text()
    except UnicodeDecodeError as err:
        raise DataError(f"{path}: not a text calibration file: {err}") from None
    for line_no, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        if ":" not in line:
            raise DataError(f"{path}:{line_no}: expected 'key: values', got {line.strip()!r}")
        key, value = line.split(":", 1)
        values[key.strip()] = value.strip()
    return values


def read_calib_file(path: str | Path) -> dict[str, str]:
    """The ``key: value`` lines of a calibration file (values as raw strings)."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such calibration file")
    return dict(_read_calib_cached(str(path), path.stat().st_mtime_ns))


def calib_array(calib: dict[str, str], key: str, count: int, path: str | Path,
                shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Key ``key`` of a calibration as ``count`` float64 numbers (reshaped to ``shape``)."""
    if key not in calib:
        raise DataError(f"{path}: missing key {key!r}")
    try:
        numbers = np.array([float(v) for v in calib[key].split()], dtype=np.float64)
    except ValueError:
        raise DataError(f"{path}: key {key!r} is malformed: {calib[key]!r} is not {count} numbers") from None
    if numbers.size != count or not np.all(np.isfinite(numbers)):
        raise DataError(f"{path}: key {key!r} is malformed: expected {count} finite numbers, "
                        f"got {numbers.size}: {calib[key][:80]!r}")
    return numbers.reshape(shape) if shape is not None else numbers


def camera_centre_x(P: np.ndarray) -> float:
    """x of a rectified camera's centre in the reference camera's frame (m): -P[0,3] / P[0,0]."""
    return float(-P[0, 3] / P[0, 0])


@dataclass(frozen=True)
class Camera:
    """The camera of one sample.

    ``K`` (3,3) pixel intrinsics for an image of ``size`` = (width, height) (after any crop);
    ``baseline`` the stereo partner's centre minus this camera's centre along x, in metres
    (positive when the partner is to the right); ``check_size``: the calibration itself states
    the image size (KITTI raw's S_rect), so an image of another size is an error;
    ``source`` names the calibration file in messages.
    """

    K: np.ndarray
    size: tuple[int, int]
    baseline: float
    source: str
    check_size: bool = False

    def normalised(self) -> np.ndarray:
        """(3,3) intrinsics divided by the image size (first row by width, second by height)."""
        return normalised_intrinsics(self.K, self.size)


def normalised_intrinsics(K: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(3,3) pixel intrinsics -> intrinsics of a unit-sized image (fx/W, cx/W, fy/H, cy/H)."""
    out = np.array(K, dtype=np.float64, copy=True)
    out[0, :] /= size[0]
    out[1, :] /= size[1]
    out[2, :] = (0.0, 0.0, 1.0)
    return out
