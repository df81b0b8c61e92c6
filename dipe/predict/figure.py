"""A figure of predictions: a few frames of an input and their colour-mapped disparity
(``python -m dipe predict ... --figure PATH``; the README's "Your own data" figure)."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from dipe.data.errors import DataError
from dipe.predict.run import colour_disparity, expand_inputs, iter_frames

__all__ = ["prediction_figure"]


def _pick(count: int, total: int) -> list[int]:
    return sorted({int(round(i)) for i in np.linspace(0, total - 1, min(count, total))})


def prediction_figure(predictor: Any, inputs: Sequence[str | Path], out: str | Path, count: int = 3,
                      percentile: float = 95.0, cmap: str = "magma", title: str = "") -> Path:
    """A PNG with ``count`` evenly spread frames of ``inputs`` (all frames of all inputs, in
    order), one row each: the frame | its disparity (``colour_disparity``). Returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dipe.io import atomic_write_bytes

    items, _, missing = expand_inputs(inputs)
    if missing:
        raise DataError(f"{missing[0][0]}: {missing[0][1]}")
    frames = [(item.name, k, frame) for item in items for k, frame in enumerate(iter_frames(item))]
    if not frames:
        raise DataError(f"{', '.join(map(str, inputs))}: no frames to show")
    chosen = [frames[i] for i in _pick(count, len(frames))]
    height, width = chosen[0][2].shape[:2]
    fig, axes = plt.subplots(len(chosen), 2, figsize=(2 * 4.0, len(chosen) * 4.0 * height / width + 0.5),
                             squeeze=False)
    for row, (name, k, frame) in zip(axes, chosen):
        depth = predictor.depth([frame])[0]
        row[0].imshow(frame)
        row[1].imshow(colour_disparity(1.0 / depth, percentile, cmap))
        row[0].set_ylabel(f"{name} #{k}", fontsize=7)
        for ax in row:
            ax.set_xticks([])
            ax.set_yticks([])
    axes[0][0].set_title("frame", fontsize=9)
    axes[0][1].set_title(f"predicted disparity ({cmap}, to the {percentile:g}th percentile)", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    return atomic_write_bytes(Path(out), buffer.getvalue())
