"""Typed configuration resolved from ``params.yaml``.

``params.yaml`` holds every knob of the project. It has six top-level keys:

``profile``
    the active profile name (``smoke``, ``mini`` or ``paper``).
``profiles``
    one block per profile with its ``data``, ``synthetic``, ``train``, ``evaluate`` and
    ``pretrain`` settings.
``method``
    the base method configuration: DiPE as the paper defines it.
``variants``
    named entries, each a small set of overrides of ``method`` (and optionally of ``train`` under a
    ``train:`` key, and of one profile's ``train`` under ``train_by_profile: {<profile>: {...}}``).
    A new ablation is a new entry here and nothing else.
``paths``
    where runs (checkpoints, logs) and results are written.
``pipeline``
    what ``dvc repro`` runs: ``train`` lists the variants it trains (``dvc.yaml``'s
    ``train@<variant>`` stages; checked by :func:`pipeline_training`); ``evaluate`` maps each evaluation
    protocol to the variants evaluated under it (read by ``dvc.yaml``'s ``eval_<protocol>``
    stages; checked by :func:`pipeline_evaluations`); ``replicates`` maps a variant to the
    variants that repeat it with other seeds (the tables show mean ± std over them; checked by
    :func:`pipeline_replicates`).

Resolution: ``profiles[profile]`` ← ``method`` ← ``variants[variant]`` (its ``train``, then its
``train_by_profile[profile]``) ← command-line overrides (``key.sub=value``). Every key is
validated against the dataclasses below; an unknown key names itself, where it sits, and the
closest valid key; a wrong type or an out-of-range value names key and value.

This module depends on nothing else in ``dipe`` but ``dipe.errors``. Its command line,
``python -m dipe config``, is ``dipe.config.cli``.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Mapping, Optional, Union

import yaml

from dipe.errors import DipeInputError

__all__ = [
    "ConfigError",
    "variant_train_by_profile",
    "DataConfig",
    "FolderDataConfig",
    "SyntheticConfig",
    "TrainConfig",
    "EvaluateConfig",
    "PretrainConfig",
    "MethodConfig",
    "PathsConfig",
    "Config",
    "MASK_NAMES",
    "PHOTOMETRIC_NORMALISATIONS",
    "DATASETS",
    "load_params",
    "pipeline_evaluations",
    "pipeline_replicates",
    "pipeline_training",
    "PIPELINE_PROTOCOLS",
    "resolve",
    "load_config",
    "list_variants",
    "parse_override",
    "to_dict",
    "validate_all",
    "find_repo_root",
]


class ConfigError(DipeInputError):
    """A problem in ``params.yaml`` or in an override; the message names the key and the value."""


def bounds(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
           hi_open: bool = False, doc: str = "") -> dict:
    """The allowed range of a numeric setting, as ``setting`` metadata: ``lo``/``hi`` (None: no
    limit), each closed unless ``lo_open``/``hi_open``; checked when params.yaml is loaded."""
    return {"lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open, "doc": doc}


def setting(default: Any, **meta: Any) -> Any:
    """A configuration field: a dataclass field with ``default`` (lists and dicts copied per
    instance) and validation metadata (``**bounds(...)``)."""
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda d=default: copy.deepcopy(d), metadata=meta)
    return field(default=default, metadata=meta)


MASK_NAMES = ("principled", "auto", "min_reprojection", "outlier", "identity_automask")
"""Masks the objective knows. ``identity_automask`` is Monodepth2's automasking (identity
reprojection with a 1e-5 random tie-breaker inside the per-pixel minimum); ``auto`` is the paper's
Eq. 9, per source map."""

PHOTOMETRIC_NORMALISATIONS = ("per_source", "per_sample_pooled")
"""How the masked photometric term is normalised (``dipe.objective``): ``per_source``, the
authors' (each source map over the whole batch, sources summed); ``per_sample_pooled``, one count
over all source maps of a sample, then the batch mean."""

DATASETS = ("kitti_eigen_zhou", "kitti_benchmark", "kitti_odometry", "cityscapes", "folder")


# --------------------------------------------------------------------------------------------
# Data: where each dataset lives. Relative paths are relative to ``root``; ``root`` itself is
# relative to the repository (the folder holding params.yaml) unless absolute.
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FolderDataConfig:
    """``method.dataset: folder``: your own camera (dipe.data.folder). Paths are relative to the
    folder holding params.yaml unless absolute."""

    # folders of consecutive frames (sorted by name), or video files (frames extracted once
    # into `cache`); each is one sequence
    sequences: list[str] = setting([])
    # YAML: fx, fy, cx, cy in pixels with width, height (the image size they are for), or
    # normalised values (divided by the width / height) with `normalised: true`
    intrinsics: str = ""
    stride: int = setting(1, **bounds(1))  # keep every stride-th frame (bring video near 10 Hz)
    val_fraction: float = setting(0.1, **bounds(0, 1, lo_open=True, hi_open=True))  # last part of each sequence
    # median over consecutive pairs of the mean absolute grey-level difference (0-255) below
    # which the camera is taken not to move; 0 disables the check
    min_motion: float = setting(1.0, **bounds(0))
    cache: str = "data/folder_cache"  # extracted video frames and the generated split lists
    # JPEG quality of a video's frames in `cache` (changing it extracts the video again)
    jpeg_quality: int = setting(95, **bounds(1, 100))


@dataclass(frozen=True)
class DataConfig:
    root: str = "data/synthetic/mini"
    synthetic: bool = True  # True: `dipe synth` writes the world into `root`
    kitti_raw: str = "kitti_raw"  # <date>/<date>_drive_<n>_sync/image_02/data/...
    kitti_depth: str = "kitti_depth"  # data_depth_annotated/, depth_selection/
    kitti_odometry: str = "kitti_odometry"  # sequences/NN/..., poses/NN.txt
    cityscapes: str = "cityscapes"  # leftImg8bit_sequence/, disparity/, camera/, gtFine/
    splits: str = "splits"  # <split>/{train,val,test}_files.txt
    motion_labels: str = "motion_labels"  # eigen/<index:03d>.png, the paper's encoding
    truth: str = "truth"  # the synthetic world's dense truth (kitti_raw/<drive>.npz: semantic, depth)
    image_ext: Literal[".png", ".jpg"] = ".png"
    num_workers: int = setting(0, **bounds(0))
    # memory per dataset for frames decoded and resized once (dipe.data.frame_cache; shared out
    # among the workers; the items are the same bytes with or without it; 0: off)
    frame_cache_mib: float = setting(512.0, **bounds(0))
    folder: FolderDataConfig = field(default_factory=FolderDataConfig)
    # how images are resized to the network and down the pyramid: lanczos = Pillow's Lanczos,
    # each level from the one above (the authors'); area = OpenCV area averaging, 2x2 box pyramid
    resize: Literal["lanczos", "area"] = "lanczos"
    # the KITTI split stereo-supervised variants (Monodepth2-S) train and validate on: eigen_zhou,
    # or eigen_full as Monodepth2 did (the paper profile; the synthetic worlds have no eigen_full)
    stereo_train_split: Literal["eigen_zhou", "eigen_full"] = "eigen_zhou"

    def path(self, name: str, base: str | Path | None = None) -> Path:
        """Absolute-or-repo-relative path of dataset ``name`` (e.g. ``"kitti_raw"``)."""
        root = Path(self.root)
        if base is not None and not root.is_absolute():
            root = Path(base) / root
        sub = Path(getattr(self, name))
        return sub if sub.is_absolute() else root / sub


# --------------------------------------------------------------------------------------------
# The synthetic world (dipe.synthetic). Sizes of the world per profile.
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class KittiWorldConfig:
    width: int = setting(1242, **bounds(32))  # rectified image size of the first date; later dates
    height: int = setting(375, **bounds(32))  # are a few pixels smaller, as KITTI's days differ
    dates: int = setting(2, **bounds(1))  # calibration days; each has its own intrinsics
    train_drives: int = setting(4, **bounds(1))
    val_drives: int = setting(1, **bounds(1))
    test_drives: int = setting(2, **bounds(1))
    frames_per_drive: int = setting(60, **bounds(5))
    test_frames_per_drive: int = setting(10, **bounds(1))  # Eigen-like test frames drawn per test drive
    benchmark_val_frames: int = setting(40, **bounds(1))  # "1000" in the real val_selection_cropped
    frame_rate: float = setting(10.0, **bounds(0, lo_open=True))  # Hz
    ego_speed: float = setting(10.0, **bounds(0, lo_open=True))  # mean m/s (KITTI: about 1 m per frame)
    velodyne_step_deg: float = setting(0.5, **bounds(0.05, 5.0))  # horizontal step of the 64-beam scan
    velodyne_sector_deg: float = setting(110.0, **bounds(10.0, 360.0))  # scanned sector around forward


@dataclass(frozen=True)
class OdometryWorldConfig:
    sequences: int = setting(11, **bounds(11, 22))  # 00-10 have poses, as in KITTI
    frames_per_sequence: int = setting(60, **bounds(5))
    width: int = setting(1241, **bounds(32))
    height: int = setting(376, **bounds(32))
    frame_rate: float = setting(10.0, **bounds(0, lo_open=True))
    ego_speed: float = setting(10.0, **bounds(0, lo_open=True))
    sharp_turns: float = setting(0.7, **bounds(0, 1))  # probability that a bend is a ~90 degree turn


@dataclass(frozen=True)
class CityscapesWorldConfig:
    width: int = setting(2048, **bounds(32))
    height: int = setting(1024, **bounds(32))  # the bottom quarter shows the ego vehicle's hood
    train_cities: int = setting(2, **bounds(1))
    val_cities: int = setting(1, **bounds(1))  # the paper's validation = official test set
    test_cities: int = setting(1, **bounds(1))  # the paper's test = official validation set
    snippets_per_city: int = setting(4, **bounds(1))  # 30-frame snippets per city (20th annotated)
    frame_rate: float = setting(17.0, **bounds(0, lo_open=True))  # Hz
    ego_speed: float = setting(8.0, **bounds(0, lo_open=True))


@dataclass(frozen=True)
class AgentsConfig:
    """Agent densities: expected count per 100 m of the road the ego sees during a drive
    (similar: per 100 m ahead of the ego; crossing: per side street passed; parked: per 100 m of
    each parking lane). Test drives always get at least one agent of every motion pattern."""

    similar: float = setting(1.5, **bounds(0))  # ahead in the ego lane at about ego speed
    oncoming: float = setting(2.0, **bounds(0))  # in the other lane, towards the ego
    crossing: float = setting(1.0, **bounds(0))  # on side streets, crossing in front of the ego
    slow: float = setting(1.0, **bounds(0))  # crawling along the parking lanes
    pedestrians: float = setting(4.0, **bounds(0))
    cyclists: float = setting(1.0, **bounds(0))
    parked: float = setting(8.0, **bounds(0))  # static, labelled background
    jam_probability: float = setting(0.2, **bounds(0, 1))  # a drive's oncoming lane is a slow queue


@dataclass(frozen=True)
class RealismConfig:
    exposure_jitter: float = setting(0.05, **bounds(0, 1))  # std of the log gain; drifts from frame to frame
    noise_std: float = setting(0.006, **bounds(0, 1))  # sensor noise, fraction of full scale
    blur_sigma: float = setting(0.5, **bounds(0, 5))  # optical blur, pixels
    jpeg_quality: int = setting(0, **bounds(0, 100))  # >0: frames carry JPEG artefacts of that quality


@dataclass(frozen=True)
class SyntheticConfig:
    seed: int = 0
    kitti: KittiWorldConfig = field(default_factory=KittiWorldConfig)
    odometry: OdometryWorldConfig = field(default_factory=OdometryWorldConfig)
    cityscapes: CityscapesWorldConfig = field(default_factory=CityscapesWorldConfig)
    agents: AgentsConfig = field(default_factory=AgentsConfig)
    realism: RealismConfig = field(default_factory=RealismConfig)
    truth: bool = True  # also write <root>/truth/: dense depth (float16), labels, poses per KITTI drive


# --------------------------------------------------------------------------------------------
# Training (dipe.train)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TrainConfig:
    height: int = setting(192, **bounds(32, doc="network input height, a multiple of 32"))
    width: int = setting(640, **bounds(32, doc="network input width, a multiple of 32"))
    epochs: int = setting(20, **bounds(1))
    steps_per_epoch: Optional[int] = setting(None, **bounds(1))  # None: one pass over the split
    batch_size: int = setting(16, **bounds(1))
    batch_size_full_resolution: int = setting(12, **bounds(1))  # the paper's batch for that scheme
    # Cityscapes variants train at their own size (paper: 512x192); None: height/width above
    cityscapes_height: Optional[int] = setting(None, **bounds(32, doc="a multiple of 32"))
    cityscapes_width: Optional[int] = setting(None, **bounds(32, doc="a multiple of 32"))
    learning_rate: float = setting(1e-4, **bounds(0, lo_open=True))
    lr_milestones: list[int] = setting([15, 18])  # epochs after which lr is multiplied by lr_gamma
    # milestones as fractions of `epochs` (floor(f * epochs)); when set they replace
    # lr_milestones, so one schedule (e.g. Monodepth2's step at 15 of 20: [0.75]) scales with
    # every profile's epochs
    lr_milestone_fractions: Optional[list[float]] = None
    lr_gamma: float = setting(0.2, **bounds(0, 1, lo_open=True))
    weights: str = "imagenet"  # imagenet | scratch | <path to a torchvision-layout state dict>
    # the depth decoder's five levels (not its heads): None, PyTorch's default initialisation
    # (the authors'); or the stages file that `python -m dipe pretrain` writes with
    # pretrain.head: decoder (<paths.runs>/<profile>/pretrain/decoder.pt)
    decoder_weights: Optional[str] = None
    outlier_warmup_steps: int = setting(0, **bounds(0))  # steps before the outlier mask switches on
    # linear learning-rate warm-up over the first N optimisation steps (0: none, the authors'
    # code); step k (0-based) uses learning_rate(epoch) * (k + 1) / N
    lr_warmup_steps: int = setting(0, **bounds(0))
    val_fraction: float = setting(0.1, **bounds(0, 1, lo_open=True))  # the paper's 432 of 4,424
    val_max_samples: Optional[int] = setting(None, **bounds(1))
    seed: int = 0  # the networks' initial weights (and the draws below, unless data_seed is set)
    # what training draws: the sample order, the augmentation (flips, colour jitter) and the
    # identity automask's tie-breaking noise; None: `seed`. Set apart from `seed` to tell what a
    # seed's initial weights do from what its draws do (README, "How mini starts and learns")
    data_seed: Optional[int] = None
    deterministic: bool = True
    # intra-op threads of one CPU training (None: the usable cores, shared among torchrun's local
    # ranks). A fixed count makes the numbers independent of how many trainings share the
    # machine (`python -m dipe repro --jobs`): float sums are ordered by the thread count.
    cpu_threads: Optional[int] = setting(None, **bounds(1))
    jitter: bool = True
    flip: bool = True
    log_every: int = setting(10, **bounds(1))  # steps between training-curve points
    # Fig. 3: the photometric-error snapshot of one fixed validation sample is saved before
    # training, after epoch max(1, round(snapshot_early_fraction * epochs)) (2 of the paper's 20)
    # and at the end.
    snapshot_early_fraction: float = setting(0.1, **bounds(0, 1))
    snapshot_index: int = setting(0, **bounds(0))  # index of that sample in the validation split

    def _validate(self, where: str) -> None:
        for key in ("height", "width", "cityscapes_height", "cityscapes_width"):
            value = getattr(self, key)
            if value is not None and value % 32:
                raise ConfigError(
                    f"{where}.{key} = {value}: the image size must be a multiple of 32 "
                    f"(the encoder downsamples five times); try {max(32, round(value / 32) * 32)}"
                )
        if sorted(self.lr_milestones) != list(self.lr_milestones):
            raise ConfigError(f"{where}.lr_milestones = {self.lr_milestones}: must be increasing")
        fractions = self.lr_milestone_fractions
        if fractions is not None and (
                sorted(fractions) != list(fractions) or any(not 0 < f < 1 for f in fractions)):
            raise ConfigError(f"{where}.lr_milestone_fractions = {fractions}: must be increasing "
                              "fractions in (0, 1)")

    @property
    def draws_seed(self) -> int:
        """The seed of what training draws: ``data_seed``, or ``seed`` when it is unset."""
        return self.seed if self.data_seed is None else self.data_seed

    def milestones_from_fractions(self) -> list[int]:
        """``floor(f * epochs)`` for each fraction (at least 1), without repeats."""
        return sorted({max(1, int(f * self.epochs)) for f in self.lr_milestone_fractions or ()})


# --------------------------------------------------------------------------------------------
# Pretraining (dipe.pretrain): the encoder's neutral shared start for synthetic profiles
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PretrainConfig:
    # semantic segmentation of the KITTI training split's left frames (the world's truth labels)
    # at train.height x train.width; `python -m dipe pretrain` writes
    # <paths.runs>/<profile>/pretrain/encoder.pt, which train.weights may name
    # head: "skip", 1x1 class scores from each of the encoder's five features, summed (what is
    # learnt sits in the encoder); "decoder", the depth network's U-Net decoder with one class-score
    # head at full resolution, whose five levels are also written (decoder.pt, which
    # train.decoder_weights may name): every training then starts its depth decoder from them
    head: Literal["skip", "decoder"] = "skip"
    steps: int = setting(300, **bounds(1))
    batch_size: int = setting(8, **bounds(1))
    learning_rate: float = setting(1e-3, **bounds(0, lo_open=True))
    flip: bool = True
    seed: int = 0
    val_max_samples: int = setting(40, **bounds(1))  # validation frames for pixel accuracy / mean IoU
    log_every: int = setting(20, **bounds(1))


# --------------------------------------------------------------------------------------------
# Evaluation (dipe.evaluate)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class EvaluateConfig:
    min_depth: float = setting(1e-3, **bounds(0, lo_open=True))
    max_depth: float = setting(80.0, **bounds(0, lo_open=True))
    bootstrap_samples: int = setting(1000, **bounds(0))  # 0 disables the 95% intervals
    confidence: float = setting(0.95, **bounds(0, 1, lo_open=True, hi_open=True))
    flip_post_process: bool = False
    benchmark_scale_images: int = setting(1000, **bounds(1))  # per-image ratios whose median is the scale
    checkpoint: Literal["best", "last"] = "last"  # last: the authors' and Monodepth2's choice
    # Table VI's objects: "code" = labelIds 24-32 (the authors' evaluation), "text" = 24-33 (the paper)
    cityscapes_objects: Literal["code", "text"] = "code"


# --------------------------------------------------------------------------------------------
# The method (dipe.objective, dipe.nets): DiPE as the paper defines it.
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MethodConfig:
    multiscale: Literal["standard", "full_resolution", "weighted"] = "weighted"
    scale_factor: float = setting(0.25, **bounds(0, lo_open=True))  # f in w_r = f^r
    masks: list[str] = setting(["principled", "auto", "min_reprojection", "outlier"])
    # per_source (the authors') | per_sample_pooled: see PHOTOMETRIC_NORMALISATIONS
    photometric_normalisation: Literal["per_source", "per_sample_pooled"] = "per_source"
    outlier_lower: float = setting(1.0, **bounds(0))  # l: mu - l*sigma < P_s
    outlier_upper: float = setting(0.5, **bounds(0))  # u: P_s < mu + u*sigma
    frames: list[int] = setting([0, -1, 1])
    pose_input: Literal["pairs", "all"] = "pairs"
    supervision: Literal["mono", "stereo", "depth"] = "mono"
    # stereo training's baseline: monodepth2 = 0.1 (Monodepth2's convention; the evaluation
    # multiplies depth by STEREO_SCALE_FACTOR = 5.4), metric = the calibrated baseline (no factor)
    stereo_baseline: Literal["monodepth2", "metric"] = "monodepth2"
    dataset: Literal["kitti_eigen_zhou", "kitti_benchmark", "kitti_odometry", "cityscapes", "folder"] = (
        "kitti_eigen_zhou"
    )
    # calibrated: each sample's calibration; averaged: one K, focal lengths averaged, principal
    # point centred (Monodepth2 on KITTI); nominal: Cityscapes' fixed nominal K (the authors')
    intrinsics: Literal["calibrated", "averaged", "nominal"] = "calibrated"
    encoder_layers: Literal[18, 50] = 18
    alpha: float = setting(0.85, **bounds(0, 1))  # SSIM weight in PE
    photometric_weight: float = setting(1.0, **bounds(0))  # eta
    smoothness_weight: float = setting(1e-3, **bounds(0))  # lambda
    smoothness_scale_factor: float = setting(0.5, **bounds(0))  # e in e^r
    num_scales: int = setting(4, **bounds(1, 4))
    min_depth: float = setting(0.1, **bounds(0, lo_open=True))
    max_depth: float = setting(100.0, **bounds(0, lo_open=True))
    ordinal_bins: int = setting(80, **bounds(2))  # DORN-style SID bins (supervision: depth)
    label: str = ""  # how tables name the row, e.g. "Monodepth2-M (our re-implementation)"

    def _validate(self, where: str) -> None:
        for i, name in enumerate(self.masks):
            if name not in MASK_NAMES:
                raise ConfigError(
                    f"{where}.masks[{i}] = {name!r}: unknown mask" + _suggest(name, MASK_NAMES)
                )
        if len(set(self.masks)) != len(self.masks):
            raise ConfigError(f"{where}.masks = {self.masks}: a mask is listed twice")
        if "auto" in self.masks and "identity_automask" in self.masks:
            raise ConfigError(f"{where}.masks: 'auto' and 'identity_automask' are alternatives")
        if "identity_automask" in self.masks and sorted(self.masks) != [
                "identity_automask", "min_reprojection"]:
            raise ConfigError(
                f"{where}.masks = {self.masks}: 'identity_automask' is Monodepth2's loss (the "
                "mean of the per-pixel minimum) and goes with 'min_reprojection' only")
        if not self.frames or self.frames[0] != 0:
            raise ConfigError(f"{where}.frames = {self.frames}: the first frame must be 0 (target)")
        if len(set(self.frames)) != len(self.frames):
            raise ConfigError(f"{where}.frames = {self.frames}: a frame is listed twice")
        if self.supervision == "mono" and len(self.frames) < 2:
            raise ConfigError(
                f"{where}.frames = {self.frames}: monocular training needs the target 0 and at "
                "least one source frame"
            )
        if self.dataset == "folder" and self.intrinsics == "averaged":
            raise ConfigError(f"{where}: dataset 'folder' has one camera; use intrinsics: calibrated")
        if self.min_depth >= self.max_depth:
            raise ConfigError(
                f"{where}.min_depth = {self.min_depth} must be below max_depth = {self.max_depth}"
            )
        if self.intrinsics == "nominal" and self.dataset != "cityscapes":
            raise ConfigError(
                f"{where}.intrinsics = 'nominal': the nominal camera is Cityscapes'; dataset "
                f"{self.dataset!r} takes calibrated or averaged"
            )


@dataclass(frozen=True)
class PathsConfig:
    runs: str = "runs"  # runs/<profile>/<variant>/ : checkpoints, logs, snapshots
    results: str = "results"  # results/metrics, tables, figures


@dataclass(frozen=True)
class ProfileConfig:
    data: DataConfig = field(default_factory=DataConfig)
    synthetic: SyntheticConfig = field(default_factory=SyntheticConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    evaluate: EvaluateConfig = field(default_factory=EvaluateConfig)
    pretrain: PretrainConfig = field(default_factory=PretrainConfig)


@dataclass(frozen=True)
class Config:
    """The resolved configuration of one variant under one profile."""

    profile: str
    variant: str
    data: DataConfig
    synthetic: SyntheticConfig
    train: TrainConfig
    evaluate: EvaluateConfig
    method: MethodConfig
    paths: PathsConfig
    base_dir: str = "."  # the folder holding params.yaml; relative paths resolve against it
    pretrain: PretrainConfig = field(default_factory=PretrainConfig)

    @property
    def run_dir(self) -> Path:
        """``<base>/runs/<profile>/<variant>``: checkpoints, logs and snapshots of this run."""
        return Path(self.base_dir) / self.paths.runs / self.profile / self.variant

    @property
    def results_dir(self) -> Path:
        return Path(self.base_dir) / self.paths.results

    def resolve_path(self, path: str) -> Path:
        """``path`` as it is when absolute or without a ``base_dir``, else against ``base_dir``
        (a path in params.yaml)."""
        return Path(path) if Path(path).is_absolute() or self.base_dir is None else Path(self.base_dir) / path

    def data_path(self, name: str) -> Path:
        """Where dataset ``name`` lives (``kitti_raw``, ``splits``, ``cityscapes``, ...)."""
        return self.data.path(name, self.base_dir)

    @property
    def batch_size(self) -> int:
        """The batch size this variant trains with (full-resolution multi-scale uses its own)."""
        if self.method.multiscale == "full_resolution":
            return self.train.batch_size_full_resolution
        return self.train.batch_size


# --------------------------------------------------------------------------------------------
# Validation machinery: dict -> dataclass with clear errors.
# --------------------------------------------------------------------------------------------
def _suggest(name: str, options: typing.Iterable[str]) -> str:
    close = difflib.get_close_matches(str(name), list(options), n=1, cutoff=0.5)
    return f"; did you mean {close[0]!r}?" if close else f"; valid: {', '.join(map(str, options))}"


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _check_range(value: float, meta: Mapping[str, Any], where: str) -> None:
    lo, hi = meta.get("lo"), meta.get("hi")
    bad = (
        (lo is not None and (value <= lo if meta.get("lo_open") else value < lo))
        or (hi is not None and (value >= hi if meta.get("hi_open") else value > hi))
    )
    if bad:
        left = "(" if meta.get("lo_open") else "["
        right = ")" if meta.get("hi_open") else "]"
        lo_s = "-inf" if lo is None else lo
        hi_s = "inf" if hi is None else hi
        raise ConfigError(f"{where} = {value!r}: out of range, must be in {left}{lo_s}, {hi_s}{right}")


def _coerce(value: Any, tp: Any, where: str, meta: Mapping[str, Any]) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        return _coerce(value, inner[0], where, meta)
    if origin is Literal:
        if value not in args:
            raise ConfigError(f"{where} = {value!r}: must be one of {', '.join(map(repr, args))}"
                              + (_suggest(value, map(str, args)) if isinstance(value, str) else ""))
        return value
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where} = {value!r}: expected a mapping of {tp.__name__} settings")
        return _build(tp, value, where)
    if origin in (list, tuple):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where} = {value!r}: expected a list")
        return [_coerce(v, args[0], f"{where}[{i}]", {}) for i, v in enumerate(value)]
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {value!r}: expected true or false")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} = {value!r}: expected an integer")
        _check_range(value, meta, where)
        return value
    if tp is float:
        if isinstance(value, str):
            try:  # YAML reads "1e-4" as a string
                value = float(value)
            except ValueError:
                raise ConfigError(f"{where} = {value!r}: expected a number") from None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} = {value!r}: expected a number")
        value = float(value)
        if value != value:
            raise ConfigError(f"{where} = nan: expected a number")
        _check_range(value, meta, where)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {value!r}: expected a string")
        return value
    raise TypeError(f"unsupported config type {_type_name(tp)} at {where}")  # a bug, not bad input


def _build(cls: type, values: Mapping[str, Any], where: str) -> Any:
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    kwargs = {}
    for key, value in values.items():
        if key not in fields:
            raise ConfigError(f"unknown key {key!r} in {where or 'params.yaml'}" + _suggest(key, fields))
        kwargs[key] = _coerce(value, hints[key], f"{where}.{key}" if where else key,
                              fields[key].metadata)
    obj = cls(**kwargs)
    check = getattr(obj, "_validate", None)
    if check is not None:
        check(where)
    return obj


def to_dict(obj: Any) -> Any:
    """A plain (YAML/JSON-ready) dict of a config dataclass."""
    return dataclasses.asdict(obj) if dataclasses.is_dataclass(obj) else obj


def _merge(base: dict, override: Mapping[str, Any]) -> dict:
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


# --------------------------------------------------------------------------------------------
# Public entry points
# --------------------------------------------------------------------------------------------
_TOP_KEYS = ("profile", "profiles", "method", "variants", "paths", "pipeline")
# the evaluation protocols (dipe.evaluate.run.PROTOCOLS; a test keeps the two equal)
PIPELINE_PROTOCOLS = ("eigen", "benchmark", "regions", "cityscapes", "odometry")


def load_params(path: str | Path = "params.yaml") -> dict:
    """Read ``params.yaml`` as a dict, with a clear error if it is missing or not YAML."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such parameters file (run from the repository root)")
    try:
        params = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML: {err}") from None
    if not isinstance(params, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    for key in params:
        if key not in _TOP_KEYS:
            raise ConfigError(f"unknown key {key!r} at the top level of {path}" + _suggest(key, _TOP_KEYS))
    try:
        pipeline_evaluations(params)
        pipeline_replicates(params)
        pipeline_training(params)
    except ConfigError as err:
        raise ConfigError(f"{path}: {err}") from None
    return params


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"train.epochs=3"`` → (["train", "epochs"], 3); the value is parsed as YAML."""
    if "=" not in text:
        raise ConfigError(f"override {text!r}: expected key.sub=value")
    key, raw = text.split("=", 1)
    return key.strip().split("."), yaml.safe_load(raw)


def list_variants(params: Mapping[str, Any]) -> list[str]:
    return list((params.get("variants") or {}).keys())


def _variant_list(names: Any, where: str, known: typing.Sequence[str]) -> list[str]:
    """``names`` checked as a list of variant names from ``known``, each once;
    errors name ``where`` (the params.yaml key) and the offending value."""
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise ConfigError(f"{where}: expected a list of variant names, got {names!r}")
    for name in names:
        if name not in known:
            raise ConfigError(f"{where}: unknown variant {name!r}" + _suggest(name, known))
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ConfigError(f"{where}: variant(s) listed twice: " + ", ".join(repeated))
    return list(names)


def pipeline_evaluations(params: Mapping[str, Any]) -> dict[str, list[str]]:
    """``pipeline.evaluate`` of params.yaml: protocol -> the variants evaluated under it.

    Every protocol must be one of :data:`PIPELINE_PROTOCOLS` and every variant a key of
    ``variants``; a list may not repeat a name. Errors name the key and the value."""
    block = params.get("pipeline")
    if block is None:
        return {}
    if not isinstance(block, Mapping):
        raise ConfigError("pipeline: expected a mapping with the key 'evaluate'")
    for key in block:
        if key not in ("train", "evaluate", "replicates"):
            raise ConfigError(f"unknown key {key!r} in pipeline"
                              + _suggest(key, ("train", "evaluate", "replicates")))
    evaluate = block.get("evaluate") or {}
    if not isinstance(evaluate, Mapping):
        raise ConfigError("pipeline.evaluate: expected a mapping protocol -> list of variants")
    known = list_variants(params)
    out: dict[str, list[str]] = {}
    for protocol, names in evaluate.items():
        if protocol not in PIPELINE_PROTOCOLS:
            raise ConfigError(f"unknown protocol {protocol!r} in pipeline.evaluate"
                              + _suggest(str(protocol), PIPELINE_PROTOCOLS))
        out[str(protocol)] = _variant_list(names, f"pipeline.evaluate.{protocol}", known)
    return out


def pipeline_replicates(params: Mapping[str, Any]) -> dict[str, list[str]]:
    """``pipeline.replicates``: variant -> the variants that repeat it with other seeds (each
    a variant of its own, e.g. ``dipe_seed1: {label: DiPE, train: {seed: 1}}``). Every name
    must be a variant; a replicate may not be a base or repeat. Errors name key and value."""
    block = (params.get("pipeline") or {}).get("replicates") or {}
    if not isinstance(block, Mapping):
        raise ConfigError("pipeline.replicates: expected a mapping variant -> list of variants")
    known = list_variants(params)
    seen: set[str] = set()
    out: dict[str, list[str]] = {}
    for base, names in block.items():
        if base not in known:
            raise ConfigError(f"pipeline.replicates: unknown variant {base!r}" + _suggest(str(base), known))
        for name in _variant_list(names, f"pipeline.replicates.{base}", known):
            if name in seen or name in block or name == base:
                raise ConfigError(f"pipeline.replicates.{base}: {name!r} is already a base or "
                                  "a replicate")
            seen.add(name)
        out[str(base)] = list(names)
    return out


def pipeline_training(params: Mapping[str, Any]) -> list[str]:
    """``pipeline.train``: the variants ``dvc repro`` trains, each once. Every name must be a
    variant, listed once; every variant that ``pipeline.evaluate`` or ``pipeline.replicates``
    names must be trained. Variants outside it (``own_folder``: your own data) are trained by
    hand. Errors name the key and the value."""
    block = params.get("pipeline") or {}
    names = block.get("train") if isinstance(block, Mapping) else None
    if names is None:
        return []
    names = _variant_list(names, "pipeline.train", list_variants(params))
    needed = {n for listed in pipeline_evaluations(params).values() for n in listed}
    for base, reps in pipeline_replicates(params).items():
        needed.update([base, *reps])
    untrained = sorted(needed - set(names))
    if untrained:
        raise ConfigError("pipeline.train: evaluated but not trained by the pipeline: "
                          + ", ".join(untrained) + " (add them to pipeline.train)")
    return list(names)


def _train_by_profile(block: Any, variant: str, profile: str, profiles: Mapping[str, Any]) -> dict[str, Any]:
    """``variants.<variant>.train_by_profile.<profile>``: the variant's own training settings
    under one profile (e.g. a row that needs another rate in a short run), checked: every key
    must be a profile, every value a mapping of ``train`` keys."""
    if block is None:
        return {}
    where = f"variants.{variant}.train_by_profile"
    if not isinstance(block, Mapping):
        raise ConfigError(f"{where}: expected a mapping profile -> train settings")
    for name, entry in block.items():
        if name not in profiles:
            raise ConfigError(f"{where}: {name!r} is not a profile under 'profiles'" + _suggest(str(name), profiles))
        if not isinstance(entry, Mapping):
            raise ConfigError(f"{where}.{name}: expected a mapping of train settings")
        _build(TrainConfig, entry, f"{where}.{name}")
    return dict(block.get(profile) or {})


def variant_train_by_profile(params: Mapping[str, Any], variant: str, profile: str) -> dict[str, Any]:
    """The training settings ``variants.<variant>.train_by_profile.<profile>`` of ``params``
    (params.yaml as loaded), checked as :func:`resolve` checks them; {} where there are none."""
    block = ((params.get("variants") or {}).get(variant) or {}).get("train_by_profile")
    return _train_by_profile(block, variant, profile, params.get("profiles") or {})


def resolve(
    params: Mapping[str, Any],
    variant: str = "dipe",
    profile: str | None = None,
    overrides: typing.Sequence[str] = (),
    base_dir: str | Path = ".",
) -> Config:
    """Resolve one variant under one profile into a validated :class:`Config`.

    ``overrides`` are ``section.key=value`` strings applied last, where section is one of
    ``data``, ``synthetic``, ``train``, ``evaluate``, ``method``, ``paths``.
    """
    profiles = params.get("profiles") or {}
    profile = profile or params.get("profile") or "mini"
    if profile not in profiles:
        raise ConfigError(f"profile {profile!r} is not defined under 'profiles' in params.yaml"
                          + _suggest(profile, profiles))
    variants = params.get("variants") or {}
    if variant not in variants:
        raise ConfigError(f"variant {variant!r} is not defined under 'variants' in params.yaml"
                          + _suggest(variant, variants))

    profile_block = dict(profiles[profile] or {})
    for key in profile_block:
        if key not in ("data", "synthetic", "train", "evaluate", "pretrain"):
            raise ConfigError(f"unknown key {key!r} in profiles.{profile}"
                              + _suggest(key, ("data", "synthetic", "train", "evaluate", "pretrain")))
    method = dict(params.get("method") or {})
    variant_block = dict(variants[variant] or {})
    train = dict(profile_block.get("train") or {})
    if "train" in variant_block:
        vt = variant_block.pop("train") or {}
        if not isinstance(vt, Mapping):
            raise ConfigError(f"variants.{variant}.train: expected a mapping")
        train = _merge(train, vt)
    by_profile = _train_by_profile(variant_block.pop("train_by_profile", None), variant, profile, profiles)
    train = _merge(train, by_profile)
    # validate the variant's own keys first, so its errors say where they are
    _build(MethodConfig, variant_block, f"variants.{variant}")
    _build(MethodConfig, method, "method")
    method = _merge(method, variant_block)

    sections: dict[str, Any] = {
        "data": dict(profile_block.get("data") or {}),
        "synthetic": dict(profile_block.get("synthetic") or {}),
        "train": train,
        "evaluate": dict(profile_block.get("evaluate") or {}),
        "pretrain": dict(profile_block.get("pretrain") or {}),
        "method": method,
        "paths": dict(params.get("paths") or {}),
    }
    wheres = {k: f"profiles.{profile}.{k}" for k in ("data", "synthetic", "train", "evaluate", "pretrain")}
    wheres.update(method=f"method+variants.{variant}", paths="paths")
    for text in overrides:
        keys, value = parse_override(text)
        if keys[0] not in sections:
            raise ConfigError(f"override {text!r}: unknown section {keys[0]!r}" + _suggest(keys[0], sections))
        node = sections[keys[0]]
        for k in keys[1:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
        wheres[keys[0]] = f"override {keys[0]}"
    classes = {"data": DataConfig, "synthetic": SyntheticConfig, "train": TrainConfig,
               "evaluate": EvaluateConfig, "pretrain": PretrainConfig, "method": MethodConfig,
               "paths": PathsConfig}
    built = {name: _build(cls, sections[name], wheres[name]) for name, cls in classes.items()}
    if built["train"].lr_milestone_fractions is not None:  # one schedule for every profile
        built["train"] = dataclasses.replace(
            built["train"], lr_milestones=built["train"].milestones_from_fractions())
    if built["method"].dataset == "cityscapes":  # one place decides the Cityscapes input size
        t = built["train"]
        built["train"] = dataclasses.replace(
            t, height=t.cityscapes_height or t.height, width=t.cityscapes_width or t.width)
    return Config(profile=profile, variant=variant, base_dir=str(base_dir), **built)


def load_config(
    variant: str = "dipe",
    profile: str | None = None,
    overrides: typing.Sequence[str] = (),
    params_path: str | Path = "params.yaml",
) -> Config:
    """Read ``params.yaml`` and resolve ``variant``; relative paths resolve beside the file."""
    params_path = Path(params_path)
    params = load_params(params_path)
    return resolve(params, variant, profile, overrides, base_dir=params_path.resolve().parent)


def validate_all(params: Mapping[str, Any]) -> list[Config]:
    """Resolve every variant under every profile; raises on the first problem."""
    return [
        resolve(params, variant, profile)
        for profile in (params.get("profiles") or {})
        for variant in list_variants(params)
    ]


def find_repo_root(start: str | Path | None = None) -> Path:
    """The nearest folder at or above ``start`` (default: the working directory) that holds
    ``params.yaml``; notebooks use it so they run from any working directory."""
    here = Path(start or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "params.yaml").is_file():
            return folder
    raise ConfigError(f"no params.yaml in {here} or any folder above it")
