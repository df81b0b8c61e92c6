"""The end-of-epoch checkpoint, as the trainer writes it: how large it is and what it costs.

Every epoch the trainer builds the checkpoint (``dipe.train.state.make_checkpoint``: both
networks, Adam's moments, the RNG states, the config), serialises it with ``torch.save`` into
memory and writes it with ``dipe.io.atomic_write_bytes`` (temporary file, ``fsync``, rename) to
``last.pt``; ``best.pt`` is a hard link to it. This benchmark does the same for ``mini``'s DiPE
(scratch weights after one Adam step, so the moments exist) into a temporary folder beside the
runs (the same disk), and reports the median of each phase:

- ``build``: ``make_checkpoint`` (copies of the tensors on the CPU);
- ``serialise``: ``torch.save`` into a bytes buffer (CPU work);
- ``write``: ``atomic_write_bytes`` (mostly waiting for the disk: its CPU time is small).

``per_training_s``: ``epochs`` checkpoints of one ``mini`` training; where the last pipeline's
run folders exist, ``training_share`` relates it to their median training time (``done.json``).
"""

from __future__ import annotations

import io
import statistics
import tempfile
from pathlib import Path

from benchmarks.common import Settings, mini_config, table, timed
from benchmarks.pipeline import training_runs

NAME = "checkpoint"


def _after_one_adam_step(cfg):
    import torch

    from benchmarks.step import build

    module, optimizer = build(cfg, "cpu")
    for group in optimizer.param_groups:
        for parameter in group["params"]:
            parameter.grad = torch.zeros_like(parameter)
    optimizer.step()
    return module, optimizer


def run(settings: Settings) -> dict:
    import torch

    from dipe.io import atomic_write_bytes
    from dipe.train.state import make_checkpoint, scheduler_state

    cfg = mini_config()
    module, optimizer = _after_one_adam_step(cfg)
    scheduler = scheduler_state(cfg.train, 1, cfg.train.learning_rate)

    def build():
        return make_checkpoint(epoch=1, step=cfg.train.steps_per_epoch, nets=module.nets,
                               optimizer=optimizer, scheduler=scheduler, cfg=cfg,
                               val={"abs_rel": 0.5}, best={}, world_size=1)

    checkpoint = build()

    def serialise():
        buffer = io.BytesIO()
        torch.save(checkpoint, buffer)
        return buffer.getvalue()

    payload = serialise()
    runs = Path(cfg.base_dir) / cfg.paths.runs
    folder = runs if runs.is_dir() else None  # the disk the trainer writes to, where it exists
    reps, warmup = settings.reps(), 0 if settings.quick else 1
    with tempfile.TemporaryDirectory(prefix=".bench_checkpoint_", dir=folder) as tmp:
        target = Path(tmp) / "last.pt"
        phases = {"build": timed(build, reps, warmup), "serialise": timed(serialise, reps, warmup),
                  "write": timed(lambda: atomic_write_bytes(target, payload), reps, warmup)}
        written = target.stat().st_size
        loaded = torch.load(target, weights_only=True, map_location="cpu")
    per_epoch = sum(p["wall"]["median"] for p in phases.values())
    result = {
        "variant": "dipe", "profile": cfg.profile, "bytes": len(payload), "written_bytes": written,
        "loads_weights_only": sorted(loaded) == sorted(checkpoint),
        "folder": str(folder or tempfile.gettempdir()),
        "phases": {name: {"wall_s": p["wall"]["median"], "cpu_s": p["cpu"]["median"]}
                   for name, p in phases.items()},
        "per_epoch_s": per_epoch, "epochs": cfg.train.epochs,
        "per_training_s": per_epoch * cfg.train.epochs,
    }
    finished = training_runs(Path(cfg.base_dir) / cfg.paths.runs / cfg.profile)
    seconds = [float(r["seconds"]) for r in finished
               if isinstance(r["seconds"], (int, float)) and r["seconds"] > 0]
    if seconds:
        result["training_median_s"] = statistics.median(seconds)
        result["trainings"] = len(seconds)
        result["training_share"] = result["per_training_s"] / result["training_median_s"]
    return result


def report(result: dict) -> str:
    rows = [[name, f"{p['wall_s']:.2f}", f"{p['cpu_s']:.2f}"] for name, p in result["phases"].items()]
    lines = [f"the end-of-epoch checkpoint of {result['profile']}/{result['variant']}: "
             f"{result['bytes'] / 1e6:.0f} MB",
             table(rows, ["phase", "wall s", "CPU s"]),
             f"per epoch {result['per_epoch_s']:.2f} s; x {result['epochs']} epochs = "
             f"{result['per_training_s']:.1f} s per training"]
    if "training_share" in result:
        lines.append(f"= {100 * result['training_share']:.1f} % of the median training "
                     f"({result['training_median_s']:.0f} s, {result['trainings']} run folders)")
    return "\n".join(lines)
