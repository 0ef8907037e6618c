"""Strict parsing of nested dictionaries (YAML task files, ROS parameters) into dataclasses.

Every field of a dataclass declares its type; ``field(metadata=...)`` may add a fixed vector
length and value checks. Unknown keys, wrong types, NaN/inf and out-of-range numbers raise
:class:`~hopper_planner.errors.TaskError` naming the dotted key, e.g. ``robot.inertia[2]``.
"""
from __future__ import annotations

import dataclasses
import math
import types
import typing
from typing import Any, Literal, Mapping, Optional, get_args, get_origin, get_type_hints

from hopper_planner.errors import TaskError

Vector = tuple[float, ...]


def spec(*, length: Optional[int] = None, gt: Optional[float] = None,
         ge: Optional[float] = None, le: Optional[float] = None,
         doc: str = "") -> dict[str, Any]:
    """Field metadata: vector length and bounds checked on every number of the field."""
    return {"length": length, "gt": gt, "ge": ge, "le": le, "doc": doc}


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _number(value: Any, key: str, meta: Mapping[str, Any]) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TaskError(key, f"expected a number, got {_describe(value)}")
    number = float(value)
    if not math.isfinite(number):
        raise TaskError(key, f"must be a finite number, got {value}")
    if meta.get("gt") is not None and not number > meta["gt"]:
        raise TaskError(key, f"must be > {meta['gt']}, got {number}")
    if meta.get("ge") is not None and not number >= meta["ge"]:
        raise TaskError(key, f"must be >= {meta['ge']}, got {number}")
    if meta.get("le") is not None and not number <= meta["le"]:
        raise TaskError(key, f"must be <= {meta['le']}, got {number}")
    return number


def _integer(value: Any, key: str, meta: Mapping[str, Any]) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TaskError(key, f"expected an integer, got {_describe(value)}")
    _number(value, key, meta)
    return int(value)


def _parse_value(tp: Any, value: Any, key: str, meta: Mapping[str, Any]) -> Any:
    origin = get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in get_args(tp) if a is not type(None)]
        if value is None:
            if type(None) in get_args(tp):
                return None
            raise TaskError(key, "a value is required, got null")
        errors = []
        for option in options:
            try:
                return _parse_value(option, value, key, meta)
            except TaskError as error:
                errors.append(error.reason)
        raise TaskError(key, " or ".join(errors))
    if tp is float:
        return _number(value, key, meta)
    if tp is int:
        return _integer(value, key, meta)
    if tp is bool:
        if not isinstance(value, bool):
            raise TaskError(key, f"expected true or false, got {_describe(value)}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise TaskError(key, f"expected a string, got {_describe(value)}")
        return value
    if tp is dict:
        if not isinstance(value, Mapping):
            raise TaskError(key, f"expected a mapping, got {_describe(value)}")
        return dict(value)
    if origin is Literal:
        choices = get_args(tp)
        if value not in choices:
            raise TaskError(key, f"must be one of {', '.join(map(str, choices))}; got {_describe(value)}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise TaskError(key, f"expected a list of numbers, got {_describe(value)}")
        length = meta.get("length")
        if length is not None and len(value) != length:
            raise TaskError(key, f"expected {length} numbers, got {len(value)}")
        return tuple(_number(v, f"{key}[{i}]", meta) for i, v in enumerate(value))
    if origin is list:
        (item_type,) = get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise TaskError(key, f"expected a list, got {_describe(value)}")
        return [_parse_value(item_type, v, f"{key}[{i}]", meta) for i, v in enumerate(value)]
    if dataclasses.is_dataclass(tp):
        return parse(tp, value, key)
    raise TypeError(f"schema: unsupported field type {tp!r} at {key}")


def parse(cls: type, data: Any, key: str = "") -> Any:
    """Build dataclass `cls` from mapping `data`; missing keys take the field defaults."""
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise TaskError(key or "(top level)", f"expected a mapping of keys, got {_describe(data)}")
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for name in data:
        if name not in fields:
            where = f"{key}.{name}" if key else str(name)
            raise TaskError(where, f"unknown key (allowed: {', '.join(sorted(fields))})")
    values: dict[str, Any] = {}
    for name, f in fields.items():
        where = f"{key}.{name}" if key else name
        if name in data:
            values[name] = _parse_value(hints[name], data[name], where, f.metadata)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise TaskError(where, "required key is missing")
    instance = cls(**values)
    check = getattr(instance, "check", None)
    if check is not None:
        check(key)
    return instance


def to_dict(instance: Any) -> Any:
    """Plain-data form of a parsed dataclass (tuples become lists), the inverse of :func:`parse`."""
    if dataclasses.is_dataclass(instance):
        return {f.name: to_dict(getattr(instance, f.name)) for f in dataclasses.fields(instance)
                if f.init}
    if isinstance(instance, (list, tuple)):
        return [to_dict(v) for v in instance]
    return instance


def merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """Recursive dictionary merge: keys of `override` replace or refine those of `base`; a
    null over a section of `base` keeps that section."""
    out = dict(base)
    for name, value in override.items():
        if value is None and isinstance(out.get(name), Mapping):
            continue  # an empty YAML section ("cost:") keeps the defaults
        if isinstance(value, Mapping) and isinstance(out.get(name), Mapping):
            out[name] = merge(out[name], value)
        else:
            out[name] = value
    return out
