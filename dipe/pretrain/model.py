"""The pretraining network: the depth network's ResNet encoder and a segmentation head, either a
light skip head on the encoder or the depth network's own U-Net decoder."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from dipe.nets import DepthDecoder, ResnetEncoder

__all__ = ["SegmentationNet"]


class SegmentationNet(nn.Module):
    """``encoder`` (a :class:`dipe.nets.ResnetEncoder` of one frame) and a segmentation head.
    Image (B,3,H,W) in [0,1] -> class scores (B,C,H,W).

    ``head="skip"``: each of the five feature maps goes to class scores by a 1x1 convolution,
    upsampled to 1/2 of the input and summed (an FCN-style skip head with no capacity of its own
    to speak of, so that what is learnt sits in the encoder). ``head="decoder"``: the depth
    network's :class:`dipe.nets.DepthDecoder` with one head of ``C`` raw scores at full resolution
    (scale 0, no sigmoid), whose levels (``decoder.stages_state_dict()``) a depth decoder can then
    start from."""

    def __init__(self, encoder: ResnetEncoder, num_classes: int, head: str = "skip"):
        super().__init__()
        if encoder.num_input_images != 1:
            raise ValueError("SegmentationNet: the encoder must take one frame")
        if head not in ("skip", "decoder"):
            raise ValueError(f"SegmentationNet: head = {head!r}, expected 'skip' or 'decoder'")
        self.encoder = encoder
        self.head = head
        if head == "decoder":
            self.decoder = DepthDecoder(encoder.num_ch_enc, scales=(0,), out_channels=num_classes,
                                        sigmoid=False)
        else:
            self.heads = nn.ModuleList(nn.Conv2d(c, num_classes, kernel_size=1)
                                       for c in encoder.num_ch_enc)

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        features = self.encoder(image)
        if self.head == "decoder":
            return self.decoder(features)[0]
        size = features[0].shape[-2:]
        scores = sum(F.interpolate(head(f), size=size, mode="bilinear", align_corners=False)
                     for head, f in zip(self.heads, features))
        return F.interpolate(scores, size=image.shape[-2:], mode="bilinear", align_corners=False)
