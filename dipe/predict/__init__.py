"""Depth for your own images and videos: ``python -m dipe predict`` and ``dipe.predict(...)``.

    import dipe.predict
    depths = dipe.predict("photo.jpg", checkpoint="runs/mini/dipe/checkpoints/last.pt")

``dipe.predict(inputs, checkpoint, out=None, ...)`` (this module is callable; the same function
is ``dipe.predict.predict``) returns the depth maps, (H0,W0) float32 at each image's own size, in
input order (every frame of a video); with ``out`` it also writes the files of
``dipe.predict.run``. Modules: ``model`` (checkpoints -> a ``Predictor``), ``run`` (inputs,
outputs), ``cli``.

Depends on ``config``, ``io``, ``data`` and ``nets``.
"""

from __future__ import annotations

import sys
import types
import warnings
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from dipe.predict.model import Predictor, load_predictor
from dipe.predict.run import InputItem, PredictionSummary, expand_inputs, iter_frames, predict_to_folder

__all__ = ["predict", "load_predictor", "Predictor", "predict_to_folder", "PredictionSummary"]


def predict(inputs: Any, checkpoint: str | Path | Predictor, out: str | Path | None = None, *,
            device: str | None = None, percentile: float = 95.0, cmap: str = "magma",
            progress: bool = False) -> list[np.ndarray]:
    """Depth maps of ``inputs``: a path (image, folder, video), an (H,W,3) uint8 RGB array, or a
    list of those. ``checkpoint``: a path ``load_predictor`` accepts, or a loaded Predictor.

    Returns one (H0,W0) float32 depth per image / video frame, in order. An unreadable or missing
    input raises a DataError naming it; files of a folder that are not images or videos are named in
    a warning (in ``predict.json`` with ``out``). With ``out``, the files are written as well (see
    ``dipe.predict.run``)."""
    from dipe.data.errors import DataError
    from dipe.errors import DipeInputError

    predictor = checkpoint if isinstance(checkpoint, Predictor) else load_predictor(checkpoint, device)
    entries = list(inputs) if isinstance(inputs, (list, tuple)) else [inputs]
    if out is not None:
        if any(isinstance(e, np.ndarray) for e in entries):
            raise DipeInputError("predict: with out=..., give paths (arrays have no names to write)")
        summary = predict_to_folder(predictor, entries, out, percentile=percentile, cmap=cmap,
                                    progress=progress, keep=True)
        if summary.failed:
            raise DataError(summary.message())
        return summary.depths
    depths: list[np.ndarray] = []
    for entry in entries:
        if isinstance(entry, np.ndarray):
            depths.extend(predictor.depth([entry]))
            continue
        items, ignored, missing = expand_inputs([entry])
        if missing:
            raise DataError(f"{missing[0][0]}: {missing[0][1]}")
        if ignored:
            warnings.warn(f"{entry}: ignored {len(ignored)} file(s) that are not images or videos: "
                          + ", ".join(p.name for p in ignored), stacklevel=2)
        for item in items:
            for frame in iter_frames(item):
                depths.extend(predictor.depth([frame]))
    return depths


class _CallableModule(types.ModuleType):
    """Lets ``dipe.predict(...)`` call :func:`predict` while ``dipe.predict.*`` stays a package."""

    def __call__(self, *args: Any, **kwargs: Any) -> list[np.ndarray]:
        return predict(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
