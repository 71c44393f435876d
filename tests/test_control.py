"""Controllers and the reach-and-push task (issue 3).

The scenario runs are 150 s of simulated time each (about 3 s of wall time) and are shared by
the tests through module-scoped fixtures.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import uvms
from uvms.control.trajectory import Cycloid
from uvms.scenario import grms, parse_config, run_scenario

F_DES = 50.0
FLEXIBLE = dict(goal=(4.0, 2.0, -3.0), stiffness=1e3)
STIFF = dict(goal=(2.0, 0.0, -2.0), stiffness=1e5)


@pytest.fixture(scope="module")
def runs():
    out = {}
    for strategy in ("coupled", "decoupled"):
        for name, case in (("flexible", FLEXIBLE), ("stiff", STIFF)):
            out[(strategy, name)] = run_scenario(dict(strategy=strategy, force_des=F_DES, **case))
    out[("decoupled", "threshold")] = run_scenario(dict(strategy="decoupled", force_des=F_DES, threshold=0.4, **STIFF))
    return out


# ---------------------------------------------------------------------- building blocks
def test_cycloid_endpoints_speed_and_derivatives():
    p0, p1, T = np.array([0.1, -0.2, 0.3]), np.array([4.0, 2.0, -3.0]), 60.0
    c = Cycloid(p0, p1, T, t0=5.0)
    assert np.allclose(c(5.0)[0], p0) and np.allclose(c(65.0)[0], p1)
    assert np.allclose(c(0.0)[1], 0) and np.allclose(c(80.0)[1], 0)
    # peak speed 2 |Delta| / T at mid-time (Eq. 21 differentiated)
    assert np.linalg.norm(c(35.0)[1]) == pytest.approx(2 * np.linalg.norm(p1 - p0) / T, rel=1e-12)
    # velocity and acceleration are the derivatives of position (central differences, h = 1e-4 s:
    # truncation error ~ h^2 |p'''| ~ 1e-10)
    for t in (7.3, 20.0, 41.7, 63.1):
        h = 1e-4
        dp = (c(t + h)[0] - c(t - h)[0]) / (2 * h)
        dv = (c(t + h)[1] - c(t - h)[1]) / (2 * h)
        assert np.allclose(dp, c(t)[1], atol=1e-8)
        assert np.allclose(dv, c(t)[2], atol=1e-8)


def test_grms_matches_definition():
    rng = np.random.default_rng(7)
    e = rng.normal(size=(50, 3))
    assert grms(e) == pytest.approx(math.sqrt(np.mean(np.sum(e**2, axis=1))), rel=1e-14)
    assert grms(np.full(10, 2.0)) == pytest.approx(2.0)


def test_pilim_pushes_toward_the_setpoint():
    """Eq. 5 with the sign fixed: a vehicle behind its setpoint is pushed forward, never back."""
    from uvms.control.decoupled import PILIM
    from uvms.control.gains import PILIMGains

    lim = np.array([78.48, 63.21, 61.33, 0.0, 41.40, 51.97])
    c = PILIM(PILIMGains(), lim, 0.1)
    tau = c(np.array([1.0, -1.0, 0.5]), np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), np.zeros(6))
    assert tau[0] > 0 and tau[1] < 0 and tau[2] > 0 and tau[3] == 0.0
    for _ in range(200):  # saturated, and the integral does not wind up beyond the limit
        tau = c(np.array([50.0, 0, 0]), np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), np.zeros(6))
    assert tau[0] == pytest.approx(lim[0])
    assert abs(c.kiv[0] * c.integral[0]) <= lim[0] + c.kpv[0] * c.vmax[0]


def test_controllers_use_only_their_estimate():
    """A controller built on a perturbed estimate holds no reference to the plant model."""
    cfg = parse_config(dict(strategy="coupled", **STIFF))
    from uvms.scenario import build

    plant, est, sim, ctrl, q0 = build(cfg)
    assert ctrl.model is est and ctrl.model is not plant
    assert not np.allclose(est.mass, plant.mass)
    assert all(v is not plant for v in vars(ctrl).values())


# ---------------------------------------------------------------------- the paper's cases
@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
@pytest.mark.parametrize("case", ["flexible", "stiff"])
def test_reaches_contact_and_holds_force(runs, strategy, case):
    s = runs[(strategy, case)].summary
    assert not s["diverged"]
    assert s["contact"], f"{strategy}/{case}: no contact"
    # steady force = mean over the last 10 s; within 5% of F_des (issue 3)
    assert abs(s["steady_force_n"] - F_DES) <= 0.05 * F_DES, s["steady_force_n"]


def test_threshold_half_arm_fails_default_succeeds(runs):
    bad = runs[("decoupled", "threshold")].summary
    good = runs[("decoupled", "stiff")].summary
    assert not bad["contact"]
    assert len(bad["joint_limit_hits"]) > 0
    assert good["contact"]


def test_decoupled_moves_one_subsystem_at_a_time(runs):
    """Before the switch the arm holds its station in the vehicle frame; well after it the vehicle
    holds its station. The short overlap (the vehicle settling) is the first 15 s of the arm phase."""
    for case in ("flexible", "stiff"):
        out = runs[("decoupled", case)]
        df = out.result.to_pandas()
        ts = out.summary["switch_time_s"]
        assert ts is not None
        goal = np.asarray(out.config.goal)
        veh = df[["x", "y", "z"]].to_numpy()
        ee = df[["ee_x", "ee_y", "ee_z"]].to_numpy()
        t = df["t"].to_numpy()
        dt = np.gradient(t)
        u = (goal - veh) / np.linalg.norm(goal - veh, axis=1, keepdims=True)
        v_veh = np.gradient(veh, axis=0) / dt[:, None]
        v_rel = np.gradient(ee - veh, axis=0) / dt[:, None]  # arm's own motion, world axes
        before = (t > 5.0) & (t < ts - 1.0)
        after = t > ts + 15.0
        # arm toward the goal while the vehicle travels: a few cm/s at most (vehicle accelerations
        # disturb the held arm); vehicle toward the goal after the overlap: likewise
        assert np.max(np.sum(v_rel[before] * u[before], axis=1)) < 0.05
        assert np.max(np.sum(v_veh[after] * u[after], axis=1)) < 0.05


def test_coupled_keeps_the_vehicle_level(runs):
    for case in ("flexible", "stiff"):
        s = runs[("coupled", case)].summary
        assert s["max_roll_deg"] < 5.0 and s["max_pitch_deg"] < 5.0, (case, s["max_roll_deg"], s["max_pitch_deg"])


def test_commands_within_limits(runs):
    model = uvms.load_model("nessie-hdt")
    for key, out in runs.items():
        r = out.result
        # vehicle generalised forces within the thrusters' limits (roll: none)
        assert np.all(np.abs(r.tau[:, :6]) <= model.vehicle_force_limits + 1e-9), key
        # joint speeds within 0.75 rad/s (the drives' limit)
        assert np.max(np.abs(r.v[:, 6:])) <= model.velocity_limit.max() * 1.02, (key, np.max(np.abs(r.v[:, 6:])))


def test_scenario_is_deterministic():
    cfg = dict(strategy="coupled", duration=20.0, **STIFF)
    a, b = run_scenario(cfg), run_scenario(cfg)
    assert np.array_equal(a.result.to_pandas().to_numpy(), b.result.to_pandas().to_numpy())


# ---------------------------------------------------------------------- configuration and CLI
@pytest.mark.parametrize(
    "bad, key",
    [
        (dict(strategy="fancy"), "strategy"),
        (dict(stiffness=-1.0), "stiffness"),
        (dict(goal=(float("nan"), 0.0, 0.0)), "goal"),
        (dict(gains={"smc": {"c9": 1.0}}), "gains.smc.c9"),
        (dict(mismatch={"mass_scale": 0.0}), "mismatch.mass_scale"),
    ],
)
def test_bad_scenario_names_the_key(bad, key):
    with pytest.raises(uvms.ConfigError, match=key.replace(".", r"\.")):
        parse_config(bad)


def test_goal_inside_vehicle_is_rejected():
    from uvms.scenario import build

    with pytest.raises(uvms.ConfigError, match="inside the vehicle"):
        build(parse_config(dict(goal=(-0.3, 0.0, -0.15))))


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "uvms.cli", *args], capture_output=True, text=True)


@pytest.mark.parametrize(
    "args, word",
    [
        (["--strategy", "fancy", "--goal", "2", "0", "-2", "--stiffness", "1e3", "--force", "50"], "strategy"),
        (["--strategy", "coupled", "--goal", "2", "0", "-2", "--stiffness", "-5", "--force", "50"], "stiffness"),
        (["--strategy", "coupled", "--goal", "nan", "0", "-2", "--stiffness", "1e3", "--force", "50"], "goal"),
        (
            ["--strategy", "coupled", "--goal", "-0.3", "0", "-0.15", "--stiffness", "1e3", "--force", "50"],
            "inside the vehicle",
        ),
    ],
)
def test_cli_run_bad_arguments_exit_2(args, word):
    p = _cli("run", *args, "--duration", "1")
    assert p.returncode == 2, p.stderr
    assert word in p.stderr and p.stderr.count("\n") == 1, p.stderr
    assert "np.float64" not in p.stderr, p.stderr  # numbers, not their reprs


def test_cli_run_json_and_files(tmp_path):
    p = _cli(
        "run",
        "--strategy",
        "decoupled",
        "--goal",
        "2",
        "0",
        "-2",
        "--stiffness",
        "1e4",
        "--force",
        "50",
        "--duration",
        "20",
        "--out",
        str(tmp_path),
        "--json",
        "--plots",
    )
    assert p.returncode == 1, p.stderr  # 20 s: no contact yet, a failed run (docs/conventions.md)
    s = json.loads(p.stdout)
    for k in (
        "strategy",
        "goal",
        "stiffness",
        "force_des",
        "duration_s",
        "position_grms_m",
        "relative_position_error",
        "force_grms_n",
        "relative_force_error",
        "contact",
        "contact_time_s",
        "steady_force_n",
        "joint_limit_hits",
        "diverged",
        "wall_time_s",
    ):
        assert k in s
    for f in ("timeseries.csv", "summary.json", "path3d.png", "tracking.png", "force.png", "joints.png", "vehicle.png"):
        assert (tmp_path / f).stat().st_size > 0


# ---------------------------------------------------------------------- beyond the paper
def test_arm_ik_reaches_reachable_points_and_refuses_far_ones():
    from uvms.control.estimate import ModelView
    from uvms.control.reach import arm_ik

    model = uvms.load_model("nessie-hdt")
    view = ModelView(model)
    q = model.neutral()
    q[7:] = [0.0, -0.6, 1.1, 0.0, -0.5, 0.0]
    data = model.create_data()
    # a point the arm reaches at another posture inside its limits
    q2 = q.copy()
    q2[7:] = [0.3, -0.2, 0.8, 0.0, 0.2, 0.0]
    target = uvms.end_effector_pose(model, data, q2)[:3, 3]
    ok, q_arm, err = arm_ik(view, q, target, margin=0.05)
    assert ok and err < 0.005
    q3 = q.copy()
    q3[7:] = q_arm
    assert np.linalg.norm(uvms.end_effector_pose(model, data, q3)[:3, 3] - target) < 0.005
    assert np.all(q_arm >= model.lower + 0.05 - 1e-12) and np.all(q_arm <= model.upper - 0.05 + 1e-12)
    # 1.5 m from the arm base: beyond the 0.8 m arm
    far = uvms.end_effector_pose(model, data, q)[:3, 3] + np.array([1.5, 0.0, 0.0])
    assert not arm_ik(view, q, far)[0]


def test_reachability_switch_needs_no_threshold():
    """Where L = 0.4 m fails (test above), switching when the goal is reachable succeeds."""
    s = run_scenario(dict(strategy="decoupled", force_des=F_DES, decomposition="reachable", **STIFF)).summary
    assert s["contact"] and abs(s["steady_force_n"] - F_DES) <= 0.05 * F_DES


def test_joint_space_arm_path_avoids_the_shoulder_limit(runs):
    """arm_path="joint": the arm follows a joint-space cycloid to an IK solution for the goal
    instead of the straight Cartesian line through its inner region; at both paper cases it
    reaches contact, holds F_des and stays off every joint limit, where the Cartesian path
    touches the shoulder pitch's lower stop."""
    for name, case in (("flexible", FLEXIBLE), ("stiff", STIFF)):
        assert "shoulder_pitch" in runs[("decoupled", name)].summary["joint_limit_hits"]
        s = run_scenario(dict(strategy="decoupled", force_des=F_DES, arm_path="joint", **case)).summary
        assert s["contact"] and not s["diverged"], name
        assert abs(s["steady_force_n"] - F_DES) <= 0.05 * F_DES, (name, s["steady_force_n"])
        assert s["joint_limit_hits"] == [], (name, s["joint_limit_hits"])


