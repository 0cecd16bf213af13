"""The motor limits: armature current (torque) and terminal voltage of both driven wheels.

With the affine model of :mod:`planmpc.planning.pieces`, a motor's current and
voltage are q = c0 + ca a + cb b + cv sqrt(b): linear in a at fixed b (so
the admissible interval is closed-form), and in sqrt(b) through the viscous
friction and the back-EMF (cv > 0 on a wheel rolling forward).

Convexity: the braking side -q <= q_max is convex in (a, b) (-cv sqrt(b) is
convex); the driving side q <= q_max is not (cv sqrt(b) is concave). On a
grid interval (a constant, b linear in s) the driving side can therefore peak
strictly between the two end checks, by at most
cv (sqrt(b1) - sqrt(b0))^2 / (4 (sqrt(b0) + sqrt(b1))), which is far below
the checker's tolerances at the grid sizes used. The exact program imposes
the sqrt(b) term exactly (a nonconvex constraint, which ipopt handles).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from ...actuation import motor_current, motor_voltage
from ..pieces import Affine
from .base import SQRT_EPS, AccelInterval, DenseState, FloatArray, IntArray, NlpPoints, PointConstraint, Side, linear_rows_interval

#: Relative margin of the screening of the exact program's rows.
_SCREEN_MARGIN = 1e-6


def _range_over_box(m: Affine, a_lo: FloatArray, a_hi: FloatArray, b_hi: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Smallest and largest q = c0 + ca a + cb b + cv sqrt(b) over a in [a_lo, a_hi], b in [0, b_hi].

    The coefficients may have any shape that broadcasts with the bounds.
    """
    a_part = np.stack(np.broadcast_arrays(m.ca * a_lo, m.ca * a_hi))
    u_hi = np.sqrt(np.maximum(b_hi, 0.0))
    # In u = sqrt(b) the b part is the parabola cb u^2 + cv u on [0, u_hi]: ends and vertex.
    curved = m.cb != 0
    u_v = np.clip(np.where(curved, -m.cv / (2.0 * np.where(curved, m.cb, 1.0)), 0.0), 0.0, u_hi)
    u = np.stack(np.broadcast_arrays(np.zeros_like(u_v), np.broadcast_to(u_hi, u_v.shape), u_v))
    b_part = m.cb * u * u + m.cv * u
    return m.c0 + a_part.min(axis=0) + b_part.min(axis=0), m.c0 + a_part.max(axis=0) + b_part.max(axis=0)


