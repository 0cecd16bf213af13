"""Problem files: TOML -> validated :class:`~planmpc.problem.Problem`.

Every key, its unit and its default are documented in docs/problem-format.md.
Errors are :class:`~planmpc.errors.InputError` with the file, the dotted key
and "expected ..., got ..."; unknown keys are errors with a did-you-mean hint.
Bundled problems (``problems/*.toml`` in the repository, installed as the
package ``planmpc.problems``) can be named without the path.
"""

from __future__ import annotations

import difflib
import importlib.resources
import math
from pathlib import Path as FilePath
from typing import Any

from ._tables import TableReader, check_number, check_vector, read_toml_file
from .body import Load, load_body
from .errors import InputError
from .geometry import ArcSpec, LineSpec, Path, SectionSpec, build_path, fillet_waypoints
from .problem import Limits, PathSpec, Problem
from .ranges import (
    MAX_LOADS,
    MAX_PATCHES,
    MAX_PATH_LENGTH,
    MAX_SECTIONS,
    MAX_WAYPOINTS,
    MIN_SECTION_LENGTH,
    range_of,
)
from .robot import PRESETS, Motor, Robot, Tyre
from .run_settings import LOAD_PICKUPS, SensorSettings, SimSettings
from .surface import Patch, Surface

#: Directory of the bundled problem files: the package ``planmpc.problems`` (``problems/`` in the
#: repository), installed as plain files (the package is never run from a zip).
PROBLEMS_DIR = FilePath(str(importlib.resources.files("planmpc.problems")))

#: The keys each table of a problem file may hold (unknown keys are reported first, with a did-you-mean).
SCHEMA: dict[str, tuple[str, ...]] = {
    "": ("name", "description", "robot", "limits", "path", "surface", "loads", "sim", "sensors"),
    "robot": (
        "preset", "mass", "yaw_inertia", "lr", "lf", "track", "wheel_radius", "cg_height", "wheel_inertia",
        "castor_rolling_resistance", "body", "motor", "tyre",
    ),
    "robot.motor": (
        "voltage_max", "resistance", "inductance", "torque_constant", "gear_ratio", "current_max",
        "viscous_friction", "coulomb_friction",
    ),
    "robot.tyre": ("slip_stiffness", "relaxation_length", "speed_floor"),
    "limits": ("v_max", "a_max", "omega_max", "alpha_max", "j_max"),
    "path": ("start", "heading_deg", "v_start", "v_end", "sections", "waypoints", "corner_radius", "leg_v_max", "corner_v_max"),
    "path.sections[]": ("type", "length", "to", "radius", "turn_deg", "v_max"),
    "surface": ("mu", "patches"),
    "surface.patches[]": ("s", "mu"),
    "loads[]": ("mass", "position", "at_s", "until_s"),
    "sim": ("control_period", "max_step", "goal_tolerance", "lost_distance", "time_margin", "window", "load_pickup"),
    "sensors": ("encoder_counts", "pose_rate", "pose_noise", "heading_noise", "gyro_noise", "accel_noise"),
}

#: Tolerance (m) for "lies on the path" checks of patches and loads.
_ON_PATH_TOL = 1e-9


def bundled_problems() -> dict[str, FilePath]:
    """Bundled problems: name -> file, sorted by name."""
    return {p.stem: p for p in sorted(PROBLEMS_DIR.glob("*.toml"))}


def resolve_problem(name_or_path: str | FilePath) -> FilePath:
    """The file of a problem given as a path or as a bundled problem's name.

    A file of that name wins over the bundled problem; a directory of that name does not.

    Raises
    ------
    InputError
        When it is neither an existing file nor a bundled name.
    """
    candidate = FilePath(name_or_path)
    if candidate.is_file():
        return candidate
    bundled = bundled_problems()
    if str(name_or_path) in bundled:
        # a bundled name wins over a directory of that name (an experiment's output folder, say)
        return bundled[str(name_or_path)]
    if candidate.exists():
        kind = "a directory" if candidate.is_dir() else "a device, pipe or socket"
        raise InputError(f"expected a problem file, got {kind}", file=candidate)
    if candidate.suffix == ".toml" or candidate.parent != FilePath("."):
        raise InputError("no such file", file=candidate)
    hint = difflib.get_close_matches(str(name_or_path), list(bundled), n=1)
    extra = f" (did you mean {hint[0]!r}?)" if hint else f" (bundled: {', '.join(bundled)})"
    raise InputError(f"no such file or bundled problem{extra}", file=str(name_or_path))


