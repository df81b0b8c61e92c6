"""Profile inheritance (``profiles.<name>.base``) and the ``oracle`` mask's rules in dipe.config."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import pytest

from dipe.config import ConfigError, MethodConfig, load_params, resolve, validate_all
from dipe.objective import DiPEObjective

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def params() -> dict:
    return load_params(REPO / "params.yaml")


def _with_profiles(params: dict, **profiles: dict) -> dict:
    p = copy.deepcopy(params)
    p["profiles"].update(copy.deepcopy(profiles))
    return p


def test_a_derived_profile_takes_its_bases_sections_and_overrides_what_it_names(params):
    p = _with_profiles(params, tiny={"base": "smoke", "train": {"epochs": 5, "lr_milestones": [3]},
                                     "synthetic": {"kitti": {"width": 320}}})
    smoke, tiny = resolve(p, "dipe", "smoke"), resolve(p, "dipe", "tiny")
    assert (tiny.train.epochs, tiny.train.lr_milestones) == (5, [3])  # a list is replaced whole
    assert tiny.synthetic.kitti.width == 320
    # a nested mapping is merged key by key: smoke's other world sizes survive
    assert tiny.synthetic.kitti.height == p["profiles"]["smoke"]["synthetic"]["kitti"]["height"] == 80
    assert tiny.train.batch_size == 2 and tiny.train.weights == "scratch"
    assert tiny.data == smoke.data and tiny.evaluate == smoke.evaluate and tiny.pretrain == smoke.pretrain
    assert tiny.run_dir.parts[-2:] == ("tiny", "dipe")
    assert resolve(p, "dipe", "smoke") == smoke  # the base itself is untouched


def test_a_chain_of_bases_merges_nearest_last(params):
    p = _with_profiles(params,
                       a={"base": "mini", "train": {"epochs": 3, "batch_size": 3}},
                       b={"base": "a", "train": {"epochs": 2}})
    b = resolve(p, "dipe", "b").train
    assert (b.epochs, b.batch_size) == (2, 3)
    assert b.learning_rate == 2.0e-4 and b.cpu_threads == 1  # from mini, two links up
    assert len(validate_all(p)) == len(p["profiles"]) * len(p["variants"]) - 1  # the oracle off paper


def test_a_derived_profile_resolves_as_the_same_profile_written_out(params):
    written = copy.deepcopy(params["profiles"]["paper"])
    written["train"]["epochs"] = 3
    p = _with_profiles(params, short={"base": "paper", "train": {"epochs": 3}}, written=written)
    for variant in ("dipe", "cs_dipe", "baseline2_fullres"):
        short, full = resolve(p, variant, "short"), resolve(p, variant, "written")
        assert dataclasses.replace(short, profile="written") == full


@pytest.mark.parametrize("profiles, expected", [
    ({"x": {"base": "minni"}}, r"profiles\.x\.base: 'minni' is not a profile under 'profiles'; did you mean 'mini'\?"),
    ({"x": {"base": 3}}, r"profiles\.x\.base: 3 is not a profile"),
    ({"x": {"base": "x"}}, r"profiles\.x\.base: 'x' makes a cycle: x -> x"),
    ({"x": {"base": "y"}, "y": {"base": "x"}}, r"profiles\.y\.base: 'x' makes a cycle: x -> y -> x"),
    ({"x": {"base": "y"}, "y": {"base": "smoke", "trian": {}}}, r"unknown key 'trian' in profiles\.y; did you mean 'train'\?"),
    ({"x": {"bse": "smoke"}}, r"unknown key 'bse' in profiles\.x; did you mean 'base'\?"),
])
def test_bad_bases_name_the_profile_and_key(params, profiles, expected):
    with pytest.raises(ConfigError, match=expected):
        resolve(_with_profiles(params, **profiles), "dipe", "x")


ORACLE = ["method.masks=[principled, oracle]"]


def test_oracle_is_a_mask_where_the_world_writes_its_truth(params):
    assert resolve(params, "dipe", "mini", overrides=ORACLE).method.masks == ["principled", "oracle"]
    p = copy.deepcopy(params)
    p["variants"]["dipe_oracle"] = {"masks": ["principled", "auto", "min_reprojection", "oracle"]}
    assert "oracle" in resolve(p, "dipe_oracle", "smoke").method.masks


@pytest.mark.parametrize("profile, overrides, why", [
    ("paper", [], "profiles.paper has data.synthetic: false"),
    ("mini", ["synthetic.truth=false"], "profiles.mini has synthetic.truth: false"),
    ("mini", ["data.synthetic=false"], "profiles.mini has data.synthetic: false"),
])
def test_oracle_without_the_synthetic_worlds_truth_is_an_error(params, profile, overrides, why):
    p = copy.deepcopy(params)
    p["variants"]["dipe_oracle"] = {"masks": ["principled", "oracle"]}
    with pytest.raises(ConfigError) as err:
        resolve(p, "dipe_oracle", profile, overrides=overrides)
    message = str(err.value)
    assert message.startswith("variants.dipe_oracle.masks = ['principled', 'oracle']")
    assert "the oracle mask needs the synthetic world's truth" in message and why in message


def test_oracle_does_not_combine_with_identity_automask(params):
    with pytest.raises(ConfigError, match="'oracle' does not combine with 'identity_automask'"):
        resolve(params, "dipe", "mini", overrides=["method.masks=[min_reprojection, identity_automask, oracle]"])


@pytest.mark.parametrize("masks, expected", [
    (["principled", "outlr"], r"method\.masks\[1\] = 'outlr': unknown mask; did you mean 'outlier'\?"),
    (["auto", "auto"], "a mask is listed twice"),
    (["auto", "identity_automask", "min_reprojection"], "alternatives"),
    (["identity_automask", "outlier"], "goes with 'min_reprojection' only"),
    (["identity_automask", "oracle", "min_reprojection"], "does not combine"),
])
def test_the_objective_rejects_bad_masks_without_a_config(masks, expected):
    method = MethodConfig(masks=masks)  # constructed directly: no params.yaml, no check
    with pytest.raises(ValueError, match=expected):
        DiPEObjective(method)
