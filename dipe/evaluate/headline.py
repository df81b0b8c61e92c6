"""The headline of an evaluation: its few figures, ``results/headline/<protocol>/<variant>.json``.

The evaluation JSON (``results/metrics/<protocol>/<variant>.json``) holds every number the tables
need, per region and per sequence, with intervals, bias and provenance: hundreds of keys. The
headline holds the figures one looks at, so that ``dvc metrics show`` (which declares only the
headlines as metrics) prints one narrow table, a row per evaluation, with columns shared across
protocols where they mean the same:

* eigen: ``abs_rel sq_rel rmse rmse_log a1 a2 a3``;
* benchmark: the same seven (the depth metrics on the benchmark's maps) plus KITTI's ``silog``
  and ``irmse``;
* regions, cityscapes: ``<region>.abs_rel`` of every region;
* odometry: ``<sequence>.ate_mean`` and ``<sequence>.re_mean`` of every test sequence.

``python -m dipe.evaluate.headline [RESULTS]`` writes the headlines of every evaluation JSON
under ``RESULTS/metrics`` (default ``results``), as the evaluation itself does.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

__all__ = ["DEPTH_KEYS", "headline", "headline_path", "write_headline", "write_headlines"]

DEPTH_KEYS = ("abs_rel", "sq_rel", "rmse", "rmse_log", "a1", "a2", "a3")
REGION_PROTOCOLS = ("regions", "cityscapes")


def headline(result: dict[str, Any]) -> dict[str, Any]:
    """The headline figures of one evaluation JSON ``result`` (see the module docstring)."""
    protocol = result["protocol"]
    if protocol == "eigen":
        return {k: result["metrics"][k] for k in DEPTH_KEYS}
    if protocol == "benchmark":
        return {**{k: result["depth_metrics"][k] for k in DEPTH_KEYS},
                "silog": result["metrics"]["silog"], "irmse": result["metrics"]["irmse"]}
    if protocol in REGION_PROTOCOLS:
        return {region: {"abs_rel": values["metrics"]["abs_rel"]}
                for region, values in result["regions"].items()}
    if protocol == "odometry":
        return {sequence: {"ate_mean": values["ate_mean"], "re_mean": values["re_mean"]}
                for sequence, values in result["sequences"].items()}
    raise ValueError(f"no headline for protocol {protocol!r}")


def headline_path(results_dir: str | Path, protocol: str, variant: str) -> Path:
    """``<results>/headline/<protocol>/<variant>.json``."""
    return Path(results_dir) / "headline" / protocol / f"{variant}.json"


def write_headline(results_dir: str | Path, result: dict[str, Any]) -> Path:
    """Write (atomically) the headline of the evaluation ``result``; returns its path."""
    from dipe.io import atomic_write_json

    path = headline_path(results_dir, result["protocol"], result["variant"])
    return atomic_write_json(path, headline(result))


def write_headlines(results_dir: str | Path) -> list[Path]:
    """The headline of every evaluation JSON ``<results>/metrics/<protocol>/<variant>.json``."""
    from dipe.evaluate.run import PROTOCOLS
    from dipe.io import read_json

    root = Path(results_dir)
    return [write_headline(root, read_json(path)) for protocol in PROTOCOLS
            for path in sorted((root / "metrics" / protocol).glob("*.json"))]


if __name__ == "__main__":
    written = write_headlines(sys.argv[1] if len(sys.argv) > 1 else "results")
    print(f"{len(written)} headline(s) written")
