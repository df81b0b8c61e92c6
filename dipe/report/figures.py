"""The paper's figures: Fig. 3 (the photometric-error distribution during training) and the
qualitative depth grids of Figs. 4, 5 and 7.

Builders take arrays and return a ``matplotlib.figure.Figure`` (no pyplot state, any backend);
:func:`save_figure` writes one atomically. The Fig. 3 data are the trainer's snapshots,
``<run_dir>/snapshots/pe_epoch<EEE>.npz`` (see ``dipe.train.snapshots``): ``errors`` (S,H,W),
``mu``, ``sigma``, ``bounds`` (2,) = (mu - l sigma, mu + u sigma), ``lower``, ``upper``, ``epoch``.
"""

from __future__ import annotations

import io
import re
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from matplotlib import style as mpl_style
from matplotlib.figure import Figure

from dipe.io import atomic_write_bytes

__all__ = [
    "FIG3_FILENAME",
    "ErrorSnapshot",
    "snapshot_from_arrays",
    "find_snapshots",
    "load_snapshots",
    "error_distribution_figure",
    "save_figure",
    "save_fig3",
    "GridSample",
    "disparity_image",
    "depth_grid_figure",
]

FIG3_FILENAME = "fig3_error_distribution.png"
_STYLE = "seaborn-v0_8-whitegrid"
_SNAPSHOT_RE = re.compile(r"pe_epoch(\d+)\.npz$")


# ------------------------------------------------------------------------------------------
# Fig. 3: the photometric-error distribution
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ErrorSnapshot:
    """One point of training: ``errors`` (S,H,W) the scale-0 photometric error of each source map
    of the sample, ``mu``/``sigma`` over all of them, ``bounds`` (lower, upper) of the outlier
    mask, ``label`` (e.g. "before training"), ``lower``/``upper`` the factors l and u."""

    errors: np.ndarray
    mu: float
    sigma: float
    bounds: tuple[float, float]
    label: str
    lower: float = 1.0
    upper: float = 0.5
    epoch: int | None = None


def snapshot_from_arrays(data: Mapping[str, Any], label: str | None = None,
                         source: str = "snapshot") -> ErrorSnapshot:
    """An :class:`ErrorSnapshot` from the trainer's npz arrays (``source`` names it in errors)."""
    for key in ("errors", "mu", "sigma", "bounds"):
        if key not in data:
            raise ValueError(f"{source}: missing array {key!r} (has {sorted(data)})")
    errors = np.asarray(data["errors"], dtype=np.float32)
    if errors.ndim == 2:
        errors = errors[None]
    if errors.ndim != 3:
        raise ValueError(f"{source}: 'errors' must be (S,H,W), got shape {errors.shape}")
    bounds = np.asarray(data["bounds"], dtype=np.float64).reshape(-1)
    if bounds.size != 2:
        raise ValueError(f"{source}: 'bounds' must hold 2 values, got {bounds.size}")
    epoch = int(data["epoch"]) if "epoch" in data else None
    if label is None:
        label = "before training" if epoch == 0 else (f"after epoch {epoch}" if epoch else source)
    return ErrorSnapshot(
        errors=errors, mu=float(data["mu"]), sigma=float(data["sigma"]),
        bounds=(float(bounds[0]), float(bounds[1])), label=label,
        lower=float(data.get("lower", 1.0)), upper=float(data.get("upper", 0.5)), epoch=epoch)


def find_snapshots(run_dir: str | Path) -> list[Path]:
    """``<run_dir>/snapshots/pe_epoch*.npz`` sorted by epoch."""
    folder = Path(run_dir) / "snapshots"
    if not folder.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in folder.iterdir() if (m := _SNAPSHOT_RE.search(p.name))]
    return [p for _, p in sorted(found)]


