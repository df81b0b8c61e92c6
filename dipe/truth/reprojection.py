"""The photometric error of source views warped onto the target with a given depth and poses.

The same warp (Eq. 10–11), error (Eq. 12) and sampling as training (:mod:`dipe.geometry`,
:mod:`dipe.photometric`), for one target at a time, with depth and poses given instead of
predicted. Pure tensor functions.
"""

from __future__ import annotations

from typing import NamedTuple

import torch

from dipe.geometry import backproject, project, sample
from dipe.photometric import photometric_error, target_statistics

__all__ = ["Reprojection", "ScaledReprojector", "reproject", "identity_errors", "to_4x4"]

OCCLUSION_TOLERANCE = 1.03
"""A target point is hidden in a source when it lies more than 3 % behind the source's own
surface at the pixel it projects to (the tolerance of :mod:`dipe.synthetic.consistency`)."""


class Reprojection(NamedTuple):
    """``errors`` (1,S,H,W): PE of each warped source; ``grid`` (S,H,W,2): normalised sampling
    coordinates; ``visible`` (1,S,H,W) bool or None: inside the source image and not hidden
    behind the source's surface (None when no source depth was given)."""

    errors: torch.Tensor
    grid: torch.Tensor
    visible: torch.Tensor | None


def to_4x4(K: torch.Tensor) -> torch.Tensor:
    """(3,3) or (4,4) pixel intrinsics -> (4,4)."""
    out = torch.eye(4, dtype=K.dtype)
    out[:3, :3] = K[:3, :3]
    return out


class ScaledReprojector:
    """Warps the sources with ``scale · depth`` for many scales, back-projecting once.

    Scaling every depth by ``s`` moves every point along its ray; its image in a source is that of
    the unscaled point seen through the translation divided by ``s`` (the projection ``u = x/z``
    ignores a common factor), so each scale is :func:`dipe.geometry.project` of the same points
    under ``[R | t/s]``. Arguments as :func:`reproject`.
    """

    def __init__(self, target: torch.Tensor, sources: torch.Tensor, depth: torch.Tensor,
                 K: torch.Tensor, transforms: torch.Tensor, alpha: float = 0.85) -> None:
        num_sources, _, height, width = sources.shape
        if target.shape != (1, 3, height, width):
            raise ValueError(f"target {tuple(target.shape)} and sources {tuple(sources.shape)} differ")
        if depth.shape != (height, width):
            raise ValueError(f"depth {tuple(depth.shape)}: expected ({height}, {width})")
        self.sources, self.alpha, self.size = sources, alpha, (height, width)
        self.K4 = to_4x4(K.to(torch.float32)).expand(num_sources, 4, 4)
        self.points = backproject(depth.to(torch.float32).expand(num_sources, 1, height, width),
                                  torch.linalg.inv(self.K4))
        self.transforms = transforms.to(torch.float32)
        self.target = target.expand(num_sources, -1, -1, -1)
        self.stats = target_statistics(self.target)

    def project(self, scale: float = 1.0):
        """:class:`dipe.geometry.Projection` of the target's pixels at ``scale · depth`` (its
        ``depth`` field is the source-camera z divided by ``scale``)."""
        transforms = self.transforms.clone()
        transforms[:, :3, 3] /= float(scale)
        return project(self.points, self.K4, transforms, *self.size)

    def errors(self, scale: float = 1.0) -> torch.Tensor:
        """PE of each source warped with ``scale · depth``: (1,S,H,W)."""
        return self._errors(self.project(scale).grid)

    def _errors(self, grid: torch.Tensor) -> torch.Tensor:
        warped = sample(self.sources, grid)
        return photometric_error(warped, self.target, self.alpha, self.stats).permute(1, 0, 2, 3)


def reproject(target: torch.Tensor, sources: torch.Tensor, depth: torch.Tensor, K: torch.Tensor,
              transforms: torch.Tensor, alpha: float = 0.85,
              source_depths: torch.Tensor | None = None) -> Reprojection:
    """Warp every source onto the target with ``depth`` and the true motion.

    ``target`` (1,3,H,W) and ``sources`` (S,3,H,W) in [0,1]; ``depth`` (H,W) metres (> 0
    everywhere); ``K`` (3,3) pixel intrinsics of this size; ``transforms`` (S,4,4) ``T_{t->s}``
    (target camera -> source camera); ``source_depths`` (S,H,W) the sources' own depth, for the
    visibility test (0 = unknown: counted visible).
    """
    warper = ScaledReprojector(target, sources, depth, K, transforms, alpha)
    projection = warper.project(1.0)
    errors = warper._errors(projection.grid)
    visible = None
    if source_depths is not None:
        inside = (projection.grid.abs() <= 1.0).all(dim=-1)  # (S,H,W)
        nearest = _nearest_sample(source_depths.to(torch.float32), projection.pixels)
        hidden = (nearest > 0) & (projection.depth[:, 0] > OCCLUSION_TOLERANCE * nearest)
        visible = (inside & (projection.depth[:, 0] > 0) & ~hidden).unsqueeze(0)
    return Reprojection(errors=errors, grid=projection.grid, visible=visible)


def _nearest_sample(maps: torch.Tensor, pixels: torch.Tensor) -> torch.Tensor:
    """(S,H,W) maps read at the nearest pixel of ``pixels`` (S,2,H,W) (clamped to the image)."""
    num, height, width = maps.shape
    u = pixels[:, 0].round().clamp(0, width - 1).long()
    v = pixels[:, 1].round().clamp(0, height - 1).long()
    flat = maps.reshape(num, -1)
    return flat.gather(1, (v * width + u).reshape(num, -1)).reshape(num, height, width)


def identity_errors(target: torch.Tensor, sources: torch.Tensor, alpha: float = 0.85) -> torch.Tensor:
    """PE of each unwarped source against the target (Eq. 7's right side): (1,S,H,W)."""
    expanded = target.expand(sources.shape[0], -1, -1, -1)
    return photometric_error(sources, expanded, alpha).permute(1, 0, 2, 3)
