"""ROS 2 parameters: parameter files, the type check of a value, and config dataclasses as parameters.

Parameter files are `node: {ros__parameters: {...}}`, with `/**` wildcards and nesting. A node
builds each config dataclass with `declare_config`, which declares one parameter per field with
the dataclass's own default, so a default lives in exactly one place (the dataclass).
"""

from __future__ import annotations

import dataclasses
import difflib
import enum
import math
import types
import typing
from collections.abc import Callable, Collection, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import yaml

from localnav_ros.runtime.errors import RuntimeGraphError

Config = TypeVar("Config")
Declare = Callable[[str, Any], Any]
"""`Node.declare_parameter`-like: (name, default) -> the value in effect."""


def _flatten(values: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in values.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def load_parameter_file(path: Path | str) -> dict[str, dict[str, Any]]:
    """Parameters per node name from a ROS 2 parameter YAML file.

    Node keys may be plain names, fully qualified (`/ns/name`) or the wildcard `/**`; nested
    dictionaries become dotted names as rclpy reads them. Raises RuntimeGraphError naming the file
    when the layout is not a parameter file.
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise RuntimeGraphError(f"cannot read parameter file {path}: {exc}") from exc
    if not isinstance(data, dict):
        raise RuntimeGraphError(f"parameter file {path} must map node names to ros__parameters")
    result: dict[str, dict[str, Any]] = {}
    for node_key, body in data.items():
        if not isinstance(body, dict) or "ros__parameters" not in body:
            raise RuntimeGraphError(f"{path}: entry {node_key!r} has no 'ros__parameters' mapping")
        name = "/**" if str(node_key) in ("/**", "**") else str(node_key).rsplit("/", 1)[-1]
        result.setdefault(name, {}).update(_flatten(body["ros__parameters"] or {}))
    return result


def parameters_for(files: dict[str, dict[str, Any]], node_name: str) -> dict[str, Any]:
    """The values that apply to node_name: wildcard entries first, then its own."""
    return {**files.get("/**", {}), **files.get(node_name, {})}


def coerce(name: str, value: Any, default: Any) -> Any:
    """A parameter value in the type of its default, as rclpy would accept it."""
    if default is None or value is None:
        return value
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise RuntimeGraphError(f"parameter {name!r} must be a bool, got {value!r}")
        return value
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(default, (list, tuple)):
        # rclpy hands numeric arrays back as array.array, so any non-string iterable is a list here.
        if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
            raise RuntimeGraphError(
                f"parameter {name!r} must be a list like its default {list(default)!r}, got {value!r}")
        return [coerce(f"{name}[{i}]", item, default[0]) for i, item in enumerate(value)] if default else list(value)
    if not isinstance(value, type(default)):
        raise RuntimeGraphError(
            f"parameter {name!r} must be {type(default).__name__} like its default {default!r}, got {value!r}"
        )
    return value


BUILT_IN_PARAMETERS = frozenset({"use_sim_time"})
"""Parameters every rclpy node declares itself."""


class NodeParameters:
    """One node's given parameter values (its file sections, wildcard ones, overrides) and the names
    it declared, so that a runtime can refuse a misspelt key instead of ignoring it, as rclpy would."""

    def __init__(self, files: dict[str, dict[str, Any]], node_name: str, overrides: dict[str, Any]) -> None:
        self.values = {**parameters_for(files, node_name), **overrides}
        self.given = set(files.get(node_name, {})) | set(overrides)
        self.declared: set[str] = set()

    def declare(self, name: str, default: Any) -> Any:
        """The value of a declared parameter (given, else the default), in the default's type."""
        self.declared.add(name)
        return coerce(name, self.values.get(name, default), default)


def undeclared_parameters(nodes: dict[str, NodeParameters], files: dict[str, dict[str, Any]]) -> None:
    """Refuse parameters that the built graph's nodes never declared: each given to a node by name,
    and each wildcard (/**) one that no node declared.

    Raises:
        RuntimeGraphError: naming each unknown parameter, its node and the closest declared name.
    """
    problems = []
    for name, parameters in nodes.items():
        for key in sorted(parameters.given - parameters.declared - BUILT_IN_PARAMETERS):
            close = difflib.get_close_matches(key, sorted(parameters.declared), n=1)
            problems.append(f"node {name!r} has no parameter {key!r}" + (f"; did you mean {close[0]!r}?" if close else ""))
    declared_anywhere = set().union(BUILT_IN_PARAMETERS, *(p.declared for p in nodes.values()))
    problems += [f"no node has the parameter {key!r} given to every node (/**)"
                 for key in sorted(set(files.get("/**", {})) - declared_anywhere)]
    if problems:
        raise RuntimeGraphError("unknown parameters: " + "; ".join(problems))


@dataclass(frozen=True)
class Converted:
    """A config field declared under another name in another representation (units, an 'off' value).

    Attributes:
        name: the ROS parameter name.
        to_config: ROS value -> field value.
        to_parameter: field value -> ROS value (applied to the dataclass default).
    """

    name: str
    to_config: Callable[[Any], Any]
    to_parameter: Callable[[Any], Any]


def degrees(name: str) -> Converted:
    """A radians field declared in degrees, the unit a person writes in a parameter file.

    The default is rounded to 1e-9 degrees so it reads as written in the dataclass
    (`math.radians(25.0)` declares 25.0, not 25.000000000000004) and converts back to the same float.
    """
    return Converted(name, math.radians, lambda rad: round(math.degrees(rad), 9))


def zero_means_none(name: str) -> Converted:
    """An optional positive float declared with 0 (or less) standing for None, ROS's usual 'off'."""
    return Converted(name, lambda value: value if value > 0 else None, lambda value: 0.0 if value is None else value)


@dataclass(frozen=True)
class ConfigParameter:
    """One parameter declared for a config field.

    Attributes:
        name: the ROS parameter name.
        path: the field's dotted path in the config (`safety.memory.duration_s`).
        default: the ROS-side default, derived from the dataclass default.
        to_config: the declared (type-checked) value -> the field value.
    """

    name: str
    path: str
    default: Any
    to_config: Callable[[Any], Any]


NONE_STANDS_FOR: dict[type, Any] = {float: math.nan, str: ""}
"""ROS parameters have no None: an optional float field declares NaN for it, an optional str "".
An optional field of any other type needs a `Converted` entry in `names`."""


def config_parameters(config_type: type, prefix: str = "", names: Mapping[str, str | Converted] | None = None,
                      given: Collection[str] = ()) -> list[ConfigParameter]:
    """The parameters `declare_config` declares for config_type, in field order.

    A field is declared as prefix + its name; a nested dataclass's fields under its own name and a
    dot (`sampling.temperature`). `names` maps a dotted field path to the full ROS name to use
    instead: for a nested dataclass field, the prefix of its fields ("" declares them flat); for a
    leaf, its name or a `Converted`. Fields in `given` (dotted paths) are not declared.

    ROS values: tuples are lists, enums their value, None per NONE_STANDS_FOR.

    Raises:
        RuntimeGraphError: a `names` or `given` path that is no field, a field without a default
            that is not given, an optional field with no ROS stand-in for None, or two fields
            declared under one name.
    """
    names = dict(names or {})
    seen: set[str] = set()
    found = _field_parameters(config_type, prefix, "", names, set(given), seen)
    unknown = sorted((set(names) | set(given)) - seen)
    if unknown:
        raise RuntimeGraphError(f"{unknown} in names or given are not declared fields of {config_type.__name__}")
    declared: dict[str, str] = {}
    for parameter in found:
        if parameter.name in declared:
            raise RuntimeGraphError(f"parameter {parameter.name!r} would be declared for both "
                                    f"{declared[parameter.name]} and {parameter.path} of {config_type.__name__}")
        declared[parameter.name] = parameter.path
    return found


def declare_config(declare: Declare, config_type: type[Config], prefix: str = "",
                   names: Mapping[str, str | Converted] | None = None,
                   given: Mapping[str, Any] | None = None) -> Config:
    """Declare config_type's fields as parameters (see `config_parameters`) and build it from the values.

    Args:
        declare: `Node.declare_parameter`-like: (name, default) -> value.
        config_type: a (frozen) dataclass, possibly with nested dataclass fields.
        prefix: prepended to every name not set in `names`.
        names: ROS names (or prefixes, or conversions) by dotted field path, for names users
            already have.
        given: field values the node supplies itself (not parameters), by dotted field path.

    Raises:
        RuntimeGraphError: naming the parameter and its value, when the value does not have the
            default's type, is not one of an enum's values, or the layout is wrong (see
            config_parameters). The config's own checks raise their own errors.
    """
    given = dict(given or {})
    values = {p.path: p.to_config(coerce(p.name, declare(p.name, p.default), p.default))
              for p in config_parameters(config_type, prefix, names, given)}
    return _build(config_type, "", {**values, **given})


def _field_default(spec: dataclasses.Field) -> Any:
    """The field's default, a fresh one for default_factory fields (nested configs), else MISSING."""
    if spec.default is not dataclasses.MISSING:
        return spec.default
    if spec.default_factory is not dataclasses.MISSING:
        return spec.default_factory()
    return dataclasses.MISSING


def _field_parameters(config_type: type, prefix: str, base: str, names: dict[str, str | Converted],
                      given: set[str], seen: set[str]) -> list[ConfigParameter]:
    """The parameters of config_type's fields under base (a dotted path), recursing into nested
    configs; records in seen the paths of names and given it met, so the caller can report the rest."""
    hints = typing.get_type_hints(config_type)
    found: list[ConfigParameter] = []
    for spec in dataclasses.fields(config_type):
        path = base + spec.name
        if path in names or path in given:
            seen.add(path)
        if path in given or not spec.init:
            continue
        default = _field_default(spec)
        if dataclasses.is_dataclass(default):
            nested_prefix = names.get(path, f"{prefix}{spec.name}.")
            if not isinstance(nested_prefix, str):
                raise RuntimeGraphError(
                    f"{path} is a nested config: name it with a prefix string, not {nested_prefix!r}")
            found += _field_parameters(type(default), nested_prefix, path + ".", names, given, seen)
        elif default is dataclasses.MISSING:
            raise RuntimeGraphError(f"{config_type.__name__}.{spec.name} has no default: the node must give {path}")
        else:
            found.append(_leaf(path, names.get(path, prefix + spec.name), default, hints[spec.name]))
    return found


def _leaf(path: str, name: str | Converted, default: Any, hint: Any) -> ConfigParameter:
    """The parameter of one field; its default and conversion follow the field's value and type."""
    if isinstance(name, Converted):
        return ConfigParameter(name.name, path, name.to_parameter(default), name.to_config)
    if isinstance(default, enum.Enum):
        return ConfigParameter(name, path, default.value, lambda value: _enum_member(name, type(default), value))
    if isinstance(default, tuple):
        return ConfigParameter(name, path, list(default), tuple)
    stand_in = _none_stand_in(name, hint, default)
    if stand_in is None:
        return ConfigParameter(name, path, default, lambda value: value)
    return ConfigParameter(name, path, stand_in if default is None else default,
                           lambda value: None if _is_stand_in(value, stand_in) else value)


def _none_stand_in(name: str, hint: Any, default: Any) -> Any:
    """The ROS value for None of an optional field (None when the field is not optional)."""
    if typing.get_origin(hint) not in (typing.Union, types.UnionType) or type(None) not in typing.get_args(hint):
        return None
    (kind, *others) = [t for t in typing.get_args(hint) if t is not type(None)]
    if others or kind not in NONE_STANDS_FOR:
        raise RuntimeGraphError(f"parameter {name!r} is {hint}, default {default!r}: no ROS value stands for None; "
                                f"declare it with a Converted name")
    return NONE_STANDS_FOR[kind]


def _is_stand_in(value: Any, stand_in: Any) -> bool:
    """Whether value is the ROS stand-in for None (NaN compares unequal to itself)."""
    if isinstance(stand_in, float):
        return isinstance(value, float) and math.isnan(value)
    return value == stand_in


def _enum_member(name: str, enum_type: type[enum.Enum], value: Any) -> enum.Enum:
    """The member whose value a parameter holds; a typo is refused here, listing the choices."""
    try:
        return enum_type(value)
    except ValueError:
        choices = ", ".join(repr(m.value) for m in enum_type)
        raise RuntimeGraphError(f"parameter {name!r} must be one of {choices}, got {value!r}") from None


def _build(config_type: type[Config], base: str, values: Mapping[str, Any]) -> Config:
    """config_type from field values by dotted path; nested configs are built from theirs unless given whole."""
    kwargs: dict[str, Any] = {}
    for spec in dataclasses.fields(config_type):
        path = base + spec.name
        if not spec.init:
            continue
        if path in values:
            kwargs[spec.name] = values[path]
        else:
            kwargs[spec.name] = _build(type(_field_default(spec)), path + ".", values)
    return config_type(**kwargs)
