"""The traffic table: each motion pattern's share per split of one or more worlds, beside KITTI's.

Reads the records of :func:`dipe.evaluate.traffic.traffic_statistics` (``results/metrics/data/
<profile>.json``, key ``traffic``) and KITTI's figures: the authors' labels (all pixels, share of
frames, where the dissimilarly moving vehicles stand) and Table IV's "Amount, Percent" column (the
ground-truth pixels, from the paper's numbers).
"""

from __future__ import annotations

from typing import Any, Mapping

from dipe.evaluate.traffic import MOVING, kitti_reference
from dipe.report.paper import load_paper_numbers

__all__ = ["KITTI_FACTOR", "table_4_shares", "worst_factor", "kitti_like", "traffic_markdown"]

KITTI_FACTOR = 1.5
"""A world's split holds KITTI's traffic when every moving pattern's share of its pixels is within
this factor of KITTI's (the authors' labels, all pixels)."""
ROWS = (*MOVING, "dynamic")


def table_4_shares() -> dict[str, float]:
    """Table IV's share of the ground-truth pixels per region (percent), as printed."""
    table = load_paper_numbers().table("IV")
    return {region.name: float(region.percent) for region in table.regions}


def worst_factor(ratios: Mapping[str, float | None]) -> float | None:
    """The largest factor by which a moving pattern's share differs from KITTI's (>= 1; None
    when a pattern is absent)."""
    values = [ratios[name] for name in MOVING]
    if any(v is None or v <= 0 for v in values):
        return None
    return max(max(v, 1.0 / v) for v in values)


def kitti_like(record: Mapping[str, Any], splits: tuple[str, ...] = ("train", "val")) -> bool:
    """Whether every moving pattern's share of ``splits`` is within :data:`KITTI_FACTOR` of KITTI's."""
    factors = [worst_factor(record["ratio_to_kitti"][split]) for split in splits
               if split in record["ratio_to_kitti"]]
    return bool(factors) and all(f is not None and f <= KITTI_FACTOR for f in factors)


def _cell(value: float | None, ratio: float | None = None) -> str:
    if value is None:
        return "—"
    return f"{value:.2f}" + ("" if ratio is None else f" ({ratio:.1f}×)")


def traffic_markdown(worlds: Mapping[str, Mapping[str, Any]]) -> str:
    """A Markdown table, one row per moving pattern (and ``dynamic``): KITTI's shares, then per
    world (name -> traffic record) its splits' shares of all pixels (× KITTI's), and the test's
    share of the ground-truth pixels (× Table IV's); then the shares of frames holding each
    pattern, the parked share of the vehicles, and where the dissimilarly moving vehicles stand."""
    kitti = kitti_reference()["labels"]
    table_4 = table_4_shares()
    header = ["Pattern", "KITTI: labels, all pixels %", "KITTI: Table IV, GT pixels %"]
    for name, record in worlds.items():
        splits = record["splits"]
        header += [f"{name}: {split} %" for split in ("train", "val", "test") if split in splits]
        if "gt_pixels" in splits.get("test", {}):
            header.append(f"{name}: test, GT pixels %")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for pattern in ROWS:
        cells = [pattern, _cell(kitti["pixels"][pattern]), _cell(table_4.get(pattern))]
        for record in worlds.values():
            splits = record["splits"]
            for split in ("train", "val", "test"):
                if split in splits:
                    cells.append(_cell(splits[split]["pixels"][pattern], record["ratio_to_kitti"][split][pattern]))
            if "gt_pixels" in splits.get("test", {}):
                gt = splits["test"]["gt_pixels"][pattern]
                ref = table_4.get(pattern)
                cells.append(_cell(gt, gt / ref if ref else None))
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "Share of frames holding each pattern (%):", ""]
    frame_header = ["Pattern", "KITTI (labels)"] + [f"{name}: {split}" for name, record in worlds.items()
                                                    for split in ("train", "val", "test") if split in record["splits"]]
    lines += ["| " + " | ".join(frame_header) + " |", "|" + "---|" * len(frame_header)]
    for pattern in MOVING:
        cells = [pattern, f"{kitti['frames'][pattern]:.0f}"]
        for record in worlds.values():
            for split in ("train", "val", "test"):
                if split in record["splits"]:
                    cells.append(f"{record['splits'][split]['frames'][pattern]:.0f}")
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "Vehicles and the dissimilarly moving ones' place in the image:", ""]
    place_header = ["", "vehicles, % of pixels", "parked, % of vehicles", "dissimilar: left / centre / right third %",
                    "dissimilar: mean row, column"]
    lines += ["| " + " | ".join(place_header) + " |", "|" + "---|" * len(place_header)]
    position = kitti["dissimilar_position"]
    lines.append(f"| KITTI (labels) | — | — | {position['left']:.0f} / {position['centre']:.0f} / "
                 f"{position['right']:.0f} | {position['mean_row']:.2f}, {position['mean_column']:.2f} |")
    for name, record in worlds.items():
        for split, stats in record["splits"].items():
            vehicles = stats.get("vehicles")
            place = stats.get("dissimilar_position")
            lines.append(
                f"| {name}: {split} | {_cell(vehicles and vehicles['percent_of_pixels'])} | "
                f"{_cell(vehicles and vehicles['parked'])} | "
                + (f"{place['left']:.0f} / {place['centre']:.0f} / {place['right']:.0f} | "
                   f"{place['mean_row']:.2f}, {place['mean_column']:.2f} |" if place else "— | — |"))
    return "\n".join(lines) + "\n"
