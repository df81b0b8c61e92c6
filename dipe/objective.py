"""The DiPE training objective (paper Eq. 10) and the supervised ordinal reference.

:class:`DiPEObjective` is configured from a ``MethodConfig`` (``dipe.config``) and serves every
self-supervised row of the tables: Baselines I/II, DiPE and its ablations (masks, multi-scale
schemes), the Monodepth2-style objective (``identity_automask``) and stereo training (the source
``"s"`` with the known target->partner transform: the same warping, the same objective).

Per scale ``r`` (``R = num_scales``) and source ``s``, with ``P_s`` the photometric error map
(:func:`dipe.photometric.photometric_error`) of the warped source against the target and ``M_s``
the AND of the configured masks:

``L = (1/R) Σ_r [ η w_r Lp_r + λ e^r Ls_r ]``

- ``w_r``: 1 for the ``standard`` and ``full_resolution`` schemes, ``f^r`` for ``weighted``.
- ``Lp_r``, normalised as ``method.photometric_normalisation`` says:

  - ``per_source`` (default; the authors' ``compute_losses``): each source map is normalised over
    the whole batch and the sources are **summed**,
    ``Lp_r = Σ_s Σ_{b,p} M_s P_s / (Σ_{b,p} M_s + 1e-7)``; with no mask configured (Baseline I)
    the plain means, ``Lp_r = Σ_s mean_{b,p} P_s``. A source map with no kept pixel adds 0.
  - ``per_sample_pooled``: one count over all source maps of a sample,
    ``Lp_r(b) = Σ_s Σ_p M_s P_s / max(1, Σ_s Σ_p M_s)``, then the mean over the batch (with no
    mask: the mean over sources). Not the authors'; kept as an alternative reading of Eq. 10.
- With ``identity_automask`` (Monodepth2's loss, with ``min_reprojection`` and no other mask) the
  term is Monodepth2's: the mean over batch and pixels of the per-pixel minimum over the identity
  errors ``PE(I_t, I_s)`` (plus a 1e-5 Gaussian tie-breaker) and the reprojection errors, whatever
  the normalisation key says.
- ``Ls_r``: edge-aware smoothness (Eq. 14) on the scale's own disparity (the sigmoid output)
  divided by its per-sample mean (+1e-7), against the target image at the same scale; ``e = 0.5``
  gives the authors' ``/ 2^r``.

Multi-scale schemes: ``standard`` and ``weighted`` warp at each scale's resolution with that
level's intrinsics and image-pyramid level; ``full_resolution`` upsamples each scale's disparity
bilinearly (``align_corners=False``) to scale 0 and warps and compares there.

Masks (``method.masks``, AND-ed; all detached): see :mod:`dipe.masks`. The outlier statistics
μ, σ are computed per scale from that scale's error maps (all sources of a sample together).
``outlier_enabled=False`` leaves the outlier mask out (the trainer's warm-up); its statistics and
the fraction it would keep are still reported.

The steps of one scale are pure functions: :func:`warp_sources` (all sources at once, stacked into
the batch dimension), :func:`identity_errors`, :func:`combine_masks` and the photometric terms
:func:`per_source_term`, :func:`pooled_term`, :func:`identity_automask_term`.

This module depends on ``dipe.geometry``, ``dipe.photometric``, ``dipe.masks`` and ``dipe.config``'s
constants only (the config is read by attribute).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Hashable, Mapping, NamedTuple, Optional, Sequence

import torch
import torch.nn.functional as F

from dipe import geometry, masks
from dipe.config import PHOTOMETRIC_NORMALISATIONS, check_masks
from dipe.photometric import TargetStatistics, photometric_error, target_statistics

if TYPE_CHECKING:  # only for type hints; the objective reads the config by attribute
    from dipe.config import MethodConfig

__all__ = [
    "IDENTITY_NOISE",
    "MASK_COUNT_EPS",
    "ObjectiveOutput",
    "DiPEObjective",
    "OrdinalObjective",
    "smoothness_loss",
    "scale_weights",
    "Warped",
    "warp_sources",
    "identity_errors",
    "MaskResult",
    "combine_masks",
    "per_source_term",
    "pooled_term",
    "identity_automask_term",
]

IDENTITY_NOISE = 1e-5
"""Standard deviation of Monodepth2's random tie-breaker added to the identity errors."""

MASK_COUNT_EPS = 1e-7
"""Added to each source map's kept-pixel count (the authors' normalisation)."""

