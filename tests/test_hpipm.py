"""HPIPM called directly: the same QP steps as through CasADi's interface, and the stage-form checks."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planmpc.control.nmpc import NmpcSettings, Ocp, rti
from planmpc.control.nmpc.hpipm import HpipmOcpQp, HpipmUnavailable
from planmpc.loader import PROBLEMS_DIR, load_problem, parse_problem


def icy_fig4():
    """paper-fig4 with ice across its arc: QPs with friction rows active, and the belief dropping."""
    import tomllib

    path = PROBLEMS_DIR / "paper-fig4.toml"
    data = tomllib.loads(path.read_text() + "\n[surface]\nmu = 0.8\n[[surface.patches]]\ns = [4.0, 5.0]\nmu = 0.15\n")
    return parse_problem(data, path)


@pytest.fixture(scope="module")
def qps():
    """QPs of a combined run on paper-fig4 with ice on its arc, as the direct backend received them (linearisation and bounds)."""
    from planmpc.sim.simulator import simulate

    captured: list[tuple[rti._HpipmBackend, dict[str, np.ndarray]]] = []
    solve = rti._HpipmBackend.solve

    def spy(self, guess, lbz, ubz, shift):  # type: ignore[no-untyped-def]
        if len(captured) < 200:
            lin = self.lin
            captured.append((self, {"jac": lin.jac.copy(), "g": lin.g.copy(), "hess": lin.hess.copy(), "grad": lin.grad.copy(),
                                    "guess": guess.copy(), "lbz": lbz.copy(), "ubz": ubz.copy()}))
        return solve(self, guess, lbz, ubz, shift)

    rti._HpipmBackend.solve = spy  # type: ignore[method-assign]
    try:
        # HPIPM's own tolerances here, so that the routes can be compared tightly (the default's are looser)
        simulate(icy_fig4(), "combined", 0, controller_options={"nmpc_settings": NmpcSettings(qp_tolerance=None)})
    finally:
        rti._HpipmBackend.solve = solve  # type: ignore[method-assign]
    assert len(captured) >= 60
    return captured[::8]


def test_direct_steps_equal_casadis_hpipm_and_osqp(qps):
    backend = qps[0][0]
    ocp, lin = backend.ocp, backend.lin
    through_casadi = rti._ConicBackend(ocp, lin, rti.QpSolver.HPIPM_CASADI)
    for _, data in qps:
        lin.jac[:], lin.g[:], lin.hess[:], lin.grad[:] = data["jac"], data["g"], data["hess"], data["grad"]
        step, iterations, message, ok = backend.solve(data["guess"], data["lbz"], data["ubz"], False)
        ref, _, _, ref_ok = through_casadi.solve(data["guess"], data["lbz"], data["ubz"], False)
        assert ok and ref_ok, message
        assert 0 < iterations <= ocp.settings.qp_max_iter
        # The same solver and tolerances on the same numbers; measured differences up to 8e-5 (iterations
        # end at slightly different points where an iteration's rounding differs).
        assert np.max(np.abs(step - ref)) < 1e-3
        # The step meets the linearised constraints (the bounds exactly: HPIPM's tolerance).
        assert np.all(step >= data["lbz"] - data["guess"] - 1e-6)
        assert np.all(step <= data["ubz"] - data["guess"] + 1e-6)
        lin_g = data["g"] + _jac_times(lin, data["jac"], step)
        assert np.all(lin_g >= ocp.lbg - 1e-5) and np.all(lin_g <= ocp.ubg + 1e-5)


def test_the_default_tolerance_takes_fewer_iterations_for_nearly_the_same_steps(qps):
    tight = qps[0][0]
    ocp, lin = tight.ocp, tight.lin
    assert ocp.settings.qp_tolerance is None and NmpcSettings().qp_tolerance == 1e-3
    jr, jc = (np.asarray(v, dtype=np.intp) for v in lin.jac_sp.get_triplet())
    hr, hc = (np.asarray(v, dtype=np.intp) for v in lin.hess_sp.get_triplet())
    loose = HpipmOcpQp(ocp, jr, jc, hr, hc, _sample(lin, ocp),
                       mode="speed", iter_max=ocp.settings.qp_max_iter, inf_bound=rti.CONIC_INF, tolerance=1e-3)
    iterations = {"tight": 0, "loose": 0}
    for _, data in qps:
        args = (data["jac"], data["g"], data["hess"], data["grad"], ocp.lbg, ocp.ubg, data["lbz"] - data["guess"], data["ubz"] - data["guess"])
        ref, n_tight, status_tight = tight.qp.solve(*args)
        step, n_loose, status_loose = loose.solve(*args)
        assert status_tight == status_loose == 0
        iterations["tight"] += n_tight
        iterations["loose"] += n_loose
        # measured on all 97 QPs of this run: 7e-4 median, 0.022 at most (units of the variables: m, rad, m/s, ...)
        assert np.max(np.abs(step - ref)) < 0.05
    assert iterations["loose"] < 0.85 * iterations["tight"]


def _sample(lin: rti._Linearisation, ocp: Ocp) -> np.ndarray:
    lin(np.zeros(ocp.nz), np.zeros(ocp.np))
    return lin.jac.copy()


def _jac_times(lin: rti._Linearisation, jac: np.ndarray, d: np.ndarray) -> np.ndarray:
    rows, cols = (np.asarray(v) for v in lin.jac_sp.get_triplet())
    out = np.zeros(lin.g.shape[0])
    np.add.at(out, rows, jac * d[cols])
    return out


def test_the_default_rti_solver_calls_hpipm_directly():
    problem = load_problem("paper-fig4")
    ocp = Ocp.shared(problem.robot, problem.limits, NmpcSettings())
    assert isinstance(rti.RtiSolver(ocp)._backend, rti._HpipmBackend)
    assert isinstance(rti.RtiSolver(ocp, "hpipm-casadi")._backend, rti._ConicBackend)


def test_a_qp_outside_the_stage_form_is_refused(qps):
    backend = qps[0][0]
    ocp, lin = backend.ocp, backend.lin
    rows, cols = (np.asarray(v, dtype=np.intp) for v in lin.jac_sp.get_triplet())
    hrows, hcols = (np.asarray(v, dtype=np.intp) for v in lin.hess_sp.get_triplet())
    sample = np.ones(len(rows))
    HpipmOcpQp(ocp, rows, cols, hrows, hcols, sample)  # the real structure is accepted
    far = cols.copy()
    far[0] = ocp.nz - 1  # a first-stage row reaching the last state
    with pytest.raises(HpipmUnavailable, match="beyond its stage"):
        HpipmOcpQp(ocp, rows, far, hrows, hcols, sample)
    coupled_rows, coupled_cols = np.append(hrows, 0), np.append(hcols, ocp.nz - 1)
    with pytest.raises(HpipmUnavailable, match="couples two stages"):
        HpipmOcpQp(ocp, rows, cols, coupled_rows, coupled_cols, sample)
    with pytest.raises(HpipmUnavailable, match="x_{k\\+1} - F"):
        HpipmOcpQp(ocp, rows, cols, hrows, hcols, 2.0 * sample)


def test_without_the_library_the_rti_falls_back_to_casadis_interface(monkeypatch):
    from planmpc.control.nmpc import hpipm

    def unavailable() -> None:
        raise HpipmUnavailable("no HPIPM library beside CasADi")

    monkeypatch.setattr(hpipm, "load_library", unavailable)
    problem = load_problem("paper-fig4")
    settings = dataclasses.replace(NmpcSettings())
    ocp = Ocp.shared(problem.robot, problem.limits, settings)
    assert isinstance(rti.RtiSolver(ocp)._backend, rti._ConicBackend)
