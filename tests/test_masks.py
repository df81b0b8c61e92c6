"""dipe.masks on constructed error stacks: each mask selects exactly the pixels it should."""

from __future__ import annotations

import pytest
import torch

from dipe import masks


def test_principled_mask_is_the_authors_box_without_a_depth_test():
    """|x| <= 1 and |y| <= 1 on the normalised grid (the border pixels' centres), up to the
    1e-5 rounding tolerance; no depth argument (the authors' mask has no depth test)."""
    coords = torch.tensor([[[[0.0, 0.0], [1.0, -1.0], [1.00002, 0.0], [0.5, -1.00002]],
                            [[-1.0, 1.0], [0.3, 0.2], [-0.999, 1.000005], [-1.3, 0.0]]]])  # (1,2,4,2)
    expected = torch.tensor([[[[True, True, False, False], [True, True, True, False]]]])
    assert torch.equal(masks.principled_mask(coords), expected)
    assert masks.BOX_TOLERANCE == 1e-5


def test_auto_mask_is_strict_per_source():
    errors = torch.tensor([[[[0.1, 0.5, 0.3]], [[0.2, 0.2, 0.9]]]])  # (1,2,1,3)
    identity = torch.tensor([[[[0.2, 0.5, 0.1]], [[0.3, 0.1, 1.0]]]])
    expected = torch.tensor([[[[True, False, False]], [[True, False, True]]]])
    assert torch.equal(masks.auto_mask(errors, identity), expected)


def test_min_reprojection_mask_keeps_every_tied_source():
    errors = torch.tensor([[[[0.1, 0.5, 0.3, 0.7]], [[0.2, 0.5, 0.1, 0.7]], [[0.3, 0.6, 0.1, 0.8]]]])
    expected = torch.tensor([[[[True, True, False, True]],
                              [[False, True, True, True]],
                              [[False, False, True, False]]]])
    assert torch.equal(masks.min_reprojection_mask(errors), expected)


def test_min_reprojection_mask_has_the_authors_offset_of_1e7():
    """``P_s <= min + 1e-7``: a source 5e-8 above the minimum is kept, one 1e-6 above is not
    (float64, so that the offsets are exact enough to test)."""
    errors = torch.tensor([[[[0.5, 0.5]], [[0.5 + 5e-8, 0.5 + 1e-6]]]], dtype=torch.float64)
    expected = torch.tensor([[[[True, True]], [[True, False]]]])
    assert torch.equal(masks.min_reprojection_mask(errors), expected)


def _stack(mu: float, scale: float = 1.0) -> torch.Tensor:
    """9 values (three sources of 1x3) with mean mu and unbiased std (divided by n - 1 = 8)
    exactly `scale`: deviations (in units of `scale`) four -1, four +1 and one 0."""
    dev = torch.tensor([-1, -1, -1, 1, 0, 1, 1, -1, 1], dtype=torch.float32)
    # spread over the three sources so that none alone has these statistics
    return (mu + scale * dev).view(1, 3, 1, 3)


def test_outlier_mask_statistics_over_all_sources_and_strict_bounds():
    errors = torch.cat([_stack(2.0), _stack(20.0, 10.0)])  # second sample: 10x the first
    result = masks.outlier_mask(errors, lower=1.0, upper=0.5)
    assert torch.allclose(result.mu, torch.tensor([2.0, 20.0]))
    assert torch.allclose(result.sigma, torch.tensor([1.0, 10.0]))
    assert torch.allclose(result.bounds, torch.tensor([[1.0, 2.5], [10.0, 25.0]]))
    # bounds (1, 2.5): mu - sigma = 1 itself is excluded (strict), only the mean survives
    assert torch.equal(result.mask, errors == errors.view(2, -1).mean(1).view(2, 1, 1, 1))
    # the unbiased σ (the authors' torch default), not the population one (sqrt(8/9))
    assert result.sigma[0].item() != pytest.approx((8 / 9) ** 0.5)
    assert torch.equal(result.mask[0], result.mask[1])
    # the statistics are not per source map: source 0 alone has another mean
    assert errors[0, 0].mean().item() != pytest.approx(2.0)
    # bounds (1, 3): the upper bound mu + sigma = 3 is excluded as well (strict)
    upper = masks.outlier_mask(errors[:1], lower=1.0, upper=1.0).mask
    assert torch.equal(upper, errors[:1] == 2.0)
    # bounds (1.5, 3.5): keeps mu and mu + sigma, not mu - sigma
    wide = masks.outlier_mask(errors[:1], lower=0.5, upper=1.5).mask
    assert torch.equal(wide, (errors[:1] == 2.0) | (errors[:1] == 3.0))
    mask, mu, sigma, lower, upper = result  # unpacks like a tuple
    assert (lower, upper) == (1.0, 0.5)


def test_identity_automask_without_noise_and_tie_breaking_with_noise():
    errors = torch.tensor([[[[0.1, 0.5, 0.3, 0.4]], [[0.2, 0.05, 0.6, 0.4]]]])
    identity = torch.tensor([[[[0.3, 0.2, 0.2, 0.4]], [[0.15, 0.1, 0.25, 0.9]]]])
    result = masks.identity_automask(errors, identity, noise=0.0)
    # smallest identity per pixel: 0.15, 0.1, 0.2, 0.4
    expected = torch.tensor([[[[True, False, False, False]], [[False, True, False, False]]]])
    assert torch.equal(result.mask, expected)
    assert torch.equal(result.identity_wins, torch.tensor([[[[False, False, True, True]]]]))
    assert torch.allclose(result.identity_min, torch.tensor([[[[0.15, 0.1, 0.2, 0.4]]]]))
    # exact ties (a static scene: warped == source) are broken by the 1e-5 noise, both ways
    tied = torch.full((1, 1, 50, 50), 0.3)
    gen = torch.Generator().manual_seed(0)
    broken = masks.identity_automask(tied, tied.clone(), noise=1e-5, generator=gen)
    fraction = broken.mask.float().mean().item()
    assert 0.3 < fraction < 0.7
    assert torch.equal(broken.identity_wins[:, 0], ~broken.mask[:, 0])


def test_masks_carry_no_gradient():
    errors = torch.rand(2, 2, 4, 5, requires_grad=True)
    identity = torch.rand(2, 2, 4, 5, requires_grad=True)
    coords = (torch.rand(2, 4, 5, 2) * 3 - 1.5).requires_grad_()
    outputs = [masks.principled_mask(coords), masks.auto_mask(errors, identity),
               masks.min_reprojection_mask(errors), *masks.outlier_mask(errors)[:3],
               *masks.identity_automask(errors, identity)]
    for out in outputs:
        assert not out.requires_grad and out.grad_fn is None


def test_masks_reject_wrong_shapes():
    with pytest.raises(ValueError, match=r"\(B,S,H,W\)"):
        masks.outlier_mask(torch.rand(3, 4))
    with pytest.raises(ValueError, match="same shape"):
        masks.auto_mask(torch.rand(1, 2, 3, 3), torch.rand(1, 1, 3, 3))
    with pytest.raises(ValueError, match=r"\(B,H,W,2\)"):
        masks.principled_mask(torch.rand(1, 3, 3))
