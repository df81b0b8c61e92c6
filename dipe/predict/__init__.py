"""Depth for your own images and videos: ``python -m dipe predict`` and ``dipe.predict(...)``.

    import dipe.predict
    depths = dipe.predict("photo.jpg", checkpoint="runs/mini/dipe/checkpoints/last.pt")

``dipe.predict(inputs, checkpoint, out=None, ...)`` (this module is callable; the same function
is ``dipe.predict.predict``) returns the depth maps, (H0,W0) float32 at each image's own size, in
input order (every frame of a video); with ``out`` it also writes the files of
``dipe.predict.run``. ``checkpoint`` may also be a model of ``python -m dipe export``
(``depth.onnx`` / ``depth.pt`` with its JSON beside it). Frames go through the network in batches
(``batch_size``, by default sized to the machine: ``dipe.predict.batch``). Modules: ``model``
(checkpoints -> a ``Predictor``), ``exported`` (exported models -> an ``ExportedPredictor``),
``batch``, ``run`` (inputs, outputs), ``figure``, ``cli``.

Depends on ``config``, ``io``, ``data`` and ``nets``.
"""

from __future__ import annotations

import sys
import types
import warnings
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from dipe.predict.exported import ExportedPredictor, load_exported, sidecar_path
from dipe.predict.model import Predictor, load_predictor
from dipe.predict.run import InputItem, PredictionSummary, expand_inputs, iter_frames, predict_to_folder

__all__ = ["predict", "load_predictor", "load_exported", "Predictor", "ExportedPredictor",
           "predict_to_folder", "PredictionSummary"]


def _load(checkpoint: str | Path, device: str | None) -> Predictor | ExportedPredictor:
    path = Path(checkpoint)
    if path.suffix == ".onnx" or (path.is_file() and sidecar_path(path).is_file()):
        return load_exported(path, device)
    return load_predictor(path, device)


def predict(inputs: Any, checkpoint: str | Path | Predictor | ExportedPredictor, out: str | Path | None = None, *,
            device: str | None = None, percentile: float = 95.0, cmap: str = "magma",
            progress: bool = False, batch_size: int | None = None, recursive: bool = False) -> list[np.ndarray]:
    """Depth maps of ``inputs``: a path (image, folder, video), an (H,W,3) uint8 RGB array, or a
    list of those. ``checkpoint``: a path ``load_predictor`` accepts, an exported model (a
    ``.onnx``, or a ``.pt`` with its export JSON beside it), or a loaded (Exported)Predictor.

    Returns one (H0,W0) float32 depth per image / video frame, in order. An unreadable or missing
    input raises a DataError naming it; files of a folder that are not images or videos (and its
    subfolders, unless ``recursive``) are named in a warning (in ``predict.json`` with ``out``). With ``out``, the files are written as well (see
    ``dipe.predict.run``)."""
    from dipe.data.errors import DataError
    from dipe.errors import DipeInputError

    from dipe.predict.batch import batched, default_batch_size

    predictor = checkpoint if isinstance(checkpoint, (Predictor, ExportedPredictor)) else _load(checkpoint, device)
    entries = list(inputs) if isinstance(inputs, (list, tuple)) else [inputs]
    if out is not None:
        if any(isinstance(e, np.ndarray) for e in entries):
            raise DipeInputError("predict: with out=..., give paths (arrays have no names to write)")
        summary = predict_to_folder(predictor, entries, out, percentile=percentile, cmap=cmap,
                                    progress=progress, keep=True, batch_size=batch_size, recursive=recursive)
        if summary.failed:
            raise DataError(summary.message())
        return summary.depths
    if batch_size is None:
        batch_size = default_batch_size(predictor.height, predictor.width, str(predictor.device))

    def frames():
        for entry in entries:
            if isinstance(entry, np.ndarray):
                yield entry
                continue
            items, ignored, missing = expand_inputs([entry], recursive)
            if missing:
                raise DataError(f"{missing[0][0]}: {missing[0][1]}")
            if ignored:
                warnings.warn(f"{entry}: ignored {len(ignored)} file(s) or folder(s) that are not images or videos: "
                              + ", ".join(p.name for p in ignored), stacklevel=3)
            for item in items:
                yield from iter_frames(item)

    depths: list[np.ndarray] = []
    for chunk in batched(frames(), batch_size):
        depths.extend(predictor.depth(chunk))
    return depths


class _CallableModule(types.ModuleType):
    """Lets ``dipe.predict(...)`` call :func:`predict` while ``dipe.predict.*`` stays a package."""

    def __call__(self, *args: Any, **kwargs: Any) -> list[np.ndarray]:
        return predict(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
