"""Every documented JSON key of every command against its value, from an independent source where one exists.

The sources: the problem file itself (parsed here with tomllib and the
geometry done by hand), dense sampling of the trajectory (extrema bounded
from both sides), the project's quasi-static model evaluated here on a fine
time grid (friction use), the CSV the same command writes, and relations
between keys that must hold exactly. docs/cli.md names the keys;
tests/test_cli_contract.py checks the names, this file the values.
"""

from __future__ import annotations

import csv
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from planmpc.cli import main
from planmpc.loader import PROBLEMS_DIR, load_problem

LIMIT_DEFAULTS = {"v_max": 2.0, "a_max": 1.5, "omega_max": 2.0, "alpha_max": 1.5, "j_max": 3.0}


def run_json(capsys, *argv):
    code = main([*argv, "--json", "-q"])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


def toml(name: str) -> dict:
    return tomllib.loads((PROBLEMS_DIR / f"{name}.toml").read_text())


def hand_geometry(doc: dict) -> list[dict]:
    """Sections of a sections-path, integrated by hand: type, length, radius, turn, start and end poses, curvature."""
    path = doc["path"]
    x, y = path.get("start", [0.0, 0.0])
    h = math.radians(path.get("heading_deg", 0.0))
    out = []
    for sec in path["sections"]:
        start = (x, y, h)
        if sec["type"] == "line":
            length = sec["length"] if "length" in sec else math.hypot(sec["to"][0] - x, sec["to"][1] - y)
            x, y = x + length * math.cos(h), y + length * math.sin(h)
            item = {"type": "line", "length": length, "kappa": 0.0}
        else:
            r, turn = sec["radius"], math.radians(sec["turn_deg"])
            side = math.copysign(r, turn)
            cx, cy = x - side * math.sin(h), y + side * math.cos(h)  # centre
            h2 = h + turn
            x, y = cx + side * math.sin(h2), cy - side * math.cos(h2)
            h = h2
            item = {"type": "arc", "length": r * abs(turn), "radius": r, "turn_deg": sec["turn_deg"], "kappa": math.copysign(1 / r, turn)}
        item.update(start=start, end=(x, y, h), v_max=sec.get("v_max"))
        out.append(item)
    return out


def wrap_deg(rad: float) -> float:
    return math.degrees((rad + math.pi) % (2 * math.pi) - math.pi)


def dense_friction_use(problem, traj, dt: float = 2e-4) -> tuple[np.ndarray, np.ndarray]:
    """Friction use of the quasi-static model on a fine time grid (s, use), evaluated here, not by the checker."""
    from planmpc.quasistatic import friction_use, wheel_forces

    t = np.arange(0.0, traj.duration, dt)
    smp = traj.at_time(t)
    use = np.zeros(len(t))
    mu = problem.surface.mu_at_s(smp.s)
    props = [problem.mass_properties_at(float(s)) for s in smp.s]
    keys = {}
    for i, p in enumerate(props):
        keys.setdefault(p, []).append(i)
    for p, idx in keys.items():
        idx = np.array(idx)
        f = wheel_forces(problem.robot, p, smp.v[idx], smp.a[idx], smp.curvature[idx])
        use[idx] = friction_use(f, mu[idx])
    return smp.s, use


# -- problems ----------------------------------------------------------------
def test_problems_json_values(capsys):
    out = run_json(capsys, "problems")
    files = sorted(PROBLEMS_DIR.glob("*.toml"))
    assert [p["name"] for p in out["problems"]] == [f.stem for f in files]
    for item, file in zip(out["problems"], files):
        doc = tomllib.loads(file.read_text())
        assert item["description"] == doc.get("description", "")
        if "sections" in doc["path"]:
            assert item["length"] == pytest.approx(sum(s["length"] for s in hand_geometry(doc)), rel=1e-12)
        else:
            assert item["length"] == pytest.approx(load_problem(file.stem).path.length, rel=1e-12)
            assert item["length"] > 0


