"""The learning probes' reader and renderers (dipe.report.probes), on probe files written here in
tools/probe_learning.py's format, and the committed probes the ablations notebook shows."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from dipe.report.probes import load_probe, load_probes, probes_figure, probes_markdown

REPO = Path(__file__).resolve().parents[1]


def _write(path: Path, values, overrides=("train.learning_rate=3e-4", "data.root=/somewhere")) -> Path:
    rows = [{"step": 24 * i, "val40_eval": v, "valall_eval": float("nan"), "train_loss": 0.1}
            for i, v in enumerate(values)]
    path.write_text(json.dumps({"variant": "dipe", "overrides": list(overrides), "rows": rows}))
    return path


def test_a_probe_reads_back_with_its_start_worst_and_end(tmp_path):
    probe = load_probe(_write(tmp_path / "p.json", [0.5, 0.6, 0.4, 0.35]))
    assert probe.steps == (0, 24, 48, 72)
    assert (probe.abs_rel[0], probe.peak, probe.final) == (0.5, 0.6, 0.35)
    table = probes_markdown([probe], {"p": "my probe"})
    # the machine-specific data root is not a setting worth showing
    assert "| my probe | `dipe` | train.learning_rate=3e-4 | 0.500 | 0.600 | 0.350 (72) |" in table
    fig = probes_figure({"one panel": [probe]})
    assert len(fig.axes) == 1 and len(fig.axes[0].lines) == 1
    fig = probes_figure({f"panel {i}": [probe] * i for i in range(1, 6)}, columns=3)  # 2 rows of 3
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert len(fig.axes) == 6 and [len(ax.lines) for ax in shown] == [1, 2, 3, 4, 5]
    assert [ax.get_title() for ax in shown] == [f"panel {i}" for i in range(1, 6)]


def test_missing_and_malformed_probes_name_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match=re.escape("absent.json")):
        load_probes(tmp_path, ["absent"])
    (tmp_path / "bad.json").write_text(json.dumps({"rows": [{"step": 0}]}))
    with pytest.raises(ValueError, match="bad.json"):
        load_probe(tmp_path / "bad.json")
    _write(tmp_path / "nan.json", [float("nan")])
    with pytest.raises(ValueError, match="finite"):
        load_probe(tmp_path / "nan.json")


def test_the_probes_the_ablations_notebook_shows_are_committed():
    names = re.findall(r'"([ut]_[A-Za-z0-9_.\-]+)"', (REPO / "notebooks" / "03_ablations.py").read_text())
    assert len(names) >= 10
    for probe in load_probes(REPO / "results" / "probes", names):
        assert probe.steps[0] == 0 and probe.steps[-1] >= 72
