# dipe: every knob of the pipeline. Validated by dipe.config (unknown keys and bad values are
# errors that name the key). Print a resolved variant with `python -m dipe config --variant NAME`.

profile: mini  # smoke | mini | study | traffic_3x | traffic_dense | paper

# A profile may start from another: `base: <profile>` takes that profile's sections and deep-merges
# its own over them (as a variant's overrides merge over `method`: mappings key by key, a list
# replaced whole); a base may have a base, a cycle or an unknown name is an error. Variants'
# `train_by_profile` entries apply to the profile they name only, not to profiles based on it;
# dvc.yaml's params list `profiles.${profile}.<section>`, so a stage of a derived profile does not
# rerun when only its base's settings change.
profiles:
  # Tiny synthetic world: the test suite and the notebooks' --nbval smoke runs.
  smoke:
    data:
      root: data/synthetic/smoke
      synthetic: true
      # `dataset: folder` (variant own_folder): the stand-in phone video that
      # `python -m dipe data video-from-world --profile smoke` writes (README, "Your own data")
      folder:
        sequences: [data/own/smoke/standin.mp4]
        intrinsics: data/own/smoke/standin_intrinsics.yaml
        stride: 1
        cache: data/own/smoke/cache
    synthetic:
      seed: 0
      kitti: {width: 256, height: 80, dates: 1, train_drives: 2, val_drives: 1, test_drives: 1,
              frames_per_drive: 12, test_frames_per_drive: 4, benchmark_val_frames: 4}
      odometry: {sequences: 11, frames_per_sequence: 8, width: 256, height: 80}
      cityscapes: {width: 256, height: 128, train_cities: 1, val_cities: 1, test_cities: 1,
                   snippets_per_city: 1}
    train:
      height: 64
      width: 192
      epochs: 2
      steps_per_epoch: 2
      batch_size: 2
      batch_size_full_resolution: 2
      lr_milestones: [1]
      weights: scratch
      val_max_samples: 4
      log_every: 1
    pretrain: {steps: 2, batch_size: 2, val_max_samples: 2, log_every: 1}
    evaluate:
      bootstrap_samples: 50
      benchmark_scale_images: 4

  # The default `dvc repro`: a small synthetic world, every table and figure on a 2-core CPU.
  mini:
    data:
      root: data/synthetic/mini
      synthetic: true
    synthetic:
      # KITTI's traffic: every motion pattern's share of the pixels of the training, validation
      # and test splits within 1.5x of KITTI's (the authors' labels; results/metrics/data/mini.json,
      # notebook 01), the vehicles mostly parked, as in KITTI. The shares of a split are a sum over
      # few rare events (an oncoming bus passing fills a third of the frame), so they spread from
      # world to world: of world seeds 0-5, seeds 2, 3 and 4 hold every training and validation
      # share within 1.5x, seed 4 the test's too (experiments/traffic_calibration.py, a quarter of
      # the resolution; experiments/README.md). The world is seed 4.
      seed: 4
      # many short drives (10 frames, 1 s): the shares average over many independent drives;
      # 1,200 training, 720 validation samples; 420 test frames (KITTI's Eigen split: 697)
      kitti: {width: 416, height: 128, dates: 2, train_drives: 200, val_drives: 120, test_drives: 140,
              frames_per_drive: 10, test_frames_per_drive: 3, benchmark_val_frames: 60,
              pattern_guarantee: []}
      odometry: {sequences: 11, frames_per_sequence: 60, width: 416, height: 128}
      cityscapes: {width: 384, height: 192, train_cities: 2, val_cities: 1, test_cities: 2,
                   snippets_per_city: 5}
      # per 100 m of road in view (dipe.config.AgentsConfig): vehicles ahead at 20-50 m, oncoming
      # and crossing vehicles rare, parked vehicles as common as in the dense world
      agents: {similar: 1.3, similar_gap: [20.0, 50.0], oncoming: 0.24, crossing: 0.095, slow: 0.5,
               jam_probability: 0.075, pedestrians: 5.3, cyclists: 0.6, parked: 8.0}
    train:
      height: 64
      width: 192
      # 144 steps of batch 4 per variant, validated every 24 (6 epochs x 24 steps): the same 576
      # samples as 72 steps of batch 8, in 1.13x the pipeline's training time (with the fused
      # Adam); DiPE's seeds end at 0.295 / 0.301 / 0.290 on validation (72 of 8: 0.322 / 0.363 /
      # 0.296), Eigen test mean 0.298 against 0.314 (probes r_b4x144_*; experiments/README.md;
      # docs/mini.md)
      epochs: 6
      steps_per_epoch: 24
      batch_size: 4
      batch_size_full_resolution: 4
      # the last 48 steps at lr x 0.2: the curve settles (no swing after the drop)
      lr_milestones: [4]
      # 72 steps need a larger rate than the paper's 1e-4 (with 1e-4 DiPE's validation abs rel
      # moved 0.495 -> 0.485, the depth-supervised row stalled near 0.45); 1e-3 and 3e-4 swung on
      # one seed in three (3e-4, 3 epochs x 24 steps: 0.33 / 0.60 / 0.29); 2e-4 is the rate whose
      # seeds agreed (0.308 / 0.308 / 0.298 there; experiments/README.md; docs/mini.md)
      learning_rate: 2.0e-4
      # one thread per training and per evaluation, so that `./run.sh repro` runs two at once on
      # 2 cores (1.3x the throughput of one training on both) with the numbers `dvc repro` gives
      cpu_threads: 1
      # the shared start: the encoder pretrained on the training split's semantic labels by the
      # `pretrain` stage (python -m dipe pretrain), mini's stand-in for the paper's ImageNet
      weights: runs/mini/pretrain/encoder.pt
      # the outlier mask switches on after the first epoch (24 steps; the paper and the `paper`
      # profile: from step 0). From a random decoder the band can keep a run at its start: DiPE
      # seed 1 stayed at validation abs rel 0.49 for 96 steps and failed (0.49 -> 0.58) on both
      # kernel settings; with the first 24 or 48 steps unmasked it learned (0.21), as did every seed
      # tried (experiments/fragile_rows.py; experiments/README.md). The study's DiPE row too
      # (variants.dipe); the paper and the `paper` profile mask from step 0
      outlier_warmup_steps: 24
      # validate on 40 of the 152 validation samples, evenly spread (val_fraction 0.1 gave 15)
      val_fraction: 1.0
      val_max_samples: 40
    pretrain:
      steps: 150
      batch_size: 8
      learning_rate: 1.0e-3
      # skip: 1x1 class scores from the encoder's features, only encoder.pt is written; decoder
      # (with train.decoder_weights: runs/mini/pretrain/decoder.pt) also starts every depth
      # decoder, and failed 2 of 3 DiPE seeds (probes r_decpt_*; experiments/README.md; docs/mini.md)
      head: skip
    evaluate:
      bootstrap_samples: 1000
      benchmark_scale_images: 60

  # The study (study/dvc.yaml, `./run.sh repro --study`): mini's world and shared start, each
  # run 24x as long (3,456 steps of batch 4, validated every 144 on 240 validation samples, the rate
  # x0.2 after step 2,448), where the default run's 144 steps leave the moving vehicles unlearned:
  # on this world 2,304 steps (the rate dropped after 1,584) left even the depth-supervised row's
  # dissimilarly moving vehicles 13 % too far on validation (experiments/horizon.py; docs/study.md)
  study:
    base: mini
    # outlier_warmup_steps acts on the rows with the outlier mask only: DiPE's own entry
    # (variants.dipe) sets 24 there, the other rows' runs stand as trained
    train: {epochs: 24, steps_per_epoch: 144, lr_milestones: [17], val_max_samples: 240,
            outlier_warmup_steps: 0}

  # The dose-response worlds (study.worlds): mini's drives, shared start and the study's length,
  # more of the traffic moving. traffic_dense is the earlier default world's traffic (dissimilarly
  # moving vehicles about 8x KITTI's share of the pixels, similarly moving 3x); traffic_3x lies in
  # between (dissimilarly moving about 3x). `python -m dipe train --profile traffic_dense` trains
  # there at the study's length.
  traffic_3x:
    base: study
    data: {root: data/synthetic/traffic_3x}
    synthetic:
      agents: {similar: 1.4, similar_gap: [14.0, 45.0], oncoming: 0.69, crossing: 0.31, slow: 0.71,
               jam_probability: 0.12, pedestrians: 4.6, cyclists: 0.77, parked: 8.0}
  traffic_dense:
    base: study
    data: {root: data/synthetic/traffic_dense}
    synthetic:
      agents: {similar: 1.5, similar_gap: [9.0, 40.0], oncoming: 2.0, crossing: 1.0, slow: 1.0,
               jam_probability: 0.2, pedestrians: 4.0, cyclists: 1.0, parked: 8.0}

  # The paper's settings on the real datasets (a GPU). Point data.root (or each dataset) at them.
  paper:
    data:
      root: data/real
      synthetic: false
      image_ext: .jpg
      num_workers: 8
      stereo_train_split: eigen_full  # Monodepth2-S trains on Eigen-full, as Monodepth2 did
    train:
      height: 192
      width: 640
      epochs: 20
      batch_size: 16
      batch_size_full_resolution: 12
      cityscapes_height: 192
      cityscapes_width: 512
      learning_rate: 1.0e-4
      lr_milestones: [15, 18]
      lr_gamma: 0.2
      weights: imagenet
    pretrain: {}  # nothing to pretrain: train.weights is imagenet (the stage says so)
    evaluate:
      bootstrap_samples: 1000
      benchmark_scale_images: 1000

