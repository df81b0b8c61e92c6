"""The ``pipeline`` block of ``params.yaml``: what ``dvc repro`` trains, evaluates and repeats.

``pipeline.train`` lists the variants it trains (``dvc.yaml``'s ``train@<variant>`` stages);
``pipeline.evaluate`` maps each evaluation protocol to the variants evaluated under it (the
``eval_<protocol>`` stages); ``pipeline.replicates`` maps a variant to the variants that repeat it
with other seeds (the tables show mean ± std over them). Each reader checks its list: every name a
variant, listed once; errors name the key and the value.
"""

from __future__ import annotations

import typing
from typing import Any, Mapping

from dipe.config.errors import ConfigError, suggest

__all__ = ["PIPELINE_PROTOCOLS", "PIPELINE_KEYS", "list_variants", "pipeline_evaluations",
           "pipeline_replicates", "pipeline_training"]

PIPELINE_PROTOCOLS: tuple[str, ...] = ("eigen", "benchmark", "regions", "cityscapes", "odometry")
"""The evaluation protocols (``dipe.evaluate.run`` evaluates these, ``dvc.yaml`` has an
``eval_<protocol>`` stage for each)."""

PIPELINE_KEYS = ("train", "evaluate", "replicates")
"""The keys of ``pipeline``."""


def list_variants(params: Mapping[str, Any]) -> list[str]:
    """The names under ``variants``, in params.yaml's order."""
    return list((params.get("variants") or {}).keys())


def _pipeline_entry(params: Mapping[str, Any], key: str) -> Any:
    """``pipeline.<key>`` of ``params`` (None where absent), after checking that ``pipeline`` is a
    mapping of :data:`PIPELINE_KEYS`; errors name the key."""
    block = params.get("pipeline")
    if block is None:
        return None
    if not isinstance(block, Mapping):
        raise ConfigError("pipeline: expected a mapping with the keys " + ", ".join(map(repr, PIPELINE_KEYS)))
    for name in block:
        if name not in PIPELINE_KEYS:
            raise ConfigError(f"unknown key {name!r} in pipeline" + suggest(name, PIPELINE_KEYS))
    return block.get(key)


def _variant_list(names: Any, where: str, known: typing.Sequence[str]) -> list[str]:
    """``names`` checked as a list of variant names from ``known``, each once;
    errors name ``where`` (the params.yaml key) and the offending value."""
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise ConfigError(f"{where}: expected a list of variant names, got {names!r}")
    for name in names:
        if name not in known:
            raise ConfigError(f"{where}: unknown variant {name!r}" + suggest(name, known))
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ConfigError(f"{where}: variant(s) listed twice: " + ", ".join(repeated))
    return list(names)


def pipeline_evaluations(params: Mapping[str, Any]) -> dict[str, list[str]]:
    """``pipeline.evaluate`` of params.yaml: protocol -> the variants evaluated under it.

    Every protocol must be one of :data:`PIPELINE_PROTOCOLS` and every variant a key of
    ``variants``; a list may not repeat a name. Errors name the key and the value."""
    evaluate = _pipeline_entry(params, "evaluate") or {}
    if not isinstance(evaluate, Mapping):
        raise ConfigError("pipeline.evaluate: expected a mapping protocol -> list of variants")
    known = list_variants(params)
    out: dict[str, list[str]] = {}
    for protocol, names in evaluate.items():
        if protocol not in PIPELINE_PROTOCOLS:
            raise ConfigError(f"unknown protocol {protocol!r} in pipeline.evaluate"
                              + suggest(str(protocol), PIPELINE_PROTOCOLS))
        out[str(protocol)] = _variant_list(names, f"pipeline.evaluate.{protocol}", known)
    return out


def pipeline_replicates(params: Mapping[str, Any]) -> dict[str, list[str]]:
    """``pipeline.replicates``: variant -> the variants that repeat it with other seeds (each
    a variant of its own, e.g. ``dipe_seed1: {label: DiPE, train: {seed: 1}}``). Every name
    must be a variant; a replicate may not be a base or repeat. Errors name key and value."""
    block = _pipeline_entry(params, "replicates") or {}
    if not isinstance(block, Mapping):
        raise ConfigError("pipeline.replicates: expected a mapping variant -> list of variants")
    known = list_variants(params)
    seen: set[str] = set()
    out: dict[str, list[str]] = {}
    for base, names in block.items():
        if base not in known:
            raise ConfigError(f"pipeline.replicates: unknown variant {base!r}" + suggest(str(base), known))
        for name in _variant_list(names, f"pipeline.replicates.{base}", known):
            if name in seen or name in block or name == base:
                raise ConfigError(f"pipeline.replicates.{base}: {name!r} is already a base or "
                                  "a replicate")
            seen.add(name)
        out[str(base)] = list(names)
    return out


def pipeline_training(params: Mapping[str, Any]) -> list[str]:
    """``pipeline.train``: the variants ``dvc repro`` trains, each once. Every name must be a
    variant, listed once; every variant that ``pipeline.evaluate`` or ``pipeline.replicates``
    names must be trained. Variants outside it (``own_folder``: your own data) are trained by
    hand. Errors name the key and the value."""
    names = _pipeline_entry(params, "train")
    if names is None:
        return []
    names = _variant_list(names, "pipeline.train", list_variants(params))
    needed = {n for listed in pipeline_evaluations(params).values() for n in listed}
    for base, reps in pipeline_replicates(params).items():
        needed.update([base, *reps])
    untrained = sorted(needed - set(names))
    if untrained:
        raise ConfigError("pipeline.train: evaluated but not trained by the pipeline: "
                          + ", ".join(untrained) + " (add them to pipeline.train)")
    return list(names)
