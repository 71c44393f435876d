"""The coupled strategy (paper Sec. 3.2): one operational-space controller for the whole UVMS.

Per control tick, with the controller's estimated model (tilde quantities in the paper):

1. The parallel sliding-mode law (uvms.control.sliding, Appendix B gains) gives the task
   acceleration ``a_x = p_ddot_des + u_p + u_f`` (Eqs. 15, 16, 13, 19), with the gain law's
   M(x) the whole UVMS's inertia along the task (weights ``CoupledWeights``), as before. In
   contact the desired force is fed forward as a pure end-effector force ``J^T F_des n``.
2. Feedback linearisation (Eq. 17) and the generalised inverse (Eqs. 18, 19) are done together
   at acceleration level: find the generalised acceleration ``nu_dot`` that
   (a) gives the end-effector acceleration ``J nu_dot + J_dot nu = a_x``,
   (b) needs no roll moment from the vehicle, which has no roll actuation
       (row 3 of ``M nu_dot + b + J^T T_f`` is zero),
   (c) keeps the joints off their limits and within their speed limits (active set),
   and is the closest, in the metric of the inertia M, to a secondary acceleration
   ``nu_dot_0``. Then ``tau = M nu_dot + b + J^T T_f``. This is the dynamically consistent
   inverse ``J_bar = M^-1 J^T Lambda``: the task part equals ``J^T [Lambda (a_x - J_dot nu) +
   alpha]`` of Eq. 19 and the light arm takes the task's fast corrections.
3. ``nu_dot_0`` moves the heavy vehicle slowly: it follows the end-effector's reference to where
   the arm, at its working posture, reaches it (PID on that point). Pitch is levelled, yaw held,
   roll left to its own restoring moment, and the arm held at its posture by a joint stiffness.
4. The vehicle's generalised force is kept inside the thrust limits by priorities (restoring
   forces and force feed-forward, then attitude, then position), and the integral sliding mode
   is told what was really applied (``smc_account``, the anti-windup both strategies share).

The tick is compiled: :func:`uvms.control.kernels.coupled_tick` (docs/control.md, "How a tick
runs"). Choices needed at 10 Hz on the mismatched plant are explained where they are coded
there: the zero-order-hold inertia of the friction-damped joints (``_zoh_inertia``), the
inertia metric and the joint limits (``_coupled_solve``), the vehicle's reference-following and
passive roll, the posture stiffness, the force and tangential damping and the feed-forward rise
(``coupled_tick``), the prioritised command scaling (its last section) and the ISM anti-windup
(``smc_account``, uvms.control.sliding).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from uvms.control import kernels as CK
from uvms.control.estimate import ModelView, OdometryHold
from uvms.control.planner import PlannedReference, check_trajectory, plan_for
from uvms.control.posture import PostureLaw, require_translation
from uvms.control.sliding import smc_params
from uvms.control.trajectory import Cycloid
from uvms.dynamics.fastcall import bind, f64
from uvms.dynamics.params import c_array

LOG_KEYS = (
    "ref_x",
    "ref_y",
    "ref_z",
    "f_n",
    "f_des",
    "force_active",
    "delta",
    "m_x_n",
    "cmd_scale",
    "cmd_scale_attitude",
    "limited_joints",
)


class CoupledController:
    """Coupled UVMS force/position controller. See module docstring; one tick is the compiled
    :func:`uvms.control.kernels.coupled_tick`.

    Parameters
    ----------
    est_model : the controller's own (estimated) model.
    task : :class:`uvms.control.task.ContactGoal` (goal, normal, F_des, trajectory time).
    gains : :class:`uvms.control.gains.Gains`.
    period : control period, s.
    normal_priority : ``"force"`` (ours) or ``"position"`` (the paper's literal law), see
        :mod:`uvms.control.sliding`.
    posture : the arm's working posture (joint angles), ``None`` (the posture at the start) or
        ``"capacity"`` (:func:`capacity_posture`).
    odometry_hold : with sensing, hold still in contact in the odometry frame
        (:class:`uvms.control.estimate.OdometryHold`); False: on the map estimate.
    trajectory : ``"cycloid"`` (the paper's Eq. 21 from the end-effector to the goal, the arm's
        to its posture) or ``"planned"`` (uvms.control.planner: the end-effector follows the planned
        approach of the whole UVMS, and the null space the planned arm configuration).
    tangent_priority : ``"position"`` (the law as it is) or ``"friction"`` (ours: in contact, the
        position law leaves the tangent plane to the static friction, see :mod:`uvms.control.sliding`).
    """

    strategy = "coupled"

    def __init__(
        self,
        est_model,
        task,
        gains,
        period: float,
        normal_priority: str = "force",
        posture=None,
        odometry_hold: bool = True,
        trajectory: str = "cycloid",
        *,
        tangent_priority: str = "position",
    ):
        self.trajectory = check_trajectory(trajectory, est_model)
        self.view = ModelView(est_model)
        self.hold = OdometryHold(odometry_hold)
        self.model = est_model
        self.task = task
        self.gains = gains
        self.period = period
        self.smc_params = smc_params(
            gains.smc, period, task.normal_W, normal_priority, tangent_priority=tangent_priority
        )
        if isinstance(posture, str):
            if posture != "capacity":
                raise ValueError(f"posture: expected joint angles, None or 'capacity', got {posture!r}")
            posture = capacity_posture(est_model, task)
        self.posture = None if posture is None else np.asarray(posture, dtype=float)
        nv = est_model.nv
        w = gains.coupled
        g = gains.null
        require_translation(est_model, "coupled")
        law = PostureLaw(est_model, g)
        lim = np.asarray(est_model.vehicle_force_limits, dtype=float)
        # vehicle axes without actuation (Nessie: roll): a constraint row each, left to their own
        # restoring moments (see _secondary)
        passive = [i for i in range(6) if not lim[i] > 0.0]
        c = c_array
        self.params = CK.CoupledParams(
            smc=self.smc_params,
            n_task=c(task.normal_W),
            goal=c(task.goal_W),
            force_des=float(task.force_des),
            force_start_radius=float(task.force_start_radius),
            period=float(period),
            weights=c(
                [*(w.vehicle_linear_weight,) * 3, *(w.vehicle_angular_weight,) * 3, *(w.joint_weight,) * (nv - 6)]
            ),
            inertia_metric=w.metric == "inertia",
            friction=c(est_model.joint_friction),
            force_damping=float(gains.smc.force_damping),
            tangent_damping=float(gains.smc.tangent_damping),
            force_rise_time=float(gains.smc.force_rise_time),
            vehicle_kp=float(g.vehicle_kp),
            vehicle_kd=float(g.vehicle_kd),
            vehicle_ki=float(g.vehicle_ki),
            attitude_kp=float(g.attitude_kp),
            attitude_kd=float(g.attitude_kd),
            posture_contact_scale=float(g.posture_contact_scale),
            speed_ratio=float(g.speed_ratio),
            stop_margin=float(g.stop_margin),
            stop_rate=float(g.stop_rate),
            posture_kp=c(law.kp),
            posture_kd=c(law.kd),
            posture_lo=c(law.lo),
            posture_hi=c(law.hi),
            limit_kp=float(law.limit_kp),
            lower=c(est_model.lower),
            upper=c(est_model.upper),
            velocity_limit=c(est_model.velocity_limit),
            effort_limit=c(est_model.effort_limit),
            force_limits=c(lim),
            passive=c(passive, np.int64).reshape(-1),
            attitude_axes=c([i for i in (3, 4, 5) if lim[i] > 0.0], np.int64).reshape(-1),
            roll_passive=3 in passive,
        )
        self._log_buf = np.zeros(len(LOG_KEYS))
        self._log: dict[str, float] = {}
        self._tick: Callable[..., Any] | None = None

    def reset(self, meas):
        """Start from the measurement ``meas``: the cycloid from the end-effector's position to the
        goal, the sliding-mode and integral states at zero."""
        s = self.view.snapshot(meas.q, meas.v, meas.wrench_E)
        self.hold.reset()
        self._log = {}
        self._tick = None
        self.smc = CK.new_smc_state()
        goal = np.asarray(self.task.goal_W, dtype=float)
        q_arm0 = meas.q[7:].copy()
        target = q_arm0 if self.posture is None else self.posture
        # move the arm to its working posture smoothly, over the task's arm trajectory time
        Cycloid(s.p_WE, goal, self.task.trajectory_time, meas.t)  # both check their duration
        Cycloid(q_arm0, target, self.task.arm_trajectory_time, meas.t)
        nj = self.model.nj
        self.state = CK.CoupledState(
            ee_path=CK.new_path(s.p_WE, goal, self.task.trajectory_time, meas.t),
            posture_path=CK.new_path(q_arm0, target, self.task.arm_trajectory_time, meas.t),
            int_ev=np.zeros(3),
            yaw0=np.array([s.rpy[2]], dtype=float),
            t_force=np.array([np.nan]),
            integrate=np.ones(1),
            planned=np.zeros(1),
            ext=np.zeros(9 + 3 * nj),
        )
        self.planned = None
        if self.trajectory == "planned":
            plan = plan_for(self.model, self.task, meas.q, self.posture, self.gains.pilim.speed_limit)
            self.planned = PlannedReference(plan, meas.t)
            self.state.planned[0] = 1.0

    def __call__(self, meas) -> np.ndarray:
        view = self.view
        meas = self.hold(meas, self._log.get("force_active", 0.0) > 0.5)  # in contact since the last tick
        q, v = f64(meas.q), f64(meas.v)
        if self.planned is not None:
            ee, q_r, qd_r, qdd_r, _ = self.planned.at(float(meas.t))
            ext = self.state.ext
            ext[:9], ext[9 : 9 + q_r.size], ext[9 + q_r.size : 9 + 2 * q_r.size], ext[9 + 2 * q_r.size :] = (
                ee,
                q_r,
                qd_r,
                qdd_r,
            )
        ts = view.task_state(q, v)
        args = (
            self.params,
            self.state,
            self.smc,
            CK.TickMeasurement(float(meas.t), q, v, f64(meas.wrench_E)),
            ts,
            self._log_buf,
        )
        if self._tick is None:  # the types stay those of the first tick's (uvms.dynamics.fastcall)
            self._tick = bind(CK.coupled_tick, *args)
        tau = self._tick(*args)
        self._log = dict(zip(LOG_KEYS, self._log_buf.tolist()))
        self._log["phase"] = 2.0
        if getattr(meas, "q_odom", None) is not None:  # with sensing: whether it holds still in the odometry frame
            self._log["odometry_hold"] = float(self.hold.active)
        return tau

    def log(self) -> dict[str, float]:
        """The scalars of the last tick (references, phase, sliding variables, saturation)."""
        return self._log


def capacity_posture(est_model, task, *, body_shapes: bool = False) -> np.ndarray:
    """The arm posture that holds the task's F_des at its goal with the most actuator margin
    (uvms.control.capacity, on the controller's estimate; vehicle level, yaw 0, roll free): the
    line of force passes as close to the vehicle's centre as the arm allows, so the force's pitch
    and yaw moments, and the joint torques, are small. The coupled strategy's null space holds the
    arm there (``posture="capacity"``) instead of at a fixed working posture. ``dexterity`` keeps
    the arm off its stretched, singular posture (with 0 the margin optimum is an almost straight
    arm, which cannot take the fast corrections along the normal: at 70.6 N the end-effector then
    swung 1.2-1.7 cm along the plane). Above the feasible force, the posture that holds the most.
    ``body_shapes`` (whole-body contact): every body's collision shapes keep clear of the plane,
    not only the link origins (``capacity.max_contact_force``). The optimum is kept in the
    per-user cache (uvms.control.cache), bit-identical."""
    from uvms.control.capacity import cached_max_contact_force

    lim = np.asarray(est_model.vehicle_force_limits, dtype=float)
    passive = tuple(a for a, i in zip(("roll", "pitch", "yaw"), (3, 4, 5)) if not lim[i] > 0.0)
    kw: dict = dict(free_attitude=passive, dexterity=0.1)
    if body_shapes:
        kw["body_shapes"] = True
    cap = cached_max_contact_force(est_model, task.goal_W, task.normal_W, force=task.force_des, **kw)
    if not cap.force_n > 0.0:  # F_des beyond the feasible force: the posture that holds the most
        cap = cached_max_contact_force(est_model, task.goal_W, task.normal_W, reserve=0.0, **kw)
    if not cap.force_n > 0.0:
        current = [float(c) for c in getattr(est_model, "current_W", (0.0, 0.0, 0.0))]
        water = (
            f" with the water current current_W {current} m/s (its drag on the vehicle counts against the same limits)"
            if any(current)
            else ""
        )
        raise ValueError(
            f"posture: no posture holds any force at the goal {[float(g) for g in task.goal_W]}{water} "
            f"({'; '.join(cap.binding)})"
        )
    return cap.posture
