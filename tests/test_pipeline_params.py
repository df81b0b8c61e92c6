"""The pipeline's keys in params.yaml and dvc.yaml: every table's variants are evaluated under
its protocol, each stage names only the parameters it reads, bad entries are clear errors."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from dipe.config import (PIPELINE_PROTOCOLS, ConfigError, load_params, pipeline_evaluated_runs,
                         pipeline_evaluations, pipeline_replicates, pipeline_runs, pipeline_seeds,
                         pipeline_training)
from dipe.report.paper import load_paper_numbers

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def params():
    return load_params(REPO / "params.yaml")


@pytest.fixture(scope="module")
def dvc_stages():
    return yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]


def test_every_protocol_params_yaml_takes_has_an_evaluator():
    from dipe.evaluate.run import PROTOCOLS, RUNNERS

    assert PROTOCOLS == PIPELINE_PROTOCOLS
    assert set(RUNNERS) == set(PIPELINE_PROTOCOLS)


def test_every_paper_row_we_reproduce_is_evaluated_under_its_tables_protocol(params):
    evaluations = pipeline_evaluations(params)
    for table in load_paper_numbers().tables.values():
        missing = set(table.variants()) - set(evaluations.get(table.protocol, []))
        assert not missing, f"table {table.id}: {sorted(missing)} not in pipeline.evaluate.{table.protocol}"


def test_seeds_are_a_dimension_generating_the_seed_runs(params):
    seeded = _with(params, **{**params["pipeline"], "seeds": {"variants": ["dipe", "baseline2_weighted"],
                                                              "seeds": [1, 2]}})
    assert pipeline_seeds(seeded) == (["dipe", "baseline2_weighted"], [1, 2])
    assert pipeline_replicates(seeded) == {"dipe": ["dipe_seed1", "dipe_seed2"],
                                           "baseline2_weighted": ["baseline2_weighted_seed1",
                                                                  "baseline2_weighted_seed2"]}
    runs = pipeline_runs(seeded)
    assert runs[:3] == ["dipe", "dipe_seed1", "dipe_seed2"] and len(runs) == len(pipeline_training(params)) + 4
    assert pipeline_evaluated_runs(seeded, "regions")[:3] == ["dipe", "dipe_seed1", "dipe_seed2"]
    assert "dipe_seed1" not in pipeline_evaluated_runs(seeded, "odometry")
    assert not any(name.endswith(("_seed1", "_seed2")) for name in params["variants"])  # no copies


def test_the_seed_stages_read_pipeline_seeds(dvc_stages):
    for name in ("train_seed", "eval_seed"):
        stage = dvc_stages[name]
        assert stage["matrix"] == {"variant": "${pipeline.seeds.variants}", "seed": "${pipeline.seeds.seeds}"}
        assert "--variant ${item.variant}_seed${item.seed}" in stage["cmd"]
        assert "variants.${item.variant}" in stage["params"]
    assert dvc_stages["train_seed"]["deps"] == dvc_stages["train"]["do"]["deps"]
    outs = [next(iter(o)) for o in dvc_stages["eval_seed"]["outs"]]
    assert outs == [f"results/metrics/{p}/${{item.variant}}_seed${{item.seed}}.json" for p in ("eigen", "regions")]


def test_one_eval_stage_per_protocol_reading_its_list(dvc_stages):
    for protocol in PIPELINE_PROTOCOLS:
        stage = dvc_stages[f"eval_{protocol}"]
        assert stage["foreach"] == f"${{pipeline.evaluate.{protocol}}}"
        body = stage["do"]
        assert f"--protocol {protocol}" in body["cmd"] and "--variant ${item}" in body["cmd"]
        assert "runs/${profile}/${item}/checkpoints" in body["deps"]
        assert "variants.${item}" in body["params"] and "variants" not in body["params"]
        # every figure as a plain output, the headline as the DVC metric (dipe.evaluate.headline)
        assert [list(o) for o in body["outs"]] == [[f"results/metrics/{protocol}/${{item}}.json"]]
        assert [list(m) for m in body["metrics"]] == [[f"results/headline/{protocol}/${{item}}.json"]]


def test_train_stage_is_per_variant_and_reads_only_its_keys(dvc_stages):
    train = dvc_stages["train"]
    assert train["foreach"] == "${pipeline.train}"
    body = train["do"]
    assert body["cmd"].startswith("python -m dipe train --variant ${item} --restart-if-changed")
    assert set(body["params"]) == {"profile", "method", "variants.${item}",
                                   "profiles.${profile}.train", "profiles.${profile}.data"}
    assert "runs/${profile}/pretrain" in body["deps"]  # the shared start
    assert "metrics" not in body  # dvclive's metrics.json is not in git: a plain output
    assert {"runs/${profile}/${item}/dvclive/metrics.json"} <= {p for o in body["outs"] for p in o}
    for out in body["outs"] + body["plots"]:
        (path, opts), = out.items()
        assert path.startswith("runs/${profile}/${item}/")
        assert opts["cache"] is False and opts["persist"] is True


def test_every_dependency_of_the_pipeline_exists(dvc_stages):
    """A renamed module must not leave a stage depending on a path that is gone."""
    for name, stage in dvc_stages.items():
        body = stage.get("do", stage)
        for dep in body.get("deps", []):
            if dep.startswith(("dipe/", "notebooks/")):
                assert (REPO / dep).exists(), f"{name}: {dep}"


def test_every_evaluated_variant_is_trained_and_own_data_is_not(params):
    from dipe.config import pipeline_training, study_runs

    trained = pipeline_training(params)
    assert "own_folder" not in trained  # your own data is trained by hand
    study_only = set(study_runs(params).single) - set(trained)  # the oracle: the study trains it
    assert study_only == {"dipe_oracle_mask"}
    assert set(trained) == set(params["variants"]) - {"own_folder"} - study_only


def test_notebook_stages_depend_on_the_metrics_they_read(dvc_stages):
    reads = {"train_baselines": {"eigen", "benchmark", "truth"}, "ablations": {"eigen"},
             "motion_patterns": {"regions", "truth"}, "odometry": {"odometry"},
             "cityscapes": {"cityscapes"}}
    paper = load_paper_numbers()
    written = {"train_baselines": ["I", "II"], "ablations": ["III", "f_sweep"],
               "motion_patterns": ["IV"], "odometry": ["V"], "cityscapes": ["VI"]}
    for name, protocols in reads.items():
        deps = dvc_stages[name]["deps"]
        assert {d.split("/")[-1] for d in deps if d.startswith("results/metrics/")} == protocols
        # the truth metrics give Tables I and IV the exact depth's rows (dipe.truth.floor)
        assert {paper.table(t).protocol for t in written[name]} == protocols - {"truth"}
        outs = [next(iter(o)) for o in dvc_stages[name]["outs"]]
        for table_id in written[name]:
            number = {"I": 1, "II": 2, "III": 3, "IV": 4, "V": 5, "VI": 6}.get(table_id, table_id)
            for ext in ("md", "csv", "tex"):
                assert f"results/tables/table_{number}.{ext}" in outs


def _with(params, **pipeline):
    changed = copy.deepcopy(params)
    changed["pipeline"] = pipeline
    return changed


@pytest.mark.parametrize("pipeline, message", [
    ({"evaluate": {"eigne": ["dipe"]}}, "unknown protocol 'eigne' in pipeline.evaluate"),
    ({"evaluate": {"eigen": ["dipee"]}}, "pipeline.evaluate.eigen: unknown variant 'dipee'"),
    ({"evaluate": {"eigen": "dipe"}}, "pipeline.evaluate.eigen: expected a list"),
    ({"evaluate": {"eigen": ["dipe", "dipe"]}}, "listed twice: dipe"),
    ({"evalute": {}}, "unknown key 'evalute' in pipeline"),
    ({"seeds": {"variants": ["nope"], "seeds": [1]}}, "pipeline.seeds.variants: unknown variant 'nope'"),
    ({"seeds": {"variants": ["dipe"], "seeds": [0]}}, "pipeline.seeds.seeds: expected a list of distinct integers >= 1"),
    ({"seeds": {"variants": ["dipe"], "seeds": [1, 1]}}, "pipeline.seeds.seeds: expected a list of distinct"),
    ({"seeds": {"variant": ["dipe"]}}, "unknown key 'variant' in pipeline.seeds; did you mean 'variants'"),
    ({"evaluate": {"eigen": ["baseline2"]}, "seeds": {"variants": ["baseline2"], "seeds": [1]}},
     "baseline2 not in pipeline.evaluate.regions"),
    ({"replicates": {"dipe": ["dipe_seed1"]}}, "unknown key 'replicates' in pipeline"),
    ({"train": ["dipee"]}, "pipeline.train: unknown variant 'dipee'"),
    ({"train": ["baseline1"], "evaluate": {"eigen": ["dipe"]}},
     "pipeline.train: evaluated but not trained by the pipeline: dipe"),
])
def test_bad_pipeline_entries_name_key_and_value(params, pipeline, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        pipeline_evaluations(_with(params, **pipeline))
        pipeline_seeds(_with(params, **pipeline))
        pipeline_training(_with(params, **pipeline))


def test_load_params_names_the_file(params, tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(_with(params, evaluate={"eigen": ["x"]})))
    with pytest.raises(ConfigError, match=r"params.yaml: pipeline.evaluate.eigen: unknown variant 'x'"):
        load_params(path)


def test_every_committed_result_is_an_output_of_a_stage_the_pipelines_have():
    """dvc.lock and study/dvc.lock record only stages the pipelines still have (DVC leaves a
    removed stage's entry behind), and every file under results/metrics and results/headline is
    an output of one: a left-over file of a variant no longer in the pipeline would show in the
    variants tables as a row "not in params.yaml"."""
    import subprocess
    import sys

    outputs = set()
    for dvc_yaml, lock in (("dvc.yaml", REPO / "dvc.lock"), ("study/dvc.yaml", REPO / "study" / "dvc.lock")):
        listed = subprocess.run([sys.executable, "-m", "dvc", "stage", "list", "--name-only", dvc_yaml],
                                cwd=REPO, capture_output=True, text=True, check=True).stdout.split()
        names = {name.split(":", 1)[-1] for name in listed}
        stages = yaml.safe_load(lock.read_text()).get("stages") or {}
        assert sorted(set(stages) - names) == [], f"{lock.name}: entries of stages {dvc_yaml} no longer has"
        for stage in stages.values():
            outputs.update(out["path"] for out in stage.get("outs", []))
    tracked = subprocess.run(["git", "ls-files", "results/metrics", "results/headline",
                              "results/study/metrics", "results/study/headline"],
                             cwd=REPO, capture_output=True, text=True, check=True).stdout.split()
    assert tracked, "no committed results found"
    orphans = [path for path in tracked
               if path not in outputs and not any(path.startswith(out.rstrip("/") + "/") for out in outputs)]
    assert orphans == [], f"committed results no stage writes (remove them with git rm): {orphans[:10]}"
