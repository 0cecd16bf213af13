"""The tyre law of the driven wheels (isotropic brush model), written once for numpy and CasADi alike.

With slip vector ``s`` (longitudinal, lateral; dimensionless), its magnitude
``|s|`` and ``theta = k / (3 mu)`` (``k`` the slip stiffness per unit load,
:class:`planmpc.robot.Tyre`), the force per unit normal load has the
direction of ``s`` and the magnitude

    F / N = mu (1 - (1 - theta |s|)^3)   for theta |s| < 1,   mu beyond (full sliding)

(Pacejka, *Tyre and Vehicle Dynamics*, 3rd ed. 2012, sec. 3.2: the brush model
with a parabolic pressure distribution, combined slip). Its inverse, the slip
that produces a friction use ``q = F / (mu N) < 1``, is

    |s| = (1 - (1 - q)^(1/3)) / theta,

so a tyre saturates at the slip ``1 / theta = 3 mu / k``: a few per cent on
ice, which is why slip *levels* hardly show ice and slip *growth* does
(:mod:`planmpc.control.slip`).

Users: the plant (:mod:`planmpc.dynamics.tyre`, with the transient slip), the
slip-compensated wheel references (:mod:`planmpc.control.reference`), the slip
detector's compliance model, and the NMPC's sideslip prediction. Functions
take the array library's operations (numpy's by default; ``casadi.sqrt`` and
``casadi.if_else`` for symbols).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

#: Floor (-) of the slip magnitude in the force law, so that its direction is defined at zero slip.
SLIP_EPS = 1e-9

Fn = Callable[..., Any]


def theta(mu: Any, slip_stiffness: Any) -> Any:
    """``k / (3 mu)`` (-): the inverse of the slip at which the tyre saturates."""
    return slip_stiffness / (3.0 * mu)


def saturation_slip(mu: Any, slip_stiffness: Any) -> Any:
    """Slip magnitude (-) at which the whole contact slides: ``3 mu / k``."""
    return 3.0 * mu / slip_stiffness


def force_per_load(slip_x: Any, slip_y: Any, mu: Any, slip_stiffness: Any, sqrt: Fn = np.sqrt, where: Fn = np.where) -> tuple[Any, Any, Any]:
    """Brush-model force per unit normal load, and the friction use.

    Parameters
    ----------
    slip_x, slip_y
        Slip (-), longitudinal and lateral.
    mu
        Friction coefficient (-), > 0.
    slip_stiffness
        k = C / N (-): force per unit slip per unit load at small slip.
    sqrt, where
        The array library's square root and ``where(cond, a, b)`` (``casadi.if_else`` for symbols).

    Returns
    -------
    (fx, fy, use)
        Force per unit load (-, multiply by N for newtons) along body x and y,
        and ``|F| / (mu N)`` in [0, 1] (1: the whole contact slides).
    """
    mag = sqrt(slip_x * slip_x + slip_y * slip_y + SLIP_EPS * SLIP_EPS)
    x = slip_stiffness * mag / (3.0 * mu)
    adhesion = x < 1.0
    per_slip = where(adhesion, slip_stiffness / 3.0 * (3.0 - 3.0 * x + x * x), mu / mag)
    one_minus = 1.0 - x
    use = where(adhesion, 1.0 - one_minus * one_minus * one_minus, 1.0)
    return per_slip * slip_x, per_slip * slip_y, use


def slip_for_use(use: Any, mu: Any, slip_stiffness: Any) -> Any:
    """Slip magnitude (-) at which the tyre delivers friction use ``use`` in [0, 1): ``(1 - (1 - use)^(1/3)) / theta``."""
    return (1.0 - (1.0 - use) ** (1.0 / 3.0)) / theta(mu, slip_stiffness)


def slip_for_force(fx: Any, fy: Any, n: Any, mu: Any, slip_stiffness: float, use_cap: float) -> tuple[Any, Any]:
    """Slip (-) that makes the tyre produce the force (fx, fy) (N) under load n (N), numpy (mu may be an array).

    The friction use is capped at ``use_cap`` < 1 (the inverse diverges at 1).
    """
    if isinstance(fx, float) and isinstance(fy, float) and isinstance(n, float) and isinstance(mu, float):
        # one contact, as the controllers ask every period: the same arithmetic without numpy's per-call cost
        mag_s = float(np.hypot(fx, fy))
        use_s = min(mag_s / (mu * max(n, 1e-9)), use_cap)
        scale_s = slip_for_use(use_s, mu, slip_stiffness) / mag_s if mag_s > 0 else 0.0
        return fx * scale_s, fy * scale_s
    fx, fy, n = np.asarray(fx, dtype=float), np.asarray(fy, dtype=float), np.asarray(n, dtype=float)
    mag = np.hypot(fx, fy)
    use = np.minimum(mag / (mu * np.maximum(n, 1e-9)), use_cap)
    size = slip_for_use(use, mu, slip_stiffness)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(mag > 0, size / np.where(mag > 0, mag, 1.0), 0.0)
    return fx * scale, fy * scale


def rim_speed(ground: Any, slip: Any) -> Any:
    """The rim speed (m/s) that gives longitudinal slip ``slip`` (-) at contact speed ``ground`` (m/s), numpy.

    The slip is ``(omega R - u) / max(|omega R|, |u|)`` (the plant's definition): driving (slip along the
    motion) the rim runs ahead, ``u / (1 - |s|)``; braking it lags, ``u (1 - |s|)``.
    """
    if isinstance(ground, float) and isinstance(slip, float):  # one wheel, every control period
        if (slip >= 0) == (ground >= 0):
            return ground / max(1.0 - abs(slip), 1e-3)
        return ground * (1.0 - abs(slip))
    ground, slip = np.asarray(ground, dtype=float), np.asarray(slip, dtype=float)
    drive = (slip >= 0) == (ground >= 0)
    return np.where(drive, ground / np.maximum(1.0 - np.abs(slip), 1e-3), ground * (1.0 - np.abs(slip)))
