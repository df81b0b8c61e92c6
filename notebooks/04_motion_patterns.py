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
# # Stage 4 — depth per motion pattern (Table IV)
#
# The Eigen test pixels split by the motion-pattern labels (background; dynamic = similar,
# dissimilar (oncoming, crossing), slow, pedestrian, cyclist), each variant median-scaled on the
# background only, metrics averaged per region. The question of the paper: does outlier masking
# help on dissimilarly moving objects?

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
show_curves(stage, ["IV"])

# %% [markdown]
# ## Table IV (pixel amounts per region: the paper's and ours)

# %%
tables = show_tables(stage, ["IV"])

# %% [markdown]
# ## What the numbers show
# DiPE against DiPE without outlier masking and against Monodepth2-M, region by region. The 95 %
# interval is over test images; where `pipeline.replicates` gives a row more seeds, the sentence
# also says whether the difference of the seed means exceeds the seed spread (a difference inside
# either is not a finding).

# %%
for region in ["background", "dynamic", "dissimilar", "similar", "slow"]:
    print(findings.compare_rows(tables["IV"], "dipe", "baseline2_weighted", region=region))
    print(findings.compare_rows(tables["IV"], "dipe", "monodepth2_m", region=region))

# %% [markdown]
# ## Qualitative results on oncoming vehicles (as the paper's Fig. 5)
# The test images with the most pixels of dissimilarly moving objects (label 2).

# %%
show_grid(stage, ["baseline2", "monodepth2_m", "dipe"], "fig5_qualitative_moving.png", prefer_label=2)
