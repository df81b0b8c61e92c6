"""Pretraining: the encoder learns semantic segmentation of the training split; the result is a
torchvision-layout encoder state dict that ``train.weights`` can name.

Writes into ``<paths.runs>/<profile>/pretrain/``:

- ``encoder.pt``: the encoder's state dict (weights and BatchNorm statistics, torchvision names),
  written atomically, loadable with ``torch.load(weights_only=True)`` and by
  :func:`dipe.nets.build_models` (``train.weights: runs/<profile>/pretrain/encoder.pt``);
- ``decoder.pt`` (``pretrain.head: decoder`` only): the U-Net decoder's five levels
  (``DepthDecoder.stages_state_dict``, no head), written the same way, which
  ``train.decoder_weights: runs/<profile>/pretrain/decoder.pt`` names;
- ``metrics.json``: settings, loss curve, and pixel accuracy / mean IoU on the validation split;
  file names relative to the folder and no wall time, so that a rerun on the same machine writes
  the same bytes (the folder is the DVC output every training depends on).
"""

from __future__ import annotations

import io
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from torch.utils.data import DataLoader, Subset

from dipe.config import Config, to_dict
from dipe.io import atomic_write_bytes, atomic_write_json
from dipe.nets import ResnetEncoder
from dipe.pretrain.data import CITYSCAPES_TRAIN_IDS, IGNORE, SegmentationFrames
from dipe.pretrain.model import SegmentationNet
from dipe.optim import adam

__all__ = ["PretrainResult", "pretrain", "pretrain_paths", "segmentation_scores"]

NUM_CLASSES = len(CITYSCAPES_TRAIN_IDS)


@dataclass(frozen=True)
class PretrainResult:
    encoder: str
    decoder: str | None
    steps: int
    seconds: float
    final_loss: float
    pixel_accuracy: float
    mean_iou: float
    losses: list[float] = field(default_factory=list)  # mean loss per log window


def pretrain_paths(cfg: Config) -> dict[str, Path]:
    folder = Path(cfg.base_dir) / cfg.paths.runs / cfg.profile / "pretrain"
    return {"dir": folder, "encoder": folder / "encoder.pt", "decoder": folder / "decoder.pt",
            "metrics": folder / "metrics.json"}


def segmentation_scores(confusion: np.ndarray) -> tuple[float, float]:
    """(C,C) confusion counts (rows: truth, columns: prediction) -> (pixel accuracy, mean IoU over
    the classes that occur in the truth or the prediction)."""
    total = confusion.sum()
    accuracy = float(np.trace(confusion) / total) if total else float("nan")
    inter = np.diag(confusion).astype(np.float64)
    union = confusion.sum(0) + confusion.sum(1) - inter
    present = union > 0
    miou = float((inter[present] / union[present]).mean()) if present.any() else float("nan")
    return accuracy, miou


def _confusion(net: SegmentationNet, loader: DataLoader) -> np.ndarray:
    confusion = np.zeros((NUM_CLASSES, NUM_CLASSES), dtype=np.int64)
    net.eval()
    with torch.no_grad():
        for image, target in loader:
            pred = net(image).argmax(1)
            keep = target != IGNORE
            index = target[keep] * NUM_CLASSES + pred[keep]
            confusion += np.bincount(index.numpy(), minlength=NUM_CLASSES ** 2).reshape(
                NUM_CLASSES, NUM_CLASSES)
    net.train()
    return confusion


def _save_state(state: dict[str, torch.Tensor], path: Path) -> None:
    buffer = io.BytesIO()
    torch.save(state, buffer)
    atomic_write_bytes(path, buffer.getvalue())


def pretrain(cfg: Config, progress: bool = True) -> PretrainResult:
    """Train the segmentation network of ``cfg.pretrain`` and write its encoder (see module)."""
    settings = cfg.pretrain
    paths = pretrain_paths(cfg)
    started = time.perf_counter()
    torch.manual_seed(settings.seed)
    net = SegmentationNet(ResnetEncoder(int(cfg.method.encoder_layers), 1), NUM_CLASSES,
                          head=settings.head)
    optimizer = adam(net.parameters(), lr=settings.learning_rate)
    train_set = SegmentationFrames(cfg, "train")
    val_set = SegmentationFrames(cfg, "val")
    stride = max(1, len(val_set) // settings.val_max_samples)
    val_loader = DataLoader(Subset(val_set, list(range(0, len(val_set), stride))[:settings.val_max_samples]),
                            batch_size=settings.batch_size)
    generator = torch.Generator().manual_seed(settings.seed)
    order: list[int] = []
    losses, window = [], []
    net.train()
    for step in range(settings.steps):
        while len(order) < settings.batch_size:
            order += torch.randperm(len(train_set), generator=generator).tolist()
        batch, order = order[:settings.batch_size], order[settings.batch_size:]
        images, targets = zip(*(train_set[i] for i in batch))
        image, target = torch.stack(images), torch.stack(targets)
        if settings.flip:
            flip = torch.rand(len(batch), generator=generator) < 0.5
            image[flip], target[flip] = image[flip].flip(-1), target[flip].flip(-1)
        loss = F.cross_entropy(net(image), target, ignore_index=IGNORE)
        if not torch.isfinite(loss):
            raise FloatingPointError(f"pretraining: the loss is {float(loss)} at step {step + 1}")
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        window.append(float(loss.detach()))
        if (step + 1) % settings.log_every == 0 or step + 1 == settings.steps:
            losses.append(float(np.mean(window)))
            window = []
            if progress:
                print(f"[pretrain {cfg.profile}] step {step + 1}/{settings.steps}: "
                      f"cross-entropy {losses[-1]:.4f}", flush=True)
    accuracy, miou = segmentation_scores(_confusion(net, val_loader))
    _save_state(net.encoder.state_dict(), paths["encoder"])
    if settings.head == "decoder":
        _save_state(net.decoder.stages_state_dict(), paths["decoder"])
    elif paths["decoder"].exists():
        paths["decoder"].unlink()  # a skip-head run leaves no stale decoder behind
    result = PretrainResult(encoder=str(paths["encoder"]),
                            decoder=str(paths["decoder"]) if settings.head == "decoder" else None,
                            steps=settings.steps,
                            seconds=time.perf_counter() - started, final_loss=losses[-1],
                            pixel_accuracy=accuracy, mean_iou=miou, losses=losses)
    recorded = {**asdict(result), "encoder": paths["encoder"].name,
                "decoder": paths["decoder"].name if result.decoder else None}
    recorded.pop("seconds")
    atomic_write_json(paths["metrics"], {**recorded, "config": to_dict(cfg.pretrain),
                                         "train_frames": len(train_set), "val_frames": len(val_loader.dataset)})
    if progress:
        print(f"[pretrain {cfg.profile}] done in {result.seconds:.1f} s: val pixel accuracy "
              f"{accuracy:.3f}, mean IoU {miou:.3f} -> {paths['encoder']}"
              + (f", {paths['decoder']}" if result.decoder else ""), flush=True)
    return result
