# KITTI's traffic: each motion pattern's share of the Eigen test frames, computed by
# dipe.evaluate.traffic.label_folder_statistics from the DiPE authors' 697 label PNGs
# (HalleyJiang/DiPE, splits/kitti_eigen/labels/, the files `python -m dipe data splits --download`
# fetches and checks against dipe/data/split_files.sha256); to recompute them:
#   python -m dipe traffic --labels data/real/motion_labels/eigen
# These are facts about KITTI (the labels themselves are not in this repository). Percentages.
# pixels: share of all pixels of the label maps; frames: share of frames holding the pattern;
# dissimilar_position: the dissimilarly moving vehicles' pixels by image third, mean row and
# column as fractions of the height and width. Table IV's shares of the ground-truth pixels are
# in dipe/report/paper_numbers.yaml (tables.IV.regions).
source:
  repository: HalleyJiang/DiPE
  commit: e5517857df0bef5a60719e6f3f7c645629dd05f2
  path: splits/kitti_eigen/labels
  files: 697
labels:
  frames_counted: 697
  pixels:
    background: 96.7893
    similar: 0.3557
    dissimilar: 0.3917
    slow: 1.978
    pedestrian: 0.2769
    cyclist: 0.2083
    dynamic: 3.2107
  frames:
    background: 100.0
    similar: 38.307
    dissimilar: 38.594
    slow: 20.2296
    pedestrian: 24.2468
    cyclist: 22.5251
  dissimilar_position:
    left: 56.1751
    centre: 21.4285
    right: 22.3963
    mean_row: 0.551
    mean_column: 0.3796