_SCHEMES = ("standard", "full_resolution", "weighted")


@dataclass
class ObjectiveOutput:
    """What an objective returns.

    ``loss``: scalar with gradient. ``terms``: name -> detached scalar tensor (``photometric/r``,
    ``smoothness/r`` unweighted per scale; ``photometric``, ``smoothness`` the weighted
    scale-averaged totals; ``loss``). ``mask_fraction``: mask name -> detached scalar tensor, the
    fraction of scale-0 source-map pixels the mask keeps, plus ``"final"`` (what the loss used).
    ``errors``: (B,S,H,W) scale-0 photometric error maps, detached, sources in ``source_ids``
    order. ``bounds`` (B,2), ``mu``, ``sigma`` (B,): scale-0 outlier statistics (None for the
    ordinal objective).
    """

    loss: torch.Tensor
    terms: dict[str, torch.Tensor]
    mask_fraction: dict[str, torch.Tensor]
    errors: torch.Tensor
    bounds: Optional[torch.Tensor] = None
    mu: Optional[torch.Tensor] = None
    sigma: Optional[torch.Tensor] = None
    source_ids: list = field(default_factory=list)


def scale_weights(scheme: str, num_scales: int, scale_factor: float) -> list[float]:
    """Photometric weights ``w_r``: ``f^r`` for ``weighted``, 1 otherwise (Eq. 5)."""
    if scheme not in _SCHEMES:
        raise ValueError(f"multiscale = {scheme!r}: expected one of {', '.join(_SCHEMES)}")
    if scheme == "weighted":
        return [scale_factor ** r for r in range(num_scales)]
    return [1.0] * num_scales


def smoothness_loss(disp: torch.Tensor, image: torch.Tensor) -> torch.Tensor:
    """Edge-aware smoothness (Eq. 14): disparity (B,1,H,W), image (B,3,H,W) -> scalar.

    ``mean(|∂x d*| exp(-|∂x I|)) + mean(|∂y d*| exp(-|∂y I|))`` with ``d* = d / (mean(d) + 1e-7)``
    per sample and the image gradients averaged over colour channels (the authors' form)."""
    if disp.shape[-2:] != image.shape[-2:]:
        raise ValueError(f"smoothness: disparity {tuple(disp.shape)} and image "
                         f"{tuple(image.shape)} differ in size")
    d = disp / (disp.mean(dim=(2, 3), keepdim=True) + 1e-7)
    grad_dx = (d[..., :, :-1] - d[..., :, 1:]).abs()
    grad_dy = (d[..., :-1, :] - d[..., 1:, :]).abs()
    grad_ix = (image[..., :, :-1] - image[..., :, 1:]).abs().mean(1, keepdim=True)
    grad_iy = (image[..., :-1, :] - image[..., 1:, :]).abs().mean(1, keepdim=True)
    return (grad_dx * torch.exp(-grad_ix)).mean() + (grad_dy * torch.exp(-grad_iy)).mean()


def _fraction(mask: torch.Tensor) -> torch.Tensor:
    return mask.float().mean().detach()


# ------------------------------------------------------------------------------------------
# the steps of one scale, as pure functions
# ------------------------------------------------------------------------------------------
class Warped(NamedTuple):
    """``errors`` (B,S,h,w): ``P_s`` of every warped source against the target; ``grid``
    (B,S,h,w,2): the normalised sampling coordinates in each source."""

    errors: torch.Tensor
    grid: torch.Tensor


