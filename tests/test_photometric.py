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
