"""dipe.io: atomic writes leave either the old file or the new one, never a partial one."""

from __future__ import annotations

import json
import math

import pytest
import torch

from dipe.errors import CheckpointError, DipeInputError
from dipe.io import atomic_torch_save, atomic_write_json, load_checkpoint, read_json


def test_json_round_trip_and_non_finite_become_null(tmp_path):
    path = atomic_write_json(tmp_path / "m" / "x.json", {"b": 1.5, "a": [math.nan, math.inf, 2]})
    assert json.loads(path.read_text()) == {"a": [None, None, 2], "b": 1.5}
    assert read_json(path)["b"] == 1.5
    assert list(tmp_path.joinpath("m").iterdir()) == [path]  # no temporary left behind


def test_failed_write_keeps_the_old_file(tmp_path):
    path = atomic_write_json(tmp_path / "x.json", {"v": 1})

    class Unserialisable:
        pass

    with pytest.raises(TypeError):
        atomic_write_json(path, {"v": Unserialisable()})
    assert read_json(path) == {"v": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"]


def test_checkpoint_round_trip_weights_only(tmp_path):
    state = {"epoch": 3, "w": torch.arange(4.0), "nested": {"lr": [1e-4]}}
    path = atomic_torch_save(state, tmp_path / "ckpt" / "last.pt")
    loaded = load_checkpoint(path)
    assert loaded["epoch"] == 3 and torch.equal(loaded["w"], state["w"])


def test_checkpoint_errors_name_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.pt: no such checkpoint"):
        load_checkpoint(tmp_path / "nope.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="bad.pt: not a PyTorch checkpoint"):
        load_checkpoint(bad)
    bad.write_bytes(b"PK\x03\x04 a broken zip")
    with pytest.raises(CheckpointError, match="bad.pt: cannot read this checkpoint"):
        load_checkpoint(bad)
    with pytest.raises(ValueError, match="broken.json: not valid JSON"):
        (tmp_path / "broken.json").write_text("{")
        read_json(tmp_path / "broken.json")


def test_truncated_checkpoint_is_a_one_line_input_error_with_the_remedy(tmp_path):
    path = atomic_torch_save({"epoch": 1, "w": torch.arange(1000.0)}, tmp_path / "best.pt")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])  # a copy cut short
    with pytest.raises(CheckpointError) as caught:
        load_checkpoint(path)
    message = str(caught.value)
    assert isinstance(caught.value, DipeInputError)
    assert message.startswith(f"{path}: cannot read this checkpoint") and "\n" not in message
    assert message.endswith("python -m dipe train --variant V --restart")
    with pytest.raises(CheckpointError, match=r"; do this$"):
        load_checkpoint(path, remedy="do this")


def test_atomic_writes_keep_the_umasks_mode(tmp_path):
    import os
    import stat

    from dipe.io import atomic_write_text

    old = os.umask(0o022)
    try:
        path = atomic_write_text(tmp_path / "a.txt", "x")
        assert stat.S_IMODE(path.stat().st_mode) == 0o644
        os.umask(0o077)
        assert stat.S_IMODE(atomic_write_text(tmp_path / "b.txt", "y").stat().st_mode) == 0o600
    finally:
        os.umask(old)


def test_a_text_file_is_not_a_checkpoint_and_is_named_once(tmp_path):
    from dipe.errors import CheckpointError
    from dipe.io import load_checkpoint

    path = tmp_path / "notes.txt"
    path.write_text("hello")
    with pytest.raises(CheckpointError) as info:
        load_checkpoint(path, remedy="do X")
    message = str(info.value)
    assert message.startswith(f"{path}: not a PyTorch checkpoint") and message.count(str(path)) == 1
    assert message.endswith("; do X") and "b'hell'" in message
