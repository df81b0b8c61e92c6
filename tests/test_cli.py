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


def test_top_level_help_is_fast_describes_each_command_and_gives_examples():
    import time

    started = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "dipe", "--help"], cwd=REPO,
                         capture_output=True, text=True, check=True).stdout
    seconds = time.perf_counter() - started
    assert seconds < 3.0, f"python -m dipe --help took {seconds:.1f} s (it imports no command)"
    for name, (_, help_text) in COMMANDS.items():
        assert any(line.split() and line.split()[0] == name and help_text in line
                   for line in out.splitlines()), name
    assert "examples:" in out and "./run.sh repro" in out and '"""' not in out
    assert max(len(line) for line in out.splitlines()) <= 100


def test_help_does_not_import_the_commands():
    code = ("import sys, contextlib, io\n"
            "from dipe.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n        main(['--help'])\n    except SystemExit:\n        pass\n"
            "print(sorted(m for m in sys.modules if m.startswith('dipe.') or m == 'torch'))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True,
                         check=True).stdout
    assert "torch" not in out and "dipe.train" not in out and "dipe.report" not in out


def test_profile_option_lists_the_profiles():
    from dipe.cli import profile_names

    assert profile_names(REPO / "params.yaml") == ("smoke", "mini", "study", "traffic_3x", "traffic_dense", "paper")
    out = subprocess.run([sys.executable, "-m", "dipe", "config", "--help"], cwd=REPO,
                         capture_output=True, text=True, check=True).stdout
    assert "--profile {smoke,mini,study,traffic_3x,traffic_dense,paper}" in " ".join(out.split())


def test_summary_fits_80_columns_and_quotes_the_tables(tmp_path):
    out = subprocess.run([sys.executable, "-m", "dipe", "summary"], cwd=REPO,
                         capture_output=True, text=True, check=True).stdout
    assert max(len(line) for line in out.splitlines()) <= 80
    assert out.splitlines()[0].startswith("Abs rel on the test splits")
    assert "DiPE w/o outlier masking" in out
    run = subprocess.run([sys.executable, "-m", "dipe", "summary", "--results", str(tmp_path)],
                         cwd=REPO, capture_output=True, text=True)
    assert run.returncode == 2 and "./run.sh repro" in run.stderr


def test_predict_without_a_checkpoint_says_how_to_get_one(tmp_path):
    run = subprocess.run([sys.executable, "-m", "dipe", "predict", "--checkpoint", str(tmp_path / "none"),
                          str(tmp_path), "--out", str(tmp_path / "out")],
                         cwd=REPO, capture_output=True, text=True)
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert "./run.sh dvc repro train@dipe" in run.stderr
    assert "https://github.com/HalleyJiang/DiPE" in run.stderr and "encoder.pth" in run.stderr


def test_a_yaml_syntax_error_in_the_default_params_is_one_line_naming_the_file(tmp_path):
    text = (REPO / "params.yaml").read_text()
    row_text = "  baseline1:            {multiscale: standard, masks: [], label: Baseline I}"
    broken = text.replace(row_text, row_text[:-1], 1)
    assert broken != text
    (tmp_path / "params.yaml").write_text(broken)
    line = next(i for i, row in enumerate(broken.splitlines(), 1) if row.startswith("  baseline1:   "))
    for command in (["config"], ["train", "--variant", "dipe"], ["claims"]):
        proc = subprocess.run([sys.executable, "-m", "dipe", *command], cwd=tmp_path, capture_output=True,
                              text=True, timeout=120)
        assert proc.returncode != 0
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1, proc.stderr
        assert lines[0].startswith("error: params.yaml:") and "not valid YAML" in lines[0]
        assert f"at line {line}," in lines[0]