def test_arm_path_is_validated():
    from uvms.errors import ConfigError

    with pytest.raises(ConfigError, match="arm_path"):
        parse_config(dict(strategy="decoupled", arm_path="spline"))


# ---------------------------------------------------------------------- success and holding still (issue 8)
def test_summary_says_success_and_holds_still(runs):
    for key, out in runs.items():
        s = out.summary
        for k in ("success", "reason", "tangential_p2p_m", "force_ripple_n", "saturated_fraction"):
            assert k in s, (key, k)
        if key[1] in ("flexible", "stiff"):
            assert s["success"] and s["reason"] == "", (key, s["reason"])
            assert s["tangential_p2p_m"] <= 0.01 and s["force_ripple_n"] <= 0.05 * F_DES, key
            assert s["tangential_growth_per_s"] < 0.0, key
    bad = runs[("decoupled", "threshold")].summary
    assert not bad["success"] and "no contact" in bad["reason"]


def test_decoupled_lateral_mode_decays_at_the_stiff_goal():
    """At the paper's stiff goal the decoupled UVMS has a lateral mode (end-effector sway with the
    vehicle's yaw, ~1 Hz) that only round-off excites. Without tangential damping in contact it
    grew e-fold every ~4 s into a 6 cm limit cycle by ~220 s; with it, it decays: over 300 s the
    sway's peak-to-peak falls from the first to the last 30 s and ends below 1e-9 m."""
    from uvms.control.task import tangent_basis

    for td, decays in ((1.0, True), (0.0, False)):
        r = run_scenario(
            dict(strategy="decoupled", force_des=F_DES, duration=300.0, gains={"smc": {"tangent_damping": td}}, **STIFF)
        )
        t, pt = r.result.t, r.result.p_WE @ tangent_basis((1.0, 0.0, 0.0)).T
        early, late = np.ptp(pt[(t > 120) & (t <= 150)], axis=0).max(), np.ptp(pt[t > 270], axis=0).max()
        assert (late < early and late < 1e-9) == decays, (td, early, late)
        if not decays:
            assert late > 0.01 and "tangential excursion" in r.summary["reason"]


