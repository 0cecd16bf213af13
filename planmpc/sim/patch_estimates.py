"""How well a friction-learning controller learned each patch of the floor, from its run's log.

Used by ``simulate --json`` (``mu_patches``), the experiment's report and the sweep's results lines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..problem import Problem
from .result import SimLog

#: Relative accuracy the friction estimate should reach on each patch (issue 6: 20 %).
MU_TOLERANCE = 0.2
#: Time after the first detection on a patch before the estimate is judged (s): the event's smoothing.
MU_SETTLE = 0.2


@dataclass(frozen=True)
class PatchEstimate:
    """How well the combined controller learned one friction patch.

    Attributes
    ----------
    s_start, s_end, mu : the patch (m, m, -)
    detected : slip was detected while the robot was on the patch
    t_detect : time of the first detection on the patch (s), None if not detected
    t_enter : time the robot reached the patch (s), None if it never did
    mu_learned : median over the run's time on the patch of what the slip evidence there taught (-),
        None if it taught nothing there
    mu_median, mu_worst : median and worst estimate on the patch after detection (-), slipping or not: the
        belief the controller planned with (off the slip it relaxes towards the prior, see
        :mod:`planmpc.control.friction_belief`)
    rel_error_median, rel_error_worst : their relative errors against the patch's mu (-)
    mu_after : the highest estimate between the patch's end and the next patch (or the path's end) (-)
    recovered : mu_after is within 10 % of the nominal mu: grip came back before the next patch
    """

    s_start: float
    s_end: float
    mu: float
    detected: bool
    t_enter: float | None
    t_detect: float | None
    mu_learned: float | None
    mu_median: float | None
    mu_worst: float | None
    rel_error_median: float | None
    rel_error_worst: float | None
    mu_after: float | None
    recovered: bool | None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return dict(self.__dict__)


def patch_estimates(problem: Problem, log: SimLog) -> tuple[PatchEstimate, ...]:
    """Judge the friction estimate logged in ``log`` (a run of ``problem``) on each of the problem's patches.

    Empty when the controller logs no estimate (``ctrl_mu_est``) or estimates nothing (all NaN).
    """
    if "ctrl_mu_est" not in log.columns or not np.isfinite(log["ctrl_mu_est"]).any():
        return ()
    t, s, mu_est, slipping = log["t"], log["s"], log["ctrl_mu_est"], log["ctrl_slipping"] > 0.5
    nominal = problem.surface.mu
    out = []
    for patch in problem.surface.patches:
        on = (s >= patch.s_start) & (s < patch.s_end)
        t_enter = float(t[on][0]) if on.any() else None
        hit = on & slipping
        t_detect = float(t[hit][0]) if hit.any() else None
        judged = on & (t >= (t_detect or math.inf) + MU_SETTLE)
        med = worst = rel_med = rel_worst = learned = None
        if "ctrl_mu_learned" in log.columns:
            taught = on & np.isfinite(log["ctrl_mu_learned"])
            if taught.any():
                learned = float(np.median(log["ctrl_mu_learned"][taught]))
        if judged.any():
            est = mu_est[judged]
            rel = np.abs(est - patch.mu) / patch.mu
            med, rel_med = float(np.median(est)), float(np.median(rel))
            k = int(np.argmax(rel))
            worst, rel_worst = float(est[k]), float(rel[k])
        # After the patch, up to the next one (or the end): does the estimate come back to nominal?
        following = [p.s_start for p in problem.surface.patches if p.s_start >= patch.s_end]
        after = (s >= patch.s_end) & (s < min(following, default=np.inf))
        mu_after = float(np.max(mu_est[after])) if after.any() and on.any() else None
        recovered = None if mu_after is None else bool(abs(mu_after - nominal) <= 0.1 * nominal)
        out.append(
            PatchEstimate(patch.s_start, patch.s_end, patch.mu, t_detect is not None, t_enter, t_detect, learned, med, worst, rel_med, rel_worst, mu_after, recovered)
        )
    return tuple(out)


