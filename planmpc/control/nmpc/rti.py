"""Real-time iteration: one linearisation and one OSQP solve per step, warm started.

The cost is exactly quadratic in z, so only the constraints are linearised
(at the previous solution shifted by one stage). One CasADi function,
evaluated through a zero-copy buffer, returns the constraint Jacobian's
non-zeros in OSQP's column order, the constant term of the linearised rows,
the Hessian's upper triangle and the gradient at zero (compiled to C and
cached, like the plant); OSQP is set up once with that sparsity and only its
numbers are updated. The previous solution, primal and dual, moved one stage
ahead, is the linearisation point and the warm start.
"""

from __future__ import annotations

import hashlib
import time

import casadi as ca
import numpy as np
import osqp
import scipy.sparse as sp

from ...dynamics.compile import compiled
from .ocp import Ocp, OcpParams
from .solution import OcpSolution, SolveStatus


class RtiSolver:
    """Solve the :class:`Ocp` by real-time iterations with OSQP.

    Parameters
    ----------
    ocp
        The problem.
    compile
        Compile the linearisation function to C (about 15 s once per robot, limits and
        settings; cached on disk) instead of running it in CasADi's virtual machine
        (about 0.2 ms more per step). ``PLANMPC_NO_COMPILE=1`` also turns it off.
    """

    def __init__(self, ocp: Ocp, compile: bool = True) -> None:
        self.ocp = ocp
        z, p = ocp.z, ocp.p
        jac = ca.jacobian(ocp.g, z)
        hess = ca.triu(ca.hessian(ocp.cost, z)[0])
        grad0 = ca.substitute(ca.gradient(ocp.cost, z), z, ca.DM.zeros(ocp.nz))
        const = ocp.g - ca.mtimes(jac, z)
        self._jac_sp = jac.sparsity()
        self._hess_sp = hess.sparsity()
        # The function bakes the robot, limits and settings in: name it by them, so that the compiled
        # library (cached on disk, see planmpc.dynamics.compile) is found again, and never confused.
        key = hashlib.sha1(repr((ocp.robot, ocp.limits, ocp.settings)).encode()).hexdigest()[:12]
        fn = ca.Function(f"nmpc_rti_{key}", [z, p], [ca.vertcat(*jac.nonzeros()), const, ca.vertcat(*hess.nonzeros()), grad0])
        self._fn = compiled(fn) if compile else fn
        self._buf, self._trigger = self._fn.buffer()
        self._z_in = np.zeros(ocp.nz)
        self._p_in = np.zeros(ocp.np)
        self._jac_nz = np.zeros(self._jac_sp.nnz())
        self._const = np.zeros(ocp.g.shape[0])
        self._hess_nz = np.zeros(self._hess_sp.nnz())
        self._grad = np.zeros(ocp.nz)
        self._buf.set_arg(0, memoryview(self._z_in))
        self._buf.set_arg(1, memoryview(self._p_in))
        for i, out in enumerate((self._jac_nz, self._const, self._hess_nz, self._grad)):
            self._buf.set_res(i, memoryview(out))
        # Constraint matrix: the Jacobian rows, then one identity row per bounded variable.
        bounded = np.flatnonzero(np.isfinite(ocp.lbz) | np.isfinite(ocp.ubz))
        self._bounded = bounded
        ng = ocp.g.shape[0]
        J_pattern = sp.csc_matrix(
            (np.arange(1, self._jac_sp.nnz() + 1, dtype=float), np.array(self._jac_sp.row()), np.array(self._jac_sp.colind())),
            shape=(ng, ocp.nz),
        )
        I_pattern = sp.csc_matrix(
            (-np.ones(len(bounded)), (np.arange(len(bounded)), bounded)), shape=(len(bounded), ocp.nz)
        )
        A = sp.vstack([J_pattern, I_pattern], format="csc")
        A.sort_indices()
        # Where each Jacobian non-zero lands in A's data (tags 1..nnz; identity entries tagged -1).
        tags = A.data.copy()
        self._jac_slots = np.empty(self._jac_sp.nnz(), dtype=np.intp)
        jac_positions = np.flatnonzero(tags > 0)
        self._jac_slots[(tags[jac_positions] - 1).astype(np.intp)] = jac_positions
        self._A_data = np.where(tags > 0, 0.0, 1.0)
        self._A = A
        P = sp.csc_matrix(
            (np.arange(1, self._hess_sp.nnz() + 1, dtype=float), np.array(self._hess_sp.row()), np.array(self._hess_sp.colind())),
            shape=(ocp.nz, ocp.nz),
        )
        P.sort_indices()
        self._hess_slots = np.empty(self._hess_sp.nnz(), dtype=np.intp)
        self._hess_slots[(P.data - 1).astype(np.intp)] = np.arange(len(P.data))
        self._P_data = np.zeros(len(P.data))
        self._lb = np.concatenate([ocp.lbg, ocp.lbz[bounded]])
        self._ub = np.concatenate([ocp.ubg, ocp.ubz[bounded]])
        self._ng = ng
        self._z = None  # linearisation point / warm start
        self._y = None
        self._P = P
        self._solver: osqp.OSQP | None = None  # set up on the first solve, with real numbers
        self._dual_shift = self._shift_map(ocp, bounded)

    @staticmethod
    def _shift_map(ocp: Ocp, bounded: np.ndarray) -> np.ndarray:
        """For each constraint row, the row that held the same constraint one stage later.

        The duals of the previous solve, moved one stage ahead like the primal
        warm start, are then a consistent warm start (the last stage keeps its own).
        """
        from .ocp import N_NONLINEAR, NU, NX

        N, n_eq = ocp.N, ocp.n_eq
        rows = []
        rows.extend(range(NX))  # the initial-state rows
        for k in range(N):
            src = k + 1 if k + 1 < N else k
            rows.extend(NX + NX * src + i for i in range(NX))
        for k in range(N):
            src = k + 1 if k + 1 < N else k
            rows.extend(n_eq + N_NONLINEAR * src + j for j in range(N_NONLINEAR))
        ng = len(rows)
        stride = NX + NU + 1
        position = {int(v): i for i, v in enumerate(bounded)}
        for v in bounded:
            later = int(v) + stride
            rows.append(ng + position.get(later, position[int(v)]))
        return np.asarray(rows, dtype=np.intp)

    def _setup(self, lb: np.ndarray, ub: np.ndarray, grad: np.ndarray) -> None:
        s = self.ocp.settings
        P, A = self._P.copy(), self._A.copy()
        P.data[:] = self._P_data
        A.data[:] = self._A_data
        self._solver = osqp.OSQP()
        # Fixed adaptive-rho interval and iteration cap: solves are deterministic (no timing heuristics).
        self._solver.setup(
            P, grad.copy(), A, lb, ub,
            verbose=False, warm_starting=True, polishing=False, adaptive_rho_interval=25,
            max_iter=s.osqp_max_iter, eps_abs=s.osqp_eps, eps_rel=s.osqp_eps, check_termination=10,
        )

    def reset(self) -> None:
        """Forget the warm start (the next solve linearises at the reference)."""
        self._z, self._y = None, None

    @property
    def last_z(self) -> np.ndarray | None:
        """The last solution vector (None before the first success or after a reset)."""
        return self._z

    def solve(self, params: OcpParams, guess: np.ndarray | None = None) -> OcpSolution:
        """One real-time iteration.

        Parameters
        ----------
        params
            This step's parameters.
        guess
            Linearisation point; default: the previous solution shifted by one
            stage, or the reference on the first call.
        """
        t0 = time.perf_counter()
        ocp = self.ocp
        shift_duals = guess is None and self._z is not None
        if guess is None:
            guess = ocp.shifted(self._z) if self._z is not None else ocp.initial_guess(params)
        return self._iterate(params, guess, shift_duals, t0)

    def _iterate(self, params: OcpParams, guess: np.ndarray, shift_duals: bool, t0: float) -> OcpSolution:
        """One linearisation at ``guess`` and one OSQP solve; updates the warm start on success."""
        ocp = self.ocp
        self._z_in[:] = guess
        self._p_in[:] = params.vector()
        self._trigger()
        self._A_data[self._jac_slots] = self._jac_nz
        self._P_data[self._hess_slots] = self._hess_nz
        grad = self._grad
        lb = self._lb.copy()
        ub = self._ub.copy()
        lb[: self._ng] -= self._const
        ub[: self._ng] -= self._const
        if self._solver is None:
            self._setup(lb, ub, grad)
        else:
            self._solver.update(q=grad, l=lb, u=ub, Px=self._P_data, Ax=self._A_data)
        assert self._solver is not None
        if self._z is not None and self._y is not None:
            self._solver.warm_start(x=guess, y=self._y[self._dual_shift] if shift_duals else self._y)
        res = self._solver.solve(raise_error=False)
        status = res.info.status_val
        solve_ms = 1e3 * (time.perf_counter() - t0)
        # "Solved inaccurate" (tolerances met only loosely) is still a usable RTI step; the linearisation
        # error of one iteration is larger than OSQP's shortfall.
        usable = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
        ok = status in usable and np.all(np.isfinite(res.x))
        if not ok:
            return OcpSolution(SolveStatus.FAILED, None, None, None, solve_ms, int(res.info.iter), str(res.info.status))
        z = np.array(res.x)
        self._z, self._y = z, np.array(res.y)
        x, u, s = ocp.unpack(z)
        return OcpSolution(SolveStatus.OK, x, u, s, solve_ms, int(res.info.iter), str(res.info.status))
