"""Geometry: sections, waypoint fillets, evaluation and projection (cross-checked by brute force)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planmpc.errors import InputError
from planmpc.geometry import Arc, ArcSpec, Line, LineSpec, Path, Pose, build_path, fillet_waypoints

from .strategies import paths


def test_waypoint_fillet_square_corner():
    f = fillet_waypoints([[0, 0], [6, 0], [6, 6]], [1.0])
    path = build_path((0, 0), f.heading, f.specs)
    assert path.length == pytest.approx(10 + math.pi / 2, abs=1e-12)
    assert (path.end.x, path.end.y) == pytest.approx((6.0, 6.0), abs=1e-12)
    assert math.degrees(path.end.heading) == pytest.approx(90.0, abs=1e-9)
    assert [s.kind for s in path.sections] == ["line", "arc", "line"]
    assert f.origin == (("leg", 0), ("corner", 1), ("leg", 1))


def test_fillet_rejects_radius_that_does_not_fit():
    with pytest.raises(InputError, match="corner_radius"):
        fillet_waypoints([[0, 0], [2, 0], [2, 6]], [3.0])


def test_fillet_rejects_reversal_and_repeated_points():
    with pytest.raises(InputError, match="reverses"):
        fillet_waypoints([[0, 0], [2, 0], [0, 0]], [0.5])
    with pytest.raises(InputError, match="coincide"):
        fillet_waypoints([[0, 0], [0, 0], [3, 0]], [0.5])


def test_fillet_skips_collinear_corner_and_exact_fit():
    f = fillet_waypoints([[0, 0], [2, 0], [4, 0], [4, 2]], [1.0, 2.0])
    assert [s.kind for s in f.specs] == ["line", "arc"]
    assert f.origin == (("leg", 0), ("corner", 2))
    # radius 2 needs exactly 2 m of each leg at the last corner: no zero-length lines
    assert sum(s.length for s in f.specs if isinstance(s, LineSpec)) == pytest.approx(2.0)


def test_line_to_must_lie_on_heading():
    build_path((0, 0), 0.0, [LineSpec(to=(5.0, 0.0))])
    with pytest.raises(InputError, match=r"sections\[0\]\.to"):
        build_path((0, 0), 0.0, [LineSpec(to=(5.0, 0.1))])
    with pytest.raises(InputError, match=r"sections\[0\]\.to"):
        build_path((0, 0), 0.0, [LineSpec(to=(-5.0, 0.0))])


def test_discontinuous_sections_rejected():
    a = Line(Pose(0, 0, 0), 1.0)
    with pytest.raises(InputError, match="starts"):
        Path((a, Line(Pose(1.1, 0, 0), 1.0)))
    with pytest.raises(InputError, match="heading"):
        Path((a, Line(Pose(1.0, 0, 0.1), 1.0)))
    with pytest.raises(InputError):
        Path(())


def test_arc_geometry_and_unwrapped_heading():
    arc = Arc(Pose(0, 0, 0), 2.0, math.radians(270))
    assert arc.end.x == pytest.approx(-2.0)
    assert arc.end.y == pytest.approx(2.0)
    path = Path((arc, Line(arc.end, 1.0)))
    pts = path.at(np.linspace(0, path.length, 200))
    assert np.all(np.diff(pts.heading) >= -1e-12)  # no wrap-around jump
    assert pts.heading[-1] == pytest.approx(math.radians(270))


@given(paths())
@settings(max_examples=150)
def test_evaluation_matches_section_ends(path: Path):
    b = path.at(path.boundaries)
    for i, sec in enumerate(path.sections):
        assert b.x[i] == pytest.approx(sec.start.x, abs=1e-9)
        assert b.y[i] == pytest.approx(sec.start.y, abs=1e-9)
    assert b.x[-1] == pytest.approx(path.sections[-1].end.x, abs=1e-9)
    # finite differences of position give the heading, of heading the curvature
    s = np.linspace(0, path.length, 4001)
    p = path.at(s)
    mid = 0.5 * (s[1:] + s[:-1])
    pm = path.at(mid)
    ds = np.diff(s)
    np.testing.assert_allclose(np.hypot(np.diff(p.x), np.diff(p.y)) / ds, 1.0, atol=1e-3)
    dirs = np.arctan2(np.diff(p.y), np.diff(p.x))
    # Within one section (a line or an arc) a chord points exactly along the heading at its middle; a chord
    # across a junction does not (by about the curvature jump times ds / 8: 5e-3 rad into a 0.3 m arc).
    inner = path.boundaries[1:-1]
    within = np.searchsorted(inner, s[:-1], side="right") == np.searchsorted(inner, s[1:], side="left")
    np.testing.assert_allclose(np.sin(dirs - pm.heading)[within], 0.0, atol=1e-8)
    np.testing.assert_allclose(np.cos(dirs - pm.heading), 1.0, atol=1e-4)


def _brute_force(path: Path, point: np.ndarray) -> tuple[float, float, np.ndarray, np.ndarray]:
    """Nearest point by dense sampling refined by golden-section search; returns (s, distance, samples s, distances)."""
    s = path.sample(2e-3)
    p = path.at(s)
    d = np.hypot(p.x - point[0], p.y - point[1])
    k = int(np.argmin(d))
    lo, hi = s[max(k - 1, 0)], s[min(k + 1, len(s) - 1)]

    def dist(x: float) -> float:
        q = path.at(x)
        return float(np.hypot(q.x - point[0], q.y - point[1]))

    g = (math.sqrt(5) - 1) / 2
    for _ in range(80):
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        if dist(a) < dist(b):
            hi = b
        else:
            lo = a
    best = 0.5 * (lo + hi)
    return best, dist(best), s, d


@given(paths(), st.floats(0.0, 1.0), st.floats(-0.4, 0.4))
@settings(max_examples=300)
def test_projection_matches_brute_force_near_path(path: Path, frac: float, offset: float):
    q = path.at(frac * path.length)
    point = np.array([float(q.x - offset * np.sin(q.heading)), float(q.y + offset * np.cos(q.heading))])
    proj = path.project(point)
    s_bf, d_bf, s_all, d_all = _brute_force(path, point)
    assert proj.distance[0] == pytest.approx(d_bf, abs=1e-6)
    assert abs(proj.lateral[0]) == pytest.approx(proj.distance[0])
    # s must agree unless another, distant stretch of the path is (almost) as near
    rivals = (np.abs(s_all - s_bf) > 0.05) & (d_all < d_bf + 1e-3)
    if not rivals.any():
        assert proj.s[0] == pytest.approx(s_bf, abs=1e-6)
        # sign: left of the tangent is positive
        c = path.at(proj.s[0])
        cross = np.cos(c.heading) * (point[1] - c.y) - np.sin(c.heading) * (point[0] - c.x)
        if abs(cross) > 1e-9:
            assert np.sign(proj.lateral[0]) == np.sign(cross)


@given(paths(max_sections=4), st.floats(-math.pi, math.pi), st.floats(20.0, 200.0))
@settings(max_examples=100)
def test_projection_far_from_path(path: Path, angle: float, radius: float):
    point = np.array([path.start.x + radius * math.cos(angle), path.start.y + radius * math.sin(angle)])
    proj = path.project(point)
    _, d_bf, _, _ = _brute_force(path, point)
    assert proj.distance[0] == pytest.approx(d_bf, abs=1e-6)


@pytest.mark.parametrize("offset", [-3.0, -0.9, -0.3, 0.0, 0.3, 0.9])
def test_projection_on_the_normal_at_a_junction(offset: float):
    # a line then a left arc of radius 1: points on the junction's normal project onto the junction
    # (outside, and inside up to the arc's centre at offset 1)
    path = build_path((0, 0), 0.0, [LineSpec(length=2.0), ArcSpec(radius=1.0, turn=math.pi / 2), LineSpec(length=2.0)])
    proj = path.project(np.array([2.0, offset]))
    assert proj.s[0] == pytest.approx(2.0, abs=1e-12)
    assert proj.lateral[0] == pytest.approx(offset, abs=1e-12)


def test_projection_beyond_the_ends_clamps():
    path = build_path((0, 0), 0.0, [LineSpec(length=2.0)])
    proj = path.project(np.array([[-1.0, 1.0], [3.0, -1.0]]))
    np.testing.assert_allclose(proj.s, [0.0, 2.0])
    np.testing.assert_allclose(proj.distance, [math.sqrt(2), math.sqrt(2)])
    np.testing.assert_allclose(np.sign(proj.lateral), [1.0, -1.0])


def test_projection_window_follows_a_loop():
    # a closed square loop: near the start, s = 0 and s = length are both nearest
    f = fillet_waypoints([[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]], [1.0, 1.0, 1.0])
    path = build_path((0, 0), f.heading, f.specs)
    point = np.array([0.05, -0.01])
    assert path.project(point, s_range=(0.0, 2.0)).s[0] == pytest.approx(0.05, abs=1e-9)
    assert path.project(point, s_range=(path.length - 2.0, path.length)).s[0] == pytest.approx(path.length, abs=1e-9)
    windows = path.project(np.array([[0.05, -0.01], [0.05, -0.01]]), s_range=(np.array([0.0, path.length - 1]), np.array([1.0, path.length])))
    assert windows.s[0] < 1.0 < windows.s[1]


def test_section_index_and_sampling_include_boundaries():
    path = build_path((0, 0), 0.0, [LineSpec(length=1.0), ArcSpec(radius=1.0, turn=1.0), LineSpec(length=1.0)])
    assert list(path.section_index([0.0, 0.5, 1.0, 1.5, 2.0, 3.0])) == [0, 0, 1, 1, 2, 2]
    s = path.sample(0.3)
    for b in path.boundaries:
        assert np.min(np.abs(s - b)) < 1e-12
    assert np.max(np.diff(s)) <= 0.3 + 1e-12
