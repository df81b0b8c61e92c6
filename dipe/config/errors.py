"""The error of a bad ``params.yaml`` or override, and the "did you mean" hint its messages end with."""

from __future__ import annotations

import difflib
import typing

from dipe.errors import DipeInputError


class ConfigError(DipeInputError):
    """A problem in ``params.yaml`` or in an override; the message names the key and the value."""


class DataRequirementError(ConfigError):
    """A variant that needs data a profile does not have (the oracle mask off the synthetic
    world): an error where it is run, not a fault of ``params.yaml``."""


def suggest(name: str, options: typing.Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the option closest to ``name``, else ``"; valid: a, b, ..."``."""
    close = difflib.get_close_matches(str(name), list(options), n=1, cutoff=0.5)
    return f"; did you mean {close[0]!r}?" if close else f"; valid: {', '.join(map(str, options))}"
