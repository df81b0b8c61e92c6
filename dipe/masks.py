"""The masks of the DiPE objective (paper Eqs. 3, 6-9) and Monodepth2's identity automasking.

Every mask is a boolean tensor computed from detached inputs: no gradient flows through a mask,
neither through the pixels it selects nor through the statistics (μ, σ) it is built from.
Shapes: ``errors`` (B,S,H,W) is one photometric error map ``P_s`` per source view s.

- :func:`principled_mask` (Eq. 6), as the authors' code builds it: the normalised sampling
  coordinates satisfy ``|x| <= 1`` and ``|y| <= 1`` (the reprojected point lies between the
  border pixels' centres), up to a float32 rounding tolerance of ``BOX_TOLERANCE`` (1e-5, 1/300 of
  a pixel at 640 columns: a border row that does not move must not drop out on a rounding error
  of 1e-7, which the authors' float arithmetic decides one way or the other). No depth test, as
  in the authors' mask: :func:`dipe.geometry.project` clamps the depth at 1e-7, so a point behind
  the source camera lands far outside the box.
- :func:`auto_mask` (Eq. 7, the paper's form, per source): ``P_s < PE(I_t, I_s)``, strict.
- :func:`min_reprojection_mask` (Eq. 8): ``P_s <= min_s' P_s' + 1e-7`` (the authors' offset);
  ties keep every tied source.
- :func:`outlier_mask` (Eqs. 1-3): ``μ - lσ < P_s < μ + uσ``, strict, with μ and σ the mean and
  the standard deviation (torch's unbiased default, divided by n - 1, as the authors' code) of the
  errors of **all source maps of a sample together**.
- :func:`resized_mask`: a mask given at another size (the ``oracle`` mask of the synthetic world's
  truth, :func:`dipe.data.truth.oracle_keep`) at the errors' size, by nearest neighbour.
- :func:`identity_automask` (Monodepth2): the identity errors ``PE(I_t, I_s)`` plus a 1e-5
  Gaussian tie-breaker join the per-pixel minimum; source s counts where ``P_s`` is below the
  smallest (noisy) identity error, i.e. where a reprojection wins.

Pure tensor functions; depends on nothing of the project.
"""

from __future__ import annotations

from typing import NamedTuple, Optional

import torch

__all__ = [
    "BOX_TOLERANCE",
    "MIN_REPROJECTION_OFFSET",
    "principled_mask",
    "auto_mask",
    "min_reprojection_mask",
    "OutlierMask",
    "outlier_mask",
    "IdentityAutomask",
    "identity_automask",
    "resized_mask",
]


BOX_TOLERANCE = 1e-5
"""Float32 rounding tolerance of the image box ``|x|, |y| <= 1`` (normalised coordinates)."""

MIN_REPROJECTION_OFFSET = 1e-7
"""Added to the per-pixel minimum before the ``<=`` test of Eq. 8 (the authors' code)."""


def _check_errors(errors: torch.Tensor, name: str = "errors") -> None:
    if errors.dim() != 4:
        raise ValueError(f"{name} has shape {tuple(errors.shape)}: expected (B,S,H,W)")


@torch.no_grad()
def principled_mask(coords: torch.Tensor) -> torch.Tensor:
    """Normalised sampling coordinates (B,H,W,2) (``x = 2u/(W_s-1) - 1``, as
    :func:`dipe.geometry.project` makes them) -> (B,1,H,W) bool: ``|x| <= 1`` and ``|y| <= 1``
    (each up to ``BOX_TOLERANCE``)."""
    if coords.dim() != 4 or coords.shape[-1] != 2:
        raise ValueError(f"coords has shape {tuple(coords.shape)}: expected (B,H,W,2)")
    limit = 1.0 + BOX_TOLERANCE
    return (coords.detach().abs() <= limit).all(dim=-1).unsqueeze(1)


@torch.no_grad()
def auto_mask(errors: torch.Tensor, identity_errors: torch.Tensor) -> torch.Tensor:
    """Eq. 7: ``errors < identity_errors`` element-wise, (B,S,H,W) x2 -> (B,S,H,W) bool.

    ``identity_errors[:, s]`` is ``PE(I_t, I_s)``, the error of the unwarped source."""
    _check_errors(errors)
    if identity_errors.shape != errors.shape:
        raise ValueError(f"identity_errors {tuple(identity_errors.shape)} and errors "
                         f"{tuple(errors.shape)} must have the same shape")
    return errors.detach() < identity_errors.detach()


