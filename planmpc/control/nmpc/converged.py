"""Converged NMPC solves: ipopt on the nonlinear problem, and the Opti + ipopt baseline.

:class:`IpoptSolver` builds one ``nlpsol`` for the :class:`~.ocp.Ocp` (exact
Hessian, parameters for everything that changes) and warm starts it from the
previous solution. :class:`OptiBaseline` writes the same OCP the
straightforward way, with ``casadi.Opti``, for the benchmark's baseline.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from .ocp import Ocp
from .solution import OcpSolution, SolveStatus

_IPOPT_OPTS = {
    "print_time": False,
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "ipopt.tol": 1e-6,
    "ipopt.acceptable_tol": 1e-4,
    "ipopt.warm_start_init_point": "yes",
    "ipopt.mu_init": 1e-3,
}


def _start(ocp: Ocp, last: np.ndarray | None, guess: np.ndarray | None, x0: np.ndarray) -> np.ndarray:
    """The caller's guess, else the last solution shifted by one stage; its first state at ``x0``."""
    if guess is None:
        if last is None:
            raise ValueError("the first solve needs a guess")
        guess = ocp.shifted(last)
    guess = guess.copy()
    guess[ocp.ix[0]] = x0
    return guess


class IpoptSolver:
    """Solve the :class:`Ocp` to convergence with ipopt, warm started."""

    def __init__(self, ocp: Ocp) -> None:
        self.ocp = ocp
        nlp = {"x": ocp.z, "p": ocp.p, "f": ocp.cost, "g": ocp.g}
        self._solver = ca.nlpsol("nmpc_ipopt", "ipopt", nlp, {**_IPOPT_OPTS, "ipopt.max_iter": ocp.settings.ipopt_max_iter})
        self._z: np.ndarray | None = None
        self._lam_g: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the warm start."""
        self._z = self._lam_g = None

    @property
    def last_z(self) -> np.ndarray | None:
        """The last solution vector (None before the first success or after a reset)."""
        return self._z

    def solve(self, p: np.ndarray, x0: np.ndarray, guess: np.ndarray | None = None, v_min: float | None = None) -> OcpSolution:
        """Solve to convergence (or the iteration cap) from ``guess`` (default: the last solution shifted);
        ``v_min`` replaces the settings' lowest speed (None: keep it)."""
        ocp = self.ocp
        t0 = time.perf_counter()
        guess = _start(ocp, self._z, guess, x0)
        lbz, ubz = ocp.bounds(x0, v_min)
        args = dict(x0=guess, p=p, lbx=lbz, ubx=ubz, lbg=ocp.lbg, ubg=ocp.ubg)
        if self._lam_g is not None:
            args["lam_g0"] = self._lam_g
        res = self._solver(**args)
        stats = self._solver.stats()
        solve_ms = 1e3 * (time.perf_counter() - t0)
        z = np.array(res["x"]).ravel()
        ok = stats["success"] or stats["return_status"] in ("Solved_To_Acceptable_Level",)
        if not ok or not np.all(np.isfinite(z)):
            return OcpSolution(SolveStatus.FAILED, None, None, None, solve_ms, int(stats.get("iter_count", 0)), stats["return_status"])
        self._z, self._lam_g = z, np.array(res["lam_g"]).ravel()
        x, u, s = ocp.unpack(z)
        return OcpSolution(SolveStatus.OK, x, u, s, solve_ms, int(stats.get("iter_count", 0)), stats["return_status"])


class OptiBaseline:
    """The same OCP written with ``casadi.Opti``: the straightforward implementation, for benchmarks."""

    def __init__(self, ocp: Ocp) -> None:
        self.ocp = ocp
        N = ocp.N
        opti = ca.Opti()
        X = opti.variable(ocp.nx, N + 1)
        U = opti.variable(ocp.nu, N)
        P = opti.parameter(ocp.np)
        X0 = opti.parameter(ocp.nx)
        z = []
        for k in range(N):
            z += [X[:, k], U[:, k]]
        z.append(X[:, N])
        zz = ca.vertcat(*z)
        sub = ca.Function("sub", [ocp.z, ocp.p], [ocp.cost, ocp.g])
        cost, g = sub(zz, P)
        opti.minimize(cost)
        opti.subject_to(opti.bounded(ca.DM(ocp.lbg), g, ca.DM(ocp.ubg)))
        lbz, ubz = ocp.lbz, ocp.ubz
        speeds = ocp.ix[1:, 3]
        finite = np.isfinite(lbz) | np.isfinite(ubz)
        finite[speeds] = False
        idx = np.flatnonzero(finite)
        opti.subject_to(opti.bounded(ca.DM(lbz[idx]), zz[idx.tolist()], ca.DM(ubz[idx])))
        v_low = opti.parameter()  # the lowest speed, a parameter: the tracker may widen it (backing up to the goal)
        opti.subject_to(opti.bounded(v_low, zz[speeds.tolist()], ca.DM(ubz[speeds])))
        opti.subject_to(X[:, 0] == X0)
        opti.solver("ipopt", {**_IPOPT_OPTS, "ipopt.max_iter": ocp.settings.ipopt_max_iter})
        self._opti, self._X, self._U, self._P, self._X0, self._zz, self._v_low = opti, X, U, P, X0, zz, v_low
        self._z: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the warm start."""
        self._z = None

    @property
    def last_z(self) -> np.ndarray | None:
        """The last solution vector (None before the first success or after a reset)."""
        return self._z

    def solve(self, p: np.ndarray, x0: np.ndarray, guess: np.ndarray | None = None, v_min: float | None = None) -> OcpSolution:
        """Solve with Opti (set_value, set_initial, solve), as one would write it by hand; ``v_min`` replaces
        the settings' lowest speed (None: keep it). The bounds are the settings' otherwise: not widened to what
        the stages can reach from ``x0`` as :meth:`.ocp.Ocp.bounds` does for the other solvers (the baseline
        keeps the straightforward formulation)."""
        ocp = self.ocp
        t0 = time.perf_counter()
        guess = _start(ocp, self._z, guess, x0)
        self._opti.set_value(self._v_low, ocp.settings.v_min if v_min is None else v_min)
        self._opti.set_value(self._P, p)
        self._opti.set_value(self._X0, x0)
        self._opti.set_initial(self._zz, guess)
        try:
            sol = self._opti.solve()
        except RuntimeError as exc:
            return OcpSolution(SolveStatus.FAILED, None, None, None, 1e3 * (time.perf_counter() - t0), 0, str(exc)[:80])
        z = np.array(sol.value(self._zz)).ravel()
        self._z = z
        x, u, s = ocp.unpack(z)
        stats = sol.stats()
        return OcpSolution(SolveStatus.OK, x, u, s, 1e3 * (time.perf_counter() - t0), int(stats.get("iter_count", 0)), stats["return_status"])