def test_growing_tangential_motion_is_unstable_however_small():
    """A tangential oscillation that grows tenfold over the window fails as unstable even at
    1e-7 m; a decaying one, or one growing at round-off (below 1e-9 m), does not."""
    from uvms.scenario import CRITERIA
    from uvms.scenario.metrics import _growth

    t = np.arange(120.0, 150.05, 0.1)
    for amp0, rate, unstable in ((1e-11, 0.3, True), (1e-3, -0.1, False), (1e-16, 0.3, False)):
        tang = np.column_stack(
            [amp0 * np.exp(rate * (t - t[0])) * np.sin(2 * np.pi * t), 1e-6 * np.exp(-0.1 * (t - t[0]))]
        )
        g = _growth(t, tang, CRITERIA.growth_floor_m)
        assert (g > np.log(CRITERIA.growth_ratio) / 20.0) == unstable, (amp0, rate, g)
        if unstable:
            assert g == pytest.approx(rate, rel=0.05)  # the growing axis, not the larger decaying one


def test_hold_metrics_against_a_constructed_log():
    """The metrics of a synthetic log: a 2 cm sine along world z (the contact plane) and a 1 N
    force ripple over the last 30 s are measured exactly and fail the 1 cm criterion."""
    from uvms.scenario import hold_metrics
    from uvms.sim import TimeSeries

    model = uvms.load_model("nessie-hdt")
    cfg = parse_config(dict(force_des=50.0))
    t = np.arange(0.0, 100.05, 0.1)
    n = len(t)
    q = np.tile(model.neutral(), (n, 1))
    q[:, 7:] = 0.5 * (model.lower + model.upper)
    ee = np.zeros((n, 3))
    ee[:, 2] = 0.01 * np.sin(2 * np.pi * t / 7.0)
    f_n = 50.0 + 0.5 * np.sin(2 * np.pi * t / 3.0)
    active = t >= 40.0
    tau = np.zeros((n, model.nv))
    tau[t >= 90.0, 0] = model.vehicle_force_limits[0]  # surge saturated for the last 10 s of 30
    r = TimeSeries(model.name, model.joint_names, t, q, np.zeros((n, model.nv)), tau, np.zeros((n, 3)), ee)
    m = hold_metrics(cfg, model, r, t, ee, f_n, active)
    win = t >= 70.0
    assert m["tangential_p2p_m"] == pytest.approx(np.ptp(ee[win, 2]), rel=1e-12)
    assert m["force_ripple_n"] == pytest.approx(np.ptp(f_n[win]), rel=1e-12)
    assert m["saturated_fraction"] == pytest.approx(np.mean(t[win] >= 90.0), abs=1e-12)
    assert not m["success"] and "tangential excursion 2.0 cm" in m["reason"] and "ripple" not in m["reason"]


