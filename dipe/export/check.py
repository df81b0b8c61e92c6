"""Checking an export: the exported file, run by the runtime prediction uses, against the eager
module on the same inputs.

Tolerances (:data:`TOLERANCES`; float32 reordering in another runtime moves values by ~1e-7
relative, so these leave two to three orders of magnitude of room while catching any changed
computation):

- ``sigmoid`` depth: every pixel within a relative difference of 1e-4;
- ``ordinal`` depth (a decoded bin, so a probability at 0.5 may flip a pixel to the next bin):
  at most 0.1 % of the pixels off by more than 1e-4 relative;
- ``pose``: every number within 1e-6 + 1e-4 x its eager value (the poses are ~0.01 in size).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

__all__ = ["TOLERANCES", "compare"]

TOLERANCES: dict[str, dict[str, float]] = {
    "sigmoid": {"rtol": 1e-4, "max_share_over": 0.0},
    "ordinal": {"rtol": 1e-4, "max_share_over": 1e-3},
    "pose": {"rtol": 1e-4, "atol": 1e-6},
}


def compare(eager: Sequence[np.ndarray], exported: Sequence[np.ndarray], kind: str) -> dict[str, Any]:
    """Differences of ``exported`` from ``eager`` (matching lists of arrays) for ``kind`` ("sigmoid",
    "ordinal" depth, or "pose"): ``max_abs_diff``, ``max_rel_diff`` (depth), ``share_over_rtol``
    (depth), ``tolerance`` and ``passed``."""
    if kind not in TOLERANCES:
        raise ValueError(f"kind = {kind!r}: expected one of {', '.join(TOLERANCES)}")
    if len(eager) != len(exported):
        raise ValueError(f"{len(exported)} exported outputs for {len(eager)} eager ones")
    for e, x in zip(eager, exported):
        if e.shape != x.shape:
            return {"passed": False, "tolerance": TOLERANCES[kind],
                    "error": f"exported output of shape {x.shape}, eager {e.shape}"}
    tol = TOLERANCES[kind]
    abs_diff = np.concatenate([np.abs(x.astype(np.float64) - e).ravel() for e, x in zip(eager, exported)])
    ref = np.concatenate([np.abs(e.astype(np.float64)).ravel() for e in eager])
    result: dict[str, Any] = {"max_abs_diff": float(abs_diff.max(initial=0.0)), "tolerance": tol,
                              "values": int(abs_diff.size)}
    if kind == "pose":
        result["passed"] = bool(np.all(abs_diff <= tol["atol"] + tol["rtol"] * ref))
        return result
    rel = abs_diff / np.maximum(ref, 1e-12)
    result["max_rel_diff"] = float(rel.max(initial=0.0))
    result["share_over_rtol"] = float(np.mean(rel > tol["rtol"])) if rel.size else 0.0
    result["passed"] = bool(result["share_over_rtol"] <= tol["max_share_over"])
    return result
