"""dipe.geometry against closed-form geometry: plane warps, Rodrigues, flips, resizing, SID."""

from __future__ import annotations

import math

import pytest
import torch
import torch.nn.functional as F

from dipe import geometry

torch.set_default_dtype(torch.float32)


def intrinsics(fx: float, fy: float, cx: float, cy: float, batch: int = 1) -> torch.Tensor:
    K = torch.eye(4)
    K[0, 0], K[1, 1], K[0, 2], K[1, 2] = fx, fy, cx, cy
    return K.expand(batch, 4, 4).clone()


def translation(tx: float, ty: float, tz: float, batch: int = 1) -> torch.Tensor:
    T = torch.eye(4)
    T[:3, 3] = torch.tensor([tx, ty, tz])
    return T.expand(batch, 4, 4).clone()


def warp(source, depth, K, T):
    h, w = depth.shape[-2:]
    points = geometry.backproject(depth, torch.linalg.inv(K))
    proj = geometry.project(points, K, T, h, w)
    return geometry.sample(source, proj.grid), proj


# ------------------------------------------------------------------------------------------
# fronto-parallel plane
# ------------------------------------------------------------------------------------------
def test_plane_lateral_translation_is_an_exact_pixel_shift():
    """Plane Z = d, camera moved by t: u_s = u + fx t_x / d, v_s = v + fy t_y / d. Choose t so the
    shift is (+3, -2) pixels; then the warped random source equals the shifted source exactly."""
    torch.manual_seed(0)
    h, w, d = 12, 20, 7.5
    fx, fy = 15.0, 12.0
    K = intrinsics(fx, fy, 9.3, 5.7)
    T = translation(3 * d / fx, -2 * d / fy, 0.0)
    source = torch.rand(1, 3, h, w)
    depth = torch.full((1, 1, h, w), d)
    warped, proj = warp(source, depth, K, T)
    # target pixel (v, u) shows source pixel (v - 2, u + 3)
    assert torch.allclose(warped[..., 2:, : w - 3], source[..., : h - 2, 3:], atol=1e-5)
    # principled box: exactly the pixels whose source lies inside
    from dipe.masks import principled_mask

    inside = principled_mask(proj.grid)[0, 0]
    expected = torch.zeros(h, w, dtype=torch.bool)
    expected[2:, : w - 3] = True
    assert torch.equal(inside, expected)
    assert torch.allclose(proj.depth, torch.full_like(proj.depth, d))


def test_plane_with_forward_motion_matches_closed_form():
    """Forward + sideways motion: the projection equals the closed form; an image affine in pixel
    coordinates (bilinear sampling is exact on it) warps onto the target exactly."""
    h, w, d = 10, 16, 5.0
    fx, fy, cx, cy = 14.0, 13.0, 7.2, 4.6
    t = (0.4, 0.3, -1.5)  # the source camera is 1.5 m further forward
    K = intrinsics(fx, fy, cx, cy)
    T = translation(*t)
    depth = torch.full((1, 1, h, w), d)
    v, u = torch.meshgrid(torch.arange(h, dtype=torch.float32), torch.arange(w, dtype=torch.float32),
                          indexing="ij")
    X = (u - cx) / fx * d
    Y = (v - cy) / fy * d
    u_s = fx * (X + t[0]) / (d + t[2]) + cx
    v_s = fy * (Y + t[1]) / (d + t[2]) + cy
    # source image: three channels affine in the source pixel coordinates
    vs, us = torch.meshgrid(torch.arange(h, dtype=torch.float32), torch.arange(w, dtype=torch.float32),
                            indexing="ij")
    source = torch.stack([0.01 * us + 0.02 * vs, 0.5 - 0.015 * us, 0.2 + 0.03 * vs])[None]
    warped, proj = warp(source, depth, K, T)
    assert torch.allclose(proj.pixels[0, 0], u_s, atol=1e-4)
    assert torch.allclose(proj.pixels[0, 1], v_s, atol=1e-4)
    assert torch.allclose(proj.depth[0, 0], torch.full((h, w), d + t[2]))
    interior = (u_s >= 0) & (u_s <= w - 1) & (v_s >= 0) & (v_s <= h - 1)
    assert interior.sum() > 50
    truth = torch.stack([0.01 * u_s + 0.02 * v_s, 0.5 - 0.015 * u_s, 0.2 + 0.03 * v_s])
    assert torch.allclose(warped[0][:, interior], truth[:, interior], atol=1e-5)


