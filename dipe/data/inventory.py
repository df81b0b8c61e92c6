"""What the data-prep stage reports: which datasets are present, how many samples each split
has, and the share of test pixels per motion pattern. Uses only the public readers."""

from __future__ import annotations

from typing import Any

import numpy as np

from dipe.data.errors import dataset_missing, split_missing
from dipe.data.test_samples import eval_samples
from dipe.data.splits import SPLIT_FILES, read_split_file


def check_datasets(cfg: Any) -> dict[str, int]:
    """Count the lines of every split list of every dataset; raise the one clear error for a
    dataset folder or split list that is missing.

    Returns ``{"<dataset>/<split>": number of samples}``.
    """
    folders = {"kitti_eigen_zhou": "kitti_raw", "kitti_eigen_full": "kitti_raw", "kitti_benchmark": "kitti_raw",
               "kitti_odometry": "kitti_odometry", "cityscapes": "cityscapes"}
    counts: dict[str, int] = {}
    for dataset, splits in SPLIT_FILES.items():
        if dataset == "kitti_eigen_full" and cfg.data.stereo_train_split != "eigen_full":
            continue  # only Monodepth2-S on the paper profile trains on it
        folder = cfg.data_path(folders[dataset])
        if not folder.is_dir():
            raise dataset_missing(folders[dataset], folder, cfg.data.synthetic, cfg.profile)
        for split, names in splits.items():
            total = 0
            for name in names:
                path = cfg.data_path("splits") / name
                if not path.is_file():
                    raise split_missing(path, cfg.data.synthetic, cfg.profile)
                total += len(read_split_file(path, (1, 2, 3, 4)))
            counts[f"{dataset}/{split}"] = total
    return counts


def eval_contact_sheet(cfg: Any, out: Any, count: int = 3) -> Any:
    """A PNG of the first ``count`` Eigen test samples as the evaluation sees them: the image, its
    ground-truth depth (velodyne, sparse) and its motion-pattern labels. Works on the real data
    and on the synthetic world alike. Returns the path written."""
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dipe.io import atomic_write_bytes

    samples = []
    for sample in eval_samples(cfg, "eigen"):
        samples.append(sample)
        if len(samples) == count:
            break
    fig, axes = plt.subplots(len(samples), 3, figsize=(12, 1.4 * len(samples) + 0.6), squeeze=False)
    for row, sample in zip(axes, samples):
        row[0].imshow(sample.image)
        ys, xs = np.nonzero(sample.depth_gt)
        row[1].imshow(np.zeros_like(sample.depth_gt), cmap="gray", vmin=0, vmax=1)
        row[1].scatter(xs, ys, c=sample.depth_gt[ys, xs], s=0.3, cmap="magma_r", vmin=0, vmax=80)
        row[1].set_xlim(0, sample.depth_gt.shape[1]); row[1].set_ylim(sample.depth_gt.shape[0], 0)
        labels = sample.motion_labels if sample.motion_labels is not None else np.zeros_like(sample.depth_gt)
        row[2].imshow(labels, cmap="tab10", vmin=0, vmax=9, interpolation="nearest")
        for ax in row:
            ax.set_xticks([]); ax.set_yticks([])
        row[0].set_ylabel(sample.name.split("/")[-1][:22], fontsize=7)
    for ax, title in zip(axes[0], ("image", "ground truth (velodyne, 0-80 m)",
                                   "motion pattern (0 bg, 1 sim, 2 dis, 3 slow, 4 ped, 5 cyc)")):
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    return atomic_write_bytes(Path(out), buffer.getvalue())
