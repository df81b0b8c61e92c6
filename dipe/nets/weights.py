"""Encoder initialisation: ``scratch``, ``imagenet`` or a local torchvision-layout state dict.

``imagenet`` fetches torchvision's official ImageNet ResNet file through ``torch.hub`` (cached in
``$TORCH_HOME/hub/checkpoints``; downloaded only when not cached) with ``check_hash=True``:
torch.hub verifies that the file's SHA-256 begins with the hash fragment in its official name
(``resnet18-f37072fd.pth``: ``f37072fd...``); :func:`fetch_imagenet_state_dict` re-checks that
prefix itself. Nothing else in the project downloads. Every file loads with
``torch.load(weights_only=True)``.
"""

from __future__ import annotations

from pathlib import Path

import torch

from dipe.io import file_sha256, load_checkpoint

__all__ = ["IMAGENET_URLS", "fetch_imagenet_state_dict", "encoder_state_dict", "decoder_state_dict"]

IMAGENET_URLS = {
    18: "https://download.pytorch.org/models/resnet18-f37072fd.pth",
    50: "https://download.pytorch.org/models/resnet50-0676ba61.pth",
}
"""torchvision's official ImageNet (IMAGENET1K_V1) ResNet weights; the name carries the first
hex digits of the file's SHA-256."""


def fetch_imagenet_state_dict(num_layers: int, progress: bool = True) -> dict[str, torch.Tensor]:
    """The official torchvision ImageNet state dict of ResNet-``num_layers`` (downloads it once,
    checks its SHA-256 against the hash in its name)."""
    if num_layers not in IMAGENET_URLS:
        raise ValueError(f"no ImageNet weights for ResNet-{num_layers}; have "
                         f"{', '.join(map(str, IMAGENET_URLS))}")
    url = IMAGENET_URLS[num_layers]
    state = torch.hub.load_state_dict_from_url(url, progress=progress, check_hash=True,
                                               map_location="cpu", weights_only=True)
    name = url.rsplit("/", 1)[-1]
    cached = Path(torch.hub.get_dir()) / "checkpoints" / name
    expected = name.rsplit("-", 1)[-1].split(".")[0]
    if cached.is_file() and not file_sha256(cached).startswith(expected):
        raise ValueError(f"{cached}: SHA-256 does not start with {expected}; delete the file and "
                         "fetch it again")
    return state


_MAKE_PRETRAINED = ("Where it is the pretrain stage's output (runs/<profile>/pretrain/), make it "
                    "with `python -m dipe pretrain --profile <profile>` (or `./run.sh dvc repro "
                    "pretrain`)")
"""How to make a missing file of pretrained weights, for the errors that name one."""


def _tensor_dict(path: Path, expected: str) -> dict[str, torch.Tensor]:
    state = load_checkpoint(path)
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise ValueError(f"{path}: expected a state dict (a dict of tensors) {expected}")
    return state


def decoder_state_dict(weights: str | None) -> dict[str, torch.Tensor] | None:
    """None -> None (PyTorch's default initialisation); else a path to the ``stages.*`` state
    dict of a U-Net depth decoder (``dipe.nets.DepthDecoder.stages_state_dict``, as the
    ``pretrain`` stage writes it with ``pretrain.head: decoder``)."""
    if weights is None:
        return None
    path = Path(weights)
    if not path.is_file():
        raise FileNotFoundError(f"decoder_weights = {weights!r}: not an existing file (the stages "
                                "of a U-Net depth decoder, as `python -m dipe pretrain` writes "
                                "them with pretrain.head: decoder). " + _MAKE_PRETRAINED
                                + "; or start the decoder from scratch: --set train.decoder_weights=null")
    return _tensor_dict(path, "of a U-Net depth decoder's stages")


def encoder_state_dict(weights: str, num_layers: int) -> dict[str, torch.Tensor] | None:
    """``"scratch"`` -> None; ``"imagenet"`` -> the official state dict (see module docstring);
    anything else is a path to a torchvision-layout ResNet state dict."""
    if weights == "scratch":
        return None
    if weights == "imagenet":
        return fetch_imagenet_state_dict(num_layers)
    path = Path(weights)
    if not path.is_file():
        raise FileNotFoundError(f"weights = {weights!r}: no such file (train.weights is 'scratch', "
                                "'imagenet' or a torchvision-layout ResNet state dict). "
                                + _MAKE_PRETRAINED
                                + "; or start from ImageNet weights: --set train.weights=imagenet")
    return _tensor_dict(path, "in torchvision's ResNet layout")
