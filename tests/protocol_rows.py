"""The one factory of hand-made protocol rows (composition.protocol.result_row's fields) for the
tests of what reads them: the statistics, the benchmark summary, the training evaluation, the
curriculum and the scripts' tables. Importable from every test directory (tests/ is on sys.path
through tests/conftest.py)."""

from __future__ import annotations


def protocol_row(
    key: str = "s0",
    planner: str = "mcts",
    *,
    layout: str = "aisle",
    kind: str = "parallel",
    level: str = "normal",
    found: bool = True,
    time_s: float = 1.0,
    cost: float | None = 10.0,
    target: float | None = None,
    ttq: float | None = None,
    iterations: int | None = None,
    limit_s: float = 10.0,
    expansions: int = 10,
    length_m: float | None = None,
    reverse_length_m: float | None = None,
    **extra,
) -> dict:
    """A row of `planner` on scenario `key` that took time_s (and met `target` at ttq, after
    `iterations` iterations); censored_time_s by the protocol's rule: the time to the quality
    where there is a target, else the time to a path, else the time limit."""
    done = ttq if target is not None else (time_s if found else None)
    return {
        "key": key,
        "scenario": key,
        "layout": layout,
        "kind": kind,
        "level": level,
        "split": "val",
        "index": 0,
        "planner": planner,
        "discretisation": "0.1m/0.01rad",
        "found": found,
        "path_ok": True if found else None,
        "path_problems": [],
        "planning_time_s": time_s,
        "time_to_first_s": time_s if found else None,
        "first_cost": cost if found else None,
        "target_cost": target,
        "time_to_quality_s": ttq,
        "expansions_to_quality": iterations if ttq is not None else None,
        "time_limit_s": limit_s,
        "target_from": None,
        "censored_time_s": limit_s if done is None else min(done, limit_s),
        "cost": cost if found else None,
        "length_m": length_m,
        "gear_changes": 0,
        "reverse_length_m": reverse_length_m,
        "expansions": expansions,
        "stop_reason": "found" if found else "time_limit",
        **extra,
    }
