"""The photometric error of the paper (Eq. 12): ``PE(a,b) = α(1 - SSIM(a,b))/2 + (1 - α)|a - b|``.

SSIM is computed on 3x3 windows (a box filter, as Monodepth2 does) with reflection padding of one
pixel, ``C1 = 0.01²``, ``C2 = 0.03²`` (images in [0,1]); its dissimilarity ``(1 - SSIM)/2`` is
clamped to [0,1]. Both terms are averaged over the colour channels, giving one map per image pair.

Pure tensor functions; depends on nothing of the project.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

__all__ = ["SSIM_C1", "SSIM_C2", "ssim", "photometric_error"]

SSIM_C1 = 0.01 ** 2
SSIM_C2 = 0.03 ** 2


def _check_pair(x: torch.Tensor, y: torch.Tensor) -> None:
    if x.shape != y.shape or x.dim() != 4:
        raise ValueError(f"images of shapes {tuple(x.shape)} and {tuple(y.shape)}: expected two "
                         "(B,C,H,W) tensors of the same shape")
    if x.shape[-1] < 2 or x.shape[-2] < 2:
        raise ValueError(f"image of shape {tuple(x.shape)}: reflection padding needs H, W >= 2")


def ssim(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """SSIM dissimilarity map ``(1 - SSIM(x, y)) / 2`` clamped to [0,1]: (B,C,H,W) -> (B,C,H,W).

    Local statistics are means over the 3x3 window around each pixel of the reflection-padded
    images: ``μ`` (mean), ``σ²`` (mean of squares minus squared mean), ``σ_xy``;
    ``SSIM = (2 μx μy + C1)(2 σxy + C2) / ((μx² + μy² + C1)(σx² + σy² + C2))``.
    """
    _check_pair(x, y)
    x_pad = F.pad(x, (1, 1, 1, 1), mode="reflect")
    y_pad = F.pad(y, (1, 1, 1, 1), mode="reflect")
    mu_x = F.avg_pool2d(x_pad, 3, 1)
    mu_y = F.avg_pool2d(y_pad, 3, 1)
    sigma_x = F.avg_pool2d(x_pad * x_pad, 3, 1) - mu_x * mu_x
    sigma_y = F.avg_pool2d(y_pad * y_pad, 3, 1) - mu_y * mu_y
    sigma_xy = F.avg_pool2d(x_pad * y_pad, 3, 1) - mu_x * mu_y
    numerator = (2 * mu_x * mu_y + SSIM_C1) * (2 * sigma_xy + SSIM_C2)
    denominator = (mu_x * mu_x + mu_y * mu_y + SSIM_C1) * (sigma_x + sigma_y + SSIM_C2)
    return torch.clamp((1 - numerator / denominator) / 2, 0, 1)


def photometric_error(pred: torch.Tensor, target: torch.Tensor, alpha: float = 0.85) -> torch.Tensor:
    """``PE = α mean_c[(1 - SSIM)/2] + (1 - α) mean_c |pred - target|``: (B,C,H,W) x2 -> (B,1,H,W)."""
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha = {alpha}: must lie in [0, 1]")
    _check_pair(pred, target)
    l1 = (pred - target).abs().mean(1, keepdim=True)
    if alpha == 0.0:
        return l1
    return alpha * ssim(pred, target).mean(1, keepdim=True) + (1 - alpha) * l1
