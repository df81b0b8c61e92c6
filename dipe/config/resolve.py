"""``params.yaml`` read and one variant under one profile resolved into a checked :class:`Config`.

Resolution: ``profiles[profile]`` (over its ``base`` profile's, if it names one) ← ``method`` ←
``variants[variant]`` (its ``train``, then its ``train_by_profile[profile]``) ← command-line
overrides (``section.key=value``), each a deep merge; then every section is built and checked
(:func:`dipe.config.coerce.build`) and the rules across sections applied.
"""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path
from typing import Any, Mapping

import yaml

from dipe.config.coerce import build, merge
from dipe.config.errors import ConfigError, DataRequirementError, suggest
from dipe.config.masks import check_masks_for_data
from dipe.config.pipeline import list_variants, pipeline_evaluations, pipeline_seeds, pipeline_training
from dipe.config.seeds import seed_run
from dipe.config.study import study_runs
from dipe.config.schema import PROFILE_SECTIONS, SECTIONS, Config, MethodConfig, TrainConfig

__all__ = ["TOP_KEYS", "load_params", "parse_override", "profile_sections", "variant_train_by_profile",
           "resolve", "load_config", "validate_all", "find_repo_root"]

TOP_KEYS = ("profile", "profiles", "method", "variants", "paths", "pipeline", "study")
"""The top-level keys of ``params.yaml``."""

_PROFILE_KEYS = (*PROFILE_SECTIONS, "base")
_SECTION_CLASSES: dict[str, type] = {name: typing.get_type_hints(Config)[name] for name in SECTIONS}


def yaml_error(path: str | Path, err: yaml.YAMLError) -> str:
    """One line for a YAML syntax error: ``<file>:<line>:<column>: not valid YAML: <problem>``
    (and where the enclosing construct began), instead of PyYAML's several lines."""
    mark = getattr(err, "problem_mark", None)
    where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(path)
    problem = getattr(err, "problem", None) or str(err).splitlines()[0]
    context, context_mark = getattr(err, "context", None), getattr(err, "context_mark", None)
    began = (f" ({context} at line {context_mark.line + 1}, column {context_mark.column + 1})"
             if context and context_mark is not None else "")
    return f"{where}: not valid YAML: {problem}{began}"


def load_params(path: str | Path = "params.yaml") -> dict:
    """Read ``params.yaml`` as a dict, with a clear error if it is missing or not YAML."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such parameters file (run from the repository root)")
    try:
        params = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as err:
        raise ConfigError(yaml_error(path, err)) from None
    if not isinstance(params, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    for key in params:
        if key not in TOP_KEYS:
            raise ConfigError(f"unknown key {key!r} at the top level of {path}" + suggest(key, TOP_KEYS))
    try:
        pipeline_evaluations(params)
        pipeline_seeds(params)
        pipeline_training(params)
        study_runs(params)
    except ConfigError as err:
        raise ConfigError(f"{path}: {err}") from None
    return params


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"train.epochs=3"`` → (["train", "epochs"], 3); the value is parsed as YAML."""
    if "=" not in text:
        raise ConfigError(f"override {text!r}: expected key.sub=value")
    key, raw = text.split("=", 1)
    return key.strip().split("."), yaml.safe_load(raw)


def _own_sections(profiles: Mapping[str, Any], name: str) -> dict[str, Any]:
    """``profiles.<name>`` as written (its ``base`` key included), its keys checked."""
    block = profiles[name] or {}
    if not isinstance(block, Mapping):
        raise ConfigError(f"profiles.{name}: expected a mapping of sections")
    for key, value in block.items():
        if key not in _PROFILE_KEYS:
            raise ConfigError(f"unknown key {key!r} in profiles.{name}" + suggest(key, _PROFILE_KEYS))
        if key != "base" and value is not None and not isinstance(value, Mapping):
            raise ConfigError(f"profiles.{name}.{key}: expected a mapping of {key} settings")
    return {key: value if key == "base" else value or {} for key, value in block.items()}


def profile_sections(profiles: Mapping[str, Any], name: str) -> dict[str, Any]:
    """The sections of ``profiles.<name>``: where it names a ``base`` profile, its own sections
    deep-merged over the base's (resolved the same way; chains allowed). An unknown base or a
    cycle is a :class:`ConfigError` naming the profile and its ``base`` key."""
    chain = [name]
    block = _own_sections(profiles, name)
    while "base" in block:
        base, where = block["base"], f"profiles.{chain[-1]}.base"
        if not isinstance(base, str) or base not in profiles:
            others = [p for p in profiles if p != chain[-1]]
            raise ConfigError(f"{where}: {base!r} is not a profile under 'profiles'" + suggest(str(base), others))
        if base in chain:
            raise ConfigError(f"{where}: {base!r} makes a cycle: " + " -> ".join([*chain, base]))
        chain.append(base)
        block = _own_sections(profiles, base)
    sections: dict[str, Any] = {}
    for link in reversed(chain):
        own = _own_sections(profiles, link)
        own.pop("base", None)
        sections = merge(sections, own)
    return sections