def test_backproject_project_identity_round_trip():
    torch.manual_seed(1)
    h, w = 6, 9
    K = intrinsics(8.0, 7.0, 4.1, 2.9, batch=2)
    depth = torch.rand(2, 1, h, w) * 10 + 1
    points = geometry.backproject(depth, torch.linalg.inv(K))
    proj = geometry.project(points, K, torch.eye(4).expand(2, 4, 4), h, w)
    grid = geometry.pixel_grid(h, w)[:2].reshape(2, h, w)
    assert torch.allclose(proj.pixels, grid.expand(2, 2, h, w), atol=1e-4)
    assert torch.allclose(proj.depth, depth, atol=1e-5)
    # -1 and +1 are the centres of the first and last pixels
    assert torch.allclose(proj.grid[0, 0, 0], torch.tensor([-1.0, -1.0]), atol=1e-5)
    assert torch.allclose(proj.grid[0, -1, -1], torch.tensor([1.0, 1.0]), atol=1e-5)


def test_point_behind_camera_is_outside_the_principled_mask():
    from dipe.masks import principled_mask

    h, w = 4, 4
    K = intrinsics(4.0, 4.0, 1.5, 1.5)
    depth = torch.full((1, 1, h, w), 2.0)
    _, proj = warp(torch.rand(1, 3, h, w), depth, K, translation(0, 0, -3.0))
    assert (proj.depth < 0).all()
    assert not principled_mask(proj.grid).any()  # the clamped depth throws them out


# ------------------------------------------------------------------------------------------
# poses
# ------------------------------------------------------------------------------------------
def test_pose_to_matrix_agrees_with_the_exponential_map_and_inverts():
    torch.manual_seed(2)
    axisangle = torch.randn(6, 3, dtype=torch.float64) * 0.8
    axisangle[0] = 0.0
    axisangle[1] = torch.tensor([1e-9, -2e-9, 5e-10], dtype=torch.float64)
    axisangle[2] = torch.tensor([0.0, 0.0, math.pi], dtype=torch.float64)
    trans = torch.randn(6, 3, dtype=torch.float64)
    T = geometry.pose_to_matrix(axisangle, trans)
    # independent truth: R = exp([w]_x) (matrix exponential of the cross-product matrix)
    skew = torch.zeros(6, 3, 3, dtype=torch.float64)
    skew[:, 0, 1], skew[:, 0, 2] = -axisangle[:, 2], axisangle[:, 1]
    skew[:, 1, 0], skew[:, 1, 2] = axisangle[:, 2], -axisangle[:, 0]
    skew[:, 2, 0], skew[:, 2, 1] = -axisangle[:, 1], axisangle[:, 0]
    assert torch.allclose(T[:, :3, :3], torch.linalg.matrix_exp(skew), atol=1e-10)
    assert torch.allclose(T[:, :3, 3], trans)
    assert torch.equal(T[:, 3], torch.tensor([0, 0, 0, 1.0], dtype=torch.float64).expand(6, 4))
    T_inv = geometry.pose_to_matrix(axisangle, trans, invert=True)
    assert torch.allclose(T_inv, torch.linalg.inv(T), atol=1e-10)
    assert torch.allclose(T @ T_inv, torch.eye(4, dtype=torch.float64).expand(6, 4, 4), atol=1e-10)
    assert torch.allclose(geometry.invert_transform(T), T_inv, atol=1e-12)


def test_rodrigues_hand_case_quarter_turn_about_z():
    R = geometry.rotation_from_axisangle(torch.tensor([[0.0, 0.0, math.pi / 2]]))[0]
    expected = torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    assert torch.allclose(R, expected, atol=1e-6)


def test_pose_to_matrix_keeps_leading_dimensions_and_is_differentiable_at_zero():
    axisangle = torch.zeros(2, 1, 3, requires_grad=True)
    T = geometry.pose_to_matrix(axisangle, torch.zeros(2, 1, 3))
    assert T.shape == (2, 1, 4, 4)
    (T[..., 0, 1].sum()).backward()
    assert torch.isfinite(axisangle.grad).all()
    # d R[0,1] / d w_z = -1 at zero (R ~ I + [w]_x)
    assert torch.allclose(axisangle.grad[..., 2], torch.full((2, 1), -1.0))
    with pytest.raises(ValueError, match="last dimension"):
        geometry.pose_to_matrix(torch.zeros(2, 4), torch.zeros(2, 3))


# ------------------------------------------------------------------------------------------
# flips and pyramid levels
# ------------------------------------------------------------------------------------------
def test_flipped_intrinsics_give_mirrored_projections():
    torch.manual_seed(3)
    w = 17
    K = intrinsics(11.0, 10.0, 6.3, 4.2)
    K[0, 0, 1] = 0.7  # a skew term flips sign as well
    points = torch.cat([torch.randn(1, 2, 50), torch.rand(1, 1, 50) * 5 + 1, torch.ones(1, 1, 50)], 1)
    mirrored = points.clone()
    mirrored[:, 0] = -points[:, 0]
    eye = torch.eye(4)[None]
    p = geometry.project(points, K, eye, 5, 10).pixels.reshape(2, 50)
    q = geometry.project(mirrored, geometry.flip_intrinsics(K, w), eye, 5, 10).pixels.reshape(2, 50)
    assert torch.allclose(q[0], (w - 1) - p[0], atol=1e-5)
    assert torch.allclose(q[1], p[1], atol=1e-5)


