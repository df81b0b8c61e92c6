"""The ``pipeline`` block of ``params.yaml``: what ``dvc repro`` trains, evaluates and repeats.

``pipeline.train`` lists the variants it trains (``dvc.yaml``'s ``train@<variant>`` stages);
``pipeline.evaluate`` maps each evaluation protocol to the variants evaluated under it (the
``eval_<protocol>`` stages); ``pipeline.seeds`` trains some of them at more seeds, each as the run
``<variant>_seed<N>`` (``train_seed`` / ``eval_seed`` stages; :mod:`dipe.config.seeds`), and the
tables show mean ± std over a variant's seeds. Each reader checks its list: every name a variant,
listed once; errors name the key and the value.
"""

from __future__ import annotations

import typing
from typing import Any, Mapping

from dipe.config.errors import ConfigError, suggest

__all__ = ["PIPELINE_PROTOCOLS", "PIPELINE_KEYS", "SEED_PROTOCOLS", "list_variants", "pipeline_evaluations",
           "pipeline_evaluated_runs", "pipeline_replicates", "pipeline_runs", "pipeline_seeds", "pipeline_training"]

PIPELINE_PROTOCOLS: tuple[str, ...] = ("eigen", "benchmark", "regions", "cityscapes", "odometry")
"""The evaluation protocols (``dipe.evaluate.run`` evaluates these, ``dvc.yaml`` has an
``eval_<protocol>`` stage for each)."""

PIPELINE_KEYS = ("train", "evaluate", "seeds")
"""The keys of ``pipeline``."""

SEED_KEYS = ("variants", "seeds")
"""The keys of ``pipeline.seeds``."""

SEED_PROTOCOLS = ("eigen", "regions")
"""The protocols a seed run is evaluated under (``dvc.yaml``'s ``eval_seed`` stage)."""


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


def pipeline_seeds(params: Mapping[str, Any]) -> tuple[list[str], list[int]]:
    """``pipeline.seeds``: (the variants trained at more seeds, those seeds). Each variant must be
    trained and evaluated under :data:`SEED_PROTOCOLS` by the pipeline; the seeds are distinct
    integers >= 1 (seed 0 is the row itself). Errors name the key and the value."""
    block = _pipeline_entry(params, "seeds")
    if block is None:
        return [], []
    if not isinstance(block, Mapping):
        raise ConfigError("pipeline.seeds: expected a mapping with the keys " + ", ".join(map(repr, SEED_KEYS)))
    for name in block:
        if name not in SEED_KEYS:
            raise ConfigError(f"unknown key {name!r} in pipeline.seeds" + suggest(str(name), SEED_KEYS))
    variants = _variant_list(block.get("variants") or [], "pipeline.seeds.variants", list_variants(params))
    seeds = block.get("seeds") or []
    if (not isinstance(seeds, list) or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 1
                                               for n in seeds) or len(set(seeds)) != len(seeds)):
        raise ConfigError(f"pipeline.seeds.seeds: expected a list of distinct integers >= 1 (seed 0 is "
                          f"the row itself), got {seeds!r}")
    evaluations = pipeline_evaluations(params)
    for protocol in SEED_PROTOCOLS:
        missing = [v for v in variants if v not in evaluations.get(protocol, [])]
        if missing:
            raise ConfigError(f"pipeline.seeds.variants: {', '.join(missing)} not in "
                              f"pipeline.evaluate.{protocol} (a seed run is evaluated under "
                              f"{' and '.join(SEED_PROTOCOLS)}, beside its variant)")
    return variants, list(seeds)


def pipeline_replicates(params: Mapping[str, Any]) -> dict[str, list[str]]:
    """variant -> its seed runs ``<variant>_seed<N>`` (``pipeline.seeds``), for each variant
    trained at more seeds."""
    variants, seeds = pipeline_seeds(params)
    return {v: [f"{v}_seed{n}" for n in seeds] for v in variants} if seeds else {}


def pipeline_evaluated_runs(params: Mapping[str, Any], protocol: str) -> list[str]:
    """The runs evaluated under ``protocol``: its variants, each followed by its seed runs."""
    replicates = pipeline_replicates(params) if protocol in SEED_PROTOCOLS else {}
    return [run for v in pipeline_evaluations(params).get(protocol, []) for run in [v, *replicates.get(v, [])]]


def pipeline_runs(params: Mapping[str, Any]) -> list[str]:
    """Every run ``dvc repro`` trains: ``pipeline.train`` and the seed runs."""
    replicates = pipeline_replicates(params)
    return [run for v in pipeline_training(params) for run in [v, *replicates.get(v, [])]]


def pipeline_training(params: Mapping[str, Any]) -> list[str]:
    """``pipeline.train``: the variants ``dvc repro`` trains, each once (at its own seed). Every
    name must be a variant, listed once; every variant that ``pipeline.evaluate`` or
    ``pipeline.seeds`` names must be trained. Variants outside it (``own_folder``: your own data) are trained by
    hand. Errors name the key and the value."""
    names = _pipeline_entry(params, "train")
    if names is None:
        return []
    names = _variant_list(names, "pipeline.train", list_variants(params))
    needed = {n for listed in pipeline_evaluations(params).values() for n in listed}
    needed.update(pipeline_seeds(params)[0])
    untrained = sorted(needed - set(names))
    if untrained:
        raise ConfigError("pipeline.train: evaluated but not trained by the pipeline: "
                          + ", ".join(untrained) + " (add them to pipeline.train)")
    return list(names)
