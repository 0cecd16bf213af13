"""Motor current and voltage limits: the interval ends against the actuation model."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planmpc.actuation import motor_current, motor_voltage, wheel_torque
from planmpc.loader import load_problem
from planmpc.planning.constraints import MotorCurrent, MotorVoltage
from planmpc.planning.pieces import build_pieces
from planmpc.quasistatic import wheel_forces
from planmpc.robot import Motor

BASE = load_problem("oily-bend")  # the fixed geometry these cases were written for
WEAK = dataclasses.replace(BASE, robot=dataclasses.replace(BASE.robot, motor=Motor(voltage_max=14.0, current_max=5.0)))
PIECES = build_pieces(WEAK)


def motor_state(piece: int, v: float, a: float, coulomb: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Currents and voltages (right, left) from the actuation model; without Coulomb friction if asked."""
    robot = WEAK.robot if coulomb else dataclasses.replace(
        WEAK.robot, motor=dataclasses.replace(WEAK.robot.motor, coulomb_friction=0.0)
    )
    f = wheel_forces(robot, PIECES.props[piece], v, a, PIECES.kappa[piece])
    i, u = [], []
    for fx, w, wd in ((f.fx_r, f.omega_r, f.omega_dot_r), (f.fx_l, f.omega_l, f.omega_dot_l)):
        tau = wheel_torque(robot, fx, w, wd)
        i.append(float(motor_current(robot.motor, tau)))
        u.append(float(motor_voltage(robot.motor, tau, w)))
    return np.array(i), np.array(u)


@pytest.mark.parametrize("limit, index, qmax", [(MotorCurrent, 0, 5.0), (MotorVoltage, 1, 14.0)])
@pytest.mark.parametrize("piece", [0, 1, 3])
@pytest.mark.parametrize("v", [0.3, 1.2, 1.9])
def test_ends_reach_the_limit(limit, index, qmax, piece, v):
    c = limit(WEAK, PIECES)
    iv = c.interval(np.array([v * v]), np.array([piece]))
    hi, lo = float(iv.hi[0]), float(iv.lo[0])
    # Driving: rolling, the wheel at the limit is at q_max; braking: without the Coulomb
    # friction (its value near standstill) the wheel at the limit is at -q_max.
    q_hi = motor_state(piece, v, hi)[index]
    q_lo = motor_state(piece, v, lo, coulomb=False)[index]
    assert np.max(q_hi) == pytest.approx(qmax, rel=1e-9)
    assert np.min(q_lo) == pytest.approx(-qmax, rel=1e-9)
    inside = motor_state(piece, v, 0.5 * (lo + hi))[index]
    assert np.all(np.abs(inside) < qmax)


def test_slopes_follow_the_back_emf():
    c = MotorVoltage(WEAK, PIECES)
    b = np.array([0.5, 1.0, 2.0])
    iv = c.interval(b, np.zeros(3, dtype=int))
    h = 1e-6
    up, dn = c.interval(b + h, np.zeros(3, dtype=int)), c.interval(b - h, np.zeros(3, dtype=int))
    np.testing.assert_allclose(iv.dhi, (up.hi - dn.hi) / (2 * h), rtol=1e-5)
    assert np.all(iv.dhi < 0)  # faster: more back-EMF, less voltage left to accelerate


def test_screening_keeps_rows_only_where_a_motor_can_reach_its_limit():
    piece = np.arange(len(PIECES))
    box = np.full(len(piece), 1.5)
    strong = MotorCurrent(BASE, build_pieces(BASE))
    need, rows = strong.nlp_screen(-box, box, np.full(len(piece), 4.0), piece)
    assert not np.any(need) and not any(rows)
    weak = MotorVoltage(WEAK, PIECES)
    need, rows = weak.nlp_screen(-box, box, np.full(len(piece), 4.0), piece)
    assert np.all(need) and rows[0] and rows[2]  # both wheels' driving side at 2 m/s
