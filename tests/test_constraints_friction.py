"""Friction circles: the admissible accelerations against a brute-force scan of the project's friction use."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planmpc.body import Load
from planmpc.loader import load_problem
from planmpc.planning.constraints import FrictionCircles
from planmpc.planning.constraints.base import linear_rows_interval
from planmpc.planning.constraints.friction import _ROWS, CORNER_MARGIN, _margin, line_upper_end
from planmpc.planning.pieces import build_pieces
from planmpc.quasistatic import GRAVITY, friction_use, wheel_forces
from planmpc.surface import Surface

from .problems import S_CURVE_ICE

# An icy course with an off-centre load, so that every term of the model is at work.
ICY = dataclasses.replace(
    load_problem(S_CURVE_ICE), loads=(Load(15.0, (0.2, 0.08, 0.35), 2.0, 20.0),), surface=Surface(mu=0.3)
)
PIECES = build_pieces(ICY)
FRICTION = FrictionCircles(ICY, PIECES)
ARCS = np.flatnonzero(FRICTION.lateral)


def admissible(piece: int, b: float, a: np.ndarray) -> np.ndarray:
    """Brute force: the quasi-static model's friction use and castor load at (a, b)."""
    f = wheel_forces(ICY.robot, PIECES.props[piece], np.sqrt(b), a, PIECES.kappa[piece])
    return (friction_use(f, PIECES.mu[piece]) <= 1.0) & (f.n_c >= 0)


@given(which=st.integers(0, 100), frac=st.floats(0.0, 1.0))
@settings(max_examples=60)
def test_interval_is_the_admissible_set(which, frac):
    k = int(ARCS[which % len(ARCS)]) if which % 3 else which % len(PIECES)
    b_top = FRICTION.b_corner[k] if np.isfinite(FRICTION.b_corner[k]) else 6.0
    b = frac * b_top
    iv = FRICTION.interval(np.array([b]), np.array([k]))
    lo, hi = float(iv.lo[0]), float(iv.hi[0])
    assert lo <= 0.0 <= hi  # standing still and cruising are admissible up to the cornering cap
    a = np.linspace(lo - 0.5, hi + 0.5, 4001)
    ok = admissible(k, b, a)
    inside = (a >= lo) & (a <= hi)
    step = a[1] - a[0]
    near_end = (np.abs(a - lo) < 2 * step) | (np.abs(a - hi) < 2 * step)
    assert np.array_equal(ok[~near_end], inside[~near_end])
    # the ends themselves are admissible (up to rounding)
    f = wheel_forces(ICY.robot, PIECES.props[k], np.sqrt(b), np.array([lo, hi]), PIECES.kappa[k])
    assert np.all(friction_use(f, PIECES.mu[k]) <= 1.0 + 1e-9)


