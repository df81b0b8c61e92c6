"""Dataset readers for KITTI raw, the KITTI depth benchmark, KITTI odometry and Cityscapes.

One reader per real on-disk format, used unchanged for the synthetic world (which writes the same
formats). Modules, one concern each:

- ``errors``: ``DataError`` (bad input, naming file and key/line) and the missing-dataset error;
- ``calib``, ``images``: calibration text files, image/PNG/label reading, the shared resize;
- ``kitti`` (raw + velodyne ground truth), ``kitti_depth``, ``odometry``, ``cityscapes``: formats;
- ``splits`` (split lists), ``download`` (the checksummed ``data splits --download``);
- ``augment``: colour jitter, flip, pyramid; ``source`` + ``datasets``: the torch datasets;
- ``transfer``: items cross the worker boundary as uint8; ``batch_to_device`` moves a batch and
  makes its images float32 on the device;
- ``test_samples``: the evaluation's test samples, ``eval_samples`` / ``odometry_snippets`` /
  ``export_eigen_gt``; ``inventory``: what a data folder holds (the data-prep notebook); ``cli``.

Depends on ``dipe.config`` and ``dipe.io`` only.
"""

from dipe.data.errors import DataError, DatasetNotFoundError
from dipe.data.images import prepare_image
from dipe.data.datasets import build_dataset, worker_init_fn, FrameDataset
from dipe.data.test_samples import EvalSample, OdometrySnippet, eval_samples, export_eigen_gt, odometry_snippets
from dipe.data.cityscapes import object_background_masks
from dipe.data.transfer import batch_to_device, images_to_float

__all__ = ["DataError", "DatasetNotFoundError", "prepare_image", "build_dataset", "worker_init_fn",
           "FrameDataset", "EvalSample", "OdometrySnippet", "eval_samples", "odometry_snippets",
           "export_eigen_gt", "object_background_masks", "batch_to_device", "images_to_float"]
