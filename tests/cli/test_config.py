"""Every YAML under conf/ composes against its schema, and builds into validated dataclasses."""

from pathlib import Path

import pytest
import yaml
from omegaconf.errors import ValidationError

from parkzero.cli.config import compose, compose_plain, conf_dir
from parkzero.composition.build import build
from parkzero.composition.jobs import bench_job, generate_job, plan_job
from parkzero.composition.planners import planner_config, shared_settings
from parkzero.distributed.settings import ClusterConfig, TrainConfig
from parkzero.distributed.setup import training_setup
from parkzero.errors import ConfigError
from parkzero.learning.net import NetConfig
from parkzero.planning.common import Direction
from parkzero.planning.hybrid_astar import HybridAStarConfig
from parkzero.planning.mcts import MCTSConfig
from parkzero.tracking import TrackingConfig

CONF = conf_dir()


def test_conf_dir_is_the_repository_tree():
    assert (CONF / "plan.yaml").exists() and Path(__file__).resolve().parents[2] / "conf" == CONF


@pytest.mark.parametrize("planner", ["hybrid_astar", "mcts"])
def test_plan_config_builds_each_planner(planner, tmp_path):
    root = compose_plain("plan", [f"planner={planner}", f"out={tmp_path}"])
    job = plan_job(root)
    assert job.planner == planner and job.out == tmp_path
    assert job.planner_cfg.actions == shared_settings(root).actions
    assert job.planner_cfg.direction == Direction.FROM_GOAL


def test_bench_and_generate_compose():
    job = bench_job(compose_plain("bench", ["planners=[hybrid_astar,mcts]", "n=4"]))
    assert isinstance(job.hybrid_cfg, HybridAStarConfig) and isinstance(job.mcts_cfg, MCTSConfig)
    assert len(job.specs) == 4 and job.mcts_cfg.connect_children == 2
    assert len(generate_job(compose_plain("generate")).specs) == 10


@pytest.mark.parametrize(
    "overrides",
    [[], ["train=smoke"], ["train=long"], ["net=wide"], ["train=smoke", "net=default"]],
)
def test_train_configs_build(overrides):
    setup = training_setup(compose_plain("train", overrides))
    assert setup.ctx.selfplay_mcts.mode.value == "training"
    assert setup.ctx.eval_mcts.mode.value == "planning"
    assert setup.train.eval.num_scenarios >= 1
    # MCTS and the baselines plan the evaluation with its one time limit, on the test split.
    assert setup.ctx.eval_mcts.time_limit_s == setup.train.eval.time_limit_s
    assert [name for name, _ in setup.ctx.baselines] == list(setup.train.eval.baselines)
    for _, cfg in setup.ctx.baselines:
        assert cfg.time_limit_s == setup.train.eval.time_limit_s
    assert setup.train.eval.split == "test"


def test_the_eval_baselines_and_a_lot_budget_build():
    setup = training_setup(
        compose_plain(
            "train",
            [
                "train.eval.baselines=[hybrid_astar,hybrid_astar_tuned]",
                "train.selfplay_max_expansions.lot=1000",
                "train.layouts=[aisle,lot]",
            ],
        )
    )
    (_, paper), (_, tuned) = setup.ctx.baselines
    assert paper.discretisation.xy_m == 0.1 and tuned.discretisation.xy_m == 0.5
    assert setup.ctx.selfplay_for("lot").max_expansions == 1000
    assert setup.ctx.selfplay_for("aisle") == setup.ctx.selfplay_mcts
    with pytest.raises(ConfigError, match="unknown baseline 'astar'"):
        training_setup(compose_plain("train", ["train.eval.baselines=[astar]"]))
    with pytest.raises(ConfigError, match="hybrid_astar_tuned.time_limit_s is 3.0, but"):
        training_setup(compose_plain("train", ["hybrid_astar_tuned.time_limit_s=3.0"]))
    with pytest.raises(ConfigError, match="floor x cells must be <= 1"):
        training_setup(compose_plain("train", ["train.curriculum.floor=0.2"]))


def test_an_eval_planner_limit_of_its_own_is_refused_for_train_eval_time_limit():
    root = compose_plain("train", ["mcts.time_limit_s=3.0"])
    with pytest.raises(
        ConfigError, match="mcts.time_limit_s is 3.0, but .*train.eval.time_limit_s"
    ):
        training_setup(root)
    setup = training_setup(compose_plain("train", ["train.eval.time_limit_s=3.0"]))
    assert setup.ctx.eval_mcts.time_limit_s == 3.0
    assert {cfg.time_limit_s for _, cfg in setup.ctx.baselines} == {3.0}


