"""The settings of ``params.yaml`` as frozen dataclasses: one per section, a comment per field.

A field's default is the value a profile or variant that does not name it gets; ``setting(...)``
adds its allowed range (checked by :mod:`dipe.config.coerce`). ``_validate`` methods hold the rules
that tie one section's fields together.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Optional

from dipe.config.coerce import bounds, setting
from dipe.config.errors import ConfigError
from dipe.config.masks import check_masks

Dataset = Literal["kitti_eigen_zhou", "kitti_benchmark", "kitti_odometry", "cityscapes", "folder"]
"""What ``method.dataset`` may name: the training data."""

PhotometricNormalisation = Literal["per_source", "per_sample_pooled"]
"""How the masked photometric term is normalised (``dipe.objective``): ``per_source``, the
authors' (each source map over the whole batch, sources summed); ``per_sample_pooled``, one count
over all source maps of a sample, then the batch mean."""

DATASETS: tuple[str, ...] = typing.get_args(Dataset)
PHOTOMETRIC_NORMALISATIONS: tuple[str, ...] = typing.get_args(PhotometricNormalisation)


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
    root: str = "data/synthetic/mini"  # the folder the datasets below are relative to
    synthetic: bool = True  # True: `dipe synth` writes the world into `root`
    kitti_raw: str = "kitti_raw"  # <date>/<date>_drive_<n>_sync/image_02/data/...
    kitti_depth: str = "kitti_depth"  # data_depth_annotated/, depth_selection/
    kitti_odometry: str = "kitti_odometry"  # sequences/NN/..., poses/NN.txt
    cityscapes: str = "cityscapes"  # leftImg8bit_sequence/, disparity/, camera/, gtFine/
    splits: str = "splits"  # <split>/{train,val,test}_files.txt
    motion_labels: str = "motion_labels"  # eigen/<index:03d>.png, the paper's encoding
    truth: str = "truth"  # the synthetic world's dense truth (kitti_raw/<drive>.npz: semantic, depth)
    image_ext: Literal[".png", ".jpg"] = ".png"  # the KITTI frames' file extension
    num_workers: int = setting(0, **bounds(0))  # data-loader worker processes (0: in the main process)
    # memory per dataset for frames decoded and resized once (dipe.data.frame_cache; shared out
    # among the workers; the items are the same bytes with or without it; 0: off)
    frame_cache_mib: float = setting(512.0, **bounds(0))
    folder: FolderDataConfig = field(default_factory=FolderDataConfig)  # your own camera (method.dataset: folder)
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
    train_drives: int = setting(4, **bounds(1))  # drives per split
    val_drives: int = setting(1, **bounds(1))
    test_drives: int = setting(2, **bounds(1))
    frames_per_drive: int = setting(60, **bounds(5))  # frames of each drive
    test_frames_per_drive: int = setting(10, **bounds(1))  # Eigen-like test frames drawn per test drive
    benchmark_val_frames: int = setting(40, **bounds(1))  # "1000" in the real val_selection_cropped
    frame_rate: float = setting(10.0, **bounds(0, lo_open=True))  # Hz
    ego_speed: float = setting(10.0, **bounds(0, lo_open=True))  # mean m/s (KITTI: about 1 m per frame)
    velodyne_step_deg: float = setting(0.5, **bounds(0.05, 5.0))  # horizontal step of the 64-beam scan
    velodyne_sector_deg: float = setting(110.0, **bounds(10.0, 360.0))  # scanned sector around forward
    # the splits whose drives hold at least one agent of every motion pattern (each placed in view
    # at a random moment): a small world's test split then has every pattern, at the price of
    # shares far above KITTI's; [] leaves every drive's traffic to the densities of `agents`
    pattern_guarantee: list[Literal["train", "val", "test"]] = setting(["val", "test"])


@dataclass(frozen=True)
class OdometryWorldConfig:
    sequences: int = setting(11, **bounds(11, 22))  # 00-10 have poses, as in KITTI
    frames_per_sequence: int = setting(60, **bounds(5))  # frames of each odometry sequence
    width: int = setting(1241, **bounds(32))  # image size of the odometry sequences
    height: int = setting(376, **bounds(32))
    frame_rate: float = setting(10.0, **bounds(0, lo_open=True))
    ego_speed: float = setting(10.0, **bounds(0, lo_open=True))
    sharp_turns: float = setting(0.7, **bounds(0, 1))  # probability that a bend is a ~90 degree turn


@dataclass(frozen=True)
class CityscapesWorldConfig:
    width: int = setting(2048, **bounds(32))  # image size of the Cityscapes snippets
    height: int = setting(1024, **bounds(32))  # the bottom quarter shows the ego vehicle's hood
    train_cities: int = setting(2, **bounds(1))  # cities per split
    val_cities: int = setting(1, **bounds(1))  # the paper's validation = official test set
    test_cities: int = setting(1, **bounds(1))  # the paper's test = official validation set
    snippets_per_city: int = setting(4, **bounds(1))  # 30-frame snippets per city (20th annotated)
    frame_rate: float = setting(17.0, **bounds(0, lo_open=True))  # Hz
    ego_speed: float = setting(8.0, **bounds(0, lo_open=True))  # mean m/s


@dataclass(frozen=True)
class AgentsConfig:
    """Agent densities: expected count per 100 m of the road the ego sees during a drive
    (similar: per 100 m ahead of the ego; crossing: per side street passed; parked: per 100 m of
    each parking lane). The drives of ``kitti.pattern_guarantee`` (and Cityscapes' validation
    and test snippets) get at least one agent of every motion pattern."""

    similar: float = setting(1.5, **bounds(0))  # ahead in the ego lane at about ego speed
    oncoming: float = setting(2.0, **bounds(0))  # in the other lane, towards the ego
    crossing: float = setting(1.0, **bounds(0))  # on side streets, crossing in front of the ego
    slow: float = setting(1.0, **bounds(0))  # crawling along the parking lanes
    pedestrians: float = setting(4.0, **bounds(0))  # walking along the pavements and crossings
    cyclists: float = setting(1.0, **bounds(0))
    parked: float = setting(8.0, **bounds(0))  # static, labelled background
    jam_probability: float = setting(0.2, **bounds(0, 1))  # a drive's oncoming lane is a slow queue
    # the mean gap (m) of a vehicle ahead in the ego lane, drawn uniformly in this range: near ones
    # fill much of the image (a bus at 9 m: half of it)
    similar_gap: list[float] = setting([9.0, 40.0])

    def _validate(self, where: str) -> None:
        gap = self.similar_gap
        if len(gap) != 2 or not 0 < gap[0] <= gap[1]:
            raise ConfigError(f"{where}.similar_gap = {gap}: expected [nearest, farthest] in metres, "
                              "0 < nearest <= farthest")


@dataclass(frozen=True)
class RealismConfig:
    exposure_jitter: float = setting(0.05, **bounds(0, 1))  # std of the log gain; drifts from frame to frame
    noise_std: float = setting(0.006, **bounds(0, 1))  # sensor noise, fraction of full scale
    blur_sigma: float = setting(0.5, **bounds(0, 5))  # optical blur, pixels
    jpeg_quality: int = setting(0, **bounds(0, 100))  # >0: frames carry JPEG artefacts of that quality


@dataclass(frozen=True)
class SyntheticConfig:
    seed: int = 0  # the world's draws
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
    height: int = setting(192, **bounds(32, doc="network input height, a multiple of 32"))  # network input size
    width: int = setting(640, **bounds(32, doc="network input width, a multiple of 32"))
    epochs: int = setting(20, **bounds(1))  # training epochs
    steps_per_epoch: Optional[int] = setting(None, **bounds(1))  # None: one pass over the split
    batch_size: int = setting(16, **bounds(1))  # samples per optimisation step
    batch_size_full_resolution: int = setting(12, **bounds(1))  # the paper's batch for that scheme
    # Cityscapes variants train at their own size (paper: 512x192); None: height/width above
    cityscapes_height: Optional[int] = setting(None, **bounds(32, doc="a multiple of 32"))
    cityscapes_width: Optional[int] = setting(None, **bounds(32, doc="a multiple of 32"))
    learning_rate: float = setting(1e-4, **bounds(0, lo_open=True))  # Adam's rate before the first milestone
    lr_milestones: list[int] = setting([15, 18])  # epochs after which lr is multiplied by lr_gamma
    # milestones as fractions of `epochs` (floor(f * epochs)); when set they replace
    # lr_milestones, so one schedule (e.g. Monodepth2's step at 15 of 20: [0.75]) scales with
    # every profile's epochs
    lr_milestone_fractions: Optional[list[float]] = None
    lr_gamma: float = setting(0.2, **bounds(0, 1, lo_open=True))  # the rate's factor at each milestone
    weights: str = "imagenet"  # imagenet | scratch | <path to a torchvision-layout state dict>
    # the depth decoder's five levels (not its heads): None, PyTorch's default initialisation
    # (the authors'); or the stages file that `python -m dipe pretrain` writes with
    # pretrain.head: decoder (<paths.runs>/<profile>/pretrain/decoder.pt)
    decoder_weights: Optional[str] = None
    outlier_warmup_steps: int = setting(0, **bounds(0))  # steps before the outlier mask switches on
    # the untrained depth network's depth, in its units (dipe.nets.DepthNet.start_at_depth): None
    # keeps PyTorch's default head biases, a depth near 0.2 everywhere (the authors'); a stereo row
    # trained from scratch needs a depth its fixed baseline can warp (README's mini section)
    initial_depth: Optional[float] = setting(None, **bounds(0, lo_open=True))
    # linear learning-rate warm-up over the first N optimisation steps (0: none, the authors'
    # code); step k (0-based) uses learning_rate(epoch) * (k + 1) / N
    lr_warmup_steps: int = setting(0, **bounds(0))
    val_fraction: float = setting(0.1, **bounds(0, 1, lo_open=True))  # the paper's 432 of 4,424
    val_max_samples: Optional[int] = setting(None, **bounds(1))  # validation samples, evenly spread (None: all)
    seed: int = 0  # the networks' initial weights (and the draws below, unless data_seed is set)
    # what training draws: the sample order, the augmentation (flips, colour jitter) and the
    # identity automask's tie-breaking noise; None: `seed`. Set apart from `seed` to tell what a
    # seed's initial weights do from what its draws do (README, "How mini starts and learns")
    data_seed: Optional[int] = None
    deterministic: bool = True  # PyTorch's deterministic algorithms
    # the networks' arithmetic (dipe.train.precision): fp32, as Monodepth2 and the authors train;
    # bf16, autocast over the depth and pose networks (their outputs, the objective, the outlier
    # band's statistics, the losses and Adam's state stay float32; checkpoints are float32). bf16
    # is fast where the CPU or GPU has it natively (AVX512-BF16 or AMX with DIPE_KERNELS=native;
    # CUDA Ampere and later) and emulated, slower, elsewhere
    precision: Literal["fp32", "bf16"] = "fp32"
    channels_last: bool = False  # the networks' activations and weights in NHWC memory order
    # intra-op threads of one CPU training (None: the usable cores, shared among torchrun's local
    # ranks). A fixed count makes the numbers independent of how many trainings share the
    # machine (`python -m dipe repro --jobs`): float sums are ordered by the thread count.
    cpu_threads: Optional[int] = setting(None, **bounds(1))
    jitter: bool = True  # colour-jitter augmentation
    flip: bool = True  # horizontal-flip augmentation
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
    steps: int = setting(300, **bounds(1))  # optimisation steps
    batch_size: int = setting(8, **bounds(1))  # samples per step
    learning_rate: float = setting(1e-3, **bounds(0, lo_open=True))  # the optimiser's rate
    flip: bool = True
    seed: int = 0
    val_max_samples: int = setting(40, **bounds(1))  # validation frames for pixel accuracy / mean IoU
    log_every: int = setting(20, **bounds(1))  # steps between curve points


# --------------------------------------------------------------------------------------------
# Evaluation (dipe.evaluate)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class EvaluateConfig:
    min_depth: float = setting(1e-3, **bounds(0, lo_open=True))  # depths are clipped to
    max_depth: float = setting(80.0, **bounds(0, lo_open=True))  # [min_depth, max_depth] when evaluated
    bootstrap_samples: int = setting(1000, **bounds(0))  # 0 disables the 95% intervals
    confidence: float = setting(0.95, **bounds(0, 1, lo_open=True, hi_open=True))  # level of the bootstrap intervals
    flip_post_process: bool = False  # average with the flipped image's prediction (Monodepth's)
    benchmark_scale_images: int = setting(1000, **bounds(1))  # per-image ratios whose median is the scale
    checkpoint: Literal["best", "last"] = "last"  # last: the authors' and Monodepth2's choice
    # Table VI's objects: "code" = labelIds 24-32 (the authors' evaluation), "text" = 24-33 (the paper)
    cityscapes_objects: Literal["code", "text"] = "code"


# --------------------------------------------------------------------------------------------
# The method (dipe.objective, dipe.nets): DiPE as the paper defines it.
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MethodConfig:
    multiscale: Literal["standard", "full_resolution", "weighted"] = "weighted"  # the multi-scale scheme (Sec. III-B)
    scale_factor: float = setting(0.25, **bounds(0, lo_open=True))  # f in w_r = f^r
    # the photometric loss's masks (dipe.config.masks): principled, auto, min_reprojection,
    # outlier (DiPE's four); identity_automask (Monodepth2's loss, with min_reprojection only);
    # oracle (leaves out the synthetic world's truly moving and truly occluded pixels: only under a
    # profile with data.synthetic and synthetic.truth true, and not with identity_automask)
    masks: list[str] = setting(["principled", "auto", "min_reprojection", "outlier"])
    # per_source (the authors') | per_sample_pooled: see PhotometricNormalisation
    photometric_normalisation: PhotometricNormalisation = "per_source"
    outlier_lower: float = setting(1.0, **bounds(0))  # l: mu - l*sigma < P_s
    outlier_upper: float = setting(0.5, **bounds(0))  # u: P_s < mu + u*sigma
    frames: list[int] = setting([0, -1, 1])  # target 0, then the source frames' offsets
    pose_input: Literal["pairs", "all"] = "pairs"  # the pose network sees target-source pairs, or all frames
    supervision: Literal["mono", "stereo", "depth"] = "mono"  # what trains the depth
    # stereo training's baseline: monodepth2 = 0.1 (Monodepth2's convention; the evaluation
    # multiplies depth by STEREO_SCALE_FACTOR = 5.4), metric = the calibrated baseline (no factor)
    stereo_baseline: Literal["monodepth2", "metric"] = "monodepth2"
    dataset: Dataset = "kitti_eigen_zhou"  # the training data (dipe.data)
    # calibrated: each sample's calibration; averaged: one K, focal lengths averaged, principal
    # point centred (Monodepth2 on KITTI); nominal: Cityscapes' fixed nominal K (the authors')
    intrinsics: Literal["calibrated", "averaged", "nominal"] = "calibrated"
    encoder_layers: Literal[18, 50] = 18  # ResNet depth of the encoders
    alpha: float = setting(0.85, **bounds(0, 1))  # SSIM weight in PE
    photometric_weight: float = setting(1.0, **bounds(0))  # eta
    smoothness_weight: float = setting(1e-3, **bounds(0))  # lambda
    smoothness_scale_factor: float = setting(0.5, **bounds(0))  # e in e^r
    num_scales: int = setting(4, **bounds(1, 4))  # scales of the disparity pyramid
    min_depth: float = setting(0.1, **bounds(0, lo_open=True))  # the depth range a disparity
    max_depth: float = setting(100.0, **bounds(0, lo_open=True))  # of 0..1 maps to
    ordinal_bins: int = setting(80, **bounds(2))  # DORN-style SID bins (supervision: depth)
    label: str = ""  # how tables name the row, e.g. "Monodepth2-M (our re-implementation)"

    def _validate(self, where: str) -> None:
        check_masks(self.masks, where)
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
    """The sections one profile of params.yaml holds (their names: :data:`PROFILE_SECTIONS`)."""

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



PROFILE_SECTIONS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(ProfileConfig))
"""The sections a profile of ``params.yaml`` holds: data, synthetic, train, evaluate, pretrain."""

SECTIONS: tuple[str, ...] = (*PROFILE_SECTIONS, "method", "paths")
"""Every section of a resolved :class:`Config`, in the order they are checked."""
