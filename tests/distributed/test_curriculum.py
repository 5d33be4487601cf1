"""The curriculum: the mix of (layout, level) cells moves towards what the model fails, keeps its
floor, is a pure function of the observed rates, and self-play's specs follow it."""

from collections import Counter

import numpy as np
import pytest

from parkzero.distributed.curriculum import (
    Curriculum,
    combined_failure,
    compute_mix,
    eval_failure,
)
from parkzero.distributed.settings import CurriculumConfig
from protocol_rows import protocol_row

LAYOUTS, LEVELS, KINDS = (
    ("aisle", "lot"),
    ("normal", "complex", "extreme"),
    (
        "parallel",
        "perpendicular",
        "diagonal",
    ),
)


def _curriculum(**cfg) -> Curriculum:
    return Curriculum.of(CurriculumConfig(**cfg), LAYOUTS, LEVELS, KINDS)


def _episodes(cell: str, found: list[bool]) -> list[dict]:
    return [{"cell": cell, "found": f} for f in found]


def _eval_row(layout, level, met: bool, target=True) -> dict:
    """MCTS at a 5 s limit: it met its target (or, without one, found a path) in 0.5 s, or not."""
    return protocol_row(
        layout=layout, level=level, found=met, time_s=0.5, target=10.0 if target else None,
        ttq=0.5 if met and target else None, limit_s=5.0,
    )  # fmt: skip


def test_the_mix_starts_uniform_and_moves_towards_the_failing_cell():
    c = _curriculum(inputs=("selfplay",))
    assert c.mix == pytest.approx({cell: 1 / 6 for cell in c.cells})
    for cell in c.cells:
        c.observe_episodes(_episodes(cell, [True] * 8))
    c.observe_episodes(_episodes("lot-extreme", [False] * 64))  # the window forgets the wins
    c.update(step=100)
    assert max(c.mix, key=c.mix.get) == "lot-extreme"
    assert c.mix["lot-extreme"] > 0.5
    assert sum(c.mix.values()) == pytest.approx(1.0)


def test_every_cell_keeps_its_floor_share():
    c = _curriculum(inputs=("selfplay",), floor=0.1)
    for cell in c.cells:
        c.observe_episodes(_episodes(cell, [cell != "aisle-normal"] * 10))
    c.update(step=1)
    # aisle-normal fails, every other cell succeeds: they keep exactly the floor
    others = [v for cell, v in c.mix.items() if cell != "aisle-normal"]
    assert others == pytest.approx([0.1] * 5)
    assert c.mix["aisle-normal"] == pytest.approx(0.5)
    mix = compute_mix({cell: 1.0 for cell in c.cells}, c.cells, 0.1, 3.0)
    assert mix == pytest.approx({cell: 1 / 6 for cell in c.cells})


def test_the_mix_is_a_pure_function_of_the_observed_rates():
    rows = [_eval_row("lot", "complex", m) for m in (True, False, False, False)]
    rows += [_eval_row("aisle", "normal", True)] * 4
    mixes = []
    for _ in range(2):
        c = _curriculum()
        c.observe_evaluation(rows)
        c.observe_episodes(_episodes("aisle-extreme", [False, True, False]))
        c.update(step=7)
        mixes.append(c.mix)
    assert mixes[0] == mixes[1]
    # and its inputs are what the mix says: lot-complex failed 3 of 4, aisle-normal none
    assert c.eval_failure == {"lot-complex": 0.75, "aisle-normal": 0.0}
    assert mixes[0]["lot-complex"] > mixes[0]["aisle-normal"]


def test_an_unseen_cell_takes_the_inputs_mean_and_nothing_known_is_uniform():
    cells = ["a-x", "b-x", "c-x"]
    assert combined_failure([{}, {}], cells) is None
    out = combined_failure([{"a-x": 1.0, "b-x": 0.0}, {"a-x": 0.0}], cells)
    # input 1: c-x takes 0.5; input 2: b-x and c-x take 0.0
    assert out == pytest.approx({"a-x": 0.5, "b-x": 0.0, "c-x": 0.25})
    assert compute_mix(None, cells, 0.05, 1.0) == pytest.approx({c: 1 / 3 for c in cells})


def test_eval_failure_by_quality_and_by_censored_time():
    rows = [
        _eval_row("lot", "normal", True),
        _eval_row("lot", "normal", False),
        _eval_row("lot", "normal", False),
        _eval_row("aisle", "normal", True, target=False),  # no baseline path: any path counts
    ]
    assert eval_failure(rows) == pytest.approx({"lot-normal": 2 / 3, "aisle-normal": 0.0})
    by_time = eval_failure(rows, "censored_time")
    assert by_time["lot-normal"] == pytest.approx(1.0)  # the median is a miss, at the limit


def test_selfplay_specs_follow_the_mix_and_kinds_stay_round_robin():
    c = _curriculum(inputs=("selfplay",), floor=0.05)
    for cell in c.cells:
        c.observe_episodes(_episodes(cell, [cell != "lot-extreme"] * 10))
    c.update(step=0)
    rng = np.random.default_rng(0)
    specs = [s for _ in range(50) for s in c.draw(4, "train", 1000, rng)]
    counts = Counter(f"{s.layout}-{s.level}" for s in specs)
    for cell, share in c.mix.items():
        assert abs(counts[cell] - share * len(specs)) <= 1  # largest deficit: within one episode
    lot_extreme = [s.kind for s in specs if (s.layout, s.level) == ("lot", "extreme")]
    assert lot_extreme[:6] == list(KINDS) * 2
    assert all(s.split == "train" and 0 <= s.index < 1000 for s in specs)


def test_disabled_keeps_every_cell_at_the_same_share():
    c = _curriculum(enabled=False)
    c.observe_episodes(_episodes("lot-extreme", [False] * 20))
    metrics = c.update(step=5)
    assert c.mix == pytest.approx({cell: 1 / 6 for cell in c.cells})
    assert metrics["curriculum/lot-extreme"] == pytest.approx(1 / 6)
    assert metrics["curriculum/selfplay_path_rate/lot-extreme"] == 0.0


def test_the_state_restores_the_mix_its_inputs_and_the_draw():
    c = _curriculum(window_episodes=4)
    c.observe_evaluation([_eval_row("lot", "extreme", False)])
    c.observe_episodes(_episodes("aisle-complex", [True, False, False, False, False]))
    assert c.windows["aisle-complex"] == [0, 0, 0, 0]  # a sliding window of 4
    c.update(step=40)
    c.draw(3, "train", 100, np.random.default_rng(1))
    again = _curriculum(window_episodes=4)
    again.restore(c.state())
    assert again.state() == c.state()
    assert again.draw(5, "train", 100, np.random.default_rng(2)) == c.draw(
        5, "train", 100, np.random.default_rng(2)
    )
    # a run with fewer cells keeps what still applies and starts the mix uniform
    fewer = Curriculum.of(CurriculumConfig(), ("aisle",), LEVELS, KINDS)
    fewer.restore(c.state())
    assert set(fewer.mix) == {"aisle-normal", "aisle-complex", "aisle-extreme"}
    assert fewer.mix == pytest.approx({cell: 1 / 3 for cell in fewer.cells})
    assert "lot-extreme" not in fewer.eval_failure
