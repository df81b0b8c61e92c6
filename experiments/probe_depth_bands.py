"""Probe: where a trained run's Eigen abs rel comes from, by ground-truth depth band.

For every Eigen test image the evaluator's own rules apply (``dipe.evaluate.eigen``: the Garg/Eigen
crop, ground truth in (1e-3, 80) m, the prediction resized through disparity, the variant's
scaling (per-image median for monocular training, none for the stereo and depth-supervised rows),
the clamp after it). Each valid pixel's ``|pred - gt| / gt`` then goes to the band of its ground-truth
depth, and a band's *contribution* is the mean over images of (the band's sum in the image / the
image's valid pixels): the contributions add up to the Eigen abs rel exactly. Per band it also
gives the share of pixels, the band's own mean abs rel, and the median ``log(pred / gt)`` (below 0:
the band is put too near, relative to the image's median).

From the network's raw depth (before any scaling) it reports percentiles and how much of the
sigmoid disparity lies near its ends (s > 0.9: within 1.1x of ``min_depth``, where the sigmoid's
gradient is small; s < 0.01), and the median raw depth of the bottom tenth of the rows (the road
just in front of the car) against the whole image's.

    python experiments/probe_depth_bands.py --variant dipe_seed1 [--runs runs] [--out experiments/results/x.json]
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Sequence

import numpy as np

BANDS_M = (0.0, 8.0, 15.0, 30.0, 80.0)
"""Edges of the ground-truth depth bands in metres (the last band ends at the evaluator's cap)."""


def band_index(gt_values: np.ndarray, edges: Sequence[float] = BANDS_M) -> np.ndarray:
    """(N,) ground-truth depths -> (N,) band k with ``edges[k] <= gt < edges[k+1]`` (the last
    band also takes ``gt == edges[-1]``)."""
    return np.clip(np.searchsorted(np.asarray(edges, dtype=np.float64), gt_values, side="right") - 1,
                   0, len(edges) - 2)


def band_sums(gt_values: np.ndarray, pred_values: np.ndarray,
              edges: Sequence[float] = BANDS_M) -> tuple[np.ndarray, np.ndarray]:
    """One image's valid pixels ``gt_values``, ``pred_values`` (N,) (already scaled and clamped)
    -> (abs-rel sum per band (K,), pixel count per band (K,)), bands as :func:`band_index`."""
    gt_values = np.asarray(gt_values, dtype=np.float64)
    rel = np.abs(np.asarray(pred_values, dtype=np.float64) - gt_values) / gt_values
    band = band_index(gt_values, edges)
    sums = np.bincount(band, weights=rel, minlength=len(edges) - 1)
    counts = np.bincount(band, minlength=len(edges) - 1)
    return sums, counts


def sigmoid_of_depth(depth: np.ndarray, min_depth: float, max_depth: float) -> np.ndarray:
    """The sigmoid disparity ``s`` that ``dipe.geometry.disp_to_depth`` maps to ``depth``:
    ``depth = 1 / (1/max + (1/min - 1/max) s)``."""
    return (1.0 / np.asarray(depth, dtype=np.float64) - 1.0 / max_depth) / (1.0 / min_depth - 1.0 / max_depth)


def probe(variant: str, runs: str | None, profile: str | None) -> dict:
    from dipe.config import load_config
    from dipe.data import eval_samples
    from dipe.evaluate.eigen import (median_ratio, resize_prediction, scale_and_clamp, scaling_for,
                                     valid_mask)
    from dipe.evaluate.predict import load_variant
    from dipe.evaluate.run import _depth_stream

    cfg = load_config(variant, profile, [f"paths.runs={runs}"] if runs else [])
    loaded = load_variant(cfg)
    lo, hi = cfg.evaluate.min_depth, cfg.evaluate.max_depth
    median_scaling = scaling_for(cfg.method.supervision) == "median"
    k = len(BANDS_M) - 1
    contribution, sums, counts = np.zeros(k), np.zeros(k), np.zeros(k, dtype=np.int64)
    logs: list[list[np.ndarray]] = [[] for _ in range(k)]
    raw, bottom, images = [], [], 0
    for sample, pred in _depth_stream(cfg, loaded, eval_samples(cfg, "eigen"), "eigen", False):
        raw.append(pred.ravel())
        bottom.append(pred[-max(1, pred.shape[0] // 10):].ravel())
        mask = valid_mask(sample.depth_gt, lo, hi, crop=True)
        if not mask.any():
            continue
        gt = sample.depth_gt[mask].astype(np.float64)
        values = resize_prediction(pred, sample.depth_gt.shape)[mask].astype(np.float64)
        values = scale_and_clamp(values, median_ratio(gt, values) if median_scaling else 1.0, lo, hi)
        image_sums, image_counts = band_sums(gt, values)
        contribution += image_sums / gt.size
        sums += image_sums
        counts += image_counts
        band = band_index(gt)
        for b in range(k):
            logs[b].append(np.log(values[band == b] / gt[band == b]))
        images += 1
    raw_all = np.concatenate(raw)
    s = sigmoid_of_depth(raw_all, cfg.method.min_depth, cfg.method.max_depth)
    percentiles = (1, 5, 25, 50, 75, 95, 99)
    return {
        "variant": variant, "run_dir": str(cfg.run_dir), "checkpoint": str(loaded.path),
        "images": images, "abs_rel": float(contribution.sum() / images),
        "bands": [{"gt_m": [BANDS_M[b], BANDS_M[b + 1]],
                   "pixel_share": float(counts[b] / counts.sum()),
                   "abs_rel_contribution": float(contribution[b] / images),
                   "abs_rel_in_band": float(sums[b] / counts[b]) if counts[b] else None,
                   "median_log_pred_over_gt": float(np.median(np.concatenate(logs[b])))
                   if counts[b] else None} for b in range(k)],
        "raw_depth_percentiles": dict(zip(map(str, percentiles),
                                          np.percentile(raw_all, percentiles).round(4).tolist())),
        "raw_depth_median_bottom_tenth": float(np.median(np.concatenate(bottom))),
        "raw_depth_median": float(np.median(raw_all)),
        "sigmoid_share_above_0.9": float((s > 0.9).mean()),
        "sigmoid_share_below_0.01": float((s < 0.01).mean()),
    }


def format_probe(result: dict) -> str:
    lines = [f"{result['variant']} ({result['run_dir']}): Eigen abs rel {result['abs_rel']:.3f} "
             f"over {result['images']} images"]
    for band in result["bands"]:
        lo, hi = band["gt_m"]
        lines.append(f"  gt {lo:>4.0f}-{hi:<3.0f} m: {100 * band['pixel_share']:5.1f} % of pixels, "
                     f"contributes {band['abs_rel_contribution']:.3f}, abs rel in band "
                     f"{band['abs_rel_in_band']:.3f}, median log(pred/gt) "
                     f"{band['median_log_pred_over_gt']:+.3f}")
    p = result["raw_depth_percentiles"]
    lines.append(f"  raw depth p1/p50/p99 {p['1']:.3g} / {p['50']:.3g} / {p['99']:.3g}; bottom tenth "
                 f"of rows {result['raw_depth_median_bottom_tenth']:.3g}; sigmoid > 0.9 "
                 f"{100 * result['sigmoid_share_above_0.9']:.1f} %, < 0.01 "
                 f"{100 * result['sigmoid_share_below_0.01']:.1f} %")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--variant", action="append", required=True,
                        help="a variant of params.yaml (repeat for several)")
    parser.add_argument("--runs", help="paths.runs (default: params.yaml's)")
    parser.add_argument("--profile", help="default: params.yaml's")
    parser.add_argument("--out", type=Path, help="write the results as JSON here")
    parser.add_argument("--what", default="", help="what the runs are, kept in the JSON ('what')")
    args = parser.parse_args(argv)
    results = []
    for variant in args.variant:
        results.append(probe(variant, args.runs, args.profile))
        print(format_probe(results[-1]), flush=True)
    if args.out:
        from dipe.io import atomic_write_json

        atomic_write_json(args.out, {"source": "experiments/probe_depth_bands.py", "what": args.what,
                                     "bands_m": list(BANDS_M), "runs": results})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
