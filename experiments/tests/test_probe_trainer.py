"""experiments/probe_trainer.py's gradient-norm record and clipping patch: the recorded norm is the
gradient's global L2 norm (hand-computed), recording alone leaves Adam's update bit-identical,
clipping scales the gradient to the limit, and Adam.step is restored afterwards."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
import torch

REPO = Path(__file__).resolve().parents[2]


def _tool():
    spec = importlib.util.spec_from_file_location("probe_trainer", REPO / "experiments" / "probe_trainer.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _one_step(gradients, clip=None, patch=True):
    """Two parameters with the given gradients, one Adam step; (new values, recorded norms)."""
    params = [torch.nn.Parameter(torch.zeros(2)), torch.nn.Parameter(torch.zeros(1))]
    for p, g in zip(params, gradients):
        p.grad = torch.tensor(g)
    optimizer = torch.optim.Adam(params, lr=0.1)
    if not patch:
        optimizer.step()
        return [p.detach().clone() for p in params], None, params
    with _tool().GradientNorms(clip) as record:
        optimizer.step()
    return [p.detach().clone() for p in params], record.norms, params


def test_the_recorded_norm_is_the_global_l2_norm_and_the_step_is_unchanged():
    values, norms, _ = _one_step([[3.0, 0.0], [4.0]])
    assert norms == [pytest.approx(5.0)]  # sqrt(3^2 + 4^2)
    plain, _, _ = _one_step([[3.0, 0.0], [4.0]], patch=False)
    assert all(torch.equal(a, b) for a, b in zip(values, plain))


def test_clipping_scales_the_gradient_to_the_limit_and_adam_step_is_restored():
    original = torch.optim.Adam.step
    _, norms, params = _one_step([[3.0, 0.0], [4.0]], clip=1.0)
    assert norms == [pytest.approx(5.0)]  # the norm before clipping
    assert torch.allclose(params[0].grad, torch.tensor([0.6, 0.0]), atol=1e-6)
    assert torch.allclose(params[1].grad, torch.tensor([0.8]), atol=1e-6)
    assert torch.optim.Adam.step is original
