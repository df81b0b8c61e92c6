"""Depth networks: the U-Net decoder with sigmoid disparity heads, and the ordinal (DORN-style)
depth model for the supervised reference row.

Decoder (per level ``i = 4 .. 0``, ``num_ch_dec = [16, 32, 64, 128, 256]``): a 3x3 convolution
(reflection padding, ELU) to ``num_ch_dec[i]`` channels, nearest-neighbour upsampling by 2,
concatenation with the encoder's skip feature ``i - 1`` (none at level 0), a second 3x3
convolution + ELU. The feature after level ``s`` is at 1/2^s of the input; head ``s`` (3x3
convolution with reflection padding, then a sigmoid) gives the disparity at that scale.
"""

from __future__ import annotations

import math

from typing import Mapping, Sequence

import torch
import torch.nn as nn
import torch.nn.functional as F

from dipe import geometry
from dipe.nets.resnet import ResnetEncoder, check_state_dict

__all__ = ["NUM_CH_DEC", "Conv3x3", "ConvELU", "DecoderStage", "DepthDecoder", "DepthNet",
           "OrdinalDepthNet"]

NUM_CH_DEC = (16, 32, 64, 128, 256)


class Conv3x3(nn.Module):
    """Reflection padding of 1 and a 3x3 convolution (with bias)."""

    def __init__(self, in_channels: int, out_channels: int):
        super().__init__()
        self.pad = nn.ReflectionPad2d(1)
        self.conv = nn.Conv2d(in_channels, out_channels, 3)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.conv(self.pad(x))


