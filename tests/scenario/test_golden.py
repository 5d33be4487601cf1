"""Pinned bytes: the JSON of fixed scenarios of both layouts, so that a change to the generator's
decisions (a draw added, reordered or computed differently) fails here, whatever it was meant to
do. A deliberate change of the data set updates these hashes and says so."""

from __future__ import annotations

import hashlib
import json

import pytest
from scenario_helpers import SMALL

from parkzero.scenario import dumps
from parkzero.scenario.generator import GeneratorConfig, describe, generate


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


# sha256 of the aisle layout's JSON written by the code before layouts existed (commit 8d9a201),
# with the "layout" key that meta has since gained taken out again: everything else is unchanged.
AISLE_BEFORE = {
    ("parallel", "normal", "val", 1): "5eecb984714bd6bf0435bf22417b9e850c7edcc4d1e5684b47ea82abf9e13768",
    ("parallel", "complex", "train", 5): "2733eb9b20862de60fffb01181dd3b44c9108ce130a76fb3c63658c799ca35e9",
    ("parallel", "extreme", "val", 1): "c7702bd9f94ee7e04c26e4abd179e4eec5af0e19d27846023e2fd13bf688e4b6",
    ("perpendicular", "normal", "train", 5): "b09c1ba3b77d4992ee74f9daac0ae9e99a1b68f049c60b87cd3b993bd4361d83",
    ("perpendicular", "complex", "val", 1): "379d7804702c105a7f09bf5f3e5a3361c0e52debbc66cccdeae429f4944847cd",
    ("perpendicular", "extreme", "train", 5): "1e3e58a85d8e3dddfff0689561c214685d883099ecbeb6250e3549c8962d7d98",
    ("diagonal", "normal", "val", 1): "c2540faa7f908235228a14b9e832246d0d4d1a5da65fd88aaf2d8271196302b1",
    ("diagonal", "complex", "train", 5): "6a158310ec07f270dba9ae6f3504dba303d0a198b8ccae51754bdb1e8c0c8a46",
    ("diagonal", "extreme", "val", 1): "65dd6812e41a19decd252023b655802eee8ba4b65cac604d9188fb0e26ecb0a2",
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(AISLE_BEFORE), ids=lambda c: "-".join(map(str, c)))
def test_aisle_layout_is_byte_identical_to_before(case) -> None:
    kind, level, split, index = case
    text = dumps(generate(kind, level, split, index, SMALL))
    assert text == dumps(generate(kind, level, split, index, SMALL, layout="aisle"))
    doc = json.loads(text)
    assert list(doc["meta"])[-1] == "layout" and doc["meta"].pop("layout") == "aisle"
    assert _sha256(json.dumps(doc, indent=2) + "\n") == AISLE_BEFORE[case]
    assert describe(kind, level, split, index, SMALL)["layout"] == "aisle"


# sha256 of the lot layout's JSON (commit 31dc5aa, before the layouts became modules of their own).
LOT_BYTES = {
    ("parallel", "normal", "train", 0): "8f486ef1d2ec37aaee5a00c64ccbcf6e89215f1d7593e5f0e16f21727a7bd1a2",
    ("parallel", "complex", "val", 2): "c137b1507f95bb2563a645ced8684dd430460b72926cd3195b275adf47a1894f",
    ("parallel", "extreme", "test", 1): "454768e7a6a65b0854cb688e322a34d38547832292ddc0bafca3e0fcff8b1311",
    ("perpendicular", "normal", "val", 0): "a32c439b78f0a3fbae9c9432cb0a9f1d94a8e9ae6d1b4383833edcd506a4e82d",
    ("perpendicular", "complex", "test", 2): "895ada4da54933a5d54868df6c0ed97cfb334d484d56ac4ad88756988781fddd",
    ("perpendicular", "extreme", "train", 13): "ad4260694731cd3f68073e0b92de63630ac048524ef8c256588807c31dbdff96",
    ("diagonal", "normal", "test", 1): "b0c106acd6534c0966bcf99f5390a215eb59bc4456d42b41dc365db696961cb1",
    ("diagonal", "complex", "train", 7): "bf170fc440bf7903d8931d945493cdc244e4cc2defc6b39123ff9c9d3d15f05f",
    ("diagonal", "extreme", "val", 2): "f65fae84557f44b51363c0d3f0ddf62e76c13ae6a88d06057de32b281bc9db71",
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(LOT_BYTES), ids=lambda c: "-".join(map(str, c)))
def test_lot_layout_bytes_are_pinned(case) -> None:
    assert _sha256(dumps(generate(*case, SMALL, layout="lot"))) == LOT_BYTES[case]


# The default data set (seed 0, 1000 per cell) at the last index of a small split.
DEFAULT_BYTES = {
    "aisle": "e6e0874cab770769ec71f6512c4fce90bf71593e0a9290ac5c3a80ddfc357efe",
    "lot": "98b5c41db7961e496e49f47b9bc7f62bafa0c39401092a881d9c6775d4c6ba9a",
}


@pytest.mark.parametrize("layout", sorted(DEFAULT_BYTES))
def test_default_data_set_bytes_are_pinned(layout: str) -> None:
    scenario = generate("perpendicular", "extreme", "val", 149, GeneratorConfig(), layout=layout)
    assert _sha256(dumps(scenario)) == DEFAULT_BYTES[layout]
