"""The training loop: one variant of ``params.yaml`` from its resolved config to checkpoints,
curves and snapshots, resumable and runnable under ``torchrun``.

Run folder ``cfg.run_dir`` (``runs/<profile>/<variant>``)::

    checkpoints/last.pt   every epoch (atomic); a killed run resumes from it
    checkpoints/best.pt   the epoch with the best validation selection metric
    dvclive/              metrics.json + plots/metrics/**.tsv (dvc metrics / dvc plots)
    snapshots/            Fig. 3 photometric-error snapshots (dipe.train.snapshots)
    done.json             written last: the run is finished; the same config is not retrained

Order of one epoch: lr set from the epoch, the rank's batches in the (draws seed, epoch) order, each step
checked for a non-finite loss before the optimiser step; then, on rank 0, validation, the snapshot
(if due), the checkpoint (RNG states captured after everything that draws random numbers), so a
resumed run continues bit-exactly on the CPU.
"""

from __future__ import annotations

import dataclasses
import resource
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import torch
from torch.utils.data import DataLoader, Subset
from tqdm import tqdm

from dipe.config import Config, load_config, to_dict
from dipe.data import worker_init_fn
from dipe.errors import CheckpointError
from dipe.io import atomic_write_bytes, atomic_write_json, load_checkpoint, read_json
from dipe.optim import adam
from dipe.train import state as run_state
from dipe.train.distributed import DistContext, cpu_threads, init_distributed
from dipe.train.guards import NonFiniteLossError, first_non_finite
from dipe.train.logger import NullLogger, RunLogger
from dipe.train.sampling import IndexSampler, derived_seed, epoch_indices, validation_indices
from dipe.train.schedule import (learning_rate, per_rank_batch, snapshot_epochs, step_learning_rate,
                                 steps_per_epoch)
from dipe.train.snapshots import photometric_snapshot, save_snapshot
from dipe.train.tasks import TrainingModule, build_training_module, to_device
from dipe.train.validate import collate, validate

__all__ = ["RunResult", "RunConflictError", "train", "train_variant", "run_paths"]


class RunConflictError(RuntimeError):
    """The run folder holds a run of a different configuration."""


@dataclass(frozen=True)
class RunResult:
    """What a training run produced (also the content of ``done.json``)."""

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

    @classmethod
    def from_json(cls, data: Mapping[str, Any], **changes: Any) -> "RunResult":
        names = {f.name for f in dataclasses.fields(cls)}
        values = {k: v for k, v in data.items() if k in names}
        for key in ("samples_per_second", "peak_memory_mb"):
            if values.get(key) is None:
                values[key] = float("nan")
        return cls(**{**values, **changes})


def run_paths(run_dir: str | Path) -> dict[str, Path]:
    run_dir = Path(run_dir)
    return {"run": run_dir, "last": run_dir / "checkpoints" / "last.pt",
            "best": run_dir / "checkpoints" / "best.pt", "dvclive": run_dir / "dvclive",
            "snapshots": run_dir / "snapshots", "done": run_dir / "done.json"}


def train_variant(variant: str, profile: str | None = None, overrides: Sequence[str] = (),
                  params_path: str | Path = "params.yaml", restart: bool = False) -> RunResult:
    """Resolve ``variant`` from ``params.yaml`` and :func:`train` it (the notebooks' call)."""
    return train(load_config(variant, profile, overrides, params_path), restart=restart)


