"""A neutral shared start for the ``mini`` profile (issue 12): the ResNet encoder pretrained on
semantic segmentation of the synthetic world's KITTI training split, the stand-in for the paper's
ImageNet start.

Every variant of a profile whose ``train.weights`` names the file this stage writes starts its
depth and pose encoders from it. It is neutral to what the tables compare: the task is per-pixel
classification of the training frames' semantic labels (Cityscapes classes) with cross-entropy;
no depth, pose, photometric objective, mask or multi-scale scheme is involved.

- :mod:`dipe.pretrain.data`: the training split's left frames with their labels;
- :mod:`dipe.pretrain.model`: encoder + a light segmentation head;
- :mod:`dipe.pretrain.run`: the training, the encoder file (torchvision layout, atomic) and its
  metrics.

Depends on ``config``, ``io``, ``data`` and ``nets``.
"""

from dipe.pretrain.data import CITYSCAPES_TRAIN_IDS, IGNORE, SegmentationFrames, to_train_ids
from dipe.pretrain.model import SegmentationNet
from dipe.pretrain.run import PretrainResult, pretrain, pretrain_paths

__all__ = ["CITYSCAPES_TRAIN_IDS", "IGNORE", "SegmentationFrames", "to_train_ids",
           "SegmentationNet", "PretrainResult", "pretrain", "pretrain_paths"]
