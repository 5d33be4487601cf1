# A cheaper net than the shipped one (NetConfig's defaults) on the same input, 32 x 32 cells at
# 1 m: a stride-4 stem and one downsampling block (32 -> 8 -> 4 cells), 352 k multiply-adds a leaf
# instead of 1,115 k, the same 16 channels and 64-wide head. Its leaf (render + the compiled
# core's forward) costs about 60 us at planning's batch of 8 against the shipped net's 110 us
# (benchmarks/bench_net.py --candidates, `stem4`). Needs a model trained with it (net=stem4).
stem_stride: 4
downsample: 1
