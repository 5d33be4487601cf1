"""Every YAML under conf/ composes, and builds into validated dataclasses."""

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from parkzero.cli.config import ConfigError, build, conf_dir
from parkzero.cli.factory import collision_config, generator_config, planner_config, shared
from parkzero.planning.mcts import MCTSConfig

CONF = conf_dir()


def _compose(name, overrides=()):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name=name, overrides=list(overrides))


def test_conf_dir_is_the_repository_tree():
    assert (CONF / "plan.yaml").exists() and Path(__file__).resolve().parents[2] / "conf" == CONF


@pytest.mark.parametrize("planner", ["hybrid_astar", "mcts"])
def test_plan_config_builds_each_planner(planner):
    cfg = _compose("plan", [f"planner={planner}"])
    built = planner_config(cfg.planner.name, cfg.planner, cfg, "planner")
    assert built.actions == shared(cfg)["actions"]
    collision_config(cfg), generator_config(cfg)


def test_bench_and_generate_compose():
    cfg = _compose("bench", ["planners=[hybrid_astar,mcts]"])
    planner_config("hybrid_astar", cfg.hybrid_astar, cfg, "hybrid_astar")
    planner_config("mcts", cfg.mcts, cfg, "mcts")
    assert _compose("generate").n == 10


@pytest.mark.parametrize(
    "overrides", [[], ["train=smoke"], ["net=small"], ["train=smoke", "net=small"]]
)
def test_train_configs_build(overrides):
    from parkzero.cli.train import _setup

    cfg = _compose("train", overrides)
    setup = _setup(cfg, {})
    assert setup.ctx.selfplay_mcts.mode.value == "training"
    assert setup.ctx.eval_mcts.mode.value == "planning"
    assert setup.train.eval.num_scenarios >= 1


def test_every_yaml_file_is_used_by_some_composition():
    files = {p.relative_to(CONF).with_suffix("").as_posix() for p in CONF.rglob("*.yaml")}
    mains = {"plan", "bench", "generate", "train"}
    groups = {f for f in files if "/" in f}
    for group_option in groups:
        group, option = group_option.split("/")
        main = "plan" if group == "planner" else "train"
        override = f"{group}={option}" if group != "planner" else f"planner={option}"
        _compose(main, [override])
    assert mains <= files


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
    cfg = _compose("plan", ["planner=mcts", override])
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        planner_config("mcts", cfg.planner, cfg, "planner")


def test_unknown_key_is_refused():
    with pytest.raises(ConfigError, match=r"mcts.c_pcut is not a setting"):
        build(MCTSConfig, {"c_pcut": 1.0}, "mcts")
