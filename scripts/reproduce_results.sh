#!/usr/bin/env bash
# Every measured figure in the README's Results (the headline comparison first). About 155 minutes
# on 2 cores.
#   bash scripts/reproduce_results.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-bench-out}
bin=.venv/bin
mkdir -p "$out"

# Every planner by layout and level, the shipped model and untrained MCTS on the same 324 val
# scenarios (18 per layout x kind x level; issues 15 and 16), then the tables from their rows
for ckpt in default none; do
  $bin/parkzero-bench planners=[hybrid_astar,hybrid_astar_tuned,mcts] layouts=[aisle,lot] \
    levels=[normal,complex,extreme] split=val n=324 workers=2 figures=0 checkpoint=$ckpt \
    out="$out/layouts-$ckpt"
done
$bin/python scripts/bench_tables.py "$out/layouts-default/results.json" \
  "$out/layouts-none/results.json" | tee "$out/tables.md"

# The shortcut at wider radii (issue 22): lot, 162 val scenarios, the tightest radius alone
# against the shipped passes at 2, 1.5 and 1 times it, MCTS's iterations paired per scene
for scales in "[1.0]" "[2.0,1.5,1.0]"; do
  $bin/parkzero-bench planners=[hybrid_astar,hybrid_astar_tuned,mcts] layouts=[lot] \
    levels=[normal,complex,extreme] split=val n=162 workers=2 figures=0 \
    "mcts.shortcut_radius_scales=$scales" out="$out/shortcut-radii-${scales//[^0-9]/}"
done
$bin/python scripts/bench_tables.py "$out/shortcut-radii-201510/results.json" \
  --against "$out/shortcut-radii-10/results.json" | tee "$out/shortcut-radii.md"

# Eq. (5)'s route weight in plans (issue 22): lot, 162 val scenarios, weights 1, 1.5 and 2 (the
# shipped one), each paired per scene with 1
for w in 1.0 1.5 2.0; do
  $bin/parkzero-bench planners=[hybrid_astar,hybrid_astar_tuned,mcts] layouts=[lot] \
    levels=[normal,complex,extreme] split=val n=162 workers=2 figures=0 \
    mcts.cost_to_go_weight=$w out="$out/route-weight-$w"
done
for w in 1.5 2.0; do
  $bin/python scripts/bench_tables.py "$out/route-weight-$w/results.json" \
    --against "$out/route-weight-1.0/results.json" | tee "$out/route-weight-$w.md"
done

# Branch and bound once a path is found, off and on (issue 22): lot, 162 val scenarios
for prune in false true; do
  $bin/parkzero-bench planners=[hybrid_astar,hybrid_astar_tuned,mcts] layouts=[lot] \
    levels=[normal,complex,extreme] split=val n=162 workers=2 figures=0 \
    mcts.prune_dominated=$prune out="$out/prune-$prune"
done

# The found path's shortcut, off and on (issue 22, item 2): lot, 162 val scenarios
for tries in 0 100; do
  $bin/parkzero-bench planners=[hybrid_astar,hybrid_astar_tuned,mcts] layouts=[lot] \
    levels=[normal,complex,extreme] split=val n=162 workers=2 figures=0 \
    mcts.shortcut_tries=$tries out="$out/shortcut-$tries"
done

# Leaves per network call with the plan's loop in the core: lot, 162 val scenarios, the shipped
# one leaf against batches of 8, 4 and 2 under virtual loss
for lb in 8 1 2 4; do
  $bin/parkzero-bench planners=[hybrid_astar,hybrid_astar_tuned,mcts] layouts=[lot] \
    levels=[normal,complex,extreme] split=val n=162 workers=2 figures=0 mcts.leaf_batch=$lb \
    out="$out/leaf-batch-$lb"
done

# Where a planning iteration's time goes, one leaf and eight per network call
for lb in 1 8; do
  $bin/python benchmarks/profile_mcts.py --n 12 --iterations 60 layouts=[lot] \
    levels=[complex,extreme] mcts.leaf_batch=$lb | tee "$out/profile-leaf-batch-$lb.txt"
done

# The distance field (numpy against compiled) and the grid heuristic, by layout and level
$bin/python benchmarks/bench_kernels.py --scenes 5 --repeats 2000 --field-scenes 10 | tee "$out/kernels.md"

# The Fig. 6-style plans of lot scenes, one per planner
$bin/parkzero-bench planners=[hybrid_astar,hybrid_astar_tuned,mcts] layouts=[lot] \
  levels=[complex] split=val n=3 workers=1 figures=3 out="$out/lot-figures"

# Per-node speed old -> new: Hybrid A* expansions/s and MCTS iterations/s (uniform evaluator and
# shipped model) by layout and level, 31dc5aa (the commit before the compiled core, built in a
# temporary worktree) against this tree on the same scenarios, and self-play throughput at
# train=smoke (issue 21; about 30 minutes on 2 cores)
$bin/python benchmarks/bench_nodes.py --baseline 31dc5aa --n 6 --time-limit-s 5 --selfplay \
  --out "$out/nodes" | tee "$out/nodes.md"

# Collision: poses checked per second, fcl alone vs staged (issue 2)
$bin/python benchmarks/bench_collision.py --n 100000 --repeats 3 | tee "$out/collision.md"

# Network: parameters and CPU inference time per batch size; replay bytes per row (issue 5)
$bin/python benchmarks/bench_net.py --threads 1 | tee "$out/net.md"
$bin/python benchmarks/bench_net.py --threads 1 --net wide | tee "$out/net-wide.md"
$bin/python benchmarks/bench_net.py --threads 1 --shipped --repeats 500 | tee "$out/net-shipped.md"
$bin/python benchmarks/bench_net.py --replay-bytes | tee "$out/replay-bytes.md"

# Self-play and learner throughput with 1 and 2 workers (issue 6)
$bin/python benchmarks/bench_selfplay.py --tasks 6 --episodes-per-task 4 | tee "$out/selfplay.jsonl"
