"""Plain values (YAML as read) checked and turned into the config dataclasses.

A field's type comes from its annotation, its allowed range from its ``setting(...)`` metadata
(:func:`bounds`); :func:`build` checks every key of a mapping against a dataclass and names the
key, the value and the closest valid key on a problem. It knows no dataclass of its own.
"""

from __future__ import annotations

import copy
import dataclasses
import types
import typing
from dataclasses import field
from typing import Any, Literal, Mapping, Union

from dipe.config.errors import ConfigError, suggest

__all__ = ["bounds", "setting", "build", "merge", "to_dict"]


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


def _type_name(tp: Any) -> str:
    """``tp``'s name as an error message shows it."""
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _check_range(value: float, meta: Mapping[str, Any], where: str) -> None:
    """Raise unless ``value`` is inside the :func:`bounds` that ``meta`` holds."""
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
    """``value`` checked against the annotation ``tp`` (and ``meta``'s range) and converted."""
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
                              + (suggest(value, map(str, args)) if isinstance(value, str) else ""))
        return value
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where} = {value!r}: expected a mapping of {tp.__name__} settings")
        return build(tp, value, where)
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


def build(cls: type, values: Mapping[str, Any], where: str) -> Any:
    """An instance of the dataclass ``cls`` from ``values``, each key checked and coerced, then
    the class's own ``_validate(where)`` if it has one; ``where`` is the key path for messages."""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    kwargs = {}
    for key, value in values.items():
        if key not in fields:
            raise ConfigError(f"unknown key {key!r} in {where or 'params.yaml'}" + suggest(key, fields))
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


def merge(base: dict, override: Mapping[str, Any]) -> dict:
    """A deep copy of ``base`` with ``override`` merged in: mappings key by key, anything else
    replaced (a list is replaced whole)."""
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out

