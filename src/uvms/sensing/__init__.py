"""Real sensing (docs/sensing.md): sensor models of the plant's truth and the navigation that
turns their readings into the controller's estimate. ``Simulator(..., sensing=Sensing(...))``
hands the controllers the estimate instead of the true state; the truth stays in the log."""

from __future__ import annotations

import math
from typing import Any, NamedTuple, cast

import numpy as np

from uvms.rotations import cross3
from uvms.sensing.contact import StickDetector
from uvms.sensing.navigation import NavEstimate, Navigator, NavTuning, VehicleEKF, log_so3, matrix_of_rpy
from uvms.sensing.sensors import SENSOR_NAMES, Reading, SensorSuite, Truth, rpy_of

__all__ = [
    "Sensing",
    "NavRecord",
    "SensorSuite",
    "Navigator",
    "NavTuning",
    "VehicleEKF",
    "Reading",
    "Truth",
    "SENSOR_NAMES",
]


class NavRecord(NamedTuple):
    """The navigation at one control tick ``t``: its estimate (NavEstimate), the covariances
    (NX x NX, the error state of uvms.sensing.navigation) of the map and odometry filters, and the
    filter's own time ``t_filter`` (the tick less the latency horizon) those covariances are at."""

    t: float
    estimate: NavEstimate
    P_map: np.ndarray
    P_odom: np.ndarray
    t_filter: float


