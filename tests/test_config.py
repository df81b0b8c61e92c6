"""dipe.config: profiles and variants resolve as documented; bad input gives errors that name it."""

from __future__ import annotations

import copy
import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from dipe.config import ConfigError, load_config, load_params, resolve, validate_all, variant_train_by_profile
from dipe.train.state import code_fingerprint

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def params() -> dict:
    return load_params(REPO / "params.yaml")


def test_every_variant_resolves_under_every_profile(params):
    configs = validate_all(params)
    # except the oracle mask off the synthetic world: an error where it is run
    oracle = [v for v, block in params["variants"].items() if "oracle" in (block or {}).get("masks", [])]
    real = [p for p in params["profiles"] if not load_config("dipe", p, params_path=REPO / "params.yaml").data.synthetic]
    assert oracle == ["dipe_oracle_mask"] and real == ["paper"]
    assert len(configs) == len(params["profiles"]) * len(params["variants"]) - len(real) * len(oracle)
    assert ("paper", "dipe_oracle_mask") not in {(c.profile, c.variant) for c in configs}
    with pytest.raises(ConfigError, match="oracle mask needs the synthetic world's truth"):
        resolve(params, "dipe_oracle_mask", "paper")


def test_a_seed_run_is_its_variant_with_that_seed(params):
    run = resolve(params, "baseline2_weighted_seed7", "mini")
    base = resolve(params, "baseline2_weighted", "mini")
    assert run.train.seed == 7 and base.train.seed == 0
    assert run.method == base.method and run.variant == "baseline2_weighted_seed7"
    assert str(run.run_dir).endswith("runs/mini/baseline2_weighted_seed7")
    # an explicit variant of that name wins; a seed run of an unknown variant is named
    assert resolve(params, "dipe_seed1", "mini").train.seed == 1
    explicit = {**params, "variants": {**params["variants"], "dipe_seed1": {"label": "DiPE", "train": {"seed": 5}}}}
    assert resolve(explicit, "dipe_seed1", "mini").train.seed == 5
    with pytest.raises(ConfigError, match="'dipx_seed2' is not defined .* seed run"):
        resolve(params, "dipx_seed2", "mini")


def test_dipe_is_the_paper_method(params):
    m = resolve(params, "dipe", "paper").method
    assert m.multiscale == "weighted" and m.scale_factor == 0.25
    assert m.masks == ["principled", "auto", "min_reprojection", "outlier"]
    assert (m.outlier_lower, m.outlier_upper) == (1.0, 0.5)
    assert (m.photometric_weight, m.smoothness_weight, m.smoothness_scale_factor) == (1.0, 1e-3, 0.5)
    assert m.frames == [0, -1, 1] and m.alpha == 0.85
    assert (m.min_depth, m.max_depth) == (0.1, 100.0)


def test_paper_profile_training_settings(params):
    cfg = resolve(params, "dipe", "paper")
    t = cfg.train
    assert (t.height, t.width, t.epochs, t.batch_size) == (192, 640, 20, 16)
    assert t.learning_rate == 1e-4 and t.lr_milestones == [15, 18] and t.lr_gamma == 0.2
    assert cfg.batch_size == 16
    # full-resolution multi-scale trains with the paper's smaller batch
    assert resolve(params, "baseline2_fullres", "paper").batch_size == 12


def test_cityscapes_variants_train_at_their_own_size(params):
    assert (resolve(params, "cs_dipe", "paper").train.width, resolve(params, "cs_dipe", "paper").train.height) == (512, 192)
    assert resolve(params, "dipe", "paper").train.width == 640
    # without a Cityscapes size the profile's size applies
    assert resolve(params, "cs_dipe", "mini").train.width == resolve(params, "dipe", "mini").train.width
    with pytest.raises(ConfigError, match="cityscapes_width = 500: the image size must be a multiple of 32"):
        resolve(params, "cs_dipe", "paper", overrides=["train.cityscapes_width=500"])


