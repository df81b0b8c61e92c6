"""The pose network and :func:`predict_poses`.

:class:`PoseDecoder`: on the pose encoder's last feature, a 1x1 "squeeze" convolution to 256
channels, two 3x3 convolutions (256, zero padding), ReLUs after each, a 1x1 convolution to
``6 * num_outputs`` channels, the spatial mean, and a factor 0.01; each output's six numbers are
axis-angle (first three) and translation (last three).

Pose input modes (``method.pose_input``):

- ``"pairs"``: for each source ``s`` the encoder sees two frames in temporal order, ``(I_s, I_0)``
  for ``s < 0`` and ``(I_0, I_s)`` for ``s > 0``; the prediction is the motion from the earlier to
  the later frame, so it is inverted for past frames to give ``T_{0->s}``.
- ``"all"``: every frame of the sample stacked in temporal order; one output per source, the
  k-th for the k-th source in temporal order, read directly as ``T_{0->s}``.
"""

from __future__ import annotations

from typing import Hashable, Mapping, Sequence

import torch
import torch.nn as nn
import torch.nn.functional as F

from dipe import geometry
from dipe.nets.resnet import ResnetEncoder

__all__ = ["POSE_SCALE", "PoseDecoder", "PoseNet", "predict_poses", "pose_frame_counts"]

POSE_SCALE = 0.01


class PoseDecoder(nn.Module):
    """Last encoder feature (B,C,h,w) -> ``(axisangle, translation)``, each (B, num_outputs, 3)."""

    def __init__(self, in_channels: int, num_outputs: int = 1):
        super().__init__()
        if num_outputs < 1:
            raise ValueError(f"pose outputs = {num_outputs}: need at least 1")
        self.num_outputs = int(num_outputs)
        self.squeeze = nn.Conv2d(in_channels, 256, 1)
        self.conv0 = nn.Conv2d(256, 256, 3, 1, 1)
        self.conv1 = nn.Conv2d(256, 256, 3, 1, 1)
        self.out = nn.Conv2d(256, 6 * self.num_outputs, 1)

    def forward(self, feature: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x = F.relu(self.squeeze(feature))
        x = F.relu(self.conv0(x))
        x = F.relu(self.conv1(x))
        x = self.out(x).mean(dim=(2, 3)) * POSE_SCALE
        x = x.view(-1, self.num_outputs, 6)
        return x[..., :3], x[..., 3:]


class PoseNet(nn.Module):
    """Pose encoder (N stacked frames) + :class:`PoseDecoder`: (B,3N,H,W) -> (axisangle,
    translation), each (B, num_outputs, 3)."""

    def __init__(self, encoder: ResnetEncoder, decoder: PoseDecoder):
        super().__init__()
        self.encoder = encoder
        self.decoder = decoder

    @property
    def num_input_images(self) -> int:
        return self.encoder.num_input_images

    def forward(self, frames: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.decoder(self.encoder(frames)[-1])


def pose_frame_counts(frame_ids: Sequence[Hashable], pose_input: str) -> tuple[int, int]:
    """``(input frames N, outputs)`` of the pose network for these frames and input mode."""
    temporal = [f for f in frame_ids if f != "s"]
    if pose_input == "pairs":
        return 2, 1
    if pose_input == "all":
        if len(temporal) < 2:
            raise ValueError(f"pose_input 'all' with frames {list(frame_ids)}: need a source frame")
        return len(temporal), len(temporal) - 1
    raise ValueError(f"pose_input = {pose_input!r}: expected 'pairs' or 'all'")


def predict_poses(pose_net: PoseNet, frames: Mapping[int, torch.Tensor], frame_ids: Sequence[Hashable],
                  pose_input: str) -> dict[int, torch.Tensor]:
    """``T_{0->s}`` (B,4,4) for every temporal source ``s != 0`` of ``frame_ids``.

    ``frames``: {frame id: (B,3,H,W)} (the network inputs, e.g. the colour-jittered images);
    ``frame_ids`` like ``[0, -1, 1]`` (a stereo ``"s"`` is skipped).
    """
    sources = [f for f in frame_ids if f != "s" and f != 0]
    for f in [0, *sources]:
        if f not in frames:
            raise ValueError(f"predict_poses: frame {f!r} missing (have {sorted(map(str, frames))})")
    poses: dict[int, torch.Tensor] = {}
    if pose_input == "pairs":
        if pose_net.num_input_images != 2:
            raise ValueError(f"pose_input 'pairs' needs a 2-frame pose network, this one takes "
                             f"{pose_net.num_input_images}")
        for s in sources:
            pair = (frames[s], frames[0]) if s < 0 else (frames[0], frames[s])
            axisangle, translation = pose_net(torch.cat(pair, dim=1))
            poses[s] = geometry.pose_to_matrix(axisangle[:, 0], translation[:, 0], invert=s < 0)
        return poses
    if pose_input == "all":
        ordered = sorted([0, *sources])
        if pose_net.num_input_images != len(ordered):
            raise ValueError(f"pose_input 'all' with {len(ordered)} frames needs a "
                             f"{len(ordered)}-frame pose network, this one takes "
                             f"{pose_net.num_input_images}")
        axisangle, translation = pose_net(torch.cat([frames[f] for f in ordered], dim=1))
        for k, s in enumerate(sorted(sources)):
            poses[s] = geometry.pose_to_matrix(axisangle[:, k], translation[:, k])
        return poses
    raise ValueError(f"pose_input = {pose_input!r}: expected 'pairs' or 'all'")
