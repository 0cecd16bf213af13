"""Recursive least squares with exponential forgetting and the usual safeguards.

Estimates theta in ``y(k) = phi(k)^T theta + e(k)``. Update (forgetting factor
lambda, 0 < lambda <= 1)::

    eps = y - phi^T theta                       (a-priori prediction error)
    K   = P phi / (lambda + phi^T P phi)
    theta <- theta + K eps
    P   <- (P - K phi^T P) / lambda

Safeguards against the known failure modes of RLS in closed loop:

- **Dead zone**: no update while ``|eps| <= dead_zone`` (errors at the noise
  level carry no information, and updating on them makes the estimate drift).
- **Update only when asked**: the caller decides whether the data excite the
  model (:meth:`update` with ``excited=False`` does nothing). Forgetting is
  applied only on updates, so P cannot wind up (grow like lambda^-k) while
  the signals are constant.
- **Covariance bound**: the trace of P is kept at most ``trace_max``
  (scaled down, directions kept), bounding the gain after long excitation
  gaps.
- **Parameter projection**: ``theta`` is clipped to the box ``[lower, upper]``
  and an optional ``accept(theta)`` predicate can veto an update (e.g. an
  unstable or sign-flipped model); a vetoed update leaves theta and P as
  they were.

Meant for a handful of parameters, updated every control period: the
arithmetic is plain Python (numpy's per-call overhead dominates at n <= 4).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


class RecursiveLeastSquares:
    """RLS estimator of ``theta`` (n parameters).

    Parameters
    ----------
    theta0
        Initial estimate, shape (n,).
    covariance0
        Initial covariance, shape (n,) (a diagonal) or (n, n).
    forgetting
        Forgetting factor lambda in (0, 1].
    dead_zone
        Prediction-error magnitude (units of y) below which no update happens.
    trace_max
        Upper bound of trace(P).
    lower, upper
        Parameter box, shape (n,); -inf / inf where unbounded.
    accept
        Optional predicate on a candidate theta (a tuple of n floats); False rejects the update.

    Attributes
    ----------
    updates, rejected : counts of accepted and vetoed updates
    """

    def __init__(
        self,
        theta0: ArrayLike,
        covariance0: ArrayLike,
        *,
        forgetting: float = 0.98,
        dead_zone: float = 0.0,
        trace_max: float = math.inf,
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        accept: Callable[[tuple[float, ...]], bool] | None = None,
    ) -> None:
        theta = np.asarray(theta0, dtype=float).reshape(-1)
        n = theta.shape[0]
        cov = np.asarray(covariance0, dtype=float)
        P = np.diag(cov) if cov.ndim == 1 else cov
        if P.shape != (n, n):
            raise ValueError(f"covariance0 must have shape ({n},) or ({n}, {n}), got {cov.shape}")
        if not 0.0 < forgetting <= 1.0:
            raise ValueError(f"forgetting must lie in (0, 1], got {forgetting!r}")
        self.n = n
        self._theta = theta.tolist()
        self._P = P.tolist()
        self.forgetting = float(forgetting)
        self.dead_zone = float(dead_zone)
        self.trace_max = float(trace_max)
        self.lower = [-math.inf] * n if lower is None else [float(v) for v in np.asarray(lower).reshape(n)]
        self.upper = [math.inf] * n if upper is None else [float(v) for v in np.asarray(upper).reshape(n)]
        self.accept = accept
        self.updates = 0
        self.rejected = 0

    @property
    def theta(self) -> FloatArray:
        """The estimate, shape (n,)."""
        return np.array(self._theta)

    @property
    def P(self) -> FloatArray:
        """The covariance, shape (n, n)."""
        return np.array(self._P)

    def predict(self, phi: Sequence[float]) -> float:
        """Model output ``phi^T theta`` for a regressor of n numbers."""
        return sum(p * t for p, t in zip(phi, self._theta))

    def update(self, phi: Sequence[float], y: float, excited: bool = True) -> bool:
        """One RLS step with regressor ``phi`` (n numbers) and measurement ``y``; True when theta changed."""
        if not excited:
            return False
        if self.n == 1:
            return self._update_scalar(float(phi[0]), y)
        n, P, th = self.n, self._P, self._theta
        eps = y - sum(phi[i] * th[i] for i in range(n))
        if not math.isfinite(eps) or abs(eps) <= self.dead_zone:
            return False
        p_phi = [sum(P[i][j] * phi[j] for j in range(n)) for i in range(n)]
        denom = self.forgetting + sum(phi[i] * p_phi[i] for i in range(n))
        gain = [p / denom for p in p_phi]
        cand = tuple(min(max(th[i] + gain[i] * eps, self.lower[i]), self.upper[i]) for i in range(n))
        if self.accept is not None and not self.accept(cand):
            self.rejected += 1
            return False
        lam = self.forgetting
        new_p = [[(P[i][j] - gain[i] * p_phi[j]) / lam for j in range(n)] for i in range(n)]
        for i in range(n):  # keep it symmetric
            for j in range(i + 1, n):
                m = 0.5 * (new_p[i][j] + new_p[j][i])
                new_p[i][j] = new_p[j][i] = m
        trace = sum(new_p[i][i] for i in range(n))
        if trace > self.trace_max:
            scale = self.trace_max / trace
            new_p = [[v * scale for v in row] for row in new_p]
        self._theta, self._P = list(cand), new_p
        self.updates += 1
        return True

    def _update_scalar(self, phi: float, y: float) -> bool:
        """:meth:`update` for one parameter (the same algebra, without the loops)."""
        th, p = self._theta[0], self._P[0][0]
        eps = y - phi * th
        if not math.isfinite(eps) or abs(eps) <= self.dead_zone:
            return False
        p_phi = p * phi
        gain = p_phi / (self.forgetting + phi * p_phi)
        cand = min(max(th + gain * eps, self.lower[0]), self.upper[0])
        if self.accept is not None and not self.accept((cand,)):
            self.rejected += 1
            return False
        self._theta[0] = cand
        self._P[0][0] = min((p - gain * p_phi) / self.forgetting, self.trace_max)
        self.updates += 1
        return True
