"""Per-leaf cost of the policy/value net: render, torch forward and the compiled core's forward.

    .venv/bin/python benchmarks/bench_net.py [--threads 1] [--repeats 20] [--net wide]
    .venv/bin/python benchmarks/bench_net.py --candidates --threads 1   # cheaper nets beside it
    .venv/bin/python benchmarks/bench_net.py --shipped --threads 1   # the shipped model
    .venv/bin/python benchmarks/bench_net.py --replay-bytes   # replay row size, both layouts

Per leaf (a batch's time / its size), median of --repeats runs after two warm-up runs, at batch
1, 8 (planning's leaf batch) and 32 (self-play's lockstep leaves): rendering the features
(parkzero._core.render_features), the model in torch (frozen TorchScript under inference_mode, as
planners ran it before the core did; the learner's training model) and in the core
(parkzero._core.PolicyValueNetwork, learning/export.py: what NetworkEvaluator runs), and the whole
NetworkEvaluator.evaluate (render + core forward).
"""

from __future__ import annotations

import json
import tempfile

import harness
import numpy as np
import torch

from parkzero.learning.export import export_model
from parkzero.learning.features import FeatureConfig, FeatureRenderer
from parkzero.learning.net import NetConfig, NetworkEvaluator, PolicyValueNet, parameter_count
from parkzero.planning.mcts.evaluators import NodeBatch
from parkzero.scenario.generator import generate

BATCHES = (1, 8, 32)
NUM_ACTIONS = 14  # the shipped action set's

# (name, features, net): the shipped net (NetConfig's defaults: a stride-4 stem, one downsampling
# block) and the others measured beside it over the same 32 m crop: the stride-2 stem the earlier
# model had (stem2), coarser cells, fewer channels, fewer blocks. Written out in full, so a change
# of the defaults does not change what a name measures.
_STEM2 = {"stem_stride": 2, "downsample": 2}
_STEM4 = {"stem_stride": 4, "downsample": 1}
CANDIDATES = (
    ("shipped", FeatureConfig(), NetConfig()),
    ("stem2", FeatureConfig(), NetConfig(**_STEM2)),
    ("c8", FeatureConfig(), NetConfig(channels=8, **_STEM2)),
    ("b1", FeatureConfig(), NetConfig(blocks=1, stem_stride=2, downsample=1)),
    ("c8-stem4", FeatureConfig(), NetConfig(channels=8, **_STEM4)),
    (
        "g24",
        FeatureConfig(grid_size=24, resolution_m=4 / 3),
        NetConfig(stem_stride=2, downsample=1),
    ),
    ("g16", FeatureConfig(grid_size=16, resolution_m=2.0), NetConfig(stem_stride=2, downsample=1)),
    (
        "g16-stem1",
        FeatureConfig(grid_size=16, resolution_m=2.0),
        NetConfig(stem_stride=1, downsample=2),
    ),
    (
        "g16-c8",
        FeatureConfig(grid_size=16, resolution_m=2.0),
        NetConfig(channels=8, stem_stride=2, downsample=1),
    ),
)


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


def _median_us(fn, repeats: int) -> float:
    """Median µs of repeats calls after two warm-up calls."""
    return 1e6 * float(np.median(harness.time_calls(fn, repeats, warmup=2)))


def multiply_adds(model: PolicyValueNet, shape: tuple[int, int, int]) -> int:
    """Multiply-adds of one leaf's forward pass: the capacity a net spends per evaluation."""
    total = 0

    def count(module, inputs, output) -> None:
        nonlocal total
        if isinstance(module, torch.nn.Conv2d):
            k = module.kernel_size[0] * module.kernel_size[1]
            total += output.numel() * module.in_channels * k
        elif isinstance(module, torch.nn.Linear):
            total += module.in_features * module.out_features

    hooks = [m.register_forward_hook(count) for m in model.modules()]
    with torch.inference_mode():
        model(torch.zeros((1, *shape)))
    for h in hooks:
        h.remove()
    return total


