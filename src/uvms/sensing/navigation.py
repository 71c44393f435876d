"""Navigation: the controller's estimate of q and v from the sensor readings (docs/sensing.md).

* Vehicle: an error-state extended Kalman filter (Sola 2017, "Quaternion kinematics for the
  error-state Kalman filter", Sec. 7, global attitude error). Nominal state p_W, v_W, R_WB, gyro
  and accelerometer biases, the AHRS's heading drift; error state [dp, dv, dtheta, db_g, db_a,
  b_h] (16). The drift is a bias whose variance grows as (d t)^2, d the model file's drift rate. The nominal state
  is propagated on the IMU, the covariance with :func:`uvms.sensing.filters.kalman_predict`; every
  aiding reading (DVL, depth, attitude, acoustic position) is an update
  (:func:`uvms.sensing.filters.kalman_update`, Joseph form) on the error state, which is then
  injected and reset.
* Odometry (REP 105): a second filter of the same kind takes every reading but the absolute
  position fixes (IMU, DVL, depth, attitude): its position is continuous and drifts slowly, the
  frame the controllers hold still in once in contact (``Measurement.q_odom``).
* Outlier gating: a reading whose normalised innovation squared (NIS, y^T S^-1 y) exceeds the
  chi-square quantile of the model file's ``sensors.navigation.gate_probability`` for its degrees
  of freedom is rejected (not taken, counted per sensor in ``VehicleEKF.rejected``).
* Latency: a delayed state. The filter runs ``horizon`` seconds behind the newest tick (the
  largest latency of the aiding sensors), where every reading has arrived, and takes them in
  the order of their time stamps; the estimate handed to the controller is that state
  propagated to the tick on the buffered IMU readings.
* Joints: where the arm's drives report their joint velocities (the encoders' velocity
  channel), those velocities and the latest angles extrapolated to the tick on them; otherwise the encoders' angles through a critically damped g-h filter
  (:class:`uvms.sensing.filters.GHFilter`), its estimate extrapolated to the tick.
* Wrist force: a first-order low-pass of the readings, its bias (tare) the mean of the readings
  over the first ``tare_s`` of the run, before the approach touches anything.
* Contact aiding (``Navigator(..., contact_normal_W=...)``): while the end-effector sticks to a
  fixed object, both filters carry the contact point c_W as three more error states and take
  every encoder reading as the tool point's position in the vehicle frame, R_WB^T (c_W - p_W),
  gated as every other reading (:mod:`uvms.sensing.contact`).
"""

from __future__ import annotations

import math
from bisect import insort
from dataclasses import dataclass
from typing import Any, NamedTuple, cast

import numpy as np

from uvms.rotations import cross3, matrix_from_quat
from uvms.sensing.contact import ArmKinematics, ContactFigures, StickDetector
from uvms.sensing.filters import GHFilter, critical_damping, kalman_predict, kalman_update
from uvms.sensing.kernels import ImuHistory, NominalStart, exp_so3, nominal_path, nominal_step, quat_of_matrix
from uvms.sensing.sensors import Reading, rpy_of

NX = 16  # error state: dp (3), dv (3), dtheta (3), db_g (3), db_a (3), the AHRS's heading drift b_h (1)


def skew(a) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def log_so3(R) -> np.ndarray:
    """Rotation vector of ``R`` (angle below pi)."""
    c = max(-1.0, min(1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)))
    th = math.acos(c)
    w = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return w if th < 1e-9 else w * (th / math.sin(th))


