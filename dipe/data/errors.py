"""The errors the data readers raise: every one names the file and the key, line or value.

``DataError`` is bad input (a malformed split line, a calibration key that is missing, an image
whose size disagrees with its calibration); ``DatasetNotFoundError`` is a dataset that is not
where ``params.yaml`` says, with the folder that was expected and how to get the data. The latter
is also a ``FileNotFoundError`` so that ``python -m dipe`` prints it as one line.
"""

from __future__ import annotations

from pathlib import Path

from dipe.errors import DipeInputError

__all__ = ["DataError", "DatasetNotFoundError", "dataset_missing", "split_missing"]


class DataError(DipeInputError):
    """Bad input in a dataset file; the message names the file and the key, line or value."""


class DatasetNotFoundError(DataError, FileNotFoundError):
    """A dataset (or one of its split lists) is not where ``params.yaml`` says it is."""


# How to get each dataset when it is missing (the real ones; the synthetic world is generated).
HOW_TO_GET = {
    "kitti_raw": (
        "KITTI raw: download the synced+rectified drives and calibration archives listed in "
        "Monodepth2's splits/kitti_archives_to_download.txt from "
        "https://www.cvlibs.net/datasets/kitti/raw_data.php and unzip them there (one folder per "
        "date; convert the frames to JPEG or set data.image_ext: .png)"
    ),
    "kitti_depth": (
        "KITTI depth: download data_depth_annotated.zip and data_depth_selection.zip from "
        "https://www.cvlibs.net/datasets/kitti/eval_depth.php?benchmark=depth_prediction and unzip "
        "them there"
    ),
    "kitti_odometry": (
        "KITTI odometry: download data_odometry_color.zip, data_odometry_calib.zip and "
        "data_odometry_poses.zip from https://www.cvlibs.net/datasets/kitti/eval_odometry.php and "
        "unzip them there (sequences/NN/..., poses/NN.txt)"
    ),
    "cityscapes": (
        "Cityscapes: download leftImg8bit_sequence_trainvaltest.zip, disparity_trainvaltest.zip, "
        "camera_trainvaltest.zip and gtFine_trainvaltest.zip (rightImg8bit_sequence for stereo) from "
        "https://www.cityscapes-dataset.com/downloads/ and unzip them there"
    ),
    "splits": "run `python -m dipe data splits --download` to fetch the published split lists",
    "motion_labels": "run `python -m dipe data splits --download` (the DiPE authors' label PNGs)",
}


def dataset_missing(name: str, path: Path, synthetic: bool, profile: str = "") -> DatasetNotFoundError:
    """The one error for a dataset folder that does not exist."""
    where = f"data.root + data.{name} in params.yaml" + (f", profile {profile!r}" if profile else "")
    if synthetic:
        how = (f"generate the synthetic world with `python -m dipe synth"
               f"{' --profile ' + profile if profile else ''}`")
    else:
        how = HOW_TO_GET.get(name, "see the README")
    return DatasetNotFoundError(f"{name}: expected the dataset at {path} ({where}); {how}")


def split_missing(path: Path, synthetic: bool, profile: str = "") -> DatasetNotFoundError:
    """The error for a split list that does not exist."""
    if synthetic:
        how = (f"the synthetic world writes its split lists: run `python -m dipe synth"
               f"{' --profile ' + profile if profile else ''}`")
    else:
        how = HOW_TO_GET["splits"] + (f" --profile {profile}" if profile else "")
    return DatasetNotFoundError(f"{path}: no such split list; {how}")
