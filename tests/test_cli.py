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
