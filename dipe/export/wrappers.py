"""The networks as exported: small modules whose inputs and outputs are what a deployment uses.

:class:`DepthOutput`: (B,3,H,W) RGB in [0,1] -> depth (B,1,H,W): the scale-0 sigmoid disparity
mapped to depth in [min_depth, max_depth] (``dipe.geometry.disp_to_depth``, through the depth
network's own ``predict_depth``; the ordinal model's decoded depth), times the checkpoint's factor
(5.4 for stereo models trained with Monodepth2's 0.1 baseline, else 1: dipe.nets.units). The encoder normalises its input itself, so the
model takes raw RGB / 255.

:class:`PoseOutput`: (B,3N,H,W), N frames stacked on the channel axis -> axis-angle (B,m,3),
translation (B,m,3) and the rigid transform (B,m,4,4) they make (``dipe.geometry.pose_to_matrix``).
"""

from __future__ import annotations

import torch
import torch.nn as nn

from dipe import geometry

__all__ = ["DepthOutput", "PoseOutput", "DEPTH_OUTPUTS", "POSE_OUTPUTS"]

DEPTH_OUTPUTS = ("depth",)
POSE_OUTPUTS = ("axisangle", "translation", "transform")


class DepthOutput(nn.Module):
    """A depth network (``predict_depth``) and its depth factor as one module: image (B,3,H,W)
    float32 RGB in [0,1] -> depth (B,1,H,W) float32."""

    def __init__(self, depth_net: nn.Module, factor: float = 1.0):
        super().__init__()
        self.net = depth_net
        self.factor = float(factor)

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        depth = self.net.predict_depth(image)
        return depth * self.factor if self.factor != 1.0 else depth


class PoseOutput(nn.Module):
    """A pose network as one module: frames (B,3N,H,W) float32 RGB in [0,1] -> ``(axisangle
    (B,m,3), translation (B,m,3), transform (B,m,4,4))``."""

    def __init__(self, pose_net: nn.Module):
        super().__init__()
        self.net = pose_net

    def forward(self, frames: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        axisangle, translation = self.net(frames)
        return axisangle, translation, geometry.pose_to_matrix(axisangle, translation)
