"""Loading (and writing) checkpoints in the layout the paper's authors released.

The authors built on Monodepth2 and released its checkpoint format: a folder with

- ``encoder.pth``: the depth encoder, keys ``encoder.<torchvision ResNet name>`` (including the
  unused ``encoder.fc.*``), plus ``height``, ``width`` (the training resolution) and
  ``use_stereo``;
- ``depth.pth``: the depth decoder, a ``ModuleList`` named ``decoder`` of its convolutions in
  construction order: for level ``i = 4 .. 0`` the two conv blocks (``upconv(i, 0)``,
  ``upconv(i, 1)``; keys ``decoder.<n>.conv.conv.{weight,bias}``: block -> Conv3x3 ->
  Conv2d), then the disparity heads of scales 0..3 (``decoder.<10+s>.conv.{weight,bias}``);
- ``pose_encoder.pth``: the pose encoder (keys ``encoder.<torchvision name>``, first convolution
  over 3N channels);
- ``pose.pth``: the pose decoder, a ``ModuleList`` named ``net``: ``net.0`` squeeze (1x1),
  ``net.1``, ``net.2`` (3x3), ``net.3`` the 1x1 output over ``6 * m`` channels, ``m`` the poses
  predicted. The DiPE authors' decoder (``networks/pose_decoder.py``, built in their
  ``evaluate_kitti.py`` as ``PoseDecoder(num_ch_enc, num_poses, 1)``) has ``m = 1`` for pairs and
  ``m = N - 1`` for an N-frame input: that is what ``save_authors_checkpoint`` writes. Monodepth2's
  own pair decoder has ``m = 2`` and uses only the first six channels: ``load_authors_checkpoint``
  reads both, keeping the first ``6 * m`` channels.

Checked against the authors' ``networks/depth_decoder.py`` and ``pose_decoder.py``: the block
order above, the decoder channel widths (16, 32, 64, 128, 256), nearest upsampling, and the pose
decoder's spatial mean x 0.01 viewed as ``(B, m, 1, 6)``, axis-angle first. The mapping is the
explicit tables :data:`DEPTH_DECODER_KEYS` and :data:`POSE_DECODER_KEYS`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import torch

from dipe.io import atomic_torch_save, load_checkpoint
from dipe.nets.depth import DepthDecoder, DepthNet
from dipe.nets.pose import PoseDecoder, PoseNet
from dipe.nets.resnet import ResnetEncoder

__all__ = ["DEPTH_DECODER_KEYS", "POSE_DECODER_KEYS", "AUTHORS_FILES", "load_authors_checkpoint",
           "save_authors_checkpoint"]

AUTHORS_FILES = ("encoder.pth", "depth.pth", "pose_encoder.pth", "pose.pth")

# authors' module prefix -> ours (each followed by ".weight" / ".bias")
DEPTH_DECODER_KEYS: tuple[tuple[str, str], ...] = (
    ("decoder.0.conv.conv", "decoder.stages.4.reduce.conv"),
    ("decoder.1.conv.conv", "decoder.stages.4.fuse.conv"),
    ("decoder.2.conv.conv", "decoder.stages.3.reduce.conv"),
    ("decoder.3.conv.conv", "decoder.stages.3.fuse.conv"),
    ("decoder.4.conv.conv", "decoder.stages.2.reduce.conv"),
    ("decoder.5.conv.conv", "decoder.stages.2.fuse.conv"),
    ("decoder.6.conv.conv", "decoder.stages.1.reduce.conv"),
    ("decoder.7.conv.conv", "decoder.stages.1.fuse.conv"),
    ("decoder.8.conv.conv", "decoder.stages.0.reduce.conv"),
    ("decoder.9.conv.conv", "decoder.stages.0.fuse.conv"),
    ("decoder.10.conv", "decoder.heads.0.conv"),
    ("decoder.11.conv", "decoder.heads.1.conv"),
    ("decoder.12.conv", "decoder.heads.2.conv"),
    ("decoder.13.conv", "decoder.heads.3.conv"),
)
POSE_DECODER_KEYS: tuple[tuple[str, str], ...] = (
    ("net.0", "decoder.squeeze"),
    ("net.1", "decoder.conv0"),
    ("net.2", "decoder.conv1"),
    ("net.3", "decoder.out"),
)
_META_KEYS = ("height", "width", "use_stereo")


def _encoder_from_authors(state: Mapping[str, Any], source: Path) -> ResnetEncoder:
    tv = {k[len("encoder."):]: v for k, v in state.items()
          if isinstance(k, str) and k.startswith("encoder.") and isinstance(v, torch.Tensor)}
    if "conv1.weight" not in tv:
        raise ValueError(f"{source}: no 'encoder.conv1.weight'; not an encoder in the authors' layout")
    layers = 50 if "layer1.0.conv3.weight" in tv else 18
    in_ch = tv["conv1.weight"].shape[1]
    if in_ch % 3:
        raise ValueError(f"{source}: first convolution over {in_ch} channels, not a multiple of 3")
    encoder = ResnetEncoder(layers, in_ch // 3)
    encoder.load_pretrained(tv, source=str(source))
    return encoder


def _map_state(state: Mapping[str, Any], table, source: Path, own: Mapping[str, torch.Tensor],
               skip_missing: bool = False) -> dict[str, torch.Tensor]:
    mapped = {}
    for theirs, ours in table:
        for leaf in ("weight", "bias"):
            key, target = f"{theirs}.{leaf}", f"{ours}.{leaf}"
            if target not in own:
                continue  # e.g. a head of a scale this model does not predict
            if key not in state:
                if skip_missing:
                    continue
                raise ValueError(f"{source}: key {key!r} missing (authors' layout)")
            value = state[key]
            if tuple(value.shape) != tuple(own[target].shape):
                raise ValueError(f"{source}: key {key!r} has shape {tuple(value.shape)}, expected "
                                 f"{tuple(own[target].shape)}")
            mapped[target] = value
    return mapped


def load_authors_checkpoint(folder: str | Path, method: Any = None):
    """Load a checkpoint folder in the authors' (Monodepth2) layout -> :class:`dipe.nets.Models`
    with ``.depth``, ``.pose`` (None without ``pose_encoder.pth``/``pose.pth``), ``.height``,
    ``.width`` (the training resolution stored in ``encoder.pth``).

    The encoder depth (18/50) and the pose network's frame count are read from the weights;
    ``method`` (a ``MethodConfig``, optional) gives ``num_scales`` (default 4), ``min_depth``,
    ``max_depth`` (0.1, 100) and ``pose_input`` (how a 2-frame pose network is fed; default
    "pairs"; N > 2 frames implies "all")."""
    from dipe.nets import Models  # late import: the package imports this module

    num_scales = int(getattr(method, "num_scales", 4))
    min_depth = float(getattr(method, "min_depth", 0.1))
    max_depth = float(getattr(method, "max_depth", 100.0))
    pose_input = getattr(method, "pose_input", "pairs")

    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: no such checkpoint folder")
    enc_path, dec_path = folder / "encoder.pth", folder / "depth.pth"
    enc_state = load_checkpoint(enc_path)
    dec_state = load_checkpoint(dec_path)
    encoder = _encoder_from_authors(enc_state, enc_path)
    depth = DepthNet(encoder, DepthDecoder(encoder.num_ch_enc, scales=range(num_scales)),
                     min_depth, max_depth)
    own = depth.state_dict()
    mapped = _map_state(dec_state, DEPTH_DECODER_KEYS, dec_path, own)
    mapped.update({f"encoder.{k}": v for k, v in encoder.state_dict().items()})
    depth.load_state_dict(mapped, strict=True)
    height = int(enc_state["height"]) if "height" in enc_state else None
    width = int(enc_state["width"]) if "width" in enc_state else None

    pose = None
    pose_enc_path, pose_dec_path = folder / "pose_encoder.pth", folder / "pose.pth"
    if pose_enc_path.is_file() and pose_dec_path.is_file():
        pose_encoder = _encoder_from_authors(load_checkpoint(pose_enc_path), pose_enc_path)
        pose_state = load_checkpoint(pose_dec_path)
        n = pose_encoder.num_input_images
        outputs = 1 if (n == 2 and pose_input == "pairs") else n - 1
        if "net.3.weight" not in pose_state:
            raise ValueError(f"{pose_dec_path}: key 'net.3.weight' missing (authors' layout)")
        pose_state = dict(pose_state)
        for leaf in ("weight", "bias"):  # keep the channels of the outputs we use (see above)
            value = pose_state[f"net.3.{leaf}"]
            if value.shape[0] < 6 * outputs or value.shape[0] % 6:
                raise ValueError(f"{pose_dec_path}: 'net.3.{leaf}' has {value.shape[0]} output "
                                 f"channels; need a multiple of 6 and at least {6 * outputs}")
            pose_state[f"net.3.{leaf}"] = value[: 6 * outputs]
        pose = PoseNet(pose_encoder, PoseDecoder(pose_encoder.num_ch_enc[-1], outputs))
        own = pose.state_dict()
        mapped = _map_state(pose_state, POSE_DECODER_KEYS, pose_dec_path, own)
        mapped.update({f"encoder.{k}": v for k, v in pose_encoder.state_dict().items()})
        pose.load_state_dict(mapped, strict=True)
    return Models(depth=depth, pose=pose, height=height, width=width)


def save_authors_checkpoint(models, folder: str | Path, height: int, width: int,
                            use_stereo: bool = False) -> Path:
    """Write ``models`` (a :class:`dipe.nets.Models` with a :class:`DepthNet`) as an authors'-layout
    folder (``encoder.pth``, ``depth.pth`` and, with a pose network, ``pose_encoder.pth``,
    ``pose.pth``, its output over 6 channels per predicted pose as the DiPE authors' decoder: 6
    for pairs). Depth heads must cover scales 0..3, as in the released models."""
    folder = Path(folder)
    depth = models.depth
    if not isinstance(depth, DepthNet) or depth.decoder.scales != [0, 1, 2, 3]:
        raise ValueError("save_authors_checkpoint: needs a DepthNet with heads at scales 0..3")
    state = depth.state_dict()
    encoder = {f"encoder.{k}": v for k, v in depth.encoder.state_dict().items()}
    encoder.update(height=int(height), width=int(width), use_stereo=bool(use_stereo))
    decoder = {f"{theirs}.{leaf}": state[f"{ours}.{leaf}"]
               for theirs, ours in DEPTH_DECODER_KEYS for leaf in ("weight", "bias")}
    atomic_torch_save(encoder, folder / "encoder.pth")
    atomic_torch_save(decoder, folder / "depth.pth")
    if models.pose is not None:
        pose_state = models.pose.state_dict()
        atomic_torch_save({f"encoder.{k}": v for k, v in models.pose.encoder.state_dict().items()},
                          folder / "pose_encoder.pth")
        pose = {f"{theirs}.{leaf}": pose_state[f"{ours}.{leaf}"]
                for theirs, ours in POSE_DECODER_KEYS for leaf in ("weight", "bias")}
        atomic_torch_save(pose, folder / "pose.pth")
    return folder