def test_goal_100m_away_fails_with_its_reason():
    s = run_scenario(
        dict(strategy="coupled", goal=(100.0, 0.0, -2.0), stiffness=1e4, force_des=F_DES, duration=60.0)
    ).summary
    assert not s["diverged"]
    assert not s["success"]
    assert "no contact" in s["reason"]


# ---------------------------------------------------------------------- any joint count (issue 7, section 1)
ARM4 = str(__import__("pathlib").Path(__file__).parent / "data" / "arm4.yaml")


@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
def test_four_joint_arm_reaches_and_holds_still(strategy):
    """A 4-joint revolute arm on Nessie's vehicle (tests/data/arm4.*): postures, gains, slices and
    limits come from the model, and both strategies reach the goal and hold still."""
    out = run_scenario(dict(strategy=strategy, goal=(2.0, 0.0, -2.0), stiffness=1e4, force_des=F_DES, model=ARM4))
    s = out.summary
    assert out.result.q.shape[1] == 7 + 4 and out.result.tau.shape[1] == 6 + 4
    assert s["success"], s["reason"]
    assert abs(s["steady_force_n"] - F_DES) <= 0.05 * F_DES


TREE = str(__import__("pathlib").Path(__file__).parent / "data" / "tree.yaml")


@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
def test_frictionless_joints_and_a_prismatic_one_run_both_strategies(strategy):
    """tests/data/tree.*: a prismatic joint and two frictionless jaws (a model file that names no
    friction for a joint). Both strategies run the approach with finite commands; the decoupled
    arm's discrete inertia divided by the zero friction (ZeroDivisionError, a traceback)."""
    out = run_scenario(
        dict(strategy=strategy, goal=(1.0, 0.0, 0.5), stiffness=1e4, force_des=10.0, duration=3.0, model=TREE)
    )
    assert np.all(np.isfinite(out.result.tau)) and out.result.t[-1] >= 2.9
    assert "diverged" not in out.summary["reason"], out.summary["reason"]


