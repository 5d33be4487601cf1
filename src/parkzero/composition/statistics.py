"""The statistics of the protocol's rows (`protocol.result_row`), defined once: the benchmark's
summary, the in-training evaluation, the curriculum and scripts/bench_tables.py all take them
from here, so a number of the same name means the same thing everywhere.

Times are censored (`censored_time_s`: the planner's time where it succeeded, its time limit
where it did not), so no median looks better by dropping failures. A row's quality is MCTS's:
it met the target (C_path within 1 + epsilon of the best baseline path) when
`time_to_quality_s` is set; rows without a target (no baseline found a path) have no quality.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np

Row = Mapping

HARD_TIER = "hard tier"  # every lot scene, plus aisle complex and extreme (docs/design.md)
ALL = "all"
LEVELS_HARDEST_FIRST = ("extreme", "complex", "normal")


# ---------------------------------------------------------------------------- numbers
def percentile(values: Sequence[float], q: float) -> float | None:
    """The q-th percentile (numpy's linear interpolation); None without values."""
    return float(np.percentile(values, q)) if len(values) else None


def median(values: Sequence[float]) -> float | None:
    return float(np.median(values)) if len(values) else None


def geometric_mean(values: Sequence[float], floor: float = 1e-4) -> float | None:
    """exp(mean(log(max(v, floor)))); None without values. Every value counts and a tenfold
    slower plan weighs the same wherever it lies, so it ranks a model's times over a few dozen
    scenes more steadily than one median, tail included (floor: a 0 s plan stays finite)."""
    if not len(values):
        return None
    return float(np.exp(np.mean(np.log(np.maximum(np.asarray(values, float), floor)))))


def ratio(a: float | None, b: float | None) -> float | None:
    """a / b where both are defined and b is not 0 (a time ratio of two medians)."""
    return None if a is None or not b else a / b


# ---------------------------------------------------------------------------- one row
def layout_of(row: Row) -> str:
    """A row's layout; rows from before there were car parks are aisle rows."""
    return row.get("layout", "aisle")


def in_hard_tier(row: Row) -> bool:
    """Where search effort, and so learning, decides planning time."""
    return layout_of(row) == "lot" or row["level"] in ("complex", "extreme")


def has_target(row: Row) -> bool:
    return row.get("target_cost") is not None


def met_quality(row: Row) -> bool:
    return has_target(row) and row.get("time_to_quality_s") is not None


def reached(row: Row) -> bool:
    """The run did what it was asked: met the quality, or found a path where it had no target."""
    return met_quality(row) if has_target(row) else bool(row["found"])


# ---------------------------------------------------------------------------- many rows
def success_rate(rows: Sequence[Row]) -> float | None:
    """The share of rows with a valid path; None without rows."""
    return sum(bool(r["found"]) for r in rows) / len(rows) if rows else None


def censored_times(rows: Iterable[Row]) -> list[float]:
    return [float(r["censored_time_s"]) for r in rows]


def planner_stats(rows: Sequence[Row]) -> dict:
    """One planner's rows: success, the censored median, p10 and p90 time, median nodes (Hybrid
    A* expansions, MCTS iterations; a miss counts with what it spent up to its limit)."""
    censored = censored_times(rows)
    return {
        "n": len(rows),
        "success_rate": success_rate(rows),
        "censored_median_s": median(censored),
        "censored_geomean_s": geometric_mean(censored),
        "censored_p10_s": percentile(censored, 10),
        "censored_p90_s": percentile(censored, 90),
        "median_expansions": median([r["expansions"] for r in rows]),
    }


def quality_stats(rows: Sequence[Row]) -> dict:
    """MCTS's rows: how many had a target, how many met it (and the rate), and the median
    iterations it took where it did."""
    with_target = [r for r in rows if has_target(r)]
    met = [r for r in with_target if met_quality(r)]
    iterations = [r["expansions_to_quality"] for r in met if r.get("expansions_to_quality")]
    return {
        "with_target": len(with_target),
        "quality_met": len(met),
        "quality_rate": len(met) / len(with_target) if with_target else None,
        "median_iterations_to_quality": median(iterations),
    }


def held_to_quality(rows: Sequence[Row]) -> list[Row]:
    """Every planner's rows held to MCTS's rule: a path counts only when its C_path meets the
    scene's quality target (the MCTS row's `target_cost`, (1 + epsilon) x the best baseline
    path); a baseline whose path misses it counts at its time limit, as an MCTS miss does. Each
    row gets `met_quality`. MCTS's rows and the rows of scenes without an MCTS row are kept as
    they are. The baselines stop at their first path, so a path that misses is a miss.
    Where no baseline found a path there is no target, and every planner keeps its censored time
    (the baselines' limit, MCTS's first path)."""
    targets = {r["key"]: r.get("target_cost") for r in rows if r["planner"] == "mcts"}
    out: list[Row] = []
    for r in rows:
        if r["planner"] == "mcts":
            out.append({**r, "met_quality": reached(r)})
            continue
        if r["key"] not in targets:
            out.append(r)
            continue
        target = targets[r["key"]]
        met = bool(r["found"]) and (
            target is None or (r.get("cost") is not None and float(r["cost"]) <= target + 1e-9)
        )
        censored = r["censored_time_s"] if met else r["time_limit_s"]
        out.append({**r, "censored_time_s": censored, "met_quality": met})
    return out


def held_stats(rows: Sequence[Row]) -> dict:
    """planner_stats of one planner's held_to_quality rows, with how many met the quality."""
    return {**planner_stats(rows), "quality_met": sum(bool(r.get("met_quality")) for r in rows)}


# ---------------------------------------------------------------------------- groups
def by_cell(rows: Iterable[Row]) -> dict[tuple[str, str], list[Row]]:
    """Rows by (layout, level), in the order the cells first appear."""
    out: dict[tuple[str, str], list[Row]] = {}
    for r in rows:
        out.setdefault((layout_of(r), r["level"]), []).append(r)
    return out


def groups(rows: Sequence[Row]) -> dict[tuple[str, str], list[Row]]:
    """The (layout, level) groups every table reports, each with its rows: the hard tier first,
    then each layout (lot first) by level, hardest first, and the layout's all, then all of it.
    Groups without rows are left out."""
    cells = by_cell(rows)
    layouts = sorted({lay for lay, _ in cells}, key=lambda name: (name != "lot", name))
    out: dict[tuple[str, str], list[Row]] = {}
    hard = [r for r in rows if in_hard_tier(r)]
    if hard:
        out[(HARD_TIER, ALL)] = hard
    for lay in layouts:
        for lev in LEVELS_HARDEST_FIRST:
            if (lay, lev) in cells:
                out[(lay, lev)] = cells[(lay, lev)]
        out[(lay, ALL)] = [r for r in rows if layout_of(r) == lay]
    if rows:
        out[(ALL, ALL)] = list(rows)
    return out


__all__ = [
    "ALL",
    "HARD_TIER",
    "LEVELS_HARDEST_FIRST",
    "by_cell",
    "censored_times",
    "groups",
    "has_target",
    "held_stats",
    "held_to_quality",
    "in_hard_tier",
    "layout_of",
    "median",
    "met_quality",
    "percentile",
    "planner_stats",
    "quality_stats",
    "ratio",
    "reached",
    "success_rate",
]
