"""composition.build: a plain mapping against a config dataclass, errors naming the path."""

import enum
from dataclasses import dataclass

import pytest

from parkzero.composition.build import build
from parkzero.errors import ConfigError


class Colour(str, enum.Enum):
    RED = "red"
    BLUE = "blue"


@dataclass(frozen=True, slots=True)
class Inner:
    size_m: float = 1.0

    def __post_init__(self) -> None:
        if self.size_m <= 0:
            raise ValueError(f"inner.size_m must be > 0, got {self.size_m!r}")


@dataclass(frozen=True, slots=True)
class Outer:
    count: int = 1
    colour: Colour = Colour.RED
    colours: tuple[Colour, ...] = (Colour.RED,)
    pairs: tuple[tuple[float, float], ...] | None = None
    name: str | None = None
    on: bool = True
    inner: Inner = Inner()


def test_values_are_converted_to_the_field_types():
    got = build(
        Outer,
        {
            "count": 3.0,
            "colour": "blue",
            "colours": ["blue", "red"],
            "pairs": [[1, 2]],
            "inner": {"size_m": 2},
        },
        "outer",
    )
    assert got == Outer(
        3, Colour.BLUE, (Colour.BLUE, Colour.RED), ((1.0, 2.0),), None, True, Inner(2.0)
    )
    assert isinstance(got.inner.size_m, float) and isinstance(got.count, int)


@pytest.mark.parametrize(
    "node, message",
    [
        ({"cuont": 1}, "outer.cuont is not a setting of outer"),
        ({"count": "3"}, "outer.count must be a number"),
        ({"count": 2.5}, "outer.count must be an integer"),
        ({"colour": "green"}, "outer.colour must be one of"),
        ({"colours": ["red", "green"]}, r"outer.colours\[1\] must be one of"),
        ({"colours": "red"}, "outer.colours must be a list"),
        ({"pairs": [[1, 2, 3]]}, r"outer.pairs\[0\] must have 2 items"),
        ({"on": "yes"}, "outer.on must be true or false"),
        ({"name": 7}, "outer.name must be a string"),
        ({"inner": {"size_m": -1}}, "outer.inner.size_m must be > 0"),
        ({"inner": 3}, "outer.inner must be a mapping"),
    ],
)
def test_bad_values_name_their_path(node, message):
    with pytest.raises(ConfigError, match=message):
        build(Outer, node, "outer")


def test_the_root_has_no_prefix_and_fixed_values_win():
    with pytest.raises(ConfigError, match=r"^cuont is not a setting of the config"):
        build(Outer, {"cuont": 1}, "")
    assert build(Outer, {"count": 5}, "", count=7).count == 7
