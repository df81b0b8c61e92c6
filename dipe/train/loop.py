"""The training loop: one variant of ``params.yaml`` from its resolved config to checkpoints,
curves and snapshots, resumable and runnable under ``torchrun``.

The run folder ``cfg.run_dir`` and its files: ``dipe.train.run_folder``; one optimisation step:
``dipe.train.trainer``; what watches the steps (curves, timing): ``dipe.train.hooks``.

Order of one epoch: lr set from the epoch, the rank's batches in the (draws seed, epoch) order, each step
checked for a non-finite loss before the optimiser step; then, on rank 0, validation, the snapshot
(if due), the checkpoint (RNG states captured after everything that draws random numbers), so a
resumed run continues bit-exactly on the CPU.
"""

from __future__ import annotations

import io
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import torch
from torch.utils.data import DataLoader, Subset
from tqdm import tqdm

from dipe import kernels
from dipe.config import Config, load_config, to_dict
from dipe.data import worker_init_fn
from dipe.optim import adam
from dipe.train import state as run_state
from dipe.train.distributed import DistContext, cpu_threads, init_distributed
from dipe.train.hooks import CurveHook, StepRecord, TimingHook, ends_window, peak_memory_mb
from dipe.train.logger import NullLogger, RunLogger
from dipe.train.precision import NetworkPrecision, precision_notice
from dipe.train.result import RunResult, stored_config
from dipe.train.run_folder import RunConflictError, RunFolder, run_paths
from dipe.train.sampling import IndexSampler, derived_seed, epoch_indices, validation_indices
from dipe.train.schedule import learning_rate, per_rank_batch, snapshot_epochs, steps_per_epoch
from dipe.train.snapshots import photometric_snapshot, save_snapshot
from dipe.train.tasks import TrainingModule, build_training_module, to_device
from dipe.train.trainer import Trainer
from dipe.train.validate import collate, validate

__all__ = ["RunResult", "RunConflictError", "train", "train_variant", "run_paths"]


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


def _training_module(method: Any, weights: str, decoder_weights: str | None = None,
                     precision: NetworkPrecision = NetworkPrecision(),
                     initial_depth: float | None = None) -> TrainingModule:
    return build_training_module(method, weights=weights, decoder_weights=decoder_weights,
                                 precision=precision, initial_depth=initial_depth)


def _weights_arguments(cfg: Config) -> dict[str, str | None]:
    """``build_training_module``'s ``weights`` and ``decoder_weights``: the file names of
    ``train.weights`` / ``train.decoder_weights`` resolved against ``cfg.base_dir``."""
    weights, decoder = cfg.train.weights, cfg.train.decoder_weights
    return {"weights": weights if weights in ("imagenet", "scratch") else str(cfg.resolve_path(weights)),
            "decoder_weights": None if decoder is None else str(cfg.resolve_path(decoder))}


