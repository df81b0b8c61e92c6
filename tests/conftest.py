"""Suite-wide settings: under pytest-xdist (``-n 2`` in pyproject.toml) the workers are the
parallelism, so each worker and the processes it starts (notebook kernels, ``dipe`` commands)
use one thread for torch and BLAS instead of every core each. ``dipe`` is imported first, so
its CPU-kernel pin (``dipe.kernels``) is in the environment before torch or numpy loads, here, in
the workers and in the processes they start."""

from __future__ import annotations

import os

import dipe  # noqa: F401  (first: the kernels' pin)


def pytest_configure(config) -> None:
    if os.environ.get("PYTEST_XDIST_WORKER"):
        for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
            os.environ.setdefault(name, "1")
        import torch

        torch.set_num_threads(1)
