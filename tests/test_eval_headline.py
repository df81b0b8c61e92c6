"""The evaluations' headlines (dipe.evaluate.headline): the few figures `dvc metrics show` prints,
taken from the evaluation JSON, and the committed ones are what the committed evaluations give."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from dipe.evaluate.headline import DEPTH_KEYS, headline, headline_path, write_headlines

REPO = Path(__file__).resolve().parents[1]
DEPTH = {k: i / 10 for i, k in enumerate(DEPTH_KEYS)}


def test_the_headline_of_each_protocol_holds_its_figures_only():
    assert headline({"protocol": "eigen", "metrics": DEPTH, "intervals": {}, "bias": {}}) == DEPTH
    benchmark = {"protocol": "benchmark", "depth_metrics": DEPTH,
                 "metrics": {"abs_rel": 31.4, "sq_rel": 3.1, "silog": 40.8, "irmse": 39.5}}
    assert headline(benchmark) == {**DEPTH, "silog": 40.8, "irmse": 39.5}
    regions = {"protocol": "cityscapes", "regions": {
        "background": {"amount": 9, "metrics": {**DEPTH, "abs_rel": 0.3}, "bias": {}},
        "objects": {"amount": 2, "metrics": {**DEPTH, "abs_rel": 1.2}}}}
    assert headline(regions) == {"background": {"abs_rel": 0.3}, "objects": {"abs_rel": 1.2}}
    odometry = {"protocol": "odometry", "sequences": {
        "09": {"ate_mean": 0.09, "ate_std": 0.02, "re_mean": 0.05, "intervals": {}}}}
    assert headline(odometry) == {"09": {"ate_mean": 0.09, "re_mean": 0.05}}
    with pytest.raises(ValueError, match="no headline for protocol 'truth'"):
        headline({"protocol": "truth"})


def test_headlines_are_written_beside_the_results_for_every_evaluation(tmp_path):
    folder = tmp_path / "metrics" / "eigen"
    folder.mkdir(parents=True)
    (folder / "dipe.json").write_text(json.dumps({"protocol": "eigen", "variant": "dipe", "metrics": DEPTH}))
    (tmp_path / "metrics" / "truth").mkdir()
    (tmp_path / "metrics" / "truth" / "mini.json").write_text("{}")  # not an evaluation: no headline
    assert write_headlines(tmp_path) == [headline_path(tmp_path, "eigen", "dipe")]
    assert json.loads(headline_path(tmp_path, "eigen", "dipe").read_text()) == DEPTH


def test_the_committed_headlines_are_those_of_the_committed_evaluations():
    params = yaml.safe_load((REPO / "params.yaml").read_text())
    for protocol, variants in params["pipeline"]["evaluate"].items():
        for variant in variants:
            wide = REPO / "results" / "metrics" / protocol / f"{variant}.json"
            if not wide.is_file():
                continue
            path = headline_path(REPO / "results", protocol, variant)
            assert path.is_file(), f"{path}: run python -m dipe.evaluate.headline"
            assert json.loads(path.read_text()) == headline(json.loads(wide.read_text())), path
