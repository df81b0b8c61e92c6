# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # The study — DiPE against its ablation, paired by seed, where the objects are learned
#
# The paper's claim (Sec. III-A, Table IV): masking the photometric outliers makes the networks
# learn moving objects better, most of all those moving toward the camera (dissimilar: abs rel
# 0.190 → 0.174 on KITTI). At the default run's length no row has learned the vehicles yet, so
# this pipeline (`study/dvc.yaml`, `./run.sh repro --study`) trains each run 16× as long, past the
# learning horizon measured on this world, DiPE and DiPE w/o outlier masking at several seeds. A seed's two runs start from the same weights
# and see the same data in the same order, so their difference is the effect with the seed's
# luck taken out. Beside them: the oracle mask (the truth's moving and hidden pixels left out: the
# best any mask can do on this world), Monodepth2-M and the depth-supervised DORN-style row.

# %% tags=["parameters"]
results_dir = None     # where the study's metrics are and its tables go; None: results/study, read only

# %%
import tempfile
from pathlib import Path

import dipe  # first: it holds the CPU kernels to AVX2 (dipe.kernels) before numpy loads
import matplotlib

matplotlib.use("Agg")
from dipe.config import find_repo_root, load_config, load_params, study_runs
from dipe.io import atomic_write_text
from dipe.report import study as report
from dipe.report.claims import build_scorecard, load_evidence, write_scorecard
from dipe.report.figures import save_figure
from dipe.report.notebook import show_image, show_markdown
from dipe.report.runs import check_run, rule_text

root = find_repo_root()
plan = study_runs(load_params(root / "params.yaml"))
source = root / (results_dir or "results/study")
target = source if results_dir else Path(tempfile.mkdtemp(prefix="dipe-study-"))
evaluations = report.load_study(source, plan.runs)
done = [run for run, entry in evaluations.items() if entry["eigen"] and entry["regions"]]
print(f"{len(done)} of {len(plan.runs)} runs evaluated in {source.relative_to(root)}")
missing = [run for run in plan.runs if run not in done]
if missing:
    print("not yet trained and evaluated: " + ", ".join(missing)
          + " (`./run.sh repro --study` trains them, resuming where a run stopped)")

# %% [markdown]
# ## Which runs learned
#
# The tables' training check (`dipe.report.runs`): a run failed when its validation abs rel at the
# end is not at least a tenth below its value before training. A failed run is not a measurement of
# its method's depth, so the tables below leave out the failed runs and, in the paired differences,
# their seed's pair; the failures are a result of their own, and the paired differences over every
# seed follow for comparison. (The check reads each run's `done.json`, written with the
# checkpoints the evaluations depend on.)

# %%
checks = {run: check_run(run, load_config(run, "study", params_path=root / "params.yaml").run_dir) for run in done}
failed = [run for run, check in checks.items() if check.failed]
learned_seeds = [seed for seed in plan.seeds
                 if not {report.run_name(v, seed) for v in (plan.ablation, plan.method)} & set(failed)]
print(f"{sum(c.status == 'learned' for c in checks.values())} of {len(checks)} runs learned ({rule_text()})")
for run in failed:
    print(f"failed: {run}, validation abs rel {checks[run].initial:.3f} before training, {checks[run].final:.3f} at the end")
for variant, runs in plan.groups().items():
    bad = [r for r in runs if r in failed]
    if bad:
        print(f"{variant}: {len(bad)} of {len(runs)} runs failed")

# %% [markdown]
# ## Table IV of the study
#
# abs rel per region (`all`: the Eigen protocol's pixels; the others: Table IV's motion patterns)
# and the bias, the median of log(predicted / true depth) after the background's scale (+ = too
# far), mean ± standard deviation over each row's runs that learned.

# %%
labels = {}
for variant, runs in plan.groups().items():
    entry = next((evaluations[r] for r in runs if evaluations[r]["eigen"]), None)
    labels[variant] = (entry["eigen"]["label"] if entry else variant)
learned_groups = {variant: [r for r in runs if r not in failed] for variant, runs in plan.groups().items()}
rows = report.study_rows(evaluations, learned_groups)
show_markdown(report.rows_markdown(rows)
              + ("\nLeft out, failed to train: " + ", ".join(f"`{r}`" for r in failed) + ".\n" if failed else ""))

