"""Tiny datasets in the real on-disk formats, written by the data tests themselves.

Every frame encodes what it is, so a test can tell which file a reader returned: red = 10 x
frame number (+100 for the right camera), green = a left-to-right ramp (to see flips), blue = a
per-dataset constant. Calibration files carry the real keys with small, hand-checkable values.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from dipe.config import load_config

REPO = Path(__file__).resolve().parents[1]

DATE = "2011_09_26"
DRIVE = f"{DATE}_drive_0001_sync"
KITTI_SIZE = (124, 38)  # (W, H), a tenth of KITTI's 1242x375
FX, FY, CX, CY = 72.0, 70.0, 61.0, 18.0
CAM2_X, CAM3_X = -0.06, 0.47  # rectified camera centres along x: baseline 0.53 m
NET_H, NET_W = 32, 64

# velodyne -> camera 0: x forward -> z, y left -> -x, z up -> -y, then a small offset
VELO_R = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
VELO_T = np.array([0.1, -0.2, -0.3])


def frame_image(width: int, height: int, frame: int, right: bool = False, blue: int = 60) -> np.ndarray:
    """(H,W,3) uint8 RGB that encodes the frame number and the camera."""
    image = np.zeros((height, width, 3), np.uint8)
    image[..., 0] = 10 * frame + (100 if right else 0)
    image[..., 1] = np.linspace(0, 250, width).astype(np.uint8)[None, :]
    image[..., 2] = blue
    return image


def write_rgb(path: Path, image: np.ndarray, quality: int = 95) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    params = [cv2.IMWRITE_JPEG_QUALITY, quality] if path.suffix == ".jpg" else []
    assert cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR), params)
    return path


def _fmt(values) -> str:
    return " ".join(f"{v:.12e}" for v in np.asarray(values, np.float64).ravel())


def kitti_P(fx: float = FX, fy: float = FY, cx: float = CX, cy: float = CY, centre_x: float = 0.0) -> np.ndarray:
    return np.array([[fx, 0.0, cx, -fx * centre_x], [0.0, fy, cy, 0.0], [0.0, 0.0, 1.0, 0.0]])


def write_kitti_calibration(date_dir: Path, size: tuple[int, int] = KITTI_SIZE, fx: float = FX,
                            fy: float = FY, R_rect: np.ndarray | None = None,
                            drop: tuple[str, ...] = (), replace: dict[str, str] | None = None) -> None:
    """calib_cam_to_cam.txt, calib_velo_to_cam.txt and calib_imu_to_velo.txt with the real keys."""
    date_dir.mkdir(parents=True, exist_ok=True)
    R_rect = np.eye(3) if R_rect is None else R_rect
    centres = {0: 0.0, 1: 0.54, 2: CAM2_X, 3: CAM3_X}
    lines = {"calib_time": "09-Jan-2012 13:57:47", "corner_dist": _fmt([0.0995])}
    for c in range(4):
        x = f"0{c}"
        lines[f"S_{x}"] = _fmt([size[0] + 10, size[1] + 4])
        lines[f"K_{x}"] = _fmt([fx, 0, CX, 0, fy, CY, 0, 0, 1])
        lines[f"D_{x}"] = _fmt([-0.37, 0.2, 0.001, 0.001, -0.07])
        lines[f"R_{x}"] = _fmt(np.eye(3))
        lines[f"T_{x}"] = _fmt([-centres[c], 0, 0])
        lines[f"S_rect_{x}"] = _fmt(size)
        lines[f"R_rect_{x}"] = _fmt(R_rect if c == 0 else np.eye(3))
        lines[f"P_rect_{x}"] = _fmt(kitti_P(fx, fy, centre_x=centres[c]))
    lines.update(replace or {})
    text = "".join(f"{k}: {v}\n" for k, v in lines.items() if k not in drop)
    (date_dir / "calib_cam_to_cam.txt").write_text(text)
    (date_dir / "calib_velo_to_cam.txt").write_text(
        f"calib_time: 15-Mar-2012 11:37:16\nR: {_fmt(VELO_R)}\nT: {_fmt(VELO_T)}\n"
        f"delta_f: {_fmt([0, 0])}\ndelta_c: {_fmt([0, 0])}\n")
    (date_dir / "calib_imu_to_velo.txt").write_text(
        f"calib_time: 25-May-2012 16:47:16\nR: {_fmt(np.eye(3))}\nT: {_fmt([-0.8, 0.3, -0.8])}\n")


def write_kitti_drive(root: Path, date: str = DATE, drive: str = DRIVE, frames: int = 6,
                      size: tuple[int, int] = KITTI_SIZE, ext: str = ".png", velodyne: bool = True,
                      blue: int = 60) -> Path:
    """image_02, image_03 (and velodyne scans) for frames 0..frames-1."""
    drive_dir = root / date / drive
    for frame in range(frames):
        for cam in (2, 3):
            write_rgb(drive_dir / f"image_0{cam}" / "data" / f"{frame:010d}{ext}",
                      frame_image(*size, frame, right=cam == 3, blue=blue))
        if velodyne:
            write_velodyne(drive_dir / "velodyne_points" / "data" / f"{frame:010d}.bin",
                           np.array([[10.0 + frame, 1.0, 0.5, 0.3]]))
    (drive_dir / "image_02").mkdir(parents=True, exist_ok=True)
    (drive_dir / "image_02" / "timestamps.txt").write_text(
        "".join(f"2011-09-26 13:02:25.{i:09d}\n" for i in range(frames)))
    return drive_dir


def write_velodyne(path: Path, points: np.ndarray) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.asarray(points, np.float32).reshape(-1, 4).tofile(path)
    return path


def write_lines(path: Path, lines: list[str]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(f"{line}\n" for line in lines))
    return path


def make_cfg(root: Path, *overrides: str, variant: str = "dipe", synthetic: bool = False):
    """A config whose data live under ``root`` (tiny network size)."""
    return load_config(variant, "smoke", [f"data.root={root}", f"data.synthetic={str(synthetic).lower()}",
                                          "data.image_ext=.png", f"train.height={NET_H}",
                                          f"train.width={NET_W}", *overrides],
                       params_path=REPO / "params.yaml")


def kitti_world(root: Path, frames: int = 6, ext: str = ".png") -> Path:
    """One date, one drive, eigen_zhou train/val and eigen test lists."""
    raw = root / "kitti_raw"
    write_kitti_calibration(raw / DATE)
    write_kitti_drive(raw, frames=frames, ext=ext)
    folder = f"{DATE}/{DRIVE}"
    write_lines(root / "splits" / "eigen_zhou" / "train_files.txt", [f"{folder} 1 l", f"{folder} 2 r", f"{folder} 3 l"])
    write_lines(root / "splits" / "eigen_zhou" / "val_files.txt", [f"{folder} 4 l"])
    write_lines(root / "splits" / "eigen" / "test_files.txt", [f"{folder} {f:010d} l" for f in (0, 2, 5)])
    return raw


# ------------------------------------------------------------------------------------------
# KITTI odometry
# ------------------------------------------------------------------------------------------
ODOM_SIZE = (120, 36)


def odometry_pose(frame: int) -> np.ndarray:
    """A left-camera-to-world pose: forward 0.8 m a frame, turning 0.02 rad a frame about y."""
    a = 0.02 * frame
    pose = np.eye(4)
    pose[:3, :3] = [[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]]
    pose[:3, 3] = [0.1 * frame, 0.0, 0.8 * frame]
    return pose


def write_odometry_sequence(root: Path, sequence: int, frames: int = 8, size: tuple[int, int] = ODOM_SIZE,
                            fx: float = 70.0) -> Path:
    seq_dir = root / "sequences" / f"{sequence:02d}"
    P = {0: kitti_P(fx, fx, 60.0, 18.0), 1: kitti_P(fx, fx, 60.0, 18.0, 0.54),
         2: kitti_P(fx, fx, 60.0, 18.0, CAM2_X), 3: kitti_P(fx, fx, 60.0, 18.0, CAM3_X)}
    seq_dir.mkdir(parents=True, exist_ok=True)
    (seq_dir / "calib.txt").write_text("".join(f"P{c}: {_fmt(P[c])}\n" for c in range(4))
                                       + f"Tr: {_fmt(np.eye(4)[:3])}\n")
    (seq_dir / "times.txt").write_text("".join(f"{0.1 * i:.6e}\n" for i in range(frames)))
    for frame in range(frames):
        for cam in (2, 3):
            write_rgb(seq_dir / f"image_{cam}" / f"{frame:06d}.png",
                      frame_image(*size, frame, right=cam == 3, blue=120 + sequence))
    poses_dir = root / "poses"
    poses_dir.mkdir(parents=True, exist_ok=True)
    (poses_dir / f"{sequence:02d}.txt").write_text(
        "".join(_fmt(odometry_pose(f)[:3]) + "\n" for f in range(frames)))
    return seq_dir


# ------------------------------------------------------------------------------------------
# Cityscapes
# ------------------------------------------------------------------------------------------
CS_SIZE = (128, 64)  # (W, H): the bottom quarter (16 rows) is the "bonnet"
CS_CAMERA = {"fx": 110.0, "fy": 112.0, "u0": 63.0, "v0": 30.0, "baseline": 0.209313}


def cityscapes_image(frame: int, right: bool = False) -> np.ndarray:
    w, h = CS_SIZE
    image = frame_image(w, h, frame % 15, right=right, blue=200)
    image[h - h // 4:] = (255, 0, 255)  # the bonnet rows, dropped by the reader
    return image


def write_cityscapes_snippet(root: Path, split: str, city: str, seq: int, first_frame: int = 0,
                             annotated_extras: bool = True, camera: dict | None = None) -> int:
    """30 frames (left and right) of one snippet; the 20th gets disparity, camera and labels.
    Returns the annotated frame number."""
    annotated = first_frame + 19
    for k in range(30):
        frame = first_frame + k
        for kind, folder, right in (("leftImg8bit", "leftImg8bit_sequence", False),
                                    ("rightImg8bit", "rightImg8bit_sequence", True)):
            write_rgb(root / folder / split / city / f"{city}_{seq:06d}_{frame:06d}_{kind}.png",
                      cityscapes_image(frame, right))
    if annotated_extras:
        stem = f"{city}_{seq:06d}_{annotated:06d}"
        cam_dir = root / "camera" / split / city
        cam_dir.mkdir(parents=True, exist_ok=True)
        cam = dict(CS_CAMERA, **(camera or {}))
        (cam_dir / f"{stem}_camera.json").write_text(json.dumps({
            "extrinsic": {"baseline": cam["baseline"], "pitch": 0.038, "roll": 0.0, "x": 1.7, "y": 0.1,
                          "yaw": -0.0195, "z": 1.18},
            "intrinsic": {"fx": cam["fx"], "fy": cam["fy"], "u0": cam["u0"], "v0": cam["v0"]}}))
        disparity = cityscapes_disparity()
        disp_dir = root / "disparity" / split / city
        disp_dir.mkdir(parents=True, exist_ok=True)
        assert cv2.imwrite(str(disp_dir / f"{stem}_disparity.png"), disparity)
        labels = cityscapes_labels()
        gt_dir = root / "gtFine" / split / city
        gt_dir.mkdir(parents=True, exist_ok=True)
        assert cv2.imwrite(str(gt_dir / f"{stem}_gtFine_labelIds.png"), labels)
    return annotated


def cityscapes_disparity() -> np.ndarray:
    """uint16 disparity PNG values: 0 (none) on the left, 1 (d = 0, none), 257 (d = 1) and 2561
    (d = 10) in column bands."""
    w, h = CS_SIZE
    p = np.zeros((h, w), np.uint16)
    p[:, 32:48] = 1
    p[:, 48:80] = 257
    p[:, 80:] = 2561
    return p


def cityscapes_labels() -> np.ndarray:
    """labelIds: road (7) everywhere, a car (26) block and a person (24) block, ego vehicle (1) on
    the bonnet rows."""
    w, h = CS_SIZE
    labels = np.full((h, w), 7, np.uint8)
    labels[10:30, 50:70] = 26
    labels[5:20, 90:100] = 24
    labels[h - h // 4:] = 1
    return labels
