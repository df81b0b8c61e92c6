"""The data of the paper's Fig. 3: for one fixed validation sample, the photometric-error maps and
the outlier bounds at a few points of training.

``<run_dir>/snapshots/pe_epoch<EEE>.npz`` (EEE = completed epochs, 000 before training) holds
``errors`` (S,H,W) float32 scale-0 photometric error per source map, ``mu``, ``sigma`` (the mean and
standard deviation over all source maps of the sample), ``bounds`` (2,) = (mu - l sigma,
mu + u sigma), ``lower``/``upper`` (l, u), ``sources`` (source names), ``epoch``, ``step``, ``index``
(the sample's index in the validation split).
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import torch

from dipe.io import atomic_write_bytes

__all__ = ["snapshot_path", "photometric_snapshot", "save_snapshot", "load_snapshot"]


def snapshot_path(run_dir: str | Path, epoch: int) -> Path:
    return Path(run_dir) / "snapshots" / f"pe_epoch{epoch:03d}.npz"


@torch.no_grad()
def photometric_snapshot(module: Any, batch: Mapping[str, Any], lower: float,
                         upper: float) -> dict[str, np.ndarray]:
    """Photometric errors of the first sample of ``batch`` under ``module`` (eval mode).

    The bounds are the objective's own (``ObjectiveOutput.bounds``); should it give none, they are
    computed here from its error maps with the same rule (mu, sigma over all source maps)."""
    was_training = module.training
    module.eval()
    try:
        output = module(batch, outlier_enabled=True)
    finally:
        module.train(was_training)
    errors = output.errors[0].detach().float().cpu()  # (S,H,W)
    mu = getattr(output, "mu", None)
    sigma = getattr(output, "sigma", None)
    mu = float(mu[0]) if mu is not None else float(errors.mean())
    sigma = float(sigma[0]) if sigma is not None else float(errors.std())
    bounds = getattr(output, "bounds", None)
    bounds = (bounds[0].detach().double().cpu().numpy() if bounds is not None
              else np.array([mu - lower * sigma, mu + upper * sigma]))
    sources = [str(s) for s in (getattr(output, "source_ids", None)
                                or getattr(module, "source_names", []))]
    data = {
        "errors": errors.numpy().astype(np.float32),
        "mu": np.float64(mu),
        "sigma": np.float64(sigma),
        "bounds": np.asarray(bounds, dtype=np.float64),
        "lower": np.float64(lower),
        "upper": np.float64(upper),
    }
    if len(sources) == errors.shape[0]:
        data["sources"] = np.array(sources)
    return data


def save_snapshot(run_dir: str | Path, epoch: int, step: int, index: int,
                  data: Mapping[str, np.ndarray]) -> Path:
    """Write one snapshot atomically (see the module docstring)."""
    buffer = io.BytesIO()
    np.savez_compressed(buffer, epoch=np.int64(epoch), step=np.int64(step), index=np.int64(index),
                        **data)
    return atomic_write_bytes(snapshot_path(run_dir, epoch), buffer.getvalue())


def load_snapshot(path: str | Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as npz:
        return {key: npz[key] for key in npz.files}
