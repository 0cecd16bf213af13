"""The friction circles of the two driven wheels, with the lateral force split between them.

Model (:mod:`planmpc.quasistatic`): the castor carries weight but no
horizontal force, so the driven wheels carry the longitudinal forces fx_r,
fx_l (fixed by the yaw-moment balance) and the total lateral force fy, which
they may share in any split fy = fy_r + fy_l. The limit is that some split
keeps both wheels in their circles:

    fx_r^2 + fy_r^2 <= (mu n_r)^2,   fx_l^2 + (fy - fy_r)^2 <= (mu n_l)^2,

with n_r, n_l >= 0 and, for the quasi-static model to hold, the castor on the
ground (n_c >= 0). On a piece every force and load is affine in (a, b), so
this set is convex in (a, b) (second-order cones with fy_r as an extra
variable). Its admissible accelerations at fixed b form an interval:

    |fx_i| <= mu n_i (linear in a)   and   g(a) = sqrt(P) + sqrt(Q) - |fy| >= 0,

with P = (mu n_r)^2 - fx_r^2, Q = (mu n_l)^2 - fx_l^2; g is concave where the
linear rows hold. Each end is bracketed from a = 0, which is admissible below
the cornering cap, and found by tangent steps (outer bounds, g being
concave) and chord or parabola steps (:func:`line_upper_end`); the inner
bound is returned, so the answer is admissible. A caller that only needs ends
inside a range (``within``) gets the others as unbounded without a search.

The cornering cap ``b_corner`` bounds b on curves: the highest b at which
every |a| <= :data:`CORNER_MARGIN` mu g is admissible (see
:mod:`planmpc.planning.optimal` for why). On a straight fy = 0, only the
linear rows remain and friction sets no speed cap. At standstill (b = 0) the
castor's rolling resistance vanishes; the set there uses the standstill forces.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from ...problem import Problem
from ...quasistatic import GRAVITY, friction_use
from ..pieces import Pieces
from .base import AccelInterval, DenseState, FloatArray, IntArray, NlpPoints, PointConstraint, Side, linear_rows_interval

#: Rows of the linear part, applied to (fx_r, fx_l, fy, mu n_r, mu n_l, n_c): each row <= 0.
_ROWS = np.array(
    [
        [1.0, 0.0, 0.0, -1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0, -1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, -1.0, 0.0],
        [0.0, -1.0, 0.0, 0.0, -1.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, -1.0],
    ]
)
#: Root-finding: iterations, the bracket width (m/s^2) at which to stop, and the margin
#: (in units of mu m g) below which a point counts as on the boundary.
_MAX_ITER = 40
_TOL = 1e-11
_G_TOL = 1e-12
#: Acceleration (m/s^2) used as the far end of a search when the linear rows leave it open.
_FAR = 1e3
#: Margin (units of mu m g) by which a point must lie inside the set to drop its rows from the exact program.
_SCREEN_MARGIN = 1e-6
#: Accelerations (in units of mu g) that the cornering cap leaves admissible both ways.
CORNER_MARGIN = 0.001
#: Magnitude (1/m) standing for the infinite slope d(end)/db at a piece's highest admissible speed.
_STEEP = 1e12


def _margin(z: FloatArray) -> FloatArray:
    """g = sqrt(P) + sqrt(Q) - |fy| for quantity values z of shape (>= 5, M) (P, Q clipped at 0)."""
    xr, xl, y, nr, nl = z[0], z[1], z[2], z[3], z[4]
    return np.sqrt(np.maximum(nr * nr - xr * xr, 0.0)) + np.sqrt(np.maximum(nl * nl - xl * xl, 0.0)) - np.abs(y)


def _margin_slopes(z: FloatArray, *dirs: FloatArray) -> list[FloatArray]:
    """Directional derivatives of g at z (>= 5, M) along each of ``dirs`` (each (>= 5, M)); -inf where P or Q is 0."""
    xr, xl, y, nr, nl = z[0], z[1], z[2], z[3], z[4]
    sp = np.sqrt(np.maximum(nr * nr - xr * xr, 0.0))
    sq = np.sqrt(np.maximum(nl * nl - xl * xl, 0.0))
    sign_y = np.sign(y)
    return [
        _ratio_or_down(nr * dz[3] - xr * dz[0], sp) + _ratio_or_down(nl * dz[4] - xl * dz[1], sq) - sign_y * dz[2]
        for dz in dirs
    ]


def _ratio_or_down(num: FloatArray, root: FloatArray) -> FloatArray:
    """num / root where root > 0, -inf where root is 0 (a square root's slope at its zero, going down).

    Divides by a safe denominator rather than under ``np.errstate``, whose
    context costs more than the arithmetic on these short arrays.
    """
    pos = root > 0
    return np.where(pos, num / np.where(pos, root, 1.0), -np.inf)


def _line_factors(z0: FloatArray, zt: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Offsets and slopes (each (5, M)) of the linear factors of g along the lines z0 + zt t.

    Rows: mu n_r - fx_r, mu n_r + fx_r, mu n_l - fx_l, mu n_l + fx_l, fy; so
    P = row0 row1 and Q = row2 row3, products that keep their relative accuracy
    where a wheel's longitudinal force nears its circle (P or Q near 0).
    """
    xr, xl, y, nr, nl = z0[0], z0[1], z0[2], z0[3], z0[4]
    dxr, dxl, dy, dnr, dnl = zt[0], zt[1], zt[2], zt[3], zt[4]
    c0 = np.stack([nr - xr, nr + xr, nl - xl, nl + xl, y])
    c1 = np.stack([dnr - dxr, dnr + dxr, dnl - dxl, dnl + dxl, dy])
    return c0, c1


def _margin_on_line(c0: FloatArray, c1: FloatArray, t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """g and dg/dt at t (M,) on the lines of :func:`_line_factors`; the slope is -inf where P or Q is 0."""
    f = c0 + c1 * t
    sp = np.sqrt(np.maximum(f[0] * f[1], 0.0))
    sq = np.sqrt(np.maximum(f[2] * f[3], 0.0))
    g = sp + sq - np.abs(f[4])
    tp = _ratio_or_down(0.5 * (c1[0] * f[1] + c1[1] * f[0]), sp)
    tq = _ratio_or_down(0.5 * (c1[2] * f[3] + c1[3] * f[2]), sq)
    return g, tp + tq - np.sign(f[4]) * c1[4]


def line_upper_end(
    z0: FloatArray, zt: FloatArray, t_in: FloatArray, t_out: FloatArray, t_guess: FloatArray | None = None
) -> FloatArray:
    """Largest admissible t on the lines z(t) = z0 + zt t, from t_in (admissible) towards t_out >= t_in.

    ``z0``, ``zt`` have shape (>= 5, M) (fx_r, fx_l, fy, mu n_r, mu n_l first).
    Forces in units of mu m g. The linear rows must already hold on
    [t_in, t_out]; the search is for the end of {g >= 0}, g concave there. A
    bracket [inner, outer] shrinks from both sides: the zeros of the tangents
    at both ends are outer bounds (from the outer end this is Newton's method,
    monotone towards the end), and an interpolation lands inside or outside
    (the chord's zero is always inside; the parabola with g's value and slope
    at the inner end through the outer end is closer near the top of the set,
    where g is nearly a parabola and chords crawl, and is tried after every
    inner landing). ``t_guess`` (M,), an estimate of the end (nan where none),
    starts the bracket: one evaluation puts it on the inner or the outer side,
    and a close guess leaves a step or two. Returns an admissible t (within
    ``_TOL`` of the end, or with a margin below ``_G_TOL``).
    """
    # The bracket's arithmetic meets infinite slopes and empty brackets by design; one context for the
    # whole search (entering np.errstate costs more than an iteration's arithmetic on short arrays).
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return _search_upper_end(z0, zt, t_in, t_out, t_guess)


def _search_upper_end(
    z0: FloatArray, zt: FloatArray, t_in: FloatArray, t_out: FloatArray, t_guess: FloatArray | None
) -> FloatArray:
    """:func:`line_upper_end`, under the caller's ``np.errstate``."""
    c0, c1 = _line_factors(np.asarray(z0, dtype=float)[:5], np.asarray(zt, dtype=float)[:5])
    t_in = np.array(t_in, dtype=float)
    t_out = np.array(t_out, dtype=float)
    g_out, s_out = _margin_on_line(c0, c1, t_out)
    todo = g_out < 0
    result = np.where(todo, t_in, t_out)
    if not np.any(todo):
        return result
    idx = np.flatnonzero(todo)
    c0, c1, t_in, t_out, g_out, s_out = c0[:, idx], c1[:, idx], t_in[idx], t_out[idx], g_out[idx], s_out[idx]
    g_in, s_in = _margin_on_line(c0, c1, t_in)

    def land(t_new: FloatArray, tried: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """Evaluate g at t_new where tried; move the inner or the outer end there. Returns the outer landings."""
        nonlocal t_in, g_in, s_in, t_out, g_out, s_out
        g_new, s_new = _margin_on_line(c0, c1, np.where(tried, t_new, t_in))
        inner = tried & (g_new >= -_G_TOL)
        outer = tried & ~inner
        t_in, g_in, s_in = np.where(inner, t_new, t_in), np.where(inner, g_new, g_in), np.where(inner, s_new, s_in)
        t_out, g_out, s_out = np.where(outer, t_new, t_out), np.where(outer, g_new, g_out), np.where(outer, s_new, s_out)
        return outer

    if t_guess is not None:
        guess = np.asarray(t_guess, dtype=float)[idx]
        use = (guess > t_in) & (guess < t_out)  # False where nan
        if np.any(use):
            land(guess, use)
    chord_next = np.zeros(len(idx), dtype=bool)
    for _ in range(_MAX_ITER):
        # The tangent at the inner end lies above the concave g: where it falls, the end lies at most
        # -g_in / slope beyond the inner end.
        step_in = -g_in / s_in
        tol = _TOL * (1.0 + np.abs(t_in))
        done = (t_out - t_in <= tol) | (g_in <= _G_TOL) | ((s_in < 0) & (step_in <= tol))
        if done.any():
            result[idx[done]] = t_in[done]
            keep = ~done
            if not keep.any():
                return result
            idx, c0, c1, step_in, chord_next = idx[keep], c0[:, keep], c1[:, keep], step_in[keep], chord_next[keep]
            t_in, g_in, s_in, t_out, g_out, s_out = t_in[keep], g_in[keep], s_in[keep], t_out[keep], g_out[keep], s_out[keep]
        newton = np.minimum(
            np.where(s_in < 0, t_in + step_in, np.inf), np.where(s_out < 0, t_out - g_out / s_out, np.inf)
        )
        # Rounding, or the kink where one wheel's longitudinal force uses its whole circle, can put a
        # tangent's zero inside: it is then the better inner end.
        tried = (newton < t_out) & (newton > t_in)
        if np.any(tried):
            land(newton, tried)
        width = t_out - t_in
        curv = (g_out - g_in - s_in * width) / (width * width)
        par = t_in + 2.0 * g_in / (np.sqrt(s_in * s_in - 4.0 * curv * g_in) - s_in)
        chord = t_in + g_in * width / (g_in - g_out)
        sec = np.where(chord_next | ~(curv < 0) | ~np.isfinite(s_in), chord, par)
        sec = np.where(np.isfinite(sec), np.clip(sec, t_in, t_out), 0.5 * (t_in + t_out))
        chord_next = land(sec, np.ones(len(idx), dtype=bool))
    result[idx] = t_in
    return result


class FrictionCircles(PointConstraint):
    """Both driven wheels inside their friction circles, the lateral force split as friction allows.

    Attributes
    ----------
    b_corner : cornering cap per piece (m^2/s^2): the highest b at which the
        robot can hold the curve at constant speed, with a small margin to
        speed up or slow down (:meth:`_cornering_caps`; inf on straights)
    """

    name = "friction"
    n_params: ClassVar[int] = 19
    n_aux: ClassVar[int] = 1

    def __init__(self, problem: Problem, pieces: Pieces) -> None:
        super().__init__(problem, pieces)
        f = pieces.forces
        mu = pieces.mu
        scale: list[float | FloatArray] = [1.0, 1.0, 1.0, mu, mu, 1.0]
        names = ("fx_r", "fx_l", "fy", "n_r", "n_l", "n_c")
        weight = np.array([p.mass for p in pieces.props]) * GRAVITY
        #: Force unit of the coefficients (N): mu m g per piece.
        self.force_scale = weight * mu
        unit = 1.0 / self.force_scale
        #: Coefficients of the six quantities in units of mu m g, each (6, P): value = z0 + za a + zb b.
        self.z0 = np.stack([f[n].c0 * k * unit for n, k in zip(names, scale)])
        self.za = np.stack([f[n].ca * k * unit for n, k in zip(names, scale)])
        self.zb = np.stack([f[n].cb * k * unit for n, k in zip(names, scale)])
        #: At standstill (b = 0) the castor's rolling resistance vanishes: the forces there, (6, P).
        self.z0_still = np.stack([pieces.forces_still[n].c0 * k * unit for n, k in zip(names, scale)])
        self.za_still = np.stack([pieces.forces_still[n].ca * k * unit for n, k in zip(names, scale)])
        self.lateral = np.max(np.abs(np.stack([self.z0[2], self.za[2], self.zb[2]])), axis=0) > 1e-9 * unit * weight
        self.b_corner = self._cornering_caps()

    # -- the cornering speed -------------------------------------------------
    def _cornering_caps(self) -> FloatArray:
        """Cornering cap per piece (m^2/s^2, inf on straights): the highest b admitting every |a| <= margin.

        The b that admit a given a form an interval [0, b_max(a)] (the set is
        convex and contains standing still), found on the vertical lines
        a = +-margin; the cap is the smaller end. The margin,
        :data:`CORNER_MARGIN` mu g, keeps the set's highest point (where
        A(b) shrinks to one acceleration and its ends have infinite slopes)
        strictly above the cap. Computed in C (:mod:`planmpc.planning.passes_c`)
        where the library is available, else by :meth:`_cornering_caps_numpy`
        (the reference; they agree to the searches' tolerance).
        """
        from ..passes_c import cornering_caps

        caps = cornering_caps(self.z0, self.za, self.zb, self.lateral, self.pieces.mu * GRAVITY, self.pieces.kappa, CORNER_MARGIN)
        return caps if caps is not None else self._cornering_caps_numpy()

    def _cornering_caps_numpy(self) -> FloatArray:
        """:meth:`_cornering_caps` in numpy."""
        cap = np.full(len(self.pieces), np.inf)
        lat = np.flatnonzero(self.lateral)
        if len(lat) == 0:
            return cap
        z0, za, zb = self.z0[:, lat], self.za[:, lat], self.zb[:, lat]
        mu_g = self.pieces.mu[lat] * GRAVITY
        # 3 mu g / |kappa| of lateral demand is beyond the wheels' combined capacity.
        top = 3.0 * mu_g / np.abs(self.pieces.kappa[lat])
        for a in (CORNER_MARGIN * mu_g, -CORNER_MARGIN * mu_g):
            base = z0 + za * a
            rows = linear_rows_interval(_ROWS @ base, _ROWS @ zb, np.zeros((len(_ROWS), len(lat))))
            end = line_upper_end(base, zb, np.zeros(len(lat)), np.clip(rows.hi, 0.0, top))
            starts = (rows.lo <= 0.0) & (_margin(base) >= 0.0)
            cap[lat] = np.minimum(cap[lat], np.where(starts, end, 0.0))
        return cap

    # -- the constraint interface ------------------------------------------
    def b_cap(self) -> FloatArray:
        return self.b_corner

    def interval(
        self,
        b: FloatArray,
        piece: IntArray,
        side: Side = "both",
        within: tuple[FloatArray, FloatArray] | None = None,
        near: tuple[FloatArray, FloatArray] | None = None,
    ) -> AccelInterval:
        b = np.asarray(b, dtype=float)
        za, zb = self.za[:, piece], self.zb[:, piece]
        zc = self.z0[:, piece] + zb * b
        still = b <= 0.0
        if np.any(still):
            zc = np.where(still, self.z0_still[:, piece], zc)
            za = np.where(still, self.za_still[:, piece], za)
        out = linear_rows_interval(_ROWS @ zc, _ROWS @ za, _ROWS @ zb)
        lo, hi, dlo, dhi = out.lo.copy(), out.hi.copy(), out.dlo.copy(), out.dhi.copy()
        lat = self.lateral[piece]
        above = lat & (b > self.b_corner[piece])
        lat = lat & ~above
        if np.any(lat):
            i = np.flatnonzero(lat)
            # a = 0 is admissible up to the cornering cap (convexity); start the searches there.
            t_in = np.clip(np.zeros(len(i)), lo[i], hi[i])
            z0_i, za_i, zb_i = zc[:, i], za[:, i], zb[:, i]
            need = (np.full(len(i), np.inf), np.full(len(i), np.inf)) if within is None else (within[1][i], -within[0][i])
            for sign, bound, slope, wanted, reach in (
                (1.0, hi, dhi, side != "lower", need[0]),
                (-1.0, lo, dlo, side != "upper", need[1]),
            ):
                if not wanted:
                    continue
                # The upper end along +a, or the lower end as the upper end along -a; no further
                # than the caller needs (beyond it this limit does not bind).
                rows_end = sign * bound[i]
                far = np.minimum(np.minimum(rows_end, sign * t_in + _FAR), np.maximum(reach, sign * t_in))
                guess = None if near is None else sign * near[0 if sign < 0 else 1][i]
                end = sign * line_upper_end(z0_i, sign * za_i, sign * t_in, far, guess)
                free = (sign * end >= far) & (far < rows_end)
                on_circle = (end != bound[i]) & ~free
                z_end = z0_i + za_i * end
                # g rises into the set: d g/da along +-a is >= 0 at the end; rounding near the highest
                # point can flip it, where the true slope of the end is -+infinity.
                slope_a, slope_b = _margin_slopes(z_end, za_i, zb_i)
                g_a = sign * slope_a
                with np.errstate(divide="ignore", invalid="ignore"):
                    s_end = -sign * slope_b / g_a
                s_end = np.where(g_a < 0, s_end, -sign * _STEEP)
                s_end = np.clip(np.where(np.isnan(s_end), -sign * _STEEP, s_end), -_STEEP, _STEEP)
                slope[i] = np.where(on_circle, s_end, np.where(free, 0.0, slope[i]))
                bound[i] = np.where(free, sign * np.inf, end)
        lo = np.where(above, np.inf, lo)
        hi = np.where(above, -np.inf, hi)
        return AccelInterval(lo, hi, dlo, dhi)

    def usage(self, dense: DenseState) -> FloatArray:
        return friction_use(dense.forces, dense.mu)

    # -- the exact program -------------------------------------------------
    def nlp_params(self, piece: IntArray, still: NDArray[np.bool_] | None = None) -> FloatArray:
        z0, za = self.z0[:, piece], self.za[:, piece]
        if still is not None:
            z0 = np.where(still, self.z0_still[:, piece], z0)
            za = np.where(still, self.za_still[:, piece], za)
        cols = [*z0, *za, *self.zb[:, piece]]
        return np.stack([*cols, self.force_scale[piece]], axis=1)

    def nlp_rows(self, pts: NlpPoints) -> Sequence[Any]:
        p = pts.params
        # Quantities in units of mu m g; the split variable is fy_r in the same units. The circles are
        # written squared, with n_i >= 0 as rows of their own: the same convex set as the cones
        # |(fx, fy_i)| <= mu n_i, with a constant Hessian and no kink at zero force.
        q = [p[:, k] + p[:, 6 + k] * pts.a + p[:, 12 + k] * pts.b for k in range(6)]
        xr, xl, y, nr, nl, nc = q
        yr = pts.aux[:, 0]
        # |(fx, fy_i)| <= mu n_i as quadratic-over-linear rows, convex and smooth where n_i > 0.
        return [
            xr * xr + yr * yr - nr * nr,
            xl * xl + (y - yr) * (y - yr) - nl * nl,
            nr,
            nl,
            nc,
        ]

    def nlp_bounds(self, piece: IntArray) -> Sequence[tuple[FloatArray, FloatArray]]:
        m = len(piece)
        zero, inf = np.zeros(m), np.full(m, np.inf)
        return [(-inf, zero), (-inf, zero), (zero, inf), (zero, inf), (zero, inf)]

    def contains(self, a: FloatArray, b: FloatArray, piece: IntArray, margin: float = 0.0) -> NDArray[np.bool_]:
        """Whether the points (a, b) on pieces ``piece`` lie in the set, with ``margin`` (units of mu m g) to spare."""
        z = self.z0[:, piece] + self.za[:, piece] * a + self.zb[:, piece] * b
        z = np.where(np.asarray(b) <= 0.0, self.z0_still[:, piece] + self.za_still[:, piece] * a, z)
        rows = _ROWS @ z
        return np.all(rows <= -margin, axis=0) & (_margin(z) >= margin)

    def nlp_screen(
        self, a_lo: FloatArray, a_hi: FloatArray, b_hi: FloatArray, piece: IntArray
    ) -> tuple[NDArray[np.bool_], tuple[bool, ...]]:
        # The set is convex: the box lies inside it when its corners do (b = 0 counted twice, see below).
        zero = np.zeros_like(b_hi)
        # b = 0 in both models: at standstill (exactly 0) and just rolling (the tiniest b > 0).
        roll = np.full_like(b_hi, np.finfo(float).tiny)
        corners = [(a_lo, zero), (a_hi, zero), (a_lo, roll), (a_hi, roll), (a_lo, b_hi), (a_hi, b_hi)]
        # All corners in one evaluation, shape (6, M) after the reshape.
        a = np.concatenate([np.broadcast_to(a_c, b_hi.shape) for a_c, _ in corners])
        b = np.concatenate([b_c for _, b_c in corners])
        at = np.tile(piece, len(corners))
        inside = np.all(self.contains(a, b, at, _SCREEN_MARGIN).reshape(len(corners), -1), axis=0)
        n_min = np.min((self.z0[3:, at] + self.za[3:, at] * a + self.zb[3:, at] * b).reshape(3, len(corners), -1), axis=1)
        need = ~inside
        # n_r, n_l >= 0 complete the squared circles; n_c >= 0 keeps the castor down.
        flags = (True, True, *(bool(np.any(need & (n < _SCREEN_MARGIN))) for n in n_min))
        return need, flags

    def nlp_aux_guess(self, a: FloatArray, b: FloatArray, piece: IntArray) -> FloatArray:
        z = self.z0[:, piece] + self.za[:, piece] * a + self.zb[:, piece] * b
        total = np.maximum(z[3] + z[4], 1e-9)
        return (z[2] * z[3] / total)[:, None]
