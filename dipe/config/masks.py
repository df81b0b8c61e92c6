"""The masks ``method.masks`` may name and the rules of their combination.

One source for the config (:class:`dipe.config.MethodConfig`) and the objective
(``dipe.objective.DiPEObjective``), which checks a method it is given without a config.
"""

from __future__ import annotations

import typing

from dipe.config.errors import ConfigError, DataRequirementError, suggest

__all__ = ["MASK_NAMES", "check_masks", "check_masks_for_data"]

MASK_NAMES = ("principled", "auto", "min_reprojection", "outlier", "identity_automask", "oracle")
"""Masks the objective knows. ``identity_automask`` is Monodepth2's automasking (identity
reprojection with a 1e-5 random tie-breaker inside the per-pixel minimum); ``auto`` is the paper's
Eq. 9, per source map; ``oracle`` leaves out the synthetic world's truly moving and truly occluded
pixels (only where the profile's world writes its truth)."""


def check_masks(masks: typing.Sequence[str], where: str) -> None:
    """Raise :class:`ConfigError` unless ``masks`` is a valid combination of :data:`MASK_NAMES`;
    ``where`` is the key holding the list (e.g. ``"method"``), named by the message."""
    masks = list(masks)
    for i, name in enumerate(masks):
        if name not in MASK_NAMES:
            raise ConfigError(f"{where}.masks[{i}] = {name!r}: unknown mask" + suggest(name, MASK_NAMES))
    if len(set(masks)) != len(masks):
        raise ConfigError(f"{where}.masks = {masks}: a mask is listed twice")
    if "auto" in masks and "identity_automask" in masks:
        raise ConfigError(f"{where}.masks: 'auto' and 'identity_automask' are alternatives")
    if "oracle" in masks and "identity_automask" in masks:
        raise ConfigError(f"{where}.masks: 'oracle' does not combine with 'identity_automask' "
                          "(Monodepth2's loss takes the per-pixel minimum, not a mask)")
    if "identity_automask" in masks and sorted(masks) != ["identity_automask", "min_reprojection"]:
        raise ConfigError(
            f"{where}.masks = {masks}: 'identity_automask' is Monodepth2's loss (the "
            "mean of the per-pixel minimum) and goes with 'min_reprojection' only")


def check_masks_for_data(masks: typing.Sequence[str], synthetic: bool, truth: bool, where: str,
                         profile: str) -> None:
    """Raise :class:`DataRequirementError` where ``masks`` holds ``oracle`` but the data of ``profile`` is
    not the synthetic world with its truth (``synthetic``: data.synthetic, ``truth``:
    synthetic.truth); ``where`` names the variant's key."""
    if "oracle" not in masks or (synthetic and truth):
        return
    why = "data.synthetic: false" if not synthetic else "synthetic.truth: false"
    raise DataRequirementError(f"{where}.masks = {list(masks)}: the oracle mask needs the synthetic world's "
                      f"truth (data.synthetic and synthetic.truth true), and profiles.{profile} has {why}")
