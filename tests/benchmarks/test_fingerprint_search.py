"""benchmarks/fingerprint_search.py: the comparison that backs "no search decision changed" claims."""


def _run(expansions=7, cost=12.5, stop="found"):
    return {"found": True, "expansions": expansions, "stop_reason": stop, "cost": cost, "poses": 80}


def test_identical_fingerprints_compare_clean(fp):
    a = {"s1": {"hybrid_astar": _run(), "mcts_planning": _run(3)}}
    assert fp.compare(a, a) == []


def test_a_changed_decision_is_reported(fp):
    old = {"s1": {"hybrid_astar": _run(), "mcts_planning": _run(3)}}
    new = {"s1": {"hybrid_astar": _run(), "mcts_planning": _run(4)}}
    problems = fp.compare(old, new)
    assert len(problems) == 1 and "s1 mcts_planning" in problems[0]


def test_time_limited_searches_and_missing_scenarios(fp):
    old = {"s1": {"hybrid_astar": _run(900, stop="time_limit")}, "s2": {"hybrid_astar": _run()}}
    new = {"s1": {"hybrid_astar": _run(950, stop="time_limit")}}
    problems = fp.compare(old, new)
    assert problems == ["s2: in only one of the two files"]


def test_fingerprint_is_deterministic(fp):
    first = fp.fingerprint(2, expansions=20)
    assert set(first) and all(
        set(v) == set(fp.PLANNERS) >= {"hybrid_astar", "hybrid_astar_tuned", "mcts_training"}
        for v in first.values()
    )
    assert fp.fingerprint(2, expansions=20) == first