class _MotorLimit(PointConstraint):
    """|q| <= q_max for both wheels, q affine in (a, b, sqrt b).

    The Coulomb friction's share of q fades to zero near standstill; each side
    of the limit is imposed with the less favourable of the two values, i.e.
    ``q_up = q + max(0, -q_c) <= q_max`` and ``q_lo = q - max(0, q_c) >= -q_max``
    (q_c the share while rolling). Rows of the exact program, per wheel:
    q_up / q_max <= 1 and q_lo / q_max >= -1.
    """

    n_params: ClassVar[int] = 10

    def _models(self) -> tuple[Affine, Affine]:
        raise NotImplementedError

    def _coulomb(self) -> tuple[FloatArray, FloatArray]:
        raise NotImplementedError

    def _limit(self) -> float:
        raise NotImplementedError

    def _sides(self, piece: IntArray) -> list[tuple[Affine, FloatArray, FloatArray]]:
        """Per wheel: the model on ``piece``, and the constant terms of its upper and lower rows."""
        out = []
        for model, qc in zip(self._models(), self._coulomb()):
            m = model.take(piece)
            c = qc[piece]
            out.append((m, m.c0 + np.maximum(0.0, -c), m.c0 - np.maximum(0.0, c)))
        return out

    def interval(
        self,
        b: FloatArray,
        piece: IntArray,
        side: Side = "both",
        within: tuple[FloatArray, FloatArray] | None = None,
        near: tuple[FloatArray, FloatArray] | None = None,
    ) -> AccelInterval:
        b = np.asarray(b, dtype=float)
        root = np.sqrt(np.maximum(b, 0.0) + SQRT_EPS)
        qmax = self._limit()
        c, ca, cb = [], [], []
        for m, c_up, c_lo in self._sides(piece):
            rest = m.cb * b + m.cv * root
            slope = m.cb + 0.5 * m.cv / root
            c += [c_up + rest - qmax, -(c_lo + rest) - qmax]
            ca += [m.ca, -m.ca]
            cb += [slope, -slope]
        return linear_rows_interval(np.array(c), np.array(ca), np.array(cb))

    def nlp_params(self, piece: IntArray, still: NDArray[np.bool_] | None = None) -> FloatArray:
        cols = []
        k = 1.0 / self._limit()
        for m, c_up, c_lo in self._sides(piece):
            cols += [c_up * k, c_lo * k, m.ca * k, m.cb * k, m.cv * k]
        return np.stack(cols, axis=1)

    def nlp_rows(self, pts: NlpPoints) -> Sequence[Any]:
        p = pts.params
        rows = []
        for w in (0, 1):
            rest = p[:, 5 * w + 2] * pts.a + p[:, 5 * w + 3] * pts.b + p[:, 5 * w + 4] * pts.sqrt_b
            rows += [p[:, 5 * w] + rest, p[:, 5 * w + 1] + rest]
        return rows

    def nlp_bounds(self, piece: IntArray) -> Sequence[tuple[FloatArray, FloatArray]]:
        one, inf = np.ones(len(piece)), np.full(len(piece), np.inf)
        return [(-inf, one), (-one, inf), (-inf, one), (-one, inf)]

    def nlp_screen(
        self, a_lo: FloatArray, a_hi: FloatArray, b_hi: FloatArray, piece: IntArray
    ) -> tuple[NDArray[np.bool_], tuple[bool, ...]]:
        k = 1.0 / self._limit()
        # Both wheels' upper and lower rows at once, in the order (up_r, lo_r, up_l, lo_l) on axis 0.
        sides = self._sides(piece)
        rows = Affine(
            np.stack([c for _, c_up, c_lo in sides for c in (c_up, c_lo)]),
            *(np.stack([getattr(m, name) for m, _, _ in sides for _ in (0, 1)]) for name in ("ca", "cb", "cv")),
        ).scaled(k)
        q_min, q_max = _range_over_box(rows, a_lo, a_hi, b_hi)
        upper_rows = np.array([True, False, True, False])[:, None]
        hit = np.where(upper_rows, q_max > 1.0 - _SCREEN_MARGIN, q_min < -1.0 + _SCREEN_MARGIN)
        return np.any(hit, axis=0), tuple(bool(np.any(h)) for h in hit)


class MotorCurrent(_MotorLimit):
    """|i| <= current_max for both motors: the torque limit (driver current limit)."""

    name = "current"

    def _models(self) -> tuple[Affine, Affine]:
        return self.pieces.current

    def _coulomb(self) -> tuple[FloatArray, FloatArray]:
        return self.pieces.coulomb_current

    def _limit(self) -> float:
        return self.problem.robot.motor.current_max

    def usage(self, dense: DenseState) -> FloatArray:
        m = self.problem.robot.motor
        i = np.maximum(np.abs(motor_current(m, dense.torque_r)), np.abs(motor_current(m, dense.torque_l)))
        return i / m.current_max


class MotorVoltage(_MotorLimit):
    """|V| <= voltage_max for both motors (steady state: back-EMF plus the armature's R i)."""

    name = "voltage"

    def _models(self) -> tuple[Affine, Affine]:
        return self.pieces.voltage

    def _coulomb(self) -> tuple[FloatArray, FloatArray]:
        return self.pieces.coulomb_voltage

    def _limit(self) -> float:
        return self.problem.robot.motor.voltage_max

    def usage(self, dense: DenseState) -> FloatArray:
        m = self.problem.robot.motor
        f = dense.forces
        u = np.maximum(
            np.abs(motor_voltage(m, dense.torque_r, f.omega_r)), np.abs(motor_voltage(m, dense.torque_l, f.omega_l))
        )
        return u / m.voltage_max