def warp_sources(target: torch.Tensor, sources: torch.Tensor, disparity: torch.Tensor,
                 transforms: torch.Tensor, K: torch.Tensor, min_depth: float, max_depth: float,
                 alpha: float, stats: Optional[TargetStatistics] = None) -> Warped:
    """Warp every source into the target and compare: one backprojection, one projection, one
    sampling and one photometric error for all sources (stacked into the batch dimension).

    ``target`` (B,3,h,w), ``sources`` (B,S,3,h,w), ``disparity`` (B,1,h,w) sigmoid output at the
    target's size, ``transforms`` (B,S,4,4) ``T_{t->s}``, ``K`` (B,4,4) pixel intrinsics of this
    level; ``stats``: the target's SSIM statistics (:func:`dipe.photometric.target_statistics`),
    computed here when not given -> :class:`Warped`.
    """
    batch, num_sources, channels, height, width = sources.shape
    if disparity.shape[-2:] != (height, width) or target.shape[-2:] != (height, width):
        raise ValueError(f"disparity {tuple(disparity.shape)}, target {tuple(target.shape)} and "
                         f"sources {tuple(sources.shape)} differ in size")
    _, depth = geometry.disp_to_depth(disparity, min_depth, max_depth)
    points = geometry.backproject(depth, torch.linalg.inv(K))  # (B,4,N)
    # sources move to the front of the batch dimension: index s*B + b
    stacked_points = points.repeat(num_sources, 1, 1)
    stacked_T = transforms.transpose(0, 1).reshape(num_sources * batch, 4, 4)
    stacked_K = K.repeat(num_sources, 1, 1)
    proj = geometry.project(stacked_points, stacked_K, stacked_T, height, width)
    stacked_sources = sources.transpose(0, 1).reshape(num_sources * batch, channels, height, width)
    warped = geometry.sample(stacked_sources, proj.grid)
    if stats is None:
        stats = target_statistics(target)
    errors = photometric_error(warped, target.repeat(num_sources, 1, 1, 1), alpha,
                               stats.repeat(num_sources))
    errors = errors.reshape(num_sources, batch, height, width).transpose(0, 1)
    grid = proj.grid.reshape(num_sources, batch, height, width, 2).transpose(0, 1)
    return Warped(errors=errors, grid=grid)


@torch.no_grad()
def identity_errors(target: torch.Tensor, sources: torch.Tensor, alpha: float,
                    stats: Optional[TargetStatistics] = None) -> torch.Tensor:
    """``PE(I_s, I_t)`` of the unwarped sources: target (B,3,h,w), sources (B,S,3,h,w) ->
    (B,S,h,w), detached (they do not depend on the networks); ``stats`` as for
    :func:`warp_sources`."""
    batch, num_sources, channels, height, width = sources.shape
    stacked = sources.transpose(0, 1).reshape(num_sources * batch, channels, height, width)
    if stats is None:
        stats = target_statistics(target)
    errors = photometric_error(stacked, target.repeat(num_sources, 1, 1, 1), alpha,
                               stats.repeat(num_sources))
    return errors.reshape(num_sources, batch, height, width).transpose(0, 1)


class MaskResult(NamedTuple):
    """``keep`` (B,S,h,w) bool: the AND of the masks in use; ``fractions``: mask name -> the
    fraction of pixels it keeps (plus ``"final"``); ``outlier``: the outlier mask and its
    statistics (None when neither configured nor asked for); ``identity_min`` (B,1,h,w): the
    smallest noisy identity error (``identity_automask`` only, else None)."""

    keep: torch.Tensor
    fractions: dict[str, torch.Tensor]
    outlier: Optional[masks.OutlierMask]
    identity_min: Optional[torch.Tensor]


@torch.no_grad()
def combine_masks(errors: torch.Tensor, grid: torch.Tensor, identity: Optional[torch.Tensor],
                  names: Sequence[str], outlier_lower: float, outlier_upper: float,
                  outlier_enabled: bool, outlier_stats: bool,
                  generator: Optional[torch.Generator] = None,
                  oracle_keep: Optional[torch.Tensor] = None) -> MaskResult:
    """The masks ``names`` (a subset of ``config.MASK_NAMES``) on errors (B,S,h,w) with grid
    (B,S,h,w,2) and identity errors (B,S,h,w) (needed by ``auto`` and ``identity_automask``).
    ``outlier_enabled=False`` leaves the outlier mask out of ``keep``; ``outlier_stats`` computes
    the outlier statistics even when ``outlier`` is not among ``names`` (for the report).
    ``oracle_keep`` (B,S,H,W) bool at any size (needed by ``oracle``): the truth's pixels that are
    neither moving nor hidden in the source, resized to (h,w) by nearest neighbour."""
    batch, num_sources = errors.shape[:2]
    keep = torch.ones_like(errors, dtype=torch.bool)
    fractions: dict[str, torch.Tensor] = {}
    identity_min = None
    for name in names:
        if name == "principled":
            m = masks.principled_mask(grid.reshape(batch * num_sources, *grid.shape[2:]))
            m = m.reshape(batch, num_sources, *errors.shape[2:])
        elif name == "auto":
            m = masks.auto_mask(errors, identity)
        elif name == "min_reprojection":
            m = masks.min_reprojection_mask(errors)
        elif name == "identity_automask":
            automask = masks.identity_automask(errors, identity, IDENTITY_NOISE, generator)
            m, identity_min = automask.mask, automask.identity_min
        elif name == "oracle":
            if oracle_keep is None:
                raise ValueError("the oracle mask needs the batch's 'oracle_keep' (the synthetic "
                                 "world's truth: dipe.data.truth.oracle_keep)")
            m = masks.resized_mask(oracle_keep, errors.shape[-2:])
            if m.shape != errors.shape:
                raise ValueError(f"oracle_keep {tuple(oracle_keep.shape)} does not match the "
                                 f"errors {tuple(errors.shape)} (B,S,h,w)")
        else:  # outlier: applied below so that its statistics are always available
            continue
        fractions[name] = _fraction(m)
        keep = keep & m
    outlier = None
    if "outlier" in names or outlier_stats:
        outlier = masks.outlier_mask(errors, outlier_lower, outlier_upper)
        if "outlier" in names:
            fractions["outlier"] = _fraction(outlier.mask)
            if outlier_enabled:
                keep = keep & outlier.mask
    fractions["final"] = _fraction(keep)
    return MaskResult(keep=keep, fractions=fractions, outlier=outlier, identity_min=identity_min)