# The base method: DiPE (Baseline II + weighted multi-scale + outlier masking), paper Sec. III.
method:
  multiscale: weighted      # standard | full_resolution | weighted
  scale_factor: 0.25        # f, w_r = f^r
  masks: [principled, auto, min_reprojection, outlier]
  # per_source: the authors' normalisation, each source map over the whole batch, sources summed
  #   (sum_s sum_{b,p} M_s P_s / (sum_{b,p} M_s + 1e-7); plain means with no mask).
  # per_sample_pooled: one count over all source maps of a sample, then the batch mean.
  # identity_automask rows always use Monodepth2's mean of the per-pixel minimum.
  photometric_normalisation: per_source
  outlier_lower: 1.0        # l
  outlier_upper: 0.5        # u
  frames: [0, -1, 1]
  pose_input: pairs         # pairs | all
  supervision: mono         # mono | stereo | depth
  dataset: kitti_eigen_zhou # kitti_eigen_zhou | kitti_benchmark | kitti_odometry | cityscapes
  intrinsics: calibrated    # calibrated | averaged | nominal (Cityscapes: the fixed nominal K, every cs_* variant)
  encoder_layers: 18
  alpha: 0.85
  photometric_weight: 1.0   # eta
  smoothness_weight: 0.001  # lambda
  smoothness_scale_factor: 0.5  # e
  num_scales: 4
  min_depth: 0.1
  max_depth: 100.0
  label: DiPE

