"""YAML -> validated parameter dataclasses, in one place.

Every config section is a frozen dataclass.  :func:`from_mapping` builds one from
a parsed YAML mapping and rejects unknown keys, missing keys and wrong types with
a :class:`~orthosis_cli.errors.ConfigError` that names the file and the dotted
key.  Range checks live in each dataclass's ``__post_init__`` and raise
:class:`FieldError`; the loader adds the file and key prefix to the message.

``--set dotted.key=value`` overrides go through :func:`apply_overrides` before
validation, so an override is type-checked exactly like the file.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar, Union, get_args, get_origin, get_type_hints

import yaml

from orthosis_cli.errors import ConfigError, InputNotFoundError
from orthosis_cli.resources import resolve

T = TypeVar("T")

#: field metadata of a limit whose null means "none": there ``inf`` (as people write "no limit") is null too
NO_LIMIT = {"inf_is_null": True}

_FLOAT_TAG = "tag:yaml.org,2002:float"
# YAML 1.2's core-schema float, which PyYAML (YAML 1.1) lacks: 1e-3, 1E-3 and -2e+1 need no dot,
# .5 and 5. are numbers; plus the bare inf and nan people type in --set.  Bounded at both ends so
# that strings such as "1e-3abc" stay strings.
_FLOAT_12 = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*\.[0-9_]*|\.[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)?
    |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
    |[-+]?\.?(?:inf|Inf|INF)
    |\.?(?:nan|NaN|NAN))$""",
    re.X,
)

#: a matrix in a config: its rows
Matrix = tuple[tuple[float, ...], ...]


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2's float rule (the rest of its schema is unchanged)."""

    def construct_yaml_float(self, node: yaml.Node) -> float:
        """A float from any spelling :data:`_FLOAT_12` accepts (``inf`` and ``nan`` without the dot too).

        Parameters
        ----------
        node : yaml.Node
            The scalar node.
        """
        text = str(self.construct_scalar(node)).replace("_", "").lower()  # type: ignore[arg-type]
        bare = text.lstrip("+-").lstrip(".")
        if bare == "inf":
            return -math.inf if text.startswith("-") else math.inf
        if bare == "nan":
            return math.nan
        return float(text)


_Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != _FLOAT_TAG]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(_FLOAT_TAG, _FLOAT_12, list("-+0123456789.iInN"))
_Loader.add_constructor(_FLOAT_TAG, _Loader.construct_yaml_float)


def parse_yaml(text: str) -> Any:
    """Parse YAML text the way every reader of this tool does: safe, with YAML 1.2's numbers.

    ``1e-3``, ``1E-3``, ``.5`` and ``-2e+1`` are numbers (YAML 1.1, and so plain PyYAML,
    reads the first two as strings); ``inf`` and ``nan`` are floats, refused later by any
    field that must be finite.

    Parameters
    ----------
    text : str
        The YAML document.
    """
    return yaml.load(text, Loader=_Loader)  # a SafeLoader subclass: as safe as yaml.safe_load


