"""The config dataclasses as the schemas of their Hydra nodes, registered with the ConfigStore.

The dataclasses next to the code stay the single source of truth for names, types and defaults.
OmegaConf 2.3 cannot take them as they are: a frozen dataclass makes a read-only node (no
overrides), enums are matched by member name (`FROM_GOAL`) where our YAML and command lines use
values (`from_goal`), and it has no unions but `X | None`. So each is mirrored here by a plain
dataclass of the same field names and defaults: enums become their values (str), tuples lists,
other unions Any. OmegaConf then type-checks every `key=value` (a float field refuses `abc`,
a typo'd key is refused), and `composition.build` checks the rest (enum values, ranges) when the
tool builds its objects, naming the path either way.
"""

from __future__ import annotations

import dataclasses
import enum
import types
import typing
from typing import Any, Optional

from hydra.core.config_store import ConfigStore

from parkzero.composition.jobs import BenchOptions, GenerateOptions, PlanOptions, TrainOptions
from parkzero.composition.planners import (
    HYBRID_PLANNERS,
    OWN_DISCRETISATION,
    SHARED_PLANNER_FIELDS,
    SharedSettings,
)
from parkzero.planning.hybrid_astar import HybridAStarConfig
from parkzero.planning.mcts import MCTSConfig

_SCHEMAS: dict[tuple, type] = {}
_REGISTERED: set[str] = set()


def _hint(hint: Any) -> Any:
    """The OmegaConf-typed counterpart of a type hint."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(args) != 1:
            return Any
        inner = _hint(args[0])
        return Any if inner is Any else Optional[inner]  # noqa: UP045 - OmegaConf wants typing's
    if origin is tuple:
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return list[_hint(args[0])]
        return list[Any]
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return str
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return schema_of(hint)
    if hint in (int, float, bool, str):
        return hint
    return Any


def _plain(value: Any) -> Any:
    """A default as the schema holds it: enums by value, tuples as lists, dataclasses mirrored."""
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        mirror = schema_of(type(value))
        return mirror(**{f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)})
    return value


def _field(hint: Any, default: Any) -> tuple[Any, Any]:
    value = _plain(default)
    if isinstance(value, list) or dataclasses.is_dataclass(value):
        return hint, dataclasses.field(default_factory=lambda v=value: _copy(v))
    return hint, dataclasses.field(default=value)


def _copy(value: Any) -> Any:
    if isinstance(value, list):
        return [_copy(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.replace(value)
    return value


def _default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    raise TypeError(f"config field {f.name} has no default")


def schema_of(
    cls: type,
    exclude: tuple[str, ...] = (),
    extra: tuple[tuple[str, Any, Any], ...] = (),
    name: str | None = None,
) -> type:
    """A plain dataclass mirroring config dataclass `cls` (less `exclude`, `extra` (name, hint,
    default) first), cached so that one class stands for one schema."""
    key = (cls, exclude, extra, name)
    if key not in _SCHEMAS:
        hints = typing.get_type_hints(cls)
        fields = [(n, h, dataclasses.field(default=d)) for n, h, d in extra]
        for f in dataclasses.fields(cls):
            if f.name not in exclude:
                fields.append((f.name, *_field(_hint(hints[f.name]), _default(f))))
        _SCHEMAS[key] = dataclasses.make_dataclass(name or cls.__name__, fields)
    return _SCHEMAS[key]


def root_schema(name: str, parts: tuple[type, ...], nodes: dict[str, Any]) -> type:
    """A tool's root: the fields of each part (shared settings, the tool's options) side by side,
    and the nodes its defaults list fills (a schema, or Any for a planner block, whose schema
    comes with the planner's YAML)."""
    fields: list[tuple[str, Any, Any]] = []
    for part in parts:
        for f in dataclasses.fields(schema_of(part)):
            copy = dataclasses.field(default=f.default, default_factory=f.default_factory)
            fields.append((f.name, f.type, copy))
    for node, hint in nodes.items():
        if hint is Any:
            fields.append((node, Any, dataclasses.field(default=None)))
        else:
            fields.append(
                (node, schema_of(hint), dataclasses.field(default_factory=schema_of(hint)))
            )
    return dataclasses.make_dataclass(name, fields)


def _planner_schema(cls: type, name: str) -> type:
    shared = tuple(
        f
        for f in SHARED_PLANNER_FIELDS
        if not (f == "discretisation" and name in OWN_DISCRETISATION)
    )
    return schema_of(cls, shared, (("name", str, name),), f"{cls.__name__}_{name}")


def _train_nodes() -> dict[str, Any]:
    # For parkzero-train only: NetConfig and LearnerConfig live beside torch code, whose import
    # takes about 3 s (python -X importtime -c 'import torch'); the other tools do without it.
    from parkzero.distributed.settings import ClusterConfig, TrainConfig
    from parkzero.learning.features import FeatureConfig
    from parkzero.learning.learner import LearnerConfig
    from parkzero.learning.net import NetConfig
    from parkzero.learning.samples import SampleConfig
    from parkzero.tracking import TrackingConfig

    return {
        "hybrid_astar": Any,
        "hybrid_astar_tuned": Any,
        "mcts": Any,
        "selfplay": Any,
        "demonstrator": Any,
        "forward_demonstrator": Any,
        "net": NetConfig,
        "train": TrainConfig,
        "cluster": ClusterConfig,
        "tracking": TrackingConfig,
        "features": FeatureConfig,
        "samples": SampleConfig,
        "learner": LearnerConfig,
    }


def register(tool: str) -> None:
    """Store the schemas conf/<tool>.yaml composes with (idempotent): the planner group's and the
    tool's root, `<tool>_schema`."""
    if tool in _REGISTERED:
        return
    cs = ConfigStore.instance()
    if "planner" not in _REGISTERED:
        for hybrid in HYBRID_PLANNERS:
            cs.store(
                group="planner",
                name=f"{hybrid}_schema",
                node=_planner_schema(HybridAStarConfig, hybrid),
            )
        cs.store(group="planner", name="mcts_schema", node=_planner_schema(MCTSConfig, "mcts"))
        _REGISTERED.add("planner")
    parts: dict[str, tuple[tuple[type, ...], dict[str, Any]]] = {
        "generate": ((SharedSettings, GenerateOptions), {}),
        "plan": ((SharedSettings, PlanOptions), {"planner": Any}),
        "bench": (
            (SharedSettings, BenchOptions),
            {"hybrid_astar": Any, "hybrid_astar_tuned": Any, "mcts": Any},
        ),
    }
    if tool == "train":
        root = root_schema("TrainRoot", (SharedSettings, TrainOptions), _train_nodes())
    else:
        options, nodes = parts[tool]
        root = root_schema(f"{tool.capitalize()}Root", options, nodes)
    cs.store(name=f"{tool}_schema", node=root)
    _REGISTERED.add(tool)


__all__ = ["register", "root_schema", "schema_of"]