def test_flipping_images_depth_intrinsics_and_motion_mirrors_the_warp():
    torch.manual_seed(4)
    h, w = 8, 12
    K = intrinsics(10.0, 9.0, 5.2, 3.8)
    source = torch.rand(1, 3, h, w)
    depth = torch.rand(1, 1, h, w) * 4 + 3
    T = geometry.pose_to_matrix(torch.tensor([[0.02, -0.05, 0.01]]), torch.tensor([[0.3, 0.05, -0.2]]))
    mirror = torch.diag(torch.tensor([-1.0, 1.0, 1.0, 1.0]))
    warped, _ = warp(source, depth, K, T)
    warped_flip, _ = warp(source.flip(-1), depth.flip(-1), geometry.flip_intrinsics(K, w),
                          mirror @ T @ mirror)
    assert torch.allclose(warped_flip, warped.flip(-1), atol=1e-5)


def test_pyramid_intrinsics_match_an_area_downsampled_image():
    """An image whose value is its own column coordinate u, area-downsampled 2x, still shows u at
    the point the scaled intrinsics project to (half-pixel convention)."""
    h, w = 8, 16
    K = intrinsics(12.0, 11.0, 7.4, 3.6)
    v, u = torch.meshgrid(torch.arange(h, dtype=torch.float32), torch.arange(w, dtype=torch.float32),
                          indexing="ij")
    coords = torch.stack([u, v])[None]  # channel 0 = u, channel 1 = v
    half = F.avg_pool2d(coords, 2)
    K_half = geometry.intrinsics_for_scale(K, h, w, h // 2, w // 2)
    points = torch.tensor([[[0.3, -0.2, 0.1], [0.1, 0.2, -0.15], [2.0, 3.0, 2.5], [1, 1, 1]]])
    full = geometry.project(points, K, torch.eye(4)[None], 1, 3).pixels.reshape(2, 3)
    pix = geometry.project(points, K_half, torch.eye(4)[None], 1, 3).pixels.reshape(2, 3)
    grid = torch.stack([2 * pix[0] / (w // 2 - 1) - 1, 2 * pix[1] / (h // 2 - 1) - 1], -1)
    sampled = geometry.sample(half, grid.reshape(1, 1, 3, 2)).reshape(2, 3)
    assert torch.allclose(sampled, full, atol=1e-4)


# ------------------------------------------------------------------------------------------
# depth <-> disparity, SID
# ------------------------------------------------------------------------------------------
def test_disp_to_depth_range_and_inverse():
    sigmoid = torch.tensor([0.0, 1.0, 0.5, 0.123])
    disp, depth = geometry.disp_to_depth(sigmoid, 0.1, 100.0)
    assert depth[0].item() == pytest.approx(100.0)
    assert depth[1].item() == pytest.approx(0.1)
    assert disp[2].item() == pytest.approx(0.01 + 0.5 * (10 - 0.01))
    assert torch.allclose(geometry.depth_to_disp(depth, 0.1, 100.0), sigmoid, atol=1e-6)
    with pytest.raises(ValueError, match="min_depth"):
        geometry.disp_to_depth(sigmoid, 5.0, 1.0)


def test_sid_edges_thresholds_labels_and_decoding():
    edges = geometry.sid_edges(1.0, 16.0, 3)
    assert torch.allclose(edges, torch.tensor([1.0, 2.0, 4.0, 8.0, 16.0]))
    thresholds = geometry.sid_thresholds(1.0, 16.0, 3)
    assert torch.allclose(thresholds, torch.tensor([2.0, 4.0, 8.0]))
    depth = torch.tensor([0.5, 1.5, 2.0, 2.5, 5.0, 8.5, 40.0])
    label = geometry.depth_to_ordinal_label(depth, thresholds)
    assert label.tolist() == [0, 0, 0, 1, 2, 3, 3]  # "deeper than t_k" is strict
    assert geometry.ordinal_label_to_depth(label, edges).tolist() == [1.5, 1.5, 1.5, 3.0, 6.0, 12.0, 12.0]
    ratios = geometry.sid_edges(0.1, 100.0, 80)
    ratios = ratios[1:] / ratios[:-1]
    assert torch.allclose(ratios, ratios[0].expand_as(ratios), rtol=1e-4)  # spacing increasing
