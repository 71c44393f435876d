"""The decoupled strategy (paper Sec. 3.1): task decomposition, PILIM vehicle control and a
parallel force/position sliding-mode controller for the arm alone.

* Task decomposition (Algorithm 1). While the distance from the vehicle to the goal is at least
  the threshold L, the vehicle moves toward the goal and the arm holds its station; once it is
  below L, the vehicle holds its station and the arm moves to the goal and pushes. The vehicle
  point whose distance is measured is the arm's base (the point the paper's world frame and
  trajectories are referred to), and the switch is one-way (docs/control.md).
* PILIM (Eq. 5): a position loop in the body frame, a PI velocity loop, saturation at the
  thrusters' generalised force limits, no roll actuation. Eq. 5 writes the velocity error as
  ``x_dot - u``; with positive gains that is positive feedback, so ``u - x_dot`` is used.
* The arm (Eqs. 6-14): the same integral sliding-mode position law and sliding-mode force law
  as the coupled strategy, in operational space with the arm's own estimated operational-space
  inertia and feedback linearisation (Appendix B: "designed ... assuming a decoupled system as a
  consequence of using a feedback-linearisation technique"); the vehicle is treated as a fixed
  base and its motion as a disturbance: nothing of the arm's reaction is fed to the vehicle
  controller, and nothing of the vehicle's motion but what the arm's sensors see is fed to the arm.

The tick is compiled (uvms.control.kernels.decoupled_tick; docs/control.md, "How a tick
runs"); what stays in Python here: Algorithm 1's switch (_switch_now), the reachability test
(_reachable), the joint-space path (_plan_joint_path, _joint_ref) and the approach bound's
bounded least-squares correction (_approach_correction).

Ours, each explained where it is done: PILIM feeds the reference velocity forward and, at the
switch, brakes to rest instead of stopping dead (decoupled_tick); the arm's feedback
linearisation is exact over the 0.1 s hold of the command, with the drives' friction
(uvms.control.kernels.discrete_inertia); its gains are scaled to the arm's own inertia (DecoupledArmGains); its joint
rates are kept within the drives' speed limit, the joint limits and, until force control, off
the object away from the goal (_approach_correction), with anti-windup of the sliding-mode integrators
(smc_account); the force reference ramps up (kernels._force_ref); an arm that cannot follow its
reference holds where it is (decoupled_tick's stall detection). Optionally (``arm_path="joint"``) the arm's reference after
the switch is a joint-space cycloid to an inverse-kinematics solution for the goal rather than
a straight Cartesian line (_plan_joint_path, _joint_ref).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from uvms.control import kernels as CK
from uvms.control.estimate import ModelView, OdometryHold
from uvms.control.gains import sized_m_min, sized_pilim
from uvms.control.planner import PlannedReference, check_trajectory, plan_for
from uvms.control.posture import PostureLaw, require_translation
from uvms.control.reach import arm_ik
from uvms.control.sliding import smc_params
from uvms.control.task import tangent_basis
from uvms.control.trajectory import Cycloid
from uvms.dynamics import kernels as K
from uvms.dynamics.fastcall import bind, f64
from uvms.dynamics.params import c_array

LOG_KEYS = (
    "ref_x",
    "ref_y",
    "ref_z",
    "f_n",
    "f_des",
    "force_active",
    "phase",
    "distance_to_goal",
    "arm_stalled",
    "sigma_min",
    "m_x_n",
    "delta",
)


class PILIM:
    """Proportional-Integral LIMited vehicle controller (paper Eq. 5), body frame, per axis.

    ``v_ff_W`` (optional) is the reference velocity of the vehicle, world frame: it is added to
    the position loop's output u (a velocity demand), so that the vehicle tracks a moving
    reference without a lag of v / kpp (ours; Eq. 5 has a set point only)."""

    def __init__(self, gains, limits, period: float, inertia=None):
        self.kpp = np.array(gains.kpp)
        self.kpv = np.array(gains.kpv)
        self.kiv = np.array(gains.kiv)
        self.vmax = np.array(gains.speed_limit)
        self.lim = np.asarray(limits, dtype=float)
        self.dt = period
        self.integral = np.zeros(6)
        self.inertia = None if inertia is None else np.asarray(inertia, dtype=float)
        self._params: CK.PILIMParams | None = None  # the compiled tick's (built at the first call, after use_thrusters)
        self._sat, self._step, self._zero3 = np.zeros(6), np.zeros(6), np.zeros(3)
        self.state = CK.PILIMState(self.integral, self._sat, self._step)  # the compiled tick's view of them
        self._last = False

    def use_thrusters(self, thrusters, cutoff_hz: float | None = None) -> None:
        """The vehicle's actuators are ``thrusters`` (a ``uvms.control.allocation.ThrusterSet``)
        that follow their command through a first-order lag at ``cutoff_hz``: the velocity loop's
        crossover kpv / M is bounded at half the lag's corner 2 pi f_c, per axis, and the
        integral's zero kiv / kpv comes down by the same factor (kiv by its square), so that it
        stays as far below the crossover as in the design. The box-actuator gains put the
        crossover at 4-5 1/s, beyond Nessie's 3.5 rad/s corner: the lagged loop rang, the
        vertical pair saturated on heave and pitch together and the stiff case rolled 30-37 deg
        (docs/control.md, "Thrusters as the actuators"). What the thrusters fall short of is
        accounted by :meth:`account`."""
        if cutoff_hz is not None and self.inertia is not None:
            kpv = np.minimum(self.kpv, 0.5 * 2.0 * np.pi * cutoff_hz * self.inertia)
            ratio = np.divide(kpv, self.kpv, out=np.ones(6), where=self.kpv > 0)
            self.kpv, self.kiv = kpv, self.kiv * ratio**2
            self._params = None

    def __call__(self, p_des_W, att_des, p_WB, R_WB, rpy, nu, v_ff_W=None) -> np.ndarray:
        """The generalised force (uvms.control.kernels.pilim_tick): position error in the body
        frame (roll levelled only where the vehicle has roll authority; Eq. 5 leaves it out:
        Nessie has none), the reference velocity fed forward, the velocity demand limited to
        the nominal speeds, the PI velocity loop saturated at the force limits with anti-windup
        (an axis integrates only while not saturated further in the same direction)."""
        if self._params is None:
            self._params = self.kernel_params()
        v_ff = self._zero3 if v_ff_W is None else np.asarray(v_ff_W, dtype=float)
        sat = CK.pilim_tick(
            self._params,
            self.state,
            CK.VehicleReference(np.asarray(p_des_W, dtype=float), np.asarray(att_des, dtype=float), v_ff),
            CK.VehiclePose(np.asarray(p_WB, dtype=float), R_WB, rpy, np.asarray(nu, dtype=float)),
        )
        self._last = True
        return sat

    def kernel_params(self) -> CK.PILIMParams:
        """The gains as the compiled ticks take them (after use_thrusters, if any)."""
        return CK.PILIMParams(
            kpp=c_array(self.kpp),
            kpv=c_array(self.kpv),
            kiv=c_array(self.kiv),
            vmax=c_array(self.vmax),
            lim=c_array(self.lim),
            dt=float(self.dt),
        )

    def account(self, tau_applied) -> None:
        """Anti-windup against the real actuators (thrusters: their polytope, not the box): the
        integral step of an axis is taken back when the applied force falls short of the command
        in the direction the integral was growing. Without this call, only the box counts."""
        if not self._last:
            return
        sat, step = self._sat, self._step
        short = sat - np.asarray(tau_applied, dtype=float)
        self.integral -= np.where((short * step > 0.0) & (np.abs(short) > 1e-6), step, 0.0)
        self._last = False


class DecoupledController:
    """Decoupled UVMS controller. See module docstring.

    Parameters
    ----------
    est_model : the controller's own (estimated) model.
    task : :class:`uvms.control.task.ContactGoal`.
    gains : :class:`uvms.control.gains.Gains`.
    period : control period, s.
    threshold : task-decomposition threshold L, m (default: the arm's length).
    decomposition : ``"distance"`` (Algorithm 1: distance to the goal below L) or ``"reachable"``
        (ours: the arm can reach the goal from where the vehicle is, see ``uvms.control.reach``).
    posture : arm working posture for the null space of the arm's task (rad).
    arm_path : the arm's reference after the switch: ``"cartesian"`` (a straight cycloid of the
        end-effector to the goal) or ``"joint"`` (ours: a cycloid in joint space to an inverse
        kinematics solution for the goal, see _joint_ref; falls back to ``"cartesian"`` when the
        inverse kinematics fails).
    trajectory : ``"cycloid"`` (Algorithm 1 on the paper's cycloids) or ``"planned"``
        (uvms.control.planner: the vehicle's and the arm's references are the planned approach of
        the whole UVMS from the start; no threshold test: one phase, the arm's).
    odometry_hold : with sensing, hold still in contact in the odometry frame
        (:class:`uvms.control.estimate.OdometryHold`); False: on the map estimate.
    tangent_priority : ``"position"`` (the law as it is) or ``"friction"`` (ours: in contact, the
        position law leaves the tangent plane to the static friction, see :mod:`uvms.control.sliding`).
    """

    strategy = "decoupled"

    def __init__(
        self,
        est_model,
        task,
        gains,
        period: float,
        *,
        threshold: float | None = None,
        normal_priority: str = "force",
        posture=None,
        decomposition: str = "distance",
        arm_path: str = "cartesian",
        odometry_hold: bool = True,
        trajectory: str = "cycloid",
        tangent_priority: str = "position",
    ):
        self.trajectory = check_trajectory(trajectory, est_model)
        self.hold = OdometryHold(odometry_hold)
        if arm_path not in ("cartesian", "joint"):
            raise ValueError(f"arm_path: expected 'cartesian' or 'joint', got {arm_path!r}")
        self.arm_path = arm_path
        if decomposition not in ("distance", "reachable"):
            raise ValueError(f"decomposition: expected 'distance' or 'reachable', got {decomposition!r}")
        self.decomposition = decomposition
        self._reach_checked = -np.inf
        self.view = ModelView(est_model)
        self.model = est_model
        self.task = task
        self.gains = gains
        self.period = period
        self.L = est_model.arm_length if threshold is None else float(threshold)
        ga = gains.arm
        # the arm's own sliding-mode gains: Appendix B's k and rho1 scaled to the arm alone
        # (DecoupledArmGains); c1, c2, rho2, c3 are Appendix B's
        upd = {"k": tuple(np.array(gains.smc.k) * ga.k_scale), "rho1": tuple(np.array(gains.smc.rho1) * ga.rho1_scale)}
        if ga.phi_s is not None:
            upd["phi_s"] = ga.phi_s
        smc = smc_params(
            gains.smc.model_copy(update=upd), period, task.normal_W, normal_priority, tangent_priority=tangent_priority
        )
        self.posture = None if posture is None else np.asarray(posture, dtype=float)
        law = PostureLaw(est_model, gains.null)
        self.m_min = sized_m_min(ga, float(np.sum(est_model.mass[1:])))  # every body but the vehicle
        require_translation(est_model, "decoupled")
        m = est_model
        self.arm_params = CK.ArmParams(
            smc=smc,
            n_task=c_array(task.normal_W),
            goal=c_array(task.goal_W),
            period=float(period),
            m_min=float(self.m_min),
            dls_sigma=float(ga.dls_sigma),
            dls_lambda=float(ga.dls_lambda),
            friction=c_array(m.joint_friction),
            posture_kp=c_array(law.kp),
            posture_kd=c_array(law.kd),
            posture_lo=c_array(law.lo),
            posture_hi=c_array(law.hi),
            limit_kp=float(law.limit_kp),
            speed_ratio=float(ga.speed_ratio),
            limit_rate=float(ga.limit_rate),
            approach_margin=float(ga.approach_margin),
            approach_radius=float(ga.approach_radius),
            approach_rate=float(ga.approach_rate),
            force_damping=float(gains.smc.force_damping),
            lower=c_array(m.lower),
            upper=c_array(m.upper),
            velocity_limit=c_array(m.velocity_limit),
            effort_limit=c_array(m.effort_limit),
            tangent_damping=float(gains.smc.tangent_damping),
        )
        self.smc = CK.new_smc_state()
        self._p_BA = c_array(m.p_parent[1])  # the arm's base point in the vehicle frame
        self._n, self._goal = c_array(task.normal_W), c_array(task.goal_W)
        self._log_buf = np.zeros(len(LOG_KEYS))
        self._log: dict[str, float] = {}
        self._nv = int(est_model.nv)
        self._tick: Callable[..., Any] | None = None

    def reset(self, meas):
        """Start from the measurement ``meas``: the vehicle phase of Algorithm 1, the controllers'
        states at zero."""
        s = self.view.snapshot(meas.q, meas.v, meas.wrench_E)
        self.hold.reset()
        self._log = {}
        self._tick = None
        self._smc_reset()
        M_v = np.diag(s.M)[:6].copy()
        self.pilim = PILIM(sized_pilim(self.gains.pilim, M_v), self.model.vehicle_force_limits, self.period, M_v)
        if getattr(self, "_thrusters", None) is not None:
            self.pilim.use_thrusters(*self._thrusters)
        self._D = None  # the tick's parameters, built at the first tick (after use_thrusters)
        goal = self._goal
        p_WB0 = meas.q[:3].copy()
        R_des = _yaw(s.rpy[2])
        # the vehicle is sent so that its arm base reaches the goal (Algorithm 1: x_des_v = p_des)
        p_WB_goal = goal - R_des @ self.model.arm_base_B
        self.vehicle_traj = Cycloid(p_WB0, p_WB_goal, self.task.trajectory_time, meas.t)
        Cycloid(p_WB0, p_WB_goal, self.task.arm_trajectory_time, meas.t)  # checks the arm's duration too
        nj = self.model.nj
        nan = np.array([np.nan])
        self.state = CK.DecoupledState(
            phase=np.zeros(1),
            t_switch=nan.copy(),
            t_force=nan.copy(),
            stalled=np.zeros(1),
            t_stall=nan.copy(),
            t_reach=np.array([-np.inf]),
            use_ext=np.zeros(1),
            planned=np.zeros(1),
            excess=np.zeros(1),
            f_ref=np.zeros(1),
            finish=np.zeros(1),
            att_des=np.array([0.0, 0.0, s.rpy[2]]),
            vehicle_path=CK.new_path(p_WB0, p_WB_goal, self.task.trajectory_time, meas.t),
            hold=np.zeros(3),
            v_stop=np.zeros(3),
            r_WE0=s.p_WE - p_WB0,  # end-effector offset carried rigidly by the vehicle
            r_BE_hold=s.R_WB.T @ (s.p_WE - p_WB0),  # arm station: end-effector in the vehicle frame
            q_hold=meas.q[7:].copy(),
            ee_path=CK.new_path(np.zeros(3), np.zeros(3), 0.0, 0.0),
            posture_path=CK.new_path(np.zeros(nj), np.zeros(nj), 0.0, 0.0),
            stall_p=np.zeros(3),
            stall_q=np.zeros(nj),
            pilim=self.pilim.state,
            ext=np.zeros(9 + nj),
            veh_ext=np.zeros(9),
            p_WE=np.zeros(3),
            rates=CK.ArmRates(
                v=np.zeros(nj),
                lo=np.zeros(nj),
                hi=np.zeros(nj),
                qdd=np.zeros(nj),
                u_p=np.zeros(3),
                u_f=np.zeros(3),
                Lam=np.zeros((3, 3)),
                M_T=np.zeros((nj, nj)),
            ),
        )
        self.joint_traj = None
        self.q_ik = None
        self.planned = None
        if self.trajectory == "planned":
            # the planner resolves what Algorithm 1 decides: one phase from the start, the vehicle
            # and the arm on their planned references (the tick's ``planned``), the arm's null
            # space on the planned arm configuration
            plan = plan_for(self.model, self.task, meas.q, self.posture, self.gains.pilim.speed_limit)
            self.planned = PlannedReference(plan, meas.t)
            S = self.state
            S.phase[0], S.t_switch[0], S.use_ext[0], S.planned[0] = 1.0, meas.t, 1.0, 1.0
            S.hold[:] = p_WB0

    @property
    def phase(self) -> int:
        """0 while the vehicle moves (Algorithm 1), 1 once the arm has the task."""
        return int(self.state.phase[0])

    def _params(self) -> CK.DecoupledParams:
        if self._D is None:
            p, m, ga = self.pilim, self.model, self.gains.arm
            self._D = CK.DecoupledParams(
                arm=self.arm_params,
                pilim=p.kernel_params(),
                threshold=float(self.L),
                reachable=self.decomposition == "reachable",
                arm_length=float(m.arm_length),
                force_start_radius=float(self.task.force_start_radius),
                force_des=float(self.task.force_des),
                force_ramp=float(ga.force_ramp),
                stall_time=float(ga.stall_time),
                stall_error=float(ga.stall_error),
                stop_decel=float(self.gains.pilim.stop_decel),
                p_BA=self._p_BA,
            )
        return self._D

    def _switch_now(self, meas, t: float) -> None:
        """Algorithm 1's switch, one-way: the vehicle holds (braking to rest along its reference:
        the tick's vehicle reference, uvms.control.kernels.decoupled_tick), the arm gets the task.

        The arm's reference is its own cycloid to the goal, on top of the end-effector being
        carried by the vehicle's reference while it comes to rest: it starts with the
        end-effector's position and velocity at the switch, so the arm is not asked to brake the
        vehicle's motion (a step in e_dot), and it ends at the goal less the braking displacement.
        A new task for the arm: its sliding-mode states restart (z(0) = sigma(0))."""
        S, T = self.state, self.task.arm_trajectory_time
        S.phase[0] = 1.0
        S.t_switch[0] = t
        S.hold[:] = meas.q[:3]
        S.v_stop[:] = self.vehicle_traj(t)[1]
        d_stop = self._stop_displacement()
        E = S.ee_path
        E.p0[:], E.p1[:], E.T[0], E.t0[0] = S.p_WE, self._goal - d_stop, T, t
        self._smc_reset()
        q_target = S.q_hold if self.posture is None else self.posture
        P = S.posture_path
        P.p0[:], P.p1[:], P.T[0], P.t0[0] = meas.q[7:], q_target, T, t
        self.joint_traj = None
        if self.arm_path == "joint":
            self._plan_joint_path(meas, self._goal - d_stop, t)
        S.use_ext[0] = 1.0 if self.joint_traj is not None else 0.0

    def _stop_displacement(self):
        a = self.gains.pilim.stop_decel
        S = self.state
        speed = _norm(S.v_stop)
        return np.zeros(3) if a <= 0.0 or speed == 0.0 else S.v_stop * speed / (2.0 * a)

    # ------------------------------------------------------------------ arm
    def _smc_reset(self) -> None:
        CK.smc_reset(self.smc)

    def _approach_correction(self, Jm, v, lo, hi, excess):
        """Joint rates for the next tick within the arm's limits (uvms.control.kernels.arm_rates
        enforces the first two; this the third where it binds):

        * the drives' speed limit: the rates are scaled as a whole (the end-effector keeps its
          direction) to within speed_ratio of it, so that the drives' governor never acts;
        * the joint limits: a velocity damper, qdot >= -k (q - q_min), qdot <= k (q_max - q), so
          that a joint may come to rest at its limit but never hits the stop;
        * until force control is on (``approach``), the object: away from the goal (farther than
          approach_radius along the object's surface) the end-effector's velocity toward the
          surface is bounded, n . v <= k_a (d - approach_margin), d its distance to the surface:
          the arm touches the object at the goal only. On a reach the arm cannot follow (joints
          at their limits), the end-effector would otherwise slide along the object (ours).
        The last two are enforced together: the normal-velocity ``excess`` is removed by the
        smallest change of the rates, within the joints' bounds, that moves the end-effector as
        little as possible along the surface (which would let it creep around the object) and the
        joints as little as possible: a bounded least-squares problem, the normal row weighted
        above the tangential ones."""
        from scipy.optimize import lsq_linear

        m = self.model
        n = np.asarray(self.task.normal_W, dtype=float)
        Tb = tangent_basis(n)
        A = np.vstack([(n @ Jm)[None, :], 0.1 * (Tb @ Jm), 0.01 * np.eye(m.nj)])
        rhs = np.concatenate([[-excess], np.zeros(2), np.zeros(m.nj)])
        lb, ub = lo - v, hi - v
        res = lsq_linear(A, rhs, bounds=(np.minimum(lb, 0.0), np.maximum(ub, 0.0)), method="bvls")
        return np.clip(v + res.x, lo, hi)

    def _reachable(self, meas) -> bool:
        """``decomposition="reachable"``: inverse kinematics of the arm alone from the vehicle's
        current pose reaches the goal inside the joint limits less 0.15 rad. The tick asks twice a
        second once the goal is within the arm's length + 0.3 m and 95% of it (away from the
        stretched, singular arm)."""
        reached, _, _ = arm_ik(self.view, meas.q, self._goal, margin=0.15)
        return reached

    # ------------------------------------------------------------------ joint-space path
    def _plan_joint_path(self, meas, target, t):
        """``arm_path="joint"`` (ours; the paper's future work, trajectory generation). From the
        stowed posture, the straight Cartesian line to the goal passes through the arm's
        unreachable inner region, and the shoulder pitch touches its lower stop on the way.
        Instead: inverse kinematics of the arm alone for ``target`` (the goal less the vehicle's
        braking displacement, as for the Cartesian cycloid) from the vehicle's pose at the switch,
        within the joint limits less 0.15 rad, and a cycloid in joint space from the measured
        posture to that solution. Both ends are inside the (convex) joint box, so is the whole
        path. If the inverse kinematics fails, the Cartesian cycloid is kept."""
        ok, q_goal, _ = arm_ik(self.view, meas.q, target, margin=0.15)
        if not ok:
            return
        self.q_ik = q_goal
        self.q_vehicle_switch = meas.q[:7].copy()
        self.joint_traj = Cycloid(meas.q[7:].copy(), q_goal, self.task.arm_trajectory_time, t)

    def _joint_ref(self, t):
        """End-effector reference of the joint-space path: the forward kinematics of the joint
        reference q_r with the vehicle held at its pose at the switch, p = FK(q_r),
        v = J q_r', a = J q_r'' + Jdot q_r' (Jdot q_r' by a forward difference along q_r');
        and q_r itself, the null-space posture target. The vehicle reference's displacement since
        the switch is added by the caller, as for the Cartesian cycloid."""
        q_r, qd_r, qdd_r = self.joint_traj(t)
        m = self.model
        q = np.concatenate([self.q_vehicle_switch, q_r])
        h = 1e-4
        q_next = q.copy()
        q_next[7:] += h * qd_r
        J_next = self.view._jac(q_next)[:, 6:]
        J = self.view._jac(q)[:, 6:]  # leaves the kinematics at q
        W = self.view.data.W
        ie = m.ee_body
        p = W.pw[ie] + W.Rw[ie] @ m.p_ee
        v = J @ qd_r
        a = J @ qdd_r + (J_next - J) @ qd_r / h
        return p, v, a, q_r

    # ------------------------------------------------------------------ tick
    def __call__(self, meas) -> np.ndarray:
        """One tick: uvms.control.kernels.decoupled_tick, with what stays in Python done here
        when it asks (Algorithm 1's switch, the reachability test, the joint-space path's
        reference, the approach bound's bounded least-squares correction)."""
        view, S = self.view, self.state
        meas = self.hold(meas, self._log.get("force_active", 0.0) > 0.5)  # in contact since the last tick
        q, v, t = f64(meas.q), f64(meas.v), float(meas.t)
        ts = view.task_state(q, v)
        D, W = self._params(), view.data.W
        wrench = f64(meas.wrench_E)
        tau = np.zeros(self._nv)
        log = self._log_buf
        while True:
            if self.planned is not None:
                ee, q_r, _, _, veh = self.planned.at(t)
                S.ext[:9], S.ext[9:], S.veh_ext[:] = ee, q_r, veh
            elif S.use_ext[0] != 0.0:
                S.ext[:] = np.concatenate(self._joint_ref(t))
                K.kinematics(view.data.P, W, q)  # _joint_ref moved the kinematics off q
            args = (D, S, self.smc, CK.TickMeasurement(t, q, v, wrench), ts, tau, log)
            if self._tick is None:  # the types stay those of the first tick's (uvms.dynamics.fastcall)
                self._tick = bind(CK.decoupled_tick, *args)
            status = self._tick(*args)
            if status == CK.TICK_SWITCH:
                self._switch_now(meas, t)
            elif status == CK.TICK_REACH:
                S.t_reach[0] = t
                reached = self._reachable(meas)
                K.kinematics(view.data.P, W, q)
                if reached:
                    self._switch_now(meas, t)
                    K.kinematics(view.data.P, W, q)
            else:
                break
        if status == CK.TICK_APPROACH:  # the approach bound's correction, then the tick finishes the arm's torques
            R = S.rates
            R.v[:] = self._approach_correction(ts.J[:, 6:], R.v, R.lo, R.hi, S.excess[0])
            S.finish[0] = 1.0
            self._tick(*args)
        self.pilim._last = True  # PILIM.account (thrusters) may take back this tick's integral step
        self._log = dict(zip(LOG_KEYS, log.tolist()))
        if getattr(meas, "q_odom", None) is not None:  # with sensing: whether it holds still in the odometry frame
            self._log["odometry_hold"] = float(self.hold.active)
        return tau

    def log(self) -> dict[str, float]:
        """The scalars of the last tick (references, phase, sliding variables, saturation)."""
        return self._log

    def use_thrusters(self, thrusters, cutoff_hz: float | None = None) -> None:
        """The vehicle's actuators are these thrusters (uvms.control.allocation.ThrusterActuation):
        PILIM bounds its velocity loop below their lag (PILIM.use_thrusters)."""
        self._thrusters = (thrusters, cutoff_hz)
        if getattr(self, "pilim", None) is not None:
            self.pilim.use_thrusters(thrusters, cutoff_hz)
            self._D = None  # PILIM's gains changed

    def account_actuation(self, tau_v_applied) -> None:
        """What the vehicle's actuators really gave (uvms.control.allocation.ThrusterActuation)."""
        self.pilim.account(tau_v_applied)


def _norm(x: np.ndarray) -> float:
    """np.linalg.norm of a vector (the same sqrt(x . x)), without its dispatch (hot path)."""
    return math.sqrt(float(x @ x))


def _yaw(psi: float) -> np.ndarray:
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
