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
# # Stage 6 — Cityscapes (Table VI)
#
# Trained and tested on Cityscapes (frames 0, -2, +2; the bottom quarter with the ego hood
# cropped). Objects are the Cityscapes object classes (the labelIds the evaluation records, in
# the table's notes); background is every other pixel with ground truth.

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

# %%
show_curves(["VI"])

# %% [markdown]
# ## Table VI

# %%
tables = show_tables(["VI"])

# %% [markdown]
# ## What the numbers show

# %%
for region in ["background", "objects"]:
    print(findings.compare_rows(tables["VI"], "cs_dipe", "cs_baseline2", region=region))
    print(findings.compare_rows(tables["VI"], "cs_dipe", "cs_dipe_no_outlier", region=region))
    print(findings.compare_rows(tables["VI"], "cs_dipe", "cs_monodepth2", region=region))

# %% [markdown]
# ## Qualitative results (as the paper's Fig. 7)

# %%
show_grid(["cs_baseline2", "cs_monodepth2", "cs_dipe"], "fig7_qualitative_cityscapes.png",
          protocol="cityscapes")