def leaf_costs(model: PolicyValueNet, fcfg: FeatureConfig, repeats: int) -> list[tuple]:
    """(batch, render, torch, core, evaluator) µs per leaf at each of BATCHES."""
    with torch.inference_mode():  # freezing folds batch norm and inlines the weights
        frozen = torch.jit.freeze(torch.jit.script(model.eval()))
    network = export_model(model)
    renderer = FeatureRenderer(fcfg)
    evaluator = NetworkEvaluator(model, fcfg)
    scenario = generate("perpendicular", "complex", "train", 0)
    rng = np.random.default_rng(0)
    rows = []
    for b in BATCHES:
        batch = _random_batch(scenario, b, rng)
        x = renderer.render(batch)
        xt = torch.from_numpy(x)

        def run_torch(xt=xt):
            with torch.inference_mode():
                frozen(xt)

        for _ in range(20):  # the profiling executor settles on its first calls
            run_torch()
        times = [
            _median_us(lambda batch=batch: renderer.render(batch), repeats),
            _median_us(run_torch, repeats),
            _median_us(lambda x=x: network.forward(x), repeats),
            _median_us(lambda batch=batch: evaluator.evaluate(batch), repeats),
        ]
        rows.append((b, *(t / b for t in times)))
    return rows


_HEAD = ("batch", "render", "torch", "core", "evaluator")


def _print_costs(rows: list[tuple], indent: str = "") -> None:
    print(indent + " ".join(f"{h:>9}" for h in _HEAD) + "   (µs per leaf)")
    for b, *t in rows:
        print(indent + f"{b:>9} " + " ".join(f"{v:>9.1f}" for v in t))


def _describe(fcfg: FeatureConfig, ncfg: NetConfig, model: PolicyValueNet) -> str:
    macs = multiply_adds(model, (fcfg.num_channels, fcfg.grid_size, fcfg.grid_size))
    return (
        f"{fcfg.grid_size}x{fcfg.grid_size} at {fcfg.resolution_m:.3g} m, channels "
        f"{ncfg.channels}, stem stride {ncfg.stem_stride}, blocks {ncfg.blocks} "
        f"(downsample {ncfg.downsample}), pool {ncfg.pool_size}, hidden {ncfg.hidden}: "
        f"{parameter_count(model):,} parameters, {macs / 1e3:,.0f} k multiply-adds per leaf"
    )


def bench_net(args) -> None:
    torch.manual_seed(0)
    if args.net == "wide":  # conf/net/wide.yaml on a 64 x 64 crop at 0.5 m
        fcfg = FeatureConfig(grid_size=64, resolution_m=0.5)
        ncfg = NetConfig(channels=32, blocks=4, hidden=128)
    else:  # the defaults: the shipped model's size and input
        fcfg = FeatureConfig()
        ncfg = NetConfig()
    model = PolicyValueNet(fcfg.num_channels, NUM_ACTIONS, ncfg).eval()
    print(f"torch {torch.__version__}, threads {torch.get_num_threads()}")
    print(f"net={args.net}: {_describe(fcfg, ncfg, model)}")
    _print_costs(leaf_costs(model, fcfg, args.repeats))


def bench_candidates(args) -> None:
    """The shipped net and the cheaper CANDIDATES, untrained (the cost does not depend on the
    weights' values)."""
    print(f"torch {torch.__version__}, threads {torch.get_num_threads()}")
    for name, fcfg, ncfg in CANDIDATES:
        torch.manual_seed(0)
        model = PolicyValueNet(fcfg.num_channels, NUM_ACTIONS, ncfg).eval()
        print(f"{name}: {_describe(fcfg, ncfg, model)}")
        _print_costs(leaf_costs(model, fcfg, args.repeats), indent="    ")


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
    """The shipped model (parkzero-default.pt) as the planners load it (load_evaluator)."""
    from parkzero.composition.evaluator import DEFAULT_MODEL
    from parkzero.learning.checkpoint import load_evaluator, model_from_config

    shipped = load_evaluator(DEFAULT_MODEL)
    extra = {"parkzero.json": ""}
    script = torch.jit.load(str(DEFAULT_MODEL), _extra_files=extra)
    model, features = model_from_config(json.loads(extra["parkzero.json"]))
    model.load_state_dict(script.state_dict())
    print(f"torch {torch.__version__}, threads {torch.get_num_threads()}")
    print(f"shipped: {_describe(features, model.cfg, model)}")
    _print_costs(leaf_costs(model, shipped.feature_config, args.repeats))


def main() -> None:
    parser = harness.parser(__doc__)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--replay-bytes", action="store_true")
    parser.add_argument("--net", choices=["default", "wide"], default="default")
    parser.add_argument("--shipped", action="store_true")
    parser.add_argument("--candidates", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    if args.replay_bytes:
        bench_replay_bytes(args)
    elif args.shipped:
        bench_shipped(args)
    elif args.candidates:
        bench_candidates(args)
    else:
        bench_net(args)


if __name__ == "__main__":
    main()
