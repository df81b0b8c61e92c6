"""The mechanism's measurements (dipe.truth) on hand-made scenes with a closed form: a textured
patch facing a camera that drives toward it, the patch static, oncoming or moving with the camera."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from dipe.truth.kept import detection_counts, kept_counts, mask_decisions, share_interval
from dipe.truth.mechanism import frame_regions
from dipe.truth.optimum import (SCALE_GRID, optimum_scales, region_curves, scale_grid,
                                summarise_optima, weighted_quantile)
from dipe.truth.reprojection import ScaledReprojector, identity_errors, reproject
from truth_scenes import PatchScene

STEP = math.log(SCALE_GRID[1] / SCALE_GRID[0])  # the grid's step in log scale


def _optimum(scene: PatchScene) -> np.ndarray:
    s = scene.sample()
    curves = region_curves(s["target"], s["sources"], s["depth"], s["K"], s["transforms"],
                           s["patch"].long(), 2)
    return optimum_scales(curves)


@pytest.mark.parametrize("patch_step", [1.0, 0.5, 3.0])
def test_an_object_moving_toward_the_camera_asks_to_be_nearer_by_the_closed_form(patch_step):
    # camera step c, patch step v toward it: the source sees the patch magnified as a static one
    # at s times its depth would be when s = c / (c + v) (both neighbours agree)
    wall, patch = _optimum(PatchScene(camera_step=1.0, patch_step=patch_step))
    expected = 1.0 / (1.0 + patch_step)
    assert abs(math.log(patch / expected)) <= STEP + 1e-9, (patch, expected)
    assert wall == pytest.approx(1.0)


def test_a_static_object_asks_for_its_true_depth():
    wall, patch = _optimum(PatchScene(patch_step=0.0))
    assert wall == pytest.approx(1.0) and patch == pytest.approx(1.0)


def test_an_object_moving_with_the_camera_is_pushed_to_the_grids_far_end():
    _, patch = _optimum(PatchScene(camera_step=1.0, patch_step=-1.0))
    assert patch == pytest.approx(SCALE_GRID[-1])


def test_scaling_the_translation_equals_scaling_the_depth():
    s = PatchScene(patch_step=1.0).sample()
    warper = ScaledReprojector(s["target"], s["sources"], s["depth"], s["K"], s["transforms"])
    for scale in (0.3, 1.0, 2.7):
        direct = reproject(s["target"], s["sources"], s["depth"] * scale, s["K"], s["transforms"])
        # the same sampling positions to float32 rounding (2e-7 in normalised coordinates)
        assert torch.allclose(warper.project(scale).grid, direct.grid, atol=1e-6)
        assert torch.allclose(warper.errors(scale), direct.errors, atol=1e-4)


def test_at_the_truth_a_static_scene_warps_onto_the_target_and_the_patch_hides_the_wall():
    s = PatchScene(patch_step=0.0).sample()
    at_truth = reproject(s["target"], s["sources"], s["depth"], s["K"], s["transforms"],
                         source_depths=s["source_depths"])
    unwarped = identity_errors(s["target"], s["sources"])
    inner = (slice(None), slice(None), slice(20, -20), slice(30, -30))
    assert at_truth.errors[inner].mean() < 0.2 * unwarped[inner].mean()
    # in the nearer source (+1) the patch grows and covers wall pixels next to its edge; in the
    # farther one (-1) nothing the target sees of the wall is hidden
    hidden_near = (~at_truth.visible[0, 1]) & (s["patch"] == 0) & (at_truth.grid[1].abs() <= 1).all(-1)
    hidden_far = (~at_truth.visible[0, 0]) & (s["patch"] == 0) & (at_truth.grid[0].abs() <= 1).all(-1)
    assert hidden_near.sum() > 50 and hidden_far.sum() == 0


def test_the_masks_at_the_truth_drop_the_oncoming_patch_and_the_automask_the_co_moving_one():
    shares = {}
    for name, step in (("oncoming", 1.0), ("co-moving", -1.0)):
        s = PatchScene(patch_step=step).sample()
        at_truth = reproject(s["target"], s["sources"], s["depth"], s["K"], s["transforms"])
        decisions = mask_decisions(at_truth.errors, identity_errors(s["target"], s["sources"]),
                                   at_truth.grid)
        counts = kept_counts(decisions, s["patch"].long(), {"wall": (0,), "patch": (1,)})
        shares[name] = {m: {p: c[0] / c[1] for p, c in v.items()} for m, v in counts.items()}
    oncoming, co_moving = shares["oncoming"], shares["co-moving"]
    assert oncoming["outlier"]["patch"] < 0.6 < 0.85 < oncoming["outlier"]["wall"]
    assert co_moving["auto"]["patch"] < 0.05 and co_moving["identity_automask"]["patch"] < 0.05
    assert co_moving["auto"]["wall"] > 0.9
    # the combination keeps no more than any of its parts
    for part in ("outlier", "min_reprojection", "auto", "principled"):
        assert oncoming["dipe"]["patch"] <= oncoming[part]["patch"]


def test_kept_counts_and_detection_by_hand():
    labels = torch.tensor([[0, 0], [1, 2]])
    keep = torch.tensor([[[True, False], [True, True]], [[False, False], [False, True]]]).unsqueeze(0)
    decisions = {name: keep for name in ("outlier", "min_reprojection", "identity_automask",
                                          "auto", "principled", "dipe")}
    counts = kept_counts(decisions, labels, {"background": (0,), "moving": (1, 2)})
    # background: pixels (0,0), (0,1) x 2 sources: kept pairs 1 of 4, kept pixels 1 of 2
    assert counts["outlier"]["background"] == (1, 4, 1, 2)
    # moving: (1,0) kept by source 0 only, (1,1) by both: 3 of 4 pairs, 2 of 2 pixels
    assert counts["outlier"]["moving"] == (3, 4, 2, 2)
    flagged = ~keep
    positive = torch.tensor([[[False, True], [False, True]], [[False, True], [True, True]]]).unsqueeze(0)
    considered = torch.ones_like(keep)
    assert detection_counts(flagged, positive, considered) == (3, 1, 2)


def test_share_interval_pools_frames_and_brackets_the_share():
    share, interval = share_interval(np.array([1, 3, 8]), np.array([2, 4, 10]), samples=500)
    assert share == pytest.approx(12 / 16)
    assert interval[0] <= share <= interval[1]
    assert share_interval(np.zeros(2), np.zeros(2)) == (None, None)


def test_weighted_quantiles_and_the_summary_by_hand():
    values, weights = np.array([0.5, 1.0, 4.0]), np.array([1.0, 1.0, 2.0])
    assert weighted_quantile(values, weights, 0.5) == 1.0  # cumulative 1, 2, 4: half is 2
    assert weighted_quantile(values, weights, 0.75) == 4.0
    summary = summarise_optima(values, weights)
    assert summary["median"] == 1.0 and summary["regions"] == 3 and summary["pixels"] == 4
    assert summary["share_below"] == pytest.approx(0.25) and summary["share_above"] == pytest.approx(0.5)
    assert summary["share_at_high_end"] == pytest.approx(0.5)  # 4.0 is the grid's end
    assert summarise_optima(np.zeros(0), np.zeros(0))["median"] is None


def test_scale_grid_spans_a_quarter_to_four_log_spaced():
    grid = scale_grid()
    assert grid[0] == pytest.approx(0.25) and grid[-1] == pytest.approx(4.0)
    assert np.allclose(np.diff(np.log(grid)), np.log(grid[1] / grid[0]))
    assert 1.0 in np.round(grid, 12)
    with pytest.raises(ValueError):
        scale_grid(1.5, 4.0)


def test_frame_regions_split_moving_pixels_by_instance_and_keep_the_background_whole():
    motion = torch.tensor([[0, 0, 2], [0, 1, 2], [1, 1, 0]])
    instance = torch.tensor([[0, 5, 7], [3, 9, 7], [9, 9, 0]])
    depth = torch.tensor([[0.0, 5, 5], [5, 5, 5], [5, 5, 5]])  # (0, 0) is sky
    regions, labels = frame_regions(motion, instance, depth)
    assert regions[0, 0] == -1  # no surface
    assert (regions[motion == 0][1:] == 0).all() and labels[0] == 0
    moving = regions[motion > 0]
    assert len(set(moving.tolist())) == 2 and sorted(labels[1:]) == [1, 2]
    assert regions[1, 1] == regions[2, 0] == regions[2, 1]
