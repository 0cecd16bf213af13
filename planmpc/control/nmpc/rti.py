"""Real-time iteration: one Gauss-Newton linearisation and one QP solve per step.

Each step linearises the OCP at the previous solution moved one stage ahead
(z_bar) and solves the QP in the step ``d = z - z_bar``:

    min 0.5 d' H d + q' d   s.t.   lbg - g(z_bar) <= J d <= ubg - g(z_bar),   lbz - z_bar <= d <= ubz - z_bar

with the Gauss-Newton Hessian ``H = J_r' J_r`` of the cost's residuals (always
positive semi-definite, and the exact Hessian of the quadratic parts),
``q = J_r' r + grad(linear cost)`` and ``J`` the constraints' Jacobian. The
initial state is fixed by its bounds. One CasADi function, evaluated through
a zero-copy buffer, returns J's and H's non-zeros, g and q (compiled to C and
cached, like the plant).

QP solvers (:class:`QpSolver`):

- ``hpipm`` (the default): HPIPM's interior point method for optimal control
  QPs, called directly on its stage form (:mod:`.hpipm`), which exploits the
  stage structure (the OCP's variables and constraints are in stage order and
  every cost and constraint term lies within one stage); about ten iterations
  whatever the active set, so its time hardly varies, and it stays robust
  when the friction belief drops and the previous solution is far from
  feasible. Where CasADi's HPIPM library cannot be loaded, the same solver
  through CasADi's interface;
- ``hpipm-casadi``: the same HPIPM through CasADi's ``conic`` interface, which
  rebuilds the stage blocks from the sparse QP on every call (1.66 ms a solve
  on the NMPC's QP against 1.54 ms called directly: most of either is HPIPM's
  own iterations, see :mod:`.hpipm`);
- ``osqp``: OSQP's ADMM on the same QP, set up once with the sparsity and
  updated with the numbers, warm started with the previous duals moved one
  stage ahead; it needs hundreds of iterations when the friction rows become
  active;
- any other CasADi ``conic`` plugin that takes sparse QPs (``daqp``,
  ``proxqp``, ``qpoases``, ``piqp``), for comparison.
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from collections import OrderedDict
from dataclasses import dataclass
from enum import Enum
from typing import Any

import casadi as ca
import numpy as np
import osqp
import scipy.sparse as sp

from ...dynamics.compile import compiled
from .hpipm import STATUS, HpipmOcpQp, HpipmUnavailable
from .ocp import Ocp
from .solution import OcpSolution, SolveStatus

#: What HPIPM is given for an infinite bound: the QP is in the step from the linearisation point, whose
#: variables and rows are of order one, and HPIPM slows down (and stalls) when told 1e8.
CONIC_INF = 1e3


class QpSolver(str, Enum):
    """The QP solver of one real-time iteration."""

    HPIPM = "hpipm"
    HPIPM_CASADI = "hpipm-casadi"
    OSQP = "osqp"
    DAQP = "daqp"
    PROXQP = "proxqp"
    QPOASES = "qpoases"
    PIQP = "piqp"


@dataclass(frozen=True)
class _LinearisationFunction:
    """The function from (z_bar, p) to the QP's numbers and its sparsities, shared by every solver of one OCP."""

    fn: Any
    jac_sp: Any
    hess_sp: Any
    constraints: Any  # (z_bar, p) -> g alone: a fifth of the full function's work, for judging a step


#: Linearisation functions built in this process, by OCP and form (building one takes the symbolic
#: Jacobians, a fraction of a second, and loading its compiled library): a sweep worker runs many
#: scenarios of one robot and builds it once.
_FUNCTIONS: OrderedDict[tuple[Ocp, bool, bool], _LinearisationFunction] = OrderedDict()
_FUNCTIONS_KEPT = 8


