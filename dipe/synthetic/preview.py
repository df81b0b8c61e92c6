"""A contact sheet of a generated world for a reader to look at: KITTI test frames (image, exact
depth, motion-pattern labels, Cityscapes ids) and a Cityscapes frame (image, depth from its
disparity PNG, labelIds). Reads only the files the generator wrote."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from dipe.synthetic.plan import Layout

__all__ = ["contact_sheet", "CS_COLOURS", "MOTION_COLOURS"]

MOTION_COLOURS = np.array([[0, 0, 0], [230, 25, 75], [255, 225, 25], [60, 180, 75], [0, 130, 200],
                           [245, 130, 48]], np.uint8)  # background, similar, dissimilar, slow, ped, cyclist
CS_COLOURS = np.zeros((256, 3), np.uint8)
for _id, _c in {1: (0, 0, 0), 7: (128, 64, 128), 8: (244, 35, 232), 11: (70, 70, 70), 12: (102, 102, 156),
                17: (153, 153, 153), 20: (220, 220, 0), 21: (107, 142, 35), 22: (152, 251, 152),
                23: (70, 130, 180), 24: (220, 20, 60), 25: (255, 0, 0), 26: (0, 0, 142), 27: (0, 0, 70),
                28: (0, 60, 100), 33: (119, 11, 32)}.items():
    CS_COLOURS[_id] = _c


def _read_rgb(path: Path) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise FileNotFoundError(f"{path}: cannot read the image")
    return img[..., ::-1]


def _depth_rgb(depth: np.ndarray, max_depth: float = 80.0) -> np.ndarray:
    import matplotlib

    inv = np.where(depth > 0, 1.0 / np.maximum(depth, 1e-3), 0.0)
    norm = np.clip(inv / (1.0 / 3.0), 0, 1)
    rgb = (matplotlib.colormaps["magma"](norm)[..., :3] * 255).astype(np.uint8)
    rgb[depth <= 0] = 0
    return rgb


def contact_sheet(root: str | Path, out: str | Path, frames: int = 3) -> Path:
    """Write a PNG contact sheet of the world in ``root`` to ``out``; returns ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    root = Path(root)
    manifest = json.loads((root / "synthetic_manifest.json").read_text())
    from dipe.config import DataConfig

    layout = Layout.from_data(DataConfig(**{k: v for k, v in manifest["layout"].items()}, root=str(root)), root)
    lines = (layout.splits / "eigen" / "test_files.txt").read_text().split("\n")
    lines = [ln for ln in lines if ln.strip()]
    pick = np.linspace(0, len(lines) - 1, min(frames, len(lines))).round().astype(int)
    rows = []
    for idx in pick:
        folder, frame, _ = lines[idx].split()
        date, drive = folder.split("/")
        image = _read_rgb(layout.kitti_raw / folder / "image_02" / "data" / f"{frame}{layout.image_ext}")
        truth = np.load(layout.truth / "kitti_raw" / f"{drive}.npz")
        depth = truth["depth"][int(frame)]
        semantic = truth["semantic"][int(frame)]
        motion = cv2.imread(str(layout.motion_labels / "eigen" / f"{idx:03d}.png"), cv2.IMREAD_UNCHANGED)
        overlay = (0.45 * image + 0.55 * MOTION_COLOURS[motion]).astype(np.uint8)
        overlay[motion == 0] = image[motion == 0] // 2
        rows.append((f"KITTI Eigen test {idx:03d}", [image, _depth_rgb(depth), overlay, CS_COLOURS[semantic]]))
    cs = sorted((layout.cityscapes / "disparity").rglob("*_disparity.png"))
    if cs:
        disp_path = cs[-1]
        stem = disp_path.name.replace("_disparity.png", "")
        split, city = disp_path.parent.parent.name, disp_path.parent.name
        image = _read_rgb(layout.cityscapes / "leftImg8bit" / split / city / f"{stem}_leftImg8bit.png")
        cam = json.loads((layout.cityscapes / "camera" / split / city / f"{stem}_camera.json").read_text())
        p = cv2.imread(str(disp_path), cv2.IMREAD_UNCHANGED).astype(np.float64)
        d = np.where(p > 0, (p - 1.0) / 256.0, 0.0)
        depth = np.where(d > 0, cam["extrinsic"]["baseline"] * cam["intrinsic"]["fx"] / np.maximum(d, 1e-9), 0.0)
        labels = cv2.imread(str(layout.cityscapes / "gtFine" / split / city / f"{stem}_gtFine_labelIds.png"),
                            cv2.IMREAD_UNCHANGED)
        rows.append((f"Cityscapes {stem}", [image, _depth_rgb(depth), None, CS_COLOURS[labels]]))
    titles = ["image", "depth (exact; Cityscapes: from disparity)", "motion patterns", "Cityscapes label ids"]
    fig, axes = plt.subplots(len(rows), 4, figsize=(16, 1.6 * len(rows) + 0.8), squeeze=False)
    for r, (name, panels) in enumerate(rows):
        for c, panel in enumerate(panels):
            ax = axes[r, c]
            ax.axis("off")
            if panel is not None:
                ax.imshow(panel, interpolation="nearest")
            if r == 0:
                ax.set_title(titles[c], fontsize=9)
        axes[r, 0].text(-0.02, 0.5, name, transform=axes[r, 0].transAxes, rotation=90, va="center",
                        ha="right", fontsize=7)
    legend = "motion: red similar, yellow dissimilar, green slow, blue pedestrian, orange cyclist"
    fig.text(0.5, 0.005, legend, ha="center", fontsize=8)
    fig.tight_layout(rect=(0.02, 0.02, 1, 1))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
