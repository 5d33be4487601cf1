"""From a composed Hydra config to the validated dataclasses the code takes.

YAML under conf/ selects and overrides; the dataclasses next to the code hold the types, defaults and
validation. `build` walks a node against a dataclass, so a typo'd key or a bad value is refused with a
message that names the full path (`planner.c_puct must be > 0, got -1.0`).
"""

from __future__ import annotations

import dataclasses
import enum
import os
import sys
import types
import typing
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, TypeVar

from parkzero.errors import ParkzeroError

T = TypeVar("T")


class ConfigError(ParkzeroError, ValueError):
    """An invalid configuration value; the message names the setting."""


def conf_dir() -> Path:
    """The conf/ tree: $PARKZERO_CONF_DIR, else the repository's (editable install), else packaged."""
    env = os.environ.get("PARKZERO_CONF_DIR")
    if env:
        return Path(env).resolve()
    repo = Path(__file__).resolve().parents[3] / "conf"
    if repo.is_dir():
        return repo
    return Path(__file__).resolve().parents[1] / "conf"


def _plain(node: Any) -> Any:
    try:
        from omegaconf import DictConfig, ListConfig, OmegaConf

        if isinstance(node, (DictConfig, ListConfig)):
            return OmegaConf.to_container(node, resolve=True)
    except ImportError:  # pragma: no cover
        pass
    return node


def build(cls: type[T], node: Mapping | None, path: str, **fixed: Any) -> T:
    """Instantiate dataclass `cls` from a mapping, recursing into nested dataclasses and enums."""
    node = _plain(node) or {}
    if not isinstance(node, Mapping):
        raise ConfigError(f"{path} must be a mapping, got {type(node).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name for f in dataclasses.fields(cls)}
    values: dict[str, Any] = dict(fixed)
    for key, value in node.items():
        if key in fixed:
            continue
        if key not in fields:
            raise ConfigError(f"{path}.{key} is not a setting of {path}; known: {sorted(fields)}")
        values[key] = _coerce(hints[key], value, f"{path}.{key}")
    try:
        return cls(**values)
    except ValueError as err:
        message = str(err)
        # Dataclasses name themselves by domain ("mcts.c_puct"); say where in this config it is.
        head, _, rest = message.partition(".")
        raise ConfigError(
            f"{path}.{rest}" if rest and " " not in head else f"{path}: {message}"
        ) from None
    except TypeError as err:
        raise ConfigError(f"{path}: {err}") from None


def _coerce(hint: Any, value: Any, path: str) -> Any:
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None:
            return None
        hint = args[0] if len(args) == 1 else hint
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return build(hint, value, path)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        try:
            return hint(value)
        except ValueError:
            raise ConfigError(
                f"{path} must be one of {[m.value for m in hint]}, got {value!r}"
            ) from None
    if hint is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if hint in (int, float) and (isinstance(value, bool) or not isinstance(value, (int, float))):
        raise ConfigError(f"{path} must be a number, got {value!r}")
    return value


def without(node: Mapping, *keys: str) -> dict:
    plain = dict(_plain(node))
    for key in keys:
        plain.pop(key, None)
    return plain


def run_cli(name: str, body: Callable[[], int | None]) -> int:
    """Run a CLI body; known user errors become one line on stderr and exit code 2."""
    try:
        return int(body() or 0)
    except (ParkzeroError, FileNotFoundError) as err:
        print(f"{name}: error: {err}", file=sys.stderr)
        return 2


def rewrite_scalar_group(argv: list[str], key: str, field: str) -> list[str]:
    """`scenario=FILE` reads better than `scenario.file=FILE`; Hydra needs the latter."""
    out = []
    for arg in argv:
        if arg.startswith(f"{key}="):
            out.append(f"{key}.{field}={arg[len(key) + 1 :]}")
        else:
            out.append(arg)
    return out


def entry_point(
    tool: str,
    config_name: str,
    body: Callable[[Any], int | None],
    argv_rewrite: Callable[[list[str]], list[str]] | None = None,
) -> Callable[[], None]:
    """A console-script `main` for a Hydra tool: compose conf/<config_name>.yaml with the command
    line, run body(cfg), turn user errors into one line and exit code 2."""
    import hydra

    @hydra.main(config_path=str(conf_dir()), config_name=config_name, version_base="1.3")
    def _hydra_main(cfg) -> None:
        code = run_cli(tool, lambda: body(cfg))
        if code:
            sys.exit(code)

    def main() -> None:
        if argv_rewrite is not None:
            sys.argv = [sys.argv[0], *argv_rewrite(sys.argv[1:])]
        _hydra_main()

    return main
