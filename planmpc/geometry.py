"""Line-arc path geometry: sections, waypoint fillets, evaluation and projection.

Conventions
-----------
World frame x/y in metres, headings in radians, counter-clockwise positive. A
path is a chain of :class:`Line` and :class:`Arc` sections, continuous in
position and heading (curvature may jump at junctions: that is the nature of
line-arc paths, see the planners' ``omega_steps``). Arc length ``s`` runs from
0 at the start to :attr:`Path.length` at the end. Headings returned by
:meth:`Path.at` are *unwrapped* along the path (they change continuously and may
leave (-pi, pi]), which is what controllers want.

Signed lateral offsets are positive to the left of the path direction.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import InputError

FloatArray = NDArray[np.float64]

#: Position tolerance (m) of the continuity checks and of "on the heading" tests.
POSITION_TOL = 1e-6
#: Heading tolerance (rad) of the continuity checks.
HEADING_TOL = 1e-6


def wrap_angle(angle: ArrayLike) -> FloatArray | float:
    """Wrap angles (rad) to [-pi, pi)."""
    wrapped = (np.asarray(angle, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


@dataclass(frozen=True)
class Pose:
    """A planar pose: position (m) and heading (rad, CCW from world x)."""

    x: float
    y: float
    heading: float

    @property
    def xy(self) -> FloatArray:
        """Position as an array of shape (2,)."""
        return np.array([self.x, self.y])


@dataclass(frozen=True)
class Line:
    """A straight section of ``length`` (m) leaving ``start`` along its heading."""

    start: Pose
    length: float
    kind: Literal["line"] = field(default="line", init=False)

    @property
    def curvature(self) -> float:
        """Signed curvature (1/m): zero."""
        return 0.0

    @property
    def end(self) -> Pose:
        """Pose at the end of the section."""
        c, s = math.cos(self.start.heading), math.sin(self.start.heading)
        return Pose(self.start.x + self.length * c, self.start.y + self.length * s, self.start.heading)


@dataclass(frozen=True)
class Arc:
    """A circular arc of ``radius`` (m) turning by ``turn`` (rad; > 0 left, < 0 right)."""

    start: Pose
    radius: float
    turn: float
    kind: Literal["arc"] = field(default="arc", init=False)

    @property
    def length(self) -> float:
        """Arc length (m)."""
        return self.radius * abs(self.turn)

    @property
    def curvature(self) -> float:
        """Signed curvature (1/m): +1/R turning left, -1/R turning right."""
        return math.copysign(1.0 / self.radius, self.turn)

    @property
    def center(self) -> FloatArray:
        """Centre of the circle, shape (2,)."""
        h = self.start.heading
        side = math.copysign(self.radius, self.turn)
        return np.array([self.start.x - side * math.sin(h), self.start.y + side * math.cos(h)])

    @property
    def end(self) -> Pose:
        """Pose at the end of the arc."""
        h0 = self.start.heading
        h1 = h0 + self.turn
        k = self.curvature
        return Pose(
            self.start.x + (math.sin(h1) - math.sin(h0)) / k,
            self.start.y - (math.cos(h1) - math.cos(h0)) / k,
            h1,
        )


Section = Line | Arc


@dataclass(frozen=True)
class LineSpec:
    """A line as a problem file gives it: by ``length`` (m) or by end point ``to`` (m).

    ``v_max`` is the optional section velocity (m/s); geometry ignores it.
    """

    length: float | None = None
    to: tuple[float, float] | None = None
    v_max: float | None = None
    kind: Literal["line"] = field(default="line", init=False)


@dataclass(frozen=True)
class ArcSpec:
    """An arc as a problem file gives it: ``radius`` (m) and signed ``turn`` (rad)."""

    radius: float
    turn: float
    v_max: float | None = None
    kind: Literal["arc"] = field(default="arc", init=False)


SectionSpec = LineSpec | ArcSpec


@dataclass(frozen=True)
class PathPoints:
    """Path evaluated at arc lengths; every array has the shape of ``s``.

    Attributes
    ----------
    s : arc length (m), clipped to [0, length]
    x, y : position (m)
    heading : unwrapped heading (rad)
    curvature : signed curvature (1/m)
    section : index of the section that holds each point
    """

    s: FloatArray
    x: FloatArray
    y: FloatArray
    heading: FloatArray
    curvature: FloatArray
    section: NDArray[np.intp]


@dataclass(frozen=True)
class Projection:
    """World points projected onto a path; arrays of shape (P,).

    Attributes
    ----------
    s : arc length of the nearest path point (m)
    lateral : signed offset (m): the distance to the nearest point, positive
        when the point lies left of the path tangent there
    distance : Euclidean distance to the nearest point (m), ``abs(lateral)``
    section : index of the section holding the nearest point
    """

    s: FloatArray
    lateral: FloatArray
    distance: FloatArray
    section: NDArray[np.intp]


@dataclass(frozen=True)
class Path:
    """A continuous chain of line and arc sections.

    Parameters
    ----------
    sections
        The sections in order; each must start where the previous one ends
        (position within :data:`POSITION_TOL`, heading within
        :data:`HEADING_TOL` modulo 2 pi).

    Raises
    ------
    InputError
        When the chain is empty or discontinuous, or a section has a
        non-positive length.
    """

    sections: tuple[Section, ...]
    _s0: FloatArray = field(init=False, repr=False, compare=False)
    _len: FloatArray = field(init=False, repr=False, compare=False)
    _x0: FloatArray = field(init=False, repr=False, compare=False)
    _y0: FloatArray = field(init=False, repr=False, compare=False)
    _h0: FloatArray = field(init=False, repr=False, compare=False)
    _k: FloatArray = field(init=False, repr=False, compare=False)
    _bounds: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        sections = tuple(self.sections)
        object.__setattr__(self, "sections", sections)
        if not sections:
            raise InputError("expected at least one section, got none", key="sections")
        for i, sec in enumerate(sections):
            if not (sec.length > 0 and math.isfinite(sec.length)):
                raise InputError(f"expected a positive finite length, got {sec.length!r}", key=f"sections[{i}]")
        for i in range(1, len(sections)):
            a, b = sections[i - 1].end, sections[i].start
            gap = math.hypot(a.x - b.x, a.y - b.y)
            if gap > POSITION_TOL:
                raise InputError(f"section starts {gap:.3g} m from the end of the previous one", key=f"sections[{i}]")
            dh = abs(float(wrap_angle(a.heading - b.heading)))
            if dh > HEADING_TOL:
                raise InputError(
                    f"heading jumps by {math.degrees(dh):.3g} deg at the start of the section", key=f"sections[{i}]"
                )
        lengths = np.array([sec.length for sec in sections])
        kappa = np.array([sec.curvature for sec in sections])
        s0 = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
        # Unwrap headings along the chain so that heading(s) is continuous.
        h0 = sections[0].start.heading + np.concatenate([[0.0], np.cumsum(kappa * lengths)[:-1]])
        x0 = np.array([sec.start.x for sec in sections])
        y0 = np.array([sec.start.y for sec in sections])
        bounds = np.concatenate([s0, [s0[-1] + lengths[-1]]])
        for name, value in (
            ("_s0", s0), ("_len", lengths), ("_x0", x0), ("_y0", y0), ("_h0", h0), ("_k", kappa), ("_bounds", bounds)
        ):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    # -- summary properties ----------------------------------------------
    @property
    def length(self) -> float:
        """Total arc length (m)."""
        return float(self._bounds[-1])

    @property
    def start(self) -> Pose:
        """Start pose."""
        return self.sections[0].start

    @property
    def end(self) -> Pose:
        """End pose (heading unwrapped along the path)."""
        last = self.sections[-1].end
        return Pose(last.x, last.y, float(self._h0[-1] + self._k[-1] * self._len[-1]))

    @property
    def boundaries(self) -> FloatArray:
        """Arc lengths of the section boundaries, shape (n + 1,): 0, ..., length."""
        return self._bounds

    @property
    def section_lengths(self) -> FloatArray:
        """Section lengths (m), shape (n,)."""
        return self._len

    @property
    def curvatures(self) -> FloatArray:
        """Signed section curvatures (1/m), shape (n,)."""
        return self._k

    def __len__(self) -> int:
        return len(self.sections)

    # -- evaluation --------------------------------------------------------
    def section_index(self, s: ArrayLike) -> NDArray[np.intp]:
        """Index of the section holding each arc length (the later one at a junction)."""
        s = np.asarray(s, dtype=float)
        idx = np.searchsorted(self._s0, s, side="right") - 1
        return np.clip(idx, 0, len(self.sections) - 1)

    def at(self, s: ArrayLike) -> PathPoints:
        """Evaluate the path at arc lengths ``s`` (m, any shape; clipped to [0, length])."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        i = self.section_index(s)
        u = s - self._s0[i]
        k = self._k[i]
        h0 = self._h0[i]
        half = 0.5 * k * u
        # Chord form x0 + u sinc(k u / 2) [cos, sin](h0 + k u / 2): exact for lines and arcs alike.
        chord = u * np.sinc(half / np.pi)
        mid = h0 + half
        return PathPoints(
            s=s,
            x=self._x0[i] + chord * np.cos(mid),
            y=self._y0[i] + chord * np.sin(mid),
            heading=h0 + k * u,
            curvature=k,
            section=i,
        )

    def project(
        self,
        points: ArrayLike,
        s_range: tuple[ArrayLike, ArrayLike] | None = None,
    ) -> Projection:
        """Nearest path point for each world point.

        Parameters
        ----------
        points
            World points, shape (2,) or (P, 2), m.
        s_range
            Optional (s_min, s_max): search only that stretch of the path
            (scalars, or arrays of shape (P,) for one window per point). Use it to
            follow a robot along paths that come back near themselves.

        Returns
        -------
        Projection
            Arrays of shape (P,) (shape () entries for a single point are
            returned as shape (1,)).

        Notes
        -----
        Every section is projected exactly (lines: clamped orthogonal
        projection; arcs: clamped polar angle) and the nearest candidate wins, so
        the result is the global nearest point, at junctions and far from the
        path alike.
        """
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        if pts.shape[-1] != 2:
            raise ValueError(f"points must have shape (P, 2), got {pts.shape}")
        n_pts = pts.shape[0]
        if s_range is None:
            lo_s = np.zeros(n_pts)
            hi_s = np.full(n_pts, self.length)
        else:
            lo_s = np.broadcast_to(np.asarray(s_range[0], dtype=float), (n_pts,))
            hi_s = np.broadcast_to(np.asarray(s_range[1], dtype=float), (n_pts,))
        out_s = np.empty(n_pts)
        out_lat = np.empty(n_pts)
        out_dist = np.empty(n_pts)
        out_sec = np.empty(n_pts, dtype=np.intp)
        chunk = max(1, 200_000 // len(self.sections))
        for a in range(0, n_pts, chunk):
            b = min(n_pts, a + chunk)
            s, lat, dist, sec = self._project_chunk(pts[a:b], lo_s[a:b], hi_s[a:b])
            out_s[a:b], out_lat[a:b], out_dist[a:b], out_sec[a:b] = s, lat, dist, sec
        return Projection(s=out_s, lateral=out_lat, distance=out_dist, section=out_sec)

    def _project_chunk(
        self, pts: FloatArray, lo_s: FloatArray, hi_s: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.intp]]:
        px = pts[:, 0:1]
        py = pts[:, 1:2]
        # Per (point, section) admissible local arc-length window [lo, hi].
        lo = np.clip(lo_s[:, None] - self._s0[None, :], 0.0, self._len[None, :])
        hi = np.clip(hi_s[:, None] - self._s0[None, :], 0.0, self._len[None, :])
        empty = (hi_s[:, None] < self._s0[None, :]) | (lo_s[:, None] > (self._s0 + self._len)[None, :])
        hi = np.maximum(hi, lo)
        k = self._k[None, :]
        h0 = self._h0[None, :]
        c0, s0 = np.cos(h0), np.sin(h0)
        dx = px - self._x0[None, :]
        dy = py - self._y0[None, :]
        is_arc = k != 0.0
        # Lines: orthogonal projection onto the tangent, clamped.
        u_line = dx * c0 + dy * s0
        # Arcs: polar angle of the point about the centre, measured from the
        # start in the turning direction, in [0, 2 pi).
        with np.errstate(divide="ignore", invalid="ignore"):
            r_signed = np.where(is_arc, 1.0 / np.where(is_arc, k, 1.0), 0.0)
            cx = -r_signed * s0  # centre relative to the section start
            cy = r_signed * c0
            qx, qy = dx - cx, dy - cy  # point relative to the centre
            ax, ay = -cx, -cy  # start relative to the centre
            sgn = np.sign(k)
            phi = np.arctan2(ax * qy - ay * qx, ax * qx + ay * qy) * sgn
            phi = np.mod(phi, 2.0 * np.pi)
            radius = np.abs(r_signed)
            a_lo = np.where(is_arc, lo / np.where(is_arc, radius, 1.0), 0.0)
            a_hi = np.where(is_arc, hi / np.where(is_arc, radius, 1.0), 0.0)
        inside = (phi >= a_lo) & (phi <= a_hi)
        # Outside the admissible angles the nearer end in angle is the nearer in distance.
        to_lo = np.mod(a_lo - phi, 2.0 * np.pi)
        to_hi = np.mod(phi - a_hi, 2.0 * np.pi)
        phi_c = np.where(inside, phi, np.where(to_lo <= to_hi, a_lo, a_hi))
        u_arc = phi_c * radius
        u = np.where(is_arc, u_arc, np.clip(u_line, lo, hi))
        half = 0.5 * k * u
        chord = u * np.sinc(half / np.pi)
        mid = h0 + half
        cxp = self._x0[None, :] + chord * np.cos(mid)
        cyp = self._y0[None, :] + chord * np.sin(mid)
        ex, ey = px - cxp, py - cyp
        dist = np.hypot(ex, ey)
        dist = np.where(empty, np.inf, dist)
        best = np.argmin(dist, axis=1)
        rows = np.arange(pts.shape[0])
        u_b = u[rows, best]
        heading = (h0 + k * u)[rows, best]
        cross = np.cos(heading) * ey[rows, best] - np.sin(heading) * ex[rows, best]
        d_b = dist[rows, best]
        if not np.all(np.isfinite(d_b)):
            raise ValueError("s_range selects no part of the path")
        lateral = np.where(cross >= 0.0, d_b, -d_b)
        return self._s0[best] + u_b, lateral, d_b, best

    def tail(self, s: float) -> PathTail:
        """The path from arc length ``s`` (m) on: the section holding s cut there, then the rest.

        Within :data:`POSITION_TOL` of a junction the tail starts with the next
        section (no sliver sections).
        """
        s = float(np.clip(s, 0.0, self.length))
        i = int(self.section_index(s))
        u = s - float(self._s0[i])
        if u >= self._len[i] - POSITION_TOL and i < len(self.sections) - 1:
            i, u = i + 1, 0.0
        first = self.sections[i]
        p = self.at(float(self._s0[i]) + u)
        start = Pose(float(p.x), float(p.y), float(p.heading))
        rest = max(float(self._len[i]) - u, POSITION_TOL)
        if isinstance(first, Line):
            head: Section = Line(start, rest)
        else:
            head = Arc(start, first.radius, math.copysign(rest / first.radius, first.turn))
        return PathTail(Path((head, *self.sections[i + 1 :])), float(self._s0[i]) + u, i)

    def sample(self, spacing: float) -> FloatArray:
        """Arc lengths at most ``spacing`` (m) apart, including every section boundary."""
        if not spacing > 0:
            raise ValueError(f"spacing must be positive, got {spacing!r}")
        parts = [np.linspace(a, a + n, max(1, int(math.ceil(n / spacing))) + 1)[:-1] for a, n in zip(self._s0, self._len)]
        return np.concatenate([*parts, [self.length]])


