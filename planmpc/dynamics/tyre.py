"""Tyre contact of the driven wheels: transient slip and an isotropic brush model, symbolic (CasADi).

Which model and why
-------------------
The steady-state force law (written once, in :mod:`planmpc.tyre_law`) is the
**isotropic brush model with a parabolic pressure distribution** (Pacejka, *Tyre and Vehicle Dynamics*, 3rd ed. 2012,
sec. 3.2, combined slip). With slip vector ``s`` (longitudinal, lateral), its
magnitude ``|s|`` and ``theta = C / (3 mu N)`` (C the slip stiffness) the force
has the direction of ``s`` and the magnitude
``F = mu N (1 - (1 - theta |s|)^3)`` for ``theta |s| < 1`` and ``F = mu N``
beyond (full sliding). Chosen because

- the resultant never exceeds ``mu N``, exactly, for any combination of
  longitudinal and lateral slip (one formula for combined slip: no friction
  ellipse fitted on top of two separate curves);
- it is smooth: C^2 at the onset of full sliding (the cubic meets the plateau
  with zero first and second derivative), which explicit integration and the
  NMPC's derivatives both like;
- it needs only the slip stiffness and mu, whereas a magic formula needs fitted
  coefficients that no one has measured for this robot's wheels.

It has no friction drop after the peak (sliding friction equals the peak): a
stated simplification. The slip stiffness is proportional to the load,
``C = slip_stiffness * N``, so the force per unit load depends on slip and mu
only; the normal loads can then be solved exactly (:mod:`.model`).

Slip definition and zero speed
------------------------------
Contact-point velocity in the body frame ``(u_w, v_w)``, rim speed
``omega R``. Slip velocity ``V_s = (omega R - u_w, -v_w)`` (the direction the
tyre pushes the ground back). Reference speed
``V_ref = sqrt(max(|omega R|, |u_w|)^2 + speed_floor^2)`` (the max is smoothed).
The steady slip ``V_s / V_ref`` is the bounded slip ratio
``(omega R - u_w) / max(|omega R|, |u_w|)`` longitudinally (in [-1, 1] while
the wheel turns in the direction of travel: 1 spinning on the spot, -1
locked; up to 2 in magnitude if it turns backwards) and ``-v_w / V_ref``
laterally. The contact does not reach it instantly: the slip
is a state that relaxes over the relaxation length sigma (Pacejka sec. 7.2,
the single-contact-point transient model, with V_ref in place of |V_x|):

    sigma ds/dt = V_s - V_ref s

This keeps the model well defined and non-stiff at and near zero speed: at
standstill the contact acts as a spring of stiffness C / sigma (N/m), and the
fastest mode is the wheel inertia on that spring instead of the
``C / (V J)`` blow-up of an algebraic slip ratio as V -> 0. ``speed_floor``
bounds the reference speed from below, so a wheel sliding sideways at rest
still sees a finite (saturated) slip.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from .. import tyre_law
from ..tyre_law import SLIP_EPS  # noqa: F401 - re-exported

#: Smoothing speed (m/s) of the absolute values inside the reference speed's max.
ABS_EPS = 1e-4

Sym = Any  # casadi.SX or casadi.MX


def smooth_abs(x: Sym, eps: float = ABS_EPS) -> Sym:
    """sqrt(x^2 + eps^2): |x| with a rounded corner of width eps."""
    return ca.sqrt(x * x + eps * eps)


def reference_speed(rim_speed: Sym, contact_vx: Sym, speed_floor: Sym) -> Sym:
    """Slip reference speed ``sqrt(max(|omega R|, |u_w|)^2 + floor^2)`` (m/s), max smoothed."""
    a, b = smooth_abs(rim_speed), smooth_abs(contact_vx)
    biggest = 0.5 * (a + b + smooth_abs(a - b))
    return ca.sqrt(biggest * biggest + speed_floor * speed_floor)


def slip_velocity(rim_speed: Sym, contact_vx: Sym, contact_vy: Sym) -> tuple[Sym, Sym]:
    """Slip velocity (m/s) ``(omega R - u_w, -v_w)``: the tyre's force points this way."""
    return rim_speed - contact_vx, -contact_vy


def slip_rate(slip_x: Sym, slip_y: Sym, vs_x: Sym, vs_y: Sym, v_ref: Sym, relaxation_length: Sym) -> tuple[Sym, Sym]:
    """Time derivative (1/s) of the transient slip: ``(V_s - V_ref s) / sigma``."""
    return (vs_x - v_ref * slip_x) / relaxation_length, (vs_y - v_ref * slip_y) / relaxation_length


def brush_force_per_load(slip_x: Sym, slip_y: Sym, mu: Sym, slip_stiffness: Sym) -> tuple[Sym, Sym, Sym]:
    """Isotropic brush-model force per unit normal load, and the friction use: :func:`planmpc.tyre_law.force_per_load` on symbols."""
    return tyre_law.force_per_load(slip_x, slip_y, mu, slip_stiffness, ca.sqrt, ca.if_else)


def steady_slip(rim_speed: Sym, contact_vx: Sym, contact_vy: Sym, speed_floor: Sym) -> tuple[Sym, Sym]:
    """Kinematic (steady) slip ``V_s / V_ref``: the "true" slip ratio (longitudinal) and the lateral slip."""
    v_ref = reference_speed(rim_speed, contact_vx, speed_floor)
    vs_x, vs_y = slip_velocity(rim_speed, contact_vx, contact_vy)
    return vs_x / v_ref, vs_y / v_ref