def per_source_term(errors: torch.Tensor, keep: Optional[torch.Tensor]) -> torch.Tensor:
    """The authors' normalisation: ``Σ_s Σ_{b,p} M_s P_s / (Σ_{b,p} M_s + 1e-7)`` with errors and
    keep (B,S,h,w); ``keep=None`` (no mask configured): ``Σ_s mean_{b,p} P_s``. -> scalar."""
    if keep is None:
        return errors.mean(dim=(0, 2, 3)).sum()
    keep_f = keep.to(errors.dtype)
    numerator = (keep_f * errors).sum(dim=(0, 2, 3))
    return (numerator / (keep_f.sum(dim=(0, 2, 3)) + MASK_COUNT_EPS)).sum()


def pooled_term(errors: torch.Tensor, keep: Optional[torch.Tensor]) -> torch.Tensor:
    """The ``per_sample_pooled`` normalisation: ``mean_b [Σ_s Σ_p M_s P_s / max(1, Σ_s Σ_p M_s)]``
    with errors and keep (B,S,h,w) (``keep=None``: every pixel kept). -> scalar."""
    if keep is None:
        return errors.mean()
    keep_f = keep.to(errors.dtype)
    numerator = (keep_f * errors).sum(dim=(1, 2, 3))
    return (numerator / keep_f.sum(dim=(1, 2, 3)).clamp(min=1.0)).mean()


def identity_automask_term(errors: torch.Tensor, identity_min: torch.Tensor) -> torch.Tensor:
    """Monodepth2's loss: the mean over batch and pixels of the per-pixel minimum of the
    reprojection errors (B,S,h,w) and the smallest noisy identity error (B,1,h,w). -> scalar."""
    return torch.minimum(errors.min(dim=1, keepdim=True).values, identity_min).mean()


