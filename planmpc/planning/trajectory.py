"""The one trajectory type: a speed profile along a path, sampled in time or arc length.

Every profile (heuristic, ruckig, optimal) is stored the same way: a chain of
segments of constant jerk in arc length,
``s(t) = s0 + v0 dt + a0 dt^2 / 2 + j dt^3 / 6`` for ``dt`` in [0, T]. Constant
acceleration profiles have ``j = 0``. The path turns s into poses; curvature
turns speed into yaw rate; track and wheel radius turn them into wheel speeds.

Conventions: SI units; yaw rate CCW positive, ``omega = v kappa``; the yaw
acceleration ``alpha = a kappa`` excludes the steps at curvature jumps (a
line-arc junction steps ``omega`` by ``v (kappa_after - kappa_before)``;
:meth:`Trajectory.omega_steps` reports them). Wheel angular velocities:
``omega_r = (v + omega T/2) / R_t`` and ``omega_l = (v - omega T/2) / R_t``.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path as FilePath

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geometry import Path

FloatArray = NDArray[np.float64]

#: The sample's quantities :meth:`Trajectory.to_csv` writes, in order (:class:`TrajectorySample` fields).
CSV_COLUMNS = ("t", "s", "v", "a", "jerk", "x", "y", "heading", "curvature", "omega", "alpha", "omega_r", "omega_l")
#: The SI unit of each column, as its CSV header name carries it (``heading`` -> ``heading_rad``).
CSV_UNITS = {
    "t": "s", "s": "m", "v": "m_per_s", "a": "m_per_s2", "jerk": "m_per_s3", "x": "m", "y": "m", "heading": "rad",
    "curvature": "per_m", "omega": "rad_per_s", "alpha": "rad_per_s2", "omega_r": "rad_per_s", "omega_l": "rad_per_s",
}
#: The header of :meth:`Trajectory.to_csv`: each quantity's name with its unit.
CSV_HEADER = tuple(f"{name}_{CSV_UNITS[name]}" for name in CSV_COLUMNS)


@dataclass(frozen=True)
class TrajectorySample:
    """A trajectory sampled at times ``t``; every array has the shape of ``t``.

    Attributes
    ----------
    t : time (s)
    s, v, a, jerk : arc length (m), speed (m/s), acceleration (m/s^2), jerk (m/s^3)
    x, y, heading : pose of the reference point (m, m, rad unwrapped)
    curvature : path curvature (1/m)
    omega, alpha : yaw rate (rad/s) and yaw acceleration (rad/s^2, steps excluded)
    omega_r, omega_l : right / left wheel angular velocity (rad/s)
    """

    t: FloatArray
    s: FloatArray
    v: FloatArray
    a: FloatArray
    jerk: FloatArray
    x: FloatArray
    y: FloatArray
    heading: FloatArray
    curvature: FloatArray
    omega: FloatArray
    alpha: FloatArray
    omega_r: FloatArray
    omega_l: FloatArray

    def column(self, name: str) -> FloatArray:
        """One column by its CSV name."""
        return getattr(self, name)


@dataclass(frozen=True)
class Trajectory:
    """A speed profile along ``path`` as constant-jerk segments.

    Parameters
    ----------
    path
        The geometric path.
    track, wheel_radius
        Robot geometry for the wheel speeds (m).
    t0, duration_k, s0, v0, a0, jerk
        Per segment, shape (K,): start time (s), duration (s), and arc
        length (m), speed (m/s), acceleration (m/s^2) at its start, and its
        constant jerk (m/s^3). Segments are contiguous in time; speeds must be
        non-negative, so s(t) never decreases.
    """

    path: Path
    track: float
    wheel_radius: float
    t0: FloatArray
    duration_k: FloatArray
    s0: FloatArray
    v0: FloatArray
    a0: FloatArray
    jerk: FloatArray
    _s_end: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        arrays = {}
        for name in ("t0", "duration_k", "s0", "v0", "a0", "jerk"):
            arr = np.array(getattr(self, name), dtype=float)  # a private, read-only copy
            arr.setflags(write=False)
            arrays[name] = arr
            object.__setattr__(self, name, arr)
        shape = arrays["t0"].shape
        if len(shape) != 1 or shape[0] == 0 or any(a.shape != shape for a in arrays.values()):
            raise ValueError("segment arrays must share one shape (K,), K >= 1")
        T, s0 = arrays["duration_k"], arrays["s0"]
        s_end = s0 + T * (arrays["v0"] + T * (arrays["a0"] / 2 + T * arrays["jerk"] / 6))
        s_end.setflags(write=False)
        object.__setattr__(self, "_s_end", s_end)
        if T.min() < 0 or arrays["v0"].min() < -1e-9:
            raise ValueError("segment durations and speeds must be non-negative")
        # Segments must not straddle a section boundary (curvature is constant on each).
        tol = 1e-9 * max(1.0, self.path.length)
        b = self.path.boundaries
        sec = self.path.section_index(0.5 * (s0 + s_end))
        bad = (s0 < b[sec] - tol) | (s_end > b[sec + 1] + tol)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise ValueError(f"segment {k} (s {arrays['s0'][k]:.6g} to {s_end[k]:.6g} m) straddles a section boundary")

    @staticmethod
    def from_constant_acceleration(
        path: Path, track: float, wheel_radius: float, s0: ArrayLike, v0: ArrayLike, v1: ArrayLike, durations: ArrayLike
    ) -> Trajectory:
        """Segments of constant acceleration from (s0, v0) to speed v1 in the given durations (s)."""
        s0 = np.asarray(s0, dtype=float)
        v0 = np.asarray(v0, dtype=float)
        v1 = np.asarray(v1, dtype=float)
        T = np.asarray(durations, dtype=float)
        a0 = np.divide(v1 - v0, T, out=np.zeros_like(T), where=T > 0)
        t0 = np.zeros_like(T)
        np.cumsum(T[:-1], out=t0[1:])
        return Trajectory(path, track, wheel_radius, t0, T, s0, v0, a0, np.zeros_like(T))

    # -- summary -----------------------------------------------------------
    @property
    def duration(self) -> float:
        """Total time (s)."""
        return float(self.t0[-1] + self.duration_k[-1])

    @property
    def length(self) -> float:
        """Arc length covered (m)."""
        return float(self._s_end[-1] - self.s0[0])

    @property
    def segment_end_s(self) -> FloatArray:
        """Arc length at the end of each segment (m), shape (K,)."""
        return self._s_end

    def __len__(self) -> int:
        return len(self.t0)

    # -- evaluation --------------------------------------------------------
    def _kinematics(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(s, v, a, jerk) at times t (clipped to [0, duration])."""
        t = np.clip(t, 0.0, self.duration)
        k = np.clip(np.searchsorted(self.t0, t, side="right") - 1, 0, len(self.t0) - 1)
        dt = np.minimum(t - self.t0[k], self.duration_k[k])
        j = self.jerk[k]
        a0 = self.a0[k]
        v0 = self.v0[k]
        s = self.s0[k] + dt * (v0 + dt * (a0 / 2 + dt * j / 6))
        v = v0 + dt * (a0 + dt * j / 2)
        a = a0 + dt * j
        return s, np.maximum(v, 0.0), a, j

    def at_time(self, t: ArrayLike) -> TrajectorySample:
        """Sample at times ``t`` (s, any shape; clipped to [0, duration])."""
        t = np.asarray(t, dtype=float)
        s, v, a, j = self._kinematics(t)
        return self._sample(np.clip(t, 0.0, self.duration), s, v, a, j)

    def time_at_s(self, s: ArrayLike) -> FloatArray:
        """First time (s) at which the profile reaches arc length ``s`` (m, clipped to the path)."""
        s = np.clip(np.asarray(s, dtype=float), self.s0[0], self._s_end[-1])
        k = np.clip(np.searchsorted(self._s_end, s, side="left"), 0, len(self.t0) - 1)
        ds = np.maximum(s - self.s0[k], 0.0)
        v0, a0, j, T = self.v0[k], self.a0[k], self.jerk[k], self.duration_k[k]
        # Constant acceleration: the stable root of v0 dt + a0 dt^2 / 2 = ds.
        disc = np.sqrt(np.maximum(v0 * v0 + 2 * a0 * ds, 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            dt = np.where(ds > 0, 2 * ds / (v0 + disc), 0.0)
        dt = np.where(np.isfinite(dt), np.minimum(dt, T), T)
        jerky = j != 0
        if np.any(jerky):
            # Constant jerk: bisection on the monotone cubic within the segment.
            lo = np.zeros_like(ds)
            hi = T.copy()
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                f = mid * (v0 + mid * (a0 / 2 + mid * j / 6)) - ds
                lo = np.where(f < 0, mid, lo)
                hi = np.where(f < 0, hi, mid)
            dt = np.where(jerky, 0.5 * (lo + hi), dt)
        return self.t0[k] + dt

    def at_s(self, s: ArrayLike) -> TrajectorySample:
        """Sample where the profile first reaches arc lengths ``s`` (m)."""
        return self.at_time(self.time_at_s(s))

    def sample(self, dt: float = 0.01) -> TrajectorySample:
        """Sample every ``dt`` seconds from 0 to the end (the end included)."""
        if not dt > 0:
            raise ValueError(f"dt must be positive, got {dt!r}")
        n = int(np.floor(self.duration / dt + 1e-9))
        t = np.arange(n + 1) * dt
        if t[-1] < self.duration - 1e-12:
            t = np.append(t, self.duration)
        return self.at_time(t)

    def _sample(self, t: FloatArray, s: FloatArray, v: FloatArray, a: FloatArray, j: FloatArray) -> TrajectorySample:
        pts = self.path.at(s)
        omega = v * pts.curvature
        half = 0.5 * self.track
        return TrajectorySample(
            t=t,
            s=s,
            v=v,
            a=a,
            jerk=j,
            x=pts.x,
            y=pts.y,
            heading=pts.heading,
            curvature=pts.curvature,
            omega=omega,
            alpha=a * pts.curvature,
            omega_r=(v + omega * half) / self.wheel_radius,
            omega_l=(v - omega * half) / self.wheel_radius,
        )

    # -- derived reports ---------------------------------------------------
    def omega_steps(self) -> FloatArray:
        """Yaw-rate jump (rad/s) at each interior section junction, shape (n - 1,)."""
        b = self.path.boundaries[1:-1]
        if len(b) == 0:
            return np.zeros(0)
        v = self.at_s(b).v
        k = self.path.curvatures
        return v * (k[1:] - k[:-1])

    def extrema(self) -> dict[str, float]:
        """Largest |v|, |a|, |omega|, |alpha|, |jerk| along the profile.

        Exact: per segment the curvature is constant (segments never straddle a
        section boundary), the acceleration is linear, and the speed peaks at an
        end or where the acceleration crosses zero.
        """
        T, v0, a0, j = self.duration_k, self.v0, self.a0, self.jerk
        a1 = a0 + j * T
        v1 = v0 + a0 * T + j * T * T / 2
        with np.errstate(divide="ignore", invalid="ignore"):
            tz = np.where(j != 0, -a0 / np.where(j != 0, j, 1.0), -1.0)
        inside = (tz > 0) & (tz < T)
        vz = np.where(inside, v0 + a0 * tz + j * tz * tz / 2, 0.0)
        v_seg = np.max(np.abs(np.stack([v0, v1, vz])), axis=0)
        a_seg = np.maximum(np.abs(a0), np.abs(a1))
        kappa = np.abs(self.segment_curvature)
        return {
            "v": float(np.max(v_seg)),
            "a": float(np.max(a_seg)),
            "omega": float(np.max(kappa * v_seg)),
            "alpha": float(np.max(kappa * a_seg)),
            "jerk": float(np.max(np.abs(j))),
        }

    @property
    def segment_curvature(self) -> FloatArray:
        """Path curvature (1/m) on each segment, shape (K,)."""
        return self.path.curvatures[self.segment_section]

    @property
    def segment_section(self) -> NDArray[np.intp]:
        """Index of the path section each segment lies on, shape (K,)."""
        return self.path.section_index(0.5 * (self.s0 + self._s_end))

    def to_csv(self, file: str | FilePath, dt: float = 0.01) -> FilePath:
        """Write the trajectory sampled every ``dt`` s: a header :data:`CSV_HEADER` (names with units), 9 digits.

        The file is written under a temporary name and renamed when complete
        (:func:`planmpc.files.atomic_open`): an interrupted write leaves the
        old file or none.
        """
        from ..files import atomic_open

        sample = self.sample(dt)
        file = FilePath(file)
        with atomic_open(file, "w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh)
            writer.writerow(CSV_HEADER)
            cols = [sample.column(c) for c in CSV_COLUMNS]
            for row in zip(*cols):
                writer.writerow([f"{x:.9g}" for x in row])
        return file