def test_variant_overrides_only_what_it_names(params):
    base = resolve(params, "dipe", "mini").method
    ablation = resolve(params, "baseline2_weighted", "mini").method
    assert ablation.masks == ["principled", "auto", "min_reprojection"]
    for name in ("multiscale", "scale_factor", "frames", "supervision", "dataset"):
        assert getattr(ablation, name) == getattr(base, name)


def test_variant_train_block_and_cli_overrides(params):
    p = copy.deepcopy(params)
    p["variants"]["long"] = {"train": {"epochs": 7}}
    cfg = resolve(p, "long", "smoke", overrides=["method.scale_factor=0.5", "train.batch_size=3"])
    assert cfg.train.epochs == 7 and cfg.train.batch_size == 3 and cfg.method.scale_factor == 0.5
    # the smoke profile's other settings survive
    assert cfg.train.height == p["profiles"]["smoke"]["train"]["height"]


def test_train_by_profile_applies_under_its_profile_only(params):
    p = copy.deepcopy(params)
    p["variants"]["long"] = {"train": {"epochs": 7, "learning_rate": 3e-4},
                             "train_by_profile": {"smoke": {"learning_rate": 9e-4}}}
    smoke = resolve(p, "long", "smoke")
    assert smoke.train.learning_rate == 9e-4 and smoke.train.epochs == 7  # above the variant's train
    assert resolve(p, "long", "smoke", overrides=["train.learning_rate=5e-4"]).train.learning_rate == 5e-4
    assert resolve(p, "long", "mini").train.learning_rate == 3e-4  # another profile: untouched
    assert resolve(p, "long", "mini").method == resolve(p, "dipe", "mini").method
    assert variant_train_by_profile(p, "long", "smoke") == {"learning_rate": 9e-4}
    assert variant_train_by_profile(p, "long", "mini") == {} == variant_train_by_profile(p, "dipe", "smoke")


def test_every_study_run_with_the_outlier_mask_waits_as_minis_do(params):
    """The study's rows with the outlier mask, on its world and on each dose-response world, wait
    mini's warm-up (from step 0 the study's DiPE seed 1 failed); a new world profile or a new
    paired row cannot silently go back to step 0."""
    warmup = resolve(params, "dipe", "mini").train.outlier_warmup_steps
    study = params["study"]
    rows = [*study["paired"], *study["single"]]
    profiles = ["study", *study["worlds"]["profiles"]]
    checked = 0
    for profile in profiles:
        for row in rows:
            cfg = resolve(params, f"{row}_seed1", profile)
            if "outlier" in cfg.method.masks:
                assert cfg.train.outlier_warmup_steps == warmup == 24, (profile, row)
                checked += 1
    assert checked == len(profiles)  # DiPE on each: the one study row with the outlier mask

@pytest.mark.parametrize("block, expected", [
    ({"smok": {"epochs": 3}}, r"variants\.dipe\.train_by_profile: 'smok' is not a profile.*did you mean 'smoke'\?"),
    ({"smoke": {"epoch": 3}}, r"unknown key 'epoch' in variants\.dipe\.train_by_profile\.smoke; did you mean 'epochs'\?"),
    ({"smoke": {"epochs": "many"}}, r"variants\.dipe\.train_by_profile\.smoke\.epochs"),
    ({"smoke": [1]}, r"variants\.dipe\.train_by_profile\.smoke: expected a mapping"),
    (["smoke"], r"variants\.dipe\.train_by_profile: expected a mapping"),
])
def test_train_by_profile_errors_name_where(params, block, expected):
    p = copy.deepcopy(params)
    p["variants"]["dipe"]["train_by_profile"] = block
    with pytest.raises(ConfigError, match=expected):
        resolve(p, "dipe", "mini")  # checked whichever profile is resolved


