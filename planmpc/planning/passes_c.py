"""The fast solver's backward and forward passes compiled from C (``passes.c``, loaded with ctypes).

The numpy passes of :mod:`.reachability` are the reference: they solve each
pass for all nodes at once (Newton's method on the recurrence), which numpy
needs and C does not; ``passes.c`` solves the same discrete problem node by
node, with the same constraint intervals (the caps and boxes folded per
piece, the motor rows and the friction circles written out as in
:mod:`.constraints.motor_limits` and :mod:`.constraints.friction`), and
agrees with them to ~1e-12 in b (tests/test_passes_c.py holds it to 1e-9 in
total time on every bundled problem and 200 random ones).

The compiled passes run when the constraints are the problem's own kinds (any
speed caps and acceleration boxes, at most one friction set and one limit
of each motor kind); a caller's other constraint, ``PLANMPC_NO_COMPILE=1``,
no C compiler, or a case the C code does not settle (an infeasible problem,
whose message the numpy passes word) leave the numpy passes to run. The
library is built once per machine into the compile cache
(:func:`planmpc.native.cached_library`, about 0.3 s) and loaded once per
process. This module imports neither CasADi nor matplotlib (``planmpc plan``
loads it).
"""

from __future__ import annotations

import ctypes
import subprocess
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .. import native
from .constraints import AccelBox, FrictionCircles, MotorCurrent, MotorVoltage, SpeedCap

if TYPE_CHECKING:
    from .reachability import IntervalModel

FloatArray = NDArray[np.float64]

#: The C source (package data beside this module).
SOURCE = Path(__file__).with_name("passes.c")
#: Statuses of ``planmpc_passes`` other than 0 (OK): why the numpy passes were left to run.
STATUS_TEXT = {1: "a node's condition could not be bracketed", 2: "a root did not converge", 3: "the final check failed", 4: "a non-finite value"}


def _notify(message: str) -> None:
    from ..progress import note

    note("compile", message)


#: Called with a one-line message just before the library is compiled (None: silent).
on_compile: Callable[[str], None] | None = _notify

_D = ctypes.POINTER(ctypes.c_double)
#: Compiler flags of ``passes.c``: -O3 (no fast-math, so the same IEEE arithmetic as -O2, the same bits)
#: takes the passes on icy-arcs at N = 2000 from 0.43 to 0.38 ms; a small file, compiled in under a second.
CFLAGS = ("-O3", "-shared", "-fPIC")
_LIBRARY: list[Any] = []  # [the loaded library or None], once per process
_REASON: list[str] = []  # why it is None


def _load() -> Any:
    if native.compiling_disabled():
        _REASON[:] = ["PLANMPC_NO_COMPILE is set"]
        return None
    compiler = native.find_compiler()
    if compiler is None:
        _REASON[:] = ["no C compiler found"]
        return None

    def announce(directory: Path) -> None:
        if on_compile is not None:
            on_compile(f"compiling the planner's passes once, under a second (cached for later runs in {directory})")

    try:
        lib = ctypes.CDLL(str(native.cached_library("planmpc_passes", SOURCE.read_bytes(), compiler, announce=announce, flags=CFLAGS)))
    except (OSError, subprocess.SubprocessError) as exc:
        _REASON[:] = [f"compiling the passes failed ({exc})"]
        warnings.warn(f"compiling the planner's passes failed ({exc}): they run in numpy (slower)", RuntimeWarning, stacklevel=3)
        return None
    i, d, lp = ctypes.c_int, ctypes.c_double, ctypes.POINTER(ctypes.c_long)
    for name, args in (
        ("planmpc_prepare", [i, _D, d, _D]),  # MODEL_ARGS of passes.c: n_pieces and the model's buffer
        ("planmpc_passes", [i, _D, i, ctypes.POINTER(ctypes.c_int), _D, d, d, lp]),
        ("planmpc_cornering_caps", [i, _D, _D, _D, _D, _D, _D, d, _D]),
        ("planmpc_pointmass_passes", [i, _D, _D, _D, _D, d, d, _D, _D]),
    ):
        getattr(lib, name).restype = ctypes.c_int
        getattr(lib, name).argtypes = args
    return lib


def library() -> Any:
    """The loaded library, or None (see :func:`unavailable_reason`); loaded once per process."""
    if not _LIBRARY:
        _LIBRARY.append(_load())
    return _LIBRARY[0]


def unavailable_reason() -> str | None:
    """Why the compiled passes cannot run here (None when they can)."""
    return None if library() is not None else (_REASON[0] if _REASON else "unavailable")


def _ptr(a: NDArray[Any]) -> Any:
    return a.ctypes.data_as(_D)


@dataclass(frozen=True)
class CompiledPasses:
    """Result of the compiled passes.

    Attributes
    ----------
    status : 0 when OK, else a key of :data:`STATUS_TEXT`
    b : squared speeds at the nodes (m^2/s^2), shape (N + 1,) (meaningless unless OK)
    evaluations : interval and friction-margin evaluations
    """

    status: int
    b: FloatArray
    evaluations: int


