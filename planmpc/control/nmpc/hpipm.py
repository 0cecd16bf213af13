"""HPIPM called directly: the RTI's QP handed to HPIPM's OCP-QP solver in its own stage form.

CasADi ships HPIPM (``libhpipm.so`` beside CasADi's own libraries) and reaches it
through its ``conic`` interface, which converts the sparse QP into HPIPM's stage
blocks on every call. This module calls the same library through ``ctypes``:
the dimensions, the QP, the solution, the solver's arguments and its workspace
are created once; each solve scatters the linearisation's numbers into
preallocated stage blocks with index maps computed once (numpy fancy indexing),
hands them over in one ``d_ocp_qp_set_all`` call, and reads the step back in one
``d_ocp_qp_sol_get_all``.

Measured on the NMPC's QP (20 stages, 7 states, 4 inputs, 6 nonlinear rows per
stage; 325 QPs of the icy-arcs combined run, both routes on the same numbers):
1.54 ms a solve (median) against 1.66 ms through CasADi; of it the scatter
0.12 ms, ``set_all`` 0.04 ms, reading the solution 0.03 ms, and HPIPM's interior
point itself 0.11-0.15 ms an iteration (9 iterations median), most of the time either
way. CasADi's BLASFEO is the generic C build, but a BLASFEO and HPIPM built for the
CPU (AVX2/FMA kernels) solved the same QPs in about the same time (1.30-1.67 against
1.59-1.70 ms a call): at these sizes the kernels are not the cost.

The QP is the one of :mod:`.rti`, in the step ``d`` from the linearisation point:

    min 0.5 d' H d + q' d   s.t.   lbg - g <= J d <= ubg - g,   lbz - z_bar <= d <= ubz - z_bar

HPIPM's form, per stage ``k`` (``dx``, ``du`` the state and input steps):

    dx_{k+1} = A_k dx_k + B_k du_k + b_k,   cost 0.5 [du; dx]' [[R_k, S_k], [S_k', Q_k]] [du; dx] + r_k' du + q_k' dx,
    lg_k <= C_k dx_k + D_k du_k <= ug_k,    box bounds on the bounded entries of dx_k and du_k.

Assumptions, checked when the backend is built (:class:`HpipmUnavailable` otherwise, and
the caller falls back to CasADi's interface): ``z`` is in stage order ``(x_0, u_0, ...,
x_N)``; each stage's constraint rows are its ``nx`` dynamics rows ``x_{k+1} - F(x_k, u_k)``
(so the Jacobian's ``x_{k+1}`` block is the identity, checked numerically) followed by its
nonlinear rows; every Hessian and Jacobian entry lies within one stage. Infinite bounds are
clipped to ``±inf_bound`` as CasADi's interface does (HPIPM slows down when told 1e8).
"""

from __future__ import annotations

import ctypes as C
import os
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .ocp import Ocp

FloatArray = NDArray[np.float64]

#: HPIPM's ``enum hpipm_mode``.
MODES = {"speed_abs": 0, "speed": 1, "balance": 2, "robust": 3}
#: HPIPM's return statuses (``d_ocp_qp_ipm_get_status``).
STATUS = {0: "success", 1: "max iterations", 2: "minimum step length", 3: "NaN in the computations"}


class HpipmUnavailable(RuntimeError):
    """HPIPM's library cannot be loaded, or the QP is not in the stage form this backend assumes."""


_LIBRARY: Any = None


