"""Pinned bytes: the JSON of fixed scenarios of both layouts, so that a change to the generator's
decisions (a draw added, reordered or computed differently) fails here, whatever it was meant to
do. A deliberate change of the data set updates these hashes and says so."""

from __future__ import annotations

import hashlib

import pytest
from scenario_helpers import SMALL

from parkzero.scenario import dumps
from parkzero.scenario.generator import GeneratorConfig, generate

# sha256 of dumps(generate(kind, level, split, index, SMALL, layout=layout)), written at commit
# 31dc5aa. The aisle rows are, but for the "layout" key meta has since gained, the bytes of the
# code before layouts existed (commit 8d9a201).
PINNED = {
    ("aisle", "parallel", "normal", "val", 1): "c9f87092fa7b6d76bef4541bd07bde0a8f8d6d51fbe01c92db84568fc1dda87c",
    ("aisle", "parallel", "complex", "train", 5): "25886c1e322187634939436db81719e4035370659b7bb274081a87486984b597",
    ("aisle", "parallel", "extreme", "val", 1): "d77a09674d6ca910281ecf5d99c9cd9cd25bcf9c222e55690181013514d2c17a",
    ("aisle", "perpendicular", "normal", "train", 5): "fcdcd73eb75d3032a2a1354a238dd987f21e07c3ebeb34ee95e6cfcd326d5748",
    ("aisle", "perpendicular", "complex", "val", 1): "756087d71e24d8bb1ce1f537301efeae8f134f85974543c146b08f5256e146d1",
    ("aisle", "perpendicular", "extreme", "train", 5): "bc5eb554de582c5f3e9dca07466e69dbf79913aaa129c708c5de4ba01742e7b5",
    ("aisle", "diagonal", "normal", "val", 1): "6e8f9bd3358f6b8e203e73915adeec5e8934bc0969fc1a57825712e288adc9dd",
    ("aisle", "diagonal", "complex", "train", 5): "2fbb72ec7ce6976e4b8c9df4f045b8f5c96f5927add904629b8d416ec7661d87",
    ("aisle", "diagonal", "extreme", "val", 1): "b3dccf2c9e08cff83dcfc74e88a3be1c48559611b21e2c4eb548f16f706d3888",
    ("lot", "parallel", "normal", "train", 0): "8f486ef1d2ec37aaee5a00c64ccbcf6e89215f1d7593e5f0e16f21727a7bd1a2",
    ("lot", "parallel", "complex", "val", 2): "c137b1507f95bb2563a645ced8684dd430460b72926cd3195b275adf47a1894f",
    ("lot", "parallel", "extreme", "test", 1): "454768e7a6a65b0854cb688e322a34d38547832292ddc0bafca3e0fcff8b1311",
    ("lot", "perpendicular", "normal", "val", 0): "a32c439b78f0a3fbae9c9432cb0a9f1d94a8e9ae6d1b4383833edcd506a4e82d",
    ("lot", "perpendicular", "complex", "test", 2): "895ada4da54933a5d54868df6c0ed97cfb334d484d56ac4ad88756988781fddd",
    ("lot", "perpendicular", "extreme", "train", 13): "ad4260694731cd3f68073e0b92de63630ac048524ef8c256588807c31dbdff96",
    ("lot", "diagonal", "normal", "test", 1): "b0c106acd6534c0966bcf99f5390a215eb59bc4456d42b41dc365db696961cb1",
    ("lot", "diagonal", "complex", "train", 7): "bf170fc440bf7903d8931d945493cdc244e4cc2defc6b39123ff9c9d3d15f05f",
    ("lot", "diagonal", "extreme", "val", 2): "f65fae84557f44b51363c0d3f0ddf62e76c13ae6a88d06057de32b281bc9db71",
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(PINNED), ids=lambda c: "-".join(map(str, c)))
def test_scenario_bytes_are_pinned(case) -> None:
    layout, kind, level, split, index = case
    text = dumps(generate(kind, level, split, index, SMALL, layout=layout))
    assert hashlib.sha256(text.encode()).hexdigest() == PINNED[case]
    if layout == "aisle":  # the default layout
        assert dumps(generate(kind, level, split, index, SMALL)) == text


# The default data set (seed 0, 1000 per cell) at the last index of a small split.
DEFAULT_PINNED = {
    "aisle": "e6e0874cab770769ec71f6512c4fce90bf71593e0a9290ac5c3a80ddfc357efe",
    "lot": "98b5c41db7961e496e49f47b9bc7f62bafa0c39401092a881d9c6775d4c6ba9a",
}


@pytest.mark.parametrize("layout", sorted(DEFAULT_PINNED))
def test_default_data_set_bytes_are_pinned(layout: str) -> None:
    text = dumps(generate("perpendicular", "extreme", "val", 149, GeneratorConfig(), layout=layout))
    assert hashlib.sha256(text.encode()).hexdigest() == DEFAULT_PINNED[layout]