def train(cfg: Config, restart: bool = False, restart_if_changed: bool = False) -> RunResult:
    """Train ``cfg``'s variant into ``cfg.run_dir``; resume a killed run, skip a finished one.

    ``restart=True`` discards what the run folder holds first. ``restart_if_changed=True`` discards
    it only when it was trained with another configuration or other code
    (:func:`dipe.train.state.code_fingerprint`), and otherwise resumes or skips: what a pipeline
    stage wants, since the stage reruns after a change but also after an interruption. Under ``torchrun`` this joins the
    process group; rank 0 logs, validates and writes. Raises :class:`RunConflictError` when the run
    folder holds a different configuration, :class:`NonFiniteLossError` when the loss turns NaN/Inf.
    """
    ctx = init_distributed()
    saved = (torch.get_num_threads(), torch.are_deterministic_algorithms_enabled(),
             torch.is_deterministic_algorithms_warn_only_enabled(),
             torch.backends.cudnn.deterministic, torch.backends.cudnn.benchmark)
    try:
        _configure_determinism(cfg, ctx)
        return _Run(cfg, ctx).execute(restart, restart_if_changed)
    finally:
        torch.set_num_threads(saved[0])
        torch.use_deterministic_algorithms(saved[1], warn_only=saved[2])
        torch.backends.cudnn.deterministic, torch.backends.cudnn.benchmark = saved[3], saved[4]
        ctx.close()


def _configure_determinism(cfg: Config, ctx: DistContext) -> None:
    if ctx.device.type == "cpu":
        torch.set_num_threads(cfg.train.cpu_threads or cpu_threads(ctx.local_world_size))
        if cfg.train.deterministic:
            torch.use_deterministic_algorithms(True, warn_only=True)
    else:
        torch.backends.cudnn.deterministic = cfg.train.deterministic
        torch.backends.cudnn.benchmark = not cfg.train.deterministic


DATASETS_WITHOUT_DEPTH = ("kitti_odometry", "folder")  # folder: your own frames (dipe.data.folder)
"""Datasets whose validation split has no depth ground truth: their runs select by the loss."""


def _datasets(cfg: Config) -> tuple[Any, Any]:
    """The training split (augmented as the config says) and the validation split (plain, with
    depth ground truth where the dataset has it: KITTI odometry has none, and its runs are
    selected by the validation loss) from ``dipe.data``. Validation ground truth that a dataset
    should have but cannot be read is the reader's error (no switch to selecting by loss)."""
    from dipe.data import build_dataset

    with_depth = cfg.method.dataset not in DATASETS_WITHOUT_DEPTH
    train_set = build_dataset(cfg, "train")
    val_set = build_dataset(cfg, "val", augment=False, with_depth=with_depth)
    if with_depth:
        val_set[0]  # reads the first sample's ground truth now: a missing file fails here
    return train_set, val_set


def _seed_everything(seed: int) -> None:
    import random

    random.seed(seed)
    np.random.seed(seed % 2 ** 32)
    torch.manual_seed(seed)


def _peak_memory_mb(device: torch.device) -> float:
    if device.type == "cuda":
        return torch.cuda.max_memory_allocated(device) / 2 ** 20
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB


def _training_module(method: Any, weights: str, decoder_weights: str | None = None) -> TrainingModule:
    return build_training_module(method, weights=weights, decoder_weights=decoder_weights)


def _weights_arguments(cfg: Config) -> dict[str, str | None]:
    """``build_training_module``'s ``weights`` and ``decoder_weights``: the file names of
    ``train.weights`` / ``train.decoder_weights`` resolved against ``cfg.base_dir``."""
    weights, decoder = cfg.train.weights, cfg.train.decoder_weights
    return {"weights": weights if weights in ("imagenet", "scratch") else str(cfg.resolve_path(weights)),
            "decoder_weights": None if decoder is None else str(cfg.resolve_path(decoder))}


