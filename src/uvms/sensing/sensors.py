"""Sensor models of a UVMS: IMU, AHRS, pressure depth, DVL, acoustic position, joint encoders and
the wrist force sensor (docs/sensing.md).

Each sensor samples the true state at its own times ``k / rate_hz`` (exact), and its reading
arrives ``latency_s`` later. The truth is known at the control ticks (``Simulator.sense``); a
sample between two ticks sees the state interpolated linearly between them (the attitude by
normalised linear interpolation of the quaternion), the specific force the mean acceleration
of the period. Every sensor draws its noise from its own generator, spawned from one seed, so a
rerun is bit-identical and switching one sensor's noise off leaves the others' draws unchanged.

``noise_scale`` multiplies every noise figure (white noise, bias, bias random walk, heading
drift, encoder resolution): 0 gives exact readings, still sampled at their rates and late by
their latencies. ``latency_s``, when given, replaces every sensor's latency.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import numpy as np

from uvms.rotations import cross3, unit_vector

#: the atmosphere's pressure at the sea surface, Pa (ISO 2533 standard atmosphere)
P_ATM = 101325.0


def absolute_pressure(z_W: float, surface_z: float, rho: float, g: float) -> float:
    """The absolute pressure (Pa) a pressure sensor at world NED height ``z_W`` reads under the
    surface at ``surface_z``: the atmosphere's plus the water column's, P_ATM + rho g (z - surface_z)
    (hydrostatic; the waves' dynamic pressure is not added). The depth channel reports the same
    measurement as a NED z, the form the navigation fuses."""
    return P_ATM + rho * g * (z_W - surface_z)


SENSOR_NAMES = ("imu", "ahrs", "depth", "dvl", "position", "encoders", "wrench")
FAULT_KEYS = ("dropout_rate_per_s", "dropout_mean_s", "spike_rate_per_s", "spike_mps")  # the DVL's, docs/sensing.md
_EPS = 1e-9  # s: a sample or an arrival within this of a tick belongs to that tick


@dataclass(frozen=True)
class Reading:
    """One sensor reading: ``value`` sampled at ``stamp`` (s), available from ``arrival`` (s).

    ``value`` by sensor (SI): imu [omega_B (3), f_B (3)] (angular rate, specific force, body
    FRD); ahrs [roll, pitch, yaw]; depth [z] (NED, m); dvl v_D (3), the velocity of the DVL's mount
    in body axes, with ``covariance`` (3x3) from its valid beams; position p_WB (3, NED);
    encoders the joint angles (nj), with ``velocity`` the drives' joint velocities (nj) where the
    model file gives the encoders a velocity channel (None otherwise); wrench the force on the
    end-effector in its frame E (3).
    """

    sensor: str
    stamp: float
    arrival: float
    value: np.ndarray
    covariance: np.ndarray | None = None
    velocity: np.ndarray | None = None

    def __lt__(self, other: Reading) -> bool:  # heap order: arrival, then stamp
        return (self.arrival, self.stamp) < (other.arrival, other.stamp)


@dataclass(frozen=True)
class Truth:
    """The true state at one instant, what the sensors sample."""

    t: float
    p_WB: np.ndarray
    quat_WB: np.ndarray  # x, y, z, w
    v_B: np.ndarray  # linear velocity, body
    omega_B: np.ndarray
    q_joint: np.ndarray
    f_E: np.ndarray  # contact force on the end-effector, frame E
    a_W: np.ndarray  # linear acceleration of the vehicle origin, world (mean over the period)
    qd_joint: np.ndarray | None = None  # joint velocities (None: not known; the encoders' velocity channel needs them)

    def R_WB(self) -> np.ndarray:
        """The attitude's rotation matrix (computed once per state; do not modify it)."""
        R = self.__dict__.get("_R")
        if R is None:
            R = _matrix(self.quat_WB)
            object.__setattr__(self, "_R", R)
        return R


def _matrix(quat) -> np.ndarray:
    x, y, z, w = quat
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rpy_of(R: np.ndarray) -> np.ndarray:
    """Fossen's roll, pitch, yaw of R_WB = Rz Ry Rx."""
    return np.array(
        [math.atan2(R[2, 1], R[2, 2]), -math.asin(max(-1.0, min(1.0, R[2, 0]))), math.atan2(R[1, 0], R[0, 0])]
    )


def interpolate(a: Truth, b: Truth, s: float) -> Truth:
    """The truth at time ``s`` between ticks ``a`` and ``b`` (linear; quaternion nlerp)."""
    if b.t <= a.t:
        return b
    w = (s - a.t) / (b.t - a.t)
    qa, qb = a.quat_WB, b.quat_WB
    if float(qa @ qb) < 0.0:
        qb = -qb
    u = 1 - w
    quat = u * qa + w * qb
    qd = None if a.qd_joint is None or b.qd_joint is None else u * a.qd_joint + w * b.qd_joint
    return Truth(
        s,
        u * a.p_WB + w * b.p_WB,
        quat / math.sqrt(float(quat @ quat)),
        u * a.v_B + w * b.v_B,
        u * a.omega_B + w * b.omega_B,
        u * a.q_joint + w * b.q_joint,
        u * a.f_E + w * b.f_E,
        b.a_W,
        qd,
    )


def quantised(x: np.ndarray, resolution: float) -> np.ndarray:
    """``x`` rounded to a multiple of ``resolution`` (unchanged for a resolution of 0)."""
    return np.round(x / resolution) * resolution if resolution > 0 else np.array(x, dtype=float)


def beam_directions(beam_angle: float) -> np.ndarray:
    """The four Janus beams (rows, body FRD, pointing down): azimuths 45, 135, 225, 315 deg about
    the body z axis, tilted ``beam_angle`` from it."""
    az = np.radians([45.0, 135.0, 225.0, 315.0])
    s, c = math.sin(beam_angle), math.cos(beam_angle)
    return np.column_stack([s * np.cos(az), s * np.sin(az), np.full(4, c)])


def ray_range(p_W: np.ndarray, d_W: np.ndarray, point_W: np.ndarray, normal_W: np.ndarray) -> float:
    """Distance along the ray p + r d (r > 0) to the plane through ``point_W`` facing away from
    ``normal_W``; inf when the ray points away from it."""
    dn = float(d_W @ normal_W)
    if dn <= 1e-12:
        return math.inf
    r = float((point_W - p_W) @ normal_W) / dn
    return r if r >= 0.0 else math.inf


def random_walk(rng: np.random.Generator, start: np.ndarray, step_sigma: float, n: int) -> np.ndarray:
    """``n`` successive values (n, dim) of a Gaussian random walk from ``start``: b_k = b_{k-1} + step_sigma w_k."""
    steps = rng.standard_normal((n, start.size)) * step_sigma
    return start + np.cumsum(steps, axis=0)


class LossProcess:
    """A seeded random bottom-lock loss: an alternating renewal process in sensor time. In lock,
    the time to the next loss is exponential with rate ``rate_per_s`` (losses per second of
    lock); a loss lasts an exponential time of mean ``mean_s``. :meth:`lost` is asked at
    non-decreasing times (the pings' stamps); ``intervals`` holds the losses begun so far, each
    (start, end) in s."""

    def __init__(self, rate_per_s: float, mean_s: float, rng: np.random.Generator, t0: float = 0.0):
        self.rate, self.mean, self.rng = float(rate_per_s), float(mean_s), rng
        self.loss_end = -math.inf
        self.next_loss = t0 + rng.exponential(1.0 / self.rate) if self.rate > 0 else math.inf
        self.intervals: list[tuple[float, float]] = []

    def lost(self, t: float) -> bool:
        """Whether the lock is lost at time ``t``."""
        while t >= self.next_loss:
            self.loss_end = self.next_loss + (self.rng.exponential(self.mean) if self.mean > 0 else 0.0)
            self.intervals.append((self.next_loss, self.loss_end))
            self.next_loss = self.loss_end + self.rng.exponential(1.0 / self.rate)
        return t < self.loss_end


@dataclass
class _Channel:
    """One sensor's clock: the next sample index, rate and latency."""

    name: str
    rate: float
    latency: float
    rng: np.random.Generator
    n: int = 0
    state: dict = field(default_factory=dict)

    def stamps_until(self, t: float) -> list[float]:
        out = []
        while self.n / self.rate <= t + _EPS:
            out.append(self.n / self.rate)
            self.n += 1
        return out


#: the largest ``noise_scale``: a thousand times the data sheets' noise is beyond any sensor, and
#: its squares (the filters' covariances) stay far from overflow
MAX_NOISE_SCALE = 1000.0


class SensorSuite:
    """The sensors of a model file's ``sensors:`` block, sampling the truth (docs/sensing.md).

    ``SensorSuite(spec, gravity, seed=0, noise_scale=1.0, latency_s=None, seabed_depth_m=None,
    planes=(), faults=False)``: ``spec`` a :class:`uvms.model.schema.Sensors`; ``gravity`` (m/s^2) the plant's;
    ``seabed_depth_m`` the NED depth of a flat seabed (None: none within range); ``planes`` the
    objects' surfaces ``(point_W, normal_W)`` the DVL's beams can hit; ``enabled`` the sensors
    sampled (each keeps its own noise stream whichever others are on); ``faults`` turns on the
    DVL's random bottom-lock losses and outlier pings (the model file's ``dvl.dropout_rate_per_s``,
    ``dropout_mean_s``, ``spike_rate_per_s``, ``spike_mps``; their own random stream, so the
    noise draws stay those of a run without them). Call :meth:`tick` at every
    control tick with the truth; it returns the readings that have arrived by then.
    """

    def __init__(
        self,
        spec,
        gravity: float,
        seed: int = 0,
        *,
        noise_scale: float = 1.0,
        latency_s: float | None = None,
        seabed_depth_m: float | None = None,
        planes=(),
        enabled: tuple[str, ...] = SENSOR_NAMES,
        faults: bool = False,
    ):
        unknown = [n for n in enabled if n not in SENSOR_NAMES]
        if unknown:
            raise ValueError(f"enabled: unknown sensor(s) {unknown}; the sensors are {', '.join(SENSOR_NAMES)}")
        self.enabled = tuple(enabled)
        if not (math.isfinite(noise_scale) and 0 <= noise_scale <= MAX_NOISE_SCALE):
            raise ValueError(
                f"noise_scale: expected a value from 0 to {MAX_NOISE_SCALE:g} (times the model file's "
                f"noise figures), got {noise_scale!r}"
            )
        if latency_s is not None and not (math.isfinite(latency_s) and latency_s >= 0):
            raise ValueError(f"latency_s: expected a finite latency >= 0 in s, got {latency_s!r}")
        self.spec, self.gravity, self.seed = spec, float(gravity), int(seed)
        self.noise_scale, self.latency_override = float(noise_scale), latency_s
        self.seabed_depth_m = seabed_depth_m
        self.faults = bool(faults)
        if self.faults:
            missing = [k for k in FAULT_KEYS if getattr(spec.dvl, k, None) is None]
            if missing:
                raise ValueError(f"faults: the model file's sensors.dvl lacks {', '.join(missing)} (docs/sensing.md)")
        self.planes = tuple((np.asarray(p, float), unit_vector(n, "planes normal")) for p, n in planes)
        self.reset()

    # ------------------------------------------------------------------ configuration
    def latency(self, name: str) -> float:
        """The latency of sensor ``name``, s: the model file's, or the override given to the suite."""
        return (
            float(getattr(self.spec, name).latency_s.value)
            if self.latency_override is None
            else float(self.latency_override)
        )

    def rate(self, name: str) -> float:
        """The output rate of sensor ``name``, Hz (the model file's)."""
        return float(getattr(self.spec, name).rate_hz.value)

    def value(self, name: str, key: str) -> float:
        """A noise figure of sensor ``name``, scaled by ``noise_scale``."""
        return self.noise_scale * float(getattr(getattr(self.spec, name), key).value)

    def reset(self) -> None:
        """Start every enabled sensor's channel again from the suite's seed (each sensor its own
        random stream)."""
        rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(self.seed).spawn(len(SENSOR_NAMES))]
        self.channels = {
            n: _Channel(n, self.rate(n), self.latency(n), r) for n, r in zip(SENSOR_NAMES, rngs) if n in self.enabled
        }  # each sensor keeps its own stream whichever are on
        self._prev: Truth | None = None
        self._pending: list[Reading] = []
        self.dvl_dropouts = 0  # pings without a reading (geometry or a random loss)
        self.dvl_beams_lost = 0
        self.dvl_random_losses = 0  # pings lost to the random loss process
        self.dvl_spike_stamps: list[float] = []  # the stamps of the outlier pings
        self._loss = None
        if self.faults and "dvl" in self.enabled:
            # the faults' own stream: after the sensors' (0-6) and the navigation prior's (7)
            rng = np.random.default_rng(np.random.SeedSequence(self.seed).spawn(len(SENSOR_NAMES) + 2)[-1])
            d = self.spec.dvl
            self._loss = LossProcess(float(d.dropout_rate_per_s.value), float(d.dropout_mean_s.value), rng)
            self._spike_p = float(d.spike_rate_per_s.value) / self.rate("dvl")
            self._spike_mps = float(d.spike_mps.value)
        ch = self.channels
        if "imu" in ch:
            ch["imu"].state["b_g"] = ch["imu"].rng.standard_normal(3) * self.value("imu", "gyro_bias_initial")
            ch["imu"].state["b_a"] = ch["imu"].rng.standard_normal(3) * self.value("imu", "accel_bias_initial")
        if "ahrs" in ch:
            sign = 1.0 if ch["ahrs"].rng.random() < 0.5 else -1.0
            ch["ahrs"].state["drift"] = sign * self.value("ahrs", "heading_drift_rad_per_s")
        if "wrench" in ch:
            ch["wrench"].state["bias"] = ch["wrench"].rng.standard_normal(3) * self.value("wrench", "force_bias_n")
            ch["wrench"].state["y"] = None

    # ------------------------------------------------------------------ sampling
    def tick(self, truth: Truth) -> list[Reading]:
        """Sample every sensor at its times up to ``truth.t`` and return the readings that have
        arrived by ``truth.t``, in order of arrival."""
        if self._prev is not None and truth.t < self._prev.t - _EPS:
            self.reset()  # a new run from an earlier time
        prev = self._prev if self._prev is not None else truth
        seen: dict[float, Truth] = {}  # the sensors share sample times: each state interpolated once
        for name, ch in self.channels.items():
            stamps = ch.stamps_until(truth.t)
            if stamps:
                states = []
                for s in stamps:
                    if s not in seen:
                        seen[s] = interpolate(prev, truth, s)
                    states.append(seen[s])
                for r in getattr(self, "_" + name)(ch, states):
                    heapq.heappush(self._pending, r)
        self._prev = truth
        out = []
        while self._pending and self._pending[0].arrival <= truth.t + _EPS:
            out.append(heapq.heappop(self._pending))
        return out

    def _reading(self, ch: _Channel, s: Truth, value, covariance=None) -> Reading:
        return Reading(ch.name, s.t, s.t + ch.latency, np.asarray(value, dtype=float), covariance)

    def _imu(self, ch: _Channel, states: list[Truth]) -> list[Reading]:
        n, dt = len(states), 1.0 / ch.rate
        sg = self.value("imu", "gyro_noise_density") * math.sqrt(ch.rate)
        sa = self.value("imu", "accel_noise_density") * math.sqrt(ch.rate)
        b_g = random_walk(ch.rng, ch.state["b_g"], self.value("imu", "gyro_bias_random_walk") * math.sqrt(dt), n)
        b_a = random_walk(ch.rng, ch.state["b_a"], self.value("imu", "accel_bias_random_walk") * math.sqrt(dt), n)
        ch.state["b_g"], ch.state["b_a"] = b_g[-1], b_a[-1]
        w = ch.rng.standard_normal((n, 6))
        g_W = np.array([0.0, 0.0, self.gravity])
        out = []
        for k, s in enumerate(states):
            f_B = s.R_WB().T @ (s.a_W - g_W)
            val = np.concatenate([s.omega_B + b_g[k] + sg * w[k, :3], f_B + b_a[k] + sa * w[k, 3:]])
            out.append(self._reading(ch, s, val))
        return out

    def _ahrs(self, ch: _Channel, states: list[Truth]) -> list[Reading]:
        srp, sh = self.value("ahrs", "roll_pitch_noise_rad"), self.value("ahrs", "heading_noise_rad")
        out = []
        for s in states:
            rpy = rpy_of(s.R_WB())
            w = ch.rng.standard_normal(3)
            rpy = rpy + np.array([srp * w[0], srp * w[1], ch.state["drift"] * s.t + sh * w[2]])
            rpy[2] = math.remainder(rpy[2], 2.0 * math.pi)
            out.append(self._reading(ch, s, rpy))
        return out

    def _depth(self, ch: _Channel, states: list[Truth]) -> list[Reading]:
        sd = self.value("depth", "noise_m")
        return [self._reading(ch, s, [s.p_WB[2] + sd * ch.rng.standard_normal()]) for s in states]

    def _position(self, ch: _Channel, states: list[Truth]) -> list[Reading]:
        sp = self.value("position", "sigma_m")
        return [self._reading(ch, s, s.p_WB + sp * ch.rng.standard_normal(3)) for s in states]

    def _encoders(self, ch: _Channel, states: list[Truth]) -> list[Reading]:
        res = self.value("encoders", "resolution_rad")
        spec = self.spec.encoders
        out = []
        for s in states:
            r = self._reading(ch, s, quantised(s.q_joint, res))
            if spec.velocity_noise_rad_s is not None:  # the drives' velocities, in the same packet
                if s.qd_joint is None:
                    raise ValueError("truth: the encoders' velocity channel needs the joint velocities (qd_joint)")
                w = ch.rng.standard_normal(s.qd_joint.size)
                qd = s.qd_joint + self.value("encoders", "velocity_noise_rad_s") * w
                vres = self.value("encoders", "velocity_resolution_rad_s") if spec.velocity_resolution_rad_s else 0.0
                r = Reading(r.sensor, r.stamp, r.arrival, r.value, None, quantised(qd, vres))
            out.append(r)
        return out

    def _wrench(self, ch: _Channel, states: list[Truth]) -> list[Reading]:
        sf = self.value("wrench", "force_noise_n")
        a = math.exp(-2.0 * math.pi * float(self.spec.wrench.cutoff_hz.value) / ch.rate)
        out = []
        for s in states:
            x = s.f_E + ch.state["bias"] + sf * ch.rng.standard_normal(3)
            y = ch.state["y"]
            y = x if y is None else a * y + (1.0 - a) * x  # the sensor's own first-order low-pass
            ch.state["y"] = y
            out.append(self._reading(ch, s, y))
        return out

    def _dvl(self, ch: _Channel, states: list[Truth]) -> list[Reading]:
        spec = self.spec.dvl
        r_B = np.asarray(spec.xyz.value, dtype=float)
        beams = beam_directions(float(spec.beam_angle_rad.value))
        lo, hi = float(spec.min_range_m.value), float(spec.max_range_m.value)
        floor, frac = self.value("dvl", "noise_floor_mps"), self.value("dvl", "noise_fraction")
        out = []
        for s in states:
            w = ch.rng.standard_normal(4)  # drawn for every beam, valid or not: the draws stay aligned
            R = s.R_WB()
            v_D = s.v_B + cross3(s.omega_B, r_B)
            p_D = s.p_WB + R @ r_B
            valid = np.array([lo <= self.beam_range(p_D, R @ b) <= hi for b in beams])
            self.dvl_beams_lost += int((~valid).sum())
            lost, spike = False, None
            if self._loss is not None:  # drawn at every ping, whatever the geometry: the draws stay aligned
                lost = self._loss.lost(s.t)
                u, d = self._loss.rng.random(), self._loss.rng.standard_normal(3)
                if u < self._spike_p:
                    spike = self._spike_mps * d / max(float(np.linalg.norm(d)), 1e-12)
            if valid.sum() < 3 or lost:
                self.dvl_dropouts += 1
                self.dvl_random_losses += int(lost and valid.sum() >= 3)
                continue
            sigma = floor + frac * float(np.linalg.norm(v_D))
            B = beams[valid]
            y = B @ v_D + sigma * w[valid]
            v_hat, *_ = np.linalg.lstsq(B, y, rcond=None)
            if spike is not None:  # an outlier: the reading is off by the spike, its covariance unchanged
                v_hat = v_hat + spike
                self.dvl_spike_stamps.append(s.t)
            cov = sigma**2 * np.linalg.inv(B.T @ B)
            out.append(self._reading(ch, s, v_hat, cov))
        return out

    def beam_range(self, p_W: np.ndarray, d_W: np.ndarray) -> float:
        """Range along one beam to the nearest surface: the seabed or an object's plane."""
        r = math.inf
        if self.seabed_depth_m is not None:
            r = ray_range(p_W, d_W, np.array([0.0, 0.0, self.seabed_depth_m]), np.array([0.0, 0.0, 1.0]))
        for point, normal in self.planes:
            r = min(r, ray_range(p_W, d_W, point, normal))
        return r