class CompiledModel:
    """An :class:`~.reachability.IntervalModel`'s per-piece data laid out for ``passes.c``, and its calls.

    Every constraint is evaluated on every piece (the numpy screening only
    skips work, and C needs no skipping).
    """

    def __init__(self, lib: Any, model: IntervalModel) -> None:
        self._lib = lib
        self.model = model
        n_pieces = len(model.constraints[0].pieces)
        friction = [c for c in model._points if isinstance(c, FrictionCircles)]
        self.n_pieces = n_pieces
        box = [np.ascontiguousarray(a, dtype=float) for a in (model._box_cap, model._accel_box.lo, model._accel_box.hi)]
        if friction:
            f = friction[0]
            z = [np.ascontiguousarray(a.T, dtype=float) for a in (f.z0, f.za, f.zb, f.z0_still, f.za_still)]
            flags = [f.lateral.astype(float), np.ascontiguousarray(f.b_corner, dtype=float), np.ones(n_pieces)]
        else:
            z = [np.zeros((n_pieces, 6)) for _ in range(5)]
            flags = [np.zeros(n_pieces), np.full(n_pieces, np.inf), np.zeros(n_pieces)]
        motor = np.zeros((n_pieces, 2, 2, 5))
        q_max = np.ones(2)
        motor_binds = np.zeros((n_pieces, 2))
        pieces = np.arange(n_pieces)
        for k, kind in enumerate((MotorCurrent, MotorVoltage)):
            for c in (c for c in model._points if isinstance(c, kind)):
                q_max[k] = c._limit()
                for w, (m, c_up, c_lo) in enumerate(c._sides(pieces)):
                    motor[:, k, w] = np.stack([c_up, c_lo, m.ca, m.cb, m.cv], axis=1)
                motor_binds[:, k] = 1.0
        # One buffer in the layout of passes.c's model_of (the scratch space last).
        self._data = np.concatenate([*box, *(a.ravel() for a in z), *flags, motor.ravel(), q_max, motor_binds.ravel(), np.empty(6 * n_pieces + 7)])
        self._pointer = _ptr(self._data)

    def prepare(self, tiny: float = 1e-9) -> tuple[int, FloatArray]:
        """(-1, piece caps) when every piece admits an acceleration at standstill, else (that piece, -)."""
        cap = np.empty(self.n_pieces)
        status = int(self._lib.planmpc_prepare(self.n_pieces, self._pointer, tiny, _ptr(cap)))
        return status, cap

    def passes(self, node_cap: FloatArray, b_start: float, b_end: float) -> CompiledPasses:
        """Both passes and the final check."""
        grid = self.model.grid
        n = grid.n
        piece = np.ascontiguousarray(grid.piece, dtype=np.intc)
        buffer = np.concatenate([grid.ds, node_cap, np.empty(2 * n + 2)])  # ds, node_cap, x, b (passes.c)
        counts = np.zeros(2, dtype=np.int_)
        status = self._lib.planmpc_passes(
            self.n_pieces,
            self._pointer,
            n,
            piece.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
            _ptr(buffer),
            b_start,
            b_end,
            counts.ctypes.data_as(ctypes.POINTER(ctypes.c_long)),
        )
        b = buffer[3 * n + 2 :].copy()
        return CompiledPasses(int(status), b, int(counts[0]))


def applicable(model: IntervalModel) -> bool:
    """Whether ``passes.c`` knows every constraint of ``model`` (the caps and boxes, one friction set, the motors)."""
    kinds: list[type] = [type(c) for c in model._points]
    if any(not isinstance(c, (SpeedCap, AccelBox)) for c in model._simple):
        return False
    return all(k in (FrictionCircles, MotorCurrent, MotorVoltage) for k in kinds) and len(kinds) == len(set(kinds))


def compiled_model(model: IntervalModel) -> CompiledModel | None:
    """The model for ``passes.c``; None when the library is unavailable or the model not :func:`applicable`."""
    lib = library()
    if lib is None or not applicable(model):
        return None
    return CompiledModel(lib, model)


def cornering_caps(
    z0: FloatArray, za: FloatArray, zb: FloatArray, lateral: NDArray[np.bool_], mu_g: FloatArray, kappa: FloatArray, margin: float
) -> FloatArray | None:
    """The friction set's cornering caps (m^2/s^2) per piece, as ``FrictionCircles._cornering_caps``; None without the library.

    ``z0``, ``za``, ``zb`` (6, P) in units of mu m g; ``mu_g`` (P,) mu g (m/s^2); ``kappa`` (P,) (1/m).
    """
    lib = library()
    if lib is None:
        return None
    n = len(kappa)
    arrays = [np.ascontiguousarray(a.T, dtype=float) for a in (z0, za, zb)]
    arrays += [np.ascontiguousarray(a, dtype=float) for a in (lateral, mu_g, kappa)]
    cap = np.empty(n)
    lib.planmpc_cornering_caps(n, *map(_ptr, arrays), margin, _ptr(cap))
    return cap


def pointmass_passes(kappa: FloatArray, mu_g: FloatArray, ds: FloatArray, node_cap: FloatArray, b_start: float, b_end: float) -> FloatArray:
    """The limit row's passes: a point mass with the friction circle a^2 + (kappa b)^2 <= (mu g)^2.

    ``kappa`` (1/m), ``mu_g`` (m/s^2) and ``ds`` (m) per interval, shape (N,);
    ``node_cap`` (N + 1,) the caps on b (m^2/s^2), below the cornering speed.
    Returns b at the nodes (N + 1,). Raises RuntimeError when the library is unavailable.
    """
    lib = library()
    if lib is None:
        raise RuntimeError(f"the compiled passes are unavailable: {unavailable_reason()}")
    n = len(ds)
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (kappa, mu_g, ds, node_cap)]
    x, b = np.empty(n + 1), np.empty(n + 1)
    lib.planmpc_pointmass_passes(n, *map(_ptr, arrays), b_start, b_end, _ptr(x), _ptr(b))
    return b
