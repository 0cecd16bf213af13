"""The clairvoyant error bound: the least worst-case distance from the path any controller could reach.

The question: a controller follows the nominal plan (the optimal profile on
the nominal floor, :func:`planmpc.control.registry.nominal_floor_plan`) and
learns the true floor the instant a wheel touches a patch, and nothing
before. How small can it keep the largest distance of the driven-axle
midpoint from the path over the patch and what follows until it is back on
the path? One optimal control problem answers it per scenario
(:func:`clairvoyant_bound`, :mod:`.robot_ocp`); a cheaper one answers it for
a point with the robot's cornering capacity (:func:`pointmass_bound`,
:mod:`.pointmass`). Both return a :class:`BoundResult` with a
:class:`BoundStatus`: ``no_patch`` (nothing to bound, value None), ``solved``
or ``failed`` (ipopt's reason).

The problem
-----------
- Window (:mod:`.window`): from the first patch's start s0 to the last
  patch's end plus ``after`` (4 m) or the plan's final crawl below 0.3 m/s.
  With several patches the program knows them all from s0: more knowledge
  than a controller has, so still a lower bound, a looser one
  (``windows="each"`` bounds each group of patches alone instead: tighter, but
  it assumes the robot is back on the plan at each group).
- Start: on the path (e = chi = 0, no sideslip) at the plan's speed; the
  yaw rate anywhere between the plan's over the last ``lead_in`` (0.5 m)
  before s0 and just after it (controllers round the plan's yaw-rate steps at
  junctions). :class:`EntryState` replaces it with a given state (a run's).
- End: back on the path at no more than the plan's speed there, from where
  the nominal plan goes on.
- Model: the rigid robot on its three contacts with the quasi-static loads,
  the friction circles of both driven wheels at the true mu (the split of
  the lateral force free), the castor without side force, ``|du/dt| <=
  a_max`` and both motors' current and voltage; the loads on board by s. Not
  ``v_max``, ``omega_max`` or ``alpha_max``: planning limits, not physics.
  The axle may slide sideways (``sideslip``, see :mod:`.robot_ocp`).
- Objective: the largest |e| over the window's nodes.

Why it is a lower bound, and where that rests on assumptions
------------------------------------------------------------
Every motion of the real robot from the same start, with tyres that never
give more than mu N, is a feasible motion of the program (a relaxation): the
program's optimum is at most the real error. The argument holds for the
continuous problem with its global optimum, and these qualify it:

- the start: a controller that meets the patch slower than the plan, or
  already off the path, is not covered (the combined controller on ice met
  at a curve's entry is a few per cent slower than the plan, which is worth
  centimetres); give its :class:`EntryState` to bound that run;
- the end condition (back on the path within the window) binds only if
  ``after`` is too short to recover on the dry floor;
- the motors are checked at the wheels' rolling speeds without slip, in
  steady state (as the planners do), which is not a relaxation while a wheel
  spins; they never bind on the low-friction patches tried here;
- ``sideslip="free"`` (default) is the widest relaxation (any tyre force
  inside its circle while sliding), so valid but loose; ``"tyre"`` keeps only
  what tyres that push against their slip allow (tighter; the relaxation
  length's lag left out); ``"none"`` is the planners' no-slip model, not a
  relaxation;
- ipopt finds a local optimum of a non-convex program; the discretised
  program (controls constant per interval, constraints at the nodes) has a
  value that changes with the grid (see the README for the numbers).

The point-mass bound uses a capacity circle of radius c mu g, c the robot's
cornering capacity (:mod:`.capacity`) at the plan's speed; it is not a
relaxation of the robot (the robot accelerates harder than it corners, and a
sliding robot can point its tyre forces elsewhere), but cheap, well
conditioned and converged with the grid. Measured on generated S-curves
(``tests/test_clairvoyant.py``): the free-sliding robot bound is at most the
point-mass bound.
"""

from __future__ import annotations

from .bound import clairvoyant_bound, pointmass_bound
from .capacity import cornering_capacity
from .result import BoundResult, BoundStatus
from .window import SIDESLIP_MODELS, WINDOW_MODES, BoundOptions, EntryState

__all__ = [
    "BoundOptions",
    "BoundResult",
    "BoundStatus",
    "EntryState",
    "SIDESLIP_MODELS",
    "WINDOW_MODES",
    "clairvoyant_bound",
    "cornering_capacity",
    "pointmass_bound",
]
