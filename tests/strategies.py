"""Hypothesis strategies shared by the tests: random line-arc paths."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from hypothesis import strategies as st

from planmpc.geometry import ArcSpec, LineSpec, Path, SectionSpec, build_path

if TYPE_CHECKING:
    from planmpc.problem import Problem


@st.composite
def section_specs(draw: st.DrawFn, min_radius: float = 0.3, max_sections: int = 8) -> list[SectionSpec]:
    """A list of 1..max_sections line / arc specs (lengths 0.2-8 m, radii >= min_radius, |turn| 5-300 deg)."""
    n = draw(st.integers(1, max_sections))
    specs: list[SectionSpec] = []
    for _ in range(n):
        if draw(st.booleans()):
            specs.append(LineSpec(length=draw(st.floats(0.2, 8.0))))
        else:
            turn = math.radians(draw(st.floats(5.0, 300.0))) * draw(st.sampled_from([-1.0, 1.0]))
            specs.append(ArcSpec(radius=draw(st.floats(min_radius, 5.0)), turn=turn))
    return specs


@st.composite
def paths(draw: st.DrawFn, min_radius: float = 0.3, max_sections: int = 8) -> Path:
    """A random continuous line-arc path."""
    start = (draw(st.floats(-10, 10)), draw(st.floats(-10, 10)))
    heading = draw(st.floats(-math.pi, math.pi))
    return build_path(start, heading, draw(section_specs(min_radius, max_sections)))


@st.composite
def problems(draw: st.DrawFn, max_sections: int = 8, feasible_ends: bool = True) -> Problem:
    """A random line-arc problem with random section caps and end speeds (default robot and limits).

    With ``feasible_ends`` the end speeds are drawn below the first / last
    section's cap (they may still be infeasible for lack of distance).
    """
    from planmpc.planning.bounds import section_bounds
    from planmpc.problem import Limits, PathSpec, Problem

    specs = draw(section_specs(min_radius=0.2, max_sections=max_sections))
    capped = []
    for spec in specs:
        cap = draw(st.one_of(st.none(), st.floats(0.2, 2.5)))
        capped.append(type(spec)(**{**{k: getattr(spec, k) for k in spec.__dataclass_fields__ if k != "kind"}, "v_max": cap}))
    limits = Limits(
        v_max=draw(st.floats(0.5, 3.0)),
        a_max=draw(st.floats(0.3, 3.0)),
        omega_max=draw(st.floats(0.5, 4.0)),
        alpha_max=draw(st.floats(0.5, 4.0)),
    )
    path = build_path((0.0, 0.0), 0.0, capped)
    bounds = section_bounds(path, limits, [s.v_max for s in capped])
    hi_start = float(bounds.v_cap[0]) if feasible_ends else 3.0
    hi_end = float(bounds.v_cap[-1]) if feasible_ends else 3.0
    v_start = draw(st.one_of(st.just(0.0), st.floats(0.0, hi_start)))
    v_end = draw(st.one_of(st.just(0.0), st.floats(0.0, hi_end)))
    spec = PathSpec(v_start=v_start, v_end=v_end, sections=tuple(capped))
    return Problem(name="random", path_spec=spec, path=path, limits=limits)
