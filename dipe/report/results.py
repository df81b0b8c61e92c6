"""Reading the reproduced metrics: ``results/metrics/<protocol>/<variant>.json``.

The one place that knows the layout of the evaluator's JSON (``dipe.evaluate``), through small
accessors; the table builders ask only these. Layout read (as ``dipe.evaluate`` writes it):

* whole-image protocols (eigen, benchmark, val): ``{"metrics": {name: value},
  "intervals": {name: [lo, hi]}, ...}``;
* region protocols (Tables IV, VI): ``{"regions": {region: {"metrics", "intervals", "amount",
  "percent", ...}}, ...}``, at the top level or under the key ``"regions"`` of a whole-image file;
* odometry (Table V): ``{"sequences": {"09": {"metrics": {"ate_mean", "ate_std", ...},
  "intervals": {...}}, ...}}`` (a sequence entry may also hold the metrics directly).

Missing files and missing keys read as ``None``: the tables show "—" and say what is missing,
they never invent a number.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

__all__ = [
    "MetricsFile",
    "metrics_path",
    "load_metrics",
    "load_protocol",
    "metric_value",
    "metric_interval",
    "region_amount",
    "region_percent",
]


@dataclass(frozen=True)
class MetricsFile:
    """One variant's metrics under one protocol: ``data`` the parsed JSON, or ``None`` with the
    ``problem`` ("missing" or why it could not be read)."""

    variant: str
    protocol: str
    path: Path
    data: Mapping[str, Any] | None
    problem: str | None = None


def metrics_path(results_dir: str | Path, protocol: str, variant: str) -> Path:
    return Path(results_dir) / "metrics" / protocol / f"{variant}.json"


def load_metrics(results_dir: str | Path, protocol: str, variant: str) -> MetricsFile:
    """Read one metrics file; a missing or unreadable file gives ``data=None`` and a ``problem``."""
    path = metrics_path(results_dir, protocol, variant)
    if not path.is_file():
        return MetricsFile(variant, protocol, path, None, "missing")
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        return MetricsFile(variant, protocol, path, None, f"unreadable ({err})")
    if not isinstance(data, Mapping):
        return MetricsFile(variant, protocol, path, None, "not a JSON object")
    return MetricsFile(variant, protocol, path, data)


def load_protocol(results_dir: str | Path, protocol: str,
                  variants: Iterable[str]) -> dict[str, MetricsFile]:
    return {v: load_metrics(results_dir, protocol, v) for v in variants}


def _finite(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _sequence_keys(sequence: str) -> list[str]:
    """The spellings a sequence key may have: "09", "9"."""
    keys = [str(sequence)]
    if str(sequence).isdigit():
        keys += [str(int(sequence)), str(int(sequence)).zfill(2)]
    return list(dict.fromkeys(keys))


def _scope(data: Mapping[str, Any] | None, region: str | None,
           sequence: str | None) -> Mapping[str, Any] | None:
    """The part of a metrics file that holds one region's / sequence's numbers."""
    if not isinstance(data, Mapping):
        return None
    node: Any = data
    if region is not None:
        regions = node.get("regions")
        if not isinstance(regions, Mapping):
            return None
        node = regions.get(region)
    if sequence is not None and isinstance(node, Mapping):
        sequences = node.get("sequences", node)  # {"sequences": {...}} or the sequences at the top
        if not isinstance(sequences, Mapping):
            return None
        node = None
        for key in _sequence_keys(sequence):
            if key in sequences:
                node = sequences[key]
                break
    return node if isinstance(node, Mapping) else None


def metric_value(data: Mapping[str, Any] | None, metric: str, region: str | None = None,
                 sequence: str | None = None) -> float | None:
    """The reproduced value of ``metric`` (in a ``region`` / ``sequence``), or None if absent."""
    node = _scope(data, region, sequence)
    if node is None:
        return None
    if metric == "bias":  # the errors' direction (dipe.evaluate.bias): its median log ratio
        bias = node.get("bias")
        return _finite(bias.get("median_log_ratio")) if isinstance(bias, Mapping) else None
    metrics = node.get("metrics")
    if isinstance(metrics, Mapping) and metric in metrics:
        return _finite(metrics[metric])
    return _finite(node.get(metric))


def metric_interval(data: Mapping[str, Any] | None, metric: str, region: str | None = None,
                    sequence: str | None = None) -> tuple[float, float] | None:
    """The reproduced 95% interval ``(lo, hi)`` of ``metric``, or None where none was computed."""
    node = _scope(data, region, sequence)
    if node is None:
        return None
    intervals = node.get("intervals")
    if not isinstance(intervals, Mapping):
        return None
    pair = intervals.get(metric)
    if not isinstance(pair, (list, tuple)) or len(pair) != 2:
        return None
    lo, hi = _finite(pair[0]), _finite(pair[1])
    return None if lo is None or hi is None else (lo, hi)


def region_amount(data: Mapping[str, Any] | None, region: str) -> float | None:
    """Pixels with ground truth in ``region`` over all images (the evaluator's ``amount``)."""
    node = _scope(data, region, None)
    return None if node is None else _finite(node.get("amount"))


def region_percent(data: Mapping[str, Any] | None, region: str) -> float | None:
    node = _scope(data, region, None)
    return None if node is None else _finite(node.get("percent"))
