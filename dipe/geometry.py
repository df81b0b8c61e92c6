"""Camera geometry of the view-synthesis objective: paper Eqs. 10-11 (``p_s ~ K T D K^-1 p_t``).

Conventions (every module that builds intrinsics or samples images must agree with these):

- **Pixel coordinates.** Pixel ``(row i, column j)`` of an image has its centre at ``(u, v) =
  (j, i)``; the image covers ``[-0.5, W - 0.5] x [-0.5, H - 0.5]``. A pixel intrinsics matrix
  ``K`` maps a camera point ``(X, Y, Z)`` to ``u = f_x X/Z + c_x``, ``v = f_y Y/Z + c_y`` in these
  coordinates. Matrices are 4x4 (``K[:3, :3]`` the usual 3x3, ``K[3, 3] = 1``).
- **Sampling.** :func:`project` returns normalised coordinates ``x = 2u/(W-1) - 1``,
  ``y = 2v/(H-1) - 1`` (so -1 and +1 are the centres of the first and last pixels) for
  ``grid_sample(..., align_corners=True)``; :func:`sample` does exactly that, bilinear, with
  border padding.
- **Intrinsics at a size, and flips (the authors' / Monodepth2's convention, the only one used).**
  Intrinsics are held normalised (first row divided by the image width, second by its height);
  the pixel intrinsics of an image or pyramid level of size ``W x H`` are the normalised ones
  times ``W`` and ``H`` (``f_x = f_x^n W``, ``c_x = c_x^n W``; no half-pixel term), so a level
  ``W' x H'`` of an image ``W x H`` has ``K' = K`` with rows scaled by ``W'/W`` and ``H'/H``
  (:func:`scale_intrinsics`, :func:`intrinsics_for_scale`). A horizontal flip maps the normalised
  ``c_x^n -> 1 - c_x^n`` (``dipe.data.augment.flip_intrinsics``), i.e. ``c_x -> W - c_x`` in
  pixels: one pixel off the exact mirror of pixel centres (``W - 1 - c_x``), as in the authors' code.
- **Poses.** ``T_{t->s}`` maps points in the target camera's frame to the source camera's frame.

Depth and disparity: the depth network's sigmoid output ``σ`` becomes a disparity
``1/max_d + (1/min_d - 1/max_d) σ`` and depth is its inverse (:func:`disp_to_depth`).

Ordinal depth (the DORN-style supervised reference): spacing-increasing discretisation (SID) of
``[min_d, max_d]`` into ``K + 1`` intervals with edges ``e_i = min_d (max_d/min_d)^(i/(K+1))``,
``i = 0..K+1``; the ``K`` inner edges are the thresholds of ``K`` binary "deeper than t_k"
classifiers (:func:`sid_thresholds`, :func:`depth_to_ordinal_label`, :func:`ordinal_label_to_depth`).

Pure tensor functions; depends on nothing of the project.
"""

from __future__ import annotations

from typing import NamedTuple

import torch
import torch.nn.functional as F

__all__ = [
    "MIN_DEPTH",
    "MAX_DEPTH",
    "Projection",
    "disp_to_depth",
    "depth_to_disp",
    "skew",
    "rotation_from_axisangle",
    "pose_to_matrix",
    "invert_transform",
    "pixel_grid",
    "backproject",
    "project",
    "sample",
    "scale_intrinsics",
    "intrinsics_for_scale",
    "sid_edges",
    "sid_thresholds",
    "depth_to_ordinal_label",
    "ordinal_label_to_depth",
]

MIN_DEPTH = 0.1
MAX_DEPTH = 100.0
_EPS = 1e-7


