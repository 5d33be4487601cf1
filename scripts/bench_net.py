"""Parameter count and CPU inference time of the policy/value net per batch size.

    PYTHONPATH=src python scripts/bench_net.py [--threads 2] [--repeats 20]
    PYTHONPATH=src python scripts/bench_net.py --replay-bytes   # replay row size, both layouts

Times the model alone (features pre-rendered) and the whole NetworkEvaluator (render + model), in
eval mode under torch.inference_mode, median of --repeats runs after two warm-up runs.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

import numpy as np
import torch

from parkzero.learning.features import FeatureConfig, FeatureRenderer
from parkzero.learning.net import NetConfig, NetworkEvaluator, PolicyValueNet, parameter_count
from parkzero.planning.mcts.evaluators import NodeBatch
from parkzero.scenario.generator import generate


def _random_batch(scenario, b: int, rng: np.random.Generator) -> NodeBatch:
    bnd = scenario.bounds
    pose = np.stack(
        [
            rng.uniform(bnd.x_min_m, bnd.x_max_m, b),
            rng.uniform(bnd.y_min_m, bnd.y_max_m, b),
            rng.uniform(-np.pi, np.pi, b),
        ],
        axis=1,
    )
    parent = pose + rng.normal(0, 0.5, pose.shape)
    target = np.broadcast_to(scenario.goal.as_array(), (b, 3)).copy()
    gear = rng.choice([-1.0, 1.0], b)
    steer = rng.uniform(-0.75, 0.75, b)
    return NodeBatch(
        (scenario,), np.zeros(b, dtype=np.int64), pose, parent, target, gear, steer, gear, steer
    )


def _median_ms(fn, repeats: int) -> float:
    for _ in range(2):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def bench_net(args) -> None:
    torch.manual_seed(0)
    fcfg = FeatureConfig()
    ncfg = NetConfig()
    model = PolicyValueNet(fcfg.num_channels, 14, ncfg).eval()
    print(f"torch {torch.__version__}, threads {torch.get_num_threads()}, features {fcfg}")
    print(f"net {ncfg}: {parameter_count(model):,} parameters")
    scenario = generate("perpendicular", "complex", "train", 0)
    renderer = FeatureRenderer(fcfg)
    evaluator = NetworkEvaluator(model, fcfg)
    rng = np.random.default_rng(0)
    print(
        f"{'batch':>5} {'model ms':>9} {'ms/node':>8} {'render ms':>9} {'evaluator ms':>12} {'ms/node':>8}"
    )
    for b in (1, 8, 32, 128):
        batch = _random_batch(scenario, b, rng)
        x = torch.from_numpy(renderer.render(batch))

        def model_only(x=x):
            with torch.inference_mode():
                model(x)

        t_model = _median_ms(model_only, args.repeats)
        t_render = _median_ms(lambda batch=batch: renderer.render(batch), args.repeats)
        t_eval = _median_ms(lambda batch=batch: evaluator.evaluate(batch), args.repeats)
        print(
            f"{b:>5} {t_model:>9.2f} {t_model / b:>8.3f} {t_render:>9.2f} {t_eval:>12.2f} "
            f"{t_eval / b:>8.3f}"
        )


def bench_replay_bytes(args) -> None:
    """Bytes per row of the replay store: compact state + scenario vs bit-packed feature planes."""
    import os

    from parkzero.collision import CollisionWorld
    from parkzero.learning.replay import ReplayReader, ReplayWriter, packed_planes_bytes_per_row
    from parkzero.learning.samples import SampleConfig, episode_samples
    from parkzero.planning.mcts import (
        MCTSConfig,
        Search,
        SearchMode,
        UniformEvaluator,
        run_lockstep,
    )

    cfg = MCTSConfig(mode=SearchMode.TRAINING, max_expansions=300, num_paths=20, time_limit_s=60)
    searches = []
    for i, kind in enumerate(("perpendicular", "diagonal", "parallel") * 2):
        sc = generate(kind, "normal", "train", i)
        searches.append(Search(sc, CollisionWorld(sc), cfg, np.random.default_rng(i)))
    run_lockstep(searches, UniformEvaluator(cfg.actions.num_actions))
    rng = np.random.default_rng(0)
    sets = [episode_samples(s, SampleConfig(max_per_class=64), rng) for s in searches]
    from parkzero.learning.samples import SampleSet

    samples = SampleSet.concat([s for s in sets if len(s)])
    print(f"{len(samples)} samples from {len(searches)} episodes")
    with tempfile.TemporaryDirectory() as root:
        path = ReplayWriter(root, "bench").write_shard(samples)
        size = os.path.getsize(path)
        print(
            f"compact state + scenarios in the footer: {size} B, {size / len(samples):.1f} B/row "
            f"(scenario JSON {sum(len(s) for s in samples.scenario_json())} B in all)"
        )
        assert len(ReplayReader(root).read_window(10**9)) == len(samples)
        packed = packed_planes_bytes_per_row(samples, FeatureRenderer(FeatureConfig()), root)
        print(f"bit-packed planes (9 binary planes + 8 scalars + labels): {packed:.1f} B/row")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--replay-bytes", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    if args.replay_bytes:
        bench_replay_bytes(args)
    else:
        bench_net(args)


if __name__ == "__main__":
    main()