@torch.no_grad()
def min_reprojection_mask(errors: torch.Tensor) -> torch.Tensor:
    """Eq. 8: ``P_s <= min_s' P_s' + 1e-7`` over the source dimension, (B,S,H,W) -> (B,S,H,W)
    bool (the authors' offset; every source within it of the minimum is kept, ties included)."""
    _check_errors(errors)
    errors = errors.detach()
    return errors <= errors.min(dim=1, keepdim=True).values + MIN_REPROJECTION_OFFSET


class OutlierMask(NamedTuple):
    """``mask`` (B,S,H,W) bool and the per-sample statistics ``mu``, ``sigma`` (B,)."""

    mask: torch.Tensor
    mu: torch.Tensor
    sigma: torch.Tensor
    lower: float
    upper: float

    @property
    def bounds(self) -> torch.Tensor:
        """(B,2): the bounds ``(μ - lσ, μ + uσ)`` of each sample."""
        return torch.stack([self.mu - self.lower * self.sigma, self.mu + self.upper * self.sigma], 1)


@torch.no_grad()
def outlier_mask(errors: torch.Tensor, lower: float = 1.0, upper: float = 0.5) -> OutlierMask:
    """Eqs. 1-3: ``μ - lower·σ < P_s < μ + upper·σ`` with ``μ``, ``σ`` over all pixels of all
    source maps of each sample (torch's unbiased standard deviation, divided by n - 1).

    (B,S,H,W) -> :class:`OutlierMask` (unpacks as ``mask, mu, sigma, lower, upper``).
    """
    _check_errors(errors)
    if lower < 0 or upper < 0:
        raise ValueError(f"outlier bounds lower = {lower}, upper = {upper}: must be >= 0")
    errors = errors.detach()
    flat = errors.reshape(errors.shape[0], -1)
    mu = flat.mean(dim=1)
    sigma = flat.std(dim=1)
    lo = (mu - lower * sigma).view(-1, 1, 1, 1)
    hi = (mu + upper * sigma).view(-1, 1, 1, 1)
    return OutlierMask(mask=(errors > lo) & (errors < hi), mu=mu, sigma=sigma,
                       lower=float(lower), upper=float(upper))


class IdentityAutomask(NamedTuple):
    """Monodepth2's automasking. ``mask`` (B,S,H,W): ``P_s`` is below every noisy identity error;
    ``identity_wins`` (B,1,H,W): no reprojection beats the smallest noisy identity error (ties go
    to the identity, as the identity maps come first in Monodepth2's stack); ``identity_min``
    (B,1,H,W): that smallest noisy identity error (the value the per-pixel minimum takes there)."""

    mask: torch.Tensor
    identity_wins: torch.Tensor
    identity_min: torch.Tensor


@torch.no_grad()
def identity_automask(errors: torch.Tensor, identity_errors: torch.Tensor, noise: float = 1e-5,
                      generator: Optional[torch.Generator] = None) -> IdentityAutomask:
    """Monodepth2's automasking: identity errors (B,S',H,W) plus ``noise``·N(0,1) join the
    reprojection errors (B,S,H,W) in the per-pixel minimum -> :class:`IdentityAutomask`."""
    _check_errors(errors)
    _check_errors(identity_errors, "identity_errors")
    errors = errors.detach()
    identity = identity_errors.detach()
    if noise:
        identity = identity + noise * torch.randn(identity.shape, generator=generator,
                                                  dtype=identity.dtype, device=identity.device)
    identity_min = identity.min(dim=1, keepdim=True).values
    mask = errors < identity_min
    identity_wins = ~mask.any(dim=1, keepdim=True)
    return IdentityAutomask(mask=mask, identity_wins=identity_wins, identity_min=identity_min)


@torch.no_grad()
def resized_mask(mask: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """A (B,S,H,W) bool mask at (h,w) = ``size`` by nearest neighbour (the same tensor when the
    size matches)."""
    if mask.dim() != 4:
        raise ValueError(f"mask has shape {tuple(mask.shape)}: expected (B,S,H,W)")
    if tuple(mask.shape[-2:]) == tuple(size):
        return mask.bool()
    return torch.nn.functional.interpolate(mask.float(), size=tuple(size), mode="nearest") > 0.5
