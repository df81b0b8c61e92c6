"""The networks: ResNet encoders (torchvision parameter names), the U-Net depth decoder with four
sigmoid disparity heads, the pose network, the ordinal (DORN-style) depth model, and loading of
the authors' released checkpoints.

``build_models(method, weights)`` builds what a variant trains:

- ``supervision: mono``: a :class:`DepthNet` and a :class:`PoseNet` (``pose_input: pairs``: 2
  input frames, 1 output; ``all``: every frame of ``method.frames``, one output per source);
- ``supervision: stereo``: a :class:`DepthNet`, no pose network (the stereo transform is known);
- ``supervision: depth``: an :class:`OrdinalDepthNet`, no pose network.

``weights``: ``scratch`` (He initialisation), ``imagenet`` (torchvision's official file through
``torch.hub``, SHA-256 prefix checked; downloaded only if not cached) or a path to a local
torchvision-layout ResNet state dict. Both encoders get them (the pose encoder's first
convolution repeated per frame and divided by the frame count). ``decoder_weights``: None
(PyTorch's default initialisation) or a path to the ``stages.*`` of a U-Net depth decoder
(``DepthDecoder.stages_state_dict``), loaded into the depth decoder's five levels (the ordinal
model's too); the disparity (or ordinal) heads and the pose decoder always start from PyTorch's
default initialisation.

Depends on ``dipe.io`` and ``dipe.geometry`` (pure tensor functions: depth from disparity, poses).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

import torch.nn as nn

from dipe.nets.authors import load_authors_checkpoint, save_authors_checkpoint
from dipe.nets.depth import DepthDecoder, DepthNet, OrdinalDepthNet
from dipe.nets.pose import PoseDecoder, PoseNet, pose_frame_counts, predict_poses
from dipe.nets.resnet import ResnetEncoder
from dipe.nets.weights import (IMAGENET_URLS, decoder_state_dict, encoder_state_dict,
                               fetch_imagenet_state_dict)

if TYPE_CHECKING:
    from dipe.config import MethodConfig

__all__ = [
    "Models",
    "build_models",
    "predict_poses",
    "ResnetEncoder",
    "DepthDecoder",
    "DepthNet",
    "PoseDecoder",
    "PoseNet",
    "OrdinalDepthNet",
    "load_authors_checkpoint",
    "save_authors_checkpoint",
    "fetch_imagenet_state_dict",
    "IMAGENET_URLS",
]


@dataclass
class Models:
    """The networks of one variant: ``depth`` (always), ``pose`` (None for stereo/depth
    supervision); ``height``/``width`` the training resolution when a checkpoint recorded it."""

    depth: nn.Module
    pose: Optional[nn.Module] = None
    height: Optional[int] = None
    width: Optional[int] = None


def _encoder(num_layers: int, num_input_images: int, state, source: str) -> ResnetEncoder:
    encoder = ResnetEncoder(num_layers, num_input_images)
    if state is not None:
        encoder.load_pretrained(state, source=source)
    return encoder


def build_models(method: "MethodConfig", weights: str = "scratch",
                 decoder_weights: Optional[str] = None, initial_depth: Optional[float] = None) -> Models:
    """The depth (and pose) networks of ``method`` with encoders initialised from ``weights``, the
    depth decoder's levels from ``decoder_weights`` (see module) and, where ``initial_depth`` is
    given, its disparity heads' biases set to start at that depth (``DepthNet.start_at_depth``)."""
    layers = int(method.encoder_layers)
    state = encoder_state_dict(weights, layers)
    source = weights if weights not in ("scratch", "imagenet") else f"{weights} ResNet-{layers}"
    if method.supervision == "depth":
        depth: nn.Module = OrdinalDepthNet(_encoder(layers, 1, state, source), method.ordinal_bins,
                                           method.min_depth, method.max_depth)
    else:
        encoder = _encoder(layers, 1, state, source)
        depth = DepthNet(encoder, DepthDecoder(encoder.num_ch_enc, scales=range(method.num_scales)),
                         method.min_depth, method.max_depth)
    decoder_state = decoder_state_dict(decoder_weights)
    if decoder_state is not None:
        depth.decoder.load_stages(decoder_state, source=str(decoder_weights))
    if initial_depth is not None:
        if not isinstance(depth, DepthNet):
            raise ValueError("train.initial_depth sets the disparity heads' start; the depth-supervised "
                             "(ordinal) network has none: leave it unset for supervision: depth")
        depth.start_at_depth(initial_depth)
    pose = None
    if method.supervision == "mono":
        n_in, n_out = pose_frame_counts(method.frames, method.pose_input)
        pose_encoder = _encoder(layers, n_in, state, source)
        pose = PoseNet(pose_encoder, PoseDecoder(pose_encoder.num_ch_enc[-1], n_out))
    return Models(depth=depth, pose=pose)
