"""Low-level writers for the real datasets' file formats: images, 16-bit depth and disparity
PNGs, label PNGs, velodyne ``.bin`` scans, KITTI calibration and pose text files, Cityscapes
camera JSON. Every function writes exactly one file; the paths are the caller's business."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

__all__ = ["write_image", "write_png_u8", "write_depth_png", "write_disparity_png", "write_velodyne",
           "calib_line", "write_text", "write_json", "depth_to_kitti_png", "depth_to_disparity_png"]


def _write_bytes(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as handle:
        handle.write(data)


def write_image(path: Path, rgb: np.ndarray, jpeg_quality: int = 95) -> None:
    """(H,W,3) uint8 RGB as PNG or JPEG (by the suffix)."""
    ext = path.suffix.lower()
    params = [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality] if ext in (".jpg", ".jpeg") else [cv2.IMWRITE_PNG_COMPRESSION, 1]
    ok, buf = cv2.imencode(ext, np.ascontiguousarray(rgb[..., ::-1]), params)
    if not ok:
        raise OSError(f"{path}: could not encode the image")
    _write_bytes(path, buf.tobytes())


def write_png_u8(path: Path, labels: np.ndarray) -> None:
    """(H,W) uint8 single-channel PNG (label ids)."""
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(labels.astype(np.uint8)), [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:
        raise OSError(f"{path}: could not encode the label image")
    _write_bytes(path, buf.tobytes())


def _write_png_u16(path: Path, values: np.ndarray) -> None:
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(values.astype(np.uint16)), [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:
        raise OSError(f"{path}: could not encode the 16-bit image")
    _write_bytes(path, buf.tobytes())


def depth_to_kitti_png(depth: np.ndarray) -> np.ndarray:
    """KITTI depth encoding: uint16 = round(depth * 256), 0 where there is none (depth <= 0,
    not finite, or beyond 255.99 m)."""
    valid = np.isfinite(depth) & (depth > 0) & (depth * 256.0 < 65535.5)
    return np.where(valid, np.rint(np.where(valid, depth, 0) * 256.0), 0).astype(np.uint16)


def write_depth_png(path: Path, depth: np.ndarray) -> None:
    """(H,W) metres -> KITTI depth PNG (uint16, depth x 256, 0 = none)."""
    _write_png_u16(path, depth_to_kitti_png(depth))


def depth_to_disparity_png(depth: np.ndarray, fx: float, baseline: float) -> np.ndarray:
    """Cityscapes disparity encoding: p = round(d * 256) + 1 with d = fx * baseline / depth in
    pixels; 0 = invalid (no depth, or a disparity that does not fit)."""
    valid = np.isfinite(depth) & (depth > 0)
    d = np.where(valid, fx * baseline / np.where(valid, depth, 1.0), 0.0)
    p = np.rint(d * 256.0) + 1.0
    valid &= p <= 65535
    return np.where(valid, p, 0).astype(np.uint16)


def write_disparity_png(path: Path, depth: np.ndarray, fx: float, baseline: float) -> None:
    _write_png_u16(path, depth_to_disparity_png(depth, fx, baseline))


def write_velodyne(path: Path, points: np.ndarray, reflectance: np.ndarray) -> None:
    """(N,3) points and (N,) reflectance -> KITTI ``.bin`` (float32 x, y, z, r per point)."""
    data = np.concatenate([points, reflectance[:, None]], axis=1).astype("<f4")
    _write_bytes(path, data.tobytes())


def calib_line(key: str, values: np.ndarray | list[float]) -> str:
    """``key: v1 v2 ...`` with KITTI's ``%.6e`` formatting."""
    return f"{key}: " + " ".join(f"{float(v):.6e}" for v in np.ravel(values))


def write_text(path: Path, text: str) -> None:
    _write_bytes(path, text.encode("utf-8"))


def write_json(path: Path, obj: dict) -> None:
    _write_bytes(path, (json.dumps(obj, indent=2) + "\n").encode("utf-8"))