class _Run:
    """One call of :func:`train` on one rank."""

    def __init__(self, cfg: Config, ctx: DistContext):
        self.cfg, self.ctx = cfg, ctx
        self.paths = run_paths(cfg.run_dir)
        self.identity = run_state.run_identity(cfg)
        self.log: NullLogger = NullLogger()
        self.started = time.perf_counter()

    # ------------------------------------------------------------------ bookkeeping
    def _say(self, message: str) -> None:
        if self.ctx.is_main:
            tqdm.write(f"[train {self.cfg.profile}/{self.cfg.variant}] {message}")

    def _check_identity(self, stored: Mapping[str, Any], where: Path) -> None:
        differences = run_state.config_differences(run_state.run_identity(stored), self.identity)
        if differences:
            shown = "; ".join(differences[:8]) + (" ..." if len(differences) > 8 else "")
            raise RunConflictError(
                f"{where} belongs to a run with a different configuration ({shown}); pass "
                f"--restart (restart=True) to discard it, or train into another runs folder")

    def _discard(self) -> None:
        if self.ctx.is_main:
            for key in ("last", "best", "done"):
                self.paths[key].unlink(missing_ok=True)
            for key in ("dvclive", "snapshots"):
                shutil.rmtree(self.paths[key], ignore_errors=True)
        self.ctx.barrier()

    # ------------------------------------------------------------------ the run
    def _stale(self) -> str | None:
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

    def execute(self, restart: bool, restart_if_changed: bool = False) -> RunResult:
        if restart_if_changed and not restart:
            reason = self._stale()
            if reason:
                self._say(f"discarding the run folder: {reason}")
                restart = True
        if restart:
            self._discard()
        if self.ctx.is_main:  # a run folder always has it (empty where no snapshot is due: dorn)
            self.paths["snapshots"].mkdir(parents=True, exist_ok=True)
        if self.paths["done"].is_file():
            done = read_json(self.paths["done"])
            self._check_identity(done.get("config", {}), self.paths["done"])
            self._say(f"already trained ({self.paths['done']}); not retraining")
            return RunResult.from_json(done, skipped=True, seconds=time.perf_counter() - self.started)
        checkpoint = None
        if self.paths["last"].is_file():
            try:
                checkpoint = load_checkpoint(self.paths["last"])
            except CheckpointError as err:
                raise CheckpointError(
                    f"cannot resume {self.cfg.profile}/{self.cfg.variant}: {err} (--restart "
                    "discards the run folder and trains again)") from None
            self._check_identity(checkpoint.get("config", {}), self.paths["last"])
        self._build()
        if checkpoint is not None:
            self._load(checkpoint)
        self._connect(resuming=checkpoint is not None)
        # Random state: seeded (fresh) or restored (resume) last, so that nothing set up above
        # (DDP, dvclive, loaders) can shift what the epochs draw.
        if checkpoint is not None:
            run_state.restore_rng(checkpoint["rng"])
        else:
            _seed_everything(derived_seed("run", self.cfg.train.draws_seed, self.ctx.rank))
            self._before_training()
        try:
            for epoch in range(self.start_epoch, self.cfg.train.epochs):
                self._train_epoch(epoch)
                self._end_epoch(epoch)
        finally:
            self.log.close()
        return self._finish(resumed_from=self.start_epoch if checkpoint is not None else None)

    def _build(self) -> None:
        """Networks, optimiser, datasets and the step count; the state of a fresh run."""
        cfg, ctx = self.cfg, self.ctx
        _seed_everything(derived_seed("init", cfg.train.seed))  # identical weights on every rank
        self.module = _training_module(cfg.method, **_weights_arguments(cfg)).to(ctx.device)
        self.parameters = [p for net in self.module.nets.values() for p in net.parameters()]
        self.optimizer = adam(self.parameters, lr=learning_rate(cfg.train, 0))
        self.train_set, self.val_set = _datasets(cfg)
        if not 0 <= cfg.train.snapshot_index < len(self.val_set):
            raise ValueError(f"train.snapshot_index = {cfg.train.snapshot_index}: the validation "
                             f"split has {len(self.val_set)} samples")
        self.batch_size = per_rank_batch(cfg.batch_size, ctx.world_size)  # cfg's is the global batch
        self.steps = steps_per_epoch(cfg.train, len(self.train_set), self.batch_size, ctx.world_size)
        self.due_snapshots = set(snapshot_epochs(cfg.train)) if self.module.photometric else set()
        self.start_epoch, self.step = 0, 0
        self.best: dict[str, Any] = {}
        self.initial_val: dict[str, float] = {}
        self.last_val: dict[str, float] = {}
        self.samples_seen, self.train_seconds = 0, 0.0

    def _load(self, checkpoint: Mapping[str, Any]) -> None:
        """The state of a checkpoint (all but the random state, restored last)."""
        for name, net in self.module.nets.items():
            if name not in checkpoint:
                raise ValueError(f"{self.paths['last']}: no {name!r} weights in the checkpoint")
            net.load_state_dict(checkpoint[name])
        self.optimizer.load_state_dict(checkpoint["optimizer"])
        self.start_epoch, self.step = int(checkpoint["epoch"]), int(checkpoint["step"])
        self.best = dict(checkpoint.get("best") or {})
        self.initial_val = dict(checkpoint.get("initial_val") or {})
        self.last_val = dict(checkpoint.get("val") or {})
        if int(checkpoint.get("world_size", 1)) != self.ctx.world_size:
            self._say(f"resuming a run of {checkpoint.get('world_size')} ranks on "
                      f"{self.ctx.world_size}: the data order differs from an uninterrupted run")
        self._say(f"resuming after epoch {self.start_epoch} (step {self.step}) from {self.paths['last']}")

    def _connect(self, resuming: bool) -> None:
        """DDP wrapping, the logger (rank 0), the validation loader and the snapshot sample."""
        cfg, ctx = self.cfg, self.ctx
        self.network: torch.nn.Module = self.module
        if ctx.distributed:
            # find_unused_parameters: heads unused with num_scales < 4; it also finds the loss
            # inside the dataclass the forward returns (static_graph would not)
            self.network = torch.nn.parallel.DistributedDataParallel(
                self.module, device_ids=[ctx.device.index] if ctx.device.type == "cuda" else None,
                find_unused_parameters=True)
        if ctx.is_main:
            self.log = RunLogger(self.paths["dvclive"], resume_step=self.step if resuming else None)
        subset = validation_indices(len(self.val_set), cfg.train.val_fraction, cfg.train.val_max_samples)
        self.val_loader = DataLoader(Subset(self.val_set, subset), batch_size=self.batch_size,
                                     shuffle=False, num_workers=cfg.data.num_workers,
                                     collate_fn=collate, worker_init_fn=worker_init_fn)
        self.snapshot_batch = to_device(collate([self.val_set[cfg.train.snapshot_index]]), ctx.device)
        outlier = "outlier" in cfg.method.masks and cfg.train.outlier_warmup_steps > 0
        if outlier and self.step < cfg.train.outlier_warmup_steps:
            self._say(f"outlier masking is off for the first {cfg.train.outlier_warmup_steps} "
                      "steps (warm-up)")

    def _validate(self) -> dict[str, float]:
        from dipe.evaluate.eigen import depth_scale_factor

        cfg = self.cfg
        return validate(self.module, self.val_loader, self.ctx.device,
                        median_scaling=cfg.method.supervision == "mono",
                        depth_scale=depth_scale_factor(cfg.method.supervision, cfg.method.stereo_baseline),
                        min_depth=cfg.evaluate.min_depth, max_depth=cfg.evaluate.max_depth,
                        crop=cfg.method.dataset != "cityscapes", total=len(self.val_loader), progress=self.ctx.is_main)

    def _snapshot(self, epoch: int) -> None:
        if epoch in self.due_snapshots:
            data = photometric_snapshot(self.module, self.snapshot_batch, self.cfg.method.outlier_lower,
                                        self.cfg.method.outlier_upper)
            save_snapshot(self.paths["run"], epoch, self.step, self.cfg.train.snapshot_index, data)

    def _before_training(self) -> None:
        """Step 0: validation (the start of the curves) and the first snapshot, on rank 0."""
        if self.ctx.is_main:
            self.initial_val = self._validate()
            self.log.log(0, {f"val/{k}": v for k, v in self.initial_val.items()})
            self._say("step 0 validation: " + _fmt(self.initial_val))
            self._snapshot(0)
        self.ctx.barrier()

    def _train_epoch(self, epoch: int) -> None:
        """One epoch of optimisation steps on this rank's share of the (seed, epoch) order."""
        cfg, ctx = self.cfg, self.ctx
        indices = epoch_indices(len(self.train_set), cfg.train.draws_seed, epoch, ctx.rank,
                                ctx.world_size, self.steps * self.batch_size)
        loader = DataLoader(
            self.train_set, batch_size=self.batch_size, sampler=IndexSampler(indices),
            drop_last=True, num_workers=cfg.data.num_workers, collate_fn=collate,
            generator=torch.Generator().manual_seed(derived_seed("loader", cfg.train.draws_seed, epoch,
                                                                 ctx.rank)),
            pin_memory=ctx.device.type == "cuda", worker_init_fn=worker_init_fn)
        outlier_used = "outlier" in cfg.method.masks
        warmup = cfg.train.outlier_warmup_steps
        self.network.train()
        window = _Window()
        bar = tqdm(loader, total=self.steps, desc=f"epoch {epoch + 1}/{cfg.train.epochs}",
                   disable=not ctx.is_main, leave=False)
        tick = time.perf_counter()
        for batch in bar:
            outlier_enabled = self.step >= warmup
            if outlier_used and warmup > 0 and self.step == warmup:
                self._say(f"outlier masking switches on at step {self.step + 1}")
            step_lr = step_learning_rate(cfg.train, epoch, self.step)
            for group in self.optimizer.param_groups:
                group["lr"] = step_lr
            batch = to_device(batch, ctx.device)
            output = self.network(batch, outlier_enabled=outlier_enabled)
            culprit = first_non_finite(output.loss, output.terms)
            if not ctx.all_true(culprit is None):
                name, value = culprit if culprit else ("(on another rank)", float("nan"))
                last = str(self.paths["last"]) if self.paths["last"].is_file() else None
                raise NonFiniteLossError(self.step + 1, name, value, last)
            self.optimizer.zero_grad(set_to_none=True)
            output.loss.backward()
            self.optimizer.step()
            self.step += 1
            now = time.perf_counter()
            samples = batch["color_aug"].shape[0] * ctx.world_size
            window.add(output, samples, now - tick)
            self.samples_seen += samples
            self.train_seconds += now - tick
            if self.step % cfg.train.log_every == 0 or window.steps == self.steps:
                values = window.means()
                values.update({"train/lr": step_lr, "train/epoch": epoch + 1,
                               "train/outlier_enabled": float(outlier_enabled and outlier_used),
                               "train/peak_memory_mb": _peak_memory_mb(ctx.device)})
                self.log.log(self.step, values)
                bar.set_postfix(loss=f"{values['train/loss']:.4f}",
                                sps=f"{values['train/samples_per_second']:.1f}")
                window.reset_rate()
            tick = time.perf_counter()
        bar.close()

    def _end_epoch(self, epoch: int) -> None:
        """Rank 0: validation, model selection, the snapshot if due, the checkpoints."""
        cfg = self.cfg
        if self.ctx.is_main:
            self.last_val = self._validate()
            self.log.log(self.step, {f"val/{k}": v for k, v in self.last_val.items()})
            metric = "abs_rel" if "abs_rel" in self.last_val else "loss"
            value = float(self.last_val.get(metric, float("nan")))
            improved = not self.best or value < self.best["value"]
            if improved:
                self.best = {"metric": metric, "value": value, "epoch": epoch + 1,
                             "val": dict(self.last_val)}
            self._snapshot(epoch + 1)
            self._say(f"epoch {epoch + 1}/{cfg.train.epochs} (step {self.step}): "
                      + _fmt(self.last_val) + (" (best)" if improved else ""))
            checkpoint = run_state.make_checkpoint(
                epoch=epoch + 1, step=self.step, nets=self.module.nets, optimizer=self.optimizer,
                scheduler=run_state.scheduler_state(cfg.train, epoch + 1,
                                                    self.optimizer.param_groups[0]["lr"]),
                cfg=cfg, val=self.last_val, best=self.best, world_size=self.ctx.world_size)
            checkpoint["initial_val"] = dict(self.initial_val)
            atomic_write_bytes(self.paths["last"], _serialise(checkpoint))
            if improved:
                _copy_atomically(self.paths["last"], self.paths["best"])
        self.ctx.barrier()

    def _finish(self, resumed_from: int | None) -> RunResult:
        """Check the replicas agree, write ``done.json`` (rank 0), return the result."""
        checksums = self.ctx.gather_checksums(self.parameters)
        in_sync = self.ctx.same_on_all_ranks(self.parameters)
        if not in_sync:
            raise RuntimeError("the DDP replicas' weights differ after training")
        cfg, best = self.cfg, self.best
        result = RunResult(
            run_dir=str(self.paths["run"]), profile=cfg.profile, variant=cfg.variant,
            epochs=cfg.train.epochs, steps=self.step, world_size=self.ctx.world_size,
            selection_metric=str(best.get("metric", "abs_rel")), best_epoch=best.get("epoch"),
            best_val=dict(best.get("val") or {}), initial_val=self.initial_val,
            final_val=self.last_val,
            samples_per_second=(self.samples_seen / self.train_seconds if self.train_seconds
                                else float("nan")),
            peak_memory_mb=_peak_memory_mb(self.ctx.device),
            seconds=time.perf_counter() - self.started, resumed_from_epoch=resumed_from,
            replicas_in_sync=in_sync, replica_checksums=checksums)
        if self.ctx.is_main:
            atomic_write_json(self.paths["done"], {**result.to_json(), "config": to_dict(cfg),
                                                   "code": run_state.code_fingerprint(cfg)})
            self._say(f"done in {result.seconds:.1f} s: best epoch {result.best_epoch} "
                      f"({result.selection_metric} {best.get('value', float('nan')):.4f})")
        self.ctx.barrier()
        return result


