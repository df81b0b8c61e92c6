"""Observers of the training loop: after every optimisation step the loop hands each hook a
:class:`StepRecord`; hooks only watch (they draw no random numbers and change no state of the run).

- :class:`CurveHook`: the training curves (``dvclive/``): means of the loss, its terms and the mask
  fractions over each logging window, plus lr, epoch and the outlier switch. Values that depend on
  the machine are not curves (the curves are a DVC output).
- :class:`TimingHook`: samples per second and peak memory per logging window and over the run
  (``timing.json``, not a DVC output).

A window ends every ``log_every`` steps and at the end of each epoch (:func:`ends_window`).
"""

from __future__ import annotations

import resource
from dataclasses import dataclass
from typing import Any

import torch

from dipe.train.logger import NullLogger

__all__ = ["StepRecord", "CurveHook", "TimingHook", "ends_window", "peak_memory_mb"]


@dataclass(frozen=True)
class StepRecord:
    """One completed optimisation step as the hooks see it."""

    step: int  # global steps completed, this one included
    epoch: int  # 0-based epoch of the step
    step_in_epoch: int  # steps of this epoch completed, this one included
    steps_per_epoch: int
    output: Any  # the training module's ObjectiveOutput (loss (), terms {name: ()}, mask_fraction)
    lr: float
    outlier_on: bool  # the outlier mask was applied in this step
    samples: int  # samples of the global batch (all ranks)
    seconds: float  # wall time of the step on this rank (data loading included)


def ends_window(record: StepRecord, log_every: int) -> bool:
    """Whether ``record``'s step closes a logging window (every ``log_every`` steps, epoch end)."""
    return record.step % log_every == 0 or record.step_in_epoch == record.steps_per_epoch


def peak_memory_mb(device: torch.device) -> float:
    """Peak allocated CUDA memory on a GPU, the peak resident set of the process on the CPU (MiB)."""
    if device.type == "cuda":
        return torch.cuda.max_memory_allocated(device) / 2 ** 20
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB


class CurveHook:
    """Writes the window means of the training values to ``logger`` at each window's end.

    Values are summed as detached tensors on their device; the host reads them (one sync) only
    when a curve point is written, not at every step. ``latest`` holds the last point written."""

    def __init__(self, logger: NullLogger, log_every: int, outlier_used: bool):
        self.logger, self.log_every, self.outlier_used = logger, log_every, outlier_used
        self.sums: dict[str, torch.Tensor] = {}
        self.count = 0
        self.latest: dict[str, float] = {}

    def start_epoch(self, epoch: int) -> None:
        self.sums, self.count = {}, 0

    def __call__(self, record: StepRecord) -> None:
        output = record.output
        values = {"train/loss": output.loss.detach()}
        values.update({f"train/{_flat(k)}": v.detach() for k, v in output.terms.items()})
        values.update({f"mask/{_flat(k)}": v.detach() for k, v in (output.mask_fraction or {}).items()})
        for key, value in values.items():
            value = torch.as_tensor(value, dtype=torch.float64)
            self.sums[key] = self.sums[key] + value if key in self.sums else value
        self.count += 1
        if not ends_window(record, self.log_every):
            return
        keys = list(self.sums)
        totals = torch.stack([self.sums[k].to("cpu") for k in keys]).tolist() if keys else []
        point = {k: v / max(1, self.count) for k, v in zip(keys, totals)}
        point.update({"train/lr": record.lr, "train/epoch": record.epoch + 1,
                      "train/outlier_enabled": float(record.outlier_on and self.outlier_used)})
        self.logger.log(record.step, point)
        self.latest = point
        self.sums, self.count = {}, 0


class TimingHook:
    """Samples per second (training steps only) and peak memory, per window and over the run."""

    def __init__(self, device: torch.device, log_every: int):
        self.device, self.log_every = device, log_every
        self.samples, self.seconds = 0, 0.0  # over the run
        self.window_samples, self.window_seconds = 0, 0.0
        self.windows: list[dict[str, float]] = []  # {"step", "samples_per_second", "peak_memory_mb"}

    def start_epoch(self, epoch: int) -> None:
        self.window_samples, self.window_seconds = 0, 0.0

    def __call__(self, record: StepRecord) -> None:
        self.samples += record.samples
        self.seconds += record.seconds
        self.window_samples += record.samples
        self.window_seconds += record.seconds
        if ends_window(record, self.log_every):
            rate = self.window_samples / self.window_seconds if self.window_seconds else 0.0
            self.windows.append({"step": record.step, "samples_per_second": rate,
                                 "peak_memory_mb": peak_memory_mb(self.device)})
            self.window_samples, self.window_seconds = 0, 0.0

    @property
    def samples_per_second(self) -> float:
        return self.samples / self.seconds if self.seconds else float("nan")


def _flat(name: str) -> str:
    """``"photometric/0"`` -> ``"photometric_0"``: a curve name that is not also a folder of
    curves (``train/photometric`` is the total; dvclive's summary cannot hold both)."""
    return str(name).replace("/", "_")