class ConvELU(Conv3x3):
    """:class:`Conv3x3` followed by an ELU."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.elu(self.conv(self.pad(x)), inplace=True)


class DecoderStage(nn.Module):
    """One decoder level: ``reduce`` (conv+ELU), upsample x2, concat skip, ``fuse`` (conv+ELU)."""

    def __init__(self, in_channels: int, skip_channels: int, out_channels: int):
        super().__init__()
        self.reduce = ConvELU(in_channels, out_channels)
        self.fuse = ConvELU(out_channels + skip_channels, out_channels)

    def forward(self, x: torch.Tensor, skip: torch.Tensor | None) -> torch.Tensor:
        x = F.interpolate(self.reduce(x), scale_factor=2, mode="nearest")
        if skip is not None:
            x = torch.cat([x, skip], dim=1)
        return self.fuse(x)


class DepthDecoder(nn.Module):
    """U-Net decoder over the encoder's five features.

    ``stages[i]`` is level ``i`` (0 = full resolution); ``heads[j]`` predicts at scale
    ``scales[j]`` with ``out_channels`` channels (a sigmoid if ``sigmoid``). Returns a list over
    ``scales`` of (B, out_channels, H/2^s, W/2^s).
    """

    def __init__(self, num_ch_enc: Sequence[int], scales: Sequence[int] = (0, 1, 2, 3),
                 out_channels: int = 1, sigmoid: bool = True):
        super().__init__()
        if len(num_ch_enc) != 5:
            raise ValueError(f"num_ch_enc = {list(num_ch_enc)}: expected five encoder features")
        self.scales = [int(s) for s in scales]
        if sorted(set(self.scales)) != self.scales or not all(0 <= s <= 4 for s in self.scales):
            raise ValueError(f"decoder scales {list(scales)}: expected increasing values in 0..4")
        self.sigmoid = sigmoid
        self.num_ch_enc = list(num_ch_enc)
        stages = []
        for i in range(5):
            in_ch = num_ch_enc[4] if i == 4 else NUM_CH_DEC[i + 1]
            skip_ch = num_ch_enc[i - 1] if i > 0 else 0
            stages.append(DecoderStage(in_ch, skip_ch, NUM_CH_DEC[i]))
        self.stages = nn.ModuleList(stages)
        self.heads = nn.ModuleList([Conv3x3(NUM_CH_DEC[s], out_channels) for s in self.scales])

    def forward(self, features: Sequence[torch.Tensor]) -> list[torch.Tensor]:
        x = features[4]
        by_scale = {}
        for i in range(4, -1, -1):
            x = self.stages[i](x, features[i - 1] if i > 0 else None)
            by_scale[i] = x
        outputs = [head(by_scale[s]) for s, head in zip(self.scales, self.heads)]
        return [torch.sigmoid(o) for o in outputs] if self.sigmoid else outputs

    def stages_state_dict(self) -> dict[str, torch.Tensor]:
        """The five levels' weights (``stages.*``), without the heads: what a decoder of any
        head count and width shares with another over the same encoder."""
        return {k: v for k, v in self.state_dict().items() if k.startswith("stages.")}

    def load_stages(self, state_dict: Mapping[str, torch.Tensor], source: str = "state dict") -> None:
        """Load :meth:`stages_state_dict` of a decoder over the same encoder; the heads keep their
        initialisation. Every ``stages.*`` key must be present with its shape and no other key
        may be; ``source`` names the file in errors."""
        check_state_dict(self.stages_state_dict(), state_dict, source,
                         f"the stages of a U-Net depth decoder over encoder channels {self.num_ch_enc}",
                         "the decoder")
        self.load_state_dict(state_dict, strict=False)


class DepthNet(nn.Module):
    """Encoder + decoder: image (B,3,H,W) -> list over scales r of sigmoid disparity
    (B,1,H/2^r,W/2^r). :meth:`predict_depth` gives metric-range depth at scale 0."""

    def __init__(self, encoder: ResnetEncoder, decoder: DepthDecoder, min_depth: float = 0.1,
                 max_depth: float = 100.0):
        super().__init__()
        self.encoder = encoder
        self.decoder = decoder
        self.min_depth = float(min_depth)
        self.max_depth = float(max_depth)

    def forward(self, image: torch.Tensor) -> list[torch.Tensor]:
        return self.decoder(self.encoder(image))

    def predict_depth(self, image: torch.Tensor) -> torch.Tensor:
        """(B,3,H,W) -> (B,1,H,W) depth in [min_depth, max_depth] from the scale-0 disparity."""
        disp = self.forward(image)[0]
        return geometry.disp_to_depth(disp, self.min_depth, self.max_depth)[1]

    def start_at_depth(self, depth: float) -> None:
        """Set the disparity heads' biases so that where a head's convolution gives 0 the depth is
        ``depth`` (in [min_depth, max_depth]): the untrained network's depth, about ``depth``
        everywhere (PyTorch's default biases give a sigmoid near 0.5, a depth near
        2 / (1/min_depth + 1/max_depth), 0.2 for the defaults)."""
        if not self.min_depth < depth < self.max_depth:
            raise ValueError(f"initial depth {depth}: must lie between min_depth {self.min_depth} and "
                             f"max_depth {self.max_depth}")
        low, high = 1.0 / self.max_depth, 1.0 / self.min_depth
        sigma = (1.0 / depth - low) / (high - low)
        with torch.no_grad():
            for head in self.decoder.heads:
                head.conv.bias.fill_(math.log(sigma / (1.0 - sigma)))


class OrdinalDepthNet(nn.Module):
    """DORN-style ordinal depth model: encoder + U-Net decoder with one full-resolution head of
    ``2K`` logits (a pair per SID threshold, ``K = bins``).

    ``forward(image (B,3,H,W))`` -> ``{"logits": (B,2,K,H,W), "prob": (B,K,H,W) P(depth > t_k),
    "depth": (B,1,H,W)}``; the depth decodes ``l = #{k : P_k > 0.5}`` to the midpoint of SID
    interval ``l`` (:func:`dipe.geometry.ordinal_label_to_depth`).
    """

    def __init__(self, encoder: ResnetEncoder, bins: int, min_depth: float = 0.1, max_depth: float = 100.0):
        super().__init__()
        self.encoder = encoder
        self.bins = int(bins)
        self.decoder = DepthDecoder(encoder.num_ch_enc, scales=(0,), out_channels=2 * self.bins,
                                    sigmoid=False)
        self.min_depth = float(min_depth)
        self.max_depth = float(max_depth)
        self.register_buffer("edges", geometry.sid_edges(min_depth, max_depth, self.bins),
                             persistent=False)

    def forward(self, image: torch.Tensor) -> dict[str, torch.Tensor]:
        raw = self.decoder(self.encoder(image))[0]
        logits = raw.view(raw.shape[0], 2, self.bins, *raw.shape[-2:])
        prob = torch.softmax(logits, dim=1)[:, 1]
        label = (prob > 0.5).sum(dim=1, keepdim=True)
        depth = geometry.ordinal_label_to_depth(label, self.edges.to(prob.dtype))
        return {"logits": logits, "prob": prob, "depth": depth}

    def predict_depth(self, image: torch.Tensor) -> torch.Tensor:
        """(B,3,H,W) -> (B,1,H,W) decoded ordinal depth."""
        return self.forward(image)["depth"]