# %% [markdown]
# ## The paired differences
#
# Per region: DiPE − DiPE w/o outlier masking per seed, their mean, the 95 % Student-t interval over
# the seeds, and in how many seeds DiPE is better; over the seeds whose two runs both learned.
# For the bias the difference is of the absolute values (negative: DiPE errs less in either
# direction).

# %%
paired = report.paired_differences(evaluations, plan.method, plan.ablation, learned_seeds)
show_markdown(f"Seeds {', '.join(map(str, learned_seeds))}:\n\n"
              + report.paired_markdown(paired, labels[plan.method], labels[plan.ablation]))
written = report.write_study(target, rows, paired, labels[plan.method], labels[plan.ablation])
figure = report.paired_figure(paired, labels[plan.method], labels[plan.ablation])
show_image(save_figure(figure, target / "figures" / "study_paired.png"))

# %% [markdown]
# The same over every seed, the failed runs included (`study_paired_all_seeds.md`):

# %%
paired_all = report.paired_differences(evaluations, plan.method, plan.ablation, plan.seeds)
all_seeds = report.paired_markdown(paired_all, labels[plan.method], labels[plan.ablation])
atomic_write_text(target / "tables" / "study_paired_all_seeds.md", all_seeds)
show_markdown(all_seeds)

# %% [markdown]
# ## What the numbers show

# %%
for region in ("dissimilar", "dynamic", "background", "all"):
    entry = paired[region]["abs_rel"]
    if entry["mean"] is None:
        print(f"{region}: no paired runs evaluated yet")
        continue
    interval = ("" if entry["low"] is None
                else f", 95 % interval [{entry['low']:+.3f}, {entry['high']:+.3f}]")
    print(f"{region}: DiPE − ablation abs rel {entry['mean']:+.3f} over {entry['n']} seeds{interval}; "
          f"DiPE better in {entry['better']} of {entry['n']}: {report.verdict(entry)}")
means = {row["variant"]: row for row in rows}
for region in ("dissimilar", "dynamic", "background"):
    ranked = sorted((row[f"{region}/abs_rel"][0], variant) for variant, row in means.items()
                    if row[f"{region}/abs_rel"][0] is not None)
    if ranked:
        print(f"{region} abs rel, best first: " + "; ".join(f"{labels[v]} {mean:.3f}" for mean, v in ranked))

# %% [markdown]
# ## How the answer depends on the traffic: the dose-response
#
# The paper's argument is about a few oncoming vehicles misleading a network that learns vehicles
# from all the others. mini's world holds KITTI's traffic (each motion pattern's share of the pixels
# within 1.5× of KITTI's); `study.worlds` repeats the paired contrast, at the same length and from
# the same shared start, on worlds whose traffic moves more: `traffic_3x` (dissimilarly moving
# vehicles about 3× KITTI's share) and `traffic_dense` (the earlier default world's traffic, about
# 8×). Their traffic beside KITTI's:

# %%
import json

from dipe.report import dose
from dipe.report.traffic import traffic_markdown

def traffic_of(path):
    return json.loads(path.read_text())["traffic"] if path.is_file() else None

world_dirs = {world: source / "worlds" / world for world in plan.worlds}
traffic = {"mini": traffic_of(root / "results" / "metrics" / "data" / "mini.json")}
traffic.update({world: traffic_of(folder / "metrics" / "data" / f"{world}.json")
                for world, folder in world_dirs.items()})
known = {name: record for name, record in traffic.items() if record is not None}
if known:
    show_markdown(traffic_markdown(known))
missing_worlds = [name for name, record in traffic.items() if record is None]
if missing_worlds:
    print("no traffic record yet for " + ", ".join(missing_worlds))

# %% [markdown]
# DiPE − DiPE w/o outlier masking per world (mini: the study's seeds above; the others:
# `study.worlds.seeds`), over the seeds whose two runs both learned, against the world's moving
# share of the training pixels:

# %%
world_results = {"mini": (paired, learned_seeds)}
world_runs = {"mini": {v: [load_config(r, "study", params_path=root / "params.yaml").run_dir
                           for r in runs if r not in failed]
                       for v, runs in plan.groups().items() if v in (plan.ablation, plan.method)}}
for world, folder in world_dirs.items():
    runs = [r for group in plan.world_groups().values() for r in group]
    found = report.load_study(folder, runs)
    evaluated = [run for run, entry in found.items() if entry["eigen"] and entry["regions"]]
    dirs = {run: load_config(run, world, params_path=root / "params.yaml").run_dir for run in runs}
    world_failed = [run for run in evaluated if check_run(run, dirs[run]).failed]
    ok_seeds = [seed for seed in plan.world_seeds
                if all(report.run_name(v, seed) in evaluated and report.run_name(v, seed) not in world_failed
                       for v in (plan.ablation, plan.method))]
    print(f"{world}: {len(evaluated)} of {len(runs)} runs evaluated; failed to train: "
          + (", ".join(world_failed) or "none"))
    world_results[world] = (report.paired_differences(found, plan.method, plan.ablation, ok_seeds), ok_seeds)
    world_runs[world] = {v: [dirs[r] for r in group if r in evaluated and r not in world_failed]
                         for v, group in plan.world_groups().items()}
dose_input = [(world, dose.world_shares(known[world]), result[0])
              for world, result in world_results.items() if world in known and result[1]]
dose_rows = dose.dose_rows(dose_input)
if dose_rows:
    dose_table = dose.dose_markdown(dose_rows)
    atomic_write_text(target / "tables" / "study_dose.md", dose_table)
    atomic_write_text(target / "tables" / "study_dose.csv", dose.dose_csv(dose_rows))
    show_markdown(dose_table)
    show_image(save_figure(dose.dose_figure(dose_rows), target / "figures" / "study_dose.png"))
else:
    print("no world has paired runs evaluated yet")

# %% [markdown]
# The vehicles' validation bias over the training steps, per world and row (mean over its seeds
# that learned): does the ablation ever put the oncoming (dissimilarly moving) vehicles too near,
# as the paper's Fig. 1 shows on KITTI?

# %%
curve_worlds = {world: rows for world, rows in world_runs.items() if any(rows.values())}
if curve_worlds:
    figure = dose.bias_curves_figure(curve_worlds, labels)
    show_image(save_figure(figure, target / "figures" / "study_bias_curves.png"))
    for world, rows in curve_worlds.items():
        for row, dirs in rows.items():
            curve = dose.mean_curves(dirs, "val/dissimilar/bias")
            if curve:
                lowest = min(curve, key=lambda point: point[1])
                print(f"{world}, {labels.get(row, row)}: dissimilarly moving vehicles' validation bias "
                      f"lowest {lowest[1]:+.3f} at step {lowest[0]}, {curve[-1][1]:+.3f} at the end"
                      + (" (too near)" if lowest[1] < -0.10 else ""))

# %% [markdown]
# ## What this world says

# %%
print(dose.summary_sentences(dose_rows, curve_worlds, labels) if dose_rows else
      "The dose-response has no paired runs yet.")

# %% [markdown]
# ## The claims this study tests
#
# The claims scorecard's rules (`dipe.report.claims`, as for the default run's
# `results/tables/claims.md`) on the study's runs that learned: every claim the study's rows can
# test, DiPE against its ablation paired over the seeds above. The others need rows or
# measurements the study does not have (the truth, the benchmarks, stereo, odometry, Cityscapes)
# and keep the default run's verdict.

# %%
seeds = {variant: [(seed, report.run_name(variant, seed)) for seed in learned_seeds]
         for variant in (plan.ablation, plan.method)}
seeds.update({variant: [(0, report.run_name(variant, 0))] for variant in plan.single
              if report.run_name(variant, 0) not in failed})
tested = [claim for claim in build_scorecard(load_evidence(source, "study", seeds)) if claim.verdict != "not testable"]
write_scorecard(tested, target / "tables", "study")
show_markdown("\n".join(f"- {c.claim} ({c.source}): **{c.verdict}** — {c.ours}" for c in tested))
