"""benchmarks/harness.py: the one timer, the command line and the output of every benchmark."""

import json

import pytest


class _Clock:
    """A fake clock: each call of a timed function moves it on by a fixed amount."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


class _Planner:
    clock = _Clock()

    def outer(self):
        self.clock.now += 2.0
        return self.inner() + 1

    def inner(self):
        self.clock.now += 1.0
        return 1


def test_phase_timer_counts_top_level_phases_once_and_restores(harness):
    original = _Planner.__dict__["outer"], _Planner.__dict__["inner"]
    for inner_top, inner_s, inner_calls in ((True, 1.0, 1), (False, 2.0, 2)):
        phases = [("outer", _Planner, "outer", True), ("inner", _Planner, "inner", inner_top)]
        with harness.PhaseTimer(phases, clock=_Planner.clock) as timer:
            assert _Planner().outer() == 2
            assert _Planner().inner() == 1
        # outer holds inner's first call: a top-level phase counts only the calls made outside
        # any other phase, an indented one (not top-level) every call
        assert timer.seconds["outer"] == 3.0 and timer.calls["outer"] == 1
        assert timer.seconds["inner"] == inner_s and timer.calls["inner"] == inner_calls
        assert (_Planner.__dict__["outer"], _Planner.__dict__["inner"]) == original


def test_phase_timer_refuses_a_function_the_owner_does_not_define_and_restores(harness):
    class Child(_Planner):
        pass

    original = _Planner.__dict__["outer"]
    phases = [("outer", _Planner, "outer", True), ("inherited", Child, "inner", False)]
    with pytest.raises(ValueError, match="'inherited'.*defines no function 'inner'"):
        harness.PhaseTimer(phases).__enter__()
    assert _Planner.__dict__["outer"] is original  # the phases wrapped before it are undone


def test_time_calls_warms_up_untimed_then_times_each_call(harness):
    clock, calls = _Clock(), []

    def work():
        calls.append(clock.now)
        clock.now += 0.5 * len(calls)  # each call slower than the one before

    times = harness.time_calls(work, 3, warmup=2, clock=clock)
    assert len(calls) == 5 and times == [1.5, 2.0, 2.5]
    assert harness.timed(lambda: 42, clock) == (0.0, 42)
    with pytest.raises(ValueError, match="repeats must be >= 1"):
        harness.time_calls(work, 0)


def test_parser_takes_the_docstring_line_and_the_overrides(harness):
    parser = harness.parser("Speed of X.\n\nMore text.", harness.BENCH_OVERRIDES)
    parser.add_argument("--n", type=int, default=1)
    assert parser.description == "Speed of X."
    args = parser.parse_args(["--n", "3", "mcts.c_puct=2", "n=5"])
    assert args.n == 3 and args.overrides == ["mcts.c_puct=2", "n=5"]
    assert not hasattr(harness.parser("Y.").parse_args([]), "overrides")
    with pytest.raises(SystemExit):
        harness.check_choices(parser, "levels", ["normal", "hard"], ["normal", "complex"])


def test_cell_specs_are_the_first_of_one_cell_kinds_round_robin(harness):
    job = harness.job(["split=val"])
    specs = harness.cell_specs(job, "lot", "complex", 4)
    assert [(s.layout, s.level, s.split) for s in specs] == [("lot", "complex", "val")] * 4
    kinds = [s.kind for s in specs]
    assert len(set(kinds[:3])) == 3 and kinds[3] == kinds[0]


def test_results_are_written_as_json_and_markdown_and_printed(harness, tmp_path, capsys):
    table = harness.markdown_table(("a", "b"), [(1, "x"), (2.5, None)])
    assert table.splitlines() == ["| a | b |", "|---|---|", "| 1 | x |", "| 2.5 | None |"]
    out = harness.write_results(tmp_path / "r", "speed", {"runs": [1, 2]}, table)
    assert json.loads((out / "speed.json").read_text()) == {"runs": [1, 2]}
    assert (out / "speed.md").read_text() == table + "\n"
    assert capsys.readouterr().out == table + "\n"
    assert harness.median([3.0, 1.0, 2.0]) == 2.0 and harness.median([]) is None
