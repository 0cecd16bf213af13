"""The path cut into pieces of constant physics, and the affine traction and motor model on each.

A *piece* is a stretch of arc length on which the curvature (one section), the
friction coefficient (one surface patch or the floor) and the carried loads
are constant. Every planner grid contains all piece boundaries, so each grid
interval lies in exactly one piece.

Affine model
------------
On a piece, with path speed v, b = v^2 and path acceleration a, every
quantity of the quasi-static model (:mod:`planmpc.quasistatic`) is affine in
(a, b): the wheel forces fx_r, fx_l, the lateral force fy and the normal loads
n_r, n_l, n_c. The motor currents and voltages (:mod:`planmpc.actuation`) add
terms linear in the wheel speed, i.e. in v = sqrt(b) (viscous friction,
back-EMF). So every quantity is written

    q(a, b) = c0 + ca a + cb b + cv sqrt(b)

and the coefficients are *measured* from the project's models by evaluating
them at a few (v, a) points (no second copy of the physics). Assumptions made
here:

- dkappa/ds = 0 inside a piece (line-arc paths);
- v > 0: the castor's rolling-resistance direction and the Coulomb friction
  sign(omega) take their moving values. The models blend both to zero near
  standstill (below about 1 mm/s); for the castor the difference is far below
  every tolerance used here but at standstill itself, so the forces at
  b = 0 are kept as :attr:`Pieces.forces_still`; for the Coulomb friction it is kept as
  :attr:`Pieces.coulomb_current` / :attr:`Pieces.coulomb_voltage`, the part of
  the motor current / voltage that may be missing near standstill, so that the
  motor limits can be imposed for both values;
- the inner wheel's rolling direction, sign(1 - |kappa| T / 2), is fixed on
  a piece (it is: kappa is constant).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..actuation import motor_current, motor_voltage, wheel_torque
from ..body import MassProperties, load_events
from ..problem import Problem
from ..quasistatic import wheel_forces

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Piece boundaries closer than this (m) are merged.
MERGE_TOL = 1e-9
#: Names of the affine force quantities, in :attr:`Pieces.forces`.
FORCE_NAMES = ("fx_r", "fx_l", "fy", "n_r", "n_l", "n_c")


@dataclass(frozen=True)
class Affine:
    """Coefficients of q(a, b) = c0 + ca a + cb b + cv sqrt(b), each of shape (P,) (one per piece)."""

    c0: FloatArray
    ca: FloatArray
    cb: FloatArray
    cv: FloatArray

    def take(self, idx: IntArray) -> Affine:
        """The coefficients gathered at piece indices ``idx`` (any shape)."""
        return Affine(self.c0[idx], self.ca[idx], self.cb[idx], self.cv[idx])

    def scaled(self, factor: FloatArray | float) -> Affine:
        """All coefficients times ``factor``."""
        return Affine(self.c0 * factor, self.ca * factor, self.cb * factor, self.cv * factor)

    def __call__(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """Evaluate at accelerations ``a`` and squared speeds ``b`` (shapes broadcast with the coefficients)."""
        return self.c0 + self.ca * a + self.cb * b + self.cv * np.sqrt(np.maximum(b, 0.0))


@dataclass(frozen=True)
class Pieces:
    """Piecewise-constant physics along a problem's path; arrays of shape (P,).

    Attributes
    ----------
    start, end : arc-length interval of each piece (m)
    section : index of the path section holding each piece
    kappa : signed curvature (1/m)
    mu : friction coefficient (-)
    props : mass properties with the loads on board, one per piece
    forces : affine (a, b) model of each of :data:`FORCE_NAMES` (N) while rolling; ``cv`` is zero
    forces_still : the same at standstill (b = 0), where the castor's rolling resistance vanishes;
        ``cb`` and ``cv`` are zero
    current : affine model of the right / left motor current (A), a pair
    voltage : affine model of the right / left motor voltage (V), a pair
    wheel_gain : right / left wheel angular velocity per path speed, (1 +- kappa T/2) / R_t (rad/m), a pair
    coulomb_current, coulomb_voltage : the Coulomb friction's share of each motor's current (A) and
        voltage (V) while rolling (included in ``current`` / ``voltage``; zero at standstill), pairs
    """

    start: FloatArray
    end: FloatArray
    section: IntArray
    kappa: FloatArray
    mu: FloatArray
    props: tuple[MassProperties, ...]
    forces: dict[str, Affine]
    forces_still: dict[str, Affine]
    current: tuple[Affine, Affine]
    voltage: tuple[Affine, Affine]
    wheel_gain: tuple[FloatArray, FloatArray]
    coulomb_current: tuple[FloatArray, FloatArray]
    coulomb_voltage: tuple[FloatArray, FloatArray]

    def __len__(self) -> int:
        return len(self.start)

    @property
    def length(self) -> FloatArray:
        """Piece lengths (m), shape (P,)."""
        return self.end - self.start

    def index(self, s: FloatArray) -> IntArray:
        """Piece holding each arc length ``s`` (m); the later piece at a boundary."""
        idx = np.searchsorted(self.start, np.asarray(s, dtype=float), side="right") - 1
        return np.clip(idx, 0, len(self.start) - 1)


def breakpoints(problem: Problem) -> FloatArray:
    """Sorted arc lengths (m) where the physics may change: sections, patches, load events, the ends."""
    length = problem.path.length
    cuts = [*problem.path.boundaries, *problem.surface.breakpoints(), *load_events(problem.loads)]
    # np.sort, not np.unique: the merge below drops the duplicates too, and np.unique's first call
    # imports numpy.ma (40-70 ms of a fresh `planmpc plan`).
    s = np.sort(np.clip(np.asarray(cuts, dtype=float), 0.0, length))
    keep = np.concatenate([[True], np.diff(s) > MERGE_TOL])
    s = s[keep]
    s[-1] = length
    if s[0] != 0.0:
        s = np.concatenate([[0.0], s])
    return s


def build_pieces(problem: Problem) -> Pieces:
    """Cut ``problem``'s path into pieces and fit the affine models on each."""
    s = breakpoints(problem)
    start, end = s[:-1], s[1:]
    mid = 0.5 * (start + end)
    path = problem.path
    section = path.section_index(mid)
    kappa = path.curvatures[section]
    mu = problem.surface.mu_at_s(mid)
    props = tuple(problem.mass_properties_at(float(m)) for m in mid)
    robot = problem.robot
    half = 0.5 * robot.track
    gain_r = (1.0 + kappa * half) / robot.wheel_radius
    gain_l = (1.0 - kappa * half) / robot.wheel_radius

    n = len(start)
    names = (*FORCE_NAMES, "i_r", "i_l", "u_r", "u_l")
    n_forces = len(FORCE_NAMES)
    coeffs = np.zeros((len(names), 4, n))  # (quantities, c0 ca cb cv, pieces)
    still = np.zeros((n_forces, 4, n))
    with_sqrt = (np.arange(len(names)) >= n_forces)[:, None]
    # Every (v, a) sample in one evaluation: rows of (samples, pieces) arrays (elementwise, so the
    # same numbers as one evaluation per sample).
    grid_va = ((1.0, 0.0), (2.0, 0.0), (3.0, 0.0), (1.0, 1.0), (0.0, 0.0), (0.0, 1.0))
    v_s = np.array([v for v, _ in grid_va])[:, None]
    a_s = np.array([a for _, a in grid_va])[:, None]
    # One vectorised evaluation per distinct set of mass properties (usually one to three).
    for p in sorted(set(props), key=props.index):
        sel = np.flatnonzero([q == p for q in props])
        k = kappa[sel]
        shape = (len(grid_va), len(k))
        f = wheel_forces(robot, p, v_s, a_s, k[None, :])
        q = np.empty((len(names), *shape))  # (quantities, samples, pieces)
        for row, name in enumerate(FORCE_NAMES):
            q[row] = getattr(f, name)
        for side, fx, w, wd in ((0, f.fx_r, f.omega_r, f.omega_dot_r), (1, f.fx_l, f.omega_l, f.omega_dot_l)):
            tau = wheel_torque(robot, fx, w, wd)
            q[n_forces + side] = motor_current(robot.motor, tau)
            q[n_forces + 2 + side] = motor_voltage(robot.motor, tau, w)
        # The fits of :func:`_fit` for every quantity at once, rows of (quantities, pieces) arrays.
        q1, q2, q3, q11 = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
        cb = np.where(with_sqrt, 0.5 * (q3 - 2.0 * q2 + q1), (q2 - q1) / 3.0)
        cv = np.where(with_sqrt, (q2 - q1) - 3.0 * cb, 0.0)
        coeffs[:, :, sel] = np.stack((q1 - cb - cv, q11 - q1, cb, cv), axis=1)
        still[:, 0, sel] = q[:n_forces, 4]  # (v, a) = (0, 0)
        still[:, 1, sel] = q[:n_forces, 5] - q[:n_forces, 4]  # (0, 1) - (0, 0)
    affine = {name: Affine(*coeffs[row]) for row, name in enumerate(names)}
    # Coulomb friction torque with the sign of each wheel's rolling direction.
    tau_c = [robot.motor.coulomb_friction * np.sign(g) for g in (gain_r, gain_l)]
    forces = {name: affine[name] for name in FORCE_NAMES}
    return Pieces(
        start=start,
        end=end,
        section=section,
        kappa=kappa,
        mu=mu,
        props=props,
        forces=forces,
        forces_still={name: Affine(*still[row]) for row, name in enumerate(FORCE_NAMES)},
        current=(affine["i_r"], affine["i_l"]),
        voltage=(affine["u_r"], affine["u_l"]),
        wheel_gain=(gain_r, gain_l),
        coulomb_current=(motor_current(robot.motor, tau_c[0]), motor_current(robot.motor, tau_c[1])),
        coulomb_voltage=(motor_voltage(robot.motor, tau_c[0], 0.0), motor_voltage(robot.motor, tau_c[1], 0.0)),
    )