def matrix_of_rpy(rpy) -> np.ndarray:
    """R_WB = Rz(yaw) Ry(pitch) Rx(roll) (Fossen)."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(rpy[0]),
        math.sin(rpy[0]),
        math.cos(rpy[1]),
        math.sin(rpy[1]),
        math.cos(rpy[2]),
        math.sin(rpy[2]),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def rpy_to_world_rates(rpy) -> np.ndarray:
    """E with dtheta_W = E d(roll, pitch, yaw) for R_WB = Rz Ry Rx: columns Rz Ry e_x, Rz e_y, e_z."""
    _, th, ps = rpy
    cz, sz, cy, sy = math.cos(ps), math.sin(ps), math.cos(th), math.sin(th)
    return np.array([[cz * cy, -sz, 0.0], [sz * cy, cz, 0.0], [-sy, 0.0, 1.0]])


@dataclass(frozen=True)
class NavTuning:
    """The filter's own choices (docs/sensing.md)."""

    model_accel_noise: float = 0.001  # m/s^2/sqrt(Hz): process noise beyond the IMU's own (about as much again),
    # for the truth between two control ticks being interpolated (a piecewise-linear velocity the IMU sees as
    # piecewise-constant force). 0.005 with the IMU at 20 Hz; at 50 Hz that left the filter conservative (mean
    # NEES 5.2 of 9, 51% of the ticks inside the 95% bounds); 0.001: 6.6, 71% (tests/test_sensing_navigation.py)
    encoder_theta: float = 0.5  # g-h filter: critically damped, theta 0.5 (g = 0.75, h = 0.25) at the encoders'
    # 20 Hz: a velocity bandwidth of ~2 Hz, below the 5 Hz Nyquist of the 10 Hz controller
    joint_rates: bool = True  # take the drives' joint velocities where the encoders report them (the g-h
    # filter differentiates 20 Hz angles: its ~2 Hz lag limit-cycles the decoupled arm's force loop against
    # Ke = 1e5 N/m, docs/results/sensing/sensing.md); False: differentiate the angles even so
    force_cutoff_hz: float = 5.0  # low-pass of the wrist force: the 10 Hz controller's Nyquist frequency
    tare_s: float = 1.0  # the first second of the run, out of contact: its mean force is the bias
    initial_position_sigma_m: float = 0.02  # the run starts at a surveyed launch point (a dock, a frame on the rig):
    # starting from one acoustic fix instead (0.25 m) jolts both strategies' references as the estimate converges


