"""Parameter count and CPU inference time of the policy/value net per batch size.

    .venv/bin/python benchmarks/bench_net.py [--threads 2] [--repeats 20] [--net wide]
    .venv/bin/python benchmarks/bench_net.py --replay-bytes   # replay row size, both layouts
    .venv/bin/python benchmarks/bench_net.py --shipped --threads 1   # the shipped TorchScript

Times the model alone (features pre-rendered) and the whole NetworkEvaluator (render + model), in
eval mode under torch.inference_mode, median of --repeats runs after two warm-up runs.
"""

from __future__ import annotations

import tempfile

import harness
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
    """Median ms of repeats calls after two warm-up calls."""
    return 1e3 * float(np.median(harness.time_calls(fn, repeats, warmup=2)))


def bench_net(args) -> None:
    torch.manual_seed(0)
    if args.net == "wide":  # conf/net/wide.yaml on a 64 x 64 crop at 0.5 m
        fcfg = FeatureConfig(grid_size=64, resolution_m=0.5)
        ncfg = NetConfig(channels=32, blocks=4, hidden=128)
    else:  # the defaults: the shipped model's size and input
        fcfg = FeatureConfig()
        ncfg = NetConfig()
    print(f"net={args.net}: features {fcfg.grid_size}x{fcfg.grid_size} at {fcfg.resolution_m} m")
    model = PolicyValueNet(fcfg.num_channels, 14, ncfg).eval()
    print(f"torch {torch.__version__}, threads {torch.get_num_threads()}, features {fcfg}")
    print(f"net {ncfg}: {parameter_count(model):,} parameters")
    scenario = generate("perpendicular", "complex", "train", 0)
    renderer = FeatureRenderer(fcfg)
    evaluator = NetworkEvaluator(model, fcfg)
    rng = np.random.default_rng(0)
    head = ("batch", "model ms", "ms/node", "render ms", "evaluator ms", "ms/node")
    print(" ".join(f"{h:>{w}}" for h, w in zip(head, (5, 9, 8, 9, 12, 8), strict=True)))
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


def packed_planes_table(samples, renderer: FeatureRenderer):
    """The other replay layout: the binary feature planes bit-packed per row, plus the numeric
    planes' 8 scalars and the labels (what a learner would need without re-rendering)."""
    import pyarrow as pa

    from parkzero.learning.replay import COMPRESSION  # noqa: F401  (same codec for both)

    x = renderer.render(samples.node_batch())
    names = renderer.channel_names
    binary = [
        i for i, n in enumerate(names) if n.startswith(("obstacle_", "out_of_", "footprint_"))
    ]
    scalar = [i for i in range(len(names)) if i not in binary]
    packed = np.packbits(x[:, binary].astype(bool).reshape(len(samples), -1), axis=1)
    width = packed.shape[1]
    a = samples.num_actions

    def fixed(v, dtype):
        v = np.ascontiguousarray(v)
        return pa.FixedSizeListArray.from_arrays(pa.array(v.reshape(-1), type=dtype), v.shape[1])

    return (
        pa.table(
            {
                "planes": pa.FixedSizeBinaryArray.from_buffers(
                    pa.binary(width), len(samples), [None, pa.py_buffer(packed.tobytes())]
                ),
                "scalars": fixed(x[:, scalar, 0, 0].astype(np.float32), pa.float32()),
                "visit_counts": fixed(samples.visit_counts, pa.int32()),
                "policy": fixed(samples.policy, pa.float32()),
                "value": pa.array(samples.value),
                "weights_version": pa.array(samples.weights_version),
            }
        ),
        width,
        a,
    )


