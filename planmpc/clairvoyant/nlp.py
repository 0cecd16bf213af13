"""What the robot and point-mass programs share: RK4 along s, ipopt's settings, the cache of built programs.

CasADi is imported by this module and the two programs only.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .window import BoundOptions

FloatArray = NDArray[np.float64]


def rk4(f: Callable[[Any], Any], x: Any, h: Any) -> Any:
    """One classical Runge-Kutta step of dx/ds = f(x) over h."""
    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def ipopt_solver(name: str, nlp: dict[str, Any], options: BoundOptions) -> Any:
    """``casadi.nlpsol`` with ipopt (MUMPS), silent."""
    opts = {
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.tol": options.tol,
        "ipopt.constr_viol_tol": options.tol,
        "ipopt.max_iter": options.max_iter,
        "ipopt.linear_solver": "mumps",
        "ipopt.mu_strategy": options.mu_strategy,
        "show_eval_warnings": False,
    }
    return ca.nlpsol(name, "ipopt", nlp, opts)


@dataclass(frozen=True)
class Program:
    """A built program: the solver, its sizes and how long building took."""

    solver: Any
    n: int
    build_ms: float


class ProgramCache:
    """Programs by structure key, built on first use; the oldest is dropped beyond ``size``."""

    def __init__(self, build: Callable[..., Any], size: int = 16) -> None:
        self._build = build
        self._size = size
        self._programs: OrderedDict[Hashable, Program] = OrderedDict()

    def get(self, key: Hashable, *args: Any) -> tuple[Program, bool]:
        """The program for ``key`` (built from ``args`` if new) and whether this call built it."""
        if key in self._programs:
            self._programs.move_to_end(key)
            return self._programs[key], False
        t0 = time.perf_counter()
        solver, n = self._build(*args)
        prog = Program(solver, n, 1e3 * (time.perf_counter() - t0))
        while len(self._programs) >= self._size:
            self._programs.popitem(last=False)
        self._programs[key] = prog
        return prog, True

    def clear(self) -> None:
        """Forget every program."""
        self._programs.clear()


@dataclass(frozen=True)
class Solution:
    """The raw outcome of one ipopt call."""

    success: bool
    status: str
    x: FloatArray
    iterations: int
    solve_ms: float


def solve(prog: Program, **kwargs: FloatArray) -> Solution:
    """Call the program's solver with x0, p, lbx, ubx, lbg, ubg."""
    t0 = time.perf_counter()
    sol = prog.solver(**kwargs)
    ms = 1e3 * (time.perf_counter() - t0)
    stats = prog.solver.stats()
    return Solution(
        bool(stats.get("success", False)),
        str(stats.get("return_status", "")),
        np.asarray(sol["x"], dtype=float).ravel(),
        int(stats.get("iter_count", 0)),
        ms,
    )