def test_resolve_path_against_base_dir(params, tmp_path):
    cfg = resolve(params, "dipe", "mini", base_dir=tmp_path)
    assert cfg.resolve_path("runs/x.pt") == tmp_path / "runs/x.pt"
    assert cfg.resolve_path("/abs/x.pt") == Path("/abs/x.pt")
    assert dataclasses.replace(cfg, base_dir=None).resolve_path("runs/x.pt") == Path("runs/x.pt")


def test_code_fingerprint_covers_the_synthetic_worlds_manifest(params, tmp_path):
    p = copy.deepcopy(params)
    p["profiles"]["mini"]["data"]["root"] = "world"
    cfg = resolve(p, "dipe", "mini", base_dir=tmp_path)  # data.root resolves beside params.yaml
    without = code_fingerprint(cfg)
    (tmp_path / "world").mkdir()
    (tmp_path / "world" / "synthetic_manifest.json").write_text('{"seed": 0}')
    first = code_fingerprint(cfg)
    (tmp_path / "world" / "synthetic_manifest.json").write_text('{"seed": 1}')
    assert len({without, first, code_fingerprint(cfg)}) == 3


def test_code_fingerprint_is_the_training_code_the_pipelines_training_stages_depend_on():
    """One list (``TRAINING_CODE``) decides both when DVC reruns a training stage and when the
    rerun retrains; the command line, the pipeline's lists and the reports are in neither hash."""
    import yaml

    from dipe.train.state import TRAINING_CODE, _training_sources

    repo = Path(__file__).resolve().parents[1]
    expected = {f"dipe/{entry}" for entry in TRAINING_CODE} | {"dipe/config"}
    stages = yaml.safe_load((repo / "dvc.yaml").read_text())["stages"]
    study = yaml.safe_load((repo / "study" / "dvc.yaml").read_text())["stages"]
    for name, deps in (("train", stages["train"]["do"]["deps"]), ("study_train", study["study_train"]["deps"]),
                       ("study_train_single", study["study_train_single"]["do"]["deps"])):
        code = {d for d in deps if d.startswith("dipe/")}
        assert code == expected, (name, sorted(code ^ expected))
    sources = {p.relative_to(repo / "dipe").as_posix() for p in _training_sources(repo / "dipe")}
    assert {"train/loop.py", "objective.py", "nets/depth.py", "evaluate/eigen.py"} <= sources
    assert not sources & {"cli.py", "dag.py", "repro.py", "config/pipeline.py", "evaluate/run.py",
                          "report/claims.py", "synthetic/world.py"}


def test_profile_selection_default_and_explicit(params):
    assert resolve(params, "dipe").profile == params["profile"]
    assert resolve(params, "dipe", "smoke").data.root == params["profiles"]["smoke"]["data"]["root"]


def test_run_dir_and_data_paths_resolve_beside_params(tmp_path):
    text = (REPO / "params.yaml").read_text()
    (tmp_path / "params.yaml").write_text(text)
    cfg = load_config("dipe", "smoke", params_path=tmp_path / "params.yaml")
    assert cfg.run_dir == tmp_path.resolve() / "runs" / "smoke" / "dipe"
    assert cfg.data_path("kitti_raw") == tmp_path.resolve() / cfg.data.root / "kitti_raw"


@pytest.mark.parametrize(
    "override, expected",
    [
        (["train.epoch=3"], "unknown key 'epoch' in override train; did you mean 'epochs'?"),
        (["method.scale_factr=0.5"], "did you mean 'scale_factor'?"),
        (["train.width=100"], "train.width = 100: the image size must be a multiple of 32"),
        (["train.height=200"], "multiple of 32"),
        (["train.batch_size=0"], "train.batch_size = 0: out of range"),
        (["train.batch_size=two"], "train.batch_size = 'two': expected an integer"),
        (["method.scale_factor=-1"], "method.scale_factor = -1.0: out of range"),
        (["method.multiscale=weigthed"], "must be one of 'standard', 'full_resolution', 'weighted'; did you mean 'weighted'?"),
        (["method.masks=[outlr]"], "masks[0] = 'outlr': unknown mask; did you mean 'outlier'?"),
        (["method.frames=[1, 0]"], "the first frame must be 0"),
        (["train.flip=maybe"], "train.flip = 'maybe': expected true or false"),
        (["nonsense.key=1"], "unknown section 'nonsense'"),
        (["train.epochs"], "expected key.sub=value"),
    ],
)
def test_bad_overrides_name_key_and_value(params, override, expected):
    with pytest.raises(ConfigError) as err:
        resolve(params, "dipe", "smoke", overrides=override)
    assert expected in str(err.value)


