#!/usr/bin/env bash
# Every measured figure in the README (the headline comparison first). About 35 minutes on 2 cores,
# plus 12 with WITH_TEST_SPLIT=1 (the test-split table).
#   [WITH_TEST_SPLIT=1] bash scripts/reproduce_results.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-bench-out}
bin=.venv/bin
mkdir -p "$out"

# Hybrid A* vs untrained MCTS vs trained MCTS (the shipped model), 210 val scenarios (issues 4, 7)
$bin/parkzero-bench planners=[hybrid_astar,mcts] split=val n=210 levels=[normal,complex] workers=2 \
  checkpoint=none figures=3 out="$out/untrained"
$bin/parkzero-bench planners=[hybrid_astar,mcts] split=val n=210 levels=[normal,complex] workers=2 \
  checkpoint=default figures=3 out="$out/trained"

# Collision: poses checked per second, fcl alone vs staged (issue 2)
$bin/python scripts/bench_collision.py --n 100000 --repeats 3 | tee "$out/collision.md"

# Network: parameters and CPU inference time per batch size; replay bytes per row (issue 5)
$bin/python scripts/bench_net.py --threads 1 | tee "$out/net.md"
$bin/python scripts/bench_net.py --threads 1 --net small | tee "$out/net-small.md"
$bin/python scripts/bench_net.py --threads 1 --shipped --repeats 500 | tee "$out/net-shipped.md"
$bin/python scripts/bench_net.py --replay-bytes | tee "$out/replay-bytes.md"

# Hybrid A* at three discretisations, 60 val scenarios per level (issue 3)
for level in normal complex; do
  $bin/parkzero-bench planners=[hybrid_astar] split=val n=60 "levels=[$level]" workers=2 \
    "discretisations=[[0.1,0.01],[0.3,0.05],[0.5,0.1]]" figures=2 out="$out/hybrid-$level"
done
$bin/parkzero-bench planners=[hybrid_astar] split=val n=30 levels=[extreme] workers=2 figures=2 \
  out="$out/hybrid-extreme"
# ... and searching forward (start -> goal) instead of from the parking spot out
$bin/parkzero-bench planners=[hybrid_astar] split=val n=60 levels=[normal,complex] workers=2 \
  hybrid_astar.direction=forward figures=0 out="$out/hybrid-forward"

# Per-node speed: Hybrid A* expansions/s and MCTS iterations/s by layout and level, the numpy
# collision prefilter against the compiled one on the same scenarios, and a per-phase profile of
# one Hybrid A* expansion (issue 15 item 5; about 10 minutes). Add --checkpoint PATH for MCTS
# with a model (one trained with the current action set).
$bin/python scripts/bench_nodes.py --n 6 --time-limit-s 5 --out "$out/nodes" | tee "$out/nodes.md"

# Scene raster and Reeds-Shepp sampling kernels
$bin/python scripts/bench_kernels.py | tee "$out/kernels.md"

# Where a trained MCTS iteration spends its time
$bin/python scripts/profile_mcts.py | tee "$out/profile-mcts.md"
$bin/python scripts/profile_mcts.py --iterations 1 | tee "$out/profile-mcts-first.md"
# ... and how much of each planner's time is in the code both share (11 min, one process)
$bin/python scripts/profile_shared.py | tee "$out/profile-shared.md"

# The test-split comparisons that chose the MCTS defaults (README table; 2.5 min each):
# children tested per iteration, words per shot
if [[ "${WITH_TEST_SPLIT:-0}" == 1 ]]; then
  for k in 0 3 6 14; do
    $bin/parkzero-bench planners=[hybrid_astar,mcts] split=test n=150 levels=[normal,complex] \
      workers=2 figures=0 mcts.connect_children=$k out="$out/test-children-$k"
  done
  $bin/parkzero-bench planners=[hybrid_astar,mcts] split=test n=150 levels=[normal,complex] \
    workers=2 figures=0 mcts.max_connect_words=6 out="$out/test-words-6"
fi

# Self-play and learner throughput with 1 and 2 workers (issue 6)
$bin/python scripts/bench_selfplay.py --tasks 6 --episodes-per-task 4 | tee "$out/selfplay.jsonl"
