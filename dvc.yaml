# The dipe pipeline. Every stage runs a notebook through papermill with parameters from
# params.yaml (the active `profile`); the executed notebook is kept in results/notebooks/.
# `./run.sh repro` runs it; `dvc exp run -S profile=paper` runs the paper profile.
stages:
  data_prep:
    cmd: >-
      mkdir -p results/notebooks &&
      papermill --no-progress-bar -k python3 notebooks/01_data_prep.ipynb
      results/notebooks/01_data_prep.ipynb -p profile ${profile} -p results_dir ${paths.results}
    deps:
      - notebooks/01_data_prep.ipynb
      - dipe/synthetic
      - dipe/data
      - dipe/config
    params:
      - profile
      - profiles.${profile}.data
      - profiles.${profile}.synthetic
    outs:
      - data/prepared/${profile}.json:  # not in git: a fresh clone's `dvc repro` prepares the data
          cache: false
      - results/notebooks/01_data_prep.ipynb:
          cache: false
      - results/figures/data_contact_sheet.png:
          cache: false
    metrics:
      - results/metrics/data/${profile}.json:
          cache: false