def test_unknown_key_in_params_names_where_it_sits(params):
    p = copy.deepcopy(params)
    p["profiles"]["mini"]["train"]["learnig_rate"] = 1e-3
    with pytest.raises(ConfigError, match=r"unknown key 'learnig_rate' in profiles\.mini\.train; did you mean 'learning_rate'\?"):
        resolve(p, "dipe", "mini")

    p = copy.deepcopy(params)
    p["variants"]["dipe"]["outlier_uper"] = 0.4
    with pytest.raises(ConfigError, match=r"unknown key 'outlier_uper' in variants\.dipe; did you mean 'outlier_upper'\?"):
        resolve(p, "dipe", "mini")

    p = copy.deepcopy(params)
    p["profiles"]["mini"]["trian"] = {}
    with pytest.raises(ConfigError, match=r"unknown key 'trian' in profiles\.mini; did you mean 'train'\?"):
        resolve(p, "dipe", "mini")


def test_unknown_variant_and_profile(params):
    with pytest.raises(ConfigError, match=r"variant 'dipee' is not defined.*did you mean 'dipe'\?"):
        resolve(params, "dipee")
    with pytest.raises(ConfigError, match=r"profile 'papr' is not defined.*did you mean 'paper'\?"):
        resolve(params, "dipe", "papr")


def test_unknown_top_level_key_and_bad_files(tmp_path):
    (tmp_path / "params.yaml").write_text("profile: mini\nvariant: {}\n")
    with pytest.raises(ConfigError, match=r"unknown key 'variant' at the top level.*did you mean 'variants'\?"):
        load_params(tmp_path / "params.yaml")
    (tmp_path / "bad.yaml").write_text("profile: [unclosed\n")
    with pytest.raises(ConfigError, match="bad.yaml:2:1: not valid YAML"):
        load_params(tmp_path / "bad.yaml")
    with pytest.raises(ConfigError, match="missing.yaml: no such parameters file"):
        load_params(tmp_path / "missing.yaml")


def test_nested_synthetic_settings_are_validated(params):
    p = copy.deepcopy(params)
    p["profiles"]["smoke"]["synthetic"]["kitti"]["widht"] = 10
    with pytest.raises(ConfigError, match=r"unknown key 'widht' in profiles\.smoke\.synthetic\.kitti; did you mean 'width'\?"):
        resolve(p, "dipe", "smoke")


def test_cli_prints_resolved_config():
    out = subprocess.run(
        [sys.executable, "-m", "dipe", "config", "--variant", "baseline1", "--profile", "paper",
         "--set", "train.epochs=3"],
        cwd=REPO, capture_output=True, text=True, check=True,
    ).stdout
    resolved = yaml.safe_load(out)
    assert resolved["variant"] == "baseline1" and resolved["profile"] == "paper"
    assert resolved["method"]["multiscale"] == "standard" and resolved["method"]["masks"] == []
    assert resolved["train"]["epochs"] == 3


def test_cli_error_is_one_clear_line():
    run = subprocess.run(
        [sys.executable, "-m", "dipe", "config", "--variant", "dipe", "--set", "train.width=100"],
        cwd=REPO, capture_output=True, text=True,
    )
    assert run.returncode == 2
    assert run.stderr.strip().startswith("error: override train.width = 100")
    assert "Traceback" not in run.stderr