# Each variant is a small set of overrides of `method` (and, under `train:`, of the profile's
# training settings). Adding an ablation = adding an entry here.
variants:
  # Table III (a): Baseline I and its ablations
  baseline1:            {multiscale: standard, masks: [], label: Baseline I}
  baseline1_outlier:    {multiscale: standard, masks: [outlier], label: "Baseline I + Ol. m. (w/o Wt. m.s.)"}
  baseline1_weighted:   {multiscale: weighted, masks: [], label: "Baseline I + Wt. m.s. (w/o Ol. m.)"}
  baseline1_dipe:       {multiscale: weighted, masks: [outlier], label: "Baseline I + Wt. m.s. + Ol. m."}
  # Table III (b): Baseline II and its ablations
  baseline2:            {multiscale: standard, masks: [principled, auto, min_reprojection], label: Baseline II}
  baseline2_fullres:    {multiscale: full_resolution, masks: [principled, auto, min_reprojection], label: "+ F.r. m.s."}
  baseline2_fullres_outlier: {multiscale: full_resolution, label: "+ F.r. m.s. + Ol. m."}
  baseline2_outlier:    {multiscale: standard, label: "DiPE w/o Wt. m.s."}
  baseline2_weighted:   {masks: [principled, auto, min_reprojection], label: "DiPE w/o Ol. m."}
  # the study and its worlds: the outlier mask from step 24, as in mini (from step 0 the study's
  # seed 1 went from validation abs rel 0.51 to 1.32 in its first epoch and never recovered; with
  # the 24 steps unmasked it reached 0.23; docs/study.md). The study's one row with the outlier mask
  dipe:                 {label: DiPE, train_by_profile: {study: {outlier_warmup_steps: 24},
                         traffic_3x: {outlier_warmup_steps: 24}, traffic_dense: {outlier_warmup_steps: 24}}}
  # the masking ceiling (the study): DiPE whose loss leaves out the truth's moving pixels and
  # the pixels hidden in a source view instead of the outlier band; synthetic world only
  dipe_oracle_mask:     {masks: [principled, auto, min_reprojection, oracle], label: "DiPE, oracle mask"}
  # the f-sweep (f = 0.25 is `dipe`; f = 1.0, w_r = 1, is the standard scheme: baseline2_outlier)
  dipe_f0500:           {scale_factor: 0.5, label: "DiPE, f = 0.5"}
  dipe_f0125:           {scale_factor: 0.125, label: "DiPE, f = 0.125"}
  # reference rows of Tables I and IV (our re-implementations, named honestly)
  # Monodepth2 rows train with Monodepth2's schedule: lr x0.1 after epoch 15 of 20 (0.75 of the
  # profile's epochs)
  monodepth2_m:         {multiscale: full_resolution, masks: [identity_automask, min_reprojection],
                         intrinsics: averaged, label: "Monodepth2-M (our re-implementation)",
                         train: {lr_milestone_fractions: [0.75], lr_gamma: 0.1}}
  # mini: trained from scratch, its untrained depth (about 0.2 of its units, 1.1 m, everywhere) is
  # 10x too near for the fixed stereo baseline: the warp then matches worse than no warp, the
  # identity automask drops most pixels, and the run fails or not by luck (4 of 5 seeds failed on
  # the machine's own kernels). Started at depth 1.85 (10 m at the stereo factor 5.4), every seed
  # learned under both kernel settings (experiments/fragile_rows.py; experiments/README.md); lr 1e-3
  monodepth2_s:         {supervision: stereo, multiscale: full_resolution,
                         masks: [identity_automask, min_reprojection], frames: [0],
                         intrinsics: averaged, label: "Monodepth2-S (our re-implementation)",
                         train: {lr_milestone_fractions: [0.75], lr_gamma: 0.1},
                         train_by_profile: {mini: {learning_rate: 1.0e-3, initial_depth: 1.85}}}
  dorn:                 {supervision: depth, masks: [], frames: [0], label: "DORN-style ordinal regression (our re-implementation)"}
  # Table II: the KITTI depth benchmark split
  benchmark_dipe:       {dataset: kitti_benchmark, label: DiPE}
  benchmark_monodepth2: {dataset: kitti_benchmark, multiscale: full_resolution,
                         masks: [identity_automask, min_reprojection], intrinsics: averaged,
                         label: "Monodepth2 (our re-implementation)", train: {lr_milestone_fractions: [0.75], lr_gamma: 0.1}}
  # Table V: odometry, pose input of 2, 3 and 5 frames (5 frames drops minimum reprojection)
  odom_dipe_2:          {dataset: kitti_odometry, pose_input: pairs, frames: [0, -1, 1], label: "DiPE (2 frames)"}
  odom_dipe_3:          {dataset: kitti_odometry, pose_input: all, frames: [0, -1, 1], label: "DiPE (3 frames)"}
  odom_dipe_5:          {dataset: kitti_odometry, pose_input: all, frames: [0, -2, -1, 1, 2],
                         masks: [principled, auto, outlier], label: "DiPE (5 frames)"}
  # Table VI: Cityscapes, frames {0, -2, +2}
  cs_monodepth2:        {dataset: cityscapes, frames: [0, -2, 2], multiscale: full_resolution,
                         masks: [identity_automask, min_reprojection], intrinsics: nominal,
                         label: "Monodepth2 (our re-implementation)", train: {lr_milestone_fractions: [0.75], lr_gamma: 0.1}}
  cs_baseline2:         {dataset: cityscapes, frames: [0, -2, 2], intrinsics: nominal, multiscale: standard,
                         masks: [principled, auto, min_reprojection], label: Baseline II}
  cs_dipe_no_weighted:  {dataset: cityscapes, frames: [0, -2, 2], intrinsics: nominal, multiscale: standard,
                         label: "DiPE w/o weighted multi-scale"}
  cs_dipe_no_outlier:   {dataset: cityscapes, frames: [0, -2, 2], intrinsics: nominal,
                         masks: [principled, auto, min_reprojection], label: "DiPE w/o outlier masking"}
  cs_dipe:              {dataset: cityscapes, frames: [0, -2, 2], intrinsics: nominal, label: DiPE}
  # Your own camera: a folder of frames or a video (profiles.<p>.data.folder; README, "Your own data")
  own_folder:           {dataset: folder, label: "DiPE on your own frames"}

