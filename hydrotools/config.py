"""YAML configuration files -> frozen dataclasses, validated entry by entry.

A config section is a frozen dataclass whose fields are declared with :func:`param`. Loading
(:func:`load_config`) walks the YAML mapping and the ``--set key.path=value`` overrides against
those declarations and raises :class:`~hydrotools.errors.ConfigError` naming the dotted key path
for an unknown key, a value of the wrong type, a value with incompatible units, or a value that
fails its check (NaN, negative, ...).

A section that is also a model (``SH03Params``, ``Katz96SF``, the grid's ``Scheme``, ``Gas``)
calls :func:`check_fields` in its ``__post_init__`` so that the same declared checks hold
when code builds it directly; cross-field checks follow there, raising ``ConfigError`` with
the key they concern.

A physical quantity may be written as a bare number, which takes the unit documented for its
key, or as a string parsed by :mod:`astropy.units` (``"2.1 Gyr"``, ``"1e8 K"``,
``"0.1 cm^-3"``), which is converted to that unit.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import astropy.units as u
import yaml

from hydrotools.errors import ConfigError

T = TypeVar("T")
Check = Callable[[Any], str | None]


# -- checks: return None when fine, else the reason -------------------------------------------
def finite(x: float) -> str | None:
    """Check that a number is finite (not NaN or infinite)."""
    return None if math.isfinite(x) else f"must be finite, got {x!r}"


def positive(x: float) -> str | None:
    """Check that a number is finite and > 0."""
    return finite(x) or (None if x > 0 else f"must be > 0, got {x!r}")


def non_negative(x: float) -> str | None:
    """Check that a number is finite and >= 0."""
    return finite(x) or (None if x >= 0 else f"must be >= 0, got {x!r}")


def unit_interval(x: float) -> str | None:
    """Check that a number lies in [0, 1]."""
    return None if 0.0 <= x <= 1.0 else f"must lie in [0, 1], got {x!r}"


def open_unit_interval(x: float) -> str | None:
    """Check that a number lies in (0, 1)."""
    return None if 0.0 < x < 1.0 else f"must lie in (0, 1), got {x!r}"


def fraction(x: float) -> str | None:
    """Check that a number lies in (0, 1]."""
    return None if 0.0 < x <= 1.0 else f"must lie in (0, 1], got {x!r}"


def one_of(*choices: str) -> Check:
    """Check that a string is one of ``choices``."""

    def check(x: str) -> str | None:
        return None if x in choices else f"must be one of {', '.join(choices)}; got {x!r}"

    return check


def param(
    default: Any,
    *,
    unit: str | None = None,
    doc: str = "",
    check: Check | Iterable[Check] = (),
) -> Any:
    """Declare a config field.

    Parameters
    ----------
    default : object
        Default value, in ``unit`` for quantities. Lists become tuples (dataclasses are frozen).
    unit : str, optional
        The unit a bare number is taken in and a string quantity is converted to.
    doc : str
        One line describing the entry (shown in error messages and docs).
    check : callable or iterable of callables
        Each takes the converted value and returns ``None`` or the reason it is invalid.
    """
    checks = (check,) if callable(check) else tuple(check)
    meta = {"unit": unit, "doc": doc, "checks": checks}
    if dataclasses.is_dataclass(default):
        return dataclasses.field(default_factory=lambda: default, metadata=meta)
    if isinstance(default, list):
        default = tuple(default)
    return dataclasses.field(default=default, metadata=meta)


def section(cls: type[T]) -> Any:
    """Declare a nested config section whose defaults are ``cls()``."""
    return dataclasses.field(default_factory=cls, metadata={"unit": None, "doc": "", "checks": ()})


def _check(f: dataclasses.Field, value: Any, path: str) -> None:
    """Run the checks declared on field ``f`` on ``value`` (each item of a tuple)."""
    for check in f.metadata.get("checks", ()):
        items = enumerate(value) if isinstance(value, tuple) else [(None, value)]
        for i, item in items:
            why = check(item)
            if why:
                raise ConfigError(path if i is None else f"{path}[{i}]", why)


def check_fields(obj: Any) -> None:
    """Run the declared checks of every field of the config dataclass instance ``obj``.

    Raises
    ------
    ConfigError
        Naming the first field whose value fails its check.
    """
    for f in dataclasses.fields(obj):
        _check(f, getattr(obj, f.name), f.name)


def check_value(cls: type, name: str, value: Any) -> None:
    """Check ``value`` against the declaration of field ``name`` of config class ``cls``.

    Raises
    ------
    ConfigError
        Naming ``name``, with the reason a config entry of that value would give.
    """
    (f,) = [f for f in dataclasses.fields(cls) if f.name == name]
    _check(f, value, name)


# -- conversion ---------------------------------------------------------------------------------
def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def parse_quantity(value: Any, unit: str | None, path: str) -> float:
    """A number in ``unit`` from a bare number or an astropy-parsable string (``"1e8 K"``).

    Raises
    ------
    ConfigError
        Naming ``path`` if the value is not a finite number in units convertible to ``unit``.
    """
    if isinstance(value, bool):
        raise ConfigError(path, f"expected a number, got {value!r}")
    if isinstance(value, int | float):
        x = float(value)
    elif isinstance(value, str):
        try:
            q = u.Quantity(value)
        except (TypeError, ValueError) as exc:
            raise ConfigError(path, f"cannot read {value!r} as a quantity ({exc})") from None
        if unit is None:
            if q.unit != u.dimensionless_unscaled:
                raise ConfigError(path, f"expected a plain number, got {value!r} with units")
            x = float(q.value)
        elif q.unit == u.dimensionless_unscaled:
            x = float(q.value)  # a bare number written as a string: the documented unit
        else:
            try:
                x = float(q.to_value(unit))
            except u.UnitConversionError:
                raise ConfigError(
                    path, f"{value!r} has units of {q.unit}, which do not convert to {unit}"
                ) from None
    else:
        raise ConfigError(path, f"expected a number, got {type(value).__name__} {value!r}")
    if not math.isfinite(x):
        raise ConfigError(path, f"must be finite, got {value!r}")
    return x


def _convert(tp: Any, value: Any, unit: str | None, path: str) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise ConfigError(path, f"expected a mapping of keys, got {value!r}")
        return build(tp, value, path)
    if origin is tuple:
        (item_tp, _ellipsis) = typing.get_args(tp)
        if not isinstance(value, list | tuple):
            value = [value]
        return tuple(_convert(item_tp, v, unit, f"{path}[{i}]") for i, v in enumerate(value))
    if origin in (types.UnionType, typing.Union):  # Optional[...]
        if value is None:
            return None
        (inner,) = [a for a in typing.get_args(tp) if a is not type(None)]
        return _convert(inner, value, unit, path)
    if tp is float:
        return parse_quantity(value, unit, path)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(path, f"expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(path, f"expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(path, f"expected a string, got {value!r}")
        return value
    raise TypeError(f"unsupported config type {tp!r} at {path}")  # a bug in a schema


def _nested_keys(cls: type, key: str, prefix: str = "") -> list[str]:
    """Dotted paths of the fields named ``key`` in the sections nested inside ``cls`` (where
    a key of an older config now lives, e.g. ``hydrogen_fraction`` -> ``gas.hydrogen_fraction``)."""
    hints = typing.get_type_hints(cls)
    found = []
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            sub = _join(prefix, f.name)
            if any(g.name == key for g in dataclasses.fields(tp)):
                found.append(_join(sub, key))
            found += _nested_keys(tp, key, sub)
    return found


def build(cls: type[T], data: Mapping[str, Any], path: str = "") -> T:
    """Build config dataclass ``cls`` from a mapping, validating every entry.

    Raises
    ------
    ConfigError
        For an unknown key or an invalid value, naming its dotted path.
    """
    names = {f.name: f for f in dataclasses.fields(cls)}
    for key in data:
        if key not in names:
            moved = [_join(path, k) for k in _nested_keys(cls, str(key))]
            hint = f"; did you mean {' or '.join(moved)}?" if moved else ""
            raise ConfigError(
                _join(path, str(key)),
                f"unknown key (known keys: {', '.join(sorted(names))}){hint}",
            )
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for name, f in names.items():
        p = _join(path, name)
        if name in data:
            value = _convert(hints[name], data[name], f.metadata.get("unit"), p)
        elif dataclasses.is_dataclass(hints[name]):
            value = build(hints[name], {}, p)
        else:
            continue
        _check(f, value, p)
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except ConfigError as exc:  # cross-field checks in __post_init__ name keys relative to cls
        raise ConfigError(_join(path, exc.path), exc.why) from None


def parse_override(text: str) -> tuple[list[str], Any]:
    """Split ``"a.b.c=value"`` into its key path and YAML-parsed value."""
    key, sep, raw = text.partition("=")
    if not sep or not key.strip():
        raise ConfigError(text, "an override must look like key.path=value")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as exc:
        raise ConfigError(key, f"cannot parse value {raw!r}: {exc}") from None
    return key.strip().split("."), value


def apply_overrides(data: Mapping[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """Return a copy of ``data`` with ``key.path=value`` overrides applied."""
    out = _deepcopy(data)
    for text in overrides:
        keys, value = parse_override(text)
        node = out
        for i, key in enumerate(keys[:-1]):
            nxt = node.setdefault(key, {})
            if not isinstance(nxt, dict):
                raise ConfigError(".".join(keys[: i + 1]), f"is a value, not a section: {nxt!r}")
            node = nxt
        node[keys[-1]] = value
    return out


def _deepcopy(data: Mapping[str, Any]) -> dict[str, Any]:
    return {k: _deepcopy(v) if isinstance(v, Mapping) else v for k, v in data.items()}


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping from ``path``.

    A file with no content (empty, or only comments) is refused: it is almost always a
    mistake (a config not yet written, the wrong file), and taking it as "every default"
    would silently run the default problem. ``{}`` asks for every default explicitly.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError("", f"cannot read config file {path}: {exc.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError("", f"{path} is not valid YAML: {exc}") from None
    if data is None:
        raise ConfigError(
            "", f"config file {path} is empty; write {{}} in it to take every default"
        )
    if not isinstance(data, dict):
        raise ConfigError("", f"{path} must hold a mapping of keys, not {type(data).__name__}")
    return data


def load_config(cls: type[T], path: str | Path | None = None, overrides: Iterable[str] = ()) -> T:
    """Load config ``cls`` from an optional YAML file plus ``key.path=value`` overrides."""
    data = read_yaml(path) if path is not None else {}
    return build(cls, apply_overrides(data, overrides))


def describe(cfg: Any) -> dict[str, Any]:
    """Nested plain dict of a config, quantities written as ``"value unit"`` strings.

    The result is itself a valid config file for the same dataclass, which is what makes the
    provenance attribute of every output re-runnable.
    """
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        unit = f.metadata.get("unit")
        if dataclasses.is_dataclass(value):
            out[f.name] = describe(value)
        elif isinstance(value, tuple):
            out[f.name] = [_fmt(v, unit) for v in value]
        else:
            out[f.name] = _fmt(value, unit)
    return out


def _fmt(value: Any, unit: str | None) -> Any:
    if unit is not None and isinstance(value, float):
        return f"{value!r} {unit}"
    return value
