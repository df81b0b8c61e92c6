"""The command line: every subcommand is routed to its module and documents itself."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from dipe.cli import COMMANDS, build_parser

REPO = Path(__file__).resolve().parents[1]


def test_top_level_help_lists_every_command():
    out = subprocess.run([sys.executable, "-m", "dipe", "--help"], cwd=REPO,
                         capture_output=True, text=True, check=True).stdout
    for name in ("synth", "train", "evaluate", "report", "config", "data"):
        assert name in out


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_each_command_builds_its_arguments(command):
    parser = build_parser(command)
    with pytest.raises(SystemExit) as exit_:
        parser.parse_args([command, "--help"])
    assert exit_.value.code == 0


def test_unknown_command_is_a_usage_error():
    run = subprocess.run([sys.executable, "-m", "dipe", "trian"], cwd=REPO,
                         capture_output=True, text=True)
    assert run.returncode == 2 and "invalid choice: 'trian'" in run.stderr


def test_evaluate_on_a_truncated_checkpoint_prints_one_line_and_exits_2(tmp_path):
    """A best.pt cut short is the user's input: one line naming it and the retraining to run."""
    import torch

    from dipe.config import load_config
    from dipe.evaluate.predict import checkpoint_path
    from dipe.io import atomic_torch_save

    sets = [f"paths.runs={tmp_path / 'runs'}", f"paths.results={tmp_path / 'results'}",
            f"data.root={tmp_path / 'no_world'}", "evaluate.checkpoint=best"]
    cfg = load_config("baseline2", "smoke", sets, REPO / "params.yaml")
    best = atomic_torch_save({"epoch": 1, "w": torch.arange(1000.0)}, checkpoint_path(cfg))
    assert best.name == "best.pt"
    data = best.read_bytes()
    best.write_bytes(data[: len(data) // 3])
    run = subprocess.run([sys.executable, "-m", "dipe", "evaluate", "--params", str(REPO / "params.yaml"),
                          "--profile", "smoke", "--variant", "baseline2", "--protocol", "eigen",
                          *[x for s in sets for x in ("--set", s)]],
                         cwd=REPO, capture_output=True, text=True)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in run.stderr
    assert lines[0].startswith(f"error: {best}: cannot read this checkpoint")
    assert lines[0].endswith("python -m dipe train --variant baseline2 --profile smoke --restart")