# ------------------------------------------------------------------------------------------
# depth <-> disparity
# ------------------------------------------------------------------------------------------
def disp_to_depth(sigmoid: torch.Tensor, min_depth: float = MIN_DEPTH,
                  max_depth: float = MAX_DEPTH) -> tuple[torch.Tensor, torch.Tensor]:
    """Sigmoid output (any shape, values in [0,1]) -> ``(disparity, depth)`` of the same shape.

    ``disparity = 1/max_depth + (1/min_depth - 1/max_depth) * sigmoid``, ``depth = 1/disparity``,
    so depth lies in ``[min_depth, max_depth]``.
    """
    if not 0 < min_depth < max_depth:
        raise ValueError(f"min_depth = {min_depth}, max_depth = {max_depth}: need 0 < min < max")
    min_disp = 1.0 / max_depth
    max_disp = 1.0 / min_depth
    disp = min_disp + (max_disp - min_disp) * sigmoid
    return disp, 1.0 / disp


def depth_to_disp(depth: torch.Tensor, min_depth: float = MIN_DEPTH,
                  max_depth: float = MAX_DEPTH) -> torch.Tensor:
    """Inverse of :func:`disp_to_depth`: metric depth -> the sigmoid value that produces it.

    Depth is clamped to ``[min_depth, max_depth]`` first, so the result is in [0, 1].
    """
    if not 0 < min_depth < max_depth:
        raise ValueError(f"min_depth = {min_depth}, max_depth = {max_depth}: need 0 < min < max")
    min_disp = 1.0 / max_depth
    max_disp = 1.0 / min_depth
    disp = 1.0 / depth.clamp(min_depth, max_depth)
    return (disp - min_disp) / (max_disp - min_disp)


# ------------------------------------------------------------------------------------------
# poses
# ------------------------------------------------------------------------------------------
def skew(vector: torch.Tensor) -> torch.Tensor:
    """``(..., 3)`` -> ``(..., 3, 3)`` cross-product matrices ``[v]_x`` (``[v]_x w = v × w``)."""
    x, y, z = vector.unbind(-1)
    zero = torch.zeros_like(x)
    return torch.stack([zero, -z, y, z, zero, -x, -y, x, zero], dim=-1).reshape(
        *vector.shape[:-1], 3, 3)


def rotation_from_axisangle(axisangle: torch.Tensor) -> torch.Tensor:
    """Rodrigues: ``(..., 3)`` axis-angle (direction = axis, norm = angle in radians) ->
    ``(..., 3, 3)`` rotation ``I + sin θ [k]_x + (1 - cos θ) [k]_x²``.

    Written as ``I + a [v]_x + b [v]_x²`` with ``a = sin θ / θ``, ``b = (1 - cos θ)/θ²`` and their
    Taylor series below θ = 1e-3, so it is exact and differentiable at θ = 0.
    """
    theta2 = (axisangle * axisangle).sum(-1, keepdim=True).unsqueeze(-1)  # (...,1,1)
    small = theta2 < 1e-6
    theta2_safe = torch.where(small, torch.ones_like(theta2), theta2)
    theta = theta2_safe.sqrt()
    a = torch.where(small, 1.0 - theta2 / 6.0, torch.sin(theta) / theta)
    b = torch.where(small, 0.5 - theta2 / 24.0, (1.0 - torch.cos(theta)) / theta2_safe)
    k = skew(axisangle)
    eye = torch.eye(3, dtype=axisangle.dtype, device=axisangle.device).expand_as(k)
    return eye + a * k + b * (k @ k)


def pose_to_matrix(axisangle: torch.Tensor, translation: torch.Tensor,
                   invert: bool = False) -> torch.Tensor:
    """Axis-angle ``(..., 3)`` and translation ``(..., 3)`` -> rigid transform ``(..., 4, 4)``.

    ``T = [[R, t], [0, 1]]`` with ``R`` from :func:`rotation_from_axisangle`; ``invert=True``
    returns ``T^-1 = [[R^T, -R^T t], [0, 1]]``. Extra singleton dimensions in the pose network's
    output (e.g. ``(B,1,3)``) are kept as leading dimensions.
    """
    if axisangle.shape[-1] != 3 or translation.shape[-1] != 3:
        raise ValueError(f"axisangle {tuple(axisangle.shape)} and translation "
                         f"{tuple(translation.shape)}: the last dimension must be 3")
    rot = rotation_from_axisangle(axisangle)
    trans = translation.unsqueeze(-1)  # (...,3,1)
    if invert:
        rot = rot.transpose(-1, -2)
        trans = -(rot @ trans)
    top = torch.cat([rot, trans], dim=-1)  # (...,3,4)
    bottom = torch.zeros_like(top[..., :1, :])
    bottom[..., 0, 3] = 1.0
    return torch.cat([top, bottom], dim=-2)


