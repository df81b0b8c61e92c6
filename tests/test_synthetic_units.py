"""Unit tests of the synthetic world's pieces against closed-form geometry and hand-computed
values (no world is generated here)."""

from __future__ import annotations

import numpy as np
import pytest

from dipe.synthetic import formats as fmt
from dipe.synthetic.labels import CS
from dipe.synthetic.noise import NoiseTable, box_coverage, hash01
from dipe.synthetic.prims import ELLIPSOID, Mat, PrimBuilder
from dipe.synthetic.render import cast_scan, render_camera
from dipe.synthetic.rig import (CAM_FROM_VEHICLE_AXES, PinholeCamera, axis_angle, kitti_rig, make_pose,
                                round_written)
from dipe.synthetic.road import CrossSection, Road


class FlatScene:
    """Uniform grey ground and sky: what the renderer needs, nothing else."""

    noise = NoiseTable(0)
    sun = np.array([0.0, 0.0, 1.0])

    def ground(self, xy, fp):
        return np.full((len(xy), 3), 0.5), np.full(len(xy), CS.ROAD, np.uint8)

    def sky(self, dirs):
        return np.full((len(dirs), 3), 0.9)


def _forward_camera(height: float) -> np.ndarray:
    """T_world_cam of a camera at (0, 0, height) looking along world +x, level."""
    return make_pose(CAM_FROM_VEHICLE_AXES.T, np.array([0.0, 0.0, height]))


def test_box_coverage_hand_values():
    # a pixel of width 1 centred on x=0.25 overlaps [0, 10] over [0, 0.75]
    assert box_coverage(np.array([0.25]), 0.0, 10.0, np.array([1.0]))[0] == pytest.approx(0.75)
    assert box_coverage(np.array([5.0]), 0.0, 10.0, np.array([1.0]))[0] == 1.0
    assert box_coverage(np.array([-3.0]), 0.0, 10.0, np.array([1.0]))[0] == 0.0
    # a thin stripe [0, 0.1] seen by a 1-wide pixel covers a tenth of it
    assert box_coverage(np.array([0.0]), -0.05, 0.05, np.array([1.0]))[0] == pytest.approx(0.1)


def test_noise_is_deterministic_bounded_and_band_limited():
    x = np.linspace(-50, 50, 5000)
    y = np.linspace(20, -30, 5000)
    a = NoiseTable(3).fbm(x, y, 1.0, 5)
    b = NoiseTable(3).fbm(x, y, 1.0, 5)
    assert np.array_equal(a, b)
    assert a.min() >= 0.0 and a.max() <= 1.0 and 0.3 < a.mean() < 0.7
    assert not np.array_equal(a, NoiseTable(4).fbm(x, y, 1.0, 5))
    # a footprint wider than every octave's half wavelength leaves only the mean
    assert np.allclose(NoiseTable(3).fbm(x, y, 1.0, 5, footprint=10.0), 0.5)
    h = hash01(np.arange(1000), 7)
    assert np.array_equal(h, hash01(np.arange(1000), 7)) and h.min() >= 0 and h.max() < 1
    assert len(np.unique(h)) == 1000


def test_road_coordinates_of_a_straight_and_a_circular_road():
    straight = Road([(200.0, 0.0, 0.0)], CrossSection(), s_offset=50.0)
    pts = np.array([[10.0, 3.0], [100.0, -4.5], [0.0, 0.0]])
    s, d = straight.road_coords(pts)
    assert np.allclose(s, pts[:, 0] - 50.0) and np.allclose(d, pts[:, 1])
    radius = 40.0  # a left-hand quarter circle starting at the origin, centre at (0, 40)
    arc = Road([(radius * np.pi / 2, 1 / radius, 1 / radius)], CrossSection(), step=0.25)
    ang = np.deg2rad([20.0, 45.0, 70.0])
    for off in (-5.0, 3.0):  # d > 0 is to the left, i.e. towards the centre
        r = radius - off
        pts = np.stack([r * np.sin(ang), radius - r * np.cos(ang)], -1)
        s, d = arc.road_coords(pts)
        assert np.allclose(d, off, atol=2e-3)
        assert np.allclose(s, radius * ang, atol=0.05)


def test_ground_depth_matches_closed_form():
    cam = PinholeCamera(np.array([[100.0, 0, 63.5], [0, 100.0, 20.0], [0, 0, 1]]), 128, 48)
    frame = render_camera(FlatScene(), PrimBuilder().build(), cam, _forward_camera(1.5))
    rows = np.arange(48)
    below = rows > 20
    # a level camera h above the ground sees it at z = h * fy / (v - cy)
    expected = 1.5 * 100.0 / (rows[below] - 20.0)
    assert np.allclose(frame.depth[below, 64], expected, rtol=1e-6)
    assert np.all(np.isinf(frame.depth[rows <= 20]))
    assert np.all(frame.semantic[rows <= 20] == CS.SKY)


