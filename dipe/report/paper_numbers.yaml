# The numbers the paper reports, as data: Tables I-VI of
# paper/dipe-sensors-journal.tex (Jiang, Ding, Sun, Huang: "Unsupervised Monocular Depth
# Perception: Focusing on Moving Objects", IEEE Sensors Journal), transcribed exactly, every row,
# other methods' rows included. Loaded by dipe.report.paper; checked against the .tex by
# tests/test_report_paper.py.
#
# Per table: `label` (the \label in the .tex), `caption`, `protocol` (the folder under
# results/metrics/ whose JSON files reproduce it), `metrics` (the value columns in the table's
# order), `rows`. Per row: `label` (as printed, LaTeX removed), `values` (metric -> value), the
# table's extra columns where it has them (`train`, `resolution`, `frames`, the Table III
# check-marks), `group` (the block of the table), and `variant` (the params.yaml variant that
# reproduces the row; absent where we reproduce nothing). Tables IV and VI have `regions`, each
# with its `pixels_k` (pixel amount in thousands, as printed "11379k") and `percent`. Table V's
# values are per `sequences` ("09", "10"): ate_mean and ate_std in metres.
#
# Metric names: abs_rel, sq_rel, rmse, rmse_log, a1 (delta < 1.25), a2 (1.25^2), a3 (1.25^3);
# Table II (KITTI devkit, x100 where the devkit scales): silog, sq_rel (sqErrorRel),
# abs_rel (absErrorRel), irmse (the .tex header says "iRMSE log"; the devkit metric is iRMSE).

source: paper/dipe-sensors-journal.tex