def invert_transform(transform: torch.Tensor) -> torch.Tensor:
    """Inverse of rigid transforms ``(..., 4, 4)`` (rotation transposed, no general inverse)."""
    rot = transform[..., :3, :3].transpose(-1, -2)
    trans = -(rot @ transform[..., :3, 3:])
    out = torch.zeros_like(transform)
    out[..., :3, :3] = rot
    out[..., :3, 3:] = trans
    out[..., 3, 3] = 1.0
    return out


# ------------------------------------------------------------------------------------------
# back-projection and projection
# ------------------------------------------------------------------------------------------
def pixel_grid(height: int, width: int, dtype: torch.dtype = torch.float32,
               device: torch.device | str | None = None) -> torch.Tensor:
    """Homogeneous pixel centres ``(3, H*W)``: rows u (column index), v (row index), 1."""
    v, u = torch.meshgrid(torch.arange(height, dtype=dtype, device=device),
                          torch.arange(width, dtype=dtype, device=device), indexing="ij")
    return torch.stack([u.reshape(-1), v.reshape(-1), torch.ones_like(u).reshape(-1)], dim=0)


def backproject(depth: torch.Tensor, inv_K: torch.Tensor) -> torch.Tensor:
    """Depth ``(B,1,H,W)`` and ``K^-1`` ``(B,4,4)`` -> homogeneous camera points ``(B,4,H*W)``.

    The point of pixel ``p`` is ``D(p) K^-1 p`` (with ``p = (u, v, 1)``).
    """
    if depth.dim() != 4 or depth.shape[1] != 1:
        raise ValueError(f"depth has shape {tuple(depth.shape)}: expected (B,1,H,W)")
    batch, _, height, width = depth.shape
    pix = pixel_grid(height, width, depth.dtype, depth.device)  # (3,N)
    rays = inv_K[:, :3, :3] @ pix.unsqueeze(0)  # (B,3,N)
    points = rays * depth.reshape(batch, 1, -1)
    return torch.cat([points, torch.ones_like(points[:, :1])], dim=1)


class Projection(NamedTuple):
    """Where target pixels land in a source view.

    ``grid`` (B,H,W,2): normalised (x, y) for :func:`sample`; ``pixels`` (B,2,H,W): (u, v) in the
    source's pixel coordinates; ``depth`` (B,1,H,W): the point's z in the source camera (≤ 0:
    behind it).
    """

    grid: torch.Tensor
    pixels: torch.Tensor
    depth: torch.Tensor


def project(points: torch.Tensor, K: torch.Tensor, transform: torch.Tensor, height: int,
            width: int) -> Projection:
    """Homogeneous target-camera points ``(B,4,H*W)`` -> their :class:`Projection` in a source
    camera with intrinsics ``K`` (B,4,4) after ``transform = T_{t->s}`` (B,4,4); ``height`` and
    ``width`` are the target's and the source's size (the same pyramid level).

    ``p_s ~ K T p``: ``u = x/z``, ``v = y/z`` with ``z`` clamped below at 1e-7 (a point behind the
    camera then lands far outside the image; :func:`dipe.masks.principled_mask` excludes it).
    """
    if points.shape[-1] != height * width:
        raise ValueError(f"{points.shape[-1]} points for a {height}x{width} image")
    batch = points.shape[0]
    cam = (transform @ points)[:, :3]  # (B,3,N) in the source camera frame
    z = cam[:, 2:3]
    uvw = K[:, :3, :3] @ cam
    pix = uvw[:, :2] / z.clamp(min=_EPS)
    pixels = pix.reshape(batch, 2, height, width)
    norm_x = 2.0 * pixels[:, 0] / max(width - 1, 1) - 1.0
    norm_y = 2.0 * pixels[:, 1] / max(height - 1, 1) - 1.0
    grid = torch.stack([norm_x, norm_y], dim=-1)
    return Projection(grid=grid, pixels=pixels, depth=z.reshape(batch, 1, height, width))


