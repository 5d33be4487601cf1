"""From a plain config mapping to the validated dataclass the code takes.

The dataclasses next to the code hold the types, defaults and validation; `build` walks a mapping
against one, so a typo'd key or a bad value is refused with a message that names the full path
(`planner.c_puct must be > 0, got -1.0`). It takes plain data (dicts, lists, scalars): a Hydra
config is converted with `OmegaConf.to_container` in cli/ first.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

from parkzero.errors import ConfigError

T = TypeVar("T")


def join(path: str, key: str | int) -> str:
    """The path of `key` below `path` ('' is the root): 'planner' + 'c_puct' -> 'planner.c_puct'."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def build(cls: type[T], node: Mapping | None, path: str, **fixed: Any) -> T:
    """Instantiate dataclass `cls` from a mapping, recursing into nested dataclasses, enums and
    tuples; keys in `fixed` are given by the caller (and not read from the mapping)."""
    node = {} if node is None else node
    if not isinstance(node, Mapping):
        raise ConfigError(f"{path or 'the config'} must be a mapping, got {type(node).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    values: dict[str, Any] = dict(fixed)
    for key, value in node.items():
        if key in fixed:
            continue
        if key not in fields:
            where = path or "the config"
            raise ConfigError(
                f"{join(path, key)} is not a setting of {where}; known: {sorted(fields)}"
            )
        values[key] = coerce(hints[key], value, join(path, key))
    try:
        return cls(**values)
    except ValueError as err:
        message = str(err)
        # Dataclasses name themselves by domain ("mcts.c_puct"); say where in this config it is.
        head, _, rest = message.partition(".")
        if rest and " " not in head:
            raise ConfigError(join(path, rest) if path else message) from None
        raise ConfigError(f"{path}: {message}" if path else message) from None
    except TypeError as err:
        raise ConfigError(f"{path}: {err}" if path else str(err)) from None


def coerce(hint: Any, value: Any, path: str) -> Any:
    """value checked against a type hint (and converted: enum from its value, list to tuple)."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None:
            return None
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(args) != 1:
            return value
        hint, origin = args[0], typing.get_origin(args[0])
    if hint is Any or hint is object:
        return value
    if origin is tuple:
        return _tuple(typing.get_args(hint), value, path)
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return build(hint, value, path)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        try:
            return hint(value)
        except ValueError:
            raise ConfigError(
                f"{path} must be one of {[m.value for m in hint]}, got {value!r}"
            ) from None
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path} must be true or false, got {value!r}")
        return value
    if hint in (int, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path} must be a number, got {value!r}")
        if hint is float:
            return float(value)
        if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
            raise ConfigError(f"{path} must be an integer, got {value!r}")
        return int(value)
    if hint is str and not isinstance(value, str):
        raise ConfigError(f"{path} must be a string, got {value!r}")
    return value


def _tuple(args: tuple, value: Any, path: str) -> tuple:
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        raise ConfigError(f"{path} must be a list, got {value!r}")
    if len(args) == 2 and args[1] is Ellipsis:
        return tuple(coerce(args[0], v, join(path, i)) for i, v in enumerate(value))
    if args and len(args) != len(value):
        raise ConfigError(f"{path} must have {len(args)} items, got {list(value)!r}")
    if not args:
        return tuple(value)
    return tuple(
        coerce(a, v, join(path, i)) for i, (a, v) in enumerate(zip(args, value, strict=True))
    )


def pick(node: Mapping, cls: type) -> dict:
    """The entries of node that are fields of dataclass cls (a root config holds several)."""
    names = {f.name for f in dataclasses.fields(cls)}
    return {k: v for k, v in node.items() if k in names}


def without(node: Mapping, *keys: str) -> dict:
    """node as a dict, less keys."""
    return {k: v for k, v in node.items() if k not in keys}


__all__ = ["build", "coerce", "join", "pick", "without"]
