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


HARD_TIER = "hard tier"  # every lot scene, plus aisle complex and extreme (docs/design.md)
BASELINES = ("hybrid_astar", "hybrid_astar_tuned")


def in_hard_tier(row: dict) -> bool:
    """Where search effort, and so learning, decides planning time."""
    return row.get("layout", "aisle") == "lot" or row["level"] in ("complex", "extreme")


def comparison(rows: list[dict]) -> list[dict]:
    """MCTS against each Hybrid A* baseline, on the hard tier first, then by layout and level:
    success, the censored median time (a miss at its time limit; MCTS to the quality of the best
    baseline path), their ratio, and MCTS's iterations to that quality.

    Rows of the paper's baseline and MCTS at the first discretisation only (the shared one)."""
    first = {}
    for r in rows:
        if r["planner"] in ("hybrid_astar", "mcts"):
            first.setdefault(r["planner"], r["discretisation"])
    rows = [r for r in rows if r["discretisation"] == first.get(r["planner"], r["discretisation"])]
    cells: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for r in rows:
        layout = r.get("layout", "aisle")
        keys = [(layout, r["level"]), (layout, "all"), ("all", "all")]
        if in_hard_tier(r):
            keys.insert(0, (HARD_TIER, "all"))
        for key in keys:
            cells[key].append(r)
    order = sorted(
        cells, key=lambda k: (k[0] != HARD_TIER, k[0] == "all", k[0], k[1] == "all", k[1])
    )
    out = []
    for layout, level in order:
        rs = cells[(layout, level)]
        by_planner: dict[str, list[dict]] = defaultdict(list)
        for r in rs:
            by_planner[r["planner"]].append(r)
        entry: dict = {"layout": layout, "level": level, "n": len({r["scenario"] for r in rs})}
        for planner, prs in sorted(by_planner.items()):
            entry[planner] = {
                "n": len(prs),
                "success_rate": sum(r["found"] for r in prs) / len(prs),
                "censored_median_s": _pct([r["censored_time_s"] for r in prs], 50),
                "censored_p90_s": _pct([r["censored_time_s"] for r in prs], 90),
                "median_expansions": _pct([r["expansions"] for r in prs], 50),
            }
        m = by_planner.get("mcts")
        if m:
            with_target = [r for r in m if r.get("target_cost") is not None]
            met = [r for r in with_target if r.get("time_to_quality_s") is not None]
            entry["mcts"]["quality_met"] = len(met)
            entry["mcts"]["with_target"] = len(with_target)
            entry["mcts"]["median_iterations_to_quality"] = _pct(
                [r["expansions_to_quality"] for r in met if r.get("expansions_to_quality")], 50
            )
            for base in BASELINES:
                if base in entry and entry[base]["censored_median_s"]:
                    entry[f"ratio_vs_{base}"] = (
                        entry["mcts"]["censored_median_s"] / entry[base]["censored_median_s"]
                    )
        out.append(entry)
    return out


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
        "comparison": comparison(rows),
        "ratio": ratios(rows, epsilon),
        "invalid_paths": sum(1 for r in rows if r["path_ok"] is False),
    }


def _fmt(v, digits=3):
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def comparison_markdown(entries: list[dict]) -> list[str]:
    """The comparison as a table: per layout and level (the hard tier first), each planner's
    success and censored median time, MCTS's ratios to the baselines and iterations to quality."""
    planners = [p for p in (*BASELINES, "mcts") if any(p in e for e in entries)]
    if not planners:
        return []
    head = ["layout", "level", "n"]
    for p in planners:
        head += [f"{p} success", f"{p} censored median s"]
    if "mcts" in planners:
        head += ["MCTS quality met", "MCTS median iterations to quality"]
        head += [f"ratio vs {b}" for b in BASELINES if b in planners]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for e in entries:
        cols = [e["layout"], e["level"], str(e["n"])]
        for p in planners:
            s = e.get(p, {})
            cols += [_fmt(s.get("success_rate"), 2), _fmt(s.get("censored_median_s"))]
        if "mcts" in planners:
            m = e.get("mcts", {})
            cols += [
                f"{m.get('quality_met', 0)}/{m.get('with_target', 0)}",
                _fmt(m.get("median_iterations_to_quality"), 0),
            ]
            cols += [_fmt(e.get(f"ratio_vs_{b}")) for b in BASELINES if b in planners]
        lines.append("| " + " | ".join(cols) + " |")
    return lines


def markdown(summary: dict, header: str = "") -> str:
    compared = comparison_markdown(summary.get("comparison", []))
    lines = [
        header,
        "",
        *(
            [
                "Censored medians: a miss counts at its time limit; MCTS's time is to the quality "
                "of the best baseline path (C_path within 1 + epsilon of it).",
                "",
                *compared,
                "",
            ]
            if compared
            else []
        ),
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
