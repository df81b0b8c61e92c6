"""KITTI raw: calibration, velodyne ground truth, and the samples of a Monodepth2-style split.

On disk (``<kitti_raw>/``)::

    <date>/calib_cam_to_cam.txt        S_rect_0x (W H), R_rect_00, P_rect_0x (3x4) for x in 00..03
    <date>/calib_velo_to_cam.txt       R (3x3), T (3)
    <date>/<date>_drive_<dddd>_sync/image_02|image_03/data/<10 digits>.png|jpg
    <date>/<date>_drive_<dddd>_sync/velodyne_points/data/<10 digits>.bin   float32 x,y,z,reflectance

Intrinsics come from ``P_rect_0x`` of the sample's camera (2 for side ``l``, 3 for ``r``) for an
image of size ``S_rect_0x``; the stereo baseline is the difference of the rectified camera centres
(``-P[0,3] / P[0,0]``), about 0.54 m.

``depth_from_velodyne`` follows the standard Eigen-split ground truth (the KITTI devkit and every
published number): points in front of the scanner (x >= 0) projected through
``P_rect_0x · R_rect_00 · [R|T]_velo→cam``, pixel = ``round(u) - 1, round(v) - 1`` (the devkit's
1-based pixel convention), depth = the point's velodyne x (forward distance), the nearest point
kept where several land on one pixel. ``velodyne_depth=False`` gives the rectified camera's z
instead and ``devkit_offset=False`` the 0-based pixel ``round(u), round(v)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from dipe.data.calib import Camera, calib_array, camera_centre_x, read_calib_file
from dipe.data.errors import DataError
from dipe.data.images import nearest_depth_per_pixel
from dipe.data.source import DirectoryListing, FrameSource
from dipe.data.splits import SplitLine

__all__ = ["KittiCalibration", "load_kitti_calibration", "read_velodyne", "depth_from_velodyne",
           "project_velodyne", "KittiLine", "parse_kitti_line", "kitti_image_path",
           "kitti_velodyne_path", "side_camera", "KittiRawSource"]

SIDE_CAMERA = {"l": 2, "r": 3}


def side_camera(side: str) -> int:
    return SIDE_CAMERA[side]


@dataclass(frozen=True)
class KittiCalibration:
    """One date's calibration: per colour camera (2, 3) P_rect (3,4) and S_rect (W,H); R_rect_00
    (3,3); the velodyne->camera-0 transform (4,4)."""

    date_dir: str
    P_rect: dict[int, np.ndarray]
    S_rect: dict[int, tuple[int, int]]
    R_rect_00: np.ndarray
    velo_to_cam: np.ndarray | None

    @property
    def cam_to_cam_file(self) -> str:
        return str(Path(self.date_dir) / "calib_cam_to_cam.txt")

    def camera(self, cam: int) -> Camera:
        """The rectified colour camera ``cam`` (2 or 3) with its stereo partner's baseline."""
        partner = 5 - cam
        baseline = camera_centre_x(self.P_rect[partner]) - camera_centre_x(self.P_rect[cam])
        return Camera(K=self.P_rect[cam][:, :3].copy(), size=self.S_rect[cam], baseline=baseline,
                      source=self.cam_to_cam_file, check_size=True)

    def velo_to_image(self, cam: int) -> np.ndarray:
        """(3,4) projection of homogeneous velodyne points into rectified camera ``cam``."""
        if self.velo_to_cam is None:
            raise DataError(f"{Path(self.date_dir) / 'calib_velo_to_cam.txt'}: no such calibration file")
        R_rect = np.eye(4)
        R_rect[:3, :3] = self.R_rect_00
        return self.P_rect[cam] @ R_rect @ self.velo_to_cam


def _size(values: np.ndarray, key: str, path: Path) -> tuple[int, int]:
    w, h = values
    if w != int(w) or h != int(h) or w < 1 or h < 1:
        raise DataError(f"{path}: key {key!r} is malformed: {values.tolist()} is not a positive "
                        "integer image size (width height)")
    return int(w), int(h)