def _linearisation_function(ocp: Ocp, upper: bool, compile: bool) -> _LinearisationFunction:
    key = (ocp, upper, compile)  # an OCP hashes by identity
    hit = _FUNCTIONS.get(key)
    if hit is not None:
        _FUNCTIONS.move_to_end(key)
        return hit
    z, p = ocp.z, ocp.p
    jac = ca.jacobian(ocp.g, z)
    jr = ca.jacobian(ocp.residuals, z)
    hess = ca.mtimes(jr.T, jr)
    if upper:
        hess = ca.triu(hess)
    grad = ca.mtimes(jr.T, ocp.residuals) + ca.gradient(ocp.linear_cost, z)
    # The function bakes the robot, limits and settings in: name it by them, so that the compiled
    # library (cached on disk, see planmpc.dynamics.compile) is found again, and never confused.
    # The QP solver does not enter the function (only ``upper`` does): leave it out of the name.
    settings = dataclasses.replace(ocp.settings, qp_solver="")
    name = hashlib.sha1(repr((type(ocp).__name__, upper, ocp.robot, ocp.limits, settings)).encode()).hexdigest()[:12]
    fn = ca.Function(f"nmpc_rti_{name}", [z, p], [ca.vertcat(*jac.nonzeros()), ocp.g, ca.vertcat(*hess.nonzeros()), grad])
    gfn = ca.Function(f"nmpc_rtig_{name}", [z, p], [ocp.g])
    built = _LinearisationFunction(
        compiled(fn, "the NMPC's linearisation", 10) if compile else fn, jac.sparsity(), hess.sparsity(),
        compiled(gfn, "the NMPC's constraints", 3) if compile else gfn,
    )
    _FUNCTIONS[key] = built
    while len(_FUNCTIONS) > _FUNCTIONS_KEPT:
        _FUNCTIONS.popitem(last=False)
    return built


class _Linearisation:
    """The compiled function from (z_bar, p) to the QP's numbers, bound to preallocated arrays."""

    def __init__(self, ocp: Ocp, upper: bool, compile: bool) -> None:
        shared = _linearisation_function(ocp, upper, compile)
        self.fn, self.jac_sp, self.hess_sp = shared.fn, shared.jac_sp, shared.hess_sp
        self._buf, self._trigger = self.fn.buffer()
        self.z = np.zeros(ocp.nz)
        self.p = np.zeros(ocp.np)
        self.jac = np.zeros(self.jac_sp.nnz())
        self.g = np.zeros(ocp.g.shape[0])
        self.hess = np.zeros(self.hess_sp.nnz())
        self.grad = np.zeros(ocp.nz)
        self._buf.set_arg(0, self.z.data)
        self._buf.set_arg(1, self.p.data)
        for i, out in enumerate((self.jac, self.g, self.hess, self.grad)):
            self._buf.set_res(i, out.data)
        self._gbuf, self._gtrigger = shared.constraints.buffer()
        self._gbuf.set_arg(0, self.z.data)
        self._gbuf.set_arg(1, self.p.data)
        self._gbuf.set_res(0, self.g.data)

    def __call__(self, z: np.ndarray, p: np.ndarray) -> None:
        """Evaluate everything at ``(z, p)``: J's and H's non-zeros, g and the gradient."""
        self.z[:] = z
        self.p[:] = p
        self._trigger()

    def constraints(self, z: np.ndarray, p: np.ndarray) -> None:
        """Evaluate g alone at ``(z, p)`` (J, H and the gradient keep their last values: stale until the next call)."""
        self.z[:] = z
        self.p[:] = p
        self._gtrigger()