@dataclass(frozen=True)
class PathTail:
    """The rest of a path from some arc length on.

    Attributes
    ----------
    path : the tail as a path of its own (arc length from 0)
    s_offset : arc length on the full path where the tail starts (m)
    section_offset : section ``j`` of the tail is section ``section_offset + j`` of the full path
    """

    path: Path
    s_offset: float
    section_offset: int


def build_path(start: tuple[float, float], heading: float, specs: Sequence[SectionSpec]) -> Path:
    """Chain section specs into a :class:`Path`.

    Parameters
    ----------
    start
        Start position (m).
    heading
        Start heading (rad).
    specs
        Line and arc specs. A line given by ``to`` must lie ahead on the
        current heading (within :data:`POSITION_TOL`).

    Raises
    ------
    InputError
        Keyed ``sections[i].<key>`` for the offending spec.
    """
    pose = Pose(float(start[0]), float(start[1]), float(heading))
    sections: list[Section] = []
    for i, spec in enumerate(specs):
        if isinstance(spec, LineSpec):
            if spec.to is not None:
                dx, dy = spec.to[0] - pose.x, spec.to[1] - pose.y
                along = dx * math.cos(pose.heading) + dy * math.sin(pose.heading)
                across = -dx * math.sin(pose.heading) + dy * math.cos(pose.heading)
                if abs(across) > POSITION_TOL * max(1.0, abs(along)) or along <= 0:
                    raise InputError(
                        f"expected a point ahead on the current heading {math.degrees(pose.heading) % 360:.6g} deg "
                        f"from ({pose.x:.6g}, {pose.y:.6g}), got ({spec.to[0]:.6g}, {spec.to[1]:.6g}), "
                        f"{across:.3g} m to the side",
                        key=f"sections[{i}].to",
                    )
                section: Section = Line(pose, float(along))
            else:
                assert spec.length is not None
                section = Line(pose, float(spec.length))
        else:
            section = Arc(pose, float(spec.radius), float(spec.turn))
        sections.append(section)
        pose = section.end
    return Path(tuple(sections))