def read_toml(path: FilePath) -> dict[str, Any]:
    """Parse a TOML file; every failure is an :class:`InputError` naming the file.

    Only regular files of at most :data:`planmpc.ranges.MAX_FILE_BYTES` are read.
    """
    return read_toml_file(path)


def load_problem(name_or_path: str | FilePath) -> Problem:
    """Load and validate a problem file or a bundled problem by name."""
    path = resolve_problem(name_or_path)
    return parse_problem(read_toml(path), path)


def parse_problem(data: dict[str, Any], path: FilePath) -> Problem:
    """Validate parsed TOML ``data`` read from ``path`` into a :class:`Problem`."""
    root = TableReader(data, path, schema=SCHEMA)
    name = root.string("name", path.stem)
    description = root.string("description", "")
    robot = _robot(root.table("robot"), path)
    limits = _limits(root.table("limits"))
    path_t = root.table("path", required=True)
    assert path_t is not None
    path_spec, geometry = _path(path_t)
    surface = _surface(root.table("surface"), geometry)
    load_readers = root.tables("loads")
    if len(load_readers) > MAX_LOADS:
        raise root.error("loads", f"expected at most {MAX_LOADS} loads, got {len(load_readers)}")
    loads = tuple(_load(t, geometry) for t in load_readers)
    sim = _sim(root.table("sim"))
    sensors = _sensors(root.table("sensors"))
    root.finish()
    return Problem(
        name=name,
        description=description,
        robot=robot,
        limits=limits,
        path_spec=path_spec,
        path=geometry,
        surface=surface,
        loads=loads,
        sim=sim,
        sensors=sensors,
        source=str(path),
    )


