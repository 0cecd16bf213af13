"""The paper's particle body model (section 2) and carried loads.

The robot body is a set of cubic particles of uniform density (the paper's
Fig. 1). Mass, centre of gravity and the inertia tensor about the CoG are sums
over the particles. Carried loads are point masses that are put on and taken
off at arc lengths of the path; they change the mass properties the dynamics
see (the paper's "variable carrying load").

Body frame: origin on the ground below the midpoint of the driven axle, x
forward (towards the castor), y left, z up. So the CoG's x coordinate is the
paper's L_R.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ._tables import TableReader, read_toml_file
from .errors import InputError
from .ranges import MAX_BLOCKS

FloatArray = NDArray[np.float64]

#: The keys each table of a body file may hold.
BODY_SCHEMA: dict[str, tuple[str, ...]] = {
    "": ("body",),
    "body": ("particle", "wheelbase", "blocks"),
    "body.blocks[]": ("name", "min", "max", "density", "mass"),
}

#: Particles above this count are refused (memory: 4 arrays of 8 bytes each).
MAX_PARTICLES = 5_000_000


@dataclass(frozen=True)
class MassProperties:
    """Mass (kg), CoG (m, body frame, shape (3,)) and inertia tensor about the CoG (kg m^2, (3, 3))."""

    mass: float
    cog: tuple[float, float, float]
    inertia: tuple[tuple[float, float, float], ...]

    @property
    def yaw_inertia(self) -> float:
        """Moment of inertia about the vertical axis through the CoG (kg m^2)."""
        return self.inertia[2][2]

    @property
    def cog_array(self) -> FloatArray:
        """CoG as an array of shape (3,)."""
        return np.array(self.cog)

    @property
    def inertia_array(self) -> FloatArray:
        """Inertia tensor as an array of shape (3, 3)."""
        return np.array(self.inertia)

    @staticmethod
    def from_arrays(mass: float, cog: FloatArray, inertia: FloatArray) -> MassProperties:
        """Build from numpy arrays (the tensor is symmetrised)."""
        sym = 0.5 * (inertia + inertia.T)
        return MassProperties(
            float(mass),
            (float(cog[0]), float(cog[1]), float(cog[2])),
            tuple((float(row[0]), float(row[1]), float(row[2])) for row in sym),
        )

    def combine(self, others: Sequence[MassProperties]) -> MassProperties:
        """Mass properties of this body rigidly joined with ``others`` (parallel-axis theorem)."""
        parts = [self, *others]
        mass = sum(p.mass for p in parts)
        cog = np.asarray(sum(p.mass * p.cog_array for p in parts)) / mass
        inertia = np.zeros((3, 3))
        for p in parts:
            d = p.cog_array - cog
            inertia += p.inertia_array + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
        return MassProperties.from_arrays(mass, cog, inertia)


def particle_mass_properties(centres: FloatArray, masses: FloatArray, edge: float) -> MassProperties:
    """Mass properties of cubic particles.

    Parameters
    ----------
    centres
        Particle centres (m), shape (N, 3).
    masses
        Particle masses (kg), shape (N,).
    edge
        Cube edge (m); each cube adds its own inertia m a^2 / 6 about its centre.
    """
    mass = float(masses.sum())
    cog = masses @ centres / mass
    d = centres - cog
    second = (d * masses[:, None]).T @ d  # sum m d d^T, shape (3, 3)
    inertia = np.trace(second) * np.eye(3) - second + (masses.sum() * edge**2 / 6.0) * np.eye(3)
    return MassProperties.from_arrays(mass, cog, inertia)


@dataclass(frozen=True)
class Block:
    """An axis-aligned block of particles of uniform density.

    Attributes
    ----------
    name : label for plots
    lower, upper : opposite corners (m, body frame)
    density : kg/m^3, or None when ``mass`` is given
    mass : kg for the whole block, or None when ``density`` is given
    """

    name: str
    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    density: float | None = None
    mass: float | None = None

    def particle_centres(self, edge: float) -> FloatArray:
        """Centres (m, shape (N, 3)) of the grid cubes of edge ``edge`` whose centres lie in the block.

        The grid has cube centres at (i + 1/2) * edge on each axis. A centre on
        the lower face counts, one on the upper face does not, so blocks that
        share a face do not share particles.
        """
        axes = []
        for lo, hi in zip(self.lower, self.upper):
            i0 = math.ceil(lo / edge - 0.5 - 1e-9)
            i1 = math.ceil(hi / edge - 0.5 - 1e-9)  # exclusive
            axes.append((np.arange(i0, i1) + 0.5) * edge)
        count = math.prod(len(a) for a in axes)
        if count > MAX_PARTICLES:
            raise InputError(f"block needs {count} particles, more than {MAX_PARTICLES}: use a larger particle edge")
        grid = np.meshgrid(*axes, indexing="ij")
        return np.stack([g.ravel() for g in grid], axis=1)


@dataclass(frozen=True)
class Body:
    """A particle body: blocks filled with cubes of edge ``particle`` (m).

    Attributes
    ----------
    particle : cube edge (m)
    wheelbase : driven axle to castor contact (m), along x
    blocks : the blocks; overlapping blocks add their masses
    source : the file it was read from, if any
    """

    particle: float
    wheelbase: float
    blocks: tuple[Block, ...]
    source: str | None = field(default=None, compare=False)

    def particles(self) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
        """All particles: centres (N, 3) m, masses (N,) kg, and block index (N,)."""
        centres, masses, owner = [], [], []
        edge = self.particle
        for b, block in enumerate(self.blocks):
            c = block.particle_centres(edge)
            if len(c) == 0:
                raise InputError(
                    f"block {block.name!r} holds no particle centre at particle edge {edge:g} m",
                    file=self.source,
                    key=f"body.blocks[{b}]",
                )
            if block.density is not None:
                m = np.full(len(c), block.density * edge**3)
            else:
                assert block.mass is not None
                m = np.full(len(c), block.mass / len(c))
            centres.append(c)
            masses.append(m)
            owner.append(np.full(len(c), b))
        return np.concatenate(centres), np.concatenate(masses), np.concatenate(owner)

    def mass_properties(self) -> MassProperties:
        """Mass, CoG and inertia tensor about the CoG of all particles."""
        centres, masses, _ = self.particles()
        return particle_mass_properties(centres, masses, self.particle)


def load_body(path: str | Path) -> Body:
    """Read and validate a body file (see docs/problem-format.md).

    Raises
    ------
    InputError
        On a missing file, TOML syntax error or invalid key.
    """
    path = Path(path)
    data = read_toml_file(path)
    root = TableReader(data, path, schema=BODY_SCHEMA)
    t = root.table("body", required=True)
    assert t is not None
    particle = t.number("particle", positive=True)
    wheelbase = t.number("wheelbase", positive=True)
    blocks = []
    readers = t.tables("blocks")
    if not readers:
        raise t.error("blocks", "expected at least one [[body.blocks]], got none")
    if len(readers) > MAX_BLOCKS:
        raise t.error("blocks", f"expected at most {MAX_BLOCKS} blocks, got {len(readers)}")
    for i, b in enumerate(readers):
        name = b.string("name", f"block{i}")
        lower = b.vector("min", 3)
        upper = b.vector("max", 3)
        for axis in range(3):
            if not upper[axis] > lower[axis]:
                raise b.error("max", f"expected max > min on every axis, got {upper} against min {lower}")
        has_density, has_mass = b.has("density"), b.has("mass")
        if has_density == has_mass:
            raise b.error("density", "expected exactly one of density and mass")
        density = b.number("density", positive=True) if has_density else None
        mass = b.number("mass", positive=True) if has_mass else None
        b.finish()
        blocks.append(Block(name, lower, upper, density, mass))  # type: ignore[arg-type]
    t.finish()
    root.finish()
    body = Body(particle, wheelbase, tuple(blocks), source=str(path))
    body.mass_properties()  # surfaces empty-block errors at load time
    return body


@dataclass(frozen=True)
class Load:
    """A carried point mass.

    Attributes
    ----------
    mass : kg
    position : m, body frame, shape (3,)
    at_s : arc length (m) where it is put on (0: from the start)
    until_s : arc length (m) where it is taken off, or None (carried to the end)
    """

    mass: float
    position: tuple[float, float, float]
    at_s: float = 0.0
    until_s: float | None = None

    def active(self, s: float) -> bool:
        """Whether the load is on board at arc length ``s`` (on at at_s, off at until_s)."""
        return self.at_s <= s and (self.until_s is None or s < self.until_s)

    @property
    def mass_properties(self) -> MassProperties:
        """The load as a point mass."""
        zero = (0.0, 0.0, 0.0)
        return MassProperties(self.mass, self.position, (zero, zero, zero))


def loaded_mass_properties(base: MassProperties, loads: Sequence[Load], s: float) -> MassProperties:
    """Mass properties of the robot with the loads that are on board at arc length ``s``."""
    on = [load.mass_properties for load in loads if load.active(s)]
    return base.combine(on) if on else base


def load_events(loads: Sequence[Load]) -> list[float]:
    """Sorted arc lengths where the set of carried loads changes."""
    events = {load.at_s for load in loads if load.at_s > 0} | {load.until_s for load in loads if load.until_s is not None}
    return sorted(events)