class _Window:
    """Running means of the logged training values between two curve points.

    Values are summed as detached tensors on their device; the host reads them (one sync) only
    when a curve point is written (:meth:`means`), not at every step."""

    def __init__(self) -> None:
        self.sums: dict[str, torch.Tensor] = {}
        self.count = 0
        self.steps = 0
        self.samples = 0
        self.seconds = 0.0

    def add(self, output: Any, samples: int, seconds: float) -> None:
        values = {"train/loss": output.loss.detach()}
        values.update({f"train/{_flat(k)}": v.detach() for k, v in output.terms.items()})
        values.update({f"mask/{_flat(k)}": v.detach()
                       for k, v in (output.mask_fraction or {}).items()})
        for key, value in values.items():
            value = torch.as_tensor(value, dtype=torch.float64)
            self.sums[key] = self.sums[key] + value if key in self.sums else value
        self.count += 1
        self.steps += 1
        self.samples += samples
        self.seconds += seconds

    def means(self) -> dict[str, float]:
        keys = list(self.sums)
        totals = torch.stack([self.sums[k].to("cpu") for k in keys]).tolist() if keys else []
        out = {k: v / max(1, self.count) for k, v in zip(keys, totals)}
        out["train/samples_per_second"] = self.samples / self.seconds if self.seconds else 0.0
        return out

    def reset_rate(self) -> None:
        self.sums, self.count, self.samples, self.seconds = {}, 0, 0, 0.0


def _flat(name: str) -> str:
    """``"photometric/0"`` -> ``"photometric_0"``: a curve name that is not also a folder of
    curves (``train/photometric`` is the total; dvclive's summary cannot hold both)."""
    return str(name).replace("/", "_")


def _copy_atomically(source: Path, target: Path) -> None:
    """``target`` becomes a copy of ``source``: a hard link (the next atomic write of ``source``
    makes a new file, so the link keeps this content), or a full copy where links are not
    possible; either way through a temporary name and a rename."""
    import os

    tmp = target.with_name(f".{target.name}.link.tmp")
    tmp.unlink(missing_ok=True)
    try:
        os.link(source, tmp)
    except OSError:
        shutil.copyfile(source, tmp)
    os.replace(tmp, target)


def _serialise(obj: Any) -> bytes:
    import io

    buffer = io.BytesIO()
    torch.save(obj, buffer)
    return buffer.getvalue()


def _fmt(metrics: Mapping[str, float]) -> str:
    keys = [k for k in ("abs_rel", "rmse", "a1", "loss") if k in metrics]
    return ", ".join(f"{k} {metrics[k]:.4f}" for k in keys) or "no metrics"
