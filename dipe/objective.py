"""The DiPE training objective (paper Eq. 10) and the supervised ordinal reference.

:class:`DiPEObjective` is configured from a ``MethodConfig`` (``dipe.config``) and serves every
self-supervised row of the tables: Baselines I/II, DiPE and its ablations (masks, multi-scale
schemes), the Monodepth2-style objective (``identity_automask``) and stereo training (the source
``"s"`` with the known target->partner transform: the same warping, the same objective).

Per scale ``r`` (``R = num_scales``) and source ``s``, with ``P_s`` the photometric error map
(:func:`dipe.photometric.photometric_error`) of the warped source against the target:

``L = (1/R) Σ_r [ η w_r Lp_r + λ e^r Ls_r ]``

- ``w_r``: 1 for the ``standard`` and ``full_resolution`` schemes, ``f^r`` for ``weighted``.
- ``Lp_r`` (the masked photometric term). **Normalisation** -- Eq. 10 writes
  ``Σ_s Σ(M_s P_s)/#(M_s = 1)``; we read the count as one count over all source maps of a sample:
  ``Lp_r(b) = Σ_s Σ_p M_s P_s / Σ_s Σ_p M_s``, then the mean over the batch. This is the mean of
  the per-pixel minimum when only minimum reprojection is on (Monodepth2's loss, on which the
  authors built), the mean over sources when no mask is on (so η means the same for 2 and 4
  sources), and every kept pixel of a sample weighs the same. (Summing per-source masked means
  instead would double η for two sources and over-weight a source that keeps few pixels.)
- With ``identity_automask`` (Monodepth2), the per-pixel minimum runs over the reprojection
  errors and the noisy identity errors together, and the term is its mean: pixels where an
  identity error wins add that (constant, gradient-free) value to the numerator and count in the
  denominator, exactly as Monodepth2 averages its per-pixel minimum over all pixels.
- **All-masked samples**: a sample with no kept pixel at a scale contributes 0 to ``Lp_r`` (the
  count is clamped to 1), so the loss stays finite and that sample sends no photometric gradient.
  The batch mean still divides by B.
- ``Ls_r``: edge-aware smoothness (Eq. 14) on the scale's own disparity (the sigmoid output)
  divided by its per-sample mean, against the target image at the same scale.

Multi-scale schemes: ``standard`` and ``weighted`` warp at each scale's resolution with that
level's intrinsics and image-pyramid level; ``full_resolution`` upsamples each scale's disparity
bilinearly (``align_corners=False``) to scale 0 and warps and compares there.

Masks (``method.masks``, AND-ed; all detached): see :mod:`dipe.masks`. The outlier statistics
μ, σ are computed per scale from that scale's error maps (all sources of a sample together).
``outlier_enabled=False`` leaves the outlier mask out (the trainer's warm-up); its statistics and
the fraction it would keep are still reported.

This module depends on ``dipe.geometry``, ``dipe.photometric`` and ``dipe.masks`` only (the
config is read by attribute).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Hashable, Mapping, Optional, Sequence

import torch
import torch.nn.functional as F

from dipe import geometry, masks
from dipe.photometric import photometric_error

if TYPE_CHECKING:  # only for type hints; the objective reads the config by attribute
    from dipe.config import MethodConfig

__all__ = [
    "IDENTITY_NOISE",
    "ObjectiveOutput",
    "DiPEObjective",
    "OrdinalObjective",
    "smoothness_loss",
    "scale_weights",
]

IDENTITY_NOISE = 1e-5
"""Standard deviation of Monodepth2's random tie-breaker added to the identity errors."""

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

    ``mean(|∂x d*| exp(-|∂x I|)) + mean(|∂y d*| exp(-|∂y I|))`` with ``d* = d / mean(d)`` per
    sample and the image gradients averaged over colour channels."""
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
        for name in self.masks:
            if name not in ("principled", "auto", "min_reprojection", "outlier",
                            "identity_automask"):
                raise ValueError(f"method.masks: unknown mask {name!r}")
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

    def _scale(self, r: int, target, sources, ids, disp, transforms, K, identity_cache,
               outlier_enabled: bool, full_shape):
        """Photometric term of scale ``r``: returns (term, errors, keep, fractions, outlier)."""
        if self.scheme == "full_resolution":
            level = 0
            disp_warp = F.interpolate(disp, size=full_shape, mode="bilinear", align_corners=False)
        else:
            level = r
            disp_warp = disp
        tgt = target[level]
        height, width = tgt.shape[-2:]
        if disp_warp.shape[-2:] != (height, width):
            raise ValueError(f"scale {r}: disparity {tuple(disp_warp.shape)} does not match the "
                             f"target image {tuple(tgt.shape)} at pyramid level {level}")
        K_level = geometry.intrinsics_for_scale(K, full_shape[0], full_shape[1], height, width)
        inv_K = torch.linalg.inv(K_level)
        _, depth = geometry.disp_to_depth(disp_warp, self.min_depth, self.max_depth)
        points = geometry.backproject(depth, inv_K)

        errors, in_box = [], []
        for sid in ids:
            proj = geometry.project(points, K_level, transforms[sid], height, width)
            warped = geometry.sample(sources[sid][level], proj.grid)
            errors.append(photometric_error(warped, tgt, self.alpha))
            if "principled" in self.masks:
                in_box.append(masks.principled_mask(proj.grid, proj.depth))
        errors = torch.cat(errors, dim=1)  # (B,S,h,w)

        need_identity = "auto" in self.masks or "identity_automask" in self.masks
        identity = None
        if need_identity:
            if level not in identity_cache:
                with torch.no_grad():
                    identity_cache[level] = torch.cat(
                        [photometric_error(sources[sid][level], tgt, self.alpha) for sid in ids], 1)
            identity = identity_cache[level]

        keep = torch.ones_like(errors, dtype=torch.bool)
        fractions: dict[str, torch.Tensor] = {}
        extra_num = extra_den = None
        for name in self.masks:
            if name == "principled":
                m = torch.cat(in_box, dim=1)
            elif name == "auto":
                m = masks.auto_mask(errors, identity)
            elif name == "min_reprojection":
                m = masks.min_reprojection_mask(errors)
            elif name == "identity_automask":
                ia = masks.identity_automask(errors, identity, IDENTITY_NOISE, self.generator)
                m = ia.mask
                wins = ia.identity_wins.float()
                extra_num = (wins * ia.identity_min).sum(dim=(1, 2, 3))
                extra_den = wins.sum(dim=(1, 2, 3))
            else:  # outlier: applied below so its statistics are always available
                continue
            fractions[name] = _fraction(m)
            keep = keep & m

        outlier = None
        if "outlier" in self.masks or r == 0:
            outlier = masks.outlier_mask(errors, self.outlier_lower, self.outlier_upper)
            if "outlier" in self.masks:
                fractions["outlier"] = _fraction(outlier.mask)
                if outlier_enabled:
                    keep = keep & outlier.mask
        fractions["final"] = _fraction(keep)

        keep_f = keep.to(errors.dtype)
        numerator = (keep_f * errors).sum(dim=(1, 2, 3))
        denominator = keep_f.sum(dim=(1, 2, 3))
        if extra_num is not None:
            numerator = numerator + extra_num
            denominator = denominator + extra_den
        term = (numerator / denominator.clamp(min=1.0)).mean()
        return term, errors, keep, fractions, outlier

    # --------------------------------------------------------------------------------------
    def __call__(self, target: Sequence[torch.Tensor], sources: Mapping[Hashable, Sequence[torch.Tensor]],
                 disparities: Sequence[torch.Tensor], transforms: Mapping[Hashable, torch.Tensor],
                 K: torch.Tensor, outlier_enabled: bool = True) -> ObjectiveOutput:
        self._check(target, sources, disparities, transforms, K)
        ids = list(sources.keys())
        full_shape = tuple(target[0].shape[-2:])
        identity_cache: dict[int, torch.Tensor] = {}
        terms: dict[str, torch.Tensor] = {}
        photometric_total = 0.0
        smoothness_total = 0.0
        out_errors = out_fractions = out_outlier = None
        for r in range(self.num_scales):
            term, errors, _, fractions, outlier = self._scale(
                r, target, sources, ids, disparities[r], transforms, K, identity_cache,
                outlier_enabled, full_shape)
            smooth = smoothness_loss(disparities[r], target[r])
            photometric_total = photometric_total + self.eta * self.weights[r] * term
            smoothness_total = smoothness_total + self.smoothness_weight * self.smoothness_factor ** r * smooth
            terms[f"photometric/{r}"] = term.detach()
            terms[f"smoothness/{r}"] = smooth.detach()
            if r == 0:
                out_errors, out_fractions, out_outlier = errors.detach(), fractions, outlier
        photometric_total = photometric_total / self.num_scales
        smoothness_total = smoothness_total / self.num_scales
        loss = photometric_total + smoothness_total
        terms["photometric"] = photometric_total.detach()
        terms["smoothness"] = smoothness_total.detach()
        terms["loss"] = loss.detach()
        return ObjectiveOutput(loss=loss, terms=terms, mask_fraction=out_fractions,
                               errors=out_errors, bounds=out_outlier.bounds, mu=out_outlier.mu,
                               sigma=out_outlier.sigma, source_ids=ids)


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