tables:
  I:
    label: tab:kitti_eigen
    caption: "Quantitative Results. All methods are trained and evaluated on the Eigen split of the KITTI dataset."
    protocol: eigen
    metrics: [abs_rel, sq_rel, rmse, rmse_log, a1, a2, a3]
    decimals: 3
    columns: [train, resolution]
    legend: "D -- depth supervision; S -- unsupervised stereo supervision; M -- unsupervised monocular supervision; † -- newer results from the respective implementations."
    rows:
      - {group: depth, label: "Eigen et al.", train: D, resolution: 576x271,
         values: {abs_rel: 0.203, sq_rel: 1.548, rmse: 6.307, rmse_log: 0.282, a1: 0.702, a2: 0.890, a3: 0.890}}
      - {group: depth, label: "Liu et al.", train: D, resolution: 640x192,
         values: {abs_rel: 0.201, sq_rel: 1.584, rmse: 6.471, rmse_log: 0.273, a1: 0.680, a2: 0.898, a3: 0.967}}
      - {group: depth, label: "Kuznietsov et al.", train: DS, resolution: 621x187,
         values: {abs_rel: 0.113, sq_rel: 0.741, rmse: 4.621, rmse_log: 0.189, a1: 0.862, a2: 0.960, a3: 0.986}}
      - {group: depth, label: "DORN", train: D, resolution: 1241x385, variant: dorn,
         values: {abs_rel: 0.072, sq_rel: 0.307, rmse: 2.727, rmse_log: 0.120, a1: 0.932, a2: 0.984, a3: 0.994}}
      - {group: stereo, label: "Garg et al.", train: S, resolution: 620x187,
         values: {abs_rel: 0.152, sq_rel: 1.226, rmse: 5.849, rmse_log: 0.246, a1: 0.784, a2: 0.921, a3: 0.967}}
      - {group: stereo, label: "Monodepth R50", train: S, resolution: 512x256, dagger: true,
         values: {abs_rel: 0.133, sq_rel: 1.142, rmse: 5.533, rmse_log: 0.230, a1: 0.830, a2: 0.936, a3: 0.970}}
      - {group: stereo, label: "SuperDepth", train: S, resolution: 1024x384,
         values: {abs_rel: 0.112, sq_rel: 0.875, rmse: 4.958, rmse_log: 0.207, a1: 0.852, a2: 0.947, a3: 0.977}}
      - {group: stereo, label: "Monodepth2", train: S, resolution: 640x192, variant: monodepth2_s,
         values: {abs_rel: 0.109, sq_rel: 0.873, rmse: 4.960, rmse_log: 0.209, a1: 0.864, a2: 0.948, a3: 0.975}}
      - {group: stereo, label: "Tian et al.", train: S, resolution: 1216x352,
         values: {abs_rel: 0.095, sq_rel: 0.601, rmse: 4.128, rmse_log: 0.176, a1: 0.908, a2: 0.976, a3: 0.991}}
      - {group: mono, label: "SfMLearner", train: M, resolution: 416x128, dagger: true,
         values: {abs_rel: 0.183, sq_rel: 1.595, rmse: 6.709, rmse_log: 0.270, a1: 0.734, a2: 0.902, a3: 0.959}}
      - {group: mono, label: "Vid2Depth", train: M, resolution: 416x128,
         values: {abs_rel: 0.163, sq_rel: 1.240, rmse: 6.220, rmse_log: 0.250, a1: 0.762, a2: 0.916, a3: 0.968}}
      - {group: mono, label: "DF-Net", train: M, resolution: 576x160,
         values: {abs_rel: 0.150, sq_rel: 1.124, rmse: 5.507, rmse_log: 0.223, a1: 0.806, a2: 0.933, a3: 0.973}}
      - {group: mono, label: "GeoNet", train: M, resolution: 416x128, dagger: true,
         values: {abs_rel: 0.149, sq_rel: 1.060, rmse: 5.567, rmse_log: 0.226, a1: 0.796, a2: 0.935, a3: 0.975}}
      - {group: mono, label: "DDVO", train: M, resolution: 416x128,
         values: {abs_rel: 0.151, sq_rel: 1.257, rmse: 5.583, rmse_log: 0.228, a1: 0.810, a2: 0.936, a3: 0.974}}
      - {group: mono, label: "EPC++", train: M, resolution: 832x256,
         values: {abs_rel: 0.141, sq_rel: 1.029, rmse: 5.350, rmse_log: 0.216, a1: 0.816, a2: 0.941, a3: 0.976}}
      - {group: mono, label: "Struct2depth (M)", train: M, resolution: 416x128,
         values: {abs_rel: 0.141, sq_rel: 1.026, rmse: 5.291, rmse_log: 0.215, a1: 0.816, a2: 0.945, a3: 0.979}}
      - {group: mono, label: "DOPlearning", train: M, resolution: 832x256,
         values: {abs_rel: 0.140, sq_rel: 1.068, rmse: 5.255, rmse_log: 0.217, a1: 0.827, a2: 0.943, a3: 0.977}}
      - {group: mono, label: "SC-SfMLearner", train: M, resolution: 832x256,
         values: {abs_rel: 0.137, sq_rel: 1.089, rmse: 5.439, rmse_log: 0.217, a1: 0.830, a2: 0.942, a3: 0.975}}
      - {group: mono, label: "Gordon et al.", train: M, resolution: 416x128,
         note: "Sq Rel is printed \"0959\" in the .tex; recorded as 0.959",
         values: {abs_rel: 0.128, sq_rel: 0.959, rmse: 5.230, rmse_log: 0.212, a1: 0.845, a2: 0.947, a3: 0.976}}
      - {group: mono, label: "Monodepth2", train: M, resolution: 640x192, variant: monodepth2_m,
         values: {abs_rel: 0.115, sq_rel: 0.903, rmse: 4.863, rmse_log: 0.193, a1: 0.877, a2: 0.959, a3: 0.981}}
      - {group: mono, label: "PackNet-SfM", train: M, resolution: 640x192,
         values: {abs_rel: 0.111, sq_rel: 0.785, rmse: 4.601, rmse_log: 0.189, a1: 0.878, a2: 0.960, a3: 0.982}}
      - {group: mono, label: "DiPE (Ours)", train: M, resolution: 640x192, variant: dipe,
         values: {abs_rel: 0.112, sq_rel: 0.875, rmse: 4.795, rmse_log: 0.190, a1: 0.880, a2: 0.960, a3: 0.981}}

  II:
    label: tab:kitti_eval_server
    caption: "KITTI single depth prediction benchmark."
    protocol: benchmark
    metrics: [silog, sq_rel, abs_rel, irmse]
    decimals: 2
    columns: [train]
    legend: "D -- ground-truth depth supervision; M -- monocular; S -- stereo supervision. SILog, sqErrorRel, absErrorRel and iRMSE as the KITTI devkit reports them."
    rows:
      - {group: depth, label: "DHGRL", train: D, values: {silog: 15.47, sq_rel: 4.04, abs_rel: 12.52, irmse: 15.72}}
      - {group: depth, label: "HBC", train: D, values: {silog: 15.18, sq_rel: 3.79, abs_rel: 12.33, irmse: 17.86}}
      - {group: depth, label: "CSWS", train: D, values: {silog: 14.85, sq_rel: 3.48, abs_rel: 11.84, irmse: 16.38}}
      - {group: depth, label: "APMoE", train: D, values: {silog: 14.74, sq_rel: 3.88, abs_rel: 11.74, irmse: 15.63}}
      - {group: depth, label: "DABC", train: D, values: {silog: 14.49, sq_rel: 4.08, abs_rel: 12.72, irmse: 15.53}}
      - {group: depth, label: "DORN", train: D, values: {silog: 11.77, sq_rel: 2.23, abs_rel: 8.78, irmse: 12.98}}
      - {group: unsupervised, label: "Monodepth", train: S, values: {silog: 22.02, sq_rel: 20.58, abs_rel: 17.79, irmse: 21.84}}
      - {group: unsupervised, label: "LSIM", train: S, values: {silog: 17.92, sq_rel: 6.88, abs_rel: 14.04, irmse: 17.62}}
      - {group: unsupervised, label: "Monodepth2", train: M, variant: benchmark_monodepth2,
         values: {silog: 15.57, sq_rel: 4.52, abs_rel: 12.98, irmse: 16.70}}
      - {group: unsupervised, label: "DiPE (Ours)", train: M, variant: benchmark_dipe,
         values: {silog: 14.84, sq_rel: 4.04, abs_rel: 12.28, irmse: 15.69}}

  III:
    label: tab:kitti_eigen_ablation
    caption: "Ablation Study. Results for two groups of models with monocular training on the Eigen split of the KITTI dataset."
    protocol: eigen
    metrics: [abs_rel, sq_rel, rmse, rmse_log, a1, a2, a3]
    decimals: 3
    columns: [full_res, weighted, outlier]
    legend: "(a) on Baseline I (conventional multi-scale, no masks); (b) on Baseline II (+ principled, auto and minimum-reprojection masks). F.r. m.s. -- full-resolution multi-scale; Wt. m.s. -- weighted multi-scale; Ol. m. -- outlier masking."
    rows:
      - {group: a, label: "Baseline I", full_res: false, weighted: false, outlier: false, variant: baseline1,
         values: {abs_rel: 0.141, sq_rel: 1.559, rmse: 5.504, rmse_log: 0.227, a1: 0.847, a2: 0.945, a3: 0.973}}
      - {group: a, label: "w/o Wt. m.s.", full_res: false, weighted: false, outlier: true, variant: baseline1_outlier,
         values: {abs_rel: 0.133, sq_rel: 1.549, rmse: 5.420, rmse_log: 0.215, a1: 0.859, a2: 0.951, a3: 0.977}}
      - {group: a, label: "w/o Ol. m.", full_res: false, weighted: true, outlier: false, variant: baseline1_weighted,
         values: {abs_rel: 0.132, sq_rel: 1.413, rmse: 5.372, rmse_log: 0.215, a1: 0.856, a2: 0.950, a3: 0.976}}
      - {group: a, label: "DiPE", full_res: false, weighted: true, outlier: true, variant: baseline1_dipe,
         values: {abs_rel: 0.123, sq_rel: 1.206, rmse: 5.163, rmse_log: 0.202, a1: 0.870, a2: 0.955, a3: 0.978}}
      - {group: b, label: "Baseline II", full_res: false, weighted: false, outlier: false, variant: baseline2,
         values: {abs_rel: 0.120, sq_rel: 0.927, rmse: 4.938, rmse_log: 0.198, a1: 0.868, a2: 0.956, a3: 0.980}}
      - {group: b, label: "+ F.r. m.s.", full_res: true, weighted: false, outlier: false, variant: baseline2_fullres,
         values: {abs_rel: 0.116, sq_rel: 0.939, rmse: 4.905, rmse_log: 0.194, a1: 0.874, a2: 0.957, a3: 0.981}}
      - {group: b, label: "+ F.r. m.s. + Ol. m.", full_res: true, weighted: false, outlier: true, variant: baseline2_fullres_outlier,
         values: {abs_rel: 0.116, sq_rel: 0.959, rmse: 4.892, rmse_log: 0.193, a1: 0.876, a2: 0.958, a3: 0.981}}
      - {group: b, label: "w/o Wt. m.s.", full_res: false, weighted: false, outlier: true, variant: baseline2_outlier,
         values: {abs_rel: 0.117, sq_rel: 0.921, rmse: 4.915, rmse_log: 0.196, a1: 0.871, a2: 0.957, a3: 0.981}}
      - {group: b, label: "w/o Ol. m.", full_res: false, weighted: true, outlier: false, variant: baseline2_weighted,
         values: {abs_rel: 0.115, sq_rel: 0.910, rmse: 4.865, rmse_log: 0.193, a1: 0.876, a2: 0.958, a3: 0.980}}
      - {group: b, label: "DiPE", full_res: false, weighted: true, outlier: true, variant: dipe,
         values: {abs_rel: 0.112, sq_rel: 0.875, rmse: 4.795, rmse_log: 0.190, a1: 0.880, a2: 0.960, a3: 0.981}}

  IV:
    label: tab:back_dyn_evalu
    caption: "Depth Evaluation of Background and Dynamic Objects."
    protocol: regions
    metrics: [abs_rel, sq_rel, rmse, rmse_log, a1, a2, a3]
    # bias: the median log(scaled prediction / GT) over the region's pixels (+ = too far)
    ours_only: [bias]
    decimals: 3
    legend: "Monodepth2-S: the stereo-image training; Monodepth2-M: the monocular-video training. Region: pixels with ground-truth depth (amount, percent). Bias: the median of log(scaled prediction / ground truth) over the region's pixels, + = too far (0.22 = 1.25x too far), not reported by the paper."
    regions:
      - {name: background, label: "Background", pixels_k: 11379, percent: 96.29}
      - {name: dynamic, label: "Dynamic Objects", pixels_k: 438, percent: 3.71}
      - {name: similar, label: "Similarly Moving Vehicles", pixels_k: 64, percent: 0.54}
      - {name: dissimilar, label: "Dissimilarly Moving Vehicles", pixels_k: 50, percent: 0.42}
      - {name: slow, label: "Slowly Moving Vehicles", pixels_k: 216, percent: 1.82}
      - {name: pedestrian, label: "Pedestrians or Persons", pixels_k: 67, percent: 0.57}
      - {name: cyclist, label: "Cyclists or Bikers", pixels_k: 42, percent: 0.35}
    rows:
      - {region: background, label: "DORN", variant: dorn,
         values: {abs_rel: 0.071, sq_rel: 0.299, rmse: 2.741, rmse_log: 0.117, a1: 0.933, a2: 0.985, a3: 0.995}}
      - {region: background, label: "Monodepth2-S", variant: monodepth2_s,
         values: {abs_rel: 0.107, sq_rel: 0.823, rmse: 4.844, rmse_log: 0.200, a1: 0.869, a2: 0.951, a3: 0.977}}
      - {region: background, label: "Monodepth2-M", variant: monodepth2_m,
         values: {abs_rel: 0.110, sq_rel: 0.815, rmse: 4.697, rmse_log: 0.183, a1: 0.883, a2: 0.963, a3: 0.983}}
      - {region: background, label: "w/o outlier masking", variant: baseline2_weighted,
         values: {abs_rel: 0.110, sq_rel: 0.809, rmse: 4.668, rmse_log: 0.183, a1: 0.883, a2: 0.962, a3: 0.983}}
      - {region: background, label: "DiPE", variant: dipe,
         values: {abs_rel: 0.107, sq_rel: 0.784, rmse: 4.614, rmse_log: 0.180, a1: 0.886, a2: 0.964, a3: 0.984}}

      - {region: dynamic, label: "DORN", variant: dorn,
         values: {abs_rel: 0.099, sq_rel: 0.444, rmse: 2.605, rmse_log: 0.151, a1: 0.884, a2: 0.960, a3: 0.986}}
      - {region: dynamic, label: "Monodepth2-S", variant: monodepth2_s,
         values: {abs_rel: 0.167, sq_rel: 2.064, rmse: 6.487, rmse_log: 0.320, a1: 0.780, a2: 0.888, a3: 0.930}}
      - {region: dynamic, label: "Monodepth2-M", variant: monodepth2_m,
         values: {abs_rel: 0.219, sq_rel: 3.052, rmse: 7.065, rmse_log: 0.320, a1: 0.731, a2: 0.886, a3: 0.933}}
      - {region: dynamic, label: "w/o outlier masking", variant: baseline2_weighted,
         values: {abs_rel: 0.220, sq_rel: 3.173, rmse: 7.338, rmse_log: 0.330, a1: 0.719, a2: 0.872, a3: 0.928}}
      - {region: dynamic, label: "DiPE", variant: dipe,
         values: {abs_rel: 0.215, sq_rel: 3.083, rmse: 7.172, rmse_log: 0.319, a1: 0.737, a2: 0.883, a3: 0.931}}

      - {region: similar, label: "DORN", variant: dorn,
         values: {abs_rel: 0.098, sq_rel: 0.477, rmse: 3.121, rmse_log: 0.162, a1: 0.877, a2: 0.954, a3: 0.983}}
      - {region: similar, label: "Monodepth2-S", variant: monodepth2_s,
         values: {abs_rel: 0.147, sq_rel: 2.633, rmse: 7.997, rmse_log: 0.300, a1: 0.851, a2: 0.892, a3: 0.914}}
      - {region: similar, label: "Monodepth2-M", variant: monodepth2_m,
         values: {abs_rel: 0.264, sq_rel: 4.966, rmse: 10.173, rmse_log: 0.361, a1: 0.672, a2: 0.850, a3: 0.903}}
      - {region: similar, label: "w/o outlier masking", variant: baseline2_weighted,
         values: {abs_rel: 0.311, sq_rel: 6.902, rmse: 11.648, rmse_log: 0.403, a1: 0.623, a2: 0.801, a3: 0.872}}
      - {region: similar, label: "DiPE", variant: dipe,
         values: {abs_rel: 0.278, sq_rel: 6.076, rmse: 10.956, rmse_log: 0.376, a1: 0.677, a2: 0.828, a3: 0.888}}

      - {region: dissimilar, label: "DORN", variant: dorn,
         values: {abs_rel: 0.118, sq_rel: 0.774, rmse: 4.024, rmse_log: 0.192, a1: 0.834, a2: 0.937, a3: 0.972}}
      - {region: dissimilar, label: "Monodepth2-S", variant: monodepth2_s,
         values: {abs_rel: 0.158, sq_rel: 1.931, rmse: 7.339, rmse_log: 0.326, a1: 0.816, a2: 0.899, a3: 0.923}}
      - {region: dissimilar, label: "Monodepth2-M", variant: monodepth2_m,
         values: {abs_rel: 0.186, sq_rel: 2.455, rmse: 7.652, rmse_log: 0.330, a1: 0.728, a2: 0.877, a3: 0.926}}
      - {region: dissimilar, label: "w/o outlier masking", variant: baseline2_weighted,
         values: {abs_rel: 0.190, sq_rel: 2.554, rmse: 7.922, rmse_log: 0.343, a1: 0.720, a2: 0.844, a3: 0.919}}
      - {region: dissimilar, label: "DiPE", variant: dipe,
         values: {abs_rel: 0.174, sq_rel: 2.228, rmse: 7.483, rmse_log: 0.325, a1: 0.749, a2: 0.886, a3: 0.925}}

      - {region: slow, label: "DORN", variant: dorn,
         values: {abs_rel: 0.086, sq_rel: 0.308, rmse: 1.898, rmse_log: 0.131, a1: 0.909, a2: 0.965, a3: 0.988}}
      - {region: slow, label: "Monodepth2-S", variant: monodepth2_s,
         values: {abs_rel: 0.144, sq_rel: 1.117, rmse: 4.779, rmse_log: 0.305, a1: 0.789, a2: 0.901, a3: 0.941}}
      - {region: slow, label: "Monodepth2-M", variant: monodepth2_m,
         values: {abs_rel: 0.172, sq_rel: 1.619, rmse: 5.125, rmse_log: 0.285, a1: 0.795, a2: 0.920, a3: 0.950}}
      - {region: slow, label: "w/o outlier masking", variant: baseline2_weighted,
         values: {abs_rel: 0.167, sq_rel: 1.483, rmse: 5.038, rmse_log: 0.289, a1: 0.784, a2: 0.912, a3: 0.950}}
      - {region: slow, label: "DiPE", variant: dipe,
         values: {abs_rel: 0.167, sq_rel: 1.536, rmse: 4.960, rmse_log: 0.278, a1: 0.792, a2: 0.919, a3: 0.950}}

      - {region: pedestrian, label: "DORN", variant: dorn,
         values: {abs_rel: 0.136, sq_rel: 0.775, rmse: 3.289, rmse_log: 0.187, a1: 0.828, a2: 0.953, a3: 0.985}}
      - {region: pedestrian, label: "Monodepth2-S", variant: monodepth2_s,
         values: {abs_rel: 0.260, sq_rel: 4.718, rmse: 8.661, rmse_log: 0.384, a1: 0.683, a2: 0.827, a3: 0.900}}
      - {region: pedestrian, label: "Monodepth2-M", variant: monodepth2_m,
         values: {abs_rel: 0.347, sq_rel: 6.635, rmse: 9.070, rmse_log: 0.393, a1: 0.608, a2: 0.816, a3: 0.897}}
      - {region: pedestrian, label: "w/o outlier masking", variant: baseline2_weighted,
         values: {abs_rel: 0.322, sq_rel: 5.824, rmse: 9.052, rmse_log: 0.386, a1: 0.619, a2: 0.818, a3: 0.902}}
      - {region: pedestrian, label: "DiPE", variant: dipe,
         values: {abs_rel: 0.329, sq_rel: 6.165, rmse: 8.785, rmse_log: 0.384, a1: 0.631, a2: 0.817, a3: 0.902}}

      - {region: cyclist, label: "DORN", variant: dorn,
         values: {abs_rel: 0.118, sq_rel: 0.409, rmse: 2.198, rmse_log: 0.146, a1: 0.877, a2: 0.983, a3: 0.996}}
      - {region: cyclist, label: "Monodepth2-S", variant: monodepth2_s,
         values: {abs_rel: 0.183, sq_rel: 2.022, rmse: 5.413, rmse_log: 0.275, a1: 0.733, a2: 0.894, a3: 0.951}}
      - {region: cyclist, label: "Monodepth2-M", variant: monodepth2_m,
         values: {abs_rel: 0.225, sq_rel: 2.518, rmse: 5.472, rmse_log: 0.281, a1: 0.697, a2: 0.888, a3: 0.959}}
      - {region: cyclist, label: "w/o outlier masking", variant: baseline2_weighted,
         values: {abs_rel: 0.226, sq_rel: 2.683, rmse: 5.678, rmse_log: 0.280, a1: 0.687, a2: 0.896, a3: 0.953}}
      - {region: cyclist, label: "DiPE", variant: dipe,
         values: {abs_rel: 0.232, sq_rel: 2.581, rmse: 5.561, rmse_log: 0.281, a1: 0.700, a2: 0.877, a3: 0.948}}

  V:
    label: tab:odom
    caption: "Visual odometry results on KITTI odometry split."
    protocol: odometry
    metrics: [ate_mean, ate_std]
    decimals: 3
    columns: [frames]
    sequences: ["09", "10"]
    legend: "Average absolute trajectory error and standard deviation, in metres, over 5-frame snippets. # frames: the pose network's input (- for ORB-SLAM, which has no pose network)."
    rows:
      - {group: slam, label: "ORB-SLAM", frames: null,
         sequences: {"09": {ate_mean: 0.014, ate_std: 0.008}, "10": {ate_mean: 0.012, ate_std: 0.011}}}
      - {group: "5", label: "SfMLearner", frames: 5,
         sequences: {"09": {ate_mean: 0.021, ate_std: 0.017}, "10": {ate_mean: 0.020, ate_std: 0.015}}}
      - {group: "5", label: "DF-Net", frames: 5,
         sequences: {"09": {ate_mean: 0.017, ate_std: 0.007}, "10": {ate_mean: 0.015, ate_std: 0.009}}}
      - {group: "5", label: "SC-SfMLearner", frames: 5,
         sequences: {"09": {ate_mean: 0.016, ate_std: 0.007}, "10": {ate_mean: 0.015, ate_std: 0.015}}}
      - {group: "5", label: "GeoNet", frames: 5,
         sequences: {"09": {ate_mean: 0.012, ate_std: 0.007}, "10": {ate_mean: 0.012, ate_std: 0.009}}}
      - {group: "5", label: "DiPE (Ours)", frames: 5, variant: odom_dipe_5,
         sequences: {"09": {ate_mean: 0.012, ate_std: 0.006}, "10": {ate_mean: 0.012, ate_std: 0.008}}}
      - {group: "3", label: "DDVO", frames: 3,
         sequences: {"09": {ate_mean: 0.045, ate_std: 0.108}, "10": {ate_mean: 0.033, ate_std: 0.074}}}
      - {group: "3", label: "Vid2Depth", frames: 3,
         sequences: {"09": {ate_mean: 0.013, ate_std: 0.010}, "10": {ate_mean: 0.012, ate_std: 0.011}}}
      - {group: "3", label: "EPC++", frames: 3,
         sequences: {"09": {ate_mean: 0.013, ate_std: 0.007}, "10": {ate_mean: 0.012, ate_std: 0.008}}}
      - {group: "3", label: "DiPE (Ours)", frames: 3, variant: odom_dipe_3,
         sequences: {"09": {ate_mean: 0.012, ate_std: 0.006}, "10": {ate_mean: 0.012, ate_std: 0.008}}}
      - {group: "2", label: "Monodepth2", frames: 2,
         note: "no odometry Monodepth2 variant in params.yaml: not reproduced",
         sequences: {"09": {ate_mean: 0.017, ate_std: 0.008}, "10": {ate_mean: 0.015, ate_std: 0.010}}}
      - {group: "2", label: "DiPE (Ours)", frames: 2, variant: odom_dipe_2,
         sequences: {"09": {ate_mean: 0.013, ate_std: 0.006}, "10": {ate_mean: 0.012, ate_std: 0.008}}}

  VI:
    label: tab:cs_eval
    caption: "Quantitative Results of experiments on Cityscapes."
    protocol: cityscapes
    metrics: [abs_rel, sq_rel, rmse, rmse_log, a1, a2, a3]
    decimals: 3
    legend: "All methods are trained with monocular videos. Baseline II is the one of Table III, i.e. DiPE without its two contributions. The paper's text lists the objects as person, rider, car, truck, bus, caravan, trailer, train, motorcycle and bicycle; which labelIds our rows count is in the note above."
    regions:
      - {name: background, label: "Background", pixels_k: 531093, percent: 88.57}
      - {name: objects, label: "Objects", pixels_k: 68510, percent: 11.43}
    rows:
      - {region: background, label: "Monodepth2", variant: cs_monodepth2,
         values: {abs_rel: 0.156, sq_rel: 2.390, rmse: 8.149, rmse_log: 0.223, a1: 0.804, a2: 0.947, a3: 0.980}}
      - {region: background, label: "Baseline II", variant: cs_baseline2,
         values: {abs_rel: 0.167, sq_rel: 2.668, rmse: 8.468, rmse_log: 0.235, a1: 0.786, a2: 0.938, a3: 0.976}}
      - {region: background, label: "DiPE w/o weighted multi-scale", variant: cs_dipe_no_weighted,
         values: {abs_rel: 0.162, sq_rel: 2.598, rmse: 8.381, rmse_log: 0.228, a1: 0.797, a2: 0.941, a3: 0.978}}
      - {region: background, label: "DiPE w/o outlier masking", variant: cs_dipe_no_outlier,
         values: {abs_rel: 0.157, sq_rel: 2.384, rmse: 8.193, rmse_log: 0.225, a1: 0.800, a2: 0.945, a3: 0.979}}
      - {region: background, label: "DiPE", variant: cs_dipe,
         values: {abs_rel: 0.155, sq_rel: 2.381, rmse: 8.127, rmse_log: 0.220, a1: 0.808, a2: 0.947, a3: 0.980}}
      - {region: objects, label: "Monodepth2", variant: cs_monodepth2,
         values: {abs_rel: 0.383, sq_rel: 13.864, rmse: 10.406, rmse_log: 0.373, a1: 0.676, a2: 0.825, a3: 0.894}}
      - {region: objects, label: "Baseline II", variant: cs_baseline2,
         values: {abs_rel: 0.398, sq_rel: 13.801, rmse: 10.944, rmse_log: 0.407, a1: 0.637, a2: 0.802, a3: 0.875}}
      - {region: objects, label: "DiPE w/o weighted multi-scale", variant: cs_dipe_no_weighted,
         values: {abs_rel: 0.409, sq_rel: 15.187, rmse: 10.717, rmse_log: 0.382, a1: 0.669, a2: 0.825, a3: 0.890}}
      - {region: objects, label: "DiPE w/o outlier masking", variant: cs_dipe_no_outlier,
         values: {abs_rel: 0.394, sq_rel: 14.473, rmse: 10.607, rmse_log: 0.384, a1: 0.664, a2: 0.817, a3: 0.883}}
      - {region: objects, label: "DiPE", variant: cs_dipe,
         values: {abs_rel: 0.365, sq_rel: 13.401, rmse: 9.742, rmse_log: 0.336, a1: 0.697, a2: 0.861, a3: 0.924}}

# Not a table of the paper: Sec. IV-A says f of the weighted multi-scale scheme was chosen as
# 0.25 "by examining several values (1.0, 0.5, 0.25 and 0.125) using the validation set", without
# numbers. The reproduced sweep is rendered as its own table; it has no paper values.
extra_tables:
  f_sweep:
    label: sc:impl
    caption: "Scale factor f of the weighted multi-scale scheme (w_r = f^r), reproduced on the Eigen test split (the paper chose f = 0.25 on the validation split and reports no numbers)."
    protocol: eigen
    metrics: [abs_rel, sq_rel, rmse, rmse_log, a1, a2, a3]
    decimals: 3
    columns: [f]
    rows:
      # w_r = 1 for every r is the standard scheme: DiPE at f = 1.0 is "DiPE w/o Wt. m.s."
      # (tests/test_objective.py), so this row reads that variant instead of training it twice
      - {label: "f = 1.0 (= DiPE w/o Wt. m.s.)", f: 1.0, variant: baseline2_outlier}
      - {label: "f = 0.5", f: 0.5, variant: dipe_f0500}
      - {label: "f = 0.25 (DiPE)", f: 0.25, variant: dipe}
      - {label: "f = 0.125", f: 0.125, variant: dipe_f0125}
