"""Feasible contact force (issue 8): the wrench balance against hand calculations, the strategies'
freedoms, and the check ``uvms run`` and sweeps make before simulating."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest

import uvms
from uvms.control.capacity import max_contact_force
from uvms.scenario import build, parse_config
from uvms.scenario import feasibility as F

LIM = np.array([78.48, 63.21, 61.33, 0.0, 41.40, 51.97])  # Nessie's, PARAMETERS.md


@pytest.fixture(scope="module")
def model():
    return uvms.load_model("nessie-hdt")


def _hand_force(model, q, n):
    """Largest F for a fixed configuration, by hand: the push F n at the tip p_E is reacted by the
    vehicle as a force F n and a moment F (p_E - p_B) x n about its origin (body axes), and by
    joint j as the torque F a_j . ((p_E - o_j) x n) about its axis a_j through o_j."""
    data = model.create_data()
    R, p = uvms.body_poses(model, data, q)
    p_E = uvms.end_effector_pose(model, data, q)[:3, 3]
    R_WB = R[0]
    per_unit = np.concatenate([R_WB.T @ n, R_WB.T @ np.cross(p_E - p[0], n)])
    bounds = [LIM[i] / abs(per_unit[i]) for i in range(6) if LIM[i] > 0 and abs(per_unit[i]) > 1e-12]
    for j in range(model.nj):
        b = j + 1  # body of joint j
        a_W = R[b] @ model.axis[b]
        t = a_W @ np.cross(p_E - p[b], n)
        if abs(t) > 1e-12:
            bounds.append(model.effort_limit[j] / abs(t))
    assert abs(per_unit[3]) < 1e-12  # no roll moment in this plane: the unactuated roll balances
    return min(bounds)


def test_fixed_configuration_matches_hand_calculation(model):
    """Arm hanging forward and down (shoulder pitch 1.2 rad), no weight or buoyancy: the contact
    force's pitch moment about the vehicle's centre binds (41.4 N m over a ~0.9 m lever) before
    the surge limit does."""
    m0 = model.with_hydrodynamics(restoring=False)
    q = m0.neutral()
    q[7:] = [0.0, 1.2, 0.0, 0.0, 0.0, 0.0]
    p_E = uvms.end_effector_pose(m0, m0.create_data(), q)[:3, 3]
    n = np.array([1.0, 0.0, 0.0])
    hand = _hand_force(m0, q, n)
    cap = max_contact_force(m0, p_E, n, free_attitude=(), posture=q[7:], vehicle_position=q[:3], reserve=0.0)
    assert cap.force_n == pytest.approx(hand, rel=1e-6)
    assert hand < LIM[0]  # the pitch moment, not surge, limits this posture
    assert any(b.startswith("pitch M") for b in cap.binding), cap.binding
    # the same with a 10% reserve on every limit: exactly 90% of it
    cap10 = max_contact_force(m0, p_E, n, free_attitude=(), posture=q[7:], vehicle_position=q[:3], reserve=0.1)
    assert cap10.force_n == pytest.approx(0.9 * hand, rel=1e-6)


def test_level_vehicle_is_surge_bound(model):
    """With the posture and position free and the vehicle level, gravity and buoyancy have no
    surge component, so the bound is the surge limit (78.48 N) and the optimiser finds a posture
    whose line of force passes near the vehicle's centre (small pitch and yaw moments)."""
    cap = F.feasible_force(model, (2.0, 0.0, -2.0), strategy="coupled", reserve=0.0)
    assert cap.force_n == pytest.approx(LIM[0], rel=1e-6)
    assert cap.binding[0].startswith("surge X")
    assert abs(cap.tau[4]) < 0.2 * LIM[4] and abs(cap.tau[5]) < 0.1 * LIM[5]
    assert np.all(np.abs(cap.tau[:6]) <= LIM + 1e-6) and abs(cap.tau[3]) < 1e-6
    # the configuration really holds it: the static balance at cap.q with F along n
    data = model.create_data()
    z = np.zeros(model.nv)
    J = uvms.end_effector_jacobian(model, data, cap.q)[:3]
    tau = uvms.inverse_dynamics(model, data, cap.q, z, z) + cap.force_n * J.T @ np.array([1.0, 0.0, 0.0])
    assert np.allclose(tau, cap.tau, atol=1e-9)
    assert np.allclose(uvms.end_effector_pose(model, data, cap.q)[:3, 3], (2.0, 0.0, -2.0), atol=1e-9)