# -- check -------------------------------------------------------------------
@pytest.mark.parametrize("name", ["paper-course", "payload"])
def test_check_json_values(capsys, name):
    doc = toml(name)
    out = run_json(capsys, "check", name)
    assert out["name"] == doc.get("name", name) and out["description"] == doc.get("description", "")
    assert Path(out["source"]) == PROBLEMS_DIR / f"{name}.toml"
    secs = hand_geometry(doc)
    assert out["length"] == pytest.approx(sum(s["length"] for s in secs), rel=1e-12)
    assert out["v_start"] == doc["path"].get("v_start", 0.0) and out["v_end"] == doc["path"].get("v_end", 0.0)
    assert len(out["sections"]) == len(secs)
    for got, want in zip(out["sections"], secs):
        assert got["type"] == want["type"] and got["length"] == pytest.approx(want["length"], rel=1e-12)
        assert got["v_max"] == want["v_max"]
        for key in ("start", "end"):
            x, y, h = want[key]
            assert got[key][:2] == pytest.approx([x, y], abs=1e-9)
            assert math.isclose((got[key][2] - wrap_deg(h) + 180) % 360 - 180, 0.0, abs_tol=1e-9)
        if want["type"] == "arc":
            assert got["radius"] == want["radius"] and got["turn_deg"] == pytest.approx(want["turn_deg"], rel=1e-12)
        else:
            assert "radius" not in got and "turn_deg" not in got
    for key, default in LIMIT_DEFAULTS.items():
        assert out["limits"][key] == doc.get("limits", {}).get(key, default)
    robot = out["robot"]
    assert (robot["mass"], robot["yaw_inertia"], robot["lr"], robot["lf"]) == pytest.approx((40.0, 2.627, 0.1, 0.3), rel=1e-12)
    assert (robot["track"], robot["wheel_radius"], robot["cg_height"], robot["wheel_inertia"]) == pytest.approx((0.5, 0.1, 0.2, 0.02), rel=1e-12)
    assert robot["body"] is None
    surface = doc.get("surface", {})
    assert out["surface"]["mu"] == surface.get("mu", 0.8)
    assert out["surface"]["patches"] == [{"s": p["s"], "mu": p["mu"]} for p in surface.get("patches", [])]
    assert out["loads"] == [
        {"mass": ld["mass"], "position": ld["position"], "at_s": ld.get("at_s", 0.0), "until_s": ld.get("until_s")}
        for ld in doc.get("loads", [])
    ]
    # the heuristic's friction use, against the quasi-static model evaluated here on a 0.2 ms grid
    problem = load_problem(name)
    from planmpc.planning import plan_heuristic

    s, use = dense_friction_use(problem, plan_heuristic(problem).trajectory)
    top = float(use.max())
    assert top * (1 - 1e-9) <= out["heuristic_friction_use_max"] <= top * (1 + 2e-3)
    at = out["heuristic_friction_use_max_at_s"]
    assert float(np.max(use[np.abs(s - at) < 0.01])) >= top * (1 - 2e-3)


def test_check_motor_check_values(tmp_path, capsys):
    out = run_json(capsys, "check", "paper-course")
    mc = out["motor_check"]
    # README: 85% of the voltage and 58% of the current at the worst corner, for the default motors
    assert mc["voltage_ratio"] == pytest.approx(0.85, abs=0.005) and mc["current_ratio"] == pytest.approx(0.58, abs=0.005)
    assert mc["ok"] is True
    weak = tmp_path / "weak.toml"
    weak.write_text('[robot.motor]\nvoltage_max = 12.0\n[path]\n[[path.sections]]\ntype = "line"\nlength = 3.0\n')
    mc = run_json(capsys, "check", str(weak))["motor_check"]
    # back-EMF alone at 2 m/s needs 0.7 V s/rad * 20 rad/s = 14 V > 12 V
    assert mc["voltage_ratio"] > 14.0 / 12.0 and mc["ok"] is False


