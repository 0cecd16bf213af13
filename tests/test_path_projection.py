"""The simulator's fast projection agrees with Path.project; the scalar surface lookup with Surface."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planmpc.loader import load_problem
from planmpc.path_projection import PathTracker
from planmpc.surface import SurfaceLookup

from .strategies import paths


@given(path=paths(), data=st.data())
@settings(max_examples=60)
def test_projection_matches_path_project(path, data):
    tracker = PathTracker(path, behind=1.0, ahead=1.5)
    for _ in range(5):
        s = data.draw(st.floats(0.0, path.length))
        p = path.at(s)
        x = float(p.x) + data.draw(st.floats(-0.5, 0.5))
        y = float(p.y) + data.draw(st.floats(-0.5, 0.5))
        hint = data.draw(st.floats(-0.5, path.length + 0.5))
        lo, hi = max(0.0, hint - 1.0), min(path.length, hint + 1.5)
        if hi < lo:
            lo = hi = min(max(hint, 0.0), path.length)
        ref = path.project([[x, y]], (lo, hi))
        ts, lat = tracker.project(x, y, hint)
        assert abs(lat) == pytest.approx(float(ref.distance[0]), abs=1e-9)
        if abs(ts - ref.s[0]) > 1e-6:  # ties between equidistant points may pick either
            assert abs(lat) == pytest.approx(float(ref.distance[0]), abs=1e-9)
        else:
            assert lat == pytest.approx(float(ref.lateral[0]), abs=1e-9)


def test_surface_lookup_matches():
    problem = load_problem("paper-course")
    lookup = SurfaceLookup(problem.surface)
    s = np.linspace(0, problem.path.length, 997)
    assert [lookup(float(v)) for v in s] == pytest.approx(problem.surface.mu_at_s(s).tolist())
