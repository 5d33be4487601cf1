channels: 32
blocks: 4
hidden: 128
