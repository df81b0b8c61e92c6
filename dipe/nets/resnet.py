"""ResNet encoders (18 and 50 layers) whose parameter names are torchvision's.

:class:`ResnetEncoder` holds ``conv1``, ``bn1``, ``layer1`` ... ``layer4`` at its top level with
torchvision's block structure (``layerL.i.conv1``, ``.bn1``, ..., ``.downsample.0`` / ``.1``;
ResNet-50 is torchvision's v1.5 with the stride on the 3x3 convolution), so a torchvision
ImageNet state dict loads unchanged (its ``fc.*`` classifier is ignored, the encoder has none).
It takes ``num_input_images`` frames stacked on the channel axis; loading 3-channel pretrained
weights then repeats the first convolution's weights once per frame and divides them by the
frame count (:meth:`ResnetEncoder.load_pretrained`).

Input images in [0,1] are normalised as ``(x - 0.45) / 0.225`` (the normalisation of the
Monodepth2 code base the authors' released models were trained with). ``forward`` returns the five
feature maps at 1/2, 1/4, 1/8, 1/16, 1/32 of the input size.
"""

from __future__ import annotations

from typing import Mapping

import torch
import torch.nn as nn

__all__ = ["BasicBlock", "Bottleneck", "ResnetEncoder", "RESNET_SPECS", "INPUT_MEAN", "INPUT_STD",
           "check_state_dict"]

INPUT_MEAN = 0.45
INPUT_STD = 0.225


def _conv3x3(in_planes: int, out_planes: int, stride: int = 1) -> nn.Conv2d:
    return nn.Conv2d(in_planes, out_planes, kernel_size=3, stride=stride, padding=1, bias=False)


def _conv1x1(in_planes: int, out_planes: int, stride: int = 1) -> nn.Conv2d:
    return nn.Conv2d(in_planes, out_planes, kernel_size=1, stride=stride, bias=False)


class BasicBlock(nn.Module):
    """Two 3x3 convolutions with a residual connection (ResNet-18/34)."""

    expansion = 1

    def __init__(self, inplanes: int, planes: int, stride: int = 1, downsample: nn.Module | None = None):
        super().__init__()
        self.conv1 = _conv3x3(inplanes, planes, stride)
        self.bn1 = nn.BatchNorm2d(planes)
        self.relu = nn.ReLU(inplace=True)
        self.conv2 = _conv3x3(planes, planes)
        self.bn2 = nn.BatchNorm2d(planes)
        self.downsample = downsample

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        identity = x if self.downsample is None else self.downsample(x)
        out = self.relu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        return self.relu(out + identity)


class Bottleneck(nn.Module):
    """1x1 - 3x3 (strided) - 1x1 bottleneck with a residual connection (ResNet-50, v1.5)."""

    expansion = 4

    def __init__(self, inplanes: int, planes: int, stride: int = 1, downsample: nn.Module | None = None):
        super().__init__()
        self.conv1 = _conv1x1(inplanes, planes)
        self.bn1 = nn.BatchNorm2d(planes)
        self.conv2 = _conv3x3(planes, planes, stride)
        self.bn2 = nn.BatchNorm2d(planes)
        self.conv3 = _conv1x1(planes, planes * self.expansion)
        self.bn3 = nn.BatchNorm2d(planes * self.expansion)
        self.relu = nn.ReLU(inplace=True)
        self.downsample = downsample

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        identity = x if self.downsample is None else self.downsample(x)
        out = self.relu(self.bn1(self.conv1(x)))
        out = self.relu(self.bn2(self.conv2(out)))
        out = self.bn3(self.conv3(out))
        return self.relu(out + identity)


RESNET_SPECS: dict[int, tuple[type[nn.Module], tuple[int, int, int, int]]] = {
    18: (BasicBlock, (2, 2, 2, 2)),
    50: (Bottleneck, (3, 4, 6, 3)),
}


def check_state_dict(own: Mapping[str, torch.Tensor], given: Mapping[str, torch.Tensor], source: str,
                     kind: str, target: str) -> None:
    """Raise ``ValueError`` naming ``source`` unless ``given`` has exactly the keys of ``own``
    with their shapes: "<source>: not <kind>; missing keys [...]; unexpected keys [...]" or
    "<source>: key 'k' has shape (...), <target> expects (...)"."""
    missing = [k for k in own if k not in given]
    unexpected = [k for k in given if k not in own]
    if missing or unexpected:
        raise ValueError(
            f"{source}: not {kind}"
            + (f"; missing keys {missing[:5]}{' ...' if len(missing) > 5 else ''}" if missing else "")
            + (f"; unexpected keys {unexpected[:5]}{' ...' if len(unexpected) > 5 else ''}"
               if unexpected else ""))
    for key, value in given.items():
        if tuple(value.shape) != tuple(own[key].shape):
            raise ValueError(f"{source}: key {key!r} has shape {tuple(value.shape)}, {target} "
                             f"expects {tuple(own[key].shape)}")


