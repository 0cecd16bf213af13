"""The documented ranges of every number in problem and body files, and the size limits of the inputs.

A value outside its range is bad input (:class:`~planmpc.errors.InputError`,
exit status 2), read before any work starts. The ranges are wide (they admit
toy robots and warehouse trucks alike) but keep every computation finite and
its size bounded: no speed or length so small that a profile would take
centuries to sample, none so large that its square overflows.
docs/problem-format.md lists them; a test checks that it lists these.

Keys are dotted paths as in the error messages, ``[]`` standing for any index.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Range:
    """A closed interval [lo, hi] in ``unit`` (``lo_open``: lo itself excluded)."""

    lo: float
    hi: float
    unit: str = ""
    lo_open: bool = False

    def contains(self, x: float) -> bool:
        """Whether ``x`` lies in the range."""
        return (x > self.lo if self.lo_open else x >= self.lo) and x <= self.hi

    def describe(self) -> str:
        """``"from 0.01 to 20 m/s"`` or ``"> 0 and <= 10 m"``."""
        unit = f" {self.unit}" if self.unit and self.unit != "-" else ""
        if self.lo_open:
            return f"> {self.lo:g} and <= {self.hi:g}{unit}"
        return f"from {self.lo:g} to {self.hi:g}{unit}"

    def doc(self) -> str:
        """The range as docs/problem-format.md writes it: ``0.01 to 20``, ``> 0 to 10``."""
        return f"{'> ' if self.lo_open else ''}{self.lo:g} to {self.hi:g}"


#: Shortest line, arc or patch (m): shorter ones are below every tolerance of the planners.
MIN_SECTION_LENGTH = 1e-3
#: Longest path (m).
MAX_PATH_LENGTH = 1e5
#: Most sections of a path (waypoint paths: after filleting).
MAX_SECTIONS = 10_000
#: Most waypoints.
MAX_WAYPOINTS = 10_001
#: Most friction patches.
MAX_PATCHES = 1_000
#: Most carried loads.
MAX_LOADS = 1_000
#: Most blocks of a body file.
MAX_BLOCKS = 1_000
#: Largest problem or body file (bytes).
MAX_FILE_BYTES = 4 * 2**20
#: Deepest nesting of arrays and tables in a file.
MAX_NESTING = 50

_SPEED = Range(0.01, 20.0, "m/s")

#: Every number of a problem or body file that has a range.
RANGES: dict[str, Range] = {
    # [robot]
    "robot.mass": Range(0.1, 1e4, "kg"),
    "robot.yaw_inertia": Range(1e-4, 1e5, "kg m^2"),
    "robot.lr": Range(1e-3, 10.0, "m"),
    "robot.lf": Range(1e-3, 10.0, "m"),
    "robot.track": Range(0.01, 10.0, "m"),
    "robot.wheel_radius": Range(5e-3, 2.0, "m"),
    "robot.cg_height": Range(1e-3, 10.0, "m"),
    "robot.wheel_inertia": Range(1e-6, 100.0, "kg m^2"),
    "robot.castor_rolling_resistance": Range(0.0, 1.0, "-"),
    "robot.motor.voltage_max": Range(0.1, 1e3, "V"),
    "robot.motor.resistance": Range(1e-4, 1e3, "ohm"),
    "robot.motor.inductance": Range(1e-7, 1.0, "H"),
    "robot.motor.torque_constant": Range(1e-4, 10.0, "N m/A"),
    "robot.motor.gear_ratio": Range(0.1, 1e3, "-"),
    "robot.motor.current_max": Range(0.01, 1e4, "A"),
    "robot.motor.viscous_friction": Range(0.0, 100.0, "N m s/rad"),
    "robot.motor.coulomb_friction": Range(0.0, 1e3, "N m"),
    "robot.tyre.slip_stiffness": Range(0.1, 1e3, "-"),
    "robot.tyre.relaxation_length": Range(1e-4, 10.0, "m"),
    "robot.tyre.speed_floor": Range(1e-4, 10.0, "m/s"),
    # [limits]
    "limits.v_max": _SPEED,
    "limits.a_max": Range(0.01, 50.0, "m/s^2"),
    "limits.omega_max": Range(0.01, 50.0, "rad/s"),
    "limits.alpha_max": Range(0.01, 500.0, "rad/s^2"),
    "limits.j_max": Range(0.01, 1e5, "m/s^3"),
    # [path]
    "path.start": Range(-1e6, 1e6, "m"),
    "path.heading_deg": Range(-3600.0, 3600.0, "deg"),
    "path.v_start": Range(0.0, 20.0, "m/s"),
    "path.v_end": Range(0.0, 20.0, "m/s"),
    "path.waypoints": Range(-1e6, 1e6, "m"),
    "path.corner_radius": Range(MIN_SECTION_LENGTH, 1e4, "m"),
    "path.leg_v_max": _SPEED,
    "path.corner_v_max": _SPEED,
    "path.sections[].length": Range(MIN_SECTION_LENGTH, 1e4, "m"),
    "path.sections[].to": Range(-1e6, 1e6, "m"),
    "path.sections[].radius": Range(MIN_SECTION_LENGTH, 1e4, "m"),
    "path.sections[].v_max": _SPEED,
    # [surface]
    "surface.mu": Range(0.01, 3.0, "-"),
    "surface.patches[].mu": Range(0.01, 3.0, "-"),
    # [[loads]]
    "loads[].mass": Range(1e-3, 1e4, "kg"),
    "loads[].position": Range(-100.0, 100.0, "m"),
    # [sim]
    "sim.control_period": Range(1e-4, 0.1, "s"),
    "sim.max_step": Range(1e-5, 0.1, "s"),
    "sim.goal_tolerance": Range(1e-4, 100.0, "m"),
    "sim.lost_distance": Range(1e-3, 1e3, "m"),
    "sim.time_margin": Range(0.0, 3600.0, "s"),
    "sim.window": Range(1e-3, 1e4, "m"),
    # [sensors]
    "sensors.encoder_counts": Range(1, 1e9, "-"),
    "sensors.pose_rate": Range(1e-3, 1e4, "Hz"),
    "sensors.pose_noise": Range(0.0, 10.0, "m"),
    "sensors.heading_noise": Range(0.0, 10.0, "rad"),
    "sensors.gyro_noise": Range(0.0, 100.0, "rad/s"),
    "sensors.accel_noise": Range(0.0, 1e3, "m/s^2"),
    # body files
    "body.particle": Range(1e-4, 10.0, "m"),
    "body.wheelbase": Range(0.01, 10.0, "m"),
    "body.blocks[].min": Range(-100.0, 100.0, "m"),
    "body.blocks[].max": Range(-100.0, 100.0, "m"),
    "body.blocks[].density": Range(1e-3, 1e5, "kg/m^3"),
    "body.blocks[].mass": Range(1e-6, 1e4, "kg"),
}


def range_of(key: str) -> Range:
    """The range of a dotted key (indices like ``[2]`` match ``[]``)."""
    generic = _generic(key)
    return RANGES[generic]


def _generic(key: str) -> str:
    out, depth = [], 0
    for ch in key:
        if ch == "[":
            depth += 1
            out.append("[]")
        elif ch == "]":
            depth -= 1
        elif depth == 0:
            out.append(ch)
    return "".join(out)


def is_finite_in(x: float, r: Range) -> bool:
    """Whether ``x`` is finite and in ``r``."""
    return math.isfinite(x) and r.contains(x)