@lru_cache(maxsize=64)
def _load_calibration(date_dir: str, need_velodyne: bool, stamp: tuple) -> KittiCalibration:
    cam_file = Path(date_dir) / "calib_cam_to_cam.txt"
    cam = read_calib_file(cam_file)
    P_rect, S_rect = {}, {}
    for c in (2, 3):
        P_rect[c] = calib_array(cam, f"P_rect_0{c}", 12, cam_file, (3, 4))
        S_rect[c] = _size(calib_array(cam, f"S_rect_0{c}", 2, cam_file), f"S_rect_0{c}", cam_file)
        if P_rect[c][0, 0] <= 0 or P_rect[c][1, 1] <= 0:
            raise DataError(f"{cam_file}: key 'P_rect_0{c}' is malformed: focal lengths must be > 0")
    R_rect_00 = calib_array(cam, "R_rect_00", 9, cam_file, (3, 3))
    velo_to_cam = None
    velo_file = Path(date_dir) / "calib_velo_to_cam.txt"
    if need_velodyne or velo_file.is_file():
        velo = read_calib_file(velo_file)
        T = np.eye(4)
        T[:3, :3] = calib_array(velo, "R", 9, velo_file, (3, 3))
        T[:3, 3] = calib_array(velo, "T", 3, velo_file)
        velo_to_cam = T
    return KittiCalibration(date_dir, P_rect, S_rect, R_rect_00, velo_to_cam)


def load_kitti_calibration(date_dir: str | Path, need_velodyne: bool = False) -> KittiCalibration:
    """Read ``<date_dir>/calib_cam_to_cam.txt`` (and ``calib_velo_to_cam.txt``), cached."""
    date_dir = Path(date_dir)
    if not (date_dir / "calib_cam_to_cam.txt").is_file():
        raise DataError(f"{date_dir / 'calib_cam_to_cam.txt'}: no such calibration file")
    stamp = tuple(p.stat().st_mtime_ns if p.is_file() else 0
                  for p in (date_dir / "calib_cam_to_cam.txt", date_dir / "calib_velo_to_cam.txt"))
    return _load_calibration(str(date_dir), need_velodyne, stamp)