class ResnetEncoder(nn.Module):
    """ResNet-18/50 feature encoder over ``num_input_images`` stacked RGB frames.

    Input (B, 3N, H, W) in [0,1], H and W multiples of 32 -> list of five feature maps with
    ``num_ch_enc`` channels ([64, 64, 128, 256, 512] for 18 layers, [64, 256, 512, 1024, 2048]
    for 50) at strides 2, 4, 8, 16, 32.
    """

    def __init__(self, num_layers: int = 18, num_input_images: int = 1):
        super().__init__()
        if num_layers not in RESNET_SPECS:
            raise ValueError(f"encoder_layers = {num_layers}: supported are "
                             f"{', '.join(map(str, RESNET_SPECS))}")
        if num_input_images < 1:
            raise ValueError(f"num_input_images = {num_input_images}: need at least 1")
        block, layers = RESNET_SPECS[num_layers]
        self.num_layers = num_layers
        self.num_input_images = num_input_images
        self.inplanes = 64
        self.conv1 = nn.Conv2d(3 * num_input_images, 64, kernel_size=7, stride=2, padding=3, bias=False)
        self.bn1 = nn.BatchNorm2d(64)
        self.relu = nn.ReLU(inplace=True)
        self.maxpool = nn.MaxPool2d(kernel_size=3, stride=2, padding=1)
        self.layer1 = self._make_layer(block, 64, layers[0])
        self.layer2 = self._make_layer(block, 128, layers[1], stride=2)
        self.layer3 = self._make_layer(block, 256, layers[2], stride=2)
        self.layer4 = self._make_layer(block, 512, layers[3], stride=2)
        self.num_ch_enc = [64] + [c * block.expansion for c in (64, 128, 256, 512)]
        self.reset_parameters()

    def _make_layer(self, block: type[nn.Module], planes: int, blocks: int, stride: int = 1) -> nn.Sequential:
        downsample = None
        if stride != 1 or self.inplanes != planes * block.expansion:
            downsample = nn.Sequential(_conv1x1(self.inplanes, planes * block.expansion, stride),
                                       nn.BatchNorm2d(planes * block.expansion))
        modules = [block(self.inplanes, planes, stride, downsample)]
        self.inplanes = planes * block.expansion
        modules += [block(self.inplanes, planes) for _ in range(1, blocks)]
        return nn.Sequential(*modules)

    def reset_parameters(self) -> None:
        """From-scratch initialisation: He (fan-out) for convolutions, BN weight 1 and bias 0."""
        for module in self.modules():
            if isinstance(module, nn.Conv2d):
                nn.init.kaiming_normal_(module.weight, mode="fan_out", nonlinearity="relu")
            elif isinstance(module, nn.BatchNorm2d):
                nn.init.ones_(module.weight)
                nn.init.zeros_(module.bias)

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        if x.dim() != 4 or x.shape[1] != 3 * self.num_input_images:
            raise ValueError(f"encoder input {tuple(x.shape)}: expected (B,{3 * self.num_input_images},H,W)")
        x = (x - INPUT_MEAN) / INPUT_STD
        f0 = self.relu(self.bn1(self.conv1(x)))
        f1 = self.layer1(self.maxpool(f0))
        f2 = self.layer2(f1)
        f3 = self.layer3(f2)
        f4 = self.layer4(f3)
        return [f0, f1, f2, f3, f4]

    # --------------------------------------------------------------------------------------
    def load_pretrained(self, state_dict: Mapping[str, torch.Tensor], source: str = "state dict") -> None:
        """Load a torchvision-layout ResNet state dict (``fc.*`` ignored; a 3-channel first
        convolution repeated ``num_input_images`` times and divided by it). Every encoder key
        must be present with its shape; ``source`` names the file in errors."""
        state = {k: v for k, v in state_dict.items() if not k.startswith("fc.")}
        conv1 = state.get("conv1.weight")
        if conv1 is not None and conv1.dim() == 4 and conv1.shape[1] == 3 and self.num_input_images > 1:
            state["conv1.weight"] = conv1.repeat(1, self.num_input_images, 1, 1) / self.num_input_images
        check_state_dict(self.state_dict(), state, source,
                         f"a torchvision ResNet-{self.num_layers} state dict",
                         f"the ResNet-{self.num_layers} encoder")
        self.load_state_dict(state, strict=True)
