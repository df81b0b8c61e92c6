"""Evaluation protocols for every table of the paper.

``evaluate(cfg, protocol)`` runs one protocol for a trained variant and writes
``results/metrics/<protocol>/<variant>.json``; the CLI is ``python -m dipe evaluate --variant NAME
--protocol eigen|benchmark|regions|cityscapes|odometry``.

Layout (one concern per module; all but ``predict`` and ``run`` are pure numpy):

- the metric functions live in ``dipe.metrics`` (re-exported here for convenience).
- ``eigen``: crop, resize, median scaling, clamp; ``EigenProtocol`` (Tables I, III).
- ``benchmark``: one global scale; ``BenchmarkProtocol`` (Table II).
- ``regions``: background/dynamic/motion-pattern regions; ``RegionProtocol`` (Table IV).
- ``cityscapes``: object ids and the Cityscapes path (Table VI, through ``regions``).
- ``odometry``: snippets, windows, chaining; ``OdometryProtocol`` (Table V).
- ``bootstrap``: 95 % intervals over test images. ``postprocess``: flip post-processing.
- ``predict``: load a variant's checkpoint, predict depth and poses (torch).
- ``run``: the protocol drivers writing JSON. ``cli``: the command line.

Importing this package does not import torch; ``evaluate`` does, when called.
"""

from __future__ import annotations

from typing import Any

from dipe.metrics import (BENCHMARK_METRICS, DEPTH_METRICS, ate, benchmark_errors,
                          depth_errors, rotation_angle, rotation_error)
from dipe.evaluate.run import PROTOCOLS

__all__ = ["PROTOCOLS", "DEPTH_METRICS", "BENCHMARK_METRICS", "depth_errors", "benchmark_errors",
           "ate", "rotation_angle", "rotation_error", "evaluate"]


def evaluate(cfg: Any, protocol: str, write: bool = True, **kwargs: Any) -> dict:
    """Evaluate ``cfg``'s trained variant under ``protocol``; see ``dipe.evaluate.run.evaluate``."""
    from dipe.evaluate.run import evaluate as _evaluate

    return _evaluate(cfg, protocol, write=write, **kwargs)