class DiPEObjective:
    """The objective of Eq. 10 configured by ``method`` (see the module docstring).

    Call with ``target`` (pyramid: list over scales of (B,3,H/2^r,W/2^r)), ``sources``
    ({id: pyramid}, ids ints or ``"s"``), ``disparities`` (list over scales of sigmoid
    disparities (B,1,H/2^r,W/2^r)), ``transforms`` ({id: (B,4,4) T_{t->s}}), ``K`` (B,4,4) pixel
    intrinsics at scale 0, ``outlier_enabled``. Returns :class:`ObjectiveOutput`.
    """

    def __init__(self, method: "MethodConfig", generator: Optional[torch.Generator] = None):
        self.scheme = method.multiscale
        self.num_scales = int(method.num_scales)
        self.weights = scale_weights(self.scheme, self.num_scales, method.scale_factor)
        self.masks = tuple(method.masks)
        check_masks(self.masks, "method")  # a ConfigError (a ValueError) names the mask
        self.normalisation = str(method.photometric_normalisation)
        if self.normalisation not in PHOTOMETRIC_NORMALISATIONS:
            raise ValueError(f"method.photometric_normalisation = {self.normalisation!r}: expected "
                             f"one of {', '.join(PHOTOMETRIC_NORMALISATIONS)}")
        self.monodepth2 = "identity_automask" in self.masks
        self.alpha = float(method.alpha)
        self.eta = float(method.photometric_weight)
        self.smoothness_weight = float(method.smoothness_weight)
        self.smoothness_factor = float(method.smoothness_scale_factor)
        self.min_depth = float(method.min_depth)
        self.max_depth = float(method.max_depth)
        self.outlier_lower = float(method.outlier_lower)
        self.outlier_upper = float(method.outlier_upper)
        self.generator = generator

    # --------------------------------------------------------------------------------------
    def _check(self, target: Sequence[torch.Tensor], sources: Mapping[Hashable, Sequence[torch.Tensor]],
               disparities: Sequence[torch.Tensor], transforms: Mapping[Hashable, torch.Tensor],
               K: torch.Tensor) -> None:
        need = 1 if self.scheme == "full_resolution" else self.num_scales
        if len(disparities) < self.num_scales:
            raise ValueError(f"{len(disparities)} disparity maps for num_scales = {self.num_scales}")
        if len(target) < self.num_scales:
            raise ValueError(f"target pyramid has {len(target)} levels; num_scales = "
                             f"{self.num_scales} needs that many (smoothness uses every level)")
        if not sources:
            raise ValueError("no source views: the photometric objective needs at least one")
        for sid, pyramid in sources.items():
            if len(pyramid) < need:
                raise ValueError(f"source {sid!r}: pyramid has {len(pyramid)} levels, the "
                                 f"{self.scheme} scheme needs {need}")
            if sid not in transforms:
                raise ValueError(f"source {sid!r} has no transform (transforms has "
                                 f"{sorted(map(str, transforms))})")
        if K.shape[-2:] != (4, 4):
            raise ValueError(f"K has shape {tuple(K.shape)}: expected (B,4,4)")

    def photometric_term(self, errors: torch.Tensor, mask: MaskResult) -> torch.Tensor:
        """``Lp_r`` of one scale from its errors (B,S,h,w) and masks (module docstring)."""
        if self.monodepth2:
            return identity_automask_term(errors, mask.identity_min)
        keep = mask.keep if self.masks else None
        if self.normalisation == "per_source":
            return per_source_term(errors, keep)
        return pooled_term(errors, keep)

    # --------------------------------------------------------------------------------------
    def __call__(self, target: Sequence[torch.Tensor], sources: Mapping[Hashable, Sequence[torch.Tensor]],
                 disparities: Sequence[torch.Tensor], transforms: Mapping[Hashable, torch.Tensor],
                 K: torch.Tensor, outlier_enabled: bool = True,
                 oracle_keep: Optional[torch.Tensor] = None) -> ObjectiveOutput:
        self._check(target, sources, disparities, transforms, K)
        ids = list(sources.keys())
        full_shape = tuple(target[0].shape[-2:])
        stacked_T = torch.stack([transforms[sid] for sid in ids], dim=1)  # (B,S,4,4)
        need_identity = "auto" in self.masks or self.monodepth2
        levels: dict[int, tuple[torch.Tensor, torch.Tensor, Optional[torch.Tensor],
                                TargetStatistics]] = {}
        terms: dict[str, torch.Tensor] = {}
        photometric_total = smoothness_total = None
        out_errors = out_mask = None
        for r in range(self.num_scales):
            level = 0 if self.scheme == "full_resolution" else r
            if level not in levels:  # what a pyramid level's scales share: computed once
                level_sources = torch.stack([sources[sid][level] for sid in ids], dim=1)
                height, width = target[level].shape[-2:]
                K_level = geometry.intrinsics_for_scale(K, full_shape[0], full_shape[1], height, width)
                stats = target_statistics(target[level].detach())
                identity = (identity_errors(target[level], level_sources, self.alpha, stats)
                            if need_identity else None)
                levels[level] = (level_sources, K_level, identity, stats)
            level_sources, K_level, identity, stats = levels[level]
            disp = disparities[r]
            if level != r:
                disp = F.interpolate(disp, size=full_shape, mode="bilinear", align_corners=False)
            if disp.shape[-2:] != target[level].shape[-2:]:
                raise ValueError(f"scale {r}: disparity {tuple(disp.shape)} does not match the "
                                 f"target image {tuple(target[level].shape)} at pyramid level {level}")
            warped = warp_sources(target[level], level_sources, disp, stacked_T, K_level,
                                  self.min_depth, self.max_depth, self.alpha, stats)
            mask = combine_masks(warped.errors, warped.grid, identity, self.masks,
                                 self.outlier_lower, self.outlier_upper, outlier_enabled,
                                 outlier_stats=r == 0, generator=self.generator,
                                 oracle_keep=oracle_keep)
            term = self.photometric_term(warped.errors, mask)
            smooth = smoothness_loss(disparities[r], target[r])
            weighted_term = self.eta * self.weights[r] * term
            weighted_smooth = self.smoothness_weight * self.smoothness_factor ** r * smooth
            photometric_total = weighted_term if r == 0 else photometric_total + weighted_term
            smoothness_total = weighted_smooth if r == 0 else smoothness_total + weighted_smooth
            terms[f"photometric/{r}"] = term.detach()
            terms[f"smoothness/{r}"] = smooth.detach()
            if r == 0:
                out_errors, out_mask = warped.errors.detach(), mask
        photometric_total = photometric_total / self.num_scales
        smoothness_total = smoothness_total / self.num_scales
        loss = photometric_total + smoothness_total
        terms["photometric"] = photometric_total.detach()
        terms["smoothness"] = smoothness_total.detach()
        terms["loss"] = loss.detach()
        outlier = out_mask.outlier
        return ObjectiveOutput(loss=loss, terms=terms, mask_fraction=out_mask.fractions,
                               errors=out_errors, bounds=outlier.bounds, mu=outlier.mu,
                               sigma=outlier.sigma, source_ids=ids)