class Sensing:
    """Sensors on the plant, navigation for the controller.

    ``Sensing(plant, estimate, seed=0, noise_scale=1.0, latency_s=None, seabed_depth_m=5.0,
    planes=())``: ``plant`` the simulated model (its ``sensors:`` block makes the readings),
    ``estimate`` the controller's model (its ``sensors:`` block tunes the filter); ``planes``
    the objects' surfaces ``(point_W, normal_W)`` the DVL's beams can hit; ``seabed_depth_m`` the
    depth (NED z, m) of a flat seabed; ``faults`` the DVL's random losses and outliers
    (:class:`SensorSuite`); ``contact_normal_W`` the object's normal as the controllers know it
    turns on the contact-aided navigation (``Navigator``; the model file's ``sensors.contact``).
    ``measure`` is called by ``Simulator.sense``; :meth:`navigation`
    sums up how the navigation fared (the summary's ``navigation`` block).
    """

    def __init__(
        self,
        plant,
        estimate,
        seed: int = 0,
        *,
        noise_scale: float = 1.0,
        latency_s: float | None = None,
        seabed_depth_m: float | None = 5.0,
        planes=(),
        tuning: NavTuning = NavTuning(),
        faults: bool = False,
        contact_normal_W=None,
    ):
        for name, m in (("plant", plant), ("estimate", estimate)):
            if getattr(m, "sensors", None) is None:
                raise ValueError(f"{name}: model {m.name!r} has no sensors: block in its model file (docs/sensing.md)")
        self.plant, self.estimate, self.seed = plant, estimate, int(seed)
        self.noise_scale, self.latency_s, self.tuning = float(noise_scale), latency_s, tuning
        self.suite = SensorSuite(
            plant.sensors,
            plant.gravity,
            seed=seed,
            noise_scale=noise_scale,
            latency_s=latency_s,
            seabed_depth_m=seabed_depth_m,
            planes=planes,
            faults=faults,
        )
        self.nav: Navigator | None = None
        if contact_normal_W is not None and getattr(estimate.sensors, "contact", None) is None:
            raise ValueError(
                f"contact_normal_W: model {estimate.name!r} has no sensors.contact block in its model file "
                "(docs/sensing.md)"
            )
        self.contact_normal_W = None if contact_normal_W is None else np.array(contact_normal_W, dtype=float)
        self._prev: Truth | None = None
        self._history: list[Truth] = []
        self._log: dict[str, float] = {}
        self.readings_log: list[Reading] = []  # every reading delivered, in order (MCAP writer, checks)
        self.nav_log: list[NavRecord] = []  # the navigation at every tick of the run (MCAP writer)
        self.dvl_age_log: list[float] = []  # Navigator.dvl_age at every tick of the run

    # ------------------------------------------------------------------ the hook
    def measure(self, t: float, q: np.ndarray, v: np.ndarray, f_W: np.ndarray, R_WE: np.ndarray):
        """The Measurement at tick ``t`` from the true (q, v) and contact force ``f_W``."""
        from uvms.sim.simulator import Measurement

        truth = self._truth(t, q, v, R_WE.T @ f_W)
        if self.nav is None or t < cast(Truth, self._prev).t - 1e-9:  # (the first tick's sets both)
            self._start(truth)
        nav = cast(Navigator, self.nav)
        readings = self.suite.tick(truth)
        self.readings_log.extend(readings)
        e = nav.step(t, readings)
        self.nav_log.append(NavRecord(t, e, nav.ekf.P.copy(), nav.odom.P.copy(), nav.ekf.t))
        age = nav.dvl_age(t)
        self.dvl_age_log.append(age)
        self._prev = truth
        self._history = [h for h in self._history if h.t >= t - nav.horizon - 0.2] + [truth]
        q_hat = np.concatenate([e.p_WB, e.quat_WB, e.q_joint])
        v_hat = np.concatenate([e.v_B, e.omega_B, e.qd_joint])
        q_odom = np.concatenate([e.p_OB, e.quat_OB, e.q_joint])
        v_odom = np.concatenate([e.v_B_odom, e.omega_B, e.qd_joint])
        self._record(truth, q_hat, v_hat, e.f_E, q_odom)
        # the torque about the sensor's origin of the measured force at the tool point (the point
        # contact's lever, Model.p_ee in E's axes): the sensor's reading of it, without its own noise
        r_E = self.estimate.R_ee.T @ np.asarray(self.estimate.p_ee, dtype=float)
        return Measurement(
            t=t,
            q=q_hat,
            v=v_hat,
            wrench_E=np.concatenate([e.f_E, cross3(r_E, e.f_E)]),
            readings=tuple(readings),
            q_odom=q_odom,
            v_odom=v_odom,
            dvl_age_s=age,
        )

    def navigation(self) -> dict:
        """How the navigation fared over the run (docs/sensing.md, "Degraded navigation"):

        * ``dvl_lost_s``: the pings without a reading (out of range, or a random loss) times the
          ping period; ``dvl_longest_gap_s``: the longest time without a DVL velocity taken by the
          filter (the largest ``Measurement.dvl_age_s``);
        * ``dvl_random_losses``, ``dvl_spikes``: pings lost to the random loss process and outlier
          pings injected (0 without ``faults``);
        * ``rejected``: readings the map filter's gate rejected, per aiding sensor; ``rejected_odometry``
          the odometry filter's (no fixes);
        * ``max_position_std_m``: the map estimate's largest position standard deviation (the
          square root of the largest diagonal entry of its position covariance) over the run;
        * ``degraded_at_s`` and ``degraded``: the first tick at which the navigation was beyond
          what the controllers can use (no DVL velocity for longer than the model file's
          ``sensors.navigation.dvl_timeout_s``, or a position std above ``max_position_std_m``),
          and why ("no DVL for 42 s"); None when it never was (or the model file has no
          ``navigation`` block)."""
        suite, nav = self.suite, self.nav
        aiding = ("depth", "ahrs", "dvl", "position")
        out: dict[str, Any] = {
            "dvl_lost_s": suite.dvl_dropouts / suite.rate("dvl") if "dvl" in suite.enabled else 0.0,
            "dvl_longest_gap_s": float(max(self.dvl_age_log, default=0.0)),
            "dvl_random_losses": int(suite.dvl_random_losses),
            "dvl_spikes": len(suite.dvl_spike_stamps),
            "rejected": {k: int(nav.ekf.rejected.get(k, 0)) if nav else 0 for k in aiding},
            "rejected_odometry": {k: int(nav.odom.rejected.get(k, 0)) if nav else 0 for k in aiding[:3]},
            "max_position_std_m": float(
                max((math.sqrt(float(np.max(np.diag(r.P_map)[:3]))) for r in self.nav_log), default=float("nan"))
            ),
            "degraded_at_s": None,
            "degraded": None,
        }
        if self.contact_normal_W is not None:  # the contact aiding (docs/sensing.md)
            out.update(contact_summary(nav))
            out["rejected"]["contact"] = int(nav.ekf.rejected.get("contact", 0)) if nav else 0
            out["rejected_odometry"]["contact"] = int(nav.odom.rejected.get("contact", 0)) if nav else 0
        bounds = getattr(self.estimate.sensors, "navigation", None)
        if bounds is None or not self.nav_log:
            return out
        timeout, std_max = float(bounds.dvl_timeout_s.value), float(bounds.max_position_std_m.value)
        for rec, age in zip(self.nav_log, self.dvl_age_log):
            std = math.sqrt(float(np.max(np.diag(rec.P_map)[:3])))
            if age > timeout or std > std_max:
                out["degraded_at_s"] = float(rec.t)
                break
        why = []
        if out["dvl_longest_gap_s"] > timeout:
            why.append(f"no DVL for {out['dvl_longest_gap_s']:.0f} s")
        if out["max_position_std_m"] > std_max:
            why.append(f"position std {out['max_position_std_m']:.2f} m > {std_max:g} m")
        out["degraded"] = ", ".join(why) or None
        return out

    def log(self) -> dict[str, float]:
        """Columns of this tick for the run's log: the estimate, its error and NEES."""
        return dict(self._log)

    # ------------------------------------------------------------------ pieces
    def _truth(self, t, q, v, f_E) -> Truth:
        quat = q[3:7] / np.linalg.norm(q[3:7])
        R = Truth(t, q[:3], quat, v[:3], v[3:6], q[7:], f_E, np.zeros(3)).R_WB()
        a_W = np.zeros(3)
        if self._prev is not None and t > self._prev.t:
            a_W = (R @ v[:3] - self._prev.R_WB() @ self._prev.v_B) / (t - self._prev.t)
        return Truth(t, q[:3].copy(), quat, v[:3].copy(), v[3:6].copy(), q[7:].copy(), f_E, a_W, v[6:].copy())

    def _start(self, truth: Truth) -> None:
        """A new run: the suite restarts and the filter starts from a draw of its prior around the
        start (a surveyed launch point, NavTuning.initial_position_sigma_m; the AHRS's sigma; the
        IMU's turn-on biases; at rest to 1 cm/s)."""
        spec, s = self.estimate.sensors, self.noise_scale
        self.suite.reset()
        self._prev, self._history, self.nav_log, self.dvl_age_log = None, [], [], []
        sig = (
            np.concatenate(
                [
                    np.full(3, self.tuning.initial_position_sigma_m),
                    np.full(3, 0.01),
                    [float(spec.ahrs.roll_pitch_noise_rad.value)] * 2 + [float(spec.ahrs.heading_noise_rad.value)],
                    np.full(3, float(spec.imu.gyro_bias_initial.value)),
                    np.full(3, float(spec.imu.accel_bias_initial.value)),
                    [0.0],  # the heading drift starts at 0
                ]
            )
            * s
        )
        sig = np.maximum(sig, 1e-6)  # noise x0 (and the drift's start): a tiny prior, still positive definite
        rng = np.random.default_rng(np.random.SeedSequence(self.seed).spawn(len(SENSOR_NAMES) + 1)[-1])
        e = rng.standard_normal(9) * sig[:9] if s > 0 else np.zeros(9)
        R = truth.R_WB()
        x0 = (truth.p_WB + e[0:3], R @ truth.v_B + e[3:6], matrix_of_rpy(e[6:9]) @ R, truth.q_joint)
        self.nav = Navigator(
            self.estimate,
            x0,
            np.diag(sig**2),
            noise_scale=s,
            latency_s=self.latency_s,
            tuning=self.tuning,
            contact_normal_W=self.contact_normal_W,
        )

    def truth_at(self, t: float) -> Truth | None:
        """The truth at ``t`` from the ticks kept (None before the first)."""
        from uvms.sensing.sensors import interpolate

        hist = self._history
        if not hist or t < hist[0].t - 1e-9:
            return None
        for a, b in zip(hist, hist[1:]):
            if a.t <= t <= b.t:
                return interpolate(a, b, t)
        return hist[-1]

    def _record(self, truth: Truth, q_hat, v_hat, f_E, q_odom) -> None:
        rpy = rpy_of(truth.R_WB())
        rpy_hat = rpy_of(Truth(0, q_hat[:3], q_hat[3:7], v_hat[:3], v_hat[3:6], q_hat[7:], f_E, f_E).R_WB())
        cols = {}
        for k, name in enumerate("xyz"):
            cols[f"nav_{name}"] = float(q_hat[k])
            cols[f"nav_err_{name}"] = float(q_hat[k] - truth.p_WB[k])
        for k, name in enumerate(("roll", "pitch", "yaw")):
            cols[f"nav_{name}"] = float(rpy_hat[k])
            cols[f"nav_err_{name}"] = float(math.remainder(rpy_hat[k] - rpy[k], 2 * math.pi))
        for k, name in enumerate(("u", "v", "w", "p", "q", "r")):
            cols[f"nav_{name}"] = float(v_hat[k])
            cols[f"nav_err_{name}"] = float(v_hat[k] - (truth.v_B if k < 3 else truth.omega_B)[k % 3])
        for k, name in enumerate("xyz"):  # the odometry's position (its own frame: the world's at the start)
            cols[f"odom_{name}"] = float(q_odom[k])
        cols["nav_f_E_x"], cols["nav_f_E_y"], cols["nav_f_E_z"] = (float(x) for x in f_E)
        cols["nav_nees"] = self.nees()
        if self.contact_normal_W is not None:  # the contact aiding's state at this tick (its detector)
            nav = cast(Navigator, self.nav)  # (measure's, which records)
            cols["nav_contact"] = float(cast(StickDetector, nav.detector).stuck)
            c = nav.odom.c
            cols["nav_contact_held"] = float(c is not None)
        self._log = cols

    def nees(self) -> float:
        """Normalised estimation error squared of the filter's (delayed) state, position,
        velocity and attitude (9 dof), against the truth at the filter's time. NaN with no noise
        (``noise_scale`` 0): the covariance is then only the floor that keeps it invertible, and
        the ratio of an error to it measures nothing."""
        if self.noise_scale == 0:
            return float("nan")
        ekf = cast(Navigator, self.nav).ekf  # (after the first measure)
        tr = self.truth_at(ekf.t)
        if tr is None:
            return float("nan")
        R = tr.R_WB()
        e = np.concatenate([ekf.p - tr.p_WB, ekf.v - R @ tr.v_B, log_so3(ekf.R @ R.T)])
        return float(e @ np.linalg.solve(ekf.P[:9, :9], e))


