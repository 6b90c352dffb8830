"""Declared, validated configuration fields for the node cores (driver, estimator,
commutation, controller).

Every tunable of a core is a field of a frozen config dataclass declared with
:func:`setting`, which records its unit, valid range (or allowed choices) and meaning.
:func:`validate_config` checks every field at construction and raises a
:class:`~rabbit_description.errors.ParameterError` that names the config class, the
field, the value, the unit and the valid range -- the same words a node shell uses
when it declares the field as a ROS parameter (:func:`describe_config`).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Iterable, Optional

from rabbit_description.errors import ParameterError


def setting(default: Any, unit: str, doc: str, *, lo: Optional[float] = None, hi: Optional[float] = None,
            choices: Optional[Iterable[Any]] = None, integer: bool = False, length: Optional[int] = None,
            optional: bool = False) -> Any:
    """A config field with its unit, valid range [lo, hi] (or choices) and a one-line meaning.

    ``length`` makes the field a tuple of that many numbers, each checked against the range;
    ``optional`` allows ``None`` (meaning "derive it", said in ``doc``).
    """
    meta = {"unit": unit, "doc": doc, "lo": lo, "hi": hi, "integer": integer, "length": length,
            "optional": optional, "choices": tuple(choices) if choices is not None else None}
    return dataclasses.field(default=default, metadata=meta)


def _check_number(owner: str, name: str, x: Any, meta: dict) -> None:
    unit, lo, hi = meta["unit"], meta["lo"], meta["hi"]
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ParameterError(f"{owner}.{name} must be a number [{unit}], got {x!r}")
    if not math.isfinite(float(x)):
        raise ParameterError(f"{owner}.{name} must be finite [{unit}], got {x!r}")
    if meta["integer"] and float(x) != int(x):
        raise ParameterError(f"{owner}.{name} must be a whole number [{unit}], got {x!r}")
    if (lo is not None and x < lo) or (hi is not None and x > hi):
        raise ParameterError(f"{owner}.{name} = {x!r} [{unit}] is outside its valid range "
                             f"[{lo}, {hi}]: {meta['doc']}")


def validate_config(cfg: Any) -> None:
    """Check every declared field of the dataclass instance ``cfg``.

    Raises:
        ParameterError: a field is of the wrong type, not finite, outside its range or not
            one of its choices; the message names ``<Class>.<field>``, the unit and the range.
    """
    owner = type(cfg).__name__
    for f in dataclasses.fields(cfg):
        meta = dict(f.metadata)
        if "unit" not in meta:
            continue
        x = getattr(cfg, f.name)
        if x is None and meta["optional"]:
            continue
        if meta["choices"] is not None:
            if x not in meta["choices"]:
                raise ParameterError(f"{owner}.{f.name} = {x!r} is not one of {list(meta['choices'])}: {meta['doc']}")
            continue
        if meta["unit"] == "bool":
            if not isinstance(x, bool):
                raise ParameterError(f"{owner}.{f.name} must be true or false, got {x!r}")
            continue
        if meta["length"] is not None:
            if not isinstance(x, (tuple, list)) or len(x) != meta["length"]:
                raise ParameterError(f"{owner}.{f.name} must be {meta['length']} numbers [{meta['unit']}], got {x!r}")
            for i, xi in enumerate(x):
                _check_number(owner, f"{f.name}[{i}]", xi, meta)
            continue
        _check_number(owner, f.name, x, meta)


def describe_config(cls: type) -> list[dict]:
    """One dict per declared field (name, default, unit, lo, hi, choices, doc): what a node declares."""
    out = []
    for f in dataclasses.fields(cls):
        if "unit" in f.metadata:
            m = f.metadata
            out.append({"name": f.name, "default": f.default, "unit": m["unit"], "lo": m["lo"], "hi": m["hi"],
                        "choices": m["choices"], "doc": m["doc"]})
    return out