class FieldError(ValueError):
    """Raised by a dataclass ``__post_init__``; ``key`` is relative to that class."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(message)
        self.key = key
        self.message = message


def require(cond: bool, key: str, message: str) -> None:
    """Raise :class:`FieldError` for ``key`` unless ``cond`` holds.

    Parameters
    ----------
    cond : bool
        The check that must hold.
    key : str
        The field, relative to the dataclass being validated.
    message : str
        What is wrong, shown after the file and dotted key.
    """
    if not cond:
        raise FieldError(key, message)


def positive(value: float, key: str) -> None:
    """Require a finite number > 0.

    Parameters
    ----------
    value : float
        The field's value.
    key : str
        The field, relative to the dataclass being validated.
    """
    require(bool(math.isfinite(value) and value > 0), key, f"must be a positive number, got {value!r}")


def non_negative(value: float, key: str) -> None:
    """Require a finite number >= 0.

    Parameters
    ----------
    value : float
        The field's value.
    key : str
        The field, relative to the dataclass being validated.
    """
    require(bool(math.isfinite(value) and value >= 0), key, f"must be >= 0, got {value!r}")


def diagonal(values: tuple[float, ...]) -> Matrix:
    """A diagonal matrix as rows (a config default).

    Parameters
    ----------
    values : tuple of float
        The diagonal.
    """
    return tuple(tuple(float(v) if i == j else 0.0 for j in range(len(values))) for i, v in enumerate(values))


def positive_definite(value: Matrix, n: int, key: str) -> Any:
    """``value`` as an n x n array, refused (naming ``key``) unless it is symmetric positive definite.

    Parameters
    ----------
    value : tuple of tuples of float
        The matrix as rows.
    n : int
        Its size.
    key : str
        The field, relative to the dataclass being validated.
    """
    import numpy as np  # the CLI's start-up loads no numerical library

    rows = [len(r) for r in value]
    require(len(value) == n and all(c == n for c in rows), key, f"must be {n} x {n} (rows of {n}), got rows {rows}")
    W = np.array(value, dtype=float)
    scale = max(float(np.abs(W).max()), 1e-300)
    require(bool(np.abs(W - W.T).max() <= 1e-12 * scale), key, "must be symmetric")
    eig = float(np.linalg.eigvalsh(W).min())
    require(eig > 1e-12 * scale, key, f"must be positive definite (its smallest eigenvalue is {eig:.6g})")
    return W


def finite(value: float, key: str) -> None:
    """Require a finite number (not NaN or infinite).

    Parameters
    ----------
    value : float
        The field's value.
    key : str
        The field, relative to the dataclass being validated.
    """
    require(bool(math.isfinite(value)), key, f"must be a finite number, got {value!r}")


def within(value: float, key: str, lo: float, hi: float, unit: str) -> None:
    """Require a finite number in ``[lo, hi]``: the physical range of a quantity.

    Parameters
    ----------
    value : float
        The field's value.
    key : str
        The field, relative to the dataclass being validated.
    lo, hi : float
        The range.
    unit : str
        The field's unit, for the message.
    """
    ok = bool(math.isfinite(value) and lo <= value <= hi)
    shown = f"[{lo:g}, {hi:g}] {unit}".rstrip()
    require(ok, key, f"must be within {shown} (a physical device's range), got {value!r}")


def check_choice(option: str, value: str, choices: Sequence[str]) -> None:
    """Refuse ``value`` of ``option`` unless it is one of ``choices``, naming them.

    Parameters
    ----------
    option : str
        The command-line option, as shown in the error.
    value : str
        What the user gave.
    choices : sequence of str
        The accepted values.
    """
    if value not in choices:
        raise ConfigError(f"{option} {value!r}: expected one of: {', '.join(choices)}")


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Parse a YAML file that must hold a mapping at its top level.

    An empty file is an empty mapping; a missing, unreadable or invalid file is a user error naming the path.

    Parameters
    ----------
    path : str or Path
        The YAML file, or a shipped name such as ``paper:mbc`` (:mod:`orthosis_cli.resources`).
    """
    p = resolve(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputNotFoundError(f"{p}: file not found") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{p}: not a text file; expected YAML (or an HDF5 artefact)") from None
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read ({exc.strerror})") from None
    try:
        data = parse_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{p}: not valid YAML{where}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: expected a mapping at the top level, got {type(data).__name__}")
    return data


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``dotted.key=value``; the value is parsed as a YAML scalar/list.

    Parameters
    ----------
    text : str
        One override as typed; an empty value means null.
    """
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(f"--set {text!r}: expected dotted.key=value")
    try:
        value = parse_yaml(raw) if raw.strip() else None
    except yaml.YAMLError:
        raise ConfigError(f"--set {text!r}: value is not valid YAML") from None
    return key, value


def apply_overrides(data: dict[str, Any], overrides: Sequence[str], source: str) -> dict[str, Any]:
    """Return a copy of ``data`` with each ``dotted.key=value`` applied.

    Missing sections along a dotted key are created; the result is validated afterwards, like the file.

    Parameters
    ----------
    data : dict
        The parsed config; not modified.
    overrides : sequence of str
        ``dotted.key=value`` changes, applied in order.
    source : str
        Named in errors (the config file).
    """
    out = _deepcopy(data)
    for text in overrides:
        key, value = parse_override(text)
        node: dict[str, Any] = out
        parts = key.split(".")
        for part in parts[:-1]:
            child = node.get(part)
            if child is None:
                child = {}
                node[part] = child
            if not isinstance(child, dict):
                raise ConfigError(f"{source}: --set {key}: {part!r} is not a section")
            node = child
        node[parts[-1]] = value
    return out


def _deepcopy(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _deepcopy(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_deepcopy(v) for v in obj]
    return obj


def _type_name(tp: Any) -> str:
    origin = get_origin(tp)
    if origin in (Union, types.UnionType):
        return " or ".join(_type_name(a) for a in get_args(tp))
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(tp))
    if origin in (list, tuple):
        args = get_args(tp)
        return f"a list of {_plural(args[0])}" if args else "a list"
    if tp is type(None):
        return "null"
    if tp is float:
        return "a number"
    if tp is int:
        return "an integer"
    if tp is bool:
        return "true/false"
    if tp is str:
        return "a string"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return getattr(tp, "__name__", str(tp))


def _plural(tp: Any) -> str:
    names = {float: "numbers", int: "integers", bool: "true/false values", str: "strings"}
    if tp in names:
        return str(names[tp])
    if dataclasses.is_dataclass(tp):
        return "mappings"
    return f"items of type {_type_name(tp)}"


def _convert(value: Any, tp: Any, where: str) -> Any:
    origin = get_origin(tp)
    if tp is Any:
        return value
    if origin in (Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        alternatives = [a for a in args if a is not type(None)]
        if len(alternatives) == 1:  # an optional field: its own error says more than "expected X or null"
            return _convert(value, alternatives[0], where)
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(value, arg, where)
            except ConfigError as exc:
                errors.append(exc)
        raise ConfigError(f"{where}: expected {_type_name(tp)}, got {_show(value)}")
    if origin is typing.Literal:
        if value in get_args(tp):
            return value
        raise ConfigError(f"{where}: expected {_type_name(tp)}, got {_show(value)}")
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {_show(value)}")
        if not math.isfinite(float(value)):
            raise ConfigError(f"{where}: expected a finite number, got {value!r}")
        return float(value)
    if tp is int:
        value = whole(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {_show(value)}")
        # every count is stored as int64 (HDF5 has no wider integer): 10**30 was exit 70 (make fuzz)
        if abs(value) >= 2**63:
            raise ConfigError(f"{where}: expected an integer of at most 18 digits, got {_show(value)}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true/false, got {_show(value)}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {_show(value)}")
        return value
    if origin in (list, tuple):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected {_type_name(tp)}, got {_show(value)}")
        args = get_args(tp)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise ConfigError(f"{where}: expected a list of {len(args)} items, got {len(value)}")
            return tuple(_convert(v, a, f"{where}[{i}]") for i, (v, a) in enumerate(zip(value, args, strict=True)))
        item = args[0] if args else Any
        conv = [_convert(v, item, f"{where}[{i}]") for i, v in enumerate(value)]
        return tuple(conv) if origin is tuple else conv
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: expected a mapping, got {_show(value)}")
        return _build(tp, value, where)
    raise TypeError(f"unsupported config type {tp!r}")  # programming error


def _show(value: Any, width: int = 60) -> str:
    if isinstance(value, (dict, list)):
        return type(value).__name__
    text = f"{value!r}"
    # a 309-digit integer or a pasted paragraph would make the one error line a page
    return text if len(text) <= width else f"{text[: width - 3]}..."


def unknown_key(key: str, names: Sequence[str], width: int = 160) -> str:
    """The message for an unknown ``key``: the closest allowed name, and the allowed ones within ``width``.

    Parameters
    ----------
    key : str
        The key given.
    names : sequence of str
        The keys allowed there.
    width : int
        Characters of the allowed list shown before it is cut (with how many were left out).
    """
    import difflib

    close = difflib.get_close_matches(key, names, n=1, cutoff=0.6)
    hint = f"did you mean {close[0]!r}? " if close else ""
    shown: list[str] = []
    for n in sorted(names):
        if shown and len(", ".join([*shown, n])) > width:
            break
        shown.append(n)
    rest = len(names) - len(shown)
    listed = ", ".join(shown) + (f" and {rest} more" if rest else "")
    return f"unknown key ({hint}expected one of: {listed})"


def whole(value: Any) -> Any:
    """A float that is a whole number as that integer (``2e3`` is how people write 2000); anything else as it is.

    A float past 2**53 is no exact integer (1e308 would become 309 digits) and is left a float.

    Parameters
    ----------
    value : any
        A value read from YAML or an HDF5 attribute.
    """
    if isinstance(value, float) and value.is_integer() and abs(value) <= 2.0**53:
        return int(value)
    return value


def _build(cls: type[T], data: Mapping[str, Any], where: str) -> T:
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}  # type: ignore[arg-type]
    prefix = where if where.endswith(" ") else f"{where}."
    unknown = [k for k in data if k not in fields]
    if unknown:
        raise ConfigError(f"{prefix}{unknown[0]}: {unknown_key(str(unknown[0]), list(fields))}")
    kwargs: dict[str, Any] = {}
    for name, f in fields.items():
        key = f"{prefix}{name}"
        if name in data:
            value = data[name]
            if f.metadata.get("inf_is_null") and isinstance(value, float) and value == math.inf:
                value = None
            kwargs[name] = _convert(value, hints[name], key)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(f"{key}: missing required key")
    try:
        return cls(**kwargs)
    except FieldError as exc:
        raise ConfigError(f"{prefix}{exc.key}: {exc.message}") from None


def from_mapping(
    cls: type[T],
    data: Mapping[str, Any],
    source: str = "<config>",
    *,
    overrides: Sequence[str] = (),
    option: str = "--set",
) -> T:
    """Build the dataclass ``cls`` from ``data``; errors name ``source`` and the key.

    Parameters
    ----------
    cls : type
        The (frozen) config dataclass.
    data : mapping
        The parsed YAML; unknown keys, missing keys and wrong types are refused.
    source : str
        Named in errors (the file, or the option that supplied the values).
    overrides : sequence of str
        The ``dotted.key=value`` changes already merged into ``data``: a bad value at (or below) one of
        their keys is reported against ``option`` and the override as typed, not against ``source``,
        which holds another value there.
    option : str
        The option the overrides came from, as shown in errors.
    """
    try:
        return _build(cls, data, f"{source}: ")
    except ConfigError as exc:
        blamed = _blame_override(str(exc), source, overrides, option)
        if blamed is None:
            raise
        raise ConfigError(blamed) from None


def _blame_override(message: str, source: str, overrides: Sequence[str], option: str) -> str | None:
    """``message`` (``source: key: why``) restated against the last override that set ``key``, else None."""
    head = f"{source}: "
    if not overrides or not message.startswith(head):
        return None
    key, sep, why = message[len(head) :].partition(": ")
    if not sep:
        return None
    for text in reversed(overrides):
        set_key, _ = parse_override(text)
        if key == set_key:
            return f"{option} {text.strip()}: {why}"
        if key.startswith((f"{set_key}.", f"{set_key}[")):
            return f"{option} {text.strip()}: {key}: {why}"
    return None


def from_section(cls: type[T], data: Any, source: str, section: str) -> T:
    """Build the dataclass ``cls`` from the section ``section`` of a file; errors name ``source: section.key``.

    Parameters
    ----------
    cls : type
        The (frozen) config dataclass.
    data : any
        The section's parsed YAML (a mapping, else an error naming the section).
    source : str
        The file, or the option that supplied the values.
    section : str
        The section's key in the file.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: {section}: expected a mapping, got {_show(data)}")
    return _build(cls, data, f"{source}: {section}")


def check_override_keys(cls: type, overrides: Sequence[str], option: str = "--set", shown_prefix: str = "") -> None:
    """Reject an override whose key is not in ``cls``'s schema, naming the option that gave it.

    Checked before the overrides are merged, so that a typo in ``--set`` is not
    reported against the config file it would have landed in.

    Parameters
    ----------
    cls : type
        The config dataclass the overrides apply to.
    overrides : sequence of str
        ``dotted.key=value`` changes.
    option : str
        The option that gave them, as shown in errors.
    shown_prefix : str
        Prepended to the key in errors, so it reads as the user typed it (e.g. ``truth.``).
    """
    for text in overrides:
        key, _ = parse_override(text)
        tp: Any = cls
        parts = key.split(".")
        for i, part in enumerate(parts):
            tp = _unwrap_optional(tp)
            if tp is Any or get_origin(tp) in (dict, Mapping):
                break  # free-form below here
            if not (dataclasses.is_dataclass(tp) and isinstance(tp, type)):
                raise ConfigError(f"{option} {shown_prefix}{key}: {'.'.join(parts[:i])!r} is not a section")
            names = sorted(f.name for f in dataclasses.fields(tp) if f.init)
            if part not in names:
                where = f"{shown_prefix}{'.'.join(parts[: i + 1])}"
                raise ConfigError(f"{option} {where}: {unknown_key(part, names)}")
            tp = get_type_hints(tp)[part]


def _unwrap_optional(tp: Any) -> Any:
    if get_origin(tp) in (Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return tp


def load(
    cls: type[T],
    path: str | Path | None,
    overrides: Sequence[str] = (),
    *,
    ignore: Sequence[str] = (),
    option: str = "--set",
    shown_prefix: str = "",
) -> T:
    """Load ``cls`` from a YAML file (or defaults when ``path`` is None).

    ``ignore`` lists top-level keys that are not part of the schema (for example
    ``kind`` and ``schema_version`` of hand-editable artefacts).  Errors in an
    override name ``option`` and the key as the user typed it (``shown_prefix``
    + key).

    Parameters
    ----------
    cls : type
        The config dataclass.
    path : str or Path, optional
        The YAML file; ``None`` for the defaults (plus overrides).
    overrides : sequence of str
        ``dotted.key=value`` changes, checked against the schema before they are merged.
    ignore : sequence of str
        Top-level keys dropped before validation.
    option : str
        The option the overrides came from, as shown in errors.
    shown_prefix : str
        Prepended to an override's key in errors.
    """
    check_override_keys(cls, overrides, option, shown_prefix)
    source = str(path) if path is not None else option
    data = read_yaml(path) if path is not None else {}
    data = {k: v for k, v in data.items() if k not in ignore}
    data = apply_overrides(data, overrides, source)
    # a bad value that --set gave is the override's, not the file's (the file holds another value there);
    # a prefixed option's keys are not the schema's, and those keep naming the file
    blame = overrides if path is not None and not shown_prefix else ()
    return from_mapping(cls, data, source, overrides=blame, option=option)


def to_mapping(obj: Any) -> Any:
    """Dataclass (nested) -> plain YAML-serialisable structure.

    Parameters
    ----------
    obj : Any
        A dataclass instance, list, tuple or scalar; tuples become lists.
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_mapping(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [to_mapping(v) for v in obj]
    if isinstance(obj, float):
        return float(obj)
    return obj


def dump_yaml(obj: Any) -> str:
    """YAML text for a dataclass or mapping, keys in declaration order.

    Parameters
    ----------
    obj : Any
        What to serialise (through :func:`to_mapping`).
    """
    return yaml.safe_dump(to_mapping(obj), sort_keys=False, default_flow_style=None)
