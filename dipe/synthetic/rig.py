"""Camera and sensor rigs of the synthetic world: rotations, pinhole cameras, and the KITTI and
Cityscapes rigs with calibrations that look like the real ones.

Frames: world and vehicle/velodyne are x forward, y left, z up; cameras are x right, y down,
z forward (OpenCV). A pose ``T_a_b`` (4x4) maps points in frame b to frame a. Pixel centres are
at integer coordinates (u = column, v = row).

Every number that is written to a calibration file is rounded as it will be written
(``%.6e``) *before* it is used for rendering, so a reader that parses the written files recovers
exactly the geometry the renderer used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "rot_x", "rot_y", "rot_z", "axis_angle", "make_pose", "invert_pose", "round_written",
    "PinholeCamera", "KittiRig", "CityscapesRig", "kitti_rig", "cityscapes_rig", "vehicle_pose",
]

# vehicle axes (x fwd, y left, z up) expressed in camera axes (x right, y down, z fwd)
CAM_FROM_VEHICLE_AXES = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def axis_angle(v: np.ndarray) -> np.ndarray:
    """Rodrigues: rotation vector (3,) -> (3,3)."""
    v = np.asarray(v, dtype=np.float64)
    angle = float(np.linalg.norm(v))
    if angle < 1e-12:
        return np.eye(3)
    k = v / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * kx @ kx


def make_pose(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def invert_pose(T: np.ndarray) -> np.ndarray:
    R = T[:3, :3]
    return make_pose(R.T, -R.T @ T[:3, 3])


def round_written(x: np.ndarray | float) -> np.ndarray:
    """The value a calibration file holds after ``%.6e`` formatting."""
    arr = np.atleast_1d(np.asarray(x, dtype=np.float64))
    return np.array([float(f"{v:.6e}") for v in arr.ravel()]).reshape(arr.shape)


_RAY_CACHE: dict = {}


@dataclass(frozen=True)
class PinholeCamera:
    """A pinhole camera of ``width`` x ``height`` pixels with intrinsics ``K`` (3,3)."""

    K: np.ndarray
    width: int
    height: int

    def ray_directions(self) -> np.ndarray:
        """(H,W,3) camera-frame ray directions through pixel centres, scaled so z = 1 (the ray
        parameter is then the z-depth). Read-only; cached per camera."""
        key = (self.K.tobytes(), self.width, self.height)
        cached = _RAY_CACHE.get(key)
        if cached is None:
            cached = self._ray_directions()
            cached.setflags(write=False)
            if len(_RAY_CACHE) > 16:
                _RAY_CACHE.clear()
            _RAY_CACHE[key] = cached
        return cached

    def _ray_directions(self) -> np.ndarray:
        fx, fy, cx, cy = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]
        skew = self.K[0, 1]
        v, u = np.mgrid[0:self.height, 0:self.width].astype(np.float64)
        y = (v - cy) / fy
        x = (u - cx - skew * y) / fx
        return np.stack([x, y, np.ones_like(x)], axis=-1)

    def project(self, points: np.ndarray) -> np.ndarray:
        """(N,3) camera-frame points -> (N,2) pixel coordinates (u, v)."""
        p = points @ self.K.T
        return p[:, :2] / p[:, 2:3]


def vehicle_pose(xy: np.ndarray, heading: float, height: float, pitch: float = 0.0,
                 roll: float = 0.0) -> np.ndarray:
    """T_world_vehicle of a vehicle frame at ground position ``xy`` raised by ``height``, yawed by
    ``heading`` (radians, counter-clockwise from world x), then pitched (nose down positive) and
    rolled."""
    R = rot_z(heading) @ rot_y(pitch) @ rot_x(roll)
    return make_pose(R, np.array([xy[0], xy[1], height]))


@dataclass(frozen=True)
class KittiRig:
    """One KITTI-like recording day: the rectified stereo cameras 0-3 and the velodyne.

    ``P_rect[i]`` (3,4) projects rectified camera-0 coordinates to camera i's pixels;
    ``R_rect`` (3,3) rectifies camera 0; ``T_cam0_velo`` (4,4) is ``calib_velo_to_cam``'s R|T.
    The rendered left image is camera 2, the right image camera 3.
    """

    width: int
    height: int
    K: np.ndarray  # (3,3) rectified intrinsics shared by the four cameras
    P_rect: tuple[np.ndarray, ...]  # four (3,4)
    R_rect: np.ndarray
    T_cam0_velo: np.ndarray
    T_velo_imu: np.ndarray
    velo_height: float  # velodyne above the road, metres

    def T_cam_velo(self, cam: int) -> np.ndarray:
        """(4,4) velodyne -> rectified camera ``cam`` (what a reader builds from the files)."""
        t = np.linalg.solve(self.K, self.P_rect[cam][:, 3])
        R_rect4 = make_pose(self.R_rect, np.zeros(3))
        return make_pose(np.eye(3), t) @ R_rect4 @ self.T_cam0_velo

    @property
    def baseline(self) -> float:
        """Camera 2 to camera 3 distance along x (metres)."""
        t2 = np.linalg.solve(self.K, self.P_rect[2][:, 3])
        t3 = np.linalg.solve(self.K, self.P_rect[3][:, 3])
        return float(t2[0] - t3[0])

    def camera(self) -> PinholeCamera:
        return PinholeCamera(self.K, self.width, self.height)


def kitti_rig(rng: np.random.Generator, width: int, height: int, baseline: float = 0.54) -> KittiRig:
    """A KITTI-like rig of ``width`` x ``height`` rectified pixels with small random calibration
    errors (rectification and velodyne mounting rotations, lever arms) like the real days."""
    fx = round_written(width * 0.581 * (1.0 + 0.01 * rng.uniform(-1, 1)))[0]
    cx = round_written(width * 0.4908 + rng.uniform(-0.01, 0.01) * width)[0]
    cy = round_written(height * 0.461 + rng.uniform(-0.01, 0.01) * height)[0]
    K = np.array([[fx, 0.0, cx], [0.0, fx, cy], [0.0, 0.0, 1.0]])
    tz = 0.0027 * (1.0 + 0.1 * rng.uniform(-1, 1))
    ty = -0.0004 * (1.0 + 0.3 * rng.uniform(-1, 1))
    t2x = 0.0598 * (1.0 + 0.05 * rng.uniform(-1, 1))
    offsets = {0: np.zeros(3), 1: np.array([-0.5372, 0.0, 0.0]), 2: np.array([t2x, ty, tz]),
               3: np.array([t2x - baseline, ty, tz])}
    P = tuple(round_written(K @ np.concatenate([np.eye(3), offsets[i][:, None]], axis=1))
              for i in range(4))
    R_rect = round_written(axis_angle(rng.normal(0.0, 0.006, 3)))
    R_v2c = round_written(axis_angle(rng.normal(0.0, 0.008, 3)) @ CAM_FROM_VEHICLE_AXES)
    T_v2c = round_written(np.array([-0.00407, -0.0763, -0.2718]) + rng.normal(0.0, 0.003, 3))
    R_i2v = round_written(axis_angle(rng.normal(0.0, 0.01, 3)))
    T_i2v = round_written(np.array([-0.8087, 0.3196, -0.7997]) + rng.normal(0.0, 0.01, 3))
    return KittiRig(width, height, K, P, R_rect, make_pose(R_v2c, T_v2c), make_pose(R_i2v, T_i2v),
                    velo_height=1.73)


@dataclass(frozen=True)
class CityscapesRig:
    """A Cityscapes-like stereo camera: ``extrinsic``/``intrinsic`` as in its camera JSON."""

    width: int
    height: int
    fx: float
    fy: float
    u0: float
    v0: float
    baseline: float
    x: float  # camera position in the vehicle frame (metres)
    y: float
    z: float
    yaw: float
    pitch: float
    roll: float

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.u0], [0.0, self.fy, self.v0], [0.0, 0.0, 1.0]])

    def camera(self) -> PinholeCamera:
        return PinholeCamera(self.K, self.width, self.height)

    def T_vehicle_cam(self, right: bool = False) -> np.ndarray:
        """(4,4) camera -> vehicle (the left camera; the right one sits ``baseline`` to its right)."""
        R = rot_z(self.yaw) @ rot_y(self.pitch) @ rot_x(self.roll) @ CAM_FROM_VEHICLE_AXES.T
        t = np.array([self.x, self.y, self.z])
        if right:
            t = t + R @ np.array([self.baseline, 0.0, 0.0])
        return make_pose(R, t)

    def camera_json(self) -> dict:
        return {
            "extrinsic": {"baseline": self.baseline, "pitch": self.pitch, "roll": self.roll,
                          "x": self.x, "y": self.y, "yaw": self.yaw, "z": self.z},
            "intrinsic": {"fx": self.fx, "fy": self.fy, "u0": self.u0, "v0": self.v0},
        }


def cityscapes_rig(rng: np.random.Generator, width: int, height: int) -> CityscapesRig:
    """Cityscapes' camera (2262.52 px focal length at 2048 x 1024, 0.209 m baseline, 1.22 m high,
    pitched 0.038 rad down) scaled to ``width`` x ``height``, with a little per-city variation."""
    s = width / 2048.0
    sy = height / 1024.0

    def r(x: float) -> float:
        return float(f"{x:.6f}")

    return CityscapesRig(
        width, height,
        fx=r(2262.52 * s * (1.0 + 0.005 * rng.uniform(-1, 1))),
        fy=r(2265.30 * sy * (1.0 + 0.005 * rng.uniform(-1, 1))),
        u0=r(1096.98 * s + rng.uniform(-2, 2) * s), v0=r(513.137 * sy + rng.uniform(-2, 2) * sy),
        baseline=r(0.209313 + rng.uniform(-0.003, 0.003)), x=1.7, y=0.1, z=r(1.22 + rng.uniform(-0.02, 0.02)),
        yaw=r(-0.0195 + rng.uniform(-0.005, 0.005)), pitch=r(0.038 + rng.uniform(-0.005, 0.005)),
        roll=0.0,
    )
