# A wider net than the shipped one (NetConfig's defaults): 32 channels, 4 residual blocks, a
# 128-wide head, measured beside it by benchmarks/bench_net.py --net wide (its input: 64 x 64
# cells at 0.5 m, the same 32 m crop, features.grid_size=64 features.resolution_m=0.5).
channels: 32
blocks: 4
hidden: 128