class RtiSolver:
    """Solve the :class:`Ocp` by real-time iterations.

    Parameters
    ----------
    ocp
        The problem.
    qp
        The QP solver (HPIPM by default).
    compile
        Compile the linearisation function to C (about 10-20 s once per robot, limits and
        settings; cached on disk) instead of running it in CasADi's virtual machine
        (slower per step). ``PLANMPC_NO_COMPILE=1`` also turns it off.
    """

    def __init__(self, ocp: Ocp, qp: QpSolver | str = QpSolver.HPIPM, compile: bool = True) -> None:
        self.ocp = ocp
        self.qp = QpSolver(qp)
        self._lin = _Linearisation(ocp, upper=self.qp is QpSolver.OSQP, compile=compile)
        self._z: np.ndarray | None = None  # the last solution
        per = ocp.nx + ocp.n_nonlinear  # rows per stage: dynamics, then friction (2), currents, voltages
        self._judged = np.array([k * per + j for k in range(ocp.N) for j in range(ocp.nx + 2)])
        self._ipopt: Any = None
        self.converged_steps = 0  # steps solved to convergence because the linearisation was far off
        self._backend: _OsqpBackend | _ConicBackend | _HpipmBackend
        if self.qp is QpSolver.OSQP:
            self._backend = _OsqpBackend(ocp, self._lin)
        elif self.qp is QpSolver.HPIPM:
            try:
                self._backend = _HpipmBackend(ocp, self._lin)
            except HpipmUnavailable:
                self._backend = _ConicBackend(ocp, self._lin, QpSolver.HPIPM_CASADI)
        else:
            self._backend = _ConicBackend(ocp, self._lin, self.qp)

    def reset(self) -> None:
        """Forget the warm start (the next solve linearises at the caller's guess)."""
        self._z = None
        self._backend.reset()

    @property
    def last_z(self) -> np.ndarray | None:
        """The last solution vector (None before the first success or after a reset)."""
        return self._z

    def solve(self, p: np.ndarray, x0: np.ndarray, guess: np.ndarray | None = None, v_min: float | None = None) -> OcpSolution:
        """One real-time iteration.

        Parameters
        ----------
        p
            This step's parameter vector (see :attr:`Ocp.layout`).
        x0
            The initial state (nx,).
        guess
            Linearisation point; default: the previous solution shifted by one
            stage. Required on the first call and after :meth:`reset`.
        v_min
            The lowest speed (m/s) on every stage in place of the settings' ``v_min`` (None: keep it).
        """
        t0 = time.perf_counter()
        ocp = self.ocp
        shift = guess is None and self._z is not None
        if guess is None:
            if self._z is None:
                raise ValueError("the first RTI solve needs a guess")
            guess = ocp.shifted(self._z)
        z = guess.copy()
        z[ocp.ix[0]] = x0
        lbz, ubz = ocp.bounds(x0, v_min)
        settings = ocp.settings
        iterations, message, ok = 0, "", False
        # One iteration normally; more (up to rti_max_iterations) only while the solution's nonlinear
        # constraints are still far from what the linearisation promised, e.g. right after the friction
        # belief dropped and the previous solution is far from feasible.
        for k in range(max(1, settings.rti_max_iterations)):
            if k > 0:
                self._lin.constraints(z, p)
                if self._violation() <= settings.rti_violation:
                    break
            self._lin(z, p)
            step, its, message, ok = self._backend.solve(z, lbz, ubz, shift and k == 0)
            iterations += its
            if not ok or not np.all(np.isfinite(step)):
                ok = False
                break
            z = z + step
        if ok and settings.rti_converge_violation > 0:
            self._lin.constraints(z, p)  # the violation at the solution, not at the last linearisation point
        if ok and settings.rti_converge_violation > 0 and self._violation() > settings.rti_converge_violation:
            # The linearisation is far from the truth (the belief dropped and the previous plan is far from
            # feasible): a step taken from it would promise what the floor cannot give. Solve this one to
            # convergence instead (rare: the RTI goes on from its solution at the next step).
            sol = self._nlp().solve(p, x0, z, v_min)
            self.converged_steps += 1
            if sol.ok and sol.x is not None and sol.u is not None:
                z = ocp.pack(sol.x, sol.u)
                iterations += sol.iterations
                message = f"converged ({sol.message})"
        solve_ms = 1e3 * (time.perf_counter() - t0)
        if not ok:
            return OcpSolution(SolveStatus.FAILED, None, None, None, solve_ms, iterations, message)
        self._z = z
        x, u, s = ocp.unpack(z)
        return OcpSolution(SolveStatus.OK, x, u, s, solve_ms, iterations, message)

    def _nlp(self) -> Any:
        """The converged solver of the same OCP, built on first use."""
        if self._ipopt is None:
            from .converged import IpoptSolver

            self._ipopt = IpoptSolver(self.ocp)
        return self._ipopt

    def _violation(self) -> float:
        """The largest violation of the friction rows (in friction use squared, less the slack) and of the
        dynamics (m, rad, m/s) at the last linearisation point; the motor rows (amperes, volts) are not judged."""
        g = self._lin.g[self._judged]
        return float(max(np.max(g - self.ocp.ubg[self._judged]), np.max(self.ocp.lbg[self._judged] - g), 0.0))


