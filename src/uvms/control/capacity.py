"""Force capacity: the largest normal force a UVMS can hold in steady contact.

At rest in contact (v = 0, nu_dot = 0) the generalised command that holds a force F pushed along
the contact normal n at the end-effector is

    tau(q, F) = g(q) + F J(q)^T n

(``M nu_dot + b = tau + J^T f_E`` with the environment's force ``f_E = -F n``; ``g`` the static
generalised forces: weight, buoyancy and the drag of a current, from the model's inverse dynamics
at v = 0; ``J`` the end-effector's 3 x nv linear Jacobian, so that the vehicle rows of ``J^T n``
carry the pitch and yaw moments of the force about the vehicle's origin). The force is holdable
when

* every actuated vehicle axis stays within its limit (a box, ``model.vehicle_force_limits``), or,
  with thrusters, ``tau_vehicle = B u`` for thrusts u within their limits (the allocation
  polytope);
* every unactuated vehicle axis (Nessie's roll) balances by itself: its row of tau is zero, which
  fixes that angle where the restoring moment balances the force's;
* every joint torque stays within ``model.effort_limit``;
* the joints stay ``joint_margin`` inside their position limits;
* nothing but the end-effector crosses the object's plane: the link origins and the vehicle's
  clearance points (its hull) where the optimiser places them; where the caller fixes the
  vehicle's position, only the bodies the posture moves (:func:`_moving_bodies`).

:func:`max_contact_force` maximises F over the configurations the strategy may choose: the arm's
posture (unless given), the vehicle's attitude angles listed in ``free_attitude`` (the others
fixed), and the vehicle's position (free: wherever the end-effector is at the goal; or fixed).
Every actuator limit is reduced by ``reserve`` (a fraction) so that the controller keeps
authority to reject disturbances and its model's errors. SciPy's SLSQP from a few deterministic
starting postures; the best feasible optimum is returned with the limits that bind there.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from uvms.control.clearance import shape_points
from uvms.dynamics import body_poses, end_effector_jacobian, end_effector_pose, inverse_dynamics
from uvms.errors import plain
from uvms.rotations import quat_from_rpy, rpy_from_quat, unit_vector

AXES = ("surge X", "sway Y", "heave Z", "roll K", "pitch M", "yaw N")
ATTITUDE = ("roll", "pitch", "yaw")
# with the vehicle's position fixed, the goal is within the arm's reach when the inverse kinematics
# of some start comes this close to it, m
REACH_TOL = 1e-4


@dataclass(frozen=True)
class Capacity:
    """The result of :func:`max_contact_force`.

    ``force_n`` the largest holdable normal force (N, with the reserve); ``q`` the configuration
    that holds it (nq: vehicle position NED, quaternion x, y, z, w, joints); ``tau`` the
    generalised command there (nv); ``thrust`` the thrusters' forces (None without thrusters);
    ``binding`` the limits at their bound there; ``free`` what was optimised."""

    force_n: float
    q: np.ndarray
    tau: np.ndarray
    binding: tuple[str, ...]
    free: tuple[str, ...]
    reserve: float
    thrust: np.ndarray | None = None
    joint_names: tuple[str, ...] = field(default=(), repr=False)

    @property
    def posture(self) -> np.ndarray:
        return self.q[7:].copy()

    @property
    def rpy(self) -> np.ndarray:
        """Vehicle roll, pitch, yaw (ZYX), rad."""
        return rpy_from_quat(self.q[3:7])


def max_contact_force(
    model,
    goal_W,
    normal_W=(1.0, 0.0, 0.0),
    *,
    free_attitude=("roll",),
    attitude=(0.0, 0.0, 0.0),
    posture=None,
    vehicle_position=None,
    reserve: float = 0.1,
    joint_margin: float = 0.15,
    thrusters=None,
    clearance_points_B=(),
    clearance: float = 0.02,
    max_tilt: float = np.pi / 2,
    starts=None,
    n_random: int = 2,
    force=None,
    refine: bool = True,
    dexterity: float = 0.0,
    contact_radius: float = 0.0,
    body_shapes: bool = False,
    data=None,
) -> Capacity:
    """Largest normal force holdable in steady contact at ``goal_W`` (see the module docstring).

    Parameters
    ----------
    model : the UVMS model whose statics are used (a controller passes its estimate).
    goal_W, normal_W : contact point and the direction of the push (into the object), world NED.
    free_attitude : attitude angles ("roll", "pitch", "yaw") the optimiser may choose; the others
        stay at ``attitude`` (rad). An unactuated axis's angle should be free (it settles where it
        balances).
    posture : fixed joint angles (nj), or None to optimise the posture.
    vehicle_position : fixed p_WB (3), or None: the vehicle is wherever the end-effector is at the goal.
    contact_radius : with ``vehicle_position`` given and the goal beyond the arm's reach from there
        (no start's inverse kinematics comes within ``REACH_TOL``), the end-effector touches the
        object's plane anywhere within this distance of the goal (m): the strategies start force
        control within ``ContactGoal.force_start_radius`` of it, and an arm that cannot reach the
        goal pushes where it stops, a few mm beside it. 0, or a goal within reach: at the goal.
    reserve : fraction of every actuator limit kept back, in [0, 1).
    joint_margin : the joints stay this far inside their position limits, rad.
    thrusters : optional ``uvms.control.allocation.ThrusterSet``: the vehicle's actuation is its
        polytope instead of the box of ``model.vehicle_force_limits``.
    clearance_points_B : extra points of the vehicle (body frame, e.g. the hull's nose and tail)
        that must stay ``clearance`` behind the object's plane, as every link origin does; not
        checked with ``vehicle_position`` given (the vehicle is where the caller put it).
    max_tilt : bound on the free roll and pitch angles, rad (yaw: +-pi).
    body_shapes : the collision shapes (``model.collision``) of the bodies whose origins the
        clearance constrains keep ``clearance`` behind the plane too: each shape's deepest point
        along the normal (whole-body contact; ``uvms.control.clearance.shape_points``).
    starts : joint postures to start the optimiser from (default: zeros and mid-range, clipped into
        the limits, and ``n_random`` seeded random postures).
    force : instead of maximising F, hold this force (N) with the most margin (below).
    refine : after the maximum F* is found, choose among the configurations that hold it (there
        are many: the bound is often one actuator's, whatever the posture) the one with the most
        margin everywhere else.
    dexterity : weight of the arm's dexterity in the margin (below).

    Notes
    -----
    Margin: the configuration minimises the sum of squared utilisations (command / limit) of every
    actuator, plus 1% of the joints' squared normalised distance from mid-range, plus ``dexterity``
    times sum (sigma0 / sigma_i)^2 over the singular values sigma_i of the arm's 3 x nj Jacobian
    (sigma0 = a quarter of the arm's length), at the force: the line of force passes as close to
    the vehicle's centre as the arm allows, which keeps the pitch and yaw moments, and the joint
    torques, small, without stretching the arm to its singular posture.
    """
    n = unit_vector(normal_W, "normal_W")
    goal = np.asarray(goal_W, dtype=float)
    if goal.shape != (3,) or not np.all(np.isfinite(goal)):
        raise ValueError(f"goal_W: expected 3 finite numbers (m), got {plain(goal_W)}")
    if not 0.0 <= reserve < 1.0:
        raise ValueError(f"reserve: expected a fraction in [0, 1), got {plain(reserve)}")
    if not (np.isfinite(contact_radius) and contact_radius >= 0.0):
        raise ValueError(f"contact_radius: expected a distance >= 0 (m), got {plain(contact_radius)}")
    bad = [a for a in free_attitude if a not in ATTITUDE]
    if bad:
        raise ValueError(f"free_attitude: unknown angle(s) {bad}; expected some of {ATTITUDE}")
    nj = model.nj
    data = model.create_data() if data is None else data
    att0 = np.asarray(attitude, dtype=float)
    i_att = [ATTITUDE.index(a) for a in free_attitude]
    fixed_posture = posture is not None
    if fixed_posture:
        posture = np.asarray(posture, dtype=float)
        if posture.shape != (nj,):
            raise ValueError(f"posture: expected {nj} joint angles, got shape {posture.shape}")
    # a continuous joint (no limits: -inf, inf) is searched over one turn, [-pi, pi]: every angle
    # it can take is there, and the random starts below need finite bounds
    # a short range (a prismatic joint's few cm) keeps the margin to a quarter of its span
    lo, hi = np.asarray(model.lower, dtype=float), np.asarray(model.upper, dtype=float)
    margin = np.minimum(joint_margin, 0.25 * np.where(np.isfinite(hi - lo), hi - lo, np.inf))
    lo_j = np.where(np.isfinite(lo), lo + margin, -np.pi)
    hi_j = np.where(np.isfinite(hi), hi - margin, np.pi)
    lim_v = np.asarray(model.vehicle_force_limits, dtype=float) * (1.0 - reserve)
    eff = np.asarray(model.effort_limit, dtype=float) * (1.0 - reserve)
    nt = 0 if thrusters is None else thrusters.n
    na, nq_free = len(i_att), (0 if fixed_posture else nj)
    hull = np.asarray(clearance_points_B, dtype=float).reshape(-1, 3)
    moving = _moving_bodies(model, vehicle_position)
    zero = np.zeros(model.nv)

    def config(x) -> np.ndarray:
        rpy = att0.copy()
        rpy[i_att] = x[1 : 1 + na]
        q = np.zeros(model.nq)
        q[3:7] = quat_from_rpy(rpy)
        q[7:] = posture if fixed_posture else x[1 + na : 1 + na + nq_free]
        if vehicle_position is None:  # put the vehicle where the end-effector is at the goal
            q[:3] = goal - end_effector_pose(model, data, q)[:3, 3]
        else:
            q[:3] = vehicle_position
        return q

    cache: dict[bytes, tuple] = {}

    def statics(x):
        key = x.tobytes()
        if key not in cache:
            q = config(x)
            g = inverse_dynamics(model, data, q, zero, zero)
            J = end_effector_jacobian(model, data, q)[:3]
            tau = g + x[0] * (J.T @ n)
            R, p = body_poses(model, data, q)
            pts = _clearance_points(p, R, q, hull, moving)
            if body_shapes:
                pts = np.vstack([pts, shape_points(model, R, p, n, moving)])
            if len(cache) >= 256:  # the finite differences of every constraint share the evaluations
                cache.clear()
            sv = np.linalg.svd(J[:, 6:], compute_uv=False)
            cache[key] = (q, tau, pts, end_effector_pose(model, data, q)[:3, 3], sv)
        return cache[key]

    act = lim_v > 0
    # only finite limits are constraints: an unlimited axis or joint (a URDF without an effort
    # limit) bounds nothing, and inf - inf in the finite differences would be NaN
    act_lim, eff_lim = act & np.isfinite(lim_v), np.isfinite(eff)
    ineq, eq = [], []
    if thrusters is None:
        ineq.append(
            lambda x: np.concatenate(
                [lim_v[act_lim] - statics(x)[1][:6][act_lim], lim_v[act_lim] + statics(x)[1][:6][act_lim]]
            )
        )
        if (~act).any():
            eq.append(lambda x: statics(x)[1][:6][~act])
    else:
        B = thrusters.matrix
        eq.append(lambda x: B @ x[-nt:] - statics(x)[1][:6])
    ineq.append(
        lambda x: np.concatenate([eff[eff_lim] - statics(x)[1][6:][eff_lim], eff[eff_lim] + statics(x)[1][6:][eff_lim]])
    )
    ineq.append(lambda x: -(statics(x)[2] - goal) @ n - clearance)
    bounds = [(0.0, None)] + [(-np.pi, np.pi) if i == 2 else (-max_tilt, max_tilt) for i in i_att]
    if not fixed_posture:
        bounds += list(zip(lo_j, hi_j))
    if nt:
        umax = thrusters.max_thrust * (1.0 - reserve)
        bounds += list(zip(-umax, umax))

    if fixed_posture and not na and nt == 0 and force is None:
        return _fixed(
            model,
            config(np.zeros(1)),
            n,
            data,
            lim_v=lim_v,
            eff=eff,
            goal=goal,
            clearance=clearance,
            hull=hull,
            reserve=reserve,
            moving=moving,
            body_shapes=body_shapes,
        )
    sigma0 = 0.25 * model.arm_length  # the arm's Jacobian singular values are compared with this, m/rad
    mid_j, half_j = 0.5 * (lo_j + hi_j), np.maximum(0.5 * (hi_j - lo_j), 1e-6)
    lim_all = np.concatenate([np.where(act, lim_v, 1.0), eff])
    use = np.concatenate([act, np.ones(nj, dtype=bool)])

    def margin_cost(x):
        tau = statics(x)[1]
        c = float(np.sum((tau[use] / lim_all[use]) ** 2))
        if nt:
            c += float(np.sum((x[-nt:] / (thrusters.max_thrust * (1.0 - reserve))) ** 2))
        if not fixed_posture:
            c += 0.01 * float(np.sum(((x[1 + na : 1 + na + nj] - mid_j) / half_j) ** 2))
            c += dexterity * float(np.sum((sigma0 / np.maximum(statics(x)[4], 1e-6)) ** 2))
        return c

    from scipy.optimize import minimize  # here: its import costs ~0.4 s of a cached `uvms run`

    def solve(x0, objective, jac, F_fixed=None):
        b = list(bounds)
        if F_fixed is not None:
            b[0] = (F_fixed, F_fixed)
            x0 = x0.copy()
            x0[0] = F_fixed
        res = minimize(
            objective, x0, jac=jac, method="SLSQP", bounds=b, constraints=cons, options={"maxiter": 300, "ftol": 1e-10}
        )
        x = res.x
        viol = max(
            [0.0]
            + [float(np.max(-c["fun"](x), initial=0.0)) for c in cons if c["type"] == "ineq"]
            + [float(np.max(np.abs(c["fun"](x)), initial=0.0)) for c in cons if c["type"] == "eq"]
        )
        return x, viol <= 1e-5 * max(1.0, x[0])

    q_starts: list[np.ndarray | None]
    if fixed_posture:
        q_starts = [None]
    elif starts is not None:
        q_starts = [np.clip(np.asarray(s, dtype=float), lo_j, hi_j) for s in starts]
    else:
        mid = 0.5 * (lo_j + hi_j)
        rng = np.random.default_rng(0)
        q_starts = [np.clip(np.zeros(nj), lo_j, hi_j), mid, *(rng.uniform(lo_j, hi_j) for _ in range(n_random))]
    at_goal = True  # the end-effector exactly at the goal (with the vehicle placed: by construction)
    if vehicle_position is not None and not fixed_posture:
        reached = [
            _reach_goal(model, data, config(np.concatenate([[0.0], att0[i_att], qs, np.zeros(nt)])), goal, lo_j, hi_j)
            for qs in q_starts
        ]
        q_starts += [q_arm for q_arm, _ in reached]
        at_goal = contact_radius == 0.0 or min(err for _, err in reached) <= REACH_TOL
    if vehicle_position is not None and at_goal:
        eq.append(lambda x: statics(x)[3] - goal)
    elif vehicle_position is not None:  # on the plane within the radius, both scaled to O(1)
        eq.append(lambda x: np.array([(statics(x)[3] - goal) @ n / contact_radius]))
        ineq.append(lambda x: np.array([1.0 - np.sum((statics(x)[3] - goal) ** 2) / contact_radius**2]))
    cons = [{"type": "ineq", "fun": f} for f in ineq] + [{"type": "eq", "fun": f} for f in eq]
    best, best_cost = None, np.inf
    for qs in q_starts:
        x0 = np.concatenate(
            [[1.0 if force is None else float(force)], att0[i_att], [] if qs is None else qs, np.zeros(nt)]
        )
        if force is None:
            x, ok = solve(x0, lambda x: -x[0], lambda x: -np.eye(len(x))[0])
            if ok and (best is None or x[0] > best[0] + 1e-9):
                best = x.copy()
        else:
            x, ok = solve(x0, margin_cost, None, F_fixed=float(force))
            if ok and margin_cost(x) < best_cost:
                best, best_cost = x.copy(), margin_cost(x)
    if best is not None and force is None and refine and not (fixed_posture and not na):
        F_star = best[0]
        x, ok = solve(best, margin_cost, None, F_fixed=F_star)
        if ok:
            best = x
    if best is None:
        free = tuple(free_attitude) + (() if fixed_posture else ("posture",))
        return Capacity(
            0.0,
            config(np.concatenate([[0.0], att0[i_att], [] if fixed_posture else 0.5 * (lo_j + hi_j), np.zeros(nt)])),
            np.zeros(model.nv),
            ("no configuration holds any force (goal out of reach or the statics alone exceed a limit)",),
            free,
            reserve,
            joint_names=tuple(model.joint_names),
        )
    q, tau, pts, _, _ = statics(best)
    binding = _binding(
        model,
        best,
        tau,
        lim_v=lim_v,
        eff=eff,
        lo_j=lo_j,
        hi_j=hi_j,
        fixed_posture=fixed_posture,
        na=na,
        thrusters=thrusters,
        nt=nt,
        pts=pts,
        goal=goal,
        n=n,
        clearance=clearance,
        umax_r=None if not nt else thrusters.max_thrust * (1.0 - reserve),
        tilt=[(k, a, max_tilt) for k, a in enumerate(free_attitude) if a != "yaw"],
    )
    if not at_goal:
        off = float(np.linalg.norm(statics(best)[3] - goal))
        binding += (
            f"reach: the goal is beyond the arm's reach from the vehicle's position; the contact is "
            f"{1000 * off:.1f} mm from it (within {1000 * contact_radius:g} mm)",
        )
    free = (
        tuple(free_attitude)
        + (() if fixed_posture else ("posture",))
        + (("vehicle position",) if vehicle_position is None else ())
    )
    return Capacity(
        float(best[0]),
        q,
        tau,
        binding,
        free,
        reserve,
        thrust=None if not nt else best[-nt:].copy(),
        joint_names=tuple(model.joint_names),
    )


def cached_max_contact_force(model, goal_W, normal_W=(1.0, 0.0, 0.0), **kw) -> Capacity:
    """:func:`max_contact_force`, its result kept in the per-user cache (uvms.control.cache) under a
    key of the model's parameters, every argument and the code's version: the same inputs give a
    bit-identical :class:`Capacity`, computed or read back."""
    from uvms.control import cache

    if kw.get("data") is not None:
        kw = {k: v for k, v in kw.items() if k != "data"}  # a workspace, not an input
    parts = (model, np.asarray(goal_W, dtype=float), np.asarray(normal_W, dtype=float), sorted(kw.items()))
    return cache.cached(
        "capacity",
        parts,
        lambda: max_contact_force(model, goal_W, normal_W, **kw),
        _capacity_payload,
        _capacity_from_payload,
    )


def _capacity_payload(c: Capacity) -> dict:
    return dict(
        force_n=c.force_n,
        q=c.q.tolist(),
        tau=c.tau.tolist(),
        binding=list(c.binding),
        free=list(c.free),
        reserve=c.reserve,
        thrust=None if c.thrust is None else c.thrust.tolist(),
        joint_names=list(c.joint_names),
    )


def _capacity_from_payload(p: dict) -> Capacity:
    return Capacity(
        float(p["force_n"]),
        np.array(p["q"], dtype=float),
        np.array(p["tau"], dtype=float),
        tuple(str(b) for b in p["binding"]),
        tuple(str(f) for f in p["free"]),
        float(p["reserve"]),
        thrust=None if p["thrust"] is None else np.array(p["thrust"], dtype=float),
        joint_names=tuple(str(j) for j in p["joint_names"]),
    )


def _binding(
    model,
    x,
    tau,
    *,
    lim_v,
    eff,
    lo_j,
    hi_j,
    fixed_posture,
    na,
    thrusters,
    nt,
    pts,
    goal,
    n,
    clearance,
    umax_r=None,
    tol=1e-4,
    tilt=(),
) -> tuple[str, ...]:
    out = []
    if thrusters is None:
        for i in range(6):
            if lim_v[i] > 0 and abs(tau[i]) >= lim_v[i] * (1.0 - tol):
                out.append(f"{AXES[i]} at {tau[i]:+.1f} {'N' if i < 3 else 'N m'} (limit {lim_v[i]:.1f})")
    else:
        u = x[-nt:]
        for k, name in enumerate(thrusters.names):
            if abs(u[k]) >= umax_r[k] * (1.0 - tol):
                out.append(f"thruster {name} at {u[k]:+.1f} N (limit {umax_r[k]:.1f})")
    for j, name in enumerate(model.joint_names):
        if abs(tau[6 + j]) >= eff[j] * (1.0 - tol):
            out.append(f"joint {name} torque {tau[6 + j]:+.1f} N m (limit {eff[j]:.1f})")
        if not fixed_posture:
            qj = x[1 + na + j]
            if qj <= lo_j[j] + 1e-4 or qj >= hi_j[j] - 1e-4:
                out.append(f"joint {name} at its position limit ({qj:+.2f} rad, less the margin)")
    if np.any(-(pts - goal) @ n - clearance <= 1e-4):
        out.append("clearance: the vehicle or a link reaches the object's plane")
    for k, name, bound in tilt:  # a free roll or pitch: x[1 + k], k its place in free_attitude
        if abs(x[1 + k]) >= bound - 1e-4:
            out.append(f"{name} at its tilt bound ({np.degrees(x[1 + k]):+.1f} deg)")
    return tuple(out)


def _reach_goal(model, data, q, goal, lo_j, hi_j) -> tuple[np.ndarray, float]:
    """A start posture moved onto the goal: with the vehicle's position fixed, the end-effector at
    the goal is an equality of the arm's kinematics, which no default start satisfies. From such a
    start SLSQP raises F and moves toward the goal at once, and on a goal to the side (the arm's
    yaw far from its starts) its line search can stall with F at an actuator bound and the
    end-effector short of the goal: every start infeasible, 0 N reported where the strategy holds
    the force. Its inverse kinematics (uvms.control.reach.arm_ik, within the search's joint bounds)
    from the start puts it at the goal, or as close as the bounds allow, first. Returns the posture
    and the distance it leaves to the goal, m."""
    from types import SimpleNamespace

    from uvms.control.reach import arm_ik

    _, q_arm, err = arm_ik(
        SimpleNamespace(model=model, data=data), q, goal, iters=200, tol=0.1 * REACH_TOL, bounds=(lo_j, hi_j)
    )
    return q_arm, err


def _moving_bodies(model, vehicle_position) -> np.ndarray:
    """Which bodies' origins the clearance constrains (the end-effector's body, the last, never:
    it is at the goal). With the vehicle's position free, every other body and the vehicle's
    ``clearance_points_B``. With it given (the decoupled strategy's stop point), only the bodies the
    posture moves: the vehicle and the bodies fixed to it are where the caller put them, and the
    simulated object is touched by the end-effector alone, so they cannot limit the force."""
    nb = len(model.parent)
    keep = np.ones(nb, dtype=bool)
    keep[-1] = False
    if vehicle_position is not None:
        keep &= np.asarray(model.parent) > 0  # -1: the vehicle; 0: a body fixed to it by its joint's origin
    return keep


def _clearance_points(p, R, q, hull, moving) -> np.ndarray:
    """The points kept ``clearance`` behind the object's plane (_moving_bodies)."""
    if len(hull) and moving[0]:
        return np.vstack([p[moving], q[:3] + hull @ R[0].T])
    return p[moving]


def _fixed(model, q, n, data, *, lim_v, eff, goal, clearance, hull, reserve, moving, body_shapes=False) -> Capacity:
    """Nothing to choose but F: tau = g + F c is linear in F, each limit bounds F directly."""
    zero = np.zeros(model.nv)
    g = inverse_dynamics(model, data, q, zero, zero)
    c = end_effector_jacobian(model, data, q)[:3].T @ n
    lim = np.concatenate([lim_v, eff])
    names = [f"{a}" for a in AXES] + [f"joint {j} torque" for j in model.joint_names]
    hi, why = np.inf, []
    lo = 0.0
    p_E = end_effector_pose(model, data, q)[:3, 3]
    if np.linalg.norm(p_E - goal) > 1e-6:
        raise ValueError(
            f"goal_W: the fixed configuration puts the end-effector at {np.round(p_E, 4).tolist()}, "
            f"not at the goal {goal.tolist()}"
        )
    for i in range(model.nv):
        if i < 6 and lim[i] == 0.0:  # unactuated: must balance by itself
            if abs(c[i]) < 1e-12:
                if abs(g[i]) > 1e-9:
                    hi, why = 0.0, [f"{names[i]} unbalanced by the statics alone"]
                continue
            f = -g[i] / c[i]
            lo, hi, why = max(lo, f), min(hi, f), [f"{names[i]} balance"]
            continue
        if abs(c[i]) < 1e-12:
            continue
        # -lim <= g + F c <= lim
        a, b = sorted(((-lim[i] - g[i]) / c[i], (lim[i] - g[i]) / c[i]))
        lo = max(lo, a)
        if b < hi - 1e-12:
            hi, why = b, [f"{names[i]} at its limit ({lim[i]:.1f})"]
        elif abs(b - hi) <= 1e-12:
            why.append(f"{names[i]} at its limit ({lim[i]:.1f})")
    R, p = body_poses(model, data, q)
    pts = _clearance_points(p, R, q, hull, moving)
    if body_shapes:
        pts = np.vstack([pts, shape_points(model, R, p, n, moving)])
    if np.any(-(pts - goal) @ n < clearance):
        hi, why = 0.0, ["clearance: the vehicle or a link reaches the object's plane"]
    F = hi if (np.isfinite(hi) and hi >= lo) else 0.0
    return Capacity(float(F), q, g + F * c, tuple(why), (), reserve, joint_names=tuple(model.joint_names))
