"""What one NMPC solve is told about the path and the plan ahead: the path window and the speed preference.

- :func:`path_window`: the path ahead of the robot's progress as the OCP's
  path parameters: an anchor behind every curvature jump it lists (where the
  smoothed heading is exact), and the jumps within the look-ahead.
- :func:`speed_preference`: the plan's speed and accelerations at the times
  it would be at, counted from the time at which it reaches the robot's
  progress (so a robot that fell behind is led on at the planned speeds for
  where it is, never chased by a clock).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ...geometry import Path
from ...planning.trajectory import Trajectory
from .ocp import JUNCTION_WIDTH, JUNCTIONS

FloatArray = NDArray[np.float64]

#: The anchor lies this many junction widths behind the first jump listed (the smoothing's reach).
ANCHOR_WIDTHS = 8.0
#: Placeholder position (m past the anchor) of unused junction slots.
FAR = 1e4


@dataclass(frozen=True)
class PathWindow:
    """The OCP's path parameters.

    Attributes
    ----------
    path : (s_a, heading at s_a, curvature at s_a): the anchor (m, rad, 1/m)
    junction_s, junction_dkappa : positions (m) and curvature jumps (1/m) of the next JUNCTIONS junctions
    """

    path: FloatArray
    junction_s: FloatArray
    junction_dkappa: FloatArray


def path_window(path: Path, s: float, look_ahead: float) -> PathWindow:
    """The path parameters for a robot at progress ``s`` (m), listing the jumps up to ``look_ahead`` (m) ahead.

    Headings are the path's own, unwrapped along it (:meth:`planmpc.geometry.Path.at`).
    """
    bounds = path.boundaries
    curv = path.curvatures
    margin = ANCHOR_WIDTHS * JUNCTION_WIDTH
    # Junctions (interior boundaries with a curvature jump) from just behind s to the look-ahead.
    inner = np.arange(1, len(bounds) - 1)
    jumps = curv[inner] - curv[inner - 1]
    pick = inner[(bounds[inner] > s - margin) & (bounds[inner] <= s + look_ahead) & (jumps != 0.0)][:JUNCTIONS]
    s_a = min(s, float(bounds[pick[0]]) if pick.size else s) - margin
    inside = min(max(s_a, 0.0), path.length)
    k_a = float(curv[int(path.section_index(inside))])
    # Before the start the first section is extended backwards (the robot may start a little behind it).
    heading = float(path.at(inside).heading) + k_a * (s_a - inside)
    js = np.full(JUNCTIONS, s_a + FAR)
    dk = np.zeros(JUNCTIONS)
    js[: pick.size] = bounds[pick]
    dk[: pick.size] = curv[pick] - curv[pick - 1]
    return PathWindow(np.array([s_a, heading, k_a]), js, dk)


@dataclass(frozen=True)
class SpeedPreference:
    """The plan ahead, by the plan's own clock from the robot's progress on.

    Attributes
    ----------
    t : the plan's time at the robot's progress (s)
    v, omega : speed (m/s) and yaw rate (rad/s) at t + k dt, shape (N + 1,)
    a, alpha : acceleration (m/s^2) and yaw acceleration (rad/s^2) at t + k dt, shape (N,)
    s : the plan's arc lengths at those times (m), shape (N + 1,)
    ended : whether the plan has ended by those times, shape (N + 1,)
    """

    t: float
    v: FloatArray
    omega: FloatArray
    a: FloatArray
    alpha: FloatArray
    s: FloatArray
    ended: NDArray[np.bool_]


def speed_preference(plan: Trajectory, s: float, horizon: int, dt: float) -> SpeedPreference:
    """The plan's speeds over the horizon for a robot at progress ``s`` (m)."""
    t = float(plan.time_at_s(s))
    times = t + dt * np.arange(horizon + 1)
    smp = plan.at_time(times)
    return SpeedPreference(t, smp.v, smp.omega, smp.a[:-1], smp.alpha[:-1], smp.s, times >= plan.duration)