paths:
  runs: runs
  results: results

# The study (study/dvc.yaml; profile `study`): the ablation and the method of `paired`, each at
# every seed of `seeds` as the run <variant>_seed<N> (a seed's two runs share initial weights and
# data order: their differences are paired), and the `single` rows at seed 0. Its results go to
# results/study/ (notebooks/07_study.py).
study:
  paired: [baseline2_weighted, dipe]
  seeds: [0, 1, 2, 3, 4]
  single: [dipe_oracle_mask, monodepth2_m, dorn]
  # the dose-response: the paired contrast on worlds where more of the traffic moves (profiles
  # based on `study`, each with its own world), at these seeds; their runs <variant>_seed<N> go
  # to runs/<profile>/, their results to results/study/worlds/<profile>/
  worlds: {profiles: [traffic_3x, traffic_dense], seeds: [0, 1, 2]}

# What `dvc repro` runs. Every variant above is trained by its own stage `train@<variant>`; each
# evaluation protocol has one stage per variant listed here (`eval_<protocol>@<variant>`), whose
# results/metrics/<protocol>/<variant>.json the tables read (dipe/report/paper_numbers.yaml maps
# the paper's rows to variants). A new ablation: a variant above + its name in a list here.
pipeline:
  # the variants `dvc repro` trains (train@<variant>); every evaluated one must be here
  train: [dipe, dorn, monodepth2_s, monodepth2_m,
          baseline1, baseline1_outlier, baseline1_weighted, baseline1_dipe,
          baseline2, baseline2_fullres, baseline2_fullres_outlier,
          baseline2_outlier, baseline2_weighted,
          dipe_f0500, dipe_f0125, benchmark_dipe, benchmark_monodepth2, odom_dipe_2, odom_dipe_3, odom_dipe_5,
          cs_dipe, cs_monodepth2, cs_baseline2, cs_dipe_no_weighted, cs_dipe_no_outlier]
  evaluate:
    eigen: [dipe, dorn, monodepth2_s, monodepth2_m,
            baseline1, baseline1_outlier, baseline1_weighted, baseline1_dipe,
            baseline2, baseline2_fullres, baseline2_fullres_outlier,
            baseline2_outlier, baseline2_weighted,
            dipe_f0500, dipe_f0125]
    benchmark: [benchmark_dipe, benchmark_monodepth2]
    regions: [dipe, dorn, monodepth2_s, monodepth2_m, baseline2_weighted]
    odometry: [odom_dipe_2, odom_dipe_3, odom_dipe_5]
    cityscapes: [cs_dipe, cs_monodepth2, cs_baseline2, cs_dipe_no_weighted, cs_dipe_no_outlier]
  # Seeds as a dimension: each variant of `variants` also trained at each seed of `seeds`, as the
  # run <variant>_seed<N> (the variant with train.seed N; stages train_seed@<variant>-<N> and
  # eval_seed@<variant>-<N>, evaluated under eigen and regions, where the variant must be listed
  # too); the tables show mean ± std over a variant's seeds beside its row. E.g.
  #   seeds: {variants: [dipe, baseline2_weighted], seeds: [1, 2]}
  # The default run trains each row once: the contrast the seeds decide, DiPE against DiPE w/o
  # Ol. m., is the study's (five paired seeds at four times this length), which also measures
  # the seed noise.
  seeds: {variants: [], seeds: [1, 2]}