class VehicleEKF:
    """Error-state EKF of the vehicle's pose, velocity and IMU biases (module docstring).

    ``VehicleEKF(spec, gravity, x0, P0, lever_arm_B)``: ``spec`` the model's sensors block (its IMU
    figures set the process noise), ``x0 = (p_W, v_W, R_WB)`` the initial nominal state with its
    covariance ``P0`` (NX x NX), ``lever_arm_B`` the DVL mount in the vehicle frame;
    ``gate_probability`` the outlier gate (module docstring; 1: every reading is taken).
    """

    def __init__(
        self,
        spec,
        gravity: float,
        x0,
        P0: np.ndarray,
        lever_arm_B,
        noise_scale: float = 1.0,
        tuning: NavTuning = NavTuning(),
        gate_probability: float = 1.0,
    ):
        self.p, self.v, self.R = (np.array(x, dtype=float) for x in x0)
        self.b_g, self.b_a, self.b_h = np.zeros(3), np.zeros(3), 0.0
        self.P = np.array(P0, dtype=float)
        self.g_W = np.array([0.0, 0.0, gravity])
        self.r_D = np.asarray(lever_arm_B, dtype=float)
        imu = spec.imu
        s = noise_scale
        self.n_g = s * float(imu.gyro_noise_density.value)
        self.n_a = math.hypot(s * float(imu.accel_noise_density.value), tuning.model_accel_noise)
        self.w_g = s * float(imu.gyro_bias_random_walk.value)
        self.w_a = s * float(imu.accel_bias_random_walk.value)
        self.heading_drift = s * float(spec.ahrs.heading_drift_rad_per_s.value)
        self.t = 0.0
        self.imu: np.ndarray | None = None  # the last IMU reading taken, and its stamp
        self.imu_t = 0.0
        self.nis: list[tuple[str, float, int]] = []  # (sensor, normalised innovation squared, dof), every reading
        if not (0.0 < gate_probability <= 1.0):
            raise ValueError(f"gate_probability: expected a probability in (0, 1], got {gate_probability!r}")
        # no gate without noise (noise_scale 0): the covariance is then only the floor that keeps it
        # invertible, and a reading's innovation against it measures the model's error, not an outlier
        self.gate_probability = float(gate_probability) if noise_scale > 0 else 1.0
        self._gate: dict[int, float] = {}  # dof -> the chi-square quantile
        self.rejected: dict[str, int] = {}  # readings rejected by the gate, per sensor
        self.accepted_t: dict[str, float] = {}  # the stamp of the last reading taken, per sensor
        self.rejected_log: list[tuple[str, float]] = []  # (sensor, stamp) of every reading rejected
        # the propagation's constant parts: F's identity, Q's rates per second (the drift's term is set per step)
        self._F, self._Q, self._I3, self._zero6 = np.eye(NX), np.zeros((NX, NX)), np.eye(3), np.zeros(6)
        self._q_rate = np.concatenate(
            [
                np.zeros(3),
                np.full(3, self.n_a**2),
                np.full(3, self.n_g**2),
                np.full(3, self.w_g**2),
                np.full(3, self.w_a**2),
            ]
        )
        self._diag = np.arange(15)
        # the contact point (contact aiding): c_W, the error states NX..NX+2 while it is held
        self.c: np.ndarray | None = None
        self.q_c = 0.0  # its random walk's variance per second, m^2/s
        self.contact_s, self.contact_t0 = 0.0, 0.0  # seconds held over the run, the current hold's start

    # ------------------------------------------------------------------ propagation
    def _input(self, t0: float, t1: float, held: np.ndarray, held_t: float, nxt: Reading | None) -> np.ndarray:
        """The IMU reading at the middle of [t0, t1], interpolated between the held reading and the
        next one (the midpoint rule; holding the last reading would lag the attitude by half a sample)."""
        if nxt is None or nxt.stamp <= held_t:
            return held
        a = (0.5 * (t0 + t1) - held_t) / (nxt.stamp - held_t)
        return held + a * (nxt.value - held)

    def propagate(self, t: float, nxt: Reading | None = None) -> None:
        """Nominal state and covariance to time ``t``, on the IMU readings around the interval
        (the held one and ``nxt``, the next one)."""
        dt = t - self.t
        if dt <= 0.0 or self.imu is None:
            self.t = max(self.t, t)
            return
        u = self._input(self.t, t, self.imu, self.imu_t, nxt)
        R, f = self.R, u[3:] - self.b_a
        F = self._F  # the identity but for the blocks set here (the same blocks every time)
        F[0:3, 3:6] = self._I3 * dt
        F[3:6, 6:9] = -skew(R @ f) * dt
        F[3:6, 12:15] = -R * dt
        F[6:9, 9:12] = -R * dt
        Q = self._Q
        Q[self._diag, self._diag] = self._q_rate * dt
        Q[15, 15] = 2.0 * self.heading_drift**2 * (self.t + 0.5 * dt) * dt  # var(d t) = d^2 t^2 grows 2 d^2 t dt
        if self.c is None:
            self.P = kalman_predict(self.P, F, Q)
        else:  # the contact point stays where it is, up to its random walk
            Fa, Qa = np.eye(NX + 3), np.zeros((NX + 3, NX + 3))
            Fa[:NX, :NX], Qa[:NX, :NX] = F, Q
            Qa[NX:, NX:] = np.eye(3) * (self.q_c * dt)
            self.P = kalman_predict(self.P, Fa, Qa)
        self.p, self.v, self.R = nominal_step(self.p, self.v, self.R, u, self.b_g, self.b_a, self.g_W, dt)
        self.t = t

    def take_imu(self, r: Reading) -> None:
        """Keep the IMU reading ``r`` as the newest (the next propagation starts from it)."""
        self.imu, self.imu_t = r.value, r.stamp

    def predicted(self, imus: list[Reading], t: float):
        """(p_W, v_W, R_WB) propagated from the filter's time to ``t`` on ``imus`` (nominal only)."""
        has = self.imu is not None
        held = self.imu if self.imu is not None else self._zero6  # (has)
        stamps = np.array([r.stamp for r in imus], dtype=float)
        values = np.array([r.value for r in imus], dtype=float).reshape(-1, 6)
        return nominal_path(
            NominalStart(self.p, self.v, self.R, self.b_g, self.b_a, self.g_W, self.t),
            ImuHistory(held, self.imu_t, has, stamps, values),
            float(t),
        )

    # ------------------------------------------------------------------ updates
    def gate(self, dof: int) -> float:
        """The NIS beyond which a reading of ``dof`` degrees of freedom is rejected: the chi-square
        quantile of ``gate_probability`` (inf for 1: no gate)."""
        g = self._gate.get(dof)
        if g is None:
            from scipy.stats import chi2

            g = math.inf if self.gate_probability >= 1.0 else float(chi2.ppf(self.gate_probability, dof))
            self._gate[dof] = g
        return g

    def _correct(self, name: str, z, H, Rz) -> bool:
        y = np.asarray(z, dtype=float)  # the residual: the error state's prediction is 0
        if H.shape[1] < self.P.shape[0]:  # the contact point's states: the reading does not see them
            H = np.hstack([H, np.zeros((H.shape[0], self.P.shape[0] - H.shape[1]))])
        S = H @ self.P @ H.T + Rz
        nis = float(y @ np.linalg.solve(S, y))
        self.nis.append((name, nis, len(y)))
        if nis > self.gate(len(y)):  # an outlier: counted, not taken
            self.rejected[name] = self.rejected.get(name, 0) + 1
            self.rejected_log.append((name, self.t))
            return False
        self.accepted_t[name] = self.t
        dx, self.P = kalman_update(self.P, y, H, Rz)
        self.p = self.p + dx[0:3]
        self.v = self.v + dx[3:6]
        self.R = exp_so3(dx[6:9]) @ self.R
        self.b_g = self.b_g + dx[9:12]
        self.b_a = self.b_a + dx[12:15]
        self.b_h = self.b_h + dx[15]
        if self.c is not None:
            self.c = self.c + dx[NX : NX + 3]
        self.P = 0.5 * (self.P + self.P.T)
        return True

    # ------------------------------------------------------------------ the contact point
    def contact_enter(self, r_B, Rr: np.ndarray, q_c: float) -> None:
        """Start holding a contact point at ``c_W = p_W + R_WB r_B`` (``r_B`` the tool point in the
        vehicle frame, of covariance ``Rr``), its covariance and cross-covariance from the state's;
        ``q_c`` its random walk's variance per second (m^2/s)."""
        r_W = self.R @ np.asarray(r_B, dtype=float)
        J = np.zeros((3, NX))  # dc = dp - [R r]x dtheta (+ R dr)
        J[:, 0:3] = np.eye(3)
        J[:, 6:9] = -skew(r_W)
        Pxc = self.P @ J.T
        P = np.zeros((NX + 3, NX + 3))
        P[:NX, :NX], P[:NX, NX:], P[NX:, :NX] = self.P, Pxc, Pxc.T
        P[NX:, NX:] = J @ Pxc + self.R @ Rr @ self.R.T
        self.P, self.c, self.q_c, self.contact_t0 = 0.5 * (P + P.T), self.p + r_W, float(q_c), self.t

    def contact_update(self, r_B, Rr: np.ndarray) -> bool:
        """The tool point measured at ``r_B`` in the vehicle frame (covariance ``Rr``) against the
        held contact point: ``r_B = R_WB^T (c_W - p_W)``. Whether it was taken (the gate)."""
        pred, H = self.contact_model()
        return self._correct("contact", np.asarray(r_B, dtype=float) - pred, H, Rr)

    def contact_model(self) -> tuple[np.ndarray, np.ndarray]:
        """The contact measurement's prediction ``R_WB^T (c_W - p_W)`` and its Jacobian (3 x NX+3)
        in the error state (global attitude error: R = exp(dtheta) R)."""
        if self.c is None:
            raise ValueError("contact_model: no contact point is held (contact_enter first)")
        d = self.c - self.p
        H = np.zeros((3, NX + 3))
        H[:, 0:3] = -self.R.T
        H[:, 6:9] = self.R.T @ skew(d)  # R^T (I - [dtheta]x) d
        H[:, NX:] = self.R.T
        return self.R.T @ d, H

    def contact_release(self, slip_speed: float = 0.0, slip_s: float = 0.0) -> None:
        """Stop holding the contact point: its states are marginalised out, and the position's and
        velocity's variances grow by what a slip the detector had not yet seen could have done
        (``slip_speed`` m/s for ``slip_s`` s): otherwise the filter, sure of a velocity a slipping
        contact has held wrong, rejects the DVL's readings after it."""
        if self.c is not None:
            self.P, self.c = np.array(self.P[:NX, :NX]), None
            self.P[0:3, 0:3] += np.eye(3) * (slip_speed * slip_s) ** 2
            self.P[3:6, 3:6] += np.eye(3) * slip_speed**2
            self.contact_s += self.t - self.contact_t0

    def contact_seconds(self) -> float:
        """Seconds of the run (filter time) with a contact point held."""
        return self.contact_s + (self.t - self.contact_t0 if self.c is not None else 0.0)

    def update(self, r: Reading, sigma) -> bool:
        """One aiding reading; ``sigma`` its 1-sigma noise figure(s) from the model file. Whether
        it was taken (False: rejected by the gate)."""
        H = np.zeros((3, NX))
        if r.sensor == "depth":
            H1 = np.zeros((1, NX))
            H1[0, 2] = 1.0
            return self._correct("depth", r.value - self.p[2:3], H1, np.array([[sigma**2]]))
        elif r.sensor == "position":
            H[:, 0:3] = np.eye(3)
            return self._correct("position", r.value - self.p, H, np.eye(3) * sigma**2)
        elif r.sensor == "ahrs":
            rpy = np.array(r.value, dtype=float)
            rpy[2] -= self.b_h  # the heading without its estimated drift
            z = log_so3(matrix_of_rpy(rpy) @ self.R.T)  # world-frame attitude error
            E = rpy_to_world_rates(r.value)
            H[:, 6:9] = np.eye(3)
            H[:, 15] = E[:, 2]  # the drift turns the heading about the world z axis
            return self._correct("ahrs", z, H, E @ np.diag(np.square(sigma)) @ E.T)
        elif r.sensor == "dvl":
            w = self.imu[:3] - self.b_g if self.imu is not None else np.zeros(3)
            pred = self.R.T @ self.v + cross3(w, self.r_D)
            H[:, 3:6] = self.R.T
            H[:, 6:9] = self.R.T @ skew(self.v)
            H[:, 9:12] = skew(self.r_D)
            return self._correct(
                "dvl", r.value - pred, H, cast(np.ndarray, r.covariance) + np.eye(3) * 1e-12
            )  # noise x0: still positive
        else:
            raise ValueError(f"reading: no update for sensor {r.sensor!r}")

    def state_vector(self) -> np.ndarray:
        """The nominal state as one vector: p_W (3), v_W (3), roll-pitch-yaw (3), gyro bias (3),
        accelerometer bias (3)."""
        return np.concatenate([self.p, self.v, rpy_of(self.R), self.b_g, self.b_a])


