"""The training schedule as pure functions of the configuration: learning rate per epoch, steps
per epoch and the epochs at which the Fig. 3 snapshots are taken.

The learning rate is a step function of the epoch (Adam, the paper's lr 1e-4 divided by 5 after
epochs 15 and 18 of 20); being a pure function, a resumed run needs no scheduler object to restore.
The optimiser itself is :func:`dipe.optim.adam`.
"""

from __future__ import annotations

from dipe.config import ConfigError, TrainConfig

__all__ = ["learning_rate", "step_learning_rate", "per_rank_batch", "steps_per_epoch", "snapshot_epochs"]


def learning_rate(train: TrainConfig, epoch: int) -> float:
    """Learning rate of 0-based ``epoch``: ``learning_rate * lr_gamma ** k`` where ``k`` counts the
    milestones ``m`` already passed (``epoch >= m``: "after epoch m" means from the (m+1)-th on)."""
    if epoch < 0:
        raise ValueError(f"epoch = {epoch}: must be >= 0")
    passed = sum(1 for m in train.lr_milestones if epoch >= m)
    return train.learning_rate * train.lr_gamma ** passed


def step_learning_rate(train: TrainConfig, epoch: int, step: int) -> float:
    """Learning rate of 0-based optimisation ``step`` (counted over the whole run) in ``epoch``:
    :func:`learning_rate` of the epoch, times ``(step + 1) / lr_warmup_steps`` while ``step <
    lr_warmup_steps`` (a linear warm-up; none when it is 0)."""
    if step < 0:
        raise ValueError(f"step = {step}: must be >= 0")
    lr = learning_rate(train, epoch)
    warmup = train.lr_warmup_steps
    return lr * (step + 1) / warmup if step < warmup else lr


def per_rank_batch(global_batch: int, world_size: int) -> int:
    """Each rank's batch: ``train.batch_size`` (or ``batch_size_full_resolution``) is the global
    batch of one optimisation step, shared by the ``world_size`` ranks of ``torchrun`` (so a
    multi-GPU run is the paper's experiment). An error when it does not divide."""
    if world_size < 1:
        raise ValueError(f"world size {world_size}: must be >= 1")
    if global_batch % world_size:
        raise ConfigError(f"a batch of {global_batch} (train.batch_size, or batch_size_full_resolution "
                          f"for that scheme: the global batch) does not divide among {world_size} "
                          f"ranks; choose a multiple of {world_size}")
    return global_batch // world_size


def steps_per_epoch(train: TrainConfig, num_samples: int, batch_size: int, world_size: int = 1,
                    split: str = "train") -> int:
    """Optimisation steps per epoch: ``train.steps_per_epoch`` when set (the order then cycles over
    the split as often as needed), else one pass over the split shared by ``world_size`` ranks with
    the last incomplete batch dropped."""
    if num_samples <= 0:
        raise ValueError(f"the {split} split is empty: nothing to train on")
    if train.steps_per_epoch is not None:
        return train.steps_per_epoch
    steps = num_samples // world_size // batch_size
    if steps == 0:
        raise ValueError(
            f"the {split} split has {num_samples} samples, fewer than one batch of {batch_size} "
            f"for each of {world_size} rank(s); set train.steps_per_epoch or a smaller batch")
    return steps


def snapshot_epochs(train: TrainConfig) -> list[int]:
    """Completed-epoch counts after which the photometric-error snapshot is saved: 0 (before
    training), the early epoch ``max(1, round(snapshot_early_fraction * epochs))`` (2 of 20 in the
    paper) and ``epochs`` (the end); sorted, without repeats."""
    early = min(train.epochs, max(1, round(train.snapshot_early_fraction * train.epochs)))
    return sorted({0, early, train.epochs})