def load_library() -> Any:
    """CasADi's ``libhpipm`` through ctypes (loaded once per process); raises :class:`HpipmUnavailable`."""
    global _LIBRARY
    if _LIBRARY is not None:
        return _LIBRARY
    import casadi

    folder = os.path.dirname(casadi.__file__)
    names = [n for n in ("libhpipm.so", "libhpipm.dylib", "hpipm.dll", "libhpipm.dll") if os.path.exists(os.path.join(folder, n))]
    if not names:
        raise HpipmUnavailable(f"no HPIPM library beside CasADi in {folder}")
    try:
        lib = C.CDLL(os.path.join(folder, names[0]), mode=C.RTLD_GLOBAL)
    except OSError as exc:
        raise HpipmUnavailable(f"cannot load {names[0]}: {exc}") from None
    vp, ip = C.c_void_p, C.c_int
    for name in ("d_ocp_qp_dim", "d_ocp_qp", "d_ocp_qp_sol", "d_ocp_qp_ipm_arg", "d_ocp_qp_ipm_ws"):
        getattr(lib, f"{name}_strsize").restype = C.c_size_t
        getattr(lib, f"{name}_strsize").argtypes = []
    lib.d_ocp_qp_dim_memsize.restype, lib.d_ocp_qp_dim_memsize.argtypes = C.c_size_t, [ip]
    lib.d_ocp_qp_dim_create.argtypes = [ip, vp, vp]
    lib.d_ocp_qp_dim_set_all.argtypes = [vp] * 7
    for name in ("d_ocp_qp", "d_ocp_qp_sol", "d_ocp_qp_ipm_arg"):
        getattr(lib, f"{name}_memsize").restype = C.c_size_t
        getattr(lib, f"{name}_memsize").argtypes = [vp]
        getattr(lib, f"{name}_create").argtypes = [vp, vp, vp]
    lib.d_ocp_qp_ipm_ws_memsize.restype, lib.d_ocp_qp_ipm_ws_memsize.argtypes = C.c_size_t, [vp, vp]
    lib.d_ocp_qp_ipm_ws_create.argtypes = [vp, vp, vp, vp]
    lib.d_ocp_qp_ipm_arg_set_default.argtypes = [ip, vp]
    for name in ("iter_max", "warm_start", "tol_stat", "tol_eq", "tol_ineq", "tol_comp"):
        getattr(lib, f"d_ocp_qp_ipm_arg_set_{name}").argtypes = [vp, vp]
    lib.d_ocp_qp_set_all.argtypes = [vp] * 27
    lib.d_ocp_qp_sol_get_all.argtypes = [vp] * 12
    lib.d_ocp_qp_ipm_solve.argtypes = [vp] * 4
    lib.d_ocp_qp_ipm_get_status.argtypes = [vp, vp]
    lib.d_ocp_qp_ipm_get_iter.argtypes = [vp, vp]
    for fn in (lib.d_ocp_qp_dim_create, lib.d_ocp_qp_dim_set_all, lib.d_ocp_qp_set_all, lib.d_ocp_qp_sol_get_all, lib.d_ocp_qp_ipm_solve):
        fn.restype = None
    _LIBRARY = lib
    return lib


class _Blocks:
    """Per-stage dense blocks stored back to back in one float buffer, and the table of their addresses.

    ``rows[k] x cols[k]`` column-major per stage ``k``; ``pointers`` is the ``double **`` that
    ``d_ocp_qp_set_all`` and ``d_ocp_qp_sol_get_all`` take.
    """

    def __init__(self, sizes: list[int], dtype: Any = np.float64) -> None:
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.intp)
        self.data = np.zeros(max(int(self.offsets[-1]), 1), dtype=dtype)
        base = self.data.ctypes.data
        item = self.data.itemsize
        self.pointers = (C.c_void_p * len(sizes))(*[base + item * int(o) for o in self.offsets[:-1]])


def _buffer(size: int) -> Any:
    """Zeroed memory of ``size`` bytes (HPIPM aligns within the memory it is given: its memsize includes the margin)."""
    return C.create_string_buffer(max(int(size), 1))


