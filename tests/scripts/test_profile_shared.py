"""scripts/profile_shared.py: the split of each planner's time into shared and own code."""

import pytest

_NOW = [0.0]  # a fake clock: the kernels below advance it, so the test needs no real timing


class _Kernel:
    def outer(self):
        _NOW[0] += 2.0
        return self.inner() + 1

    def inner(self):
        _NOW[0] += 1.0
        return 1


def test_nested_shared_calls_count_once_and_methods_are_restored(ps):
    original = _Kernel.__dict__["outer"], _Kernel.__dict__["inner"]
    targets = [(_Kernel, "outer"), (_Kernel, "inner")]
    with ps.SharedTimer(targets, clock=lambda: _NOW[0]) as timer:
        assert _Kernel().outer() == 2
        assert timer.take() == 3.0  # outer's 2 holding inner's 1, counted once (not 4)
        assert _Kernel().inner() == 1
        assert timer.take() == 1.0
        assert timer.take() == 0.0
    assert (_Kernel.__dict__["outer"], _Kernel.__dict__["inner"]) == original


def test_summary_of_the_shared_split(ps):
    # HA* 40 ms with 20 in shared code; MCTS 10 ms with 6 shared, 2 in the network.
    rows = [(0.040, 0.020, 0.010, 0.006, 0.002)] * 3
    s = ps.summarise(rows)
    assert s["measured"] == pytest.approx(0.25)
    assert s["free"] == pytest.approx(0.004 / 0.020)
    assert s["hybrid_astar_shared_share"] == pytest.approx(0.5)
    assert s["mcts_shared_share"] == pytest.approx(0.6)
    # A faster shared code moves the ratio from the measured one towards the free one.
    assert s["measured"] > s["x2"] > s["x5"] > s["x10"] > s["free"]
    assert s["free_and_network"] == pytest.approx(0.002 / 0.020)
    # No shared time: no speed-up of it changes anything.
    none = ps.summarise([(0.040, 0.0, 0.010, 0.0, 0.0)])
    assert none["free"] == none["x10"] == none["measured"] == pytest.approx(0.25)
