"""The world-size report keeps what was measured: rows of runs that are gone, worlds not here."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

SPEC = importlib.util.spec_from_file_location(
    "cityscapes_world_size", Path(__file__).resolve().parents[1] / "cityscapes_world_size.py")
cws = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(cws)


def test_report_keeps_the_rows_of_runs_that_are_not_here(tmp_path, monkeypatch):
    earlier = {"rerun_seed4": {"world": "mini", "status": "failed", "val_curve": [0.7, 0.67],
                               "test": {"mini": {"background": 0.53}}}}
    out = tmp_path / "report.json"
    out.write_text(json.dumps(earlier))
    monkeypatch.setattr(cws, "OUT", out)
    monkeypatch.setattr(cws, "trained_runs", lambda: [])
    assert cws.report() == earlier


def test_evaluate_skips_a_world_that_is_not_here(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cws, "REPO", tmp_path)
    monkeypatch.setattr(cws, "WORLDS", {"probe": "data/synthetic/cs_probe"})
    monkeypatch.setattr(cws, "SCORES", tmp_path / "scores")
    monkeypatch.setattr(cws, "trained_runs", lambda: [("calib", 2, tmp_path / "run")])
    called = []
    monkeypatch.setattr(cws.subprocess, "run", lambda *a, **k: called.append(a))
    assert cws.evaluate() == 0
    assert called == []
    assert "data/synthetic/cs_probe is not here; calib_seed2 is not scored on the probe world" in capsys.readouterr().out
