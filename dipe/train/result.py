"""What a training run produced: :class:`RunResult`, split on disk into ``done.json`` (what the run
computed: the same bytes on every machine, a DVC output) and ``timing.json`` (how this process
ran: wall time, throughput, memory, resume; not a DVC output)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping

__all__ = ["RunResult", "TIMING_FIELDS", "stored_config"]

TIMING_FIELDS = ("seconds", "samples_per_second", "peak_memory_mb", "resumed_from_epoch")
"""The fields of :class:`RunResult` that depend on the machine or the run's history: ``timing.json``."""


@dataclass(frozen=True)
class RunResult:
    """What a training run produced (``run_dir`` absolute here, relative in ``done.json``)."""

    run_dir: str
    profile: str
    variant: str
    epochs: int
    steps: int
    world_size: int
    selection_metric: str
    best_epoch: int | None
    best_val: dict[str, float] = field(default_factory=dict)
    initial_val: dict[str, float] = field(default_factory=dict)  # step 0, before training
    final_val: dict[str, float] = field(default_factory=dict)
    samples_per_second: float = float("nan")  # over this process's training steps
    peak_memory_mb: float = float("nan")
    seconds: float = 0.0  # wall time of this process's call
    resumed_from_epoch: int | None = None
    skipped: bool = False  # True: the run was finished already and was not retrained
    replicas_in_sync: bool = True  # DDP: the ranks' weights agreed at the end
    # float64 sum of the trained weights on every rank, gathered at the end (rank order)
    replica_checksums: list[float] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def done_record(self, run_dir: str) -> dict[str, Any]:
        """The run's part of ``done.json``: no timing field, ``run_dir`` as given (relative)."""
        record = {k: v for k, v in self.to_json().items() if k not in TIMING_FIELDS}
        return {**record, "run_dir": run_dir}

    def timing_record(self) -> dict[str, Any]:
        """The content of ``timing.json`` (without the logging windows)."""
        return {k: getattr(self, k) for k in TIMING_FIELDS}

    @classmethod
    def from_json(cls, data: Mapping[str, Any], **changes: Any) -> "RunResult":
        """A result from ``done.json`` (and ``timing.json``'s fields, where ``data`` has them)."""
        names = {f.name for f in dataclasses.fields(cls)}
        values = {k: v for k, v in data.items() if k in names}
        for key in ("samples_per_second", "peak_memory_mb"):
            if values.get(key) is None:
                values[key] = float("nan")
        return cls(**{**values, **changes})


def stored_config(config: Mapping[str, Any]) -> dict[str, Any]:
    """A config dict (``dipe.config.to_dict``) as run files store it: without ``base_dir``, the
    absolute folder of ``params.yaml`` on this machine (paths in it are relative to that folder)."""
    return {k: v for k, v in config.items() if k != "base_dir"}
