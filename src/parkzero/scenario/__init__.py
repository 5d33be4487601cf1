"""Parking scenarios: the world model, its JSON format, and the procedural generator."""

from parkzero.scenario.io import (
    FORMAT,
    ScenarioError,
    dumps,
    load,
    loads,
    pose_problem,
    save,
    scenario_from_dict,
    scenario_to_dict,
)
from parkzero.scenario.model import (
    Bounds,
    Level,
    Obstacle,
    ObstacleKind,
    ParkingKind,
    Pose,
    Scenario,
    ScenarioMeta,
    SceneLayout,
)

__all__ = [
    "FORMAT",
    "Bounds",
    "Level",
    "Obstacle",
    "ObstacleKind",
    "ParkingKind",
    "Pose",
    "Scenario",
    "ScenarioError",
    "ScenarioMeta",
    "SceneLayout",
    "dumps",
    "load",
    "loads",
    "pose_problem",
    "save",
    "scenario_from_dict",
    "scenario_to_dict",
]
