"""`parkzero.scenario/1` JSON: load, save, validate.

Validation happens on the whole document before anything is built, so a bad file is refused with
one error naming the field (``obstacles[2].polygon: ...``) and nothing is half-loaded.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import Polygon
from shapely.validation import explain_validity

from parkzero.atomic import atomic_write_text
from parkzero.errors import ParkzeroError
from parkzero.scenario.model import (
    Bounds,
    Obstacle,
    ObstacleKind,
    Pose,
    Scenario,
    ScenarioMeta,
)
from parkzero.vehicle import VehicleParams, footprint_corners

FORMAT = "parkzero.scenario/1"


class ScenarioError(ParkzeroError, ValueError):
    """A scenario document that is not of the parkzero.scenario/1 form; the message names the field."""

    def __init__(self, field: str, problem: str, source: str | None = None) -> None:
        self.field = field
        self.problem = problem
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{field}: {problem}")


def _number(doc: dict, key: str, path: str) -> float:
    if key not in doc:
        raise ScenarioError(f"{path}.{key}", "missing")
    value = doc[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{path}.{key}", f"must be a number, got {type(value).__name__}")
    if not math.isfinite(value):
        raise ScenarioError(f"{path}.{key}", f"must be finite, got {value!r}")
    return float(value)


def _object(doc: Any, path: str) -> dict:
    if not isinstance(doc, dict):
        raise ScenarioError(path, f"must be an object, got {type(doc).__name__}")
    return doc


def _pose(doc: Any, path: str) -> Pose:
    doc = _object(doc, path)
    yaw = _number(doc, "yaw_rad", path)
    return Pose.from_array((_number(doc, "x_m", path), _number(doc, "y_m", path), yaw))


def _vehicle(doc: Any) -> VehicleParams:
    doc = _object(doc, "vehicle")
    values = {k: _number(doc, k, "vehicle") for k in VehicleParams().to_dict()}
    try:
        return VehicleParams(**values)
    except ValueError as err:
        field, _, problem = str(err).partition(" ")
        raise ScenarioError(field, problem) from None


def _bounds(doc: Any) -> Bounds:
    doc = _object(doc, "bounds")
    b = Bounds(*(_number(doc, k, "bounds") for k in ("x_min_m", "x_max_m", "y_min_m", "y_max_m")))
    if not (b.x_min_m < b.x_max_m and b.y_min_m < b.y_max_m):
        raise ScenarioError("bounds", "min must be below max on both axes")
    return b


def _polygon(doc: Any, path: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(doc, list):
        raise ScenarioError(path, f"must be a list of [x, y] vertices, got {type(doc).__name__}")
    vertices = []
    for i, v in enumerate(doc):
        if (
            not isinstance(v, list)
            or len(v) != 2
            or any(isinstance(c, bool) or not isinstance(c, (int, float)) for c in v)
        ):
            raise ScenarioError(f"{path}[{i}]", "must be a pair of numbers [x, y]")
        if not all(math.isfinite(c) for c in v):
            raise ScenarioError(f"{path}[{i}]", f"must be finite, got {v!r}")
        vertices.append((float(v[0]), float(v[1])))
    if len(vertices) > 1 and vertices[0] == vertices[-1]:
        vertices.pop()  # a closed ring repeats its first vertex; store it open
    if len(vertices) < 3:
        raise ScenarioError(path, f"needs at least 3 vertices, got {len(vertices)}")
    shape = Polygon(vertices)
    if not shape.is_valid:
        raise ScenarioError(path, f"is not a simple polygon ({explain_validity(shape)})")
    if shape.area <= 1e-9:
        raise ScenarioError(path, "has zero area")
    return tuple(vertices)


def _obstacles(doc: Any) -> tuple[Obstacle, ...]:
    if not isinstance(doc, list):
        raise ScenarioError("obstacles", f"must be a list, got {type(doc).__name__}")
    out = []
    kinds = [k.value for k in ObstacleKind]
    for i, o in enumerate(doc):
        path = f"obstacles[{i}]"
        o = _object(o, path)
        kind = o.get("kind")
        if kind not in kinds:
            raise ScenarioError(f"{path}.kind", f"unknown obstacle kind {kind!r}; one of {kinds}")
        if "polygon" not in o:
            raise ScenarioError(f"{path}.polygon", "missing")
        out.append(Obstacle(ObstacleKind(kind), _polygon(o["polygon"], f"{path}.polygon")))
    return tuple(out)


def _meta(doc: Any) -> ScenarioMeta:
    if doc is None:
        return ScenarioMeta()
    doc = _object(doc, "meta")
    index, seed = doc.get("index"), doc.get("seed")
    for key, value in (("index", index), ("seed", seed)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
            raise ScenarioError(f"meta.{key}", "must be an integer")
    for key in ("parking_kind", "level", "split", "layout"):
        if doc.get(key) is not None and not isinstance(doc[key], str):
            raise ScenarioError(f"meta.{key}", "must be a string")
    return ScenarioMeta(
        doc.get("parking_kind"),
        doc.get("level"),
        doc.get("split"),
        index,
        seed,
        doc.get("layout"),  # absent in files written before layouts existed: None
    )


def pose_problem(
    scenario_bounds: Bounds, obstacles, vehicle: VehicleParams, pose: Pose
) -> str | None:
    """Why the vehicle cannot stand at pose (outside bounds, overlapping an obstacle), or None.

    Uses shapely, independently of the planners' fcl checker, so the two cross-check each other.
    """
    corners = footprint_corners(pose.as_array(), vehicle)
    if not bool(np.all(scenario_bounds.contains(corners))):
        return "vehicle footprint leaves the bounds"
    body = Polygon(corners)
    for i, o in enumerate(obstacles):
        if body.intersects(Polygon(o.polygon)):
            return f"vehicle footprint collides with obstacles[{i}] ({o.kind.value})"
    return None


def scenario_from_dict(doc: Any, source: str | None = None) -> Scenario:
    """Validate a parsed document and build the Scenario; raises ScenarioError naming the field."""
    try:
        doc = _object(doc, "document")
        fmt = doc.get("format")
        if fmt != FORMAT:
            raise ScenarioError("format", f"expected {FORMAT!r}, got {fmt!r}")
        for key in ("name", "vehicle", "start", "goal", "bounds", "obstacles"):
            if key not in doc:
                raise ScenarioError(key, "missing")
        if not isinstance(doc["name"], str) or not doc["name"]:
            raise ScenarioError("name", "must be a non-empty string")
        vehicle = _vehicle(doc["vehicle"])
        start, goal = _pose(doc["start"], "start"), _pose(doc["goal"], "goal")
        bounds = _bounds(doc["bounds"])
        obstacles = _obstacles(doc["obstacles"])
        for key, pose in (("start", start), ("goal", goal)):
            problem = pose_problem(bounds, obstacles, vehicle, pose)
            if problem:
                raise ScenarioError(key, problem)
        return Scenario(
            doc["name"], vehicle, start, goal, bounds, obstacles, _meta(doc.get("meta"))
        )
    except ScenarioError as err:
        if source and err.source is None:
            raise ScenarioError(err.field, err.problem, source) from None
        raise


def _pose_dict(p: Pose) -> dict[str, float]:
    return {"x_m": p.x_m, "y_m": p.y_m, "yaw_rad": p.yaw_rad}


def scenario_to_dict(scenario: Scenario) -> dict[str, Any]:
    b = scenario.bounds
    doc: dict[str, Any] = {
        "format": FORMAT,
        "name": scenario.name,
        "vehicle": scenario.vehicle.to_dict(),
        "start": _pose_dict(scenario.start),
        "goal": _pose_dict(scenario.goal),
        "bounds": {
            "x_min_m": b.x_min_m,
            "x_max_m": b.x_max_m,
            "y_min_m": b.y_min_m,
            "y_max_m": b.y_max_m,
        },
        "obstacles": [
            {"kind": o.kind.value, "polygon": [[x, y] for x, y in o.polygon]}
            for o in scenario.obstacles
        ],
    }
    m = scenario.meta
    if any(v is not None for v in (m.parking_kind, m.level, m.split, m.index, m.seed, m.layout)):
        doc["meta"] = {
            "parking_kind": m.parking_kind,
            "level": m.level,
            "split": m.split,
            "index": m.index,
            "seed": m.seed,
        }
        if m.layout is not None:  # last, so the rest of the text is as before layouts existed
            doc["meta"]["layout"] = m.layout
    return doc


def dumps(scenario: Scenario) -> str:
    """Canonical JSON text: same scenario, same bytes (generator determinism is checked on this)."""
    return json.dumps(scenario_to_dict(scenario), indent=2, sort_keys=False) + "\n"


def loads(text: str, source: str | None = None) -> Scenario:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as err:
        raise ScenarioError(
            "document", f"invalid JSON at line {err.lineno} column {err.colno}: {err.msg}", source
        ) from None
    return scenario_from_dict(doc, source)


def load(path: str | os.PathLike) -> Scenario:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError("file", "not found", str(path)) from None
    except UnicodeDecodeError:
        raise ScenarioError("document", "not UTF-8 text", str(path)) from None
    return loads(text, str(path))


def save(scenario: Scenario, path: str | os.PathLike) -> None:
    atomic_write_text(path, dumps(scenario))
