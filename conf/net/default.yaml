# NetConfig's defaults (learning/net.py): the shipped model's size, 16 channels, a stride-4 stem,
# 2 residual blocks (the first downsampling), a 64-wide head. `net=stem2` is the stride-2 stem of
# the model before it, `net=wide` the wider net measured beside both (benchmarks/bench_net.py).
