"""Summaries of benchmark rows: success, planning-time percentiles, MCTS / Hybrid A* time ratios."""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np


def _pct(values, q):
    return None if not values else float(np.percentile(values, q))


def _stats(rows: list[dict], time_key: str = "planning_time_s") -> dict:
    found = [r for r in rows if r["found"]]
    times = [r[time_key] for r in found if r.get(time_key) is not None]
    return {
        "n": len(rows),
        "success_rate": len(found) / len(rows) if rows else None,
        "median_time_s": _pct(times, 50),
        "p10_time_s": _pct(times, 10),
        "p90_time_s": _pct(times, 90),
        "median_cost": _pct([r["cost"] for r in found], 50),
    }


def _finite_or_none(value: float | None) -> float | None:
    return value if value is not None and math.isfinite(value) else None


def ratios(rows: list[dict], epsilon: float) -> dict:
    """Per scenario: MCTS time-to-quality / Hybrid A* planning time, where both are defined."""
    by = defaultdict(dict)
    for r in rows:
        by[(r["scenario"], r["discretisation"])][r["planner"]] = r
    per, cost_ratio, quality_met = [], [], 0
    both = 0
    censored = []  # time-to-quality on every scenario Hybrid A* solved; a miss never gets there
    for pair in by.values():
        h, m = pair.get("hybrid_astar"), pair.get("mcts")
        if not (h and m and h["found"]):
            continue
        both += 1
        if m["found"] and m["cost"] is not None:
            cost_ratio.append(m["cost"] / h["cost"])
        ttq = m.get("time_to_quality_s")
        censored.append(math.inf if ttq is None else ttq)
        if ttq is not None:
            quality_met += 1
            per.append(ttq / h["planning_time_s"])
    ha_times = [
        p["hybrid_astar"]["planning_time_s"]
        for p in by.values()
        if p.get("hybrid_astar") and p["hybrid_astar"]["found"]
    ]
    mq_times = [
        p["mcts"]["time_to_quality_s"]
        for p in by.values()
        if p.get("mcts") and p["mcts"].get("time_to_quality_s") is not None
    ]
    return {
        "epsilon": epsilon,
        "scenarios_hybrid_astar_found": both,
        "mcts_met_quality": quality_met,
        "median_ratio_per_scenario": _pct(per, 50),
        # The paper's headline: MCTS median time-to-quality over Hybrid A*'s median planning time.
        "ratio_of_medians": (
            None
            if not (ha_times and mq_times)
            else float(np.median(mq_times) / np.median(ha_times))
        ),
        # The same over every scenario Hybrid A* solved, an MCTS miss counted as never: a worse
        # quality rate cannot look faster. None (strict JSON has no infinity) once the median
        # scenario is a miss.
        "ratio_of_medians_censored": _finite_or_none(
            float(np.median(censored) / np.median(ha_times)) if ha_times and censored else None
        ),
        "mean_cost_ratio": None if not cost_ratio else float(np.mean(cost_ratio)),
    }


def summarise(rows: list[dict], epsilon: float) -> dict:
    groups = defaultdict(list)
    for r in rows:
        layout = r.get("layout", "aisle")
        for lay in {"all", layout}:
            for kind in ("all", r["kind"]):
                for level in ("all", r["level"]):
                    groups[(r["planner"], r["discretisation"], lay, kind, level)].append(r)
    table = []
    for (planner, disc, layout, kind, level), rs in sorted(groups.items()):
        entry = {
            "planner": planner,
            "discretisation": disc,
            "layout": layout,
            "kind": kind,
            "level": level,
            **_stats(rs),
        }
        if planner == "mcts":
            entry["median_time_to_quality_s"] = _stats(rs, "time_to_quality_s")["median_time_s"]
            entry["median_time_to_first_s"] = _stats(rs, "time_to_first_s")["median_time_s"]
        table.append(entry)
    return {
        "groups": table,
        "ratio": ratios(rows, epsilon),
        "invalid_paths": sum(1 for r in rows if r["path_ok"] is False),
    }


def _fmt(v, digits=3):
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def markdown(summary: dict, header: str = "") -> str:
    lines = [
        header,
        "",
        "| planner | discretisation | layout | kind | level | n | success | median s | p10 s | "
        "p90 s | median time-to-quality s | median cost |",
        "|" + "---|" * 12,
    ]
    for g in summary["groups"]:
        lines.append(
            "| "
            + " | ".join(
                [
                    g["planner"],
                    g["discretisation"],
                    g.get("layout", "all"),
                    g["kind"],
                    g["level"],
                    str(g["n"]),
                    _fmt(g["success_rate"], 2),
                    _fmt(g["median_time_s"]),
                    _fmt(g["p10_time_s"]),
                    _fmt(g["p90_time_s"]),
                    _fmt(g.get("median_time_to_quality_s")),
                    _fmt(g["median_cost"], 1),
                ]
            )
            + " |"
        )
    r = summary["ratio"]
    lines += [
        "",
        f"MCTS vs Hybrid A* (quality: cost <= (1 + {r['epsilon']}) x Hybrid A*'s): "
        f"met on {r['mcts_met_quality']} of {r['scenarios_hybrid_astar_found']} scenarios Hybrid A* "
        f"solved; median per-scenario time ratio {_fmt(r['median_ratio_per_scenario'])}; "
        f"ratio of medians {_fmt(r['ratio_of_medians'])} "
        f"({_fmt(r.get('ratio_of_medians_censored'))} with misses counted as never); mean cost ratio "
        f"{_fmt(r['mean_cost_ratio'])}.",
        f"Paths failing the independent check: {summary['invalid_paths']}.",
        "",
    ]
    return "\n".join(lines)
