"""The TOML writer: what it writes, tomllib reads back equal."""

from __future__ import annotations

import math
import tomllib

import pytest
from hypothesis import given
from hypothesis import strategies as st

from planmpc.toml_write import dumps

keys = st.text(min_size=0, max_size=8)
scalars = st.one_of(
    st.booleans(),
    st.integers(-(2**63), 2**63 - 1),
    st.floats(allow_nan=False),
    st.text(max_size=12),
)
# Arrays of scalars, nested arrays, and arrays holding tables among other values (inline tables).
inline_values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(keys, inner, max_size=3)),
    max_leaves=8,
)


def tables(depth: int = 2) -> st.SearchStrategy[dict]:
    """Nested tables: scalar and array values, sub-tables and arrays of tables."""
    values = st.one_of(scalars, st.lists(inline_values, max_size=4))
    if depth == 0:
        return st.dictionaries(keys, values, max_size=4)
    sub = tables(depth - 1)
    return st.dictionaries(keys, st.one_of(values, sub, st.lists(sub, min_size=1, max_size=3)), max_size=5)


@given(tables())
def test_round_trip(data):
    assert tomllib.loads(dumps(data)) == data


@given(st.floats(allow_nan=False))
def test_floats_exact(x):
    assert tomllib.loads(dumps({"x": x}))["x"] == x
    assert math.copysign(1.0, tomllib.loads(dumps({"x": x}))["x"]) == math.copysign(1.0, x)


def test_nan_written():
    assert math.isnan(tomllib.loads(dumps({"x": float("nan")}))["x"])


def test_layout_reads_like_a_problem_file():
    text = dumps({
        "name": "t",
        "path": {"v_start": 0.0, "sections": [{"type": "line", "length": 2.0}, {"type": "arc", "radius": 1.0, "turn_deg": 90.0}]},
        "surface": {"mu": 0.8, "patches": [{"s": [1.0, 2.0], "mu": 0.2}]},
        "loads": [{"mass": 10.0, "position": [0.1, 0.0, 0.3]}],
    })
    assert text.splitlines() == [
        'name = "t"', "", "[path]", "v_start = 0.0", "", "[[path.sections]]", 'type = "line"', "length = 2.0", "",
        "[[path.sections]]", 'type = "arc"', "radius = 1.0", "turn_deg = 90.0", "", "[surface]", "mu = 0.8", "",
        "[[surface.patches]]", "s = [1.0, 2.0]", "mu = 0.2", "", "[[loads]]", "mass = 10.0", "position = [0.1, 0.0, 0.3]",
    ]


def test_strings_escaped():
    weird = 'a "quoted" \\ back\nslash\ttab \x00\x1f\x7f é'
    assert tomllib.loads(dumps({weird: weird}))[weird] == weird


@pytest.mark.parametrize("bad", [{"x": None}, {"x": object()}, {1: 2}, {"x": [None]}])
def test_unsupported_values_are_type_errors(bad):
    with pytest.raises(TypeError):
        dumps(bad)