class OrdinalObjective:
    """DORN-style ordinal regression loss for the depth-supervised reference row.

    ``method.ordinal_bins = K`` binary classifiers "depth > t_k" on the SID thresholds of
    ``[min_depth, max_depth]`` (:func:`dipe.geometry.sid_thresholds`). For a pixel with ground
    truth label ``l`` (thresholds below its depth): ``-Σ_{k<l} log P_k - Σ_{k>=l} log(1 - P_k)``
    with ``P_k`` the softmax probability of "deeper" from the pair of logits of classifier k;
    averaged over pixels with ground truth (``depth_target > 0``). No valid pixel: loss 0 (with a
    graph, no gradient). Ground truth outside the range is clamped into the end intervals.

    Called as ``objective(output, depth_target)`` with ``output`` the ordinal model's dict
    (``"logits"`` (B,2,K,H,W)) and ``depth_target`` (B,1,H,W) metres, 0 = none.
    """

    def __init__(self, method: "MethodConfig"):
        self.bins = int(method.ordinal_bins)
        self.min_depth = float(method.min_depth)
        self.max_depth = float(method.max_depth)

    def __call__(self, output: Mapping[str, torch.Tensor], depth_target: torch.Tensor) -> ObjectiveOutput:
        if "logits" not in output:
            raise ValueError(f"ordinal objective: the model output has keys {sorted(output)}; "
                             "expected 'logits' (an ordinal depth model)")
        logits = output["logits"]
        if logits.dim() != 5 or logits.shape[1] != 2 or logits.shape[2] != self.bins:
            raise ValueError(f"ordinal logits have shape {tuple(logits.shape)}: expected "
                             f"(B,2,{self.bins},H,W) for ordinal_bins = {self.bins}")
        if depth_target.shape != (logits.shape[0], 1, *logits.shape[-2:]):
            raise ValueError(f"depth_target has shape {tuple(depth_target.shape)}: expected "
                             f"{(logits.shape[0], 1, *logits.shape[-2:])}")
        thresholds = geometry.sid_thresholds(self.min_depth, self.max_depth, self.bins,
                                             logits.dtype, logits.device)
        valid = depth_target > 0  # (B,1,H,W)
        label = geometry.depth_to_ordinal_label(depth_target, thresholds)  # (B,1,H,W)
        k = torch.arange(self.bins, device=logits.device).view(1, -1, 1, 1)
        deeper = (k < label).to(logits.dtype)  # (B,K,H,W): 1 where depth > t_k
        log_p = F.log_softmax(logits, dim=1)  # (B,2,K,H,W)
        per_pixel = -(deeper * log_p[:, 1] + (1 - deeper) * log_p[:, 0]).sum(1, keepdim=True)
        valid_f = valid.to(logits.dtype)
        count = valid_f.sum()
        loss = (per_pixel * valid_f).sum() / count.clamp(min=1.0)
        fraction = valid_f.mean().detach()
        return ObjectiveOutput(loss=loss, terms={"ordinal": loss.detach(), "loss": loss.detach()},
                               mask_fraction={"valid": fraction, "final": fraction},
                               errors=(per_pixel * valid_f).detach(), source_ids=[])