def test_free_attitude_adds_the_other_thrusters(model):
    """Tilting and turning the vehicle lets sway and heave push along the normal too: the free
    strategy reaches |(X, Y, Z)| = 117.7 N at 20 deg of tilt, above the paper's 100 N, which a
    level vehicle (coupled, decoupled) cannot hold."""
    free = F.feasible_force(model, (2.0, 0.0, -2.0), strategy="free", reserve=0.0)
    coupled = F.feasible_force(model, (2.0, 0.0, -2.0), strategy="coupled", reserve=0.0)
    assert free.force_n > 100.0 > coupled.force_n
    assert free.force_n <= np.linalg.norm(LIM[:3]) + 1e-6
    tilt = np.degrees(np.arccos(np.clip(1 - 2 * (free.q[3] ** 2 + free.q[4] ** 2), -1, 1)))
    assert tilt <= 20.0 * np.sqrt(2) + 1e-6


def test_decoupled_stop_point_follows_algorithm_1(model):
    """The arm base stops L less the braking distance from the goal, on the straight approach."""
    goal = np.array([2.0, 0.0, -2.0])
    p_WB = F.decoupled_stop_point(model, goal, 0.8, 60.0, 0.03)
    p_A = p_WB + model.arm_base_B
    d = goal - p_A
    assert np.allclose(np.cross(d, goal), 0.0, atol=1e-12)  # on the line from the start to the goal
    # speed at the switch from the cycloid: s* = 1 - L/D, v = D/T (1 - cos w tau)
    D, T = np.linalg.norm(goal), 60.0
    from scipy.optimize import brentq

    w = 2 * np.pi / T
    tau = brentq(lambda t: (w * t - np.sin(w * t)) / (2 * np.pi) - (1 - 0.8 / D), 0, T)
    v = D / T * (1 - np.cos(w * tau))
    assert np.linalg.norm(d) == pytest.approx(0.8 - v * v / 0.06, rel=1e-9)


def test_decoupled_report_at_a_goal_beside_and_below_the_start_holds_the_surge_bound(model):
    """Goal (1, 2, 1.5): from the decoupled stop point the arm reaches the goal only with its
    shoulder turned ~1.2 rad, far from every default start; SLSQP from those starts stalled off the
    goal and the report was 0 N where the strategy holds 10 N. Each start moved onto the goal by
    the arm's inverse kinematics finds the level vehicle's surge bound, at the goal."""
    cap = F.feasible_force(model, (1.0, 2.0, 1.5), strategy="decoupled", reserve=0.0)
    assert cap.force_n == pytest.approx(LIM[0], rel=1e-6) and cap.binding[0].startswith("surge X")
    data = model.create_data()
    # at the goal, to the optimiser's acceptance of an equality (1e-5 F: 0.8 mm at 78.5 N)
    assert np.linalg.norm(uvms.end_effector_pose(model, data, cap.q)[:3, 3] - [1.0, 2.0, 1.5]) < 1e-5 * cap.force_n
    assert not any(b.startswith("reach:") for b in cap.binding)
    p_WB = F.decoupled_stop_point(model, (1.0, 2.0, 1.5), model.arm_length, 60.0, 0.03)
    np.testing.assert_allclose(cap.q[:3], p_WB, atol=1e-12)  # the vehicle where the strategy stops it


def test_decoupled_goal_just_beyond_reach_is_pushed_within_the_force_start_radius():
    """bluerov2-alpha5, goal (1, 2, 0): from the stop point the Alpha 5 ends ~3 mm short of the goal
    within its joint limits; the strategy starts force control within 1 cm of the goal and holds
    10 N there. The report: the contact on the object's plane within that radius, a positive force
    bound by a joint's torque; with a radius below the shortfall nothing holds."""
    m = uvms.load_model("bluerov2-alpha5")
    goal = np.array([1.0, 2.0, 0.0])
    cap = F.feasible_force(m, goal, strategy="decoupled")
    assert cap.force_n > 10.0 and any(b.startswith("reach:") for b in cap.binding)
    p_E = uvms.end_effector_pose(m, m.create_data(), cap.q)[:3, 3]
    assert abs((p_E - goal) @ [1.0, 0.0, 0.0]) < 1e-6  # on the object's plane
    assert 1e-3 < np.linalg.norm(p_E - goal) <= 0.01 + 1e-6  # off the goal (out of reach), within 1 cm
    assert F.feasible_force(m, goal, strategy="decoupled", force_start_radius=0.002).force_n == 0.0