def test_slopes_are_the_derivatives_of_the_ends():
    k = int(ARCS[0])
    b = np.linspace(0.1, 0.95, 7) * FRICTION.b_corner[k]
    piece = np.full(len(b), k)
    iv = FRICTION.interval(b, piece)
    h = 1e-6
    up, dn = FRICTION.interval(b + h, piece), FRICTION.interval(b - h, piece)
    np.testing.assert_allclose(iv.dhi, (up.hi - dn.hi) / (2 * h), rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(iv.dlo, (up.lo - dn.lo) / (2 * h), rtol=1e-4, atol=1e-6)


def test_cornering_cap_is_the_highest_speed_with_the_margin_both_ways():
    for k in ARCS:
        b = FRICTION.b_corner[k]
        margin = CORNER_MARGIN * PIECES.mu[k] * GRAVITY
        both = np.array([-margin, 0.0, margin])
        assert np.all(admissible(int(k), b * (1 - 1e-9), both))
        assert not np.all(admissible(int(k), b * (1 + 1e-6), both))
        # the margin costs little speed: the highest b that admits a = 0 alone is barely higher
        lo, hi = b, 2.0 * b
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if admissible(int(k), mid, np.zeros(1))[0] else (lo, mid)
        assert b <= lo < 1.003 * b
    assert np.all(np.isinf(FRICTION.b_corner[~FRICTION.lateral]))
    iv = FRICTION.interval(np.array([FRICTION.b_corner[ARCS[0]] * 1.01]), ARCS[:1])
    assert iv.empty[0]


def test_straights_do_not_depend_on_speed():
    k = int(np.flatnonzero(~FRICTION.lateral)[0])
    iv = FRICTION.interval(np.array([0.0, 1.0, 4.0]), np.full(3, k))
    np.testing.assert_allclose(iv.hi, iv.hi[0])
    np.testing.assert_allclose(iv.lo, iv.lo[0])
    assert np.all(iv.dhi == 0) and np.all(iv.dlo == 0)


def test_screening_drops_only_points_where_the_box_is_inside_the_set():
    piece = np.arange(len(PIECES))
    a_lo, a_hi = np.full(len(piece), -1.0), np.full(len(piece), 1.0)
    b_hi = np.where(FRICTION.lateral, 0.95 * np.minimum(FRICTION.b_corner, 8.0), 4.0)
    need, rows = FRICTION.nlp_screen(a_lo, a_hi, b_hi, piece)
    assert rows[:2] == (True, True)
    for k in piece:
        corners = [(a, b) for a in (-1.0, 1.0) for b in (0.0, b_hi[k])]
        inside = all(admissible(int(k), b, np.array([a]))[0] for a, b in corners)
        if not need[k]:
            assert inside
    # the arcs need their rows near the cornering cap, the dry straights do not
    assert np.all(need[FRICTION.lateral]) and not np.any(need[~FRICTION.lateral])


@given(which=st.integers(0, 100), frac=st.floats(0.02, 0.98), offsets=st.lists(st.floats(-0.3, 0.3), min_size=2, max_size=2))
@settings(max_examples=60)
def test_guesses_of_the_ends_change_no_answer(which, frac, offsets):
    # The solver passes ends extrapolated from a nearby b; a guess anywhere (inside, outside, nan)
    # only moves where the search starts.
    k = int(ARCS[which % len(ARCS)])
    b = np.array([frac * FRICTION.b_corner[k]] * 3)
    piece = np.full(3, k)
    plain = FRICTION.interval(b, piece)
    lo_guess = plain.lo + np.array([offsets[0], 1e-9, np.nan])
    hi_guess = plain.hi + np.array([offsets[1], -1e-9, np.nan])
    guessed = FRICTION.interval(b, piece, near=(lo_guess, hi_guess))
    np.testing.assert_allclose(guessed.lo, plain.lo, rtol=0, atol=1e-9)
    np.testing.assert_allclose(guessed.hi, plain.hi, rtol=0, atol=1e-9)
    np.testing.assert_allclose(guessed.dhi, plain.dhi, rtol=1e-5, atol=1e-6)
    f = wheel_forces(ICY.robot, PIECES.props[k], np.sqrt(b[0]), np.concatenate([guessed.lo, guessed.hi]), PIECES.kappa[k])
    assert np.all(friction_use(f, PIECES.mu[k]) <= 1.0 + 1e-9)


@given(which=st.integers(0, 100), along_b=st.booleans(), at=st.floats(0.0, 1.0), guess=st.floats(-1.0, 2.0))
@settings(max_examples=80)
def test_line_search_agrees_with_bisection(which, along_b, at, guess):
    # Lines along a at fixed b, and along b at fixed a from standstill (where the margin rises before
    # it falls, as in the cornering caps); the end against plain bisection on the margin.
    k = int(ARCS[which % len(ARCS)])
    if along_b:
        a = (at - 0.5) * 2.0 * CORNER_MARGIN * PIECES.mu[k] * GRAVITY
        z0, zt = FRICTION.z0[:, [k]] + FRICTION.za[:, [k]] * a, FRICTION.zb[:, [k]]
    else:
        z0, zt = FRICTION.z0[:, [k]] + FRICTION.zb[:, [k]] * at * FRICTION.b_corner[k], FRICTION.za[:, [k]]
    # As the solver does: search no further than the linear rows hold.
    far = min(float(linear_rows_interval(_ROWS @ z0, _ROWS @ zt, np.zeros((len(_ROWS), 1))).hi[0]), 1e3)
    assert far > 0 and _margin(z0)[0] >= 0
    lo, hi = 0.0, far
    if _margin(z0 + zt * hi)[0] >= 0:
        lo = hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _margin(z0 + zt * mid)[0] >= 0 else (lo, mid)
    t_guess = np.array([guess * far])
    for g in (None, t_guess):
        end = line_upper_end(z0, zt, np.zeros(1), np.array([far]), g)[0]
        assert end == pytest.approx(lo, abs=1e-8 * (1 + lo))
        assert _margin(z0 + zt * end)[0] >= -1e-12