class HpipmOcpQp:
    """The RTI's QP solved by HPIPM directly (see the module docstring).

    Parameters
    ----------
    ocp
        The problem (its stage layout, bounds and sizes).
    jac_rows, jac_cols
        Row and column of each non-zero of the constraint Jacobian, in the order of the
        linearisation's ``jac`` vector (shape (nnz_J,) each).
    hess_rows, hess_cols
        The same for the Gauss-Newton Hessian (both triangles), shape (nnz_H,) each.
    jac_sample
        The Jacobian's non-zeros at any point (nnz_J,): the ``x_{k+1}`` entries of the dynamics rows
        must be one there (they are constant).
    mode, iter_max, inf_bound
        HPIPM's mode (:data:`MODES`), iteration cap, and the magnitude infinite bounds are clipped to.
    tolerance
        HPIPM's stationarity, equality, inequality and complementarity tolerances, all four (None: the
        mode's defaults, 1e-8 in ``speed``).
    """

    def __init__(
        self,
        ocp: Ocp,
        jac_rows: NDArray[np.intp],
        jac_cols: NDArray[np.intp],
        hess_rows: NDArray[np.intp],
        hess_cols: NDArray[np.intp],
        jac_sample: FloatArray,
        mode: str = "speed",
        iter_max: int = 50,
        inf_bound: float = 1e3,
        tolerance: float | None = None,
    ) -> None:
        lib = load_library()
        self._lib = lib
        N, nx, nu, ngs = ocp.N, ocp.nx, ocp.nu, ocp.n_nonlinear
        self.inf = float(inf_bound)
        stride = nx + nu
        per = nx + ngs
        if ocp.nz != N * stride + nx or ocp.g.shape[0] != N * per:
            raise HpipmUnavailable("the OCP is not in stage order")
        nxs = [nx] * (N + 1)
        nus = [nu] * N + [0]
        ng = [ngs] * N + [0]
        # Bounded entries of each stage: every state of stage 0 (the initial state is fixed by its bounds),
        # then those with a finite bound in the OCP.
        finite = np.isfinite(ocp.lbz) | np.isfinite(ocp.ubz)
        idxbx = [list(range(nx))] + [[i for i in range(nx) if finite[ocp.ix[k][i]]] for k in range(1, N + 1)]
        idxbu = [[i for i in range(nu) if finite[ocp.iu[k][i]]] for k in range(N)] + [[]]
        nbx = [len(i) for i in idxbx]
        nbu = [len(i) for i in idxbu]

        # --- dimensions, QP, solution, arguments, workspace: created once.
        self._keep: list[Any] = []
        ints = [np.asarray(a, dtype=np.intc) for a in (nxs, nus, nbx, nbu, ng, [0] * (N + 1))]
        self._keep += ints
        self._dim = _buffer(lib.d_ocp_qp_dim_strsize())
        self._keep.append(dim_mem := _buffer(lib.d_ocp_qp_dim_memsize(N)))
        lib.d_ocp_qp_dim_create(N, self._dim, dim_mem)
        lib.d_ocp_qp_dim_set_all(*[a.ctypes.data for a in ints], self._dim)
        self._qp = _buffer(lib.d_ocp_qp_strsize())
        self._keep.append(qp_mem := _buffer(lib.d_ocp_qp_memsize(self._dim)))
        lib.d_ocp_qp_create(self._dim, self._qp, qp_mem)
        self._sol = _buffer(lib.d_ocp_qp_sol_strsize())
        self._keep.append(sol_mem := _buffer(lib.d_ocp_qp_sol_memsize(self._dim)))
        lib.d_ocp_qp_sol_create(self._dim, self._sol, sol_mem)
        self._arg = _buffer(lib.d_ocp_qp_ipm_arg_strsize())
        self._keep.append(arg_mem := _buffer(lib.d_ocp_qp_ipm_arg_memsize(self._dim)))
        lib.d_ocp_qp_ipm_arg_create(self._dim, self._arg, arg_mem)
        lib.d_ocp_qp_ipm_arg_set_default(MODES[mode], self._arg)
        cap, cold = C.c_int(int(iter_max)), C.c_int(0)
        lib.d_ocp_qp_ipm_arg_set_iter_max(C.byref(cap), self._arg)
        lib.d_ocp_qp_ipm_arg_set_warm_start(C.byref(cold), self._arg)
        if tolerance is not None:
            tol = C.c_double(float(tolerance))
            for name in ("stat", "eq", "ineq", "comp"):
                getattr(lib, f"d_ocp_qp_ipm_arg_set_tol_{name}")(C.byref(tol), self._arg)
        self._ws = _buffer(lib.d_ocp_qp_ipm_ws_strsize())
        self._keep.append(ws_mem := _buffer(lib.d_ocp_qp_ipm_ws_memsize(self._dim, self._arg)))
        lib.d_ocp_qp_ipm_ws_create(self._dim, self._arg, self._ws, ws_mem)
        self._status, self._iter = C.c_int(0), C.c_int(0)

        # --- stage blocks and where each of the linearisation's numbers goes.
        K = range(N)
        self.A, self.B, self.b = _Blocks([nx * nx] * N), _Blocks([nx * nu] * N), _Blocks([nx] * N)
        self.Q, self.S, self.R = _Blocks([n * n for n in nxs]), _Blocks([nus[k] * nxs[k] for k in range(N + 1)]), _Blocks([n * n for n in nus])
        self.q, self.r = _Blocks(nxs), _Blocks(nus)
        self.C_, self.D = _Blocks([ng[k] * nxs[k] for k in range(N + 1)]), _Blocks([ng[k] * nus[k] for k in range(N + 1)])
        self.lg, self.ug = _Blocks(ng), _Blocks(ng)
        self.lbx, self.ubx, self.lbu, self.ubu = _Blocks(nbx), _Blocks(nbx), _Blocks(nbu), _Blocks(nbu)
        self.idxbx, self.idxbu = _Blocks(nbx, np.intc), _Blocks(nbu, np.intc)
        for k in range(N + 1):
            self.idxbx.data[self.idxbx.offsets[k] : self.idxbx.offsets[k + 1]] = idxbx[k]
            self.idxbu.data[self.idxbu.offsets[k] : self.idxbu.offsets[k + 1]] = idxbu[k]
        self.ux, self.xx = _Blocks(nus), _Blocks(nxs)  # the solution's inputs and states
        self.pi = _Blocks([nx] * N)
        nb = [nbx[k] + nbu[k] for k in range(N + 1)]
        self.lam = [_Blocks(nb), _Blocks(nb), _Blocks(ng), _Blocks(ng), _Blocks([0] * (N + 1)), _Blocks([0] * (N + 1))]
        self._none = (C.c_void_p * (N + 1))()  # a table of null pointers (the soft-constraint arguments)
        self.idxs_rev = _Blocks([nb[k] + ng[k] for k in range(N + 1)], np.intc)  # no soft constraints: all -1
        self.idxs_rev.data[:] = -1

        def stage_of(v: int) -> tuple[int, str, int]:
            k, i = divmod(int(v), stride)
            return (k, "x", i) if i < nx else (k, "u", i - nx)

        # Where each Jacobian and Hessian non-zero goes: (block, its rows per stage, sign) by the kinds of its
        # row and column. Dynamics rows give -A, -B (and the identity for x_{k+1}, checked, not stored);
        # nonlinear rows give C, D; the Hessian gives Q (x, x), R (u, u) and S (u row, x column); its
        # (x row, u column) entries are S's transpose and are skipped.
        jac_targets = {("dyn", "x"): (self.A, nx, -1.0), ("dyn", "u"): (self.B, nx, -1.0),
                       ("con", "x"): (self.C_, ngs, 1.0), ("con", "u"): (self.D, ngs, 1.0)}
        hess_targets = {("x", "x"): (self.Q, nx, 1.0), ("u", "u"): (self.R, nu, 1.0), ("u", "x"): (self.S, nu, 1.0)}
        jac_entries: dict[tuple[str, str], tuple[list[int], list[int]]] = {key: ([], []) for key in jac_targets}
        hess_entries: dict[tuple[str, str], tuple[list[int], list[int]]] = {key: ([], []) for key in hess_targets}
        ident: list[int] = []
        for j, (row, col) in enumerate(zip(jac_rows, jac_cols)):
            k, i = divmod(int(row), per)
            kc, kind, ic = stage_of(col)
            rows = "dyn" if i < nx else "con"
            if rows == "dyn" and kc == k + 1 and kind == "x":
                if ic != i:
                    raise HpipmUnavailable("a dynamics row couples x_{k+1} beyond the identity")
                ident.append(j)
                continue
            if kc != k:
                raise HpipmUnavailable(f"a {'dynamics' if rows == 'dyn' else 'constraint'} row reaches beyond its stage")
            block, height, _ = jac_targets[(rows, kind)]
            dst, src = jac_entries[(rows, kind)]
            dst.append(int(block.offsets[k]) + ic * height + (i if rows == "dyn" else i - nx))
            src.append(j)
        if len(ident) != N * nx or not np.allclose(jac_sample[ident], 1.0):
            raise HpipmUnavailable("the dynamics rows are not x_{k+1} - F(x_k, u_k)")
        for j, (row, col) in enumerate(zip(hess_rows, hess_cols)):
            kr, kind_r, ir = stage_of(row)
            kc, kind_c, ic = stage_of(col)
            if kr != kc:
                raise HpipmUnavailable("the Hessian couples two stages")
            if (kind_r, kind_c) in hess_targets:
                block, height, _ = hess_targets[(kind_r, kind_c)]
                dst, src = hess_entries[(kind_r, kind_c)]
                dst.append(int(block.offsets[kr]) + ic * height + ir)
                src.append(j)
        as_idx = lambda v: np.asarray(v, dtype=np.intp)  # noqa: E731
        #: (0: from jac, 1: from hess; the block's buffer, destinations, sources, sign): each solve's scatter.
        self._scatter = [
            (which, block.data, as_idx(entries[key][0]), as_idx(entries[key][1]), sign)
            for which, targets, entries in ((0, jac_targets, jac_entries), (1, hess_targets, hess_entries))
            for key, (block, _, sign) in targets.items()
        ]
        # Vectors: gradient, constraint rows and bounds, by their positions in z and g.
        self._q_src = as_idx([ocp.ix[k][i] for k in range(N + 1) for i in range(nx)])
        self._r_src = as_idx([ocp.iu[k][i] for k in K for i in range(nu)])
        self._dyn_rows = as_idx([k * per + i for k in K for i in range(nx)])
        self._ng_rows = as_idx([k * per + nx + i for k in K for i in range(ngs)])
        self._bx_src = as_idx([ocp.ix[k][i] for k in range(N + 1) for i in idxbx[k]])
        self._bu_src = as_idx([ocp.iu[k][i] for k in K for i in idxbu[k]])
        self._set_args = [
            self.A.pointers, self.B.pointers, self.b.pointers, self.Q.pointers, self.S.pointers, self.R.pointers,
            self.q.pointers, self.r.pointers, self.idxbx.pointers, self.lbx.pointers, self.ubx.pointers,
            self.idxbu.pointers, self.lbu.pointers, self.ubu.pointers, self.C_.pointers, self.D.pointers,
            self.lg.pointers, self.ug.pointers, self._none, self._none, self._none, self._none, None, self.idxs_rev.pointers,
            self._none, self._none, self._qp,
        ]
        self._get_args = [self._sol, self.ux.pointers, self.xx.pointers, self._none, self._none, self.pi.pointers,
                          *[lam.pointers for lam in self.lam]]
        self.nz = ocp.nz

    def solve(
        self, jac: FloatArray, g: FloatArray, hess: FloatArray, grad: FloatArray, lbg: FloatArray, ubg: FloatArray,
        lbz_step: FloatArray, ubz_step: FloatArray,
    ) -> tuple[FloatArray, int, int]:
        """Solve one QP; returns the step (nz,), HPIPM's iterations and its status (0: success).

        ``lbg``/``ubg`` are the constraint rows' bounds (ng,); ``lbz_step``/``ubz_step`` the bounds of the
        step (nz,), i.e. ``lbz - z_bar`` and ``ubz - z_bar``.
        """
        inf = self.inf
        numbers = (jac, hess)
        for which, out, dst, src, sign in self._scatter:
            out[dst] = sign * numbers[which][src]
        self.b.data[:] = lbg[self._dyn_rows] - g[self._dyn_rows]
        np.clip(lbg[self._ng_rows] - g[self._ng_rows], -inf, inf, out=self.lg.data[: len(self._ng_rows)])
        np.clip(ubg[self._ng_rows] - g[self._ng_rows], -inf, inf, out=self.ug.data[: len(self._ng_rows)])
        self.q.data[:] = grad[self._q_src]
        self.r.data[: len(self._r_src)] = grad[self._r_src]
        nbx, nbu = len(self._bx_src), len(self._bu_src)
        np.clip(lbz_step[self._bx_src], -inf, inf, out=self.lbx.data[:nbx])
        np.clip(ubz_step[self._bx_src], -inf, inf, out=self.ubx.data[:nbx])
        np.clip(lbz_step[self._bu_src], -inf, inf, out=self.lbu.data[:nbu])
        np.clip(ubz_step[self._bu_src], -inf, inf, out=self.ubu.data[:nbu])
        lib = self._lib
        lib.d_ocp_qp_set_all(*self._set_args)
        lib.d_ocp_qp_ipm_solve(self._qp, self._sol, self._arg, self._ws)
        lib.d_ocp_qp_ipm_get_status(self._ws, C.byref(self._status))
        lib.d_ocp_qp_ipm_get_iter(self._ws, C.byref(self._iter))
        lib.d_ocp_qp_sol_get_all(*self._get_args)
        step = np.empty(self.nz)
        step[self._q_src] = self.xx.data[: len(self._q_src)]  # the gradient's positions are the variables'
        step[self._r_src] = self.ux.data[: len(self._r_src)]
        return step, int(self._iter.value), int(self._status.value)
