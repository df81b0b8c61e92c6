"""The ``study`` block of ``params.yaml``: the paired contrast the study pipeline trains.

``study.paired`` names two variants, the ablation first and the method second (DiPE w/o outlier
masking, DiPE); each is trained at every seed of ``study.seeds`` as ``<variant>_seed<N>``
(:mod:`dipe.config.seeds`), and a seed's two runs share initial weights and data order, so their
difference is paired. ``study.single`` rows are trained at seed 0 (the oracle mask, references).
The runs train under the profile ``study`` (``study/dvc.yaml``). ``study.worlds``: the same pair at
``worlds.seeds`` on each of ``worlds.profiles``, profiles with worlds of their own (the
dose-response; ``{profiles: [], seeds: []}`` for none). Errors name the key and value.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from dipe.config.errors import ConfigError, suggest

__all__ = ["STUDY_KEYS", "Study", "study_runs"]

STUDY_KEYS = ("paired", "seeds", "single", "worlds")
"""The keys of ``study``."""


@dataclass(frozen=True)
class Study:
    """``ablation`` and ``method`` (``study.paired``), ``seeds``, ``single`` rows; ``runs``: every
    run name, paired ones first (ablation, method per seed), then the single rows at seed 0."""

    ablation: str
    method: str
    seeds: tuple[int, ...]
    single: tuple[str, ...]
    worlds: tuple[str, ...] = ()  # the dose-response's profiles
    world_seeds: tuple[int, ...] = ()

    @property
    def runs(self) -> list[str]:
        paired = [f"{v}_seed{s}" for s in self.seeds for v in (self.ablation, self.method)]
        return paired + [f"{v}_seed0" for v in self.single]

    def groups(self) -> dict[str, list[str]]:
        """variant -> its runs, in the study's order."""
        out = {v: [f"{v}_seed{s}" for s in self.seeds] for v in (self.ablation, self.method)}
        out.update({v: [f"{v}_seed0"] for v in self.single})
        return out

    def world_groups(self) -> dict[str, list[str]]:
        """The ablation and the method -> their runs on each world (at ``world_seeds``)."""
        return {v: [f"{v}_seed{s}" for s in self.world_seeds] for v in (self.ablation, self.method)}


def study_runs(params: Mapping[str, Any]) -> Study | None:
    """The checked ``study`` block of ``params`` (None where there is none)."""
    block = params.get("study")
    if block is None:
        return None
    if not isinstance(block, Mapping):
        raise ConfigError("study: expected a mapping with the keys " + ", ".join(STUDY_KEYS))
    for key in block:
        if key not in STUDY_KEYS:
            raise ConfigError(f"unknown key {key!r} in study" + suggest(str(key), STUDY_KEYS))
    known = list((params.get("variants") or {}).keys())
    paired = block.get("paired")
    if not (isinstance(paired, list) and len(paired) == 2 and all(isinstance(v, str) for v in paired)):
        raise ConfigError(f"study.paired: expected [ablation, method], two variant names; got {paired!r}")
    single = block.get("single") or []
    if not isinstance(single, list) or not all(isinstance(v, str) for v in single):
        raise ConfigError(f"study.single: expected a list of variant names, got {single!r}")
    for key, names in (("paired", paired), ("single", single)):
        for name in names:
            if name not in known:
                raise ConfigError(f"study.{key}: unknown variant {name!r}" + suggest(name, known))
    names = [*paired, *single]
    if len(set(names)) != len(names):
        raise ConfigError(f"study: a variant is listed twice in paired + single: {names}")
    seeds = _seeds(block.get("seeds"), "study.seeds")
    worlds = block.get("worlds")
    if not isinstance(worlds, Mapping) or set(worlds) != {"profiles", "seeds"}:
        raise ConfigError(f"study.worlds: expected {{profiles: [...], seeds: [...]}} (study/dvc.yaml's "
                          f"dose-response stages read both; {{profiles: [], seeds: []}} for none), got {worlds!r}")
    profiles = worlds.get("profiles") or []
    known_profiles = list((params.get("profiles") or {}).keys())
    if not isinstance(profiles, list) or len(set(profiles)) != len(profiles):
        raise ConfigError(f"study.worlds.profiles: expected a list of distinct profile names, got {profiles!r}")
    for name in profiles:
        if name not in known_profiles:
            raise ConfigError(f"study.worlds.profiles: unknown profile {name!r}" + suggest(str(name), known_profiles))
    world_seeds = _seeds(worlds.get("seeds"), "study.worlds.seeds") if profiles else tuple(worlds.get("seeds") or ())
    return Study(ablation=paired[0], method=paired[1], seeds=seeds, single=tuple(single),
                 worlds=tuple(profiles), world_seeds=world_seeds)


def _seeds(seeds: Any, where: str) -> tuple[int, ...]:
    if (not isinstance(seeds, list) or not seeds
            or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)
            or len(set(seeds)) != len(seeds)):
        raise ConfigError(f"{where}: expected a list of distinct seeds (integers >= 0), got {seeds!r}")
    return tuple(seeds)
