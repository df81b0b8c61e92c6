"""The pretraining network: the depth network's ResNet encoder and a light segmentation head."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from dipe.nets import ResnetEncoder

__all__ = ["SegmentationNet"]


class SegmentationNet(nn.Module):
    """``encoder`` (a :class:`dipe.nets.ResnetEncoder` of one frame) and a head that maps each of
    its five feature maps to class scores with a 1x1 convolution, upsamples them to 1/2 of the
    input and sums them (an FCN-style skip head with no capacity of its own to speak of, so that
    what is learnt sits in the encoder). Image (B,3,H,W) in [0,1] -> scores (B,C,H,W)."""

    def __init__(self, encoder: ResnetEncoder, num_classes: int):
        super().__init__()
        if encoder.num_input_images != 1:
            raise ValueError("SegmentationNet: the encoder must take one frame")
        self.encoder = encoder
        self.heads = nn.ModuleList(nn.Conv2d(c, num_classes, kernel_size=1) for c in encoder.num_ch_enc)

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        features = self.encoder(image)
        size = features[0].shape[-2:]
        scores = sum(F.interpolate(head(f), size=size, mode="bilinear", align_corners=False)
                     for head, f in zip(self.heads, features))
        return F.interpolate(scores, size=image.shape[-2:], mode="bilinear", align_corners=False)
