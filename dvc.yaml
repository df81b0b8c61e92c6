# The dipe pipeline. Every stage runs a notebook through papermill with parameters from
# params.yaml (the active `profile`); the executed notebook is kept in results/notebooks/.
# `./run.sh repro` runs it; `dvc exp run -S profile=paper` runs the paper profile.
stages:
  data_prep:
    cmd: >-
      mkdir -p results/notebooks &&
      papermill --no-progress-bar -k python3 notebooks/01_data_prep.ipynb
      results/notebooks/01_data_prep.ipynb -p profile ${profile} -p results_dir ${paths.results}
      && python -m dipe.report.scrub results/notebooks/01_data_prep.ipynb
    deps:
      - notebooks/01_data_prep.ipynb
      - dipe/report/scrub.py
      - dipe/report/notebook.py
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
      - results/metrics/data/${profile}.json:  # split sizes and motion patterns: detail, no metric
          cache: false

  # The shared start of every mini/smoke training (the paper profile's ImageNet stand-in): the
  # ResNet18 encoder trained on semantic segmentation of the training split (no depth, pose,
  # photometric loss, masks or multi-scale scheme: neutral to what the tables compare). Under a
  # profile whose train.weights does not name its file (paper: imagenet) it only says so.
  pretrain:
    cmd: python -m dipe pretrain
    deps:
      - data/prepared/${profile}.json
      - dipe/pretrain
      - dipe/optim.py  # its optimiser (Adam, fused)
      - dipe/nets
      - dipe/data
      - dipe/config
    params:
      - profile
      - profiles.${profile}.pretrain
      - profiles.${profile}.train
      - profiles.${profile}.data
    outs:
      - runs/${profile}/pretrain:
          cache: false
          persist: true

  # One training per variant that pipeline.train lists (`train@<variant>`): a new or changed
  # variant retrains only itself. The run folder is not DVC-cached and not in git.
  # --restart-if-changed: DVC reruns a stage when its code, data or parameters changed (the run
  # folder then holds a stale run, which is discarded: the checkpoints carry the code's
  # fingerprint) and after an interruption (the same run: it resumes from its last checkpoint).
  train:
    foreach: ${pipeline.train}
    do:
      cmd: python -m dipe train --variant ${item} --restart-if-changed
      deps: &train_deps
        - data/prepared/${profile}.json
        - runs/${profile}/pretrain
        - dipe/train
        - dipe/optim.py
        - dipe/nets
        - dipe/data
        - dipe/objective.py
        - dipe/masks.py
        - dipe/photometric.py
        - dipe/geometry.py
        - dipe/config
        - dipe/evaluate/eigen.py  # validation follows the evaluator's Eigen rules
        - dipe/evaluate/regions.py  # and its region protocol for the per-pattern curves
        - dipe/evaluate/bias.py
        - dipe/evaluate/bootstrap.py
        - dipe/metrics.py
      params:
        - profile
        - method
        - variants.${item}
        - profiles.${profile}.train
        - profiles.${profile}.data
      outs:
        - runs/${profile}/${item}/checkpoints:
            cache: false
            persist: true
        - runs/${profile}/${item}/snapshots:
            cache: false
            persist: true
        - runs/${profile}/${item}/done.json:
            cache: false
            persist: true
        - runs/${profile}/${item}/dvclive/metrics.json:  # not in git: an out, not a DVC metric
            cache: false
            persist: true
      plots:
        - runs/${profile}/${item}/dvclive/plots/metrics:
            cache: false
            persist: true
            x: step

  # Seeds as a dimension (params.yaml pipeline.seeds): each variant of `variants` at each seed of
  # `seeds`, as the run <variant>_seed<N> (the variant with train.seed N; a seed's runs of two
  # rows share initial weights and data order), trained like its variant and evaluated under the
  # two protocols the seeds' tables read (eigen: Tables I and III; regions: Table IV).
  train_seed:
    matrix:
      variant: ${pipeline.seeds.variants}
      seed: ${pipeline.seeds.seeds}
    cmd: python -m dipe train --variant ${item.variant}_seed${item.seed} --restart-if-changed
    deps: *train_deps
    params:
      - profile
      - method
      - variants.${item.variant}
      - profiles.${profile}.train
      - profiles.${profile}.data
    outs:
      - runs/${profile}/${item.variant}_seed${item.seed}/checkpoints:
          cache: false
          persist: true
      - runs/${profile}/${item.variant}_seed${item.seed}/snapshots:
          cache: false
          persist: true
      - runs/${profile}/${item.variant}_seed${item.seed}/done.json:
          cache: false
          persist: true
      - runs/${profile}/${item.variant}_seed${item.seed}/dvclive/metrics.json:
          cache: false
          persist: true
    plots:
      - runs/${profile}/${item.variant}_seed${item.seed}/dvclive/plots/metrics:
          cache: false
          persist: true
          x: step

  eval_seed:
    matrix:
      variant: ${pipeline.seeds.variants}
      seed: ${pipeline.seeds.seeds}
    cmd: >-
      python -m dipe evaluate --variant ${item.variant}_seed${item.seed} --protocol eigen regions
      --quiet
    deps:
      - runs/${profile}/${item.variant}_seed${item.seed}/checkpoints
      - data/prepared/${profile}.json
      - dipe/evaluate
      - dipe/metrics.py
      - dipe/nets
      - dipe/data
    params:
      - profile
      - method
      - variants.${item.variant}
      - profiles.${profile}.train
      - profiles.${profile}.evaluate
    outs:
      - results/metrics/eigen/${item.variant}_seed${item.seed}.json:
          cache: false
      - results/metrics/regions/${item.variant}_seed${item.seed}.json:
          cache: false
    metrics:
      - results/headline/eigen/${item.variant}_seed${item.seed}.json:
          cache: false
      - results/headline/regions/${item.variant}_seed${item.seed}.json:
          cache: false

  eval_eigen:
    foreach: ${pipeline.evaluate.eigen}
    do:
      cmd: python -m dipe evaluate --variant ${item} --protocol eigen --quiet
      deps:
        - runs/${profile}/${item}/checkpoints
        - data/prepared/${profile}.json
        - dipe/evaluate
        - dipe/metrics.py
        - dipe/nets
        - dipe/data
      params:
        - profile
        - method
        - variants.${item}
        - profiles.${profile}.train
        - profiles.${profile}.evaluate
      outs:
        - results/metrics/eigen/${item}.json:  # every figure (dvc.yaml's metrics: the headline)
            cache: false
      metrics:
        - results/headline/eigen/${item}.json:
            cache: false

  eval_benchmark:
    foreach: ${pipeline.evaluate.benchmark}
    do:
      cmd: python -m dipe evaluate --variant ${item} --protocol benchmark --quiet
      deps:
        - runs/${profile}/${item}/checkpoints
        - data/prepared/${profile}.json
        - dipe/evaluate
        - dipe/metrics.py
        - dipe/nets
        - dipe/data
      params:
        - profile
        - method
        - variants.${item}
        - profiles.${profile}.train
        - profiles.${profile}.evaluate
      outs:
        - results/metrics/benchmark/${item}.json:  # every figure (dvc.yaml's metrics: the headline)
            cache: false
      metrics:
        - results/headline/benchmark/${item}.json:
            cache: false

  eval_regions:
    foreach: ${pipeline.evaluate.regions}
    do:
      cmd: python -m dipe evaluate --variant ${item} --protocol regions --quiet
      deps:
        - runs/${profile}/${item}/checkpoints
        - data/prepared/${profile}.json
        - dipe/evaluate
        - dipe/metrics.py
        - dipe/nets
        - dipe/data
      params:
        - profile
        - method
        - variants.${item}
        - profiles.${profile}.train
        - profiles.${profile}.evaluate
      outs:
        - results/metrics/regions/${item}.json:  # every figure (dvc.yaml's metrics: the headline)
            cache: false
      metrics:
        - results/headline/regions/${item}.json:
            cache: false

  eval_odometry:
    foreach: ${pipeline.evaluate.odometry}
    do:
      cmd: python -m dipe evaluate --variant ${item} --protocol odometry --quiet
      deps:
        - runs/${profile}/${item}/checkpoints
        - data/prepared/${profile}.json
        - dipe/evaluate
        - dipe/metrics.py
        - dipe/nets
        - dipe/data
      params:
        - profile
        - method
        - variants.${item}
        - profiles.${profile}.train
        - profiles.${profile}.evaluate
      outs:
        - results/metrics/odometry/${item}.json:  # every figure (dvc.yaml's metrics: the headline)
            cache: false
      metrics:
        - results/headline/odometry/${item}.json:
            cache: false

  eval_cityscapes:
    foreach: ${pipeline.evaluate.cityscapes}
    do:
      cmd: python -m dipe evaluate --variant ${item} --protocol cityscapes --quiet
      deps:
        - runs/${profile}/${item}/checkpoints
        - data/prepared/${profile}.json
        - dipe/evaluate
        - dipe/metrics.py
        - dipe/nets
        - dipe/data
      params:
        - profile
        - method
        - variants.${item}
        - profiles.${profile}.train
        - profiles.${profile}.evaluate
      outs:
        - results/metrics/cityscapes/${item}.json:  # every figure (dvc.yaml's metrics: the headline)
            cache: false
      metrics:
        - results/headline/cityscapes/${item}.json:
            cache: false

  # The paper's mechanism on the synthetic world's truth (dipe.truth): the photometric optimum of
  # every object, what each mask keeps of each motion pattern at the true depth and ego-motion,
  # the protocols applied to the exact depth (the evaluation floor), Fig. 3 by motion pattern.
  # Under a profile on real data it only says that there is no truth.
  truth:
    cmd: python -m dipe truth --quiet
    deps:
      - data/prepared/${profile}.json
      - runs/${profile}/dipe/snapshots
      - dipe/truth
      - dipe/masks.py
      - dipe/photometric.py
      - dipe/geometry.py
      - dipe/evaluate
      - dipe/metrics.py
      - dipe/data
      - dipe/config
    params:
      - profile
      - method
      - profiles.${profile}.train
      - profiles.${profile}.evaluate
    outs:
      - results/metrics/truth/${profile}.json:  # per pattern and region: detail, no metric
          cache: false

  # The claims scorecard: each claim of the paper, the measurement that tests it, our figures
  # and a verdict by a stated rule (dipe.report.claims), from every metrics file and the
  # committed efficiency benchmark.
  claims:
    cmd: python -m dipe claims
    deps:
      - dipe/report
      - results/metrics
      - results/benchmarks/efficiency.json  # the efficiency claim (python -m benchmarks efficiency)
    params:
      - profile
      - pipeline.seeds
    outs:
      - results/tables/claims.md:
          cache: false
      - results/tables/claims.csv:
          cache: false

  # The notebooks: each reads the metrics of its tables, writes them and its figures.

  train_baselines:
    cmd: >-
      mkdir -p results/notebooks &&
      papermill --no-progress-bar -k python3 notebooks/02_train_baselines.ipynb
      results/notebooks/02_train_baselines.ipynb -p profile ${profile} -p results_dir ${paths.results}
      && python -m dipe.report.scrub results/notebooks/02_train_baselines.ipynb
    deps:
      - notebooks/02_train_baselines.ipynb
      - dipe/report
      - results/tables/claims.csv
      - results/metrics/eigen
      - results/metrics/truth
      - results/metrics/benchmark
      - runs/${profile}/dipe/checkpoints
      - runs/${profile}/baseline2/checkpoints
      - runs/${profile}/monodepth2_m/checkpoints
    params:
      - profile
    outs:
      - results/notebooks/02_train_baselines.ipynb:
          cache: false
      - results/tables/table_1.md:
          cache: false
      - results/tables/table_1.csv:
          cache: false
      - results/tables/table_1.tex:
          cache: false
      - results/tables/table_2.md:
          cache: false
      - results/tables/table_2.csv:
          cache: false
      - results/tables/table_2.tex:
          cache: false
      - results/tables/variants_benchmark.md:
          cache: false
      - results/tables/variants_benchmark.csv:
          cache: false
      - results/figures/fig4_qualitative_eigen.png:
          cache: false

  ablations:
    cmd: >-
      mkdir -p results/notebooks &&
      papermill --no-progress-bar -k python3 notebooks/03_ablations.ipynb
      results/notebooks/03_ablations.ipynb -p profile ${profile} -p results_dir ${paths.results}
      && python -m dipe.report.scrub results/notebooks/03_ablations.ipynb
    deps:
      - notebooks/03_ablations.ipynb
      - dipe/report
      - results/tables/claims.csv
      - results/metrics/eigen
      - runs/${profile}/dipe/snapshots
    params:
      - profile
      - profiles.${profile}.train
      - pipeline.seeds
    outs:
      - results/notebooks/03_ablations.ipynb:
          cache: false
      - results/tables/variants_eigen.md:
          cache: false
      - results/tables/variants_eigen.csv:
          cache: false
      - results/tables/table_3.md:
          cache: false
      - results/tables/table_3.csv:
          cache: false
      - results/tables/table_3.tex:
          cache: false
      - results/tables/table_f_sweep.md:
          cache: false
      - results/tables/table_f_sweep.csv:
          cache: false
      - results/tables/table_f_sweep.tex:
          cache: false
      - results/figures/fig3_error_distribution.png:
          cache: false

  motion_patterns:
    cmd: >-
      mkdir -p results/notebooks &&
      papermill --no-progress-bar -k python3 notebooks/04_motion_patterns.ipynb
      results/notebooks/04_motion_patterns.ipynb -p profile ${profile} -p results_dir ${paths.results}
      && python -m dipe.report.scrub results/notebooks/04_motion_patterns.ipynb
    deps:
      - notebooks/04_motion_patterns.ipynb
      - dipe/report
      - results/metrics/regions
      - results/metrics/truth
      - results/tables/claims.csv
      - runs/${profile}/dipe/checkpoints
      - runs/${profile}/baseline2/checkpoints
      - runs/${profile}/monodepth2_m/checkpoints
    params:
      - profile
    outs:
      - results/notebooks/04_motion_patterns.ipynb:
          cache: false
      - results/tables/table_4.md:
          cache: false
      - results/tables/table_4.csv:
          cache: false
      - results/tables/table_4.tex:
          cache: false
      - results/tables/variants_regions.md:
          cache: false
      - results/tables/variants_regions.csv:
          cache: false
      - results/figures/fig5_qualitative_moving.png:
          cache: false
      - results/figures/mechanism_optimum.png:
          cache: false
      - results/figures/mechanism_kept.png:
          cache: false
      - results/figures/fig3_by_pattern.png:
          cache: false

  odometry:
    cmd: >-
      mkdir -p results/notebooks &&
      papermill --no-progress-bar -k python3 notebooks/05_odometry.ipynb
      results/notebooks/05_odometry.ipynb -p profile ${profile} -p results_dir ${paths.results}
      && python -m dipe.report.scrub results/notebooks/05_odometry.ipynb
    deps:
      - notebooks/05_odometry.ipynb
      - dipe/report
      - results/tables/claims.csv
      - results/metrics/odometry
    params:
      - profile
    outs:
      - results/notebooks/05_odometry.ipynb:
          cache: false
      - results/tables/table_5.md:
          cache: false
      - results/tables/table_5.csv:
          cache: false
      - results/tables/table_5.tex:
          cache: false
      - results/tables/variants_odometry.md:
          cache: false
      - results/tables/variants_odometry.csv:
          cache: false

  cityscapes:
    cmd: >-
      mkdir -p results/notebooks &&
      papermill --no-progress-bar -k python3 notebooks/06_cityscapes.ipynb
      results/notebooks/06_cityscapes.ipynb -p profile ${profile} -p results_dir ${paths.results}
      && python -m dipe.report.scrub results/notebooks/06_cityscapes.ipynb
    deps:
      - notebooks/06_cityscapes.ipynb
      - dipe/report
      - results/tables/claims.csv
      - results/metrics/cityscapes
      - runs/${profile}/cs_dipe/checkpoints
      - runs/${profile}/cs_baseline2/checkpoints
      - runs/${profile}/cs_monodepth2/checkpoints
    params:
      - profile
    outs:
      - results/notebooks/06_cityscapes.ipynb:
          cache: false
      - results/tables/table_6.md:
          cache: false
      - results/tables/table_6.csv:
          cache: false
      - results/tables/table_6.tex:
          cache: false
      - results/tables/variants_cityscapes.md:
          cache: false
      - results/tables/variants_cityscapes.csv:
          cache: false
      - results/figures/fig7_qualitative_cityscapes.png:
          cache: false

  # README.md's generated blocks (`python -m dipe report readme`): the headline figures and the
  # claims, rendered from the tables above (and the study's scorecard, results/study/tables/,
  # which the study's last stage renders into the README in turn), so that a rerun on any machine
  # leaves the README in step with results/ (tests/test_readme.py holds them together). The blocks
  # are the command's only change to README.md, which stays git's file, not a DVC output.
  readme:
    cmd: python -m dipe report readme
    deps:
      - dipe/report/readme.py
      - dipe/report/headline.py
      - results/tables/claims.csv
      - results/tables/table_1.csv
      - results/tables/table_3.csv
      - results/tables/table_4.csv
