"""What a run keeps on disk and how it is compared: random-number-generator states, the part of
the configuration that defines a run, and the checkpoint dictionary.

A checkpoint holds tensors and plain values only, so it loads with ``torch.load(weights_only=True)``
(``dipe.io.load_checkpoint``). Layout (docs/contracts.md)::

    {"epoch": completed epochs, "step": completed steps, "depth": state_dict, "pose": state_dict
     (absent without a pose net), "optimizer": state_dict, "scheduler": {...}, "rng": {...},
     "config": plain nested dict of the resolved Config less base_dir, "val": {metric: value}, "best": {...},
     "world_size": int}
"""

from __future__ import annotations

import hashlib
import random
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import torch

from dipe import kernels
from dipe.config import Config, to_dict
from dipe.train.result import stored_config

__all__ = ["capture_rng", "restore_rng", "run_identity", "config_differences", "make_checkpoint",
           "scheduler_state",
           "code_fingerprint", "TRAINING_CODE"]

# Settings that do not change what a run computes: a run is not retrained when only these differ.
_NOT_IDENTITY = {
    ("train", "log_every"),
    ("data", "num_workers"),
    ("method", "label"),
}
_SECTIONS = ("data", "synthetic", "train", "method")


def capture_rng() -> dict[str, Any]:
    """The torch (CPU and CUDA), numpy and Python generator states as tensors and plain values."""
    np_state = np.random.get_state()
    state: dict[str, Any] = {
        "torch": torch.get_rng_state(),
        "numpy": {"name": str(np_state[0]), "keys": torch.from_numpy(np_state[1].astype(np.int64)),
                  "pos": int(np_state[2]), "has_gauss": int(np_state[3]),
                  "cached_gaussian": float(np_state[4])},
        "python": _to_lists(random.getstate()),
    }
    if torch.cuda.is_available():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def restore_rng(state: Mapping[str, Any]) -> None:
    """Inverse of :func:`capture_rng`."""
    torch.set_rng_state(state["torch"])
    n = state["numpy"]
    np.random.set_state((n["name"], n["keys"].numpy().astype(np.uint32), n["pos"], n["has_gauss"],
                         n["cached_gaussian"]))
    random.setstate(_to_tuples(state["python"]))
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


def _to_lists(obj: Any) -> Any:
    return [_to_lists(o) for o in obj] if isinstance(obj, (list, tuple)) else obj


def _to_tuples(obj: Any) -> Any:
    return tuple(_to_tuples(o) for o in obj) if isinstance(obj, (list, tuple)) else obj


def run_identity(cfg: Config | Mapping[str, Any]) -> dict[str, Any]:
    """The settings that define a run (data, synthetic world, training, method), minus those that
    only change logging or speed. Two configs with the same identity compute the same run."""
    full = to_dict(cfg) if not isinstance(cfg, Mapping) else dict(cfg)
    identity = {}
    for section in _SECTIONS:
        values = dict(full.get(section) or {})
        for sec, key in _NOT_IDENTITY:
            if sec == section:
                values.pop(key, None)
        identity[section] = values
    return identity


TRAINING_CODE: tuple[str, ...] = (
    "train", "optim.py", "nets", "data", "objective.py", "masks.py", "photometric.py", "geometry.py",
    "metrics.py", "evaluate/eigen.py", "evaluate/regions.py", "evaluate/bias.py", "evaluate/bootstrap.py")
"""The package's source that decides what a training run computes (paths under ``dipe/``; the
validation that picks ``best.pt`` follows the evaluator's Eigen and region rules). ``dvc.yaml``'s
and ``study/dvc.yaml``'s training stages depend on these and on ``dipe/config``, whose result the
run's configuration identity (:func:`run_identity`) holds (a test keeps them equal). The rest (the
command line, the pipeline's lists, reports, the world's generator, whose manifest counts instead)
cannot change a run, so changing it retrains nothing."""


def _training_sources(package: Path) -> list[Path]:
    """The files of :data:`TRAINING_CODE` (``.py``, ``.yaml``, ``.sha256``), sorted."""
    files = []
    for entry in TRAINING_CODE:
        path = package / entry
        candidates = [path] if path.is_file() else sorted(path.rglob("*"))
        files += [f for f in candidates if f.is_file() and "__pycache__" not in f.parts
                  and f.suffix in (".py", ".yaml", ".sha256")]
    return sorted(files)


def code_fingerprint(cfg: Config) -> str:
    """SHA-256 of what, besides the configuration, decides what a run computes: the source of
    :data:`TRAINING_CODE`, for a synthetic world its manifest (which hashes the generator's
    source and settings) and, where the CPU kernels are not pinned to AVX2, the machine's
    (``dipe.kernels.identity``: a run resumed under other kernels is another run). A run folder
    whose fingerprint differs was trained by other code (``train(..., restart_if_changed=True)``)."""
    package = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in _training_sources(package):
        digest.update(str(path.relative_to(package)).encode() + b"\0" + path.read_bytes())
    manifest = cfg.resolve_path(cfg.data.root) / "synthetic_manifest.json"
    if cfg.data.synthetic and manifest.is_file():
        digest.update(b"world\0" + manifest.read_bytes())
    machine_kernels = kernels.identity()
    if machine_kernels is not None:
        digest.update(b"kernels\0" + machine_kernels.encode())
    return digest.hexdigest()


def config_differences(old: Mapping[str, Any], new: Mapping[str, Any], prefix: str = "") -> list[str]:
    """``["train.epochs: 2 -> 3", ...]``: the leaves where two nested dicts differ."""
    out = []
    for key in sorted(set(old) | set(new), key=str):
        where = f"{prefix}{key}"
        a, b = old.get(key, "<absent>"), new.get(key, "<absent>")
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            out.extend(config_differences(a, b, where + "."))
        elif a != b:
            out.append(f"{where}: {a!r} -> {b!r}")
    return out


def scheduler_state(train: Any, epoch: int, lr: float) -> dict[str, Any]:
    """The checkpoint's ``scheduler`` entry after ``epoch`` epochs of ``train`` (a
    ``TrainConfig``): the multistep schedule's settings and ``lr``, the rate of the last step."""
    return {"kind": "multistep", "base_lr": train.learning_rate,
            "milestones": list(train.lr_milestones), "gamma": train.lr_gamma,
            "warmup_steps": train.lr_warmup_steps, "epoch": int(epoch), "lr": float(lr)}


def make_checkpoint(*, epoch: int, step: int, nets: Mapping[str, torch.nn.Module],
                    optimizer: torch.optim.Optimizer, scheduler: Mapping[str, Any], cfg: Config,
                    val: Mapping[str, float], best: Mapping[str, Any], world_size: int) -> dict:
    """The checkpoint dictionary (see the module docstring); ``nets`` maps "depth"/"pose" to the
    unwrapped networks."""
    checkpoint: dict[str, Any] = {
        "epoch": int(epoch),
        "step": int(step),
        "optimizer": optimizer.state_dict(),
        "scheduler": dict(scheduler),
        "rng": capture_rng(),
        "config": stored_config(to_dict(cfg)),  # no base_dir: the same bytes on every machine
        "code": code_fingerprint(cfg),
        "val": {k: float(v) for k, v in val.items()},
        "best": dict(best),
        "world_size": int(world_size),
    }
    for name, net in nets.items():
        # contiguous: a channels-last run's checkpoint has the same layout as any other's
        checkpoint[name] = {k: v.detach().cpu().contiguous() for k, v in net.state_dict().items()}
    return checkpoint
