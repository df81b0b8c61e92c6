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
# # Stage 3 — ablations (Table III), the f-sweep and Fig. 3
#
# Table III (a) adds weighted multi-scale and outlier masking to Baseline I, (b) to Baseline II;
# the f-sweep varies DiPE's scale factor f (w_r = f^r). Fig. 3 is the photometric-error
# distribution of one validation sample before training, early and at the end, with the outlier
# bounds mu - sigma and mu + 0.5 sigma.

# %% tags=["parameters"]
profile = "smoke"      # smoke | mini | paper
results_dir = None     # None: a temporary folder (smoke runs write nothing into the repo)

# %%
import matplotlib

matplotlib.use("Agg")
from dipe.report import findings
from dipe.report.notebook import show_curves, show_grid, show_tables
from dipe.report.stage import open_stage

stage = open_stage(profile, results_dir)
print(f"profile {stage.profile}: metrics from {stage.metrics_root}, writing to {stage.results}")

# %% [markdown]
# ## Validation curves

# %%
show_curves(stage, ["III"])
show_curves(stage, ["f_sweep"])

# %% [markdown]
# ## Table III and the f-sweep

# %%
tables = show_tables(stage, ["III", "f_sweep"])

# %% [markdown]
# ## What the numbers show

# %%
for sentence in [
    findings.compare_rows(tables["III"], "baseline1_dipe", "baseline1"),
    findings.compare_rows(tables["III"], "dipe", "baseline2"),
    findings.compare_rows(tables["III"], "dipe", "baseline2_weighted"),
    findings.compare_rows(tables["III"], "dipe", "baseline2_outlier"),
    findings.compare_rows(tables["III"], "dipe", "baseline2_fullres_outlier"),
    findings.best_row(tables["f_sweep"]),
]:
    print(sentence)

# %% [markdown]
# ## Fig. 3 — the photometric-error distribution during training

# %%
from IPython.display import Image, display

from dipe.report.figures import load_snapshots, save_fig3

snapshots = load_snapshots(stage.run_dir("dipe"))
if snapshots:
    path = save_fig3(snapshots, stage.results)
    display(Image(filename=str(path)))
    for snap in snapshots:
        print(f"{snap.label}: mu {snap.mu:.4f}, sigma {snap.sigma:.4f}, "
              f"kept between {snap.bounds[0]:.4f} and {snap.bounds[1]:.4f}")
else:
    print("no snapshots yet: train dipe under this profile first")