def test_posture_of_the_wrong_length_names_the_key():
    from uvms.scenario import build

    with pytest.raises(uvms.ConfigError, match=r"working_posture.*4 joint angles.*got 6"):
        build(parse_config(dict(model=ARM4, working_posture=(0.0, -0.6, 1.1, 0.0, -0.5, 0.0))))
    with pytest.raises(uvms.ConfigError, match=r"gains\.null\.posture_kp: expected one value or 4 values"):
        build(parse_config(dict(model=ARM4, gains={"null": {"posture_kp": [2.0, 2.0, 2.0]}})))


@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
def test_model_without_a_needed_axis_is_one_line_error(tmp_path, strategy):
    """A vehicle with no sway authority cannot carry the end-effector sideways: one line naming it."""
    import shutil

    from uvms.scenario import build

    data = __import__("pathlib").Path(ARM4).parent
    shutil.copy(data / "arm4.urdf", tmp_path / "arm4.urdf")
    text = (
        (data / "arm4.yaml")
        .read_text()
        .replace("[78.48, 63.21, 61.33, 0.0, 41.40, 51.97]", "[78.48, 0.0, 61.33, 0.0, 41.40, 51.97]")
    )
    (tmp_path / "nosway.yaml").write_text(text)
    with pytest.raises(uvms.ConfigError, match="sway Y") as exc:
        build(parse_config(dict(strategy=strategy, model=str(tmp_path / "nosway.yaml"))))
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
@pytest.mark.parametrize("goal", [(4.0, 2.0, -3.0), (2.0, 0.0, -2.0)])
@pytest.mark.parametrize("stiffness", [1e3, 1e5])
def test_holds_still_at_the_feasible_force(strategy, goal, stiffness):
    """Issue 8: at F_des = the feasible force (uvms feasible: 70.6 N here, surge-bound with the 10%
    reserve) both strategies hold still over the last 30 s: excursion along the contact plane
    <= 1 cm peak-to-peak, force ripple <= 5% of F_des, the force held within 5%. Before the fix the
    coupled strategy limit-cycled with 0.4-0.5 m and the decoupled one rippled 5-12 N here."""
    from uvms.scenario.feasibility import feasible_force

    f_max = feasible_force(uvms.load_model("nessie-hdt"), goal, strategy=strategy).force_n
    s = run_scenario(dict(strategy=strategy, goal=goal, stiffness=stiffness, force_des=f_max)).summary
    assert s["force_feasible"] and s["success"], s["reason"]
    assert s["tangential_p2p_m"] <= 0.01 and s["force_ripple_n"] <= 0.05 * f_max
    assert abs(s["steady_force_n"] - f_max) <= 0.05 * f_max