def test_check_friction_warning_only_above_one(capsys):
    assert main(["check", "paper-course"]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("planmpc: warning: the heuristic profile uses 1.60")
    assert main(["check", "paper-fig4"]) == 0
    assert capsys.readouterr().err == ""


# -- body --------------------------------------------------------------------
def test_body_json_values(capsys):
    body_file = PROBLEMS_DIR / "bodies" / "paper-cart.toml"
    doc = tomllib.loads(body_file.read_text())["body"]
    out = run_json(capsys, "body", str(body_file))
    assert out["mass"] == pytest.approx(sum(b["mass"] for b in doc["blocks"]), rel=1e-12)
    assert [b["name"] for b in out["blocks"]] == [b.get("name", f"block{i}") for i, b in enumerate(doc["blocks"])]
    assert [b["mass"] for b in out["blocks"]] == pytest.approx([b["mass"] for b in doc["blocks"]], rel=1e-12)
    assert out["particles"] == sum(b["particles"] for b in out["blocks"])
    assert out["particle"] == doc["particle"] and out["wheelbase"] == doc["wheelbase"]
    assert out["lr"] == out["cog"][0] and out["lf"] == pytest.approx(doc["wheelbase"] - out["cog"][0])
    assert (out["mass"], out["lr"], out["lf"]) == pytest.approx((40.0, 0.1, 0.3), abs=1e-3)  # the paper's cart
    inertia = np.array(out["inertia"])
    assert np.allclose(inertia, inertia.T) and inertia[2, 2] == pytest.approx(2.627, rel=1e-3)
    assert Path(out["source"]) == body_file


def test_body_json_of_a_problem_with_loads(capsys):
    doc = toml("payload")
    out = run_json(capsys, "body", "payload")
    (ld,) = doc["loads"]
    assert out["problem"] == "payload"
    assert (out["mass"], out["lr"], out["lf"], out["wheelbase"]) == pytest.approx((40.0, 0.1, 0.3, 0.4), rel=1e-12)
    length = sum(s["length"] for s in hand_geometry(doc))
    edges = [0.0, ld["at_s"], ld["until_s"], length]
    assert [iv["s"] for iv in out["intervals"]] == [pytest.approx([a, b]) for a, b in zip(edges[:-1], edges[1:])]
    assert [iv["mass"] for iv in out["intervals"]] == [40.0, 40.0 + ld["mass"], 40.0]
    loaded = out["intervals"][1]
    m = 40.0 + ld["mass"]
    cog = (40.0 * np.array([0.1, 0.0, 0.2]) + ld["mass"] * np.array(ld["position"])) / m
    assert loaded["cog"] == pytest.approx(cog.tolist(), abs=1e-12)
    d_robot, d_load = np.array([0.1, 0.0, 0.2]) - cog, np.array(ld["position"]) - cog
    jzz = 2.627 + 40.0 * (d_robot[0] ** 2 + d_robot[1] ** 2) + ld["mass"] * (d_load[0] ** 2 + d_load[1] ** 2)
    assert loaded["inertia"][2][2] == pytest.approx(jzz, rel=1e-12)
    assert out["intervals"][0]["cog"] == pytest.approx([0.1, 0.0, 0.2])


# -- plan --------------------------------------------------------------------
@pytest.mark.parametrize("profile", ["heuristic", "ruckig", "optimal"])
def test_plan_json_values(tmp_path, capsys, profile):
    name = "paper-course"
    doc = toml(name)
    csv_file = tmp_path / "t.csv"
    code = main(["plan", name, "--profile", profile, "--json", "--csv", str(csv_file), "--dt", "0.001", "-q"])
    captured = capsys.readouterr()
    assert code == 0
    out = json.loads(captured.out)
    problem = load_problem(name)
    secs = hand_geometry(doc)
    assert (out["problem"], out["profile"]) == (name, profile)
    assert out["length"] == pytest.approx(sum(s["length"] for s in secs), rel=1e-12)
    with csv_file.open() as fh:
        rows = np.array([[float(x) for x in r] for r in list(csv.reader(fh))[1:]])
    t, s, v, a = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
    omega = rows[:, 9]
    assert out["total_time"] == pytest.approx(t[-1], rel=1e-8)  # the CSV has 9 significant digits
    assert 0 < out["solve_ms"] < 10_000
    # sections: regions add up, speeds join, the peaks are the CSV's
    jv = out["junction_v"]
    assert len(jv) == len(secs) + 1 and jv[0] == out_v(doc, "v_start") and jv[-1] == out_v(doc, "v_end")
    bounds = np.concatenate([[0.0], np.cumsum([sec["length"] for sec in secs])])
    for i, (sec, want) in enumerate(zip(out["sections"], secs)):
        assert sec["type"] == want["type"] and sec["length"] == pytest.approx(want["length"], rel=1e-12)
        assert sec["d_accel"] + sec["d_cruise"] + sec["d_decel"] == pytest.approx(sec["length"], rel=1e-6)
        assert (sec["v_entry"], sec["v_exit"]) == pytest.approx((jv[i], jv[i + 1]), abs=1e-9)
        on = (s >= bounds[i]) & (s <= bounds[i + 1])
        assert sec["v_peak"] == pytest.approx(float(v[on].max()), abs=2e-3)
        assert sec["v_peak"] <= sec["v_cap"] * (1 + 1e-9)
        assert float(np.abs(a[on]).max()) <= sec["a_limit"] * (1 + 1e-6) + 1e-9
        if profile == "heuristic":
            cap = min(LIMIT_DEFAULTS["v_max"], LIMIT_DEFAULTS["omega_max"] * want.get("radius", math.inf), want["v_max"] or math.inf)
            acc = min(LIMIT_DEFAULTS["a_max"], LIMIT_DEFAULTS["alpha_max"] * want.get("radius", math.inf))
            assert (sec["v_cap"], sec["a_limit"]) == pytest.approx((cap, acc), rel=1e-12)
    assert sum(x["t_accel"] + x["t_cruise"] + x["t_decel"] for x in out["sections"]) == pytest.approx(out["total_time"], rel=1e-9)
    # peaks: exact values, bounded from both sides by dense sampling (every 1 ms, and inside both ends of
    # every segment: the optimal profile has segments shorter than 1 ms at piece boundaries)
    traj = plan_of(problem, profile)
    times = np.sort(np.concatenate([np.arange(0.0, traj.duration, 1e-3), traj.t0 + 1e-9, traj.t0 + traj.duration_k - 1e-9]))
    smp = traj.at_time(times)
    traj_peak = out["peak"]
    for key, col in (("v", smp.v), ("a", smp.a), ("omega", smp.omega), ("alpha", smp.alpha), ("jerk", smp.jerk)):
        dense = float(np.abs(col).max())
        assert dense * (1 - 1e-8) - 1e-12 <= traj_peak[key] <= dense * (1 + 5e-3) + 1e-9, key
    assert float(np.abs(omega).max()) <= traj_peak["omega"] * (1 + 1e-8)  # the CSV's too
    # yaw-rate steps: the junction speed times the curvature jump, signed
    steps = [jv[j + 1] * (secs[j + 1]["kappa"] - secs[j]["kappa"]) for j in range(len(secs) - 1)]
    assert out["omega_steps"] == pytest.approx(steps, abs=1e-6)
    assert any(x < 0 for x in out["omega_steps"]) and any(x > 0 for x in out["omega_steps"])
    # friction use, against the model evaluated here
    fs, use = dense_friction_use(problem, traj)
    top = float(use.max())
    assert top * (1 - 1e-9) <= out["friction_use_max"] <= top * (1 + 2e-3) + 1e-9
    assert float(np.max(use[np.abs(fs - out["friction_use_max_at_s"]) < 0.01])) >= top * (1 - 2e-3)
    # info
    if profile == "heuristic":
        assert out["info"] == {}
    elif profile == "ruckig":
        assert out["info"] == {"jerk": LIMIT_DEFAULTS["j_max"]}
    else:
        info = out["info"]
        assert (info["grid"], info["solver"], info["build_ms"]) == (1000, "fast", 0.0)
        from planmpc.planning.pieces import build_pieces

        assert info["pieces"] == len(build_pieces(problem)) and info["pieces"] >= len(secs) + 2  # 2 patches cut it
        assert set(info["iterations"]) == {"backward", "forward", "evaluations"} and all(n > 0 for n in info["iterations"].values())


def out_v(doc: dict, key: str) -> float:
    return doc["path"].get(key, 0.0)


def plan_of(problem, profile):
    import planmpc

    return planmpc.plan(problem, profile=profile).trajectory


def test_plan_json_optimal_exact_info(capsys):
    out = run_json(capsys, "plan", "paper-fig4", "--profile", "optimal", "--solver", "exact", "--grid", "200")
    info = out["info"]
    assert (info["grid"], info["solver"]) == (200, "exact") and info["iterations"]["ipopt"] > 0 and info["build_ms"] >= 0
    fast = run_json(capsys, "plan", "paper-fig4", "--profile", "optimal", "--grid", "200")
    assert out["total_time"] == pytest.approx(fast["total_time"], rel=2e-3)


def test_plan_json_ruckig_jerk_option(capsys):
    out = run_json(capsys, "plan", "hairpin", "--profile", "ruckig", "--jerk", "2")
    assert out["info"] == {"jerk": 2.0} and out["peak"]["jerk"] == pytest.approx(2.0, rel=1e-9)
    out = run_json(capsys, "plan", "hairpin", "--profile", "ruckig", "--jerk", "inf")
    assert out["info"] == {"jerk": None} and out["peak"]["jerk"] == 0.0


# -- compare -----------------------------------------------------------------
def test_compare_json_values(capsys):
    out = run_json(capsys, "compare", "paper-course")
    assert out["problem"] == "paper-course" and out["length"] == pytest.approx(sum(s["length"] for s in hand_geometry(toml("paper-course"))))
    assert list(out["methods"]) == ["heuristic", "ruckig", "optimal"]
    from planmpc.planning.constraints import CONSTRAINT_NAMES

    for name, m in out["methods"].items():
        plan = run_json(capsys, "plan", "paper-course", "--profile", name)
        assert m["total_time"] == pytest.approx(plan["total_time"], rel=1e-12)
        assert m["friction_use_max"] == pytest.approx(plan["friction_use_max"], rel=1e-12)
        assert 0 < m["solve_ms"] < 10_000 and m["status"] == "ok"
        assert list(m["violations"]) == list(CONSTRAINT_NAMES) and all(x >= 0 for x in m["violations"].values())
        assert m["violations"]["friction"] == pytest.approx(max(m["friction_use_max"] - 1.0, 0.0), abs=1e-12)
        assert m["info"] == plan["info"] | ({"build_ms": m["info"].get("build_ms")} if name == "optimal" else {})
    assert out["methods"]["heuristic"]["violations"]["friction"] == pytest.approx(0.596, abs=0.005)  # README's table: 1.60
    assert max(out["methods"]["optimal"]["violations"].values()) < 1e-6
    assert out["methods"]["heuristic"]["violations"]["v_max"] < 1e-9  # the heuristic keeps its own caps


# -- simulate ----------------------------------------------------------------
@pytest.mark.parametrize("controller", ["low", "combined"])
def test_simulate_json_values_against_its_csv(tmp_path, capsys, controller):
    f = tmp_path / "run.csv"
    code = main(["simulate", "paper-fig4", "--controller", controller, "--seed", "4", "--json", "--csv", str(f), "-q"])
    captured = capsys.readouterr()
    assert code == 0
    out = json.loads(captured.out)
    with f.open() as fh:
        reader = csv.reader(fh)
        header = next(reader)
        data = np.array([[float(x) for x in r] for r in reader])
    col = {name: data[:, i] for i, name in enumerate(header)}
    doc = toml("paper-fig4")
    goal = hand_geometry(doc)[-1]["end"]
    assert (out["problem"], out["controller"], out["seed"]) == ("paper-fig4", controller, 4)
    assert out["time"] == pytest.approx(col["t"][-1], abs=1e-9)
    assert out["error"]["max"] == pytest.approx(col["error"].max(), rel=1e-6)
    assert out["error"]["rms"] == pytest.approx(math.sqrt(np.mean(col["error"] ** 2)), rel=1e-6)
    assert out["error"]["final"] == pytest.approx(math.hypot(col["x"][-1] - goal[0], col["y"][-1] - goal[1]), abs=1e-6)
    slipping = col["slipping"] > 0.5
    period = out["plant"]["control_period"]
    assert out["slip"]["time"] == pytest.approx(slipping.sum() * period, abs=period)
    assert out["slip"]["events"] == int(np.sum(slipping[1:] & ~slipping[:-1]) + slipping[0])
    assert out["completed"] == (out["status"] == "completed") and out["completed"] == (out["error"]["final"] <= 0.1)
    assert out["message"] and (out["status"] in out["message"] or "goal" in out["message"])
    assert (period, out["plant"]["substeps"], out["plant"]["step"]) == pytest.approx((0.01, 10, 0.001))
    assert np.allclose(np.diff(col["t"]), period)
    mpc = out["mpc"]
    if controller == "low":
        assert mpc == {"solves": 0, "median_ms": 0.0, "p95_ms": 0.0, "max_ms": 0.0, "failures": 0, "fallbacks": 0}
        assert out["mu_estimate"] is None
    else:
        # one solve per NMPC stage of 75 ms over the run, give or take the start and the stop
        assert abs(mpc["solves"] - out["time"] / 0.075) <= 0.05 * out["time"] / 0.075 + 5
        assert 0 < mpc["median_ms"] <= mpc["p95_ms"] <= mpc["max_ms"] < 1000
        assert mpc["failures"] == 0 and mpc["fallbacks"] == 0
        assert out["mu_estimate"] == pytest.approx(col["ctrl_mu_est"][-1]) and out["mu_estimate"] == pytest.approx(0.8)


# -- experiment --------------------------------------------------------------
def test_experiment_json_values(tmp_path, capsys):
    problem_file = tmp_path / "fig4-wet.toml"
    text = (PROBLEMS_DIR / "paper-fig4.toml").read_text().replace('name = "paper-fig4"', 'name = "fig4-wet"')
    problem_file.write_text(text + "\n[surface]\nmu = 0.8\n[[surface.patches]]\ns = [5.2, 6.0]\nmu = 0.3\n")
    out = run_json(capsys, "experiment", str(problem_file), "--out", str(tmp_path / "out"), "--seed", "2")
    assert (out["problem"], out["seed"]) == ("fig4-wet", 2) and list(out["controllers"]) == ["low", "nmpc", "combined"]
    runs = out["controllers"]
    for name, run in runs.items():
        assert run["controller"] == name and run["seed"] == 2 and run["problem"] == "fig4-wet"
    assert out["low_over_combined_max_error"] == pytest.approx(runs["low"]["error"]["max"] / runs["combined"]["error"]["max"], rel=1e-12)
    (patch,) = out["mu_patches"]
    assert (patch["s_start"], patch["s_end"], patch["mu"]) == (5.2, 6.0, 0.3)
    if patch["detected"]:
        assert patch["t_enter"] <= patch["t_detect"]
        assert patch["rel_error_median"] == pytest.approx(abs(patch["mu_median"] - 0.3) / 0.3, rel=1e-9)
        assert patch["rel_error_worst"] >= patch["rel_error_median"] - 1e-12
    assert patch["recovered"] == (patch["mu_after"] is not None and abs(patch["mu_after"] - 0.8) <= 0.08 + 1e-12)
    assert sorted(Path(f).name for f in out["files"]) == sorted(p.name for p in (tmp_path / "out").iterdir())
    assert json.loads((tmp_path / "out" / "metrics.json").read_text()) == {k: v for k, v in out.items() if k != "files"}
    report = (tmp_path / "out" / "report.md").read_text()
    assert f"planmpc experiment {problem_file} --seed 2" in report and str(PROBLEMS_DIR) not in report


def test_the_report_names_a_bundled_problem_by_its_name(tmp_path):
    from planmpc.experiment import run_experiment
    from planmpc.report.experiment_report import report_markdown

    result = run_experiment(load_problem("paper-fig4"), controllers=("low",))
    text = report_markdown(result, {})
    assert "`planmpc experiment paper-fig4 --seed 0`" in text and str(PROBLEMS_DIR) not in text


# -- bench -------------------------------------------------------------------
def test_bench_json_values(capsys):
    out = run_json(capsys, "bench", "--quick", "--only", "planning")
    assert out["quick"] is True and out["benchmarks"]
    entries = out["benchmarks"]
    for b in entries:
        assert b["runs"] > 0 and 0 < b["median_ms"] <= b["p95_ms"]
        if b["baseline"] is None:
            assert b["ratio"] is None
        else:  # the ratio is to its baseline timed interleaved with it (one of the baseline's runs is listed)
            assert b["baseline"] in {e["name"] for e in entries} and b["ratio"] > 0, b
        assert isinstance(b["note"], str)