def _short(value: Any) -> str:
    """``repr(value)``, cut to 60 characters (a message stays one readable line)."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


# -- robot -------------------------------------------------------------------
_BODY_GIVES = ("mass", "yaw_inertia", "lr", "lf", "cg_height")


def _robot(t: TableReader | None, path: FilePath) -> Robot:
    if t is None:
        return Robot.from_parameters()
    t.string("preset", "paper", choices=PRESETS)
    common = dict(
        track=t.number("track", 0.5, positive=True),
        wheel_radius=t.number("wheel_radius", 0.1, positive=True),
        wheel_inertia=t.number("wheel_inertia", 0.02, positive=True),
        castor_rolling_resistance=t.number("castor_rolling_resistance", 0.0, nonnegative=True, maximum=1.0),
        motor=_motor(t.table("motor")),
        tyre=_tyre(t.table("tyre")),
    )
    if t.has("body"):
        body_file = path.parent / t.string("body")
        for key in _BODY_GIVES:
            if t.has(key):
                t.raw(key)
                raise t.error(key, "conflicts with robot.body, which gives it; remove one of the two")
        try:
            body = load_body(body_file)
        except InputError as exc:
            raise InputError(f"{exc}", file=path, key=t.key("body")) from None
        robot = Robot.from_body(body, **common)
        if not robot.lr > 0:
            raise t.error("body", f"expected the body's CoG ahead of the driven axle (x > 0), got x = {robot.lr:.4g} m")
        if not robot.lf > 0:
            raise t.error(
                "body", f"expected the body's CoG behind the castor (x < wheelbase {robot.wheelbase:g} m), got x = {robot.lr:.4g} m"
            )
    else:
        robot = Robot.from_parameters(
            mass=t.number("mass", 40.0, positive=True),
            yaw_inertia=t.number("yaw_inertia", 2.627, positive=True),
            lr=t.number("lr", 0.1, positive=True),
            lf=t.number("lf", 0.3, positive=True),
            cg_height=t.number("cg_height", 0.2, positive=True),
            **common,
        )
    t.finish()
    return robot


def _motor(t: TableReader | None) -> Motor:
    if t is None:
        return Motor()
    d = Motor()
    motor = Motor(
        voltage_max=t.number("voltage_max", d.voltage_max, positive=True),
        resistance=t.number("resistance", d.resistance, positive=True),
        inductance=t.number("inductance", d.inductance, positive=True),
        torque_constant=t.number("torque_constant", d.torque_constant, positive=True),
        gear_ratio=t.number("gear_ratio", d.gear_ratio, positive=True),
        current_max=t.number("current_max", d.current_max, positive=True),
        viscous_friction=t.number("viscous_friction", d.viscous_friction, nonnegative=True),
        coulomb_friction=t.number("coulomb_friction", d.coulomb_friction, nonnegative=True),
    )
    t.finish()
    return motor


def _tyre(t: TableReader | None) -> Tyre:
    if t is None:
        return Tyre()
    d = Tyre()
    tyre = Tyre(
        slip_stiffness=t.number("slip_stiffness", d.slip_stiffness, positive=True),
        relaxation_length=t.number("relaxation_length", d.relaxation_length, positive=True),
        speed_floor=t.number("speed_floor", d.speed_floor, positive=True),
    )
    t.finish()
    return tyre


def _limits(t: TableReader | None) -> Limits:
    if t is None:
        return Limits()
    d = Limits()
    limits = Limits(
        v_max=t.number("v_max", d.v_max, positive=True),
        a_max=t.number("a_max", d.a_max, positive=True),
        omega_max=t.number("omega_max", d.omega_max, positive=True),
        alpha_max=t.number("alpha_max", d.alpha_max, positive=True),
        j_max=t.number("j_max", d.j_max, positive=True),
    )
    t.finish()
    return limits


# -- path --------------------------------------------------------------------
def _path(t: TableReader) -> tuple[PathSpec, Path]:
    v_start = t.number("v_start", 0.0, nonnegative=True)
    v_end = t.number("v_end", 0.0, nonnegative=True)
    has_sections, has_waypoints = t.has("sections"), t.has("waypoints")
    if has_sections and has_waypoints:
        t.raw("waypoints")
        raise t.error("waypoints", "give either path.sections or path.waypoints, not both")
    if not (has_sections or has_waypoints):
        raise t.error(None, "expected path.sections or path.waypoints, got neither")
    if has_sections:
        start = t.vector("start", 2, (0.0, 0.0))
        heading = math.radians(t.number("heading_deg", 0.0))
        readers = t.tables("sections")
        if len(readers) > MAX_SECTIONS:
            raise t.error("sections", f"expected at most {MAX_SECTIONS} sections, got {len(readers)}")
        specs = tuple(_section(s) for s in readers)
        if not specs:
            raise t.error("sections", "expected at least one section, got none")
        spec = PathSpec((start[0], start[1]), heading, v_start, v_end, specs)
    else:
        for key in ("start", "heading_deg"):
            if t.has(key):
                t.raw(key)
                raise t.error(key, "not allowed with path.waypoints: the first waypoint is the start and its leg the heading")
        spec = _waypoint_spec(t, v_start, v_end)
    try:
        geometry = build_path(spec.start, spec.heading, spec.sections)
    except InputError as exc:
        raise exc.located(t.file, t.prefix) from None
    _check_lengths(t, geometry, has_waypoints)
    t.finish()
    return spec, geometry


def _check_lengths(t: TableReader, geometry: Path, waypoints: bool) -> None:
    """Every section at least :data:`MIN_SECTION_LENGTH` long, the path at most :data:`MAX_PATH_LENGTH`."""
    lengths = geometry.section_lengths
    short = [i for i, length in enumerate(lengths) if not length >= MIN_SECTION_LENGTH]
    if short:
        i = short[0]
        sec = geometry.sections[i]
        if waypoints:
            raise t.error(
                "corner_radius" if sec.kind == "line" else "waypoints",
                f"the path's section {i} ({sec.kind}) is {lengths[i]:.3g} m long; expected every leg left between "
                f"corners and every corner arc at least {MIN_SECTION_LENGTH:g} m long (change the corner radius or the waypoints)",
            )
        what = "radius * turn" if sec.kind == "arc" else "length"
        key = f"sections[{i}].{'turn_deg' if sec.kind == 'arc' else 'length'}"
        raise t.error(key, f"expected {'an arc' if sec.kind == 'arc' else 'a line'} at least {MIN_SECTION_LENGTH:g} m long, got {what} = {lengths[i]:.3g} m")
    if len(geometry) > MAX_SECTIONS:
        raise t.error("waypoints", f"expected at most {MAX_SECTIONS} sections after filleting, got {len(geometry)}")
    if not geometry.length <= MAX_PATH_LENGTH:
        raise t.error(None, f"expected a path at most {MAX_PATH_LENGTH:g} m long, got {geometry.length:.6g} m")


def _section(t: TableReader) -> SectionSpec:
    kind = t.string("type", choices=("line", "arc"))
    v_max = t.number("v_max", None, positive=True)
    if kind == "line":
        if t.has("length") == t.has("to"):
            raise t.error("length", "expected exactly one of length and to")
        spec: SectionSpec = (
            LineSpec(length=t.number("length", positive=True), v_max=v_max)
            if t.has("length")
            else LineSpec(to=t.vector("to", 2), v_max=v_max)  # type: ignore[arg-type]
        )
    else:
        radius = t.number("radius", positive=True)
        turn = t.number("turn_deg", exclusive_minimum=-360.0, exclusive_maximum=360.0)
        if turn == 0.0:
            raise t.error("turn_deg", "expected a non-zero turn (> 0 left, < 0 right), got 0")
        spec = ArcSpec(radius=radius, turn=math.radians(turn), v_max=v_max)
    t.finish()
    return spec


def _per_item(t: TableReader, key: str, count: int, *, required: bool) -> tuple[float | None, ...]:
    """A key that is one positive number or an array of ``count`` of them (each in its documented range)."""
    if not t.has(key):
        if required and count > 0:
            raise t.error(key, f"missing: expected a positive number or an array of {count}")
        t.raw(key, None)
        return (None,) * count
    value = t.raw(key)
    fail = lambda msg: t.error(key, msg)  # noqa: E731
    within = range_of(t.key(key))
    if isinstance(value, list):
        values = check_vector(value, count, fail)
        for i, v in enumerate(values):
            if not v > 0:
                raise t.error(key, f"item {i}: expected a positive number, got {v!r}")
            check_number(v, lambda msg, i=i: t.error(key, f"item {i}: {msg}"), within=within)
        return values
    return (check_number(value, fail, positive=True, within=within),) * count


def _waypoint_spec(t: TableReader, v_start: float, v_end: float) -> PathSpec:
    raw = t.raw("waypoints")
    if not isinstance(raw, list) or len(raw) < 2:
        raise t.error("waypoints", f"expected an array of at least 2 points [x, y], got {_short(raw)}")
    if len(raw) > MAX_WAYPOINTS:
        raise t.error("waypoints", f"expected at most {MAX_WAYPOINTS} waypoints, got {len(raw)}")
    within = range_of(t.key("waypoints"))
    points = tuple(
        check_vector(p, 2, lambda msg, j=j: t.error(f"waypoints[{j}]", msg), within=within) for j, p in enumerate(raw)
    )
    n_corners = len(points) - 2
    radii = _per_item(t, "corner_radius", n_corners, required=True)
    leg_caps = _per_item(t, "leg_v_max", len(points) - 1, required=False)
    corner_caps = _per_item(t, "corner_v_max", n_corners, required=False)
    try:
        fillet = fillet_waypoints(points, [float(r) for r in radii])  # type: ignore[arg-type]
    except InputError as exc:
        raise exc.located(t.file, t.prefix) from None
    specs: list[SectionSpec] = []
    for spec, (what, index) in zip(fillet.specs, fillet.origin):
        cap = leg_caps[index] if what == "leg" else corner_caps[index - 1]
        if isinstance(spec, LineSpec):
            specs.append(LineSpec(length=spec.length, v_max=cap))
        else:
            specs.append(ArcSpec(radius=spec.radius, turn=spec.turn, v_max=cap))
    return PathSpec(
        start=points[0],  # type: ignore[arg-type]
        heading=fillet.heading,
        v_start=v_start,
        v_end=v_end,
        sections=tuple(specs),
        waypoints=points,  # type: ignore[arg-type]
        corner_radius=tuple(float(r) for r in radii),  # type: ignore[arg-type]
    )


# -- surface and loads -------------------------------------------------------
def _surface(t: TableReader | None, path: Path) -> Surface:
    if t is None:
        return Surface()
    mu = t.number("mu", 0.8, positive=True)
    patches = []
    readers = t.tables("patches")
    if len(readers) > MAX_PATCHES:
        raise t.error("patches", f"expected at most {MAX_PATCHES} patches, got {len(readers)}")
    for p in readers:
        s0, s1 = p.vector("s", 2)
        if not (0.0 <= s0 < s1 <= path.length + _ON_PATH_TOL):
            raise p.error("s", f"expected 0 <= s[0] < s[1] <= path length {path.length:.6g} m, got [{s0:g}, {s1:g}]")
        if not min(s1, path.length) - s0 >= MIN_SECTION_LENGTH:
            raise p.error("s", f"expected a patch at least {MIN_SECTION_LENGTH:g} m long, got [{s0:g}, {s1:g}]")
        patches.append(Patch(s0, min(s1, path.length), p.number("mu", positive=True)))
        p.finish()
    t.finish()
    return Surface(mu, tuple(patches))


def _load(t: TableReader, path: Path) -> Load:
    mass = t.number("mass", positive=True)
    position = t.vector("position", 3)
    at_s = t.number("at_s", 0.0, nonnegative=True)
    if not at_s < path.length:
        raise t.error("at_s", f"expected 0 <= at_s < path length {path.length:.6g} m, got {at_s:g}")
    until_s = t.number("until_s", None)
    if until_s is not None and not (at_s < until_s <= path.length + _ON_PATH_TOL):
        raise t.error("until_s", f"expected at_s {at_s:g} < until_s <= path length {path.length:.6g} m, got {until_s:g}")
    t.finish()
    return Load(mass, position, at_s, until_s)  # type: ignore[arg-type]


# -- simulation and sensors --------------------------------------------------
def _sim(t: TableReader | None) -> SimSettings:
    if t is None:
        return SimSettings()
    d = SimSettings()
    period = t.number("control_period", d.control_period, positive=True, maximum=0.1)
    sim = SimSettings(
        control_period=period,
        max_step=t.number("max_step", d.max_step, positive=True, maximum=period),
        goal_tolerance=t.number("goal_tolerance", d.goal_tolerance, positive=True),
        lost_distance=t.number("lost_distance", d.lost_distance, positive=True),
        time_margin=t.number("time_margin", d.time_margin, nonnegative=True),
        window=t.number("window", d.window, positive=True),
        load_pickup=t.string("load_pickup", d.load_pickup, choices=LOAD_PICKUPS),  # type: ignore[arg-type]
    )
    t.finish()
    return sim


def _sensors(t: TableReader | None) -> SensorSettings:
    if t is None:
        return SensorSettings()
    d = SensorSettings()
    counts = t.number("encoder_counts", d.encoder_counts, minimum=1)
    if counts != int(counts):
        raise t.error("encoder_counts", f"expected a whole number of counts per revolution, got {counts!r}")
    sensors = SensorSettings(
        encoder_counts=int(counts),
        pose_rate=t.number("pose_rate", d.pose_rate, positive=True),
        pose_noise=t.number("pose_noise", d.pose_noise, nonnegative=True),
        heading_noise=t.number("heading_noise", d.heading_noise, nonnegative=True),
        gyro_noise=t.number("gyro_noise", d.gyro_noise, nonnegative=True),
        accel_noise=t.number("accel_noise", d.accel_noise, nonnegative=True),
    )
    t.finish()
    return sensors
