"""KITTI odometry: calibration, poses and the samples of an ``odom`` split.

On disk (``<kitti_odometry>/``)::

    sequences/<NN>/image_2|image_3/<6 digits>.png|jpg
    sequences/<NN>/calib.txt        P0..P3, Tr: 12 numbers each (3x4 row-major)
    sequences/<NN>/times.txt
    poses/<NN>.txt                  one 3x4 row-major pose per frame: left camera -> frame 0

Split lines are ``<seq> <frame> <l|r>`` (``l`` = image_2, ``r`` = image_3). Intrinsics come
from P2 (P3 for ``r``) for the image's own size; the stereo baseline from the camera centres.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from dipe.data.calib import Camera, calib_array, camera_centre_x, read_calib_file
from dipe.data.errors import DataError
from dipe.data.images import file_image_size
from dipe.data.source import DirectoryListing, FrameSource
from dipe.data.splits import SplitLine

__all__ = ["OdometryLine", "parse_odometry_line", "odometry_image_path", "load_odometry_calibration",
           "read_poses", "odometry_camera", "OdometrySource", "sequence_dir"]

SIDE_CAMERA = {"l": 2, "r": 3}


@dataclass(frozen=True)
class OdometryLine:
    sequence: int
    frame: int
    side: str
    line: SplitLine

    @property
    def cam(self) -> int:
        return SIDE_CAMERA[self.side]


def parse_odometry_line(line: SplitLine) -> OdometryLine:
    """``<seq> <frame> <l|r>`` -> OdometryLine, or an error naming the line."""
    if len(line.fields) != 3:
        raise line.error("expected '<seq> <frame> <l|r>'")
    seq, frame, side = line.fields
    if not seq.isdigit():
        raise line.error(f"sequence {seq!r} is not a non-negative integer")
    if not frame.isdigit():
        raise line.error(f"frame {frame!r} is not a non-negative integer")
    if side not in SIDE_CAMERA:
        raise line.error(f"side {side!r} is not 'l' or 'r'")
    return OdometryLine(int(seq), int(frame), side, line)


def sequence_dir(root: Path, sequence: int) -> Path:
    return Path(root) / "sequences" / f"{sequence:02d}"


def odometry_image_path(root: Path, sequence: int, frame: int, cam: int, ext: str) -> Path:
    return sequence_dir(root, sequence) / f"image_{cam}" / f"{frame:06d}{ext}"


@lru_cache(maxsize=64)
def _calibration(path: str, mtime: int) -> dict[int, np.ndarray]:
    calib = read_calib_file(path)
    return {c: calib_array(calib, f"P{c}", 12, path, (3, 4)) for c in (0, 1, 2, 3)}


def load_odometry_calibration(root: Path, sequence: int) -> dict[int, np.ndarray]:
    """{camera: P (3,4)} of ``sequences/<NN>/calib.txt``."""
    path = sequence_dir(root, sequence) / "calib.txt"
    if not path.is_file():
        raise DataError(f"{path}: no such calibration file")
    P = _calibration(str(path), path.stat().st_mtime_ns)
    for c in (2, 3):
        if P[c][0, 0] <= 0 or P[c][1, 1] <= 0:
            raise DataError(f"{path}: key 'P{c}' is malformed: focal lengths must be > 0")
    return P


def odometry_camera(root: Path, sequence: int, cam: int, size: tuple[int, int]) -> Camera:
    """Camera ``cam`` (2|3) of a sequence for images of ``size`` (W,H) (calib.txt has no size)."""
    P = load_odometry_calibration(root, sequence)
    baseline = camera_centre_x(P[5 - cam]) - camera_centre_x(P[cam])
    return Camera(K=P[cam][:, :3].copy(), size=size, baseline=baseline,
                  source=str(sequence_dir(root, sequence) / "calib.txt"), check_size=False)


def read_poses(path: str | Path) -> np.ndarray:
    """``poses/<NN>.txt`` as (N,4,4) float64 camera-to-world (left camera to frame 0)."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such pose file")
    poses = []
    for line_no, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            values = [float(v) for v in line.split()]
        except ValueError:
            raise DataError(f"{path}:{line_no}: not 12 numbers: {line.strip()[:80]!r}") from None
        if len(values) != 12:
            raise DataError(f"{path}:{line_no}: expected 12 numbers (3x4 pose), got {len(values)}")
        pose = np.eye(4)
        pose[:3, :] = np.reshape(values, (3, 4))
        poses.append(pose)
    if not poses:
        raise DataError(f"{path}: no poses")
    return np.stack(poses)


class OdometrySource(FrameSource):
    """The samples of an odometry split (``odom/train_files.txt`` etc.)."""

    dataset = "kitti_odometry"

    def __init__(self, root: Path, lines: list[SplitLine], image_ext: str = ".png") -> None:
        self.root = Path(root)
        self.lines = [parse_odometry_line(line) for line in lines]
        self.image_ext = image_ext
        self._listing = DirectoryListing()
        self._ext: dict[str, str] = {}
        self._sizes: dict[tuple[int, int], tuple[int, int]] = {}

    def frame_location(self, index: int, offset: int = 0, partner: bool = False) -> tuple[str, str]:
        s = self.lines[index]
        cam = 5 - s.cam if partner else s.cam
        folder = f"{self.root}/sequences/{s.sequence:02d}/image_{cam}"
        if folder not in self._ext:
            other = ".png" if self.image_ext == ".jpg" else ".jpg"
            self._ext[folder] = self._listing.pick_extension(folder, self.image_ext, (other,))
        return folder, f"{s.frame + offset:06d}{self._ext[folder]}"

    def camera(self, index: int, partner: bool = False) -> Camera:
        s = self.lines[index]
        cam = 5 - s.cam if partner else s.cam
        key = (s.sequence, cam)
        if key not in self._sizes:  # calib.txt has no image size: the sequence's frames have one
            self._sizes[key] = file_image_size(self.frame_path(index, 0, partner))
        return odometry_camera(self.root, s.sequence, cam, self._sizes[key])

    def group(self, index: int) -> int:
        return self.lines[index].sequence
