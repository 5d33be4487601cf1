# NetConfig's defaults (learning/net.py): the shipped model's size, 16 channels, 2 residual blocks,
# a 64-wide head. `net=wide` is the wider net measured beside it (benchmarks/bench_net.py).