class _Run:
    """One call of :func:`train` on one rank: the run folder, the trainer and its hooks, and the
    epochs (training steps, then validation, snapshot and checkpoint on rank 0)."""

    def __init__(self, cfg: Config, ctx: DistContext):
        self.cfg, self.ctx = cfg, ctx
        self.folder = RunFolder(cfg, ctx, say=self._say)
        self.log: NullLogger = NullLogger()
        self.started = time.perf_counter()

    def _say(self, message: str) -> None:
        if self.ctx.is_main:
            tqdm.write(f"[train {self.cfg.profile}/{self.cfg.variant}] {message}")

    def execute(self, restart: bool, restart_if_changed: bool = False) -> RunResult:
        self.folder.prepare(restart, restart_if_changed)
        done = self.folder.finished()
        if done is not None:
            self._say(f"already trained ({self.folder.paths['done']}); not retraining")
            return RunResult.from_json({**done, **self.folder.timing()}, skipped=True,
                                       run_dir=str(self.folder.paths["run"]),
                                       seconds=time.perf_counter() - self.started)
        checkpoint = self.folder.resume_checkpoint()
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

    # ------------------------------------------------------------------ setting up
    def _build(self) -> None:
        """Networks, optimiser, datasets and the step count; the state of a fresh run."""
        cfg, ctx = self.cfg, self.ctx
        _seed_everything(derived_seed("init", cfg.train.seed))  # identical weights on every rank
        precision = NetworkPrecision(cfg.train.precision, cfg.train.channels_last)
        for notice in (kernels.notice(), precision_notice(precision, ctx.device)):
            if notice:
                self._say(notice)
        self.module = _training_module(cfg.method, **_weights_arguments(cfg), precision=precision,
                                       initial_depth=cfg.train.initial_depth).to(ctx.device)
        self.parameters = [p for net in self.module.nets.values() for p in net.parameters()]
        self.optimizer = adam(self.parameters, lr=learning_rate(cfg.train, 0))
        self.train_set, self.val_set = _datasets(cfg)
        if not 0 <= cfg.train.snapshot_index < len(self.val_set):
            raise ValueError(f"train.snapshot_index = {cfg.train.snapshot_index}: the validation "
                             f"split has {len(self.val_set)} samples")
        self.batch_size = per_rank_batch(cfg.batch_size, ctx.world_size)  # cfg's is the global batch
        self.steps = steps_per_epoch(cfg.train, len(self.train_set), self.batch_size, ctx.world_size)
        self.due_snapshots = set(snapshot_epochs(cfg.train)) if self.module.photometric else set()
        self.start_epoch, step = 0, 0
        self.best: dict[str, Any] = {}
        self.initial_val: dict[str, float] = {}
        self.last_val: dict[str, float] = {}
        self.trainer = Trainer(self.module, self.module, self.optimizer, cfg.train, ctx, step,
                               resume_from=self.folder.last_checkpoint_path)

    def _load(self, checkpoint: Mapping[str, Any]) -> None:
        """The state of a checkpoint (all but the random state, restored last)."""
        for name, net in self.module.nets.items():
            if name not in checkpoint:
                raise ValueError(f"{self.folder.paths['last']}: no {name!r} weights in the checkpoint")
            net.load_state_dict(checkpoint[name])
        self.optimizer.load_state_dict(checkpoint["optimizer"])
        self.start_epoch, self.trainer.step = int(checkpoint["epoch"]), int(checkpoint["step"])
        self.best = dict(checkpoint.get("best") or {})
        self.initial_val = dict(checkpoint.get("initial_val") or {})
        self.last_val = dict(checkpoint.get("val") or {})
        if int(checkpoint.get("world_size", 1)) != self.ctx.world_size:
            self._say(f"resuming a run of {checkpoint.get('world_size')} ranks on "
                      f"{self.ctx.world_size}: the data order differs from an uninterrupted run")
        self._say(f"resuming after epoch {self.start_epoch} (step {self.trainer.step}) from "
                  f"{self.folder.paths['last']}")

    def _connect(self, resuming: bool) -> None:
        """DDP wrapping, the logger and hooks, the validation loader and the snapshot sample."""
        cfg, ctx = self.cfg, self.ctx
        if ctx.distributed:
            # find_unused_parameters: heads unused with num_scales < 4; it also finds the loss
            # inside the dataclass the forward returns (static_graph would not)
            self.trainer.network = torch.nn.parallel.DistributedDataParallel(
                self.module, device_ids=[ctx.device.index] if ctx.device.type == "cuda" else None,
                find_unused_parameters=True)
        if ctx.is_main:
            self.log = RunLogger(self.folder.paths["dvclive"],
                                 resume_step=self.trainer.step if resuming else None)
        self.outlier_used = "outlier" in cfg.method.masks
        self.curves = CurveHook(self.log, cfg.train.log_every, self.outlier_used)
        self.timing = TimingHook(ctx.device, cfg.train.log_every)
        self.hooks = [self.curves, self.timing]
        subset = validation_indices(len(self.val_set), cfg.train.val_fraction, cfg.train.val_max_samples)
        self.val_loader = DataLoader(Subset(self.val_set, subset), batch_size=self.batch_size,
                                     shuffle=False, num_workers=cfg.data.num_workers,
                                     collate_fn=collate, worker_init_fn=worker_init_fn)
        self.snapshot_batch = to_device(collate([self.val_set[cfg.train.snapshot_index]]), ctx.device)
        warmup = cfg.train.outlier_warmup_steps
        if self.outlier_used and warmup > 0 and self.trainer.step < warmup:
            self._say(f"outlier masking is off for the first {warmup} steps (warm-up)")

    # ------------------------------------------------------------------ observing the model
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
            save_snapshot(self.folder.paths["run"], epoch, self.trainer.step,
                          self.cfg.train.snapshot_index, data)

    def _before_training(self) -> None:
        """Step 0: validation (the start of the curves) and the first snapshot, on rank 0."""
        if self.ctx.is_main:
            self.initial_val = self._validate()
            self.log.log(0, {f"val/{k}": v for k, v in self.initial_val.items()})
            self._say("step 0 validation: " + _fmt(self.initial_val))
            self._snapshot(0)
        self.ctx.barrier()

    # ------------------------------------------------------------------ the epochs
    def _epoch_loader(self, epoch: int) -> DataLoader:
        """This rank's batches of ``epoch`` in the (draws seed, epoch) order."""
        cfg, ctx = self.cfg, self.ctx
        indices = epoch_indices(len(self.train_set), cfg.train.draws_seed, epoch, ctx.rank,
                                ctx.world_size, self.steps * self.batch_size)
        return DataLoader(
            self.train_set, batch_size=self.batch_size, sampler=IndexSampler(indices),
            drop_last=True, num_workers=cfg.data.num_workers, collate_fn=collate,
            generator=torch.Generator().manual_seed(derived_seed("loader", cfg.train.draws_seed, epoch,
                                                                 ctx.rank)),
            pin_memory=ctx.device.type == "cuda", worker_init_fn=worker_init_fn)

    def _train_epoch(self, epoch: int) -> None:
        """One epoch of optimisation steps; each step's record goes to every hook."""
        trainer, warmup = self.trainer, self.cfg.train.outlier_warmup_steps
        loader = self._epoch_loader(epoch)
        trainer.network.train()
        for hook in self.hooks:
            hook.start_epoch(epoch)
        bar = tqdm(loader, total=self.steps, desc=f"epoch {epoch + 1}/{self.cfg.train.epochs}",
                   disable=not self.ctx.is_main, leave=False)
        tick = time.perf_counter()
        for step_in_epoch, batch in enumerate(bar, start=1):
            if self.outlier_used and warmup > 0 and trainer.step == warmup:
                self._say(f"outlier masking switches on at step {trainer.step + 1}")
            outlier_on = trainer.outlier_on()
            output, lr = trainer.train_step(batch, epoch)
            now = time.perf_counter()
            record = StepRecord(step=trainer.step, epoch=epoch, step_in_epoch=step_in_epoch,
                                steps_per_epoch=self.steps, output=output, lr=lr,
                                outlier_on=outlier_on,
                                samples=batch["color_aug"].shape[0] * self.ctx.world_size,
                                seconds=now - tick)
            for hook in self.hooks:
                hook(record)
            if ends_window(record, self.cfg.train.log_every):
                bar.set_postfix(loss=f"{self.curves.latest['train/loss']:.4f}")
            tick = time.perf_counter()
        bar.close()

    def _end_epoch(self, epoch: int) -> None:
        """Rank 0: validation, model selection, the snapshot if due, the checkpoints."""
        cfg, step = self.cfg, self.trainer.step
        if self.ctx.is_main:
            self.last_val = self._validate()
            self.log.log(step, {f"val/{k}": v for k, v in self.last_val.items()})
            metric = "abs_rel" if "abs_rel" in self.last_val else "loss"
            value = float(self.last_val.get(metric, float("nan")))
            improved = not self.best or value < self.best["value"]
            if improved:
                self.best = {"metric": metric, "value": value, "epoch": epoch + 1,
                             "val": dict(self.last_val)}
            self._snapshot(epoch + 1)
            self._say(f"epoch {epoch + 1}/{cfg.train.epochs} (step {step}): "
                      + _fmt(self.last_val) + (" (best)" if improved else ""))
            checkpoint = run_state.make_checkpoint(
                epoch=epoch + 1, step=step, nets=self.module.nets, optimizer=self.optimizer,
                scheduler=run_state.scheduler_state(cfg.train, epoch + 1,
                                                    self.optimizer.param_groups[0]["lr"]),
                cfg=cfg, val=self.last_val, best=self.best, world_size=self.ctx.world_size)
            checkpoint["initial_val"] = dict(self.initial_val)
            self.folder.write_checkpoint(_serialise(checkpoint), best=improved)
        self.ctx.barrier()

    def _finish(self, resumed_from: int | None) -> RunResult:
        """Check the replicas agree, write ``timing.json`` and ``done.json`` (rank 0), return the
        result."""
        checksums = self.ctx.gather_checksums(self.parameters)
        in_sync = self.ctx.same_on_all_ranks(self.parameters)
        if not in_sync:
            raise RuntimeError("the DDP replicas' weights differ after training")
        cfg, best, paths = self.cfg, self.best, self.folder.paths
        result = RunResult(
            run_dir=str(paths["run"]), profile=cfg.profile, variant=cfg.variant,
            epochs=cfg.train.epochs, steps=self.trainer.step, world_size=self.ctx.world_size,
            selection_metric=str(best.get("metric", "abs_rel")), best_epoch=best.get("epoch"),
            best_val=dict(best.get("val") or {}), initial_val=self.initial_val,
            final_val=self.last_val, samples_per_second=self.timing.samples_per_second,
            peak_memory_mb=peak_memory_mb(self.ctx.device),
            seconds=time.perf_counter() - self.started, resumed_from_epoch=resumed_from,
            replicas_in_sync=in_sync, replica_checksums=checksums)
        if self.ctx.is_main:
            record = {**result.done_record(self.folder.relative(paths["run"])),
                      "config": stored_config(to_dict(cfg)), "code": run_state.code_fingerprint(cfg)}
            self.folder.write_done(record, {**result.timing_record(), "windows": self.timing.windows})
            self._say(f"done in {result.seconds:.1f} s: best epoch {result.best_epoch} "
                      f"({result.selection_metric} {best.get('value', float('nan')):.4f})")
        self.ctx.barrier()
        return result


def _serialise(obj: Any) -> bytes:
    buffer = io.BytesIO()
    torch.save(obj, buffer)
    return buffer.getvalue()


def _fmt(metrics: Mapping[str, float]) -> str:
    keys = [k for k in ("abs_rel", "rmse", "a1", "loss") if k in metrics]
    return ", ".join(f"{k} {metrics[k]:.4f}" for k in keys) or "no metrics"
