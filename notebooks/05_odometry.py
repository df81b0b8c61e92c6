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
# # Stage 5 — ego-motion (Table V)
#
# DiPE's pose network with 2, 3 and 5 input frames, trained on the odometry sequences 00-08 and
# evaluated on 09 and 10: absolute trajectory error of 5-frame snippets (first frame aligned, one
# scale per snippet), mean ± std over snippets, in metres.

# %% tags=["parameters"]
profile = "smoke"      # smoke | mini | paper
results_dir = None     # None: a temporary folder (smoke runs write nothing into the repo)

# %%
import matplotlib

matplotlib.use("Agg")
from IPython.display import Image, Markdown, display

from dipe.report import findings
from dipe.report.curves import curves_figure, figure_png
from dipe.report.stage import open_stage

stage = open_stage(profile, results_dir)
print(f"profile {stage.profile}: metrics from {stage.metrics_root}, writing to {stage.results}")


def show_curves(table_ids, metric="val/abs_rel"):
    variants, undefined = stage.table_variants(table_ids)
    if undefined:
        print("not in params.yaml (rows show —):", ", ".join(undefined))
    fig, absent = curves_figure(stage.runs(variants), metric)
    if fig is not None:
        display(Image(data=figure_png(fig)))
    if absent:
        print("no curve yet (not trained under this profile):", ", ".join(absent))


def show_tables(ids):
    tables = stage.tables(ids)
    for table in tables:
        display(Markdown(stage.markdown(table)))
    return {t.id: t for t in tables}


def show_grid(variants, filename, **kwargs):
    path = stage.qualitative(variants, filename, **kwargs)
    if path is None:
        print(f"{filename} not drawn: a variant of {variants} has no checkpoint yet")
    else:
        display(Image(filename=str(path)))

# %% [markdown]
# ## Validation curves
# The odometry split has no depth ground truth: the trainer validates on the mean objective.

# %%
show_curves(["V"], metric="val/loss")

# %% [markdown]
# ## Table V

# %%
tables = show_tables(["V"])

# %% [markdown]
# ## What the numbers show

# %%
for sequence in ["09", "10"]:
    key = f"{sequence}/ate_mean"
    print(findings.compare_rows(tables["V"], "odom_dipe_5", "odom_dipe_3", key))
    print(findings.compare_rows(tables["V"], "odom_dipe_3", "odom_dipe_2", key))
