"""The oracle mask's geometry against closed form: a wall behind a square patch, seen by a camera
that moves sideways, hides exactly the wall points the patch covers in the source view; points
leaving the image are hidden, nothing is hidden without motion; moving pixels are dropped with a
one-pixel margin, and a flipped sample gets the mirror image of the mask."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from dipe.data.truth import DriveTruth, moving_pixels, occluded_in_source, oracle_keep
from dipe.data.errors import DataError
from dipe.objective import combine_masks

WIDTH, HEIGHT, FOCAL = 96, 64, 80.0
CX, CY = (WIDTH - 1) / 2, (HEIGHT - 1) / 2
K = np.array([[FOCAL, 0, CX], [0, FOCAL, CY], [0, 0, 1]], np.float64)
WALL, PATCH, HALF = 30.0, 10.0, 2.0


def scene(camera_x: float) -> np.ndarray:
    """(H,W) depth of a camera at ``camera_x`` (metres, looking along +z): a wall at 30 m, a patch
    |x|, |y| <= 2 at 10 m."""
    v, u = np.mgrid[0:HEIGHT, 0:WIDTH].astype(np.float64)
    dx, dy = (u - CX) / FOCAL, (v - CY) / FOCAL
    on_patch = (np.abs(camera_x + PATCH * dx) <= HALF) & (np.abs(PATCH * dy) <= HALF)
    return np.where(on_patch, PATCH, WALL)


def shift(x: float) -> np.ndarray:
    """T_{t->s} of a source camera ``x`` metres to the right of the target's."""
    T = np.eye(4)
    T[0, 3] = -x
    return T


def test_a_wall_behind_a_patch_is_hidden_exactly_where_the_patch_covers_it_in_the_source():
    step = 1.0
    target, source = scene(0.0), scene(step)
    hidden = occluded_in_source(target, source, K, shift(step))
    v, u = np.mgrid[0:HEIGHT, 0:WIDTH].astype(np.float64)
    # a wall pixel's point in the source's image: u_s = cx + f (X - step) / 30, X = 30 (u - cx) / f
    u_source = CX + FOCAL * (WALL * (u - CX) / FOCAL - step) / WALL
    wall_x_in_source = PATCH * (u_source - CX) / FOCAL  # where the patch plane sees that column
    covered = (target == WALL) & (np.abs(wall_x_in_source + step) <= HALF) & (np.abs(PATCH * (v - CY) / FOCAL) <= HALF)
    leaves = u_source < -0.5  # beyond the left border pixels' extent
    expected = covered | ((target == WALL) & leaves)
    # the patch itself is nearest: never hidden by the wall
    assert not hidden[target == PATCH].any()
    # exact away from the patch's outline in the source (one pixel each side of its edges)
    edge = np.zeros_like(expected)
    for du in (-1, 0, 1):
        edge |= np.roll(covered, du, axis=1) != covered
    for dv in (-1, 0, 1):
        edge |= np.roll(covered, dv, axis=0) != covered
    assert covered.sum() > 50
    np.testing.assert_array_equal(hidden[~edge], expected[~edge])


def test_without_motion_nothing_is_hidden_and_sky_never_is():
    depth = scene(0.0)
    depth[:5] = 0.0  # sky
    hidden = occluded_in_source(depth, depth, K, np.eye(4))
    assert not hidden.any()
    # a big sideways step pushes the right-hand points out of the image: hidden; the sky is not
    hidden = occluded_in_source(depth, scene(5.0), K, shift(5.0))
    assert not hidden[:5].any()
    assert hidden[20:40, :5].all()  # wall points at the left border leave the image


def test_the_oracle_drops_moving_pixels_with_a_margin_and_mirrors_with_the_sample():
    depth = np.stack([scene(0.0)] * 3).astype(np.float32)
    motion = np.zeros((3, HEIGHT, WIDTH), np.uint8)
    motion[0, 30:34, 10:14] = 2  # a dissimilarly moving object in the target
    motion[0, 50:52, 60:62] = 0
    poses = np.stack([np.eye(4)] * 3)
    keep = oracle_keep(depth, motion, poses, K, HEIGHT, WIDTH)
    assert keep.shape == (2, HEIGHT, WIDTH) and keep.dtype == bool
    dropped = ~keep[0]
    expected = np.zeros((HEIGHT, WIDTH), bool)
    expected[29:35, 9:15] = True  # the object and one pixel around it
    np.testing.assert_array_equal(dropped, expected)
    np.testing.assert_array_equal(keep[0], keep[1])
    flipped = oracle_keep(depth, motion, poses, K, HEIGHT, WIDTH, flip=True)
    np.testing.assert_array_equal(flipped, keep[:, :, ::-1])
    assert moving_pixels(np.array([0, 1, 2, 3, 4, 5, 6])).tolist() == [False] + [True] * 5 + [False]


def test_combine_masks_applies_the_oracle_at_every_scale_and_asks_for_it():
    errors = torch.rand(1, 2, 8, 12)
    grid = torch.zeros(1, 2, 8, 12, 2)
    keep = torch.ones(1, 2, 16, 24, dtype=torch.bool)
    keep[:, :, :8] = False  # the top half dropped at twice the size
    result = combine_masks(errors, grid, None, ["oracle"], 1.0, 0.5, True, False, oracle_keep=keep)
    assert result.keep[:, :, :4].sum() == 0 and result.keep[:, :, 4:].all()
    assert float(result.fractions["oracle"]) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="oracle_keep"):
        combine_masks(errors, grid, None, ["oracle"], 1.0, 0.5, True, False)


def test_a_missing_or_old_truth_file_is_named(tmp_path):
    truth = DriveTruth(tmp_path)
    with pytest.raises(DataError, match="drive_0001_sync.npz: no truth"):
        truth.frames("2011_09_26/2011_09_26_drive_0001_sync", "l", [0])
    np.savez(tmp_path / "2011_09_26_drive_0001_sync.npz", depth=np.zeros((2, 4, 4)),
             motion=np.zeros((2, 4, 4)), pose=np.stack([np.eye(4)] * 2), K=np.eye(3))
    depth, motion, poses, K_read = truth.frames("2011_09_26/2011_09_26_drive_0001_sync", "l", [1, 0])
    assert depth.shape == (2, 4, 4) and poses.shape == (2, 4, 4)
    with pytest.raises(DataError, match="no depth_right, motion_right, pose_right"):
        truth.frames("2011_09_26/2011_09_26_drive_0001_sync", "r", [0])
    with pytest.raises(DataError, match="frame 2 .* not in the truth file"):
        truth.frames("2011_09_26/2011_09_26_drive_0001_sync", "l", [2])