class _OsqpBackend:
    """OSQP, set up once with the sparsity; the constraint matrix is J over one identity row per bounded variable."""

    def __init__(self, ocp: Ocp, lin: _Linearisation) -> None:
        self.ocp, self.lin = ocp, lin
        bounded = np.flatnonzero(np.isfinite(ocp.lbz) | np.isfinite(ocp.ubz) | np.isin(np.arange(ocp.nz), ocp.ix[0]))
        self._bounded = bounded
        ng = ocp.g.shape[0]
        jsp = lin.jac_sp
        J_pattern = sp.csc_matrix(
            (np.arange(1, jsp.nnz() + 1, dtype=float), np.array(jsp.row()), np.array(jsp.colind())), shape=(ng, ocp.nz)
        )
        I_pattern = sp.csc_matrix((-np.ones(len(bounded)), (np.arange(len(bounded)), bounded)), shape=(len(bounded), ocp.nz))
        A = sp.vstack([J_pattern, I_pattern], format="csc")
        A.sort_indices()
        # Where each Jacobian non-zero lands in A's data (tags 1..nnz; identity entries tagged -1).
        tags = A.data.copy()
        self._jac_slots = np.empty(jsp.nnz(), dtype=np.intp)
        positions = np.flatnonzero(tags > 0)
        self._jac_slots[(tags[positions] - 1).astype(np.intp)] = positions
        self._A_data = np.where(tags > 0, 0.0, 1.0)
        self._A = A
        hsp = lin.hess_sp
        P = sp.csc_matrix(
            (np.arange(1, hsp.nnz() + 1, dtype=float), np.array(hsp.row()), np.array(hsp.colind())), shape=(ocp.nz, ocp.nz)
        )
        P.sort_indices()
        self._hess_slots = np.empty(hsp.nnz(), dtype=np.intp)
        self._hess_slots[(P.data - 1).astype(np.intp)] = np.arange(len(P.data))
        self._P_data = np.zeros(len(P.data))
        self._P = P
        self._ng = ng
        self._solver: osqp.OSQP | None = None
        self._y: np.ndarray | None = None
        self._dual_shift = self._shift_map(ocp, bounded)

    @staticmethod
    def _shift_map(ocp: Ocp, bounded: np.ndarray) -> np.ndarray:
        """For each constraint row, the row that held the same constraint one stage later (the last stage keeps its own)."""
        per = ocp.nx + ocp.n_nonlinear
        rows = [min(k + 1, ocp.N - 1) * per + j for k in range(ocp.N) for j in range(per)]
        stride = ocp.nx + ocp.nu
        position = {int(v): i for i, v in enumerate(bounded)}
        ng = len(rows)
        for v in bounded:
            rows.append(ng + position.get(int(v) + stride, position[int(v)]))
        return np.asarray(rows, dtype=np.intp)

    def reset(self) -> None:
        self._y = None

    def solve(self, guess: np.ndarray, lbz: np.ndarray, ubz: np.ndarray, shift: bool) -> tuple[np.ndarray, int, str, bool]:
        lin, b = self.lin, self._bounded
        self._A_data[self._jac_slots] = lin.jac
        self._P_data[self._hess_slots] = lin.hess
        lb = np.concatenate([self.ocp.lbg - lin.g, lbz[b] - guess[b]])
        ub = np.concatenate([self.ocp.ubg - lin.g, ubz[b] - guess[b]])
        if self._solver is None:
            s = self.ocp.settings
            P, A = self._P.copy(), self._A.copy()
            P.data[:] = self._P_data
            A.data[:] = self._A_data
            self._solver = osqp.OSQP()
            # Fixed adaptive-rho interval and iteration cap: solves are deterministic (no timing heuristics).
            self._solver.setup(
                P, lin.grad.copy(), A, lb, ub,
                verbose=False, warm_starting=True, polishing=False, adaptive_rho_interval=25,
                max_iter=s.osqp_max_iter, eps_abs=s.osqp_eps, eps_rel=s.osqp_eps, check_termination=10,
            )
        else:
            self._solver.update(q=lin.grad, l=lb, u=ub, Px=self._P_data, Ax=self._A_data)
        if self._y is not None:
            self._solver.warm_start(x=np.zeros(self.ocp.nz), y=self._y[self._dual_shift] if shift else self._y)
        res = self._solver.solve(raise_error=False)
        # "Solved inaccurate" (tolerances met only loosely) is still a usable RTI step; the linearisation
        # error of one iteration is larger than OSQP's shortfall.
        ok = res.info.status_val in (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
        if ok:
            self._y = np.array(res.y)
        return np.array(res.x), int(res.info.iter), str(res.info.status), bool(ok)


class _ConicBackend:
    """A CasADi ``conic`` QP solver, called through a zero-copy buffer."""

    def __init__(self, ocp: Ocp, lin: _Linearisation, qp: QpSolver) -> None:
        self.ocp, self.lin = ocp, lin
        N = ocp.N
        opts: dict[str, Any] = {"error_on_fail": False}
        plugin = "hpipm" if qp is QpSolver.HPIPM_CASADI else qp.value
        if qp is QpSolver.HPIPM_CASADI:
            opts.update(
                N=N,
                nx=[ocp.nx] * (N + 1),
                nu=[ocp.nu] * N + [0],
                ng=[ocp.n_nonlinear] * N + [0],
                inf=CONIC_INF,
                hpipm={"mode": "speed", "iter_max": ocp.settings.qp_max_iter, "warm_start": 0}
                # CasADi's names of HPIPM's tol_stat, tol_eq, tol_ineq and tol_comp
                | ({} if (tol := ocp.settings.qp_tolerance) is None else {f"res_{k}_max": tol for k in "gbdm"}),
            )
        elif qp is QpSolver.QPOASES:
            opts.update(printLevel="none", sparse=True)
        elif qp is QpSolver.PROXQP:
            opts.update(proxqp={"max_iter": ocp.settings.qp_max_iter})
        self.fn = ca.conic(f"nmpc_qp_{plugin}", plugin, {"h": lin.hess_sp, "a": lin.jac_sp}, opts)
        self._inf = CONIC_INF if qp is QpSolver.HPIPM_CASADI else np.inf
        nz, ng = ocp.nz, ocp.g.shape[0]
        self._lba, self._uba = np.zeros(ng), np.zeros(ng)
        self._lbx, self._ubx = np.zeros(nz), np.zeros(nz)
        self._x = np.zeros(nz)
        self._cost = np.zeros(1)
        self._lam_a, self._lam_x = np.zeros(ng), np.zeros(nz)
        inputs = {
            "h": lin.hess, "g": lin.grad, "a": lin.jac, "lba": self._lba, "uba": self._uba, "lbx": self._lbx, "ubx": self._ubx,
            "x0": np.zeros(nz), "lam_x0": np.zeros(nz), "lam_a0": np.zeros(ng), "q": np.zeros(0), "p": np.zeros(0),
        }
        outputs = {"x": self._x, "cost": self._cost, "lam_a": self._lam_a, "lam_x": self._lam_x}
        self._args = [inputs[self.fn.name_in(i)].data for i in range(self.fn.n_in())]
        self._res = [outputs[self.fn.name_out(i)].data for i in range(self.fn.n_out())]

    def _call(self) -> dict[str, Any]:
        """Evaluate through a fresh zero-copy buffer (a buffer kept across calls carries stale state of CasADi's
        HPIPM interface into the next solve: found by comparing against ordinary calls); returns the stats."""
        buf, trigger = self.fn.buffer()
        for i, view in enumerate(self._args):
            buf.set_arg(i, view)
        for i, view in enumerate(self._res):
            buf.set_res(i, view)
        trigger()
        return buf.stats()

    def reset(self) -> None:
        """Nothing is carried between solves."""

    def solve(self, guess: np.ndarray, lbz: np.ndarray, ubz: np.ndarray, shift: bool) -> tuple[np.ndarray, int, str, bool]:
        ocp, lin, inf = self.ocp, self.lin, self._inf
        np.clip(ocp.lbg - lin.g, -inf, inf, out=self._lba)
        np.clip(ocp.ubg - lin.g, -inf, inf, out=self._uba)
        np.clip(lbz - guess, -inf, inf, out=self._lbx)
        np.clip(ubz - guess, -inf, inf, out=self._ubx)
        stats = self._call()
        ok = bool(stats.get("success", False))
        return self._x.copy(), int(stats.get("iter_count", -1)), str(stats.get("return_status", "")), ok


class _HpipmBackend:
    """HPIPM called directly on the QP's stage form (:class:`.hpipm.HpipmOcpQp`); nothing carried between solves."""

    def __init__(self, ocp: Ocp, lin: _Linearisation) -> None:
        self.ocp, self.lin = ocp, lin
        jsp, hsp = lin.jac_sp, lin.hess_sp
        jac_rows, jac_cols = (np.asarray(v, dtype=np.intp) for v in jsp.get_triplet())
        hess_rows, hess_cols = (np.asarray(v, dtype=np.intp) for v in hsp.get_triplet())
        lin(np.zeros(ocp.nz), np.zeros(ocp.np))  # any point: the identity blocks are constant
        self.qp = HpipmOcpQp(
            ocp, jac_rows, jac_cols, hess_rows, hess_cols, lin.jac.copy(),
            mode="speed", iter_max=ocp.settings.qp_max_iter, inf_bound=CONIC_INF, tolerance=ocp.settings.qp_tolerance,
        )

    def reset(self) -> None:
        """Nothing is carried between solves."""

    def solve(self, guess: np.ndarray, lbz: np.ndarray, ubz: np.ndarray, shift: bool) -> tuple[np.ndarray, int, str, bool]:
        lin, ocp = self.lin, self.ocp
        step, iterations, status = self.qp.solve(lin.jac, lin.g, lin.hess, lin.grad, ocp.lbg, ocp.ubg, lbz - guess, ubz - guess)
        return step, iterations, STATUS.get(status, f"status {status}"), status == 0