class NavEstimate(NamedTuple):
    """The navigation's estimate at a control tick: the map estimate (every reading, the absolute
    position fixes too) of the vehicle, its angular rate (bias-corrected gyro), the joints, the
    tared wrist force, and the odometry estimate of the vehicle (no absolute fixes; REP 105)."""

    p_WB: np.ndarray
    quat_WB: np.ndarray  # x, y, z, w
    v_B: np.ndarray
    omega_B: np.ndarray
    q_joint: np.ndarray
    qd_joint: np.ndarray
    f_E: np.ndarray
    p_OB: np.ndarray  # odometry: the vehicle in the odom frame (the world frame at the start)
    quat_OB: np.ndarray
    v_B_odom: np.ndarray


class Navigator:
    """Readings in, the controller's (q, v, wrench_E) out (module docstring).

    ``Navigator(model, x0, P0, noise_scale=1.0, latency_s=None)``: ``model`` the controller's
    estimated model (its sensors block and gravity), ``x0 = (p_W, v_W, R_WB, q_joint)`` and ``P0``
    the initial estimate and covariance (NX x NX) of the vehicle; ``contact_normal_W`` the
    object's normal as the controllers know it (the push's direction) turns on the contact
    aiding with the model file's ``sensors.contact`` figures (None: off).
    """

    def __init__(
        self,
        model,
        x0,
        P0,
        noise_scale: float = 1.0,
        latency_s: float | None = None,
        tuning: NavTuning = NavTuning(),
        *,
        contact_normal_W=None,
    ):
        spec = model.sensors
        self.spec, self.tuning, self.nj = spec, tuning, model.nj
        nav = getattr(spec, "navigation", None)
        gate = 1.0 if nav is None else float(nav.gate_probability.value)
        self.ekf = VehicleEKF(spec, model.gravity, x0[:3], P0, spec.dvl.xyz.value, noise_scale, tuning, gate)
        # the odometry (REP 105): the same filter on every reading but the absolute position fixes;
        # continuous, its position drifting slowly
        self.odom = VehicleEKF(spec, model.gravity, x0[:3], P0, spec.dvl.xyz.value, noise_scale, tuning, gate)
        self.t0: float | None = None  # the first tick (the run's start)
        lat = lambda n: float(getattr(spec, n).latency_s.value) if latency_s is None else float(latency_s)  # noqa: E731
        self.horizon = max(lat(n) for n in ("imu", "ahrs", "depth", "dvl", "position"))
        s = noise_scale
        self.sigma: dict[str, Any] = {
            "depth": s * float(spec.depth.noise_m.value),
            "position": s * float(spec.position.sigma_m.value),
            "ahrs": s
            * np.array([float(spec.ahrs.roll_pitch_noise_rad.value)] * 2 + [float(spec.ahrs.heading_noise_rad.value)]),
        }
        # a zero noise figure (noise x0): the filter still needs a positive R; 1e-6 of the unit
        for k, v in self.sigma.items():
            self.sigma[k] = np.maximum(v, 1e-6)
        self.buffer: list[Reading] = []  # arrived, not yet taken by the filter (sorted by stamp)
        self.imu_ahead: list[Reading] = []  # IMU readings the filter has taken ... kept for the prediction
        self.joint_rates = tuning.joint_rates and spec.encoders.velocity_noise_rad_s is not None  # drives report them
        g, h = critical_damping(tuning.encoder_theta)
        self.enc = GHFilter(
            x=np.array(x0[3], dtype=float), dx=np.zeros(self.nj), dt=1.0 / float(spec.encoders.rate_hz.value), g=g, h=h
        )
        self.enc_t = 0.0
        self.f_raw, self.f_E = None, np.zeros(3)
        self.f_t: float | None = None
        self.tare_sum, self.tare_n = np.zeros(3), 0
        self.tare: np.ndarray | None = None
        self.detector: StickDetector | None = None
        if contact_normal_W is not None:
            if getattr(spec, "contact", None) is None:
                raise ValueError(
                    f"contact_normal_W: model {model.name!r} has no sensors.contact block (docs/sensing.md)"
                )
            fig = ContactFigures.of(spec.contact)
            self.detector, self.arm, self.contact_fig = StickDetector(contact_normal_W, fig), ArmKinematics(model), fig
            self.sigma_joint = max(s * float(spec.encoders.resolution_rad.value) / math.sqrt(12.0), 1e-9)
            self.sigma_kin = max(s * fig.kinematic_sigma_m, 1e-6)
            self.last_dvl: np.ndarray | None = None  # the newest DVL reading arrived (the detector's slip test)

    def step(self, t: float, readings: list[Reading]) -> NavEstimate:
        """Take the readings arrived by tick ``t``; return the estimate at ``t`` (NavEstimate)."""
        if self.t0 is None:
            self.t0 = t
        for r in readings:
            if r.sensor == "encoders":
                self._encoder(r)
                if self.detector is not None:  # also a contact measurement, at the filter's delayed time
                    insort(self.buffer, r, key=lambda x: (x.stamp, x.sensor != "imu"))
            elif r.sensor == "wrench":
                self._force(r)
            else:
                insort(self.buffer, r, key=lambda x: (x.stamp, x.sensor != "imu"))
                if r.sensor == "dvl" and self.detector is not None:
                    self.last_dvl = np.array(r.value, dtype=float)
        ekf, odom = self.ekf, self.odom
        t_filter = t - self.horizon
        while self.buffer and self.buffer[0].stamp <= t_filter + 1e-9:
            r = self.buffer.pop(0)
            nxt = r if r.sensor == "imu" else next((b for b in self.buffer if b.sensor == "imu"), None)
            for f in (ekf, odom):
                f.propagate(r.stamp, nxt)
            if r.sensor == "imu":
                ekf.take_imu(r)
                odom.take_imu(r)
            elif r.sensor == "position":  # the absolute fixes: the map estimate only
                ekf.update(r, self.sigma["position"])
            elif r.sensor == "encoders":
                self._contact(r)
            else:
                sigma = None if r.sensor == "dvl" else self.sigma[r.sensor]
                ekf.update(r, sigma)
                odom.update(r, sigma)
        imus = [r for r in self.buffer if r.sensor == "imu"]
        out = []
        for f in (ekf, odom):
            f.propagate(max(f.t, t_filter))
            p, v_W, R = f.predicted(imus, t)
            out += [p, quat_of_matrix(R), R.T @ v_W]
        held = imus[-1].value if imus else ekf.imu
        omega = held[:3] - ekf.b_g if held is not None else np.zeros(3)
        qj = self.enc.x + self.enc.dx * (t - self.enc_t)
        p_W, quat_W, v_B, p_O, quat_O, v_B_odom = out
        e = NavEstimate(
            p_W, quat_W, v_B, omega, qj, np.array(self.enc.dx, dtype=float), self.force_E(), p_O, quat_O, v_B_odom
        )
        if self.detector is not None:
            self._detect(t, e)
        return e

    def _detect(self, t: float, e: NavEstimate) -> None:
        """The stick detector at tick ``t``: the wrist force in world axes and the end-effector's
        velocity, both from the estimate (the odometry's velocity: the one the controllers hold on)."""
        p_BE, J_BE, R_BE = self.arm.pose(e.q_joint)
        R_WB = matrix_from_quat(e.quat_OB)
        arm = cross3(e.omega_B, p_BE) + J_BE @ e.qd_joint
        v_WE = R_WB @ (e.v_B_odom + arm)
        # unaided: the vehicle's velocity from the newest DVL reading (its mount's, less the lever arm)
        dvl = self.last_dvl
        v_B = e.v_B_odom if dvl is None else dvl - cross3(e.omega_B, self.ekf.r_D)
        cast(StickDetector, self.detector).update(t, R_WB @ (R_BE @ e.f_E), v_WE, R_WB @ (v_B + arm))  # (step's check)

    def _contact(self, r: Reading) -> None:
        """An encoder reading as a contact measurement of both filters (or the hold's start or end)."""
        det = cast(StickDetector, self.detector)  # (with contact aiding alone)
        active = det.active_at(r.stamp)
        if not active and self.ekf.c is None and self.odom.c is None:
            return
        p_BE, J_BE, _ = self.arm.pose(r.value)
        Rr = self.arm.covariance(J_BE, self.sigma_joint, self.sigma_kin)
        taken = True
        for f in (self.ekf, self.odom):
            if not active:  # the slip's bound: the detector's speed over its dwell and the filter's lag
                f.contact_release(self.contact_fig.max_speed_mps, self.contact_fig.dwell_s + self.horizon)
            elif f.c is None:
                f.contact_enter(p_BE, Rr, self.contact_fig.point_random_walk_m_sqrt_s**2)
            else:
                taken = f.contact_update(p_BE, Rr) and taken
        if active:
            det.gated(taken)

    def dvl_age(self, t: float) -> float:
        """Seconds at tick ``t`` since the stamp of the last DVL velocity the map filter took (since
        the run's start when none was taken yet)."""
        last = self.ekf.accepted_t.get("dvl")
        return float(t - (self.t0 if last is None else last)) if self.t0 is not None else 0.0

    def _encoder(self, r: Reading) -> None:
        if self.joint_rates and r.velocity is not None:  # the drives' own velocities: nothing to differentiate
            self.enc.x, self.enc.dx, self.enc_t = np.array(r.value, dtype=float), np.array(r.velocity), r.stamp
            return
        self.enc.dt = max(r.stamp - self.enc_t, 1e-9) if self.enc_t > 0.0 else self.enc.dt
        self.enc.update(r.value)
        self.enc_t = r.stamp

    def _force(self, r: Reading) -> None:
        if self.tare is None:
            if r.stamp <= self.tuning.tare_s + 1e-9:
                self.tare_sum += r.value
                self.tare_n += 1
                return
            self.tare = self.tare_sum / max(self.tare_n, 1)
        x = r.value - self.tare
        if self.f_t is None:
            self.f_E = x
        else:
            a = math.exp(-2.0 * math.pi * self.tuning.force_cutoff_hz * (r.stamp - self.f_t))
            self.f_E = a * self.f_E + (1.0 - a) * x
        self.f_t = r.stamp

    def force_E(self) -> np.ndarray:
        """The tared, filtered wrist force (zero until the tare is taken)."""
        return np.array(self.f_E, dtype=float)