def test_run_checks_force_des_first():
    cfg = parse_config(dict(strategy="coupled", goal=(2.0, 0.0, -2.0), force_des=90.0))
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        build(cfg)
    msgs = [str(x.message) for x in w if issubclass(x.category, F.FeasibilityWarning)]
    assert len(msgs) == 1 and "90 N is above" in msgs[0] and "\n" not in msgs[0]
    with pytest.raises(uvms.ConfigError, match="force_des: 90 N is above"):
        build(parse_config(dict(strategy="coupled", goal=(2.0, 0.0, -2.0), force_des=90.0, strict_force=True)))
    with warnings.catch_warnings():
        warnings.simplefilter("error", F.FeasibilityWarning)
        build(parse_config(dict(strategy="coupled", goal=(2.0, 0.0, -2.0), force_des=50.0, strict_force=True)))


# the subcommand's own parser and handler, through the CLI's one-line error handler (independent of
# where uvms.cli registers it)
_RUN = """
import argparse, sys
from uvms.cli import feasible
from uvms.errors import run_handler
class P(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"uvms: error: {message}\\n")
p = P(prog="uvms")
feasible.add_parser(p.add_subparsers(dest="command", parser_class=P))
args = p.parse_args(sys.argv[1:])
sys.exit(run_handler(args.func, args))
"""


def _cli(*args):
    return subprocess.run([sys.executable, "-c", _RUN, "feasible", *args], capture_output=True, text=True)


def test_cli_feasible_prints_force_posture_and_binding():
    p = _cli("--goal", "2", "0", "-2", "--json", "--reserve", "0")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["force_n"] == pytest.approx(LIM[0], rel=1e-6)
    assert set(out["posture"]) == set(uvms.load_model("nessie-hdt").joint_names)
    assert out["binding"][0].startswith("surge X")
    p = _cli("--goal", "2", "0", "-2")
    assert p.returncode == 0 and "feasible force: 70.6 N" in p.stdout and "binding: surge X" in p.stdout


@pytest.mark.parametrize(
    "args, word",
    [
        (["--goal", "nan", "0", "0"], "--goal"),
        (["--goal", "2", "0", "-2", "--normal", "0", "0", "0"], "--normal"),
        (["--goal", "2", "0", "-2", "--reserve", "1.5"], "--reserve"),
        (["--goal", "2", "0", "-2", "--model", "no-such-model"], "--model"),
        (["--goal", "2", "0", "-2", "--strategy", "fancy"], "strategy"),
    ],
)
def test_cli_feasible_bad_arguments_exit_2(args, word):
    p = _cli(*args)
    assert p.returncode == 2 and word in p.stderr and p.stderr.count("\n") == 1, p.stderr


