# The shipped model's size: a small net keeps each node's evaluation cheap, and planning time is
# the metric (benchmarks/bench_net.py measures both sizes).
channels: 16
blocks: 2
hidden: 64
