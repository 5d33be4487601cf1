# The net of the model shipped before the stride-4 stem (NetConfig's defaults now): a stride-2 stem
# and two downsampling blocks (32 -> 16 -> 8 -> 4 cells), 1,115 k multiply-adds a leaf, about
# 110 us with its render at planning's batch of 8 (benchmarks/bench_net.py --candidates, `stem2`).
stem_stride: 2
downsample: 2