def _train_by_profile(block: Any, variant: str, profile: str, profiles: Mapping[str, Any]) -> dict[str, Any]:
    """``variants.<variant>.train_by_profile.<profile>``: the variant's own training settings
    under one profile (e.g. a row that needs another rate in a short run), checked: every key
    must be a profile, every value a mapping of ``train`` keys."""
    if block is None:
        return {}
    where = f"variants.{variant}.train_by_profile"
    if not isinstance(block, Mapping):
        raise ConfigError(f"{where}: expected a mapping profile -> train settings")
    for name, entry in block.items():
        if name not in profiles:
            raise ConfigError(f"{where}: {name!r} is not a profile under 'profiles'" + suggest(str(name), profiles))
        if not isinstance(entry, Mapping):
            raise ConfigError(f"{where}.{name}: expected a mapping of train settings")
        build(TrainConfig, entry, f"{where}.{name}")
    return dict(block.get(profile) or {})


def variant_train_by_profile(params: Mapping[str, Any], variant: str, profile: str) -> dict[str, Any]:
    """The training settings ``variants.<variant>.train_by_profile.<profile>`` of ``params``
    (params.yaml as loaded), checked as :func:`resolve` checks them; {} where there are none."""
    block = ((params.get("variants") or {}).get(variant) or {}).get("train_by_profile")
    return _train_by_profile(block, variant, profile, params.get("profiles") or {})


def resolve(
    params: Mapping[str, Any],
    variant: str = "dipe",
    profile: str | None = None,
    overrides: typing.Sequence[str] = (),
    base_dir: str | Path = ".",
) -> Config:
    """Resolve one variant under one profile into a validated :class:`Config`.

    ``overrides`` are ``section.key=value`` strings applied last, where section is one of
    ``data``, ``synthetic``, ``train``, ``evaluate``, ``pretrain``, ``method``, ``paths``.
    ``variant`` may be a seed run ``<variant>_seed<N>`` (:mod:`dipe.config.seeds`).
    """
    profiles = params.get("profiles") or {}
    profile = profile or params.get("profile") or "mini"
    if profile not in profiles:
        raise ConfigError(f"profile {profile!r} is not defined under 'profiles' in params.yaml"
                          + suggest(profile, profiles))
    variants = params.get("variants") or {}
    base_variant, seed = seed_run(variant, variants)

    profile_block = profile_sections(profiles, profile)
    method = dict(params.get("method") or {})
    variant_block = dict(variants[base_variant] or {})
    train = dict(profile_block.get("train") or {})
    if "train" in variant_block:
        vt = variant_block.pop("train") or {}
        if not isinstance(vt, Mapping):
            raise ConfigError(f"variants.{base_variant}.train: expected a mapping")
        train = merge(train, vt)
    by_profile = _train_by_profile(variant_block.pop("train_by_profile", None), base_variant, profile, profiles)
    train = merge(train, by_profile)
    if seed is not None:  # a seed run <variant>_seed<N> (dipe.config.seeds)
        train["seed"] = seed
    # validate the variant's own keys first, so its errors say where they are
    build(MethodConfig, variant_block, f"variants.{base_variant}")
    build(MethodConfig, method, "method")
    method = merge(method, variant_block)

    sections: dict[str, Any] = {name: dict(profile_block.get(name) or {}) for name in PROFILE_SECTIONS}
    sections.update(train=train, method=method, paths=dict(params.get("paths") or {}))
    wheres = {name: f"profiles.{profile}.{name}" for name in PROFILE_SECTIONS}
    wheres.update(method=f"method+variants.{base_variant}", paths="paths")
    for text in overrides:
        keys, value = parse_override(text)
        if keys[0] not in sections:
            raise ConfigError(f"override {text!r}: unknown section {keys[0]!r}" + suggest(keys[0], sections))
        node = sections[keys[0]]
        for k in keys[1:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
        wheres[keys[0]] = f"override {keys[0]}"
    built = {name: build(cls, sections[name], wheres[name]) for name, cls in _SECTION_CLASSES.items()}
    check_masks_for_data(built["method"].masks, built["data"].synthetic, built["synthetic"].truth,
                         f"variants.{base_variant}", profile)
    if built["train"].lr_milestone_fractions is not None:  # one schedule for every profile
        built["train"] = dataclasses.replace(
            built["train"], lr_milestones=built["train"].milestones_from_fractions())
    if built["method"].dataset == "cityscapes":  # one place decides the Cityscapes input size
        t = built["train"]
        built["train"] = dataclasses.replace(
            t, height=t.cityscapes_height or t.height, width=t.cityscapes_width or t.width)
    return Config(profile=profile, variant=variant, base_dir=str(base_dir), **built)


def load_config(
    variant: str = "dipe",
    profile: str | None = None,
    overrides: typing.Sequence[str] = (),
    params_path: str | Path = "params.yaml",
) -> Config:
    """Read ``params.yaml`` and resolve ``variant``; relative paths resolve beside the file."""
    params_path = Path(params_path)
    params = load_params(params_path)
    return resolve(params, variant, profile, overrides, base_dir=params_path.resolve().parent)


def validate_all(params: Mapping[str, Any]) -> list[Config]:
    """Resolve every variant under every profile; raises on the first problem. A variant that
    needs data a profile lacks (:class:`DataRequirementError`: the oracle mask off the synthetic
    world) is left out for that profile: running it there is the error."""
    configs = []
    for profile in params.get("profiles") or {}:
        for variant in list_variants(params):
            try:
                configs.append(resolve(params, variant, profile))
            except DataRequirementError:
                continue
    return configs


def find_repo_root(start: str | Path | None = None) -> Path:
    """The nearest folder at or above ``start`` (default: the working directory) that holds
    ``params.yaml``; notebooks use it so they run from any working directory."""
    here = Path(start or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "params.yaml").is_file():
            return folder
    raise ConfigError(f"no params.yaml in {here} or any folder above it")