def test_a_selfplay_leaf_batch_is_refused_where_training_mode_would_ignore_it():
    with pytest.raises(ConfigError, match="selfplay.leaf_batch is 4, but .*planning mode only"):
        training_setup(compose_plain("train", ["selfplay.leaf_batch=4"]))
    # the default before 1, which the config.yaml of a run made then records: it resumes
    setup = training_setup(compose_plain("train", ["selfplay.leaf_batch=8"]))
    assert setup.ctx.selfplay_mcts.leaf_batch == 8


def test_selfplay_must_be_training_mode():
    with pytest.raises(ConfigError, match="selfplay.mode must be 'training'"):
        training_setup(compose_plain("train", ["selfplay.mode=planning"]))


def test_every_yaml_file_is_used_by_some_composition():
    files = {p.relative_to(CONF).with_suffix("").as_posix() for p in CONF.rglob("*.yaml")}
    mains = {"plan", "bench", "generate", "train"}
    groups = {f for f in files if "/" in f}
    for group_option in groups:
        group, option = group_option.split("/")
        main = "plan" if group == "planner" else "train"
        compose(main, [f"{group}={option}"])
    assert mains <= files


def _same_as_default(values: dict, default, where: str) -> list[str]:
    """The YAML entries whose value equals the dataclass default (nested blocks walked)."""
    same = []
    for key, value in values.items():
        current = getattr(default, key)
        if isinstance(value, dict):
            same += _same_as_default(value, current, f"{where}.{key}")
            continue
        current = getattr(current, "value", current)
        if isinstance(current, tuple):
            current = [getattr(c, "value", c) for c in current]
        if current == value:
            same.append(f"{where}.{key}")
    return same


def test_group_yaml_keeps_only_what_differs_from_the_dataclass_defaults():
    for name, default in [
        ("planner/hybrid_astar", HybridAStarConfig()),
        ("planner/mcts", MCTSConfig()),
        ("planner/mcts_paper", MCTSConfig()),
        ("net/default", NetConfig()),
        ("net/wide", NetConfig()),
        ("net/stem2", NetConfig()),
        ("train/default", TrainConfig()),
        ("train/long", TrainConfig()),
        ("cluster/local", ClusterConfig()),
        ("tracking/local", TrackingConfig()),
    ]:
        doc = yaml.safe_load((CONF / f"{name}.yaml").read_text()) or {}
        values = {k: v for k, v in doc.items() if k != "defaults"}
        assert _same_as_default(values, default, name) == []


def test_every_field_is_a_key_value_override_and_type_checked():
    # A field the YAML does not mention is still there, with its dataclass default...
    cfg = compose("plan", ["planner=hybrid_astar", "planner.heuristic_weight=2.0"])
    assert cfg.planner.heuristic_weight == 2.0 and cfg.planner.analytic_every == 5
    assert (
        plan_job(
            compose_plain("plan", ["planner.heuristic_weight=2.0"])
        ).planner_cfg.heuristic_weight
        == 2.0
    )
    # ... and a value of the wrong type is refused while composing.
    with pytest.raises(Exception) as info:
        compose("plan", ["planner.heuristic_weight=abc"])
    assert isinstance(info.value.__cause__, ValidationError)
    assert info.value.__cause__.full_key == "planner.heuristic_weight"


@pytest.mark.parametrize(
    "override, message",
    [
        ("planner.c_puct=-1", "planner.c_puct must be > 0"),
        ("planner.fpu=middle", "planner.fpu must be one of"),
        ("actions.num_steer=4", "actions.num_steer must be an odd integer"),
        ("discretisation.xy_m=0", "discretisation.xy_m must be > 0"),
        ("cost.gear_change=-2", "cost.gear_change"),
        ("planner.max_expansions=0", "planner.max_expansions must be an integer >= 1"),
    ],
)
def test_invalid_values_name_the_setting(override, message):
    root = compose_plain("plan", ["planner=mcts", override])
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        planner_config(root["planner"], shared_settings(root), "planner")


def test_unknown_key_is_refused():
    with pytest.raises(ConfigError, match=r"mcts.c_pcut is not a setting"):
        build(MCTSConfig, {"c_pcut": 1.0}, "mcts")


def test_the_demonstrators_build_in_selfplays_direction():
    setup = training_setup(compose_plain("train"))
    demo, forward = setup.ctx.demonstrator, setup.ctx.forward_demonstrator
    assert demo is not None and forward is not None
    assert forward.heuristic_weight == 1.0 < demo.heuristic_weight  # drives forward past slots
    assert forward.direction == demo.direction == setup.ctx.selfplay_mcts.direction
    off = training_setup(compose_plain("train", ["samples.forward_demonstration_above=null"]))
    assert off.ctx.forward_demonstrator is None and off.ctx.demonstrator is not None
    with pytest.raises(ConfigError, match=r"forward_demonstrator.direction must be self-play's"):
        training_setup(compose_plain("train", ["forward_demonstrator.direction=forward"]))