def test_box_and_sphere_depth_and_labels():
    pb = PrimBuilder()
    pb.add([10.0, 0.0, 1.5], np.eye(3), [1.0, 2.0, 1.0], Mat.WALL, [0.5, 0.3, 0.2], 1, CS.WALL, motion=0, instance=5)
    pb.add([20.0, 6.0, 1.5], np.eye(3), [1.0, 1.0, 1.0], Mat.CROWN, [0.2, 0.4, 0.1], 2, CS.VEGETATION,
           motion=3, instance=6, shape=ELLIPSOID)
    cam = PinholeCamera(np.array([[100.0, 0, 63.5], [0, 100.0, 23.5], [0, 0, 1]]), 128, 48)
    frame = render_camera(FlatScene(), pb.build(), cam, _forward_camera(1.5))
    # the box's near face is the plane x = 9 -> z-depth 9 across its whole image
    face = frame.instance == 5
    assert face.sum() > 100
    assert np.allclose(frame.depth[face], 9.0, rtol=1e-6)
    assert np.all(frame.semantic[face] == CS.WALL) and np.all(frame.motion[face] == 0)
    # the sphere of radius 1 at (20, 6, 1.5): its nearest point along the ray through its centre
    sphere = frame.instance == 6
    assert sphere.any() and np.all(frame.motion[sphere] == 3)
    centre = np.array([20.0, 6.0, 0.0])
    dist = np.linalg.norm(centre[:2])
    # z-depth of the point nearest the camera on the line to the centre (same height)
    z_expected = (dist - 1.0) * (20.0 / dist)
    assert frame.depth[sphere].min() == pytest.approx(z_expected, rel=5e-3)


def test_lidar_scan_of_a_wall():
    pb = PrimBuilder()
    pb.add([25.0, 0.0, 5.0], np.eye(3), [0.5, 30.0, 5.0], Mat.WALL, [0.5, 0.5, 0.5], 1, CS.WALL)
    T = make_pose(np.eye(3), np.array([0.0, 0.0, 1.73]))
    el = np.deg2rad(np.array([1.0, 0.0, -1.0]))
    az = np.deg2rad(np.linspace(-20, 20, 41))
    pts, refl = cast_scan(FlatScene(), pb.build(), T, el, az)
    assert len(pts) == 3 * 41
    assert np.allclose(pts[:, 0], 24.5)  # the wall's face
    assert np.all((refl >= 0) & (refl <= 1))


def test_kitti_rig_projection_equals_the_calibration_chain():
    rig = kitti_rig(np.random.default_rng(5), 416, 128)
    pts = np.random.default_rng(1).uniform([5, -10, -1], [60, 10, 3], (200, 3))  # velodyne frame
    h = np.concatenate([pts, np.ones((200, 1))], 1)
    R_rect4 = make_pose(rig.R_rect, np.zeros(3))
    for cam in (2, 3):
        chain = rig.P_rect[cam] @ R_rect4 @ rig.T_cam0_velo @ h.T  # what a KITTI reader does
        pc = (rig.T_cam_velo(cam) @ h.T)[:3]
        mine = rig.K @ pc
        assert np.allclose(chain[:2] / chain[2], mine[:2] / mine[2], atol=1e-9)
        assert np.allclose(chain[2], pc[2], atol=1e-9)  # the third row is camera z
    assert rig.baseline == pytest.approx(0.54, abs=1e-5)
    assert np.allclose(round_written(rig.P_rect[2]), rig.P_rect[2], rtol=0, atol=0)


def test_depth_and_disparity_encodings():
    depth = np.array([[0.0, 1.0, 12.3456, np.inf], [300.0, -1.0, 80.0, 0.004]])
    png = fmt.depth_to_kitti_png(depth)
    assert png.dtype == np.uint16
    assert png[0, 1] == 256 and png[0, 2] == round(12.3456 * 256) and png[1, 2] == 80 * 256
    assert png[0, 0] == 0 and png[0, 3] == 0 and png[1, 0] == 0 and png[1, 1] == 0  # none / too far
    fx, b = 500.0, 0.2
    p = fmt.depth_to_disparity_png(depth, fx, b).astype(np.float64)
    d = np.where(p > 0, (p - 1) / 256.0, 0)
    back = np.where(d > 0, fx * b / np.maximum(d, 1e-12), 0)
    assert back[0, 1] == pytest.approx(1.0, rel=0.5 / 256 / 100) and back[0, 2] == pytest.approx(12.3456, rel=1e-2)
    assert p[0, 0] == 0 and p[0, 3] == 0 and p[1, 1] == 0
    assert fmt.calib_line("T", [1.5, -0.25]) == "T: 1.500000e+00 -2.500000e-01"


def test_axis_angle_is_a_rotation():
    R = axis_angle(np.array([0.1, -0.2, 0.3]))
    assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)


def test_exposure_drifts_smoothly_and_sensor_effects_are_seeded():
    from dipe.config import RealismConfig
    from dipe.synthetic.sensor import expose, exposure_gains

    g = exposure_gains(4000, 0.05, np.random.default_rng(0))
    logs = np.log(g)
    assert np.std(logs) == pytest.approx(0.05, rel=0.25)
    assert np.std(np.diff(logs)) < 0.4 * np.std(logs)  # consecutive frames change little
    assert np.all(exposure_gains(10, 0.0, np.random.default_rng(0)) == 1.0)
    rgb = np.full((8, 8, 3), 0.5, np.float32)
    realism = RealismConfig(exposure_jitter=0.0, noise_std=0.0, blur_sigma=0.0, jpeg_quality=0)
    assert np.all(expose(rgb, realism, np.random.default_rng(0), gain=1.2) == 153)  # round(0.6 * 255)
    noisy = RealismConfig(noise_std=0.02)
    a = expose(rgb, noisy, np.random.default_rng(1))
    assert np.array_equal(a, expose(rgb, noisy, np.random.default_rng(1)))
    assert a.std() > 2
