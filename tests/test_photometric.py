"""dipe.photometric against hand computations of SSIM and PE."""

from __future__ import annotations

import pytest
import torch

from dipe.photometric import photometric_error, ssim

C1, C2 = 0.01 ** 2, 0.03 ** 2


def ssim_dissimilarity_by_hand(xw: list[float], yw: list[float]) -> float:
    """(1 - SSIM)/2 of two 3x3 windows given as nine numbers, written out from the definition."""
    n = len(xw)
    mx, my = sum(xw) / n, sum(yw) / n
    vx = sum(a * a for a in xw) / n - mx * mx
    vy = sum(b * b for b in yw) / n - my * my
    cxy = sum(a * b for a, b in zip(xw, yw)) / n - mx * my
    s = (2 * mx * my + C1) * (2 * cxy + C2) / ((mx * mx + my * my + C1) * (vx + vy + C2))
    return min(max((1 - s) / 2, 0.0), 1.0)


def test_ssim_of_identical_images_is_zero_everywhere():
    torch.manual_seed(0)
    x = torch.rand(2, 3, 7, 9)
    assert torch.all(ssim(x, x).abs() < 1e-6)
    assert torch.all(photometric_error(x, x).abs() < 1e-6)


def test_ssim_hand_computed_3x3_case_including_reflection_padding():
    x = [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6], [0.7, 0.8, 0.9]]
    y = [[0.9, 0.1, 0.4], [0.2, 0.6, 0.3], [0.5, 0.7, 0.0]]
    out = ssim(torch.tensor([[x]]), torch.tensor([[y]]))[0, 0]
    # centre: the window is the whole image
    centre = ssim_dissimilarity_by_hand(sum(x, []), sum(y, []))
    assert out[1, 1].item() == pytest.approx(centre, abs=1e-6)
    # corner (0,0): reflection padding mirrors row/column 1 -> rows (1,0,1), columns (1,0,1)
    idx = (1, 0, 1)
    xw = [x[i][j] for i in idx for j in idx]
    yw = [y[i][j] for i in idx for j in idx]
    assert out[0, 0].item() == pytest.approx(ssim_dissimilarity_by_hand(xw, yw), abs=1e-6)
    # edge (0,1): rows (1,0,1), columns (0,1,2)
    xw = [x[i][j] for i in idx for j in (0, 1, 2)]
    yw = [y[i][j] for i in idx for j in (0, 1, 2)]
    assert out[0, 1].item() == pytest.approx(ssim_dissimilarity_by_hand(xw, yw), abs=1e-6)
    # the centre as a literal number, worked on paper: mx = 0.5, my = 0.411111, vx = 0.066667,
    # vy = 0.076543, cxy = 1.70/9 - 0.205556 = -0.016667 -> SSIM = (0.411211)(-0.032433) /
    # ((0.419112)(0.144110)) = -0.22082, (1 - SSIM)/2 = 0.61041
    assert out[1, 1].item() == pytest.approx(0.61041, abs=1e-4)


def test_ssim_output_lies_in_unit_interval():
    torch.manual_seed(1)
    x = torch.rand(1, 3, 6, 6)
    out = ssim(x, 1 - x)  # anti-correlated: SSIM close to -1
    assert out.min() >= 0 and out.max() <= 1
    assert out.max() > 0.9


def test_photometric_error_on_constant_images_matches_hand_computation():
    """Constant images: σ = 0, so SSIM = (2ab + C1)/(a² + b² + C1) per channel; PE averages
    α(1 - SSIM)/2 + (1 - α)|a - b| over the three channels."""
    a = torch.tensor([0.2, 0.5, 0.9], dtype=torch.float64)  # float64: no cancellation in σ²
    b = torch.tensor([0.6, 0.5, 0.1], dtype=torch.float64)
    x = a.view(1, 3, 1, 1).expand(1, 3, 4, 5).contiguous()
    y = b.view(1, 3, 1, 1).expand(1, 3, 4, 5).contiguous()
    alpha = 0.85
    dissim = [(1 - (2 * p * q + C1) / (p * p + q * q + C1)) / 2 for p, q in zip(a.tolist(), b.tolist())]
    l1 = [abs(p - q) for p, q in zip(a.tolist(), b.tolist())]
    expected = alpha * sum(dissim) / 3 + (1 - alpha) * sum(l1) / 3
    pe = photometric_error(x, y, alpha)
    assert pe.shape == (1, 1, 4, 5)
    assert torch.allclose(pe, torch.full_like(pe, expected), atol=1e-12)
    # alpha = 0: pure L1; alpha = 1: pure SSIM term
    assert torch.allclose(photometric_error(x, y, 0.0), torch.full_like(pe, sum(l1) / 3), atol=1e-12)
    assert torch.allclose(photometric_error(x, y, 1.0), torch.full_like(pe, sum(dissim) / 3), atol=1e-12)


