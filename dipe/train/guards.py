"""Stopping a run whose loss stops being a number.

Every step, the total loss and each loss term are checked; the first non-finite one raises
:class:`NonFiniteLossError` naming the step and the term, before the optimiser touches the weights,
so the last checkpoint on disk is the last good state.
"""

from __future__ import annotations

import math
from typing import Mapping

import torch

__all__ = ["NonFiniteLossError", "first_non_finite"]


class NonFiniteLossError(RuntimeError):
    """The loss or one of its terms became NaN or Inf at ``step``."""

    def __init__(self, step: int, term: str, value: float, checkpoint: str | None = None):
        self.step, self.term, self.value, self.checkpoint = step, term, value, checkpoint
        where = (f"; the last good checkpoint is {checkpoint}" if checkpoint
                 else "; no checkpoint was written yet")
        super().__init__(f"the loss became non-finite at step {step}: term {term!r} = {value}{where}")


def first_non_finite(loss: torch.Tensor, terms: Mapping[str, torch.Tensor]) -> tuple[str, float] | None:
    """``(name, value)`` of the first non-finite of ``loss`` (named "loss") and ``terms`` (in
    their order), or None when all are finite. One device sync for all of them."""
    names = ["loss", *terms.keys()]
    values = torch.stack([loss.detach().reshape(()).float()]
                         + [t.detach().reshape(()).float().to(loss.device) for t in terms.values()])
    finite = torch.isfinite(values)
    if bool(finite.all()):
        return None
    # name the culprit term rather than the total it poisons
    bad = [i for i in range(len(names)) if not bool(finite[i])]
    index = next((i for i in bad if i > 0), bad[0])
    value = float(values[index])
    return names[index], value if not math.isnan(value) else float("nan")
