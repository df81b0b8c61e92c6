# The study: DiPE against DiPE w/o outlier masking at 24x the default length, five seeds each,
# paired by seed, with the oracle mask and two references (params.yaml: `study`, profile
# `study`). Its own pipeline, apart from the default one: `./run.sh repro --study` (or
# `dvc repro study/dvc.yaml`) trains what is missing, resuming any run that was interrupted, and
# writes results/study/. Commands run at the repository root (wdir: ..).
vars:
  - ../params.yaml

stages:
  # One training per run <variant>_seed<N>: study.paired x study.seeds, and study.single at seed 0
  study_train:
    matrix:
      variant: ${study.paired}
      seed: ${study.seeds}
    wdir: ..
    cmd: python -m dipe train --profile study --variant ${item.variant}_seed${item.seed} --restart-if-changed
    deps: &train_deps
      - data/prepared/mini.json
      - runs/mini/pretrain
      - dipe/train
      - dipe/optim.py
      - dipe/nets
      - dipe/data
      - dipe/objective.py
      - dipe/masks.py
      - dipe/photometric.py
      - dipe/geometry.py
      - dipe/config
      - dipe/evaluate/eigen.py
      - dipe/evaluate/regions.py  # validation's per-pattern curves
      - dipe/evaluate/bias.py
      - dipe/evaluate/bootstrap.py
      - dipe/metrics.py
    params: &train_params
      - method
      - variants.${item.variant}
      - profiles.mini
      - profiles.study
    outs:
      - runs/study/${item.variant}_seed${item.seed}/checkpoints: {cache: false, persist: true}
      - runs/study/${item.variant}_seed${item.seed}/done.json: {cache: false, persist: true}
      - runs/study/${item.variant}_seed${item.seed}/dvclive: {cache: false, persist: true}

  study_train_single:
    foreach: ${study.single}
    do:
      wdir: ..
      cmd: python -m dipe train --profile study --variant ${item}_seed0 --restart-if-changed
      deps: *train_deps
      params:
        - method
        - variants.${item}
        - profiles.mini
        - profiles.study
      outs:
        - runs/study/${item}_seed0/checkpoints: {cache: false, persist: true}
        - runs/study/${item}_seed0/done.json: {cache: false, persist: true}
        - runs/study/${item}_seed0/dvclive: {cache: false, persist: true}

  # The Eigen and the motion-pattern evaluations of each run, into results/study/metrics/
  study_eval:
    matrix:
      variant: ${study.paired}
      seed: ${study.seeds}
    wdir: ..
    cmd: >-
      python -m dipe evaluate --profile study --variant ${item.variant}_seed${item.seed}
      --protocol eigen regions --quiet --set paths.results=results/study
    deps:
      - runs/study/${item.variant}_seed${item.seed}/checkpoints
      - data/prepared/mini.json
      - dipe/evaluate
      - dipe/metrics.py
      - dipe/nets
      - dipe/data
    params:
      - method
      - variants.${item.variant}
      - profiles.mini
      - profiles.study
    outs:
      - results/study/metrics/eigen/${item.variant}_seed${item.seed}.json: {cache: false}
      - results/study/metrics/regions/${item.variant}_seed${item.seed}.json: {cache: false}
      - results/study/headline/eigen/${item.variant}_seed${item.seed}.json: {cache: false}
      - results/study/headline/regions/${item.variant}_seed${item.seed}.json: {cache: false}

  study_eval_single:
    foreach: ${study.single}
    do:
      wdir: ..
      cmd: >-
        python -m dipe evaluate --profile study --variant ${item}_seed0
        --protocol eigen regions --quiet --set paths.results=results/study
      deps:
        - runs/study/${item}_seed0/checkpoints
        - data/prepared/mini.json
        - dipe/evaluate
        - dipe/metrics.py
        - dipe/nets
        - dipe/data
      params:
        - method
        - variants.${item}
        - profiles.mini
        - profiles.study
      outs:
        - results/study/metrics/eigen/${item}_seed0.json: {cache: false}
        - results/study/metrics/regions/${item}_seed0.json: {cache: false}
        - results/study/headline/eigen/${item}_seed0.json: {cache: false}
        - results/study/headline/regions/${item}_seed0.json: {cache: false}

  # The dose-response (study.worlds): each world profile's own world (notebook 01 under that
  # profile: the world, its traffic statistics), then the paired contrast at study.worlds.seeds on
  # it, from mini's shared start, evaluated into results/study/worlds/<profile>/
  study_world_data:
    foreach: ${study.worlds.profiles}
    do:
      wdir: ..
      cmd: >-
        mkdir -p results/notebooks &&
        papermill --no-progress-bar -k python3 notebooks/01_data_prep.ipynb
        results/notebooks/01_data_prep_${item}.ipynb -p profile ${item}
        -p results_dir results/study/worlds/${item}
        && python -m dipe.report.scrub results/notebooks/01_data_prep_${item}.ipynb
      deps:
        - notebooks/01_data_prep.ipynb
        - dipe/report/scrub.py
        - dipe/report/notebook.py
        - dipe/report/traffic.py
        - dipe/evaluate/traffic.py
        - dipe/evaluate/kitti_traffic.yaml
        - dipe/synthetic
        - dipe/data
        - dipe/config
      params:
        - profiles.mini.data
        - profiles.mini.synthetic
        - profiles.${item}.data
        - profiles.${item}.synthetic
      outs:
        - data/prepared/${item}.json: {cache: false}
        - results/notebooks/01_data_prep_${item}.ipynb: {cache: false}
        - results/study/worlds/${item}/figures: {cache: false}
        - results/study/worlds/${item}/metrics/data/${item}.json: {cache: false}

  study_train_world:
    matrix:
      world: ${study.worlds.profiles}
      variant: ${study.paired}
      seed: ${study.worlds.seeds}
    wdir: ..
    cmd: python -m dipe train --profile ${item.world} --variant ${item.variant}_seed${item.seed} --restart-if-changed
    deps:
      - data/prepared/${item.world}.json
      - runs/mini/pretrain
      - dipe/train
      - dipe/optim.py
      - dipe/nets
      - dipe/data
      - dipe/objective.py
      - dipe/masks.py
      - dipe/photometric.py
      - dipe/geometry.py
      - dipe/config
      - dipe/evaluate/eigen.py
      - dipe/evaluate/regions.py
      - dipe/evaluate/bias.py
      - dipe/evaluate/bootstrap.py
      - dipe/metrics.py
    params:
      - method
      - variants.${item.variant}
      - profiles.mini
      - profiles.study
      - profiles.${item.world}
    outs:
      - runs/${item.world}/${item.variant}_seed${item.seed}/checkpoints: {cache: false, persist: true}
      - runs/${item.world}/${item.variant}_seed${item.seed}/done.json: {cache: false, persist: true}
      - runs/${item.world}/${item.variant}_seed${item.seed}/dvclive: {cache: false, persist: true}

  study_eval_world:
    matrix:
      world: ${study.worlds.profiles}
      variant: ${study.paired}
      seed: ${study.worlds.seeds}
    wdir: ..
    cmd: >-
      python -m dipe evaluate --profile ${item.world} --variant ${item.variant}_seed${item.seed}
      --protocol eigen regions --quiet --set paths.results=results/study/worlds/${item.world}
    deps:
      - runs/${item.world}/${item.variant}_seed${item.seed}/checkpoints
      - data/prepared/${item.world}.json
      - dipe/evaluate
      - dipe/metrics.py
      - dipe/nets
      - dipe/data
    params:
      - method
      - variants.${item.variant}
      - profiles.mini
      - profiles.study
      - profiles.${item.world}
    outs:
      - results/study/worlds/${item.world}/metrics/eigen/${item.variant}_seed${item.seed}.json: {cache: false}
      - results/study/worlds/${item.world}/metrics/regions/${item.variant}_seed${item.seed}.json: {cache: false}
      - results/study/worlds/${item.world}/headline/eigen/${item.variant}_seed${item.seed}.json: {cache: false}
      - results/study/worlds/${item.world}/headline/regions/${item.variant}_seed${item.seed}.json: {cache: false}

  # The study's Table IV, the paired differences DiPE - ablation per seed and their verdicts, the
  # dose-response; then README.md's generated blocks (its claims block reads the study's scorecard)
  study_report:
    wdir: ..
    cmd: >-
      mkdir -p results/notebooks &&
      papermill --no-progress-bar -k python3 notebooks/07_study.ipynb
      results/notebooks/07_study.ipynb -p results_dir results/study
      && python -m dipe.report.scrub results/notebooks/07_study.ipynb
      && python -m dipe report readme
    deps:
      - notebooks/07_study.ipynb
      - dipe/report
      - results/study/metrics/eigen
      - results/study/metrics/regions
      - results/study/worlds  # the dose-response worlds' traffic and evaluations
      - results/metrics/data/mini.json  # mini's traffic (the default pipeline's data_prep)
      # the training check also reads runs/study/<run>/done.json, written by each training with the
      # checkpoints the evaluations above depend on (so a change to it reruns this stage through them)
    params:
      - study
    outs:  # paired.json, the compact figures, is no DVC metric: until the study has run it is
           # missing, and `dvc metrics show` would say it failed to load
      - results/notebooks/07_study.ipynb: {cache: false}
      - results/study/tables: {cache: false}
      - results/study/figures: {cache: false}
      - results/study/metrics/paired.json: {cache: false}