@dataclass(frozen=True)
class FilletedPath:
    """Waypoints turned into line and arc specs.

    Attributes
    ----------
    heading : start heading (rad), the direction of the first leg
    specs : the sections in order
    origin : for each spec, ("leg", j) for the line on leg j (waypoint j to
        j + 1) or ("corner", i) for the arc at interior waypoint i (1-based,
        as in the waypoint list)
    """

    heading: float
    specs: tuple[SectionSpec, ...]
    origin: tuple[tuple[Literal["leg", "corner"], int], ...]


def fillet_waypoints(waypoints: Sequence[Sequence[float]], radii: Sequence[float]) -> FilletedPath:
    """Straight legs through ``waypoints`` with each interior corner replaced by a tangent arc.

    Parameters
    ----------
    waypoints
        Points (m), shape (k, 2), k >= 2.
    radii
        Corner radius (m) for each of the k - 2 interior waypoints.

    Raises
    ------
    InputError
        Keyed ``waypoints`` or ``corner_radius``: repeated points, a reversal
        (a 180 degree corner), or a radius whose tangent lengths do not fit on
        the legs it joins.
    """
    pts = np.asarray(waypoints, dtype=float)
    k = pts.shape[0]
    if k < 2:
        raise InputError(f"expected at least 2 waypoints, got {k}", key="waypoints")
    if len(radii) != k - 2:
        raise InputError(f"expected {k - 2} corner radii, got {len(radii)}", key="corner_radius")
    legs = np.diff(pts, axis=0)
    leg_len = np.hypot(legs[:, 0], legs[:, 1])
    for j, length in enumerate(leg_len):
        if length <= POSITION_TOL:
            raise InputError(f"waypoints[{j}] and waypoints[{j + 1}] coincide", key="waypoints")
    leg_heading = np.arctan2(legs[:, 1], legs[:, 0])
    turns = np.array([wrap_angle(leg_heading[j + 1] - leg_heading[j]) for j in range(k - 2)])
    tangent = np.zeros(k)  # distance from waypoint i to its arc's tangent points
    for i in range(1, k - 1):
        turn = turns[i - 1]
        if abs(abs(turn) - math.pi) < 1e-9:
            raise InputError(f"waypoints[{i}] reverses the direction (a 180 deg corner)", key="waypoints")
        tangent[i] = radii[i - 1] * math.tan(abs(turn) / 2.0)
    for j in range(k - 1):
        need = tangent[j] + tangent[j + 1]
        if need > leg_len[j] + POSITION_TOL:
            which = [i for i in (j, j + 1) if 0 < i < k - 1 and tangent[i] > 0]
            names = " and ".join(f"corner_radius at waypoints[{i}] ({radii[i - 1]:g} m)" for i in which)
            raise InputError(
                f"{names} need{'s' if len(which) == 1 else ''} {need:.4g} m of the leg from waypoints[{j}] to "
                f"waypoints[{j + 1}], which is {leg_len[j]:.4g} m long",
                key="corner_radius",
            )
    specs: list[SectionSpec] = []
    origin: list[tuple[Literal["leg", "corner"], int]] = []
    for j in range(k - 1):
        straight = leg_len[j] - tangent[j] - tangent[j + 1]
        if straight > POSITION_TOL:
            specs.append(LineSpec(length=float(straight)))
            origin.append(("leg", j))
        i = j + 1
        if i < k - 1 and abs(turns[i - 1]) > 1e-12:
            specs.append(ArcSpec(radius=float(radii[i - 1]), turn=float(turns[i - 1])))
            origin.append(("corner", i))
    return FilletedPath(heading=float(leg_heading[0]), specs=tuple(specs), origin=tuple(origin))
