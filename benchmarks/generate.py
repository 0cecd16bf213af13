"""Synthetic problems for benchmarks: long random line-arc paths with random section caps."""

from __future__ import annotations

import math

import numpy as np

from planmpc.geometry import ArcSpec, LineSpec, SectionSpec, build_path
from planmpc.problem import PathSpec, Problem


def random_problem(n_sections: int, seed: int = 0) -> Problem:
    """A problem of ``n_sections`` alternating lines (0.5-6 m) and arcs (R 0.3-4 m, 15-170 deg).

    Every third section has a section velocity in [0.4, 2] m/s; the robot,
    limits and surface are the defaults.
    """
    rng = np.random.default_rng(seed)
    specs: list[SectionSpec] = []
    for i in range(n_sections):
        cap = float(rng.uniform(0.4, 2.0)) if i % 3 == 2 else None
        if i % 2 == 0:
            specs.append(LineSpec(length=float(rng.uniform(0.5, 6.0)), v_max=cap))
        else:
            turn = math.radians(float(rng.uniform(15.0, 170.0))) * float(rng.choice([-1.0, 1.0]))
            specs.append(ArcSpec(radius=float(rng.uniform(0.3, 4.0)), turn=turn, v_max=cap))
    spec = PathSpec(sections=tuple(specs))
    return Problem(name=f"random-{n_sections}-{seed}", path_spec=spec, path=build_path(spec.start, spec.heading, spec.sections))


def problem_toml(problem: Problem) -> str:
    """A problem file (TOML text) for a problem made of line and arc sections (no waypoints, default robot)."""
    spec = problem.path_spec
    lines = [
        f'name = "{problem.name}"',
        f'description = "{problem.description or "generated"}"',
        "",
        "[path]",
        f"start = [{spec.start[0]!r}, {spec.start[1]!r}]",
        f"heading_deg = {math.degrees(spec.heading)!r}",
        f"v_start = {spec.v_start!r}",
        f"v_end = {spec.v_end!r}",
    ]
    for sec in spec.sections:
        lines += ["", "[[path.sections]]", f'type = "{sec.kind}"']
        if isinstance(sec, LineSpec):
            lines.append(f"length = {sec.length!r}")
        else:
            lines += [f"radius = {sec.radius!r}", f"turn_deg = {math.degrees(sec.turn)!r}"]
        if sec.v_max is not None:
            lines.append(f"v_max = {sec.v_max!r}")
    return "\n".join(lines) + "\n"
