"""The robot's cornering capacity: its largest steady lateral acceleration, in units of mu g.

A steady turn at axle speed v and radius R (no sideslip, constant speed)
needs the quasi-static forces of :func:`planmpc.quasistatic.wheel_forces` at
(v, a = 0, kappa = 1 / R); the capacity c is the lateral acceleration v^2 / R
at which :func:`planmpc.quasistatic.friction_use` reaches 1, divided by mu g.
It is below the axle's share of the weight (0.75 for the paper robot)
because the castor carries load but no side force and the lateral force at
the axle, behind the CoG, needs a difference of the wheels' traction (about
0.69 for the paper robot). It depends a little on v and mu: the CoG ahead of
the axle swings out with r^2 x_g, and r = a_y / v.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..body import MassProperties
from ..quasistatic import GRAVITY, friction_use, wheel_forces
from ..robot import Robot

FloatArray = NDArray[np.float64]


def cornering_capacity(robot: Robot, props: MassProperties, v: ArrayLike, mu: ArrayLike, iterations: int = 60) -> FloatArray:
    """Largest steady lateral acceleration at speed ``v`` (m/s, > 0) over ``mu g`` (-); ``v`` and ``mu``
    broadcast (any shapes).

    Bisection on the lateral acceleration a_y in (0, 2 mu g], where the friction use rises from 0.
    """
    v = np.asarray(v, dtype=float)
    if not np.all(v > 0):
        raise ValueError(f"expected positive speeds, got {v!r}")
    v, mu = np.broadcast_arrays(v, np.asarray(mu, dtype=float))
    lo = np.zeros(mu.shape)
    hi = np.full(mu.shape, 2.0) * mu * GRAVITY
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        use = friction_use(wheel_forces(robot, props, v, 0.0, mid / (v * v)), mu)
        ok = use <= 1.0
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    return lo / (mu * GRAVITY)