def read_velodyne(path: str | Path) -> np.ndarray:
    """A velodyne scan as (N,4) float32 x, y, z, reflectance."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such velodyne scan")
    raw = np.fromfile(path, dtype=np.float32)
    if raw.size % 4:
        raise DataError(f"{path}: {raw.size * 4} bytes is not a whole number of 16-byte points "
                        "(float32 x, y, z, reflectance)")
    return raw.reshape(-1, 4)


def project_velodyne(points: np.ndarray, velo_to_image: np.ndarray, shape: tuple[int, int],
                     velodyne_depth: bool = True, devkit_offset: bool = True) -> np.ndarray:
    """Sparse depth (H,W) float32 (0 = none) from velodyne points (N,>=3) and a (3,4) projection.

    Nearest point per pixel; see the module docstring for the conventions.
    """
    height, width = shape
    xyz = points[:, :3].astype(np.float64)
    xyz = xyz[xyz[:, 0] >= 0]
    uvw = xyz @ velo_to_image[:, :3].T + velo_to_image[:, 3]
    z = uvw[:, 2]
    front = z > 0
    xyz, uvw, z = xyz[front], uvw[front], z[front]
    u = np.round(uvw[:, 0] / z)
    v = np.round(uvw[:, 1] / z)
    if devkit_offset:
        u, v = u - 1, v - 1
    depth = xyz[:, 0] if velodyne_depth else z
    inside = (u >= 0) & (v >= 0) & (u < width) & (v < height) & (depth > 0)
    return nearest_depth_per_pixel(v[inside], u[inside], depth[inside], height, width)


def depth_from_velodyne(calib_dir: str | Path, velo_path: str | Path, cam: int = 2,
                        shape: tuple[int, int] | None = None, *, velodyne_depth: bool = True,
                        devkit_offset: bool = True) -> np.ndarray:
    """Ground-truth depth (H,W) float32 metres, 0 = none, of camera ``cam`` (2 or 3) from a scan.

    ``calib_dir`` is the date folder holding ``calib_cam_to_cam.txt`` and
    ``calib_velo_to_cam.txt``; ``shape`` (H,W) defaults to the calibration's ``S_rect_0<cam>``.
    """
    if cam not in (2, 3):
        raise ValueError(f"depth_from_velodyne: cam must be 2 or 3, got {cam}")
    calib = load_kitti_calibration(calib_dir, need_velodyne=True)
    if shape is None:
        w, h = calib.S_rect[cam]
        shape = (h, w)
    return project_velodyne(read_velodyne(velo_path), calib.velo_to_image(cam), shape,
                            velodyne_depth=velodyne_depth, devkit_offset=devkit_offset)


@dataclass(frozen=True)
class KittiLine:
    """A parsed KITTI raw split line: drive folder ``<date>/<drive>``, frame, side (l|r)."""

    folder: str
    frame: int
    side: str
    line: SplitLine

    @property
    def date(self) -> str:
        return self.folder.split("/")[0]

    @property
    def cam(self) -> int:
        return SIDE_CAMERA[self.side]


def parse_kitti_line(line: SplitLine) -> KittiLine:
    """``<date>/<drive> <frame> <l|r>`` -> KittiLine, or an error naming the line."""
    if len(line.fields) != 3:
        raise line.error("expected '<date>/<date>_drive_<dddd>_sync <frame> <l|r>'")
    folder, frame, side = line.fields
    if "/" not in folder:
        raise line.error(f"folder {folder!r} is not '<date>/<drive>'")
    if not frame.isdigit():
        raise line.error(f"frame {frame!r} is not a non-negative integer")
    if side not in SIDE_CAMERA:
        raise line.error(f"side {side!r} is not 'l' or 'r'")
    return KittiLine(folder.strip("/"), int(frame), side, line)


def kitti_image_path(root: Path, folder: str, frame: int, cam: int, ext: str) -> Path:
    return Path(root) / folder / f"image_0{cam}" / "data" / f"{frame:010d}{ext}"


def kitti_velodyne_path(root: Path, folder: str, frame: int) -> Path:
    return Path(root) / folder / "velodyne_points" / "data" / f"{frame:010d}.bin"


class KittiRawSource(FrameSource):
    """The samples of a KITTI raw split (eigen_zhou, eigen, benchmark).

    ``annotated_depth``: the KITTI depth folder whose annotated maps are the depth ground truth
    (the benchmark split): ``depth`` reads the frame's annotated PNG, and a frame without one is an
    error naming the file (never a silent switch to the velodyne scan). None: the Eigen
    protocol's ground truth, the velodyne scan projected into the image.
    """

    dataset = "kitti_raw"

    def __init__(self, root: Path, lines: list[SplitLine], image_ext: str = ".jpg",
                 annotated_depth: Path | None = None) -> None:
        self.root = Path(root)
        self._root = str(self.root)
        self.lines = [parse_kitti_line(line) for line in lines]
        self.image_ext = image_ext
        self.annotated_depth = Path(annotated_depth) if annotated_depth is not None else None
        self._listing = DirectoryListing()
        self._ext: dict[str, str] = {}

    def _ext_for(self, folder: str) -> str:
        ext = self._ext.get(folder)
        if ext is None:
            other = ".png" if self.image_ext == ".jpg" else ".jpg"
            ext = self._ext[folder] = self._listing.pick_extension(folder, self.image_ext, (other,))
        return ext

    def frame_location(self, index: int, offset: int = 0, partner: bool = False) -> tuple[str, str]:
        s = self.lines[index]
        cam = 5 - s.cam if partner else s.cam
        folder = f"{self._root}/{s.folder}/image_0{cam}/data"
        return folder, f"{s.frame + offset:010d}{self._ext_for(folder)}"

    def calibration(self, index: int, need_velodyne: bool = False) -> KittiCalibration:
        return load_kitti_calibration(self.root / self.lines[index].date, need_velodyne)

    def camera(self, index: int, partner: bool = False) -> Camera:
        cam = self.lines[index].cam
        return self.calibration(index).camera(5 - cam if partner else cam)

    def group(self, index: int) -> str:
        return self.lines[index].date

    def _annotated(self, index: int) -> Path | None:
        if self.annotated_depth is None:
            return None
        from dipe.data.kitti_depth import annotated_depth_path

        s = self.lines[index]
        path = annotated_depth_path(self.annotated_depth, s.folder, s.frame, s.cam)
        if path is None:
            raise self.line(index).error(
                f"no annotated depth map of this frame under {self.annotated_depth}/data_depth_annotated/"
                f"{{train,val}}/{s.folder.split('/')[-1]}/proj_depth/groundtruth/image_0{s.cam}/"
                f"{s.frame:010d}.png (the benchmark's ground truth; the velodyne scan is not a substitute)")
        return path

    def depth_files(self, index: int) -> list[Path]:
        annotated = self._annotated(index)
        if annotated is not None:
            return [annotated]
        s = self.lines[index]
        return [kitti_velodyne_path(self.root, s.folder, s.frame)]

    def depth(self, index: int) -> np.ndarray:
        s = self.lines[index]
        annotated = self._annotated(index)
        if annotated is not None:
            from dipe.data.kitti_depth import read_depth_png

            source, depth = annotated, read_depth_png(annotated)
        else:
            source = kitti_velodyne_path(self.root, s.folder, s.frame)
            depth = depth_from_velodyne(self.root / s.date, source, cam=s.cam)
        w, h = self.calibration(index).S_rect[s.cam]
        if depth.shape != (h, w):
            raise DataError(f"{source}: depth map is {depth.shape[1]}x{depth.shape[0]}, the "
                            f"calibration says {w}x{h} (S_rect_0{s.cam})")
        return depth
