"""One optimisation step, top to bottom as Monodepth2's ``process_batch`` + its optimiser step:
the batch on the device, the forward pass of the training module (encoder -> depth decoder ->
poses -> warping of the sources -> losses, ``dipe.train.tasks``), the non-finite guard, the
backward pass and the optimiser step. What watches the steps (curves, timing) is a hook
(``dipe.train.hooks``) that the epoch loop calls with the step's :class:`~dipe.train.hooks.StepRecord`.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

import torch

from dipe.train.distributed import DistContext
from dipe.train.guards import NonFiniteLossError, first_non_finite
from dipe.train.schedule import step_learning_rate
from dipe.train.tasks import TrainingModule, to_device

__all__ = ["Trainer"]


class Trainer:
    """The networks, their optimiser and the step count of one rank.

    ``network`` is ``module`` or its DistributedDataParallel wrapper (the forward pass goes through
    it so the gradients are averaged over the ranks); ``module.nets`` are what checkpoints store.
    ``resume_from`` names the checkpoint a stopped run can resume from (for the NaN error)."""

    def __init__(self, module: TrainingModule, network: torch.nn.Module,
                 optimizer: torch.optim.Optimizer, train_cfg: Any, ctx: DistContext, step: int,
                 resume_from: Callable[[], str | None] = lambda: None):
        self.module, self.network, self.optimizer = module, network, optimizer
        self.train_cfg, self.ctx, self.step = train_cfg, ctx, step
        self.resume_from = resume_from

    def outlier_on(self) -> bool:
        """Whether the next step applies the outlier mask (off during the warm-up)."""
        return self.step >= self.train_cfg.outlier_warmup_steps

    def train_step(self, batch: Mapping[str, Any], epoch: int) -> tuple[Any, float]:
        """One optimisation step on a collated batch (CPU tensors, uint8 images); returns the
        forward pass's ``ObjectiveOutput`` and the learning rate of the step. Raises
        :class:`NonFiniteLossError` (before the weights change) when the loss or a term is NaN/Inf
        on any rank."""
        lr = step_learning_rate(self.train_cfg, epoch, self.step)
        for group in self.optimizer.param_groups:
            group["lr"] = lr
        batch = to_device(batch, self.ctx.device)
        # encoder -> depth (disparities per scale) -> poses -> warped sources -> masked losses
        output = self.network(batch, outlier_enabled=self.outlier_on())
        self._check_finite(output)
        self.optimizer.zero_grad(set_to_none=True)
        output.loss.backward()
        self.optimizer.step()
        self.step += 1
        return output, lr

    def _check_finite(self, output: Any) -> None:
        culprit = first_non_finite(output.loss, output.terms)
        if not self.ctx.all_true(culprit is None):
            name, value = culprit if culprit else ("(on another rank)", float("nan"))
            raise NonFiniteLossError(self.step + 1, name, value, self.resume_from())