def load_snapshots(run_dir: str | Path) -> list[ErrorSnapshot]:
    """Every snapshot of a run, labelled "before training", "after epoch N", and the last
    "end of training (epoch N)"."""
    paths = find_snapshots(run_dir)
    snapshots = []
    for i, path in enumerate(paths):
        with np.load(path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
        snap = snapshot_from_arrays(data, source=str(path))
        if i == len(paths) - 1 and len(paths) > 1 and snap.epoch:
            snap = ErrorSnapshot(**{**snap.__dict__, "label": f"end of training (epoch {snap.epoch})"})
        snapshots.append(snap)
    return snapshots


def _finite_values(errors: np.ndarray) -> np.ndarray:
    values = np.asarray(errors, dtype=np.float64).ravel()
    return values[np.isfinite(values)]


def error_distribution_figure(snapshots: Sequence[ErrorSnapshot], bins: int = 80,
                              width_per_panel: float = 4.0) -> Figure:
    """Fig. 3: one histogram panel per snapshot (a shared error axis), with the outlier bounds
    μ − lσ and μ + uσ as vertical lines and the share of pixels between them.

    ``snapshots``: in training order (e.g. before training, an early epoch, the end).
    """
    if not snapshots:
        raise ValueError("error_distribution_figure: no snapshots given")
    values = [_finite_values(s.errors) for s in snapshots]
    for snap, v in zip(snapshots, values):
        if v.size == 0:
            raise ValueError(f"snapshot {snap.label!r}: no finite photometric error values")
    top = max(max(float(v.max()) for v in values),
              max(s.bounds[1] for s in snapshots)) * 1.02
    edges = np.linspace(0.0, top if top > 0 else 1.0, bins + 1)
    with mpl_style.context(_STYLE):
        fig = Figure(figsize=(width_per_panel * len(snapshots), 3.2), layout="constrained")
        axes = fig.subplots(1, len(snapshots), sharex=True, squeeze=False)[0]
        for ax, snap, v in zip(axes, snapshots, values):
            ax.hist(v, bins=edges, density=True, color="#4c72b0", alpha=0.85)
            lo, hi = snap.bounds
            kept = float(np.mean((v > lo) & (v < hi)))
            ax.axvline(lo, color="#dd8452", linestyle="--", linewidth=1.5,
                       label=f"μ − {snap.lower:g}σ = {lo:.3f}")
            ax.axvline(hi, color="#c44e52", linestyle="--", linewidth=1.5,
                       label=f"μ + {snap.upper:g}σ = {hi:.3f}")
            ax.axvline(snap.mu, color="0.3", linestyle=":", linewidth=1.0, label=f"μ = {snap.mu:.3f}")
            ax.set_title(f"{snap.label}\n{kept:.0%} of pixels between the bounds", fontsize=10)
            ax.set_xlabel("photometric error PE")
            ax.legend(fontsize=8, loc="upper right")
        axes[0].set_ylabel("density")
    return fig


def save_figure(fig: Figure, path: str | Path, dpi: int = 150) -> Path:
    """Write ``fig`` as PNG (or the suffix's format) atomically."""
    path = Path(path)
    buffer = io.BytesIO()
    fig.savefig(buffer, format=path.suffix.lstrip(".") or "png", dpi=dpi)
    return atomic_write_bytes(path, buffer.getvalue())


def save_fig3(snapshots: Sequence[ErrorSnapshot], results_dir: str | Path) -> Path:
    """Fig. 3 to ``<results_dir>/figures/fig3_error_distribution.png``."""
    return save_figure(error_distribution_figure(snapshots),
                       Path(results_dir) / "figures" / FIG3_FILENAME)


# ------------------------------------------------------------------------------------------
# Figs. 4, 5, 7: qualitative depth grids
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GridSample:
    """One column of a depth grid: ``image`` (H,W,3) uint8 or [0,1] float, ``gt`` (H0,W0) metres
    with 0 = none (or None), ``predictions`` label -> (h,w) depth in metres, ``name``."""

    image: np.ndarray
    predictions: Mapping[str, np.ndarray]
    gt: np.ndarray | None = None
    name: str = ""


def disparity_image(depth: np.ndarray, percentile: float = 95.0) -> np.ndarray:
    """(H,W) float in [0,1]: ``1/depth`` normalised by its ``percentile`` (invalid depth -> 0), the
    usual way to show a depth map so that near structures stand out."""
    depth = np.asarray(depth, dtype=np.float64)
    disparity = np.zeros_like(depth)
    valid = np.isfinite(depth) & (depth > 0)
    disparity[valid] = 1.0 / depth[valid]
    if not valid.any():
        return disparity
    scale = np.percentile(disparity[valid], percentile)
    return np.clip(disparity / scale, 0.0, 1.0) if scale > 0 else disparity


def _spread(gt: np.ndarray, radius: int) -> np.ndarray:
    """Sparse depth (H,W) made visible: each pixel takes the nearest depth (largest disparity) of
    its neighbours within ``radius``; pixels with no neighbour holding GT stay 0."""
    disparity = np.where(gt > 0, 1.0 / np.where(gt > 0, gt, 1.0), 0.0)
    out = disparity.copy()
    height, width = disparity.shape
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            shifted = np.zeros_like(disparity)
            ys, yd = slice(max(dy, 0), height + min(dy, 0)), slice(max(-dy, 0), height + min(-dy, 0))
            xs, xd = slice(max(dx, 0), width + min(dx, 0)), slice(max(-dx, 0), width + min(-dx, 0))
            shifted[yd, xd] = disparity[ys, xs]
            out = np.maximum(out, shifted)
    return np.where(out > 0, 1.0 / np.where(out > 0, out, 1.0), 0.0)


def depth_grid_figure(samples: Sequence[GridSample], cmap: str = "magma",
                      gt_radius: int = 1, panel_width: float = 3.6) -> Figure:
    """A grid of rows (image, ground truth if any sample has one, one row per prediction label, in
    the first sample's order) by columns (samples); depth shown as normalised disparity."""
    if not samples:
        raise ValueError("depth_grid_figure: no samples given")
    labels = list(samples[0].predictions)
    for sample in samples[1:]:
        if list(sample.predictions) != labels:
            raise ValueError(f"sample {sample.name!r}: predictions {list(sample.predictions)} "
                             f"differ from the first sample's {labels}")
    with_gt = any(s.gt is not None for s in samples)
    row_names = ["image"] + (["ground truth"] if with_gt else []) + labels
    h, w = np.asarray(samples[0].image).shape[:2]
    panel_height = panel_width * h / max(w, 1)
    fig = Figure(figsize=(panel_width * len(samples), (panel_height + 0.25) * len(row_names)),
                 layout="constrained")
    axes = fig.subplots(len(row_names), len(samples), squeeze=False)
    for col, sample in enumerate(samples):
        image = np.asarray(sample.image)
        if image.ndim != 3 or image.shape[2] != 3:
            raise ValueError(f"sample {sample.name!r}: image must be (H,W,3), got {image.shape}")
        panels = [image if image.dtype == np.uint8 else np.clip(image, 0, 1)]
        if with_gt:
            panels.append(None if sample.gt is None
                          else disparity_image(_spread(np.asarray(sample.gt, np.float64), gt_radius)))
        panels += [disparity_image(sample.predictions[label]) for label in labels]
        for row, panel in enumerate(panels):
            ax = axes[row, col]
            ax.set_xticks([])
            ax.set_yticks([])
            if panel is not None:
                ax.imshow(panel, cmap=None if row == 0 else cmap, vmin=0, vmax=1,
                          interpolation="nearest", aspect="auto")
            if col == 0:
                ax.set_ylabel(textwrap.fill(row_names[row], 18), fontsize=8)
            if row == 0 and sample.name:
                ax.set_title(textwrap.fill(sample.name, 36), fontsize=7)
    return fig
