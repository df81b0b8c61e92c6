"""What every benchmark shares: the machine record, median timing, batches, the JSON output.

Timing rule: a figure is the median of repeated runs in one process after warm-up runs, never one
timed run; every JSON records the load average before and after and the CPU count, because the
machine these numbers come from is usually shared with other work.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

REPO = Path(__file__).resolve().parents[1]
PARAMS = REPO / "params.yaml"
SCHEMES = ("standard", "full_resolution", "weighted")


@dataclass(frozen=True)
class Settings:
    """What the command line chose. ``quick``: the fewest repeats and smallest sizes that still
    exercise every code path (for the tests; the figures are not meaningful)."""

    out: Path
    quick: bool = False
    device: str = "cpu"
    repeats: int = 5
    threads: int = 1
    profile: str = "mini"  # the world ``step`` reads batches from (smoke: the tests)

    def reps(self, normal: int | None = None) -> int:
        return 2 if self.quick else (normal or self.repeats)

    @property
    def clock(self) -> str:
        """Which time the tables show: process CPU time on one CPU thread (robust to other load on
        a shared machine: it counts this process's work only), else wall-clock time."""
        return "cpu" if self.device == "cpu" and self.threads == 1 else "wall"


def now() -> tuple[float, float]:
    """(wall-clock, this process's CPU) seconds."""
    return time.perf_counter(), time.process_time()


class Stopwatch:
    """Collects (wall, CPU) durations of named phases; ``summary()`` gives each one's
    ``{"wall": summarise(...), "cpu": summarise(...)}``."""

    def __init__(self, device: Any = "cpu"):
        self.device = device
        self.wall: dict[str, list[float]] = {}
        self.cpu: dict[str, list[float]] = {}

    def mark(self) -> tuple[float, float]:
        sync(self.device)
        return now()

    def add(self, name: str, start: tuple[float, float], end: tuple[float, float]) -> None:
        self.wall.setdefault(name, []).append(end[0] - start[0])
        self.cpu.setdefault(name, []).append(end[1] - start[1])

    def summary(self) -> dict[str, dict[str, Any]]:
        return {name: {"wall": summarise(self.wall[name]), "cpu": summarise(self.cpu[name])}
                for name in self.wall}


def median(timing: Mapping[str, Any], clock: str) -> float:
    """The median of a Stopwatch summary entry in ``clock`` ("cpu" or "wall")."""
    return float(timing[clock]["median"])


def timed(fn: Callable[[], Any], repeats: int, warmup: int = 1, device: Any = "cpu") -> dict:
    """``fn`` run ``warmup`` times untimed, then ``repeats`` times: ``{"wall": ..., "cpu": ...}``."""
    if repeats < 1:
        raise ValueError(f"repeats = {repeats}: need at least 1")
    for _ in range(warmup):
        fn()
    watch = Stopwatch(device)
    for _ in range(repeats):
        start = watch.mark()
        fn()
        watch.add("fn", start, watch.mark())
    return watch.summary()["fn"]


def machine(device: str = "cpu") -> dict[str, Any]:
    """The machine record of every JSON (load average sampled now)."""
    import torch

    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        usable = os.cpu_count()
    record = {
        "cpu_count": os.cpu_count(),
        "usable_cores": usable,
        "loadavg": list(os.getloadavg()),
        "torch_threads": torch.get_num_threads(),
        "torch": torch.__version__,
        "python": platform.python_version(),
        "processor": platform.processor() or platform.machine(),
        "device": device,
        "shared_machine_note": ("load average > 0 before a benchmark means other processes "
                                "shared the cores; compare figures of one run only"),
    }
    if device.startswith("cuda"):
        record["gpu"] = torch.cuda.get_device_name(torch.device(device))
    return record


def sync(device: Any) -> None:
    """Wait for queued GPU work (a no-op on the CPU), so that a timer sees finished work."""
    import torch

    if str(device).startswith("cuda"):
        torch.cuda.synchronize()


def summarise(times: Sequence[float]) -> dict[str, Any]:
    """``{"median", "min", "max", "n", "all"}`` of a list of seconds."""
    if not times:
        raise ValueError("no timings to summarise")
    return {"median": statistics.median(times), "min": min(times), "max": max(times),
            "n": len(times), "all": list(times)}


def write_result(out: Path, name: str, body: Mapping[str, Any], device: str = "cpu",
                 loadavg_before: Sequence[float] | None = None) -> Path:
    """``out/<name>.json`` (atomic): ``{"benchmark", "machine", "loadavg_before", "results"...}``."""
    from dipe.io import atomic_write_json

    record = {"benchmark": name, "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
              "machine": machine(device), "loadavg_before": list(loadavg_before or []), **body}
    return atomic_write_json(Path(out) / f"{name}.json", record)


def mini_config(*overrides: str, variant: str = "dipe", profile: str = "mini") -> Any:
    """The ``params.yaml`` config of ``variant`` on ``profile`` with ``overrides``."""
    from dipe.config import load_config

    return load_config(variant, profile, list(overrides), params_path=PARAMS)


def training_epochs(cfg: Any, dataset: Any) -> Iterator[list[int]]:
    """The sample indices of each epoch of a one-process training of ``cfg`` on ``dataset``, in
    the trainer's order (``dipe.train.sampling.epoch_indices``; endless: epochs 0, 1, ...)."""
    from dipe.train.sampling import epoch_indices
    from dipe.train.schedule import steps_per_epoch

    steps = steps_per_epoch(cfg.train, len(dataset), cfg.batch_size)
    epoch = 0
    while True:
        yield epoch_indices(len(dataset), cfg.train.draws_seed, epoch, 0, 1, steps * cfg.batch_size)
        epoch += 1


def batch_to_device(batch: Mapping[str, Any], device: Any) -> Any:
    """A collated batch on ``device`` exactly as the trainer moves it (``dipe.train.tasks.to_device``;
    where the loader hands over uint8 images, their conversion to float happens there too)."""
    from dipe.train.tasks import to_device

    return to_device(batch, device)


def table(rows: Sequence[Sequence[Any]], header: Sequence[str]) -> str:
    """A plain text table (numbers formatted by the caller)."""
    cells = [list(map(str, header))] + [[str(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths)))
             for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
