"""Seed runs: ``<variant>_seed<N>`` is ``variant`` trained with ``train.seed = N``.

A run name that is not itself under ``variants`` but ends in ``_seed<N>`` after a variant's name
resolves to that variant with its training seed set to N (its label, method and schedule
unchanged; the run folder is ``runs/<profile>/<variant>_seed<N>``). Seeds are a dimension of a
run, not copies of its variant: the study's stages (``study/dvc.yaml``) train
``study.paired`` × ``study.seeds`` this way.
"""

from __future__ import annotations

import re
from typing import Collection

from dipe.config.errors import ConfigError, suggest

__all__ = ["SEED_RUN", "seed_run", "is_run"]

SEED_RUN = re.compile(r"^(?P<variant>.+)_seed(?P<seed>\d+)$")
"""``<variant>_seed<N>``."""


def seed_run(name: str, variants: Collection[str]) -> tuple[str, int | None]:
    """``(variant, seed)`` of the run ``name``: ``(name, None)`` for a variant itself, ``(base,
    N)`` for ``<base>_seed<N>``; a ConfigError naming the run otherwise."""
    if name in variants:
        return name, None
    match = SEED_RUN.match(name)
    if match and match["variant"] in variants:
        return match["variant"], int(match["seed"])
    raise ConfigError(f"variant {name!r} is not defined under 'variants' in params.yaml (nor a "
                      f"seed run <variant>_seed<N> of one)" + suggest(name, variants))


def is_run(name: str, variants: Collection[str]) -> bool:
    """Whether ``name`` is a variant or a seed run of one."""
    try:
        seed_run(name, variants)
    except ConfigError:
        return False
    return True