def test_photometric_error_rejects_bad_input():
    with pytest.raises(ValueError, match="same shape"):
        photometric_error(torch.rand(1, 3, 4, 4), torch.rand(1, 3, 4, 5))
    with pytest.raises(ValueError, match="alpha"):
        photometric_error(torch.rand(1, 3, 4, 4), torch.rand(1, 3, 4, 4), alpha=1.5)


def _reference_ssim(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """The un-optimised form: five avg_pool2d calls on the reflection-padded pair."""
    import torch.nn.functional as F

    xp, yp = F.pad(x, (1, 1, 1, 1), mode="reflect"), F.pad(y, (1, 1, 1, 1), mode="reflect")
    mx, my = F.avg_pool2d(xp, 3, 1), F.avg_pool2d(yp, 3, 1)
    vx = F.avg_pool2d(xp * xp, 3, 1) - mx * mx
    vy = F.avg_pool2d(yp * yp, 3, 1) - my * my
    cxy = F.avg_pool2d(xp * yp, 3, 1) - mx * my
    s = (2 * mx * my + C1) * (2 * cxy + C2) / ((mx * mx + my * my + C1) * (vx + vy + C2))
    return torch.clamp((1 - s) / 2, 0, 1)


def test_box_mean_and_shared_target_statistics_equal_the_unoptimised_form():
    """The separable box mean (and its hand-written backward) and the shared target statistics
    change nothing beyond float rounding: values and gradients against avg_pool2d."""
    import torch.nn.functional as F

    from dipe.photometric import box_mean3, target_statistics

    torch.manual_seed(3)
    a = torch.rand(2, 3, 9, 11, dtype=torch.float64, requires_grad=True)
    g = torch.rand(2, 3, 7, 9, dtype=torch.float64)
    fast = box_mean3(a)
    assert torch.allclose(fast, F.avg_pool2d(a, 3, 1), rtol=1e-12, atol=1e-14)
    (grad_fast,) = torch.autograd.grad((fast * g).sum(), a)
    (grad_ref,) = torch.autograd.grad((F.avg_pool2d(a, 3, 1) * g).sum(), a)
    assert torch.allclose(grad_fast, grad_ref, rtol=1e-12, atol=1e-14)
    assert torch.autograd.gradcheck(box_mean3, (a[:1, :1, :5, :6].detach().requires_grad_(),))
    x = torch.rand(4, 3, 16, 20, dtype=torch.float64, requires_grad=True)
    y = torch.rand(4, 3, 16, 20, dtype=torch.float64)
    ref = _reference_ssim(x, y)
    (gr,) = torch.autograd.grad(ref.sum(), x)
    for out in (ssim(x, y), ssim(x, y, target_statistics(y))):
        assert torch.allclose(out, ref, rtol=1e-10, atol=1e-12)
        (gx,) = torch.autograd.grad(out.sum(), x)
        assert torch.allclose(gx, gr, rtol=1e-8, atol=1e-10)
    x, y = x.detach().float().requires_grad_(), y.float()  # float32: equal up to rounding
    ref = _reference_ssim(x, y)
    pe_ref = 0.85 * ref.mean(1, keepdim=True) + 0.15 * (x - y).abs().mean(1, keepdim=True)
    pe = photometric_error(x, y, 0.85, target_statistics(y))
    assert (pe.sum() - pe_ref.sum()).abs() / pe_ref.sum() < 1e-6
