"""Atomic file writes and safe loading. Depends on nothing of the project but ``dipe.errors``.

Every checkpoint and metrics file goes through these so a run killed mid-write never leaves a
half-written file where a complete one is expected.
"""

from __future__ import annotations

import hashlib

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

from dipe.errors import CheckpointError

__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_write_json", "atomic_torch_save",
           "load_checkpoint", "read_json"]


def file_sha256(path: str | Path) -> str:
    """SHA-256 (hex) of a file's bytes, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _umask() -> int:
    """The process's file-creation mask (read by setting it and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename. The
    file gets the mode a plain ``open(path, "w")`` would give it (0666 less the umask), not the
    temporary file's 0600."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def _finite(obj: Any) -> Any:
    """JSON has no NaN/Inf: map them to None so files stay standard JSON (DVC reads them)."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def atomic_write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as sorted, indented, standard JSON (NaN/Inf become null), atomically."""
    return atomic_write_text(path, json.dumps(_finite(obj), indent=2, sort_keys=True) + "\n")


def read_json(path: str | Path) -> Any:
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such file") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not valid JSON: {err}") from None


def atomic_torch_save(obj: Any, path: str | Path) -> Path:
    """``torch.save`` through a temporary file and a rename (tensors, dicts, lists, numbers only,
    so that the file loads with ``torch.load(weights_only=True)``)."""
    import io

    import torch

    buffer = io.BytesIO()
    torch.save(obj, buffer)
    return atomic_write_bytes(path, buffer.getvalue())


TRAIN_AGAIN = "train the variant again from scratch: python -m dipe train --variant V --restart"
"""What ``load_checkpoint`` tells a user to do with a training run's unreadable checkpoint."""


def load_checkpoint(path: str | Path, map_location: str = "cpu", remedy: str = TRAIN_AGAIN) -> Any:
    """``torch.load(path, weights_only=True)`` with errors that name the file.

    Raises ``FileNotFoundError`` when ``path`` is not a file, and ``dipe.errors.CheckpointError``
    (one line: the file, the first line of torch's reason, then ``remedy``) when it cannot be
    read: truncated by a killed copy, corrupt, or holding objects a weights-only load refuses.
    """
    import torch

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such checkpoint")
    with open(path, "rb") as handle:
        head = handle.read(4)
    if not (head.startswith(b"PK\x03\x04") or head[:1] == b"\x80"):  # torch.save's zip, or a legacy pickle
        raise CheckpointError(f"{path}: not a PyTorch checkpoint (torch.save writes a zip archive; this "
                              f"file begins {head!r}); {remedy}")
    try:
        return torch.load(path, map_location=map_location, weights_only=True)
    except Exception as err:  # torch raises several types for truncated, corrupt or unsafe files
        reason = (str(err).strip().splitlines() or [type(err).__name__])[0]
        raise CheckpointError(f"{path}: cannot read this checkpoint (truncated, corrupt or not "
                              f"weights-only: {reason}); {remedy}") from err
