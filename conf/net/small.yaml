channels: 16
blocks: 2
hidden: 64
