"""End to end: the whole pipeline on the smoke profile, in a copy of the repository.

This is the user's main command (`./run.sh repro`: `python -m dipe repro`, its training stages in
two lanes, then `dvc repro`) with the profile switched to `smoke`, so it
exercises dvc.yaml's templating (per-variant train and evaluation stages), papermill, every
notebook, and what they write: Tables I-VI and the f-sweep (md/csv/tex, ours beside the paper's),
Fig. 3 and the qualitative grids. To stay within the suite's time the copy trains only the variants
that give every table at least one reproduced row and every figure its inputs (one step
each); the other rows show "—", as they must when a metrics file is missing. Then a new variant
in params.yaml makes `dvc status` name exactly its own train and evaluation stages. A second
`python -m dipe repro` right after the first runs no stage. One variant no paper row maps
(``ADDED_VARIANT``, added to params.yaml before the run) lands in ``variants_eigen.{md,csv}``
with its overrides, and `dvc metrics show` loads every evaluation's headline without error.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow

# one reproduced row per table, and the grids' variants (Baseline II, Monodepth2-M, DiPE)
VARIANTS = ["dipe", "baseline2", "monodepth2_m", "benchmark_dipe", "odom_dipe_2",
            "cs_dipe", "cs_baseline2", "cs_monodepth2"]
TABLES = ["table_1", "table_2", "table_3", "table_4", "table_5", "table_6", "table_f_sweep"]
FIGURES = ["fig3_error_distribution.png", "fig4_qualitative_eigen.png",
           "fig5_qualitative_moving.png", "fig7_qualitative_cityscapes.png",
           "data_contact_sheet.png", "mechanism_optimum.png", "mechanism_kept.png",
           "fig3_by_pattern.png"]
SEEDED_VARIANT = "dipe"  # also trained at seed 1, as the run dipe_seed1 (pipeline.seeds)
NEW_VARIANT = "dipe_f0750"
# a user's new ablation, trained and evaluated (eigen) by the one pipeline run
ADDED_VARIANT, ADDED_OVERRIDES = "dipe_u1", {"outlier_upper": 1.0}


def _tracked_files() -> list[str]:
    out = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=REPO,
                         capture_output=True, text=True, check=True).stdout
    return [line for line in out.splitlines() if line and (REPO / line).is_file()]


def _env(root: Path) -> dict:
    """The environment's tools first on PATH; the copy's own dipe first on the import path."""
    return dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
                PYTHONPATH=str(root), OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "1"))


def _dvc(root: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["dvc", *args], cwd=root, env=_env(root), capture_output=True, text=True)


def _write_params(root: Path, params: dict) -> None:
    (root / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))


def _jobs() -> str:
    """Two lanes (one core each), or one where only one core is usable."""
    return str(min(2, len(os.sched_getaffinity(0))))


def _dipe_repro(root: Path) -> subprocess.CompletedProcess:
    """`./run.sh repro` in the copy: the training and evaluation stages in lanes, then `dvc repro`."""
    return subprocess.run([sys.executable, "-m", "dipe", "repro", "--jobs", _jobs(), "--", "--no-commit"],
                          cwd=root, env=_env(root), capture_output=True, text=True)


def _seed_runs(params: dict) -> list[str]:
    seeds = params["pipeline"].get("seeds") or {}
    return [f"{v}_seed{n}" for v in seeds.get("variants") or [] for n in seeds.get("seeds") or []]


def _lane_stage_count(params: dict) -> int:
    # each seed run: its training and its one evaluation stage (eigen and regions)
    return (len(params["pipeline"]["train"]) + sum(map(len, params["pipeline"]["evaluate"].values()))
            + 2 * len(_seed_runs(params)))


@pytest.fixture(scope="module")
def smoke_repo(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("repo")
    for name in _tracked_files():
        if (name.startswith("results/") and not name.startswith("results/benchmarks/")) \
                or name == "dvc.lock":
            continue  # the pipeline must produce its outputs itself (the benchmarks are an input)
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / name, root / name)
    params = yaml.safe_load((root / "params.yaml").read_text())
    params["profile"] = "smoke"
    # one step per training (one epoch of one step): what the pipeline does with a run does not
    # depend on its length, and each step of each of the eight trainings is suite time
    params["profiles"]["smoke"]["train"].update(epochs=1, steps_per_epoch=1)
    params["variants"] = {k: v for k, v in params["variants"].items() if k in VARIANTS}
    params["pipeline"]["train"] = [v for v in params["pipeline"]["train"] if v in VARIANTS]
    params["pipeline"]["evaluate"] = {p: [v for v in names if v in VARIANTS]
                                      for p, names in params["pipeline"]["evaluate"].items()}
    params["pipeline"]["seeds"] = {"variants": [SEEDED_VARIANT], "seeds": [1]}  # seeds as a dimension
    # the study pipeline (study/dvc.yaml, not run here) must still name kept variants
    params["study"] = {"paired": ["baseline2", "dipe"], "seeds": [0], "single": ["monodepth2_m"],
                       "worlds": {"profiles": [], "seeds": []}}
    params["variants"][ADDED_VARIANT] = {**ADDED_OVERRIDES, "label": "DiPE, u = 1"}
    params["pipeline"]["train"].append(ADDED_VARIANT)
    params["pipeline"]["evaluate"]["eigen"].append(ADDED_VARIANT)
    _write_params(root, params)
    git = ["git", "-c", "user.name=dipe-test", "-c", "user.email=test@dipe.invalid"]
    subprocess.run(["git", "init", "-q"], cwd=root, check=True)
    subprocess.run(["git", "add", "-A"], cwd=root, check=True)
    subprocess.run([*git, "commit", "-qm", "copy"], cwd=root, check=True)
    jobs = _jobs()
    run = _dipe_repro(root)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-3000:]
    lane_stages = _lane_stage_count(params)
    assert f"repro: {lane_stages} of {lane_stages} training and evaluation stages stale" in run.stdout
    assert "Running stage 'train_baselines'" in run.stdout + run.stderr  # the final `dvc repro`'s
    assert f"{len(params['pipeline']['train']) + len(_seed_runs(params))} training and " in run.stdout
    assert f"evaluation stages in {jobs} lane(s)" in run.stdout
    assert (root / "runs" / "repro-logs" / "eval_eigen@dipe.log").is_file()  # an evaluation ran in a lane
    lanes = json.loads((root / "runs" / "repro-logs" / "lanes.json").read_text())
    assert "eval_eigen@dipe" in lanes and "train@dipe" in lanes
    training = lanes["train@dipe"]
    assert lanes["eval_eigen@dipe"]["start"] >= training["start"] + training["seconds"] - 0.01  # after it
    # the whole run's and each non-lane stage's wall time, for python -m benchmarks pipeline
    record = json.loads((root / "runs" / "repro-logs" / "repro.json").read_text())["default"]
    assert record["returncode"] == 0 and set(record["phases"]) == {"inputs", "lanes", "rest"}
    assert record["seconds"] >= sum(record["phases"].values()) - 0.5
    stages = json.loads((root / "runs" / "repro-logs" / "stages.json").read_text())
    assert {"data_prep", "pretrain", "claims", "train_baselines"} <= set(stages)
    assert all(entry["seconds"] >= 0 for entry in stages.values())
    return root


def test_every_variant_is_trained_and_evaluated_by_its_own_stage(smoke_repo):
    for variant in VARIANTS:
        run = smoke_repo / "runs" / "smoke" / variant
        assert (run / "checkpoints" / "best.pt").is_file() and (run / "done.json").is_file()
        assert (run / "dvclive" / "metrics.json").is_file()
    metrics = sorted(p.relative_to(smoke_repo / "results" / "metrics").as_posix()
                     for p in (smoke_repo / "results" / "metrics").rglob("*.json"))
    params = yaml.safe_load((smoke_repo / "params.yaml").read_text())
    expected = sorted([f"{p}/{v}.json" for p, vs in params["pipeline"]["evaluate"].items()
                       for v in vs] + ["data/smoke.json", "truth/smoke.json"]
                      + [f"{p}/{run}.json" for run in _seed_runs(params) for p in ("eigen", "regions")])
    assert metrics == expected
    headlines = sorted(p.relative_to(smoke_repo / "results" / "headline").as_posix()
                       for p in (smoke_repo / "results" / "headline").rglob("*.json"))
    assert headlines == [m for m in expected if not m.startswith(("data/", "truth/"))]
    shown = _dvc(smoke_repo, "metrics", "show")
    assert shown.returncode == 0 and "failed" not in shown.stdout + shown.stderr, shown.stderr
    assert "results/headline/eigen/dipe.json" in shown.stdout and "abs_rel" in shown.stdout
    assert "results/metrics/" not in shown.stdout and "dvclive" not in shown.stdout  # outs, not metrics
    truth = json.loads((smoke_repo / "results" / "metrics" / "truth" / "smoke.json").read_text())
    assert truth["mechanism"]["test"]["frames"] > 0 and truth["training"]["snapshots"] is not None
    claims = (smoke_repo / "results" / "tables" / "claims.md").read_text()
    assert "# Claims scorecard (profile `smoke`)" in claims and "**" in claims


def test_a_seed_run_is_trained_evaluated_and_counted_in_its_rows_seed_spread(smoke_repo):
    run = smoke_repo / "runs" / "smoke" / f"{SEEDED_VARIANT}_seed1"
    assert json.loads((run / "done.json").read_text())["config"]["train"]["seed"] == 1
    tables = smoke_repo / "results" / "tables"
    row = next(r for r in csv.DictReader(io.StringIO((tables / "table_3.csv").read_text()))
               if r["variant"] == SEEDED_VARIANT and r["source"] == "ours")
    assert row["abs_rel_seeds"] == "2"
    seeds = [json.loads((smoke_repo / "results" / "metrics" / "eigen" / f"{name}.json").read_text())
             ["metrics"]["abs_rel"] for name in (SEEDED_VARIANT, f"{SEEDED_VARIANT}_seed1")]
    assert float(row["abs_rel_seed_mean"]) == pytest.approx(sum(seeds) / 2)
    variants = {r["variant"]: r for r in csv.DictReader(io.StringIO((tables / "variants_eigen.csv").read_text()))}
    seeded = variants[f"{SEEDED_VARIANT}_seed1"]
    # the variant's own params.yaml overrides (dipe's: train_by_profile), then the seed's
    assert seeded["role"] == f"seed replicate of `{SEEDED_VARIANT}`" and seeded["overrides"].endswith("train: {seed: 1}")


def test_every_table_has_reproduced_and_reported_values(smoke_repo):
    tables = smoke_repo / "results" / "tables"
    for name in TABLES:
        text = (tables / f"{name}.md").read_text()
        assert "Reproduced under the `smoke` profile" in text
        rows = list(csv.DictReader(io.StringIO((tables / f"{name}.csv").read_text())))
        ours = [r for r in rows if r["source"] == "ours" and r["variant"] in VARIANTS]
        assert ours, name
        values = [k for k in ours[0] if k not in ("table", "region", "method", "source", "variant", "training")
                  and not k.endswith(("_lo", "_hi", "_seed_mean", "_seed_std", "_seeds"))]
        # a reproduced number (not "—") in every reproduced row's first value column
        numeric = [r for r in ours if r[values[-1]] not in ("", None)]
        assert numeric, f"{name}: no reproduced value"
        if name != "table_f_sweep":  # the f-sweep is ours only: the paper prints no such table
            assert any(r["source"] == "paper" for r in rows), name
        tex = (tables / f"{name}.tex").read_text()
        # one LaTeX line per Markdown row (Markdown has a second header over the other methods)
        assert tex.count("\\\\\n") == text.count("\n| ") - ("Other methods" in text)
    assert "val_selection_cropped" in (tables / "table_2.md").read_text()
    assert "labelIds 24" in (tables / "table_6.md").read_text()


def test_an_added_variant_lands_in_the_variants_table_with_its_overrides(smoke_repo):
    tables = smoke_repo / "results" / "tables"
    rows = {r["variant"]: r for r in csv.DictReader(io.StringIO((tables / "variants_eigen.csv").read_text()))}
    assert ADDED_VARIANT in rows and rows["dipe"]["role"] == "base"
    row = rows[ADDED_VARIANT]
    assert row["overrides"] == "outlier_upper: 1.0" and row["label"] == "DiPE, u = 1"
    metrics = json.loads((smoke_repo / "results" / "metrics" / "eigen" / f"{ADDED_VARIANT}.json").read_text())
    assert float(row["abs_rel"]) == metrics["metrics"]["abs_rel"]  # its own evaluation's number
    # (one step of training: flagged as not learned, as every smoke row may be)
    line = re.compile(rf"^\| `{ADDED_VARIANT}` DiPE, u = 1( ⚠ failed training)? \| {row['role']} \| "
                      r"`outlier_upper: 1.0` \| \d", re.M)
    assert line.search((tables / "variants_eigen.md").read_text())


def test_figures_and_executed_notebooks(smoke_repo):
    for name in FIGURES:
        assert (smoke_repo / "results" / "figures" / name).stat().st_size > 5_000, name
    for stage in ["01_data_prep", "02_train_baselines", "03_ablations", "04_motion_patterns",
                  "05_odometry", "06_cityscapes"]:
        nb = json.loads((smoke_repo / "results" / "notebooks" / f"{stage}.ipynb").read_text())
        outputs = [o for c in nb["cells"] if c["cell_type"] == "code" for o in c["outputs"]]
        assert outputs and not any(o.get("output_type") == "error" for o in outputs), stage
    ablations = (smoke_repo / "results" / "notebooks" / "03_ablations.ipynb").read_text()
    assert "DiPE's abs_rel is" in ablations  # the sentence computed from Table III
    assert (smoke_repo / "results" / "tables" / "variants_eigen.md").is_file()
    for stage in ["02_train_baselines", "03_ablations", "05_odometry", "06_cityscapes"]:
        text = (smoke_repo / "results" / "notebooks" / f"{stage}.ipynb").read_text()
        assert "PosixPath" not in text and "IPython.core.display" not in text, stage
        assert str(smoke_repo) not in text, stage


def test_a_second_repro_right_after_the_first_runs_no_stage(smoke_repo):
    lock = (smoke_repo / "dvc.lock").read_bytes()
    lanes = smoke_repo / "runs" / "repro-logs" / "lanes.json"
    record = lanes.read_bytes()
    run = _dipe_repro(smoke_repo)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-3000:]
    lane_stages = _lane_stage_count(yaml.safe_load((smoke_repo / "params.yaml").read_text()))
    assert f"repro: 0 of {lane_stages} training and evaluation stages stale" in run.stdout, run.stdout
    assert "Running stage" not in run.stdout + run.stderr, run.stdout  # neither pretrain nor the rest
    assert (smoke_repo / "dvc.lock").read_bytes() == lock and lanes.read_bytes() == record


def test_the_verdicts_do_not_depend_on_the_kernels(smoke_repo, tmp_path):
    """The claims' rows trained, evaluated and scored again on the machine's own kernels
    (DIPE_KERNELS=native: other float rounding on an AVX-512 CPU) give the pinned run's verdicts."""
    from dipe.report.claims import CLAIM_VARIANTS, read_scorecard

    params = yaml.safe_load((smoke_repo / "params.yaml").read_text())
    results = tmp_path / "results"
    shutil.copytree(smoke_repo / "results", results)
    env = {k: v for k, v in _env(smoke_repo).items() if k not in (
        "ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "MKL_CBWR", "NPY_DISABLE_CPU_FEATURES", "OPENCV_CPU_DISABLE")}
    env["DIPE_KERNELS"] = "native"
    sets = [x for s in (f"paths.runs={tmp_path / 'runs'}", f"paths.results={results}") for x in ("--set", s)]

    def dipe(*args: str) -> None:
        proc = subprocess.run([sys.executable, "-m", "dipe", *args, *sets], cwd=smoke_repo, env=env,
                              capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]

    evaluated = params["pipeline"]["evaluate"]
    for variant in sorted({v for names in CLAIM_VARIANTS.values() for v in names} | set(_seed_runs(params))):
        base = variant.split("_seed")[0]
        protocols = [p for p, names in evaluated.items() if base in names]
        if not protocols or base not in params["pipeline"]["train"]:
            continue
        dipe("train", "--variant", variant)
        dipe("evaluate", "--variant", variant, "--protocol", *protocols, "--quiet")
    dipe("truth", "--quiet")
    dipe("claims")
    pinned = {c.id: c.verdict for c in read_scorecard(smoke_repo / "results" / "tables" / "claims.csv")}
    native = {c.id: c.verdict for c in read_scorecard(results / "tables" / "claims.csv")}
    assert native == pinned


def test_nothing_to_do_then_a_new_variant_runs_only_its_own_stages(smoke_repo):
    status = _dvc(smoke_repo, "status", "--json", "dvc.yaml")  # the study's pipeline is not run here
    assert status.returncode == 0 and json.loads(status.stdout or "{}") == {}, status.stdout
    params = yaml.safe_load((smoke_repo / "params.yaml").read_text())
    params["variants"][NEW_VARIANT] = {"scale_factor": 0.75, "label": "DiPE, f = 0.75"}
    params["pipeline"]["train"].append(NEW_VARIANT)
    params["pipeline"]["evaluate"]["eigen"].append(NEW_VARIANT)
    _write_params(smoke_repo, params)
    status = _dvc(smoke_repo, "status", "--json", "dvc.yaml")  # the study's pipeline is not run here
    assert status.returncode == 0, status.stderr
    assert set(json.loads(status.stdout)) == {f"train@{NEW_VARIANT}", f"eval_eigen@{NEW_VARIANT}"}
    # (`dvc repro --dry` cannot show it: DVC checks the evaluation's dependency, the checkpoint
    # folder, before the dry run would have trained it.)