def sample(image: torch.Tensor, grid: torch.Tensor) -> torch.Tensor:
    """Bilinear sampling of ``image`` (B,C,H_s,W_s) at ``grid`` (B,H,W,2) -> (B,C,H,W), border
    padding, ``align_corners=True`` (matching :func:`project`'s normalisation)."""
    return F.grid_sample(image, grid, mode="bilinear", padding_mode="border", align_corners=True)


# ------------------------------------------------------------------------------------------
# intrinsics under resizing and flipping
# ------------------------------------------------------------------------------------------
def scale_intrinsics(K: torch.Tensor, scale_x: float, scale_y: float) -> torch.Tensor:
    """Pixel intrinsics ``(...,4,4)`` of an image resized by ``scale_x = W'/W``, ``scale_y = H'/H``:
    the first row times ``scale_x``, the second times ``scale_y`` (``f' = s f``, ``c' = s c``: the
    normalised intrinsics times the new size, as the authors' loader builds every level's K)."""
    out = K.clone()
    out[..., 0, :3] = K[..., 0, :3] * scale_x
    out[..., 1, :3] = K[..., 1, :3] * scale_y
    return out


def intrinsics_for_scale(K: torch.Tensor, height: int, width: int, scaled_height: int,
                         scaled_width: int) -> torch.Tensor:
    """Intrinsics ``(...,4,4)`` of a pyramid level ``scaled_height x scaled_width`` of an image
    ``height x width`` whose intrinsics are ``K``."""
    return scale_intrinsics(K, scaled_width / width, scaled_height / height)


# ------------------------------------------------------------------------------------------
# spacing-increasing discretisation (ordinal regression)
# ------------------------------------------------------------------------------------------
def sid_edges(min_depth: float, max_depth: float, bins: int, dtype: torch.dtype = torch.float32,
              device: torch.device | str | None = None) -> torch.Tensor:
    """``(bins + 2,)`` interval edges ``e_i = min_d (max_d/min_d)^(i/(bins+1))``, ``e_0 = min_d``,
    ``e_{bins+1} = max_d``: ``bins + 1`` intervals whose widths grow geometrically."""
    if not 0 < min_depth < max_depth:
        raise ValueError(f"min_depth = {min_depth}, max_depth = {max_depth}: need 0 < min < max")
    if bins < 1:
        raise ValueError(f"ordinal bins = {bins}: need at least 1 threshold")
    steps = torch.arange(bins + 2, dtype=torch.float64) / (bins + 1)
    edges = min_depth * (max_depth / min_depth) ** steps
    return edges.to(dtype=dtype, device=device)


def sid_thresholds(min_depth: float, max_depth: float, bins: int, dtype: torch.dtype = torch.float32,
                   device: torch.device | str | None = None) -> torch.Tensor:
    """``(bins,)``: the inner SID edges ``t_k = e_k``, ``k = 1..bins``, one per ordinal classifier."""
    return sid_edges(min_depth, max_depth, bins, dtype, device)[1:-1]


def depth_to_ordinal_label(depth: torch.Tensor, thresholds: torch.Tensor) -> torch.Tensor:
    """Depth (any shape) -> integer label ``#{k : depth > t_k}`` in ``0..K`` (same shape, int64)."""
    return torch.bucketize(depth.contiguous(), thresholds.to(depth.dtype), right=False)


def ordinal_label_to_depth(label: torch.Tensor, edges: torch.Tensor) -> torch.Tensor:
    """Integer labels ``0..K`` (any shape) -> the arithmetic midpoint of their SID interval
    ``(e_l + e_{l+1}) / 2`` (DORN's decoding); ``edges`` from :func:`sid_edges`."""
    mids = 0.5 * (edges[:-1] + edges[1:])
    return mids[label.clamp(0, mids.numel() - 1)]
