"""Typed configuration resolved from ``params.yaml``.

``params.yaml`` holds every knob of the project. It has six top-level keys:

``profile``
    the active profile name (``smoke``, ``mini`` or ``paper``).
``profiles``
    one block per profile with its ``data``, ``synthetic``, ``train``, ``evaluate`` and
    ``pretrain`` settings; ``base: <profile>`` makes it those of another profile with its own
    sections deep-merged over them.
``method``
    the base method configuration: DiPE as the paper defines it.
``variants``
    named entries, each a small set of overrides of ``method`` (and optionally of ``train`` under a
    ``train:`` key, and of one profile's ``train`` under ``train_by_profile: {<profile>: {...}}``).
    A new ablation is a new entry here and nothing else.
``paths``
    where runs (checkpoints, logs) and results are written.
``pipeline``
    what ``dvc repro`` runs: ``train`` lists the variants it trains (``dvc.yaml``'s
    ``train@<variant>`` stages; checked by :func:`pipeline_training`); ``evaluate`` maps each evaluation
    protocol to the variants evaluated under it (read by ``dvc.yaml``'s ``eval_<protocol>``
    stages; checked by :func:`pipeline_evaluations`); ``seeds`` trains some of them at more seeds,
    each as the run ``<variant>_seed<N>`` (``train_seed`` / ``eval_seed`` stages; the tables show
    mean ± std over them; checked by :func:`pipeline_seeds`).

Resolution: ``profiles[profile]`` (over its ``base``) ← ``method`` ← ``variants[variant]`` (its
``train``, then its ``train_by_profile[profile]``) ← command-line overrides (``key.sub=value``).
Every key is validated against the dataclasses of :mod:`dipe.config.schema`; an unknown key names
itself, where it sits, and the closest valid key; a wrong type or an out-of-range value names key
and value.

The modules: :mod:`~dipe.config.schema` (the dataclasses), :mod:`~dipe.config.coerce` (plain
values checked into them), :mod:`~dipe.config.masks` (the mask names and their rules),
:mod:`~dipe.config.pipeline` (the ``pipeline`` block), :mod:`~dipe.config.resolve` (profiles,
variants, overrides), :mod:`~dipe.config.errors` (:class:`ConfigError`). This package depends on
nothing else in ``dipe`` but ``dipe.errors``. Its command line, ``python -m dipe config``, is
``dipe.config.cli``.
"""

from __future__ import annotations

from dipe.config.coerce import bounds, setting, to_dict
from dipe.config.errors import ConfigError
from dipe.config.masks import MASK_NAMES, check_masks, check_masks_for_data
from dipe.config.pipeline import (PIPELINE_PROTOCOLS, list_variants, pipeline_evaluated_runs,
                                  pipeline_evaluations, pipeline_replicates, pipeline_runs,
                                  pipeline_seeds, pipeline_training)
from dipe.config.resolve import (find_repo_root, load_config, load_params, parse_override,
                                 profile_sections, resolve, validate_all, variant_train_by_profile)
from dipe.config.seeds import is_run, seed_run
from dipe.config.study import Study, study_runs
from dipe.config.schema import (DATASETS, PHOTOMETRIC_NORMALISATIONS, PROFILE_SECTIONS, SECTIONS,
                                AgentsConfig, CityscapesWorldConfig, Config, DataConfig,
                                EvaluateConfig, FolderDataConfig, KittiWorldConfig, MethodConfig,
                                OdometryWorldConfig, PathsConfig, PretrainConfig, ProfileConfig,
                                RealismConfig, SyntheticConfig, TrainConfig)

__all__ = [
    "ConfigError",
    "variant_train_by_profile",
    "DataConfig",
    "FolderDataConfig",
    "SyntheticConfig",
    "KittiWorldConfig",
    "OdometryWorldConfig",
    "CityscapesWorldConfig",
    "AgentsConfig",
    "RealismConfig",
    "TrainConfig",
    "EvaluateConfig",
    "PretrainConfig",
    "MethodConfig",
    "PathsConfig",
    "ProfileConfig",
    "Config",
    "MASK_NAMES",
    "seed_run",
    "is_run",
    "Study",
    "study_runs",
    "check_masks",
    "check_masks_for_data",
    "PHOTOMETRIC_NORMALISATIONS",
    "DATASETS",
    "PROFILE_SECTIONS",
    "SECTIONS",
    "bounds",
    "setting",
    "load_params",
    "pipeline_evaluations",
    "pipeline_evaluated_runs",
    "pipeline_replicates",
    "pipeline_runs",
    "pipeline_seeds",
    "pipeline_training",
    "PIPELINE_PROTOCOLS",
    "profile_sections",
    "resolve",
    "load_config",
    "list_variants",
    "parse_override",
    "to_dict",
    "validate_all",
    "find_repo_root",
]
