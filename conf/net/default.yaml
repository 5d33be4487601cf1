# NetConfig's defaults (learning/net.py): 32 channels, 4 residual blocks, a 128-wide head.