def contact_summary(nav) -> dict:
    """The contact aiding over a run: ``contact_aided_s`` the seconds the map filter held a contact
    point, ``contact_entries`` the stick intervals the detector entered, ``contact_releases`` why
    each ended (``lift-off``, ``tangential force``, ``tangential speed``, ``gate``; one still open
    at the end of the run is not counted)."""
    if nav is None or nav.detector is None:
        return {"contact_aided_s": 0.0, "contact_entries": 0, "contact_releases": {}}
    whys: dict[str, int] = {}
    for w in nav.detector.release_log:
        whys[w] = whys.get(w, 0) + 1
    return {
        "contact_aided_s": float(nav.ekf.contact_seconds()),
        "contact_entries": len(nav.detector.intervals),
        "contact_releases": whys,
    }


def nav_metrics(result) -> dict:
    """The estimate's error RMS over a run (the log's nav_err_* columns) and its mean NEES
    (9 dof: position, velocity, attitude of the filter's delayed state), for the summary; the
    NEES is NaN (``null`` in summary.json) for a run without sensor noise (:meth:`Sensing.nees`)."""
    ex = result.extra
    if "nav_err_x" not in ex:
        return {}

    def rms(keys):
        e = np.column_stack([np.asarray(ex["nav_err_" + k], dtype=float) for k in keys])
        return float(np.sqrt(np.nanmean(np.sum(e**2, axis=1))))

    nees = np.asarray(ex["nav_nees"], dtype=float)
    return {
        "nav_position_rms_m": rms("xyz"),
        "nav_attitude_rms_deg": math.degrees(rms(("roll", "pitch", "yaw"))),
        "nav_velocity_rms_mps": rms("uvw"),
        "nav_rate_rms_deg_s": math.degrees(rms("pqr")),
        "nav_nees_mean": float(np.nanmean(nees)) if np.isfinite(nees).any() else float("nan"),
    }
