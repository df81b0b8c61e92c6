"""The protocol drivers: a trained variant in, ``results/metrics/<protocol>/<variant>.json`` out.

``evaluate(cfg, protocol)`` loads the variant's checkpoint, streams the protocol's samples from
``dipe.data`` through the networks and the pure protocol code of this package, and writes (and
returns) one JSON object holding every number the paper's table needs plus what produced it
(and beside it its headline, ``results/headline/<protocol>/<variant>.json``:
``dipe.evaluate.headline``):

* ``protocol``, ``variant``, ``label`` (``cfg.method.label``), ``profile``, ``supervision``;
* ``checkpoint``: path (relative to the repository), ``kind`` (best/last), ``epoch``, ``step``;
* ``scaling``: ``median`` (per image, or per image from background pixels for the region
  protocols, or one global factor for the benchmark) or ``none`` (stereo/depth supervision),
  with the ratios' median and spread;
* the metrics: ``metrics`` + ``intervals`` (eigen, benchmark), ``regions`` (regions,
  cityscapes), ``sequences`` (odometry); counts of images and pixels; ``bias`` (eigen; per region
  in ``regions``): the errors' direction, ``dipe.evaluate.bias``;
* ``bootstrap`` (samples, confidence, seed), ``flip_post_process``, ``input_size``, the depth range.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

import numpy as np

from dipe.config import PIPELINE_PROTOCOLS
from dipe.evaluate.benchmark import BenchmarkProtocol
from dipe.evaluate.cityscapes import CITYSCAPES_REGIONS, OBJECT_LABEL_IDS, object_labels
from dipe.evaluate.eigen import EIGEN_CROP, EigenProtocol, depth_scale_factor, scaling_for
from dipe.evaluate.odometry import SNIPPET_LENGTH, TEST_SEQUENCES, OdometryProtocol
from dipe.evaluate.regions import KITTI_REGIONS, RegionProtocol

__all__ = ["PROTOCOLS", "BOOTSTRAP_SEED", "metrics_path", "evaluate"]

PROTOCOLS: tuple[str, ...] = PIPELINE_PROTOCOLS  # one source: the names params.yaml's pipeline takes
BOOTSTRAP_SEED = 0
"""Fixed seed of the bootstrap resampling, so the intervals are reproducible."""


def metrics_path(cfg: Any, protocol: str) -> Path:
    """``<results>/metrics/<protocol>/<variant>.json``."""
    return Path(cfg.results_dir) / "metrics" / protocol / f"{cfg.variant}.json"


def _batched(items: Iterable[Any], size: int) -> Iterator[list[Any]]:
    iterator = iter(items)
    while batch := list(itertools.islice(iterator, size)):
        yield batch


def _progress(items: Iterable[Any], desc: str, enabled: bool) -> Iterable[Any]:
    if not enabled:
        return items
    from tqdm import tqdm

    total = len(items) if hasattr(items, "__len__") else None
    return tqdm(items, desc=desc, total=total, leave=False)


def _relative(path: Path, base: str | Path) -> str:
    try:
        return str(Path(path).resolve().relative_to(Path(base).resolve()))
    except ValueError:
        return str(path)


def _bootstrap_args(cfg: Any) -> dict:
    return {"bootstrap_samples": int(cfg.evaluate.bootstrap_samples),
            "confidence": float(cfg.evaluate.confidence), "seed": BOOTSTRAP_SEED}


def _depth_stream(cfg: Any, loaded: Any, samples: Iterable[Any], desc: str,
                  progress: bool) -> Iterator[tuple[Any, np.ndarray]]:
    """(sample, predicted depth at network resolution) for every sample, batched inference; the
    depth times ``depth_scale_factor`` (5.4 for stereo in Monodepth2's convention; the protocols
    resize through disparity, which is linear, so this equals Monodepth2's scaling after resizing)."""
    from dipe.evaluate.predict import predict_depths

    factor = depth_scale_factor(cfg.method.supervision, cfg.method.stereo_baseline)
    batch_size = max(1, int(cfg.train.batch_size))
    for batch in _batched(_progress(samples, desc, progress), batch_size):
        preds = predict_depths(loaded.depth, [s.image for s in batch], loaded.height,
                               loaded.width, loaded.device, bool(cfg.evaluate.flip_post_process),
                               cfg.data.resize)
        yield from zip(batch, (pred * factor if factor != 1.0 else pred for pred in preds))


def _run_eigen(cfg: Any, loaded: Any, progress: bool) -> dict:
    from dipe.data import eval_samples

    scaling = scaling_for(cfg.method.supervision)
    protocol = EigenProtocol(scaling, cfg.evaluate.min_depth, cfg.evaluate.max_depth, crop=True)
    # the errors' direction: one region holding every evaluated pixel, whose per-image median
    # scale is the Eigen protocol's own
    direction = RegionProtocol({"background": (0,)}, scaling, cfg.evaluate.min_depth,
                               cfg.evaluate.max_depth, crop=True)
    for sample, pred in _depth_stream(cfg, loaded, eval_samples(cfg, "eigen"), "eigen", progress):
        protocol.add(sample.depth_gt, pred, sample.name)
        direction.add(sample.depth_gt, pred, np.zeros(sample.depth_gt.shape, np.uint8), sample.name)
    bias = direction.summary()["regions"]["background"]["bias"]
    return {**protocol.summary(**_bootstrap_args(cfg)), "crop": list(EIGEN_CROP), "bias": bias}


def _run_regions(cfg: Any, loaded: Any, progress: bool) -> dict:
    from dipe.data import eval_samples

    protocol = RegionProtocol(KITTI_REGIONS, scaling_for(cfg.method.supervision),
                              cfg.evaluate.min_depth, cfg.evaluate.max_depth, crop=True)
    motion_labels = cfg.data_path("motion_labels") / "eigen"
    for sample, pred in _depth_stream(cfg, loaded, eval_samples(cfg, "eigen"), "regions", progress):
        if sample.motion_labels is None:
            raise FileNotFoundError(
                f"{sample.name}: no motion-pattern labels (expected one PNG per test line in "
                f"{motion_labels}, named <index:03d>.png)")
        protocol.add(sample.depth_gt, pred, sample.motion_labels, sample.name)
    return {**protocol.summary(**_bootstrap_args(cfg)), "crop": list(EIGEN_CROP),
            "region_labels": {k: list(v) for k, v in KITTI_REGIONS.items()},
            "scale_from": "background"}


def _run_cityscapes(cfg: Any, loaded: Any, progress: bool) -> dict:
    from dipe.data import eval_samples

    protocol = RegionProtocol(CITYSCAPES_REGIONS, scaling_for(cfg.method.supervision),
                              cfg.evaluate.min_depth, cfg.evaluate.max_depth, crop=False)
    samples = eval_samples(cfg, "cityscapes")
    object_ids = OBJECT_LABEL_IDS[cfg.evaluate.cityscapes_objects]
    for sample, pred in _depth_stream(cfg, loaded, samples, "cityscapes", progress):
        if sample.semantic is None:
            raise FileNotFoundError(f"{sample.name}: no gtFine labelIds map for the Cityscapes "
                                    f"object/background regions")
        protocol.add(sample.depth_gt, pred, object_labels(sample.semantic, object_ids), sample.name)
    return {**protocol.summary(**_bootstrap_args(cfg)), "crop": None,
            "object_label_ids": list(object_ids),
            "object_label_ids_from": {"code": "the authors' released code (24-32)",
                                      "text": "the paper's text (24-33)"}[cfg.evaluate.cityscapes_objects],
            "scale_from": "background"}


def _run_benchmark(cfg: Any, loaded: Any, progress: bool) -> dict:
    from dipe.data import eval_samples

    protocol = BenchmarkProtocol(scaling_for(cfg.method.supervision),
                                 int(cfg.evaluate.benchmark_scale_images),
                                 cfg.evaluate.min_depth, cfg.evaluate.max_depth)
    samples = eval_samples(cfg, "benchmark")
    for sample, pred in _depth_stream(cfg, loaded, samples, "benchmark", progress):
        protocol.add(sample.depth_gt, pred, sample.name)
    return {**protocol.summary(**_bootstrap_args(cfg)), "crop": None}


def _run_odometry(cfg: Any, loaded: Any, progress: bool) -> dict:
    from dipe.data import odometry_snippets
    from dipe.evaluate.predict import predict_snippet_poses

    if loaded.pose is None:
        raise ValueError(f"variant {cfg.variant!r} (supervision {cfg.method.supervision!r}) has "
                         "no pose network: the odometry protocol needs a monocular variant")
    sequences = {}
    for sequence in TEST_SEQUENCES:
        protocol = OdometryProtocol()
        snippets = odometry_snippets(cfg, sequence, SNIPPET_LENGTH)
        for snippet in _progress(snippets, f"odometry {sequence:02d}", progress):
            pred = predict_snippet_poses(loaded.pose, snippet.images, cfg.method.frames,
                                         cfg.method.pose_input, loaded.height, loaded.width,
                                         loaded.device, cfg.data.resize)
            protocol.add(snippet.poses, pred)
        sequences[f"{sequence:02d}"] = protocol.summary(**_bootstrap_args(cfg))
    return {"sequences": sequences, "snippet_length": SNIPPET_LENGTH,
            "pose_input": cfg.method.pose_input, "frames": list(cfg.method.frames),
            "ate_units": "metres (ground-truth units)", "re_units": "radians"}


RUNNERS: dict[str, Callable[[Any, Any, bool], dict]] = {
    "eigen": _run_eigen,
    "benchmark": _run_benchmark,
    "regions": _run_regions,
    "cityscapes": _run_cityscapes,
    "odometry": _run_odometry,
}


def evaluate(cfg: Any, protocol: str, write: bool = True, progress: bool = True,
             loaded: Any = None) -> dict:
    """Evaluate ``cfg``'s trained variant under ``protocol`` and (if ``write``) write the JSON.

    ``protocol``: one of ``PROTOCOLS``. ``loaded``: an already loaded variant
    (``dipe.evaluate.predict.load_variant``), to evaluate several protocols with one load.
    Returns the JSON's content; its ``path`` key says where it was written.
    """
    if protocol not in RUNNERS:
        raise ValueError(f"protocol {protocol!r}: expected one of {', '.join(PROTOCOLS)}")
    from dipe.evaluate.predict import load_variant

    if loaded is None:
        loaded = load_variant(cfg)
    body = RUNNERS[protocol](cfg, loaded, progress)
    scaling = scaling_for(cfg.method.supervision)
    if protocol == "benchmark" and scaling == "median":
        scaling_desc = "median: one global scale, the median of per-image ratios"
    elif protocol in ("regions", "cityscapes") and scaling == "median":
        scaling_desc = "median: per image, from background pixels only"
    elif scaling == "median":
        scaling_desc = "median: per image"
    elif depth_scale_factor(cfg.method.supervision, cfg.method.stereo_baseline) != 1.0:
        scaling_desc = (f"none: stereo trained with Monodepth2's baseline 0.1, depth multiplied by "
                        f"{depth_scale_factor(cfg.method.supervision, cfg.method.stereo_baseline)}")
    else:
        scaling_desc = f"none: {cfg.method.supervision} supervision gives metric depth"
    result = {
        "protocol": protocol,
        "variant": cfg.variant,
        "label": cfg.method.label or cfg.variant,
        "profile": cfg.profile,
        "supervision": cfg.method.supervision,
        "dataset": cfg.method.dataset,
        "scaling": scaling_desc,
        "depth_scale_factor": depth_scale_factor(cfg.method.supervision, cfg.method.stereo_baseline),
        "checkpoint": {"path": _relative(loaded.path, cfg.base_dir), "kind": cfg.evaluate.checkpoint,
                       "epoch": loaded.epoch, "step": loaded.step},
        "input_size": [loaded.height, loaded.width],
        "flip_post_process": bool(cfg.evaluate.flip_post_process),
        "min_depth": cfg.evaluate.min_depth,
        "max_depth": cfg.evaluate.max_depth,
        "bootstrap": {"samples": int(cfg.evaluate.bootstrap_samples),
                      "confidence": float(cfg.evaluate.confidence), "seed": BOOTSTRAP_SEED,
                      "resampled": "snippets" if protocol == "odometry" else "images"},
        **body,
    }
    if write:
        from dipe.evaluate.headline import write_headline
        from dipe.io import atomic_write_json

        path = metrics_path(cfg, protocol)
        atomic_write_json(path, result)
        write_headline(cfg.results_dir, result)  # its few figures: what `dvc metrics show` prints
        result["path"] = str(path)
    return result