def bench_replay_bytes(args) -> None:
    """Bytes per row of the replay store: compact state + scenario vs bit-packed feature planes.

    Rows are real tree nodes (every good / bad node with a policy target of 12 training-mode
    searches, not just the FPS picks, to get a shard of realistic size). Reported per layout: the
    whole shard / rows, and the marginal bytes of a row (shard of all rows minus shard of half,
    which cancels the fixed footer / scenario cost).
    """
    import os

    import pyarrow.parquet as pq

    from parkzero.collision import CollisionWorld
    from parkzero.learning.replay import COMPRESSION, ReplayReader, ReplayWriter
    from parkzero.learning.samples import SampleSet, samples_of_nodes, split_nodes
    from parkzero.planning.mcts import (
        MCTSConfig,
        Search,
        SearchMode,
        UniformEvaluator,
        run_lockstep,
    )

    cfg = MCTSConfig(mode=SearchMode.TRAINING, max_expansions=600, num_paths=32, time_limit_s=120)
    searches = []
    for i, kind in enumerate(("parallel", "perpendicular", "diagonal") * 4):
        sc = generate(kind, ("normal", "complex")[i % 2], "train", 100 + i)
        searches.append(Search(sc, CollisionWorld(sc), cfg, np.random.default_rng(i)))
    run_lockstep(searches, UniformEvaluator(cfg.actions.num_actions))
    sets = []
    for s in searches:
        split = split_nodes(s)
        sets.append(samples_of_nodes(s, split.good, split.bad, 1.0))
    samples = SampleSet.concat([s for s in sets if len(s)])
    n = len(samples)
    half = samples.subset(slice(0, n // 2))
    print(
        f"{n} rows (all labelled nodes of {len(searches)} searches), "
        f"{len(samples.scenarios)} scenarios, compression {COMPRESSION}"
    )
    with tempfile.TemporaryDirectory() as root:
        sizes = []
        for part in (samples, half):
            path = ReplayWriter(root, "bench").write_shard(part)
            sizes.append(os.path.getsize(path))
        assert len(ReplayReader(root).read_window(10**9)) >= n
        marginal = (sizes[0] - sizes[1]) / (n - n // 2)
        print(
            f"compact state + scenarios: {sizes[0]} B/shard = {sizes[0] / n:.1f} B/row, "
            f"marginal {marginal:.1f} B/row"
        )
        for grid in (64, 32):
            renderer = FeatureRenderer(FeatureConfig(grid_size=grid))
            sizes = []
            for k, part in enumerate((samples, half)):
                table, width, _ = packed_planes_table(part, renderer)
                other = os.path.join(root, f"packed-{grid}-{k}.parquet")
                pq.write_table(table, other, compression=COMPRESSION)
                sizes.append(os.path.getsize(other))
            marginal = (sizes[0] - sizes[1]) / (n - n // 2)
            print(
                f"bit-packed planes, grid {grid} ({width} B/row before compression): "
                f"{sizes[0]} B/shard = {sizes[0] / n:.1f} B/row, marginal {marginal:.1f} B/row"
            )


def bench_shipped(args) -> None:
    """The shipped TorchScript model as the planners load it (frozen) against the raw script,
    batch 1, the size one MCTS iteration evaluates."""
    from parkzero.composition.evaluator import DEFAULT_MODEL
    from parkzero.learning.checkpoint import load_evaluator

    shipped = load_evaluator(DEFAULT_MODEL)
    frozen, features = shipped.model, shipped.feature_config
    raw = torch.jit.load(str(DEFAULT_MODEL)).eval()
    x = torch.zeros((1, features.num_channels, features.grid_size, features.grid_size))
    for name, model in (("raw TorchScript", raw), ("frozen (load_evaluator)", frozen)):

        def call(model=model):
            with torch.inference_mode():
                model(x)

        for _ in range(50):  # the profiling executor settles on its first calls
            call()
        print(f"{name:>24}: {_median_ms(call, args.repeats):.3f} ms at batch 1")


def main() -> None:
    parser = harness.parser(__doc__)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--replay-bytes", action="store_true")
    parser.add_argument("--net", choices=["default", "wide"], default="default")
    parser.add_argument("--shipped", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    if args.replay_bytes:
        bench_replay_bytes(args)
    elif args.shipped:
        bench_shipped(args)
    else:
        bench_net(args)


if __name__ == "__main__":
    main()