def test_cli_run_warns_above_the_feasible_force_and_strict_refuses(tmp_path):
    args = [
        "run",
        "--strategy",
        "coupled",
        "--goal",
        "2",
        "0",
        "-2",
        "--stiffness",
        "1e4",
        "--force",
        "90",
        "--duration",
        "1",
    ]
    p = subprocess.run(
        [sys.executable, "-m", "uvms.cli", *args, "--out", str(tmp_path / "a"), "--json"],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 1, p.stderr  # 1 s: no contact, a failed run (docs/conventions.md)
    warn = [ln for ln in p.stderr.splitlines() if "warning" in ln]
    assert len(warn) == 1 and "90 N is above the largest force" in warn[0]
    s = json.loads(p.stdout)
    assert s["max_feasible_force_n"] == pytest.approx(0.9 * LIM[0], rel=1e-6) and s["force_feasible"] is False
    p = subprocess.run(
        [sys.executable, "-m", "uvms.cli", *args, "--out", str(tmp_path / "b"), "--strict"],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "force_des: 90 N is above" in p.stderr, p.stderr
    assert not (tmp_path / "b").exists()


def test_thruster_polytope_in_the_balance(model):
    """With Nessie's thrusters instead of the box, a level vehicle is still surge-bound: the two
    forward thrusters at 39.24 N each bind, and the vehicle command is B u for thrusts in their limits."""
    from uvms.control.allocation import thruster_set

    cap = F.feasible_force(model, (2.0, 0.0, -2.0), strategy="coupled", reserve=0.0, thrusters=True)
    ts = thruster_set(model)
    assert cap.force_n == pytest.approx(78.48, rel=1e-5)
    assert np.allclose(ts.matrix @ cap.thrust, cap.tau[:6], atol=1e-6)
    assert np.all(np.abs(cap.thrust) <= ts.max_thrust + 1e-6)
    assert any("fwd-port" in b for b in cap.binding) and any("fwd-stbd" in b for b in cap.binding)


def test_sweep_checks_force_des_before_running(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text(
        "name: fcheck\nrunner: scenario\nbase: {goal: [2.0, 0.0, -2.0], stiffness: 1.0e4, duration: 1.0}\n"
        "grid:\n  strategy: [coupled]\n  force_des: [50.0, 90.0]\n"
    )
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "uvms.cli",
            "sweep",
            str(spec),
            "--out",
            str(tmp_path / "o"),
            "--workers",
            "1",
            "--no-progress",
        ],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    warn = [ln for ln in p.stderr.splitlines() if "warning" in ln]
    assert len(warn) == 1 and "90 N is above the largest force" in warn[0], p.stderr
    assert "FeasibilityWarning" not in p.stderr  # said once, not once per run
    spec.write_text(spec.read_text().replace("duration: 1.0}", "duration: 1.0, strict_force: true}"))
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "uvms.cli",
            "sweep",
            str(spec),
            "--out",
            str(tmp_path / "p"),
            "--workers",
            "1",
            "--no-progress",
        ],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "90 N is above" in p.stderr, p.stderr


def test_cli_feasible_on_a_dry_urdf_says_it_has_no_actuator_limits(tmp_path):
    """A bare URDF carries no actuation (vehicle_force_limits infinite): no force bound exists, and
    ``uvms feasible`` says so instead of an optimiser's stray "1.0 N, binding: none"."""
    urdf = tmp_path / "dry.urdf"
    urdf.write_text(uvms.load_model("nessie-hdt").to_urdf())
    p = _cli("--goal", "2", "0", "-2", "--model", str(urdf))
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("feasible force: unbounded") and "no actuator limits" in p.stdout, p.stdout
    assert "1.0 N" not in p.stdout and "binding: none" not in p.stdout
    p = _cli("--goal", "2", "0", "-2", "--model", str(urdf), "--json", "--strategy", "decoupled")
    out = json.loads(p.stdout)  # strict JSON: the unbounded force is null, the reason in binding
    assert p.returncode == 0 and out["force_n"] is None and "no actuator limits" in out["binding"][0]


def test_feasibility_does_not_import_the_scenario():
    """Imports point one way: the scenario's setup uses its feasibility, never the reverse (the
    package's names load on first use, so the check alone loads no configuration or setup)."""
    code = (
        "import sys, uvms.scenario.feasibility; "
        "print(any(m in sys.modules for m in ('uvms.scenario.config', 'uvms.scenario.runs', 'uvms.scenario.push')))"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == "False", p.stderr
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(F))
    names = {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module for a in n.names} | {
        n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module
    }
    assert not any(x.startswith("uvms.scenario") for x in names), names


def test_a_joint_without_an_effort_limit_bounds_nothing(model):
    """A URDF joint without an effort limit (the published Oberon 7's wrist) has an infinite
    one: it is no constraint, so the answer is that of a limit too large to bind, and the
    optimiser's finite differences see no inf - inf (SciPy warned "invalid value" before)."""
    import dataclasses

    def with_wrist(limit):
        eff = np.array(model.effort_limit, dtype=float)
        eff[-1] = limit
        eff.setflags(write=False)
        return dataclasses.replace(model, effort_limit=eff)

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        free = F.feasible_force(with_wrist(np.inf), (2.0, 0.0, -2.0), strategy="coupled", reserve=0.0)
    big = F.feasible_force(with_wrist(1e9), (2.0, 0.0, -2.0), strategy="coupled", reserve=0.0)
    assert free.force_n == pytest.approx(big.force_n, rel=1e-9)
    assert free.force_n == pytest.approx(LIM[0], rel=1e-6)


def test_the_scenario_package_names_what_its_modules_define():
    """``uvms.scenario.X`` is the function or class of its submodule, whichever submodules were
    imported first (a submodule named like one of the names would shadow it)."""
    import importlib
    import inspect

    import uvms.scenario as S

    for mod in ("config", "metrics", "push", "runs", "feasibility"):
        importlib.import_module(f"uvms.scenario.{mod}")
    for name in S.__all__:
        obj = getattr(S, name)
        assert not inspect.ismodule(obj), name
        assert obj is getattr(importlib.import_module(S._WHERE[name]), name), name
