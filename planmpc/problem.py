"""The planning problem: robot, limits, path, surface and loads, as typed frozen dataclasses.

Problems are read from TOML by :func:`planmpc.loader.load_problem`; this module
only holds the types. All quantities are SI (angles in radians here; the file
uses degrees where the key ends in ``_deg``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .body import Load, MassProperties, loaded_mass_properties
from .geometry import Path, SectionSpec
from .robot import Robot, paper_robot
from .run_settings import SensorSettings, SimSettings
from .surface import Surface

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Limits:
    """Motion limits (the paper's section 5 values by default).

    Attributes
    ----------
    v_max : path speed (m/s)
    a_max : path acceleration and deceleration (m/s^2)
    omega_max : yaw rate (rad/s)
    alpha_max : yaw acceleration (rad/s^2)
    j_max : path jerk for the jerk-limited (ruckig) profile (m/s^3); not in the paper
    """

    v_max: float = 2.0
    a_max: float = 1.5
    omega_max: float = 2.0
    alpha_max: float = 1.5
    j_max: float = 3.0


@dataclass(frozen=True)
class PathSpec:
    """The path as the problem file gives it.

    Attributes
    ----------
    start : start position (m)
    heading : start heading (rad)
    v_start, v_end : path speed at the start and at the end (m/s)
    sections : line and arc specs in order (waypoint paths are expanded into these)
    waypoints : the waypoints, for waypoint paths (m)
    corner_radius : corner radius per interior waypoint (m), for waypoint paths
    """

    start: tuple[float, float] = (0.0, 0.0)
    heading: float = 0.0
    v_start: float = 0.0
    v_end: float = 0.0
    sections: tuple[SectionSpec, ...] = ()
    waypoints: tuple[tuple[float, float], ...] | None = None
    corner_radius: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Problem:
    """A complete planning and control problem.

    Attributes
    ----------
    name, description : identification
    robot : the robot (empty; see :meth:`mass_properties_at` for loads)
    limits : motion limits
    path_spec : the path as given
    path : the geometric path built from ``path_spec``
    surface : friction along the path
    loads : carried point masses
    sim : how the closed loop is simulated (``[sim]``)
    sensors : the robot's sensors (``[sensors]``)
    source : the file the problem came from, if any
    """

    name: str
    path_spec: PathSpec
    path: Path
    description: str = ""
    robot: Robot = field(default_factory=paper_robot)
    limits: Limits = field(default_factory=Limits)
    surface: Surface = field(default_factory=Surface)
    loads: tuple[Load, ...] = ()
    sim: SimSettings = field(default_factory=SimSettings)
    sensors: SensorSettings = field(default_factory=SensorSettings)
    source: str | None = field(default=None, compare=False)

    @property
    def v_start(self) -> float:
        """Path speed at the start (m/s)."""
        return self.path_spec.v_start

    @property
    def v_end(self) -> float:
        """Path speed at the end (m/s)."""
        return self.path_spec.v_end

    @property
    def section_v_max(self) -> tuple[float | None, ...]:
        """Section velocity per path section (m/s), None where none was given."""
        return tuple(spec.v_max for spec in self.path_spec.sections)

    def mass_properties_at(self, s: float) -> MassProperties:
        """Mass properties of the robot with the loads on board at arc length ``s`` (m)."""
        return loaded_mass_properties(self.robot.mass_properties, self.loads, s)

    def mass_properties_along(self, s: ArrayLike) -> tuple[FloatArray, tuple[FloatArray, FloatArray, FloatArray], FloatArray]:
        """Mass (kg), CoG (m, body frame) and yaw inertia (kg m^2) with the loads on board at arc lengths ``s`` (m).

        Arrays of the shape of ``s``, one value per point (the loads' schedule along the path), in the
        argument order of :func:`planmpc.quasistatic.body_contact_forces`.
        """
        arr = np.asarray(s, dtype=float)
        mass, xg, yg, h, izz = (np.empty(arr.shape) for _ in range(5))
        cache: dict[tuple[bool, ...], MassProperties] = {}
        for i, si in np.ndenumerate(arr):
            key = tuple(load.active(float(si)) for load in self.loads)
            props = cache.get(key)
            if props is None:
                props = cache[key] = self.mass_properties_at(float(si))
            mass[i], (xg[i], yg[i], h[i]), izz[i] = props.mass, props.cog, props.yaw_inertia
        return mass, (xg, yg, h), izz
