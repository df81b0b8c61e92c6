"""The run folder ``cfg.run_dir`` (``runs/<profile>/<variant>``): what it holds, whether it is this
run (configuration and code), discarding a stale one, resuming from it and marking it done.

Layout::

    checkpoints/last.pt   every epoch (atomic); a killed run resumes from it
    checkpoints/best.pt   the epoch with the best validation selection metric
    dvclive/              metrics.json + plots/metrics/**.tsv (dvc metrics / dvc plots)
    snapshots/            Fig. 3 photometric-error snapshots (dipe.train.snapshots)
    done.json             written last: the run is finished; the same config is not retrained
    timing.json           this machine's wall time, throughput and memory (not a DVC output)

Everything but ``timing.json`` is a DVC output and holds no wall time, machine measurement or
absolute path (``dipe.train.result``), so the same run gives the same bytes on any machine.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Any, Callable, Mapping

from dipe.config import Config
from dipe.errors import CheckpointError
from dipe.io import atomic_write_bytes, atomic_write_json, load_checkpoint, read_json
from dipe.train import state as run_state
from dipe.train.distributed import DistContext

__all__ = ["RunConflictError", "RunFolder", "run_paths"]


class RunConflictError(RuntimeError):
    """The run folder holds a run of a different configuration."""


def run_paths(run_dir: str | Path) -> dict[str, Path]:
    """The files and folders of a run folder by name (see the module docstring)."""
    run_dir = Path(run_dir)
    return {"run": run_dir, "last": run_dir / "checkpoints" / "last.pt",
            "best": run_dir / "checkpoints" / "best.pt", "dvclive": run_dir / "dvclive",
            "snapshots": run_dir / "snapshots", "done": run_dir / "done.json",
            "timing": run_dir / "timing.json"}


class RunFolder:
    """The run folder of ``cfg`` as seen from one rank: rank 0 writes, every rank reads."""

    def __init__(self, cfg: Config, ctx: DistContext, say: Callable[[str], None] = lambda m: None):
        self.cfg, self.ctx, self.say = cfg, ctx, say
        self.paths = run_paths(cfg.run_dir)
        self.identity = run_state.run_identity(cfg)

    def relative(self, path: Path) -> str:
        """``path`` relative to the folder of ``params.yaml`` where it lies inside it."""
        try:
            return Path(path).resolve().relative_to(Path(self.cfg.base_dir).resolve()).as_posix()
        except ValueError:
            return str(path)

    # ------------------------------------------------------------------ is it this run?
    def check_identity(self, stored: Mapping[str, Any], where: Path) -> None:
        """Raise :class:`RunConflictError` if the stored config is not this run's."""
        differences = run_state.config_differences(run_state.run_identity(stored), self.identity)
        if differences:
            shown = "; ".join(differences[:8]) + (" ..." if len(differences) > 8 else "")
            raise RunConflictError(
                f"{where} belongs to a run with a different configuration ({shown}); pass "
                f"--restart (restart=True) to discard it, or train into another runs folder")

    def stale(self) -> str | None:
        """Why what the run folder holds is not this run (config or code), or None."""
        for key in ("done", "last"):
            if not self.paths[key].is_file():
                continue
            try:
                stored = read_json(self.paths[key]) if key == "done" else load_checkpoint(self.paths[key])
            except (CheckpointError, ValueError, OSError):
                return f"{self.paths[key].name} cannot be read"
            differences = run_state.config_differences(run_state.run_identity(stored.get("config", {})),
                                                       self.identity)
            if differences:
                return f"its configuration differs ({'; '.join(differences[:3])})"
            if stored.get("code") != run_state.code_fingerprint(self.cfg):
                return "it was trained by other code (or on another synthetic world)"
            return None
        return None

    # ------------------------------------------------------------------ before training
    def prepare(self, restart: bool, restart_if_changed: bool = False) -> None:
        """Discard the folder's content if asked to (or if stale, with ``restart_if_changed``);
        make sure ``snapshots/`` exists (a DVC output, empty where no snapshot is due: dorn)."""
        if restart_if_changed and not restart:
            reason = self.stale()
            if reason:
                self.say(f"discarding the run folder: {reason}")
                restart = True
        if restart:
            self.discard()
        if self.ctx.is_main:
            self.paths["snapshots"].mkdir(parents=True, exist_ok=True)

    def discard(self) -> None:
        """Remove what a run wrote (rank 0), then wait for every rank."""
        if self.ctx.is_main:
            for key in ("last", "best", "done", "timing"):
                self.paths[key].unlink(missing_ok=True)
            for key in ("dvclive", "snapshots"):
                shutil.rmtree(self.paths[key], ignore_errors=True)
        self.ctx.barrier()

    def finished(self) -> dict[str, Any] | None:
        """``done.json`` of this run, or None when the run is not finished."""
        if not self.paths["done"].is_file():
            return None
        done = read_json(self.paths["done"])
        self.check_identity(done.get("config", {}), self.paths["done"])
        return done

    def timing(self) -> dict[str, Any]:
        """``timing.json``, or ``{}`` where there is none (an older run, another machine)."""
        try:
            return dict(read_json(self.paths["timing"]))
        except (FileNotFoundError, ValueError):
            return {}

    def resume_checkpoint(self) -> dict[str, Any] | None:
        """``checkpoints/last.pt`` of this run to resume from, or None for a fresh start."""
        if not self.paths["last"].is_file():
            return None
        try:
            checkpoint = load_checkpoint(self.paths["last"])
        except CheckpointError as err:
            raise CheckpointError(
                f"cannot resume {self.cfg.profile}/{self.cfg.variant}: {err} (--restart "
                "discards the run folder and trains again)") from None
        self.check_identity(checkpoint.get("config", {}), self.paths["last"])
        return checkpoint

    def last_checkpoint_path(self) -> str | None:
        """The path of ``last.pt`` where it exists (what a stopped run can resume from)."""
        return str(self.paths["last"]) if self.paths["last"].is_file() else None

    # ------------------------------------------------------------------ writing (rank 0)
    def write_checkpoint(self, data: bytes, best: bool) -> None:
        """``last.pt`` becomes ``data`` (serialised); ``best.pt`` a copy of it where ``best``."""
        atomic_write_bytes(self.paths["last"], data)
        if best:
            _copy_atomically(self.paths["last"], self.paths["best"])

    def write_done(self, record: Mapping[str, Any], timing: Mapping[str, Any]) -> None:
        """``timing.json``, then ``done.json`` (last: the run is finished)."""
        atomic_write_json(self.paths["timing"], dict(timing))
        atomic_write_json(self.paths["done"], dict(record))


def _copy_atomically(source: Path, target: Path) -> None:
    """``target`` becomes a copy of ``source``: a hard link (the next atomic write of ``source``
    makes a new file, so the link keeps this content), or a full copy where links are not
    possible; either way through a temporary name and a rename."""
    tmp = target.with_name(f".{target.name}.link.tmp")
    tmp.unlink(missing_ok=True)
    try:
        os.link(source, tmp)
    except OSError:
        shutil.copyfile(source, tmp)
    os.replace(tmp, target)
