"""Replay a recorded pool run: the arm follows the recording, the vehicle moves freely.

For one run (:func:`replay_run`):

1. The recorded joint angles are fitted with a cubic smoothing spline
   (:func:`scipy.interpolate.make_smoothing_spline`, penalty ``lam`` on the integrated squared
   second derivative): per joint the smoothest of ``lam`` = :data:`JOINT_SMOOTHING`,
   ``JOINT_SMOOTHING / 3``, ... (down to 1e-8 s^3) whose RMS misfit to the recording is at most
   :data:`JOINT_FIT_TARGET_DEG`, half the 0.5 deg allowed
   (:data:`JOINT_FIT_LIMIT_DEG`). Positions, rates and accelerations come from the spline,
   held constant (rates and accelerations zero) outside the record; the jaw is fixed in the model.
2. The vehicle starts from the mocap pose at the run's first sample and its velocity there,
   both from a quadratic fit (in time) of the first :attr:`ReplayConfig.velocity_window`
   seconds of mocap position and attitude. The mocap tracks a body M whose pose in the vehicle frame,
   ``T_BM = (p_BM, rpy_BM)``, is a replay parameter (identified by ``uvms identify``).
3. The vehicle's motion is integrated with RK4 (step ``dt``) under the model's dynamics with
   the thrusters off and the joints prescribed (the compiled
   :func:`uvms.dynamics.simulate_prescribed`); with :attr:`ReplayConfig.tether`, a tether
   (:mod:`uvms.dynamics.tether`) pulls on the vehicle (off by default, and in :data:`RIG`: fitted
   to the 49 runs it did not improve the held-out errors, docs/design/2026-12-25-tether.md).
4. The simulated pose of M is sampled at every mocap time stamp (linear in position, slerp in
   attitude between RK4 steps) and compared with the mocap: RMSE of roll, pitch, yaw (deg,
   ZYX Euler as in the mocap file) and of x, y, z (m), over the samples the reader trusted,
   beside the same errors of a vehicle that never moves (held at its first pose).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

import uvms
from uvms.errors import ConfigError, SimulationError, plain
from uvms.recordings import hinsdale as H
from uvms.recordings.joints import (
    JOINT_FIT_LIMIT_DEG,
    JOINT_FIT_TARGET_DEG,
    JOINT_SMOOTHING,
    JointFit,
    fit_joints,
)

__all__ = [
    "ReplayConfig",
    "TetherConfig",
    "JointFit",
    "fit_joints",
    "initial_state",
    "replay_run",
    "ReplayResult",
    "metrics",
    "JOINT_SMOOTHING",
    "JOINT_FIT_LIMIT_DEG",
    "CHANNELS",
    "mocap_csv_frame",
    "recorded_vehicle_pose",
    "default_model",
    "JOINT_FIT_TARGET_DEG",
    "RIG",
    "run_replay",
    "parallel_map",
    "Pool",
]

CHANNELS = ("roll", "pitch", "yaw", "x", "y", "z")


@dataclass(frozen=True)
class TetherConfig:
    """A tether from a fixed point to the vehicle (:mod:`uvms.dynamics.tether`), as a replay sets it.

    ``anchor``: the fixed end, m, world frame (NED: z down); with ``anchor_relative`` (default) from
    the attachment point's position at the run's first sample, else absolute. ``attach``: the
    attachment point in the vehicle frame (FRD), m. ``length`` m, ``weight`` the wet weight per
    metre (N/m, > 0 sinks), ``diameter`` m and the drag coefficients across and along the cable,
    ``axial_stiffness`` (EA, N) once it is stretched."""

    length: float
    anchor: tuple[float, float, float]
    attach: tuple[float, float, float] = (0.0, 0.0, 0.0)
    anchor_relative: bool = True
    weight: float = 0.0
    diameter: float = 0.0076
    cd_normal: float = 1.2
    cd_tangential: float = 0.01
    axial_stiffness: float = 1.0e5

    def tether(self, p_WE0, water_density: float):
        """The :class:`uvms.dynamics.tether.Tether` of a run whose attachment point starts at ``p_WE0``."""
        from uvms.dynamics.tether import Tether

        a = np.asarray(self.anchor, dtype=float)
        if self.anchor_relative:
            a = a + np.asarray(p_WE0, dtype=float)
        try:
            return Tether(
                anchor_W=(float(a[0]), float(a[1]), float(a[2])),
                r_B=self.attach,
                length=self.length,
                weight=self.weight,
                diameter=self.diameter,
                cd_normal=self.cd_normal,
                cd_tangential=self.cd_tangential,
                axial_stiffness=self.axial_stiffness,
                water_density=float(water_density),
            )
        except ValueError as exc:
            raise ConfigError(f"tether: {exc}") from None

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d, where: str = "tether") -> TetherConfig:
        if not isinstance(d, dict):
            raise ConfigError(f"{where}: expected a mapping, got {plain(d)}")
        fields = cls.__dataclass_fields__
        unknown = set(d) - set(fields)
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}; expected {sorted(fields)}")
        missing = [k for k in ("length", "anchor") if k not in d]
        if missing:
            raise ConfigError(f"{where}: missing key(s) {missing}")
        kw: dict = {}
        for k, v in d.items():
            if k == "anchor_relative":
                if not isinstance(v, bool):
                    raise ConfigError(f"{where}: key 'anchor_relative': expected true or false, got {plain(v)}")
                kw[k] = v
                continue
            vec = k in ("anchor", "attach")
            want = "a list of 3 numbers" if vec else "a number"
            if v is None or isinstance(v, (bool, str)):
                raise ConfigError(f"{where}: key '{k}': expected {want}, got {'nothing' if v is None else plain(v)}")
            try:
                x = tuple(float(e) for e in v) if vec else float(v)
            except (TypeError, ValueError):
                raise ConfigError(f"{where}: key '{k}': expected {want}, got {plain(v)}") from None
            bad = not math.isfinite(x) if isinstance(x, float) else len(x) != 3 or not all(map(math.isfinite, x))
            if bad:
                raise ConfigError(f"{where}: key '{k}': expected {want}, finite, got {plain(v)}")
            kw[k] = x
        if not kw["length"] > 0:
            raise ConfigError(f"{where}: key 'length': expected a positive length in m, got {plain(kw['length'])}")
        for k in ("diameter", "cd_normal", "cd_tangential", "axial_stiffness"):
            if k in kw and kw[k] < 0:
                raise ConfigError(f"{where}: key '{k}': expected a number >= 0, got {plain(kw[k])}")
        return cls(**kw)


@dataclass(frozen=True)
class ReplayConfig:
    """Named replay parameters (not properties of the robot model)."""

    dt: float = 0.02  # s, RK4 step; the joints are sampled every dt/2
    p_BM: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m, mocap body origin in the vehicle frame (FRD)
    rpy_BM: tuple[float, float, float] = (0.0, 0.0, 0.0)  # rad, mocap body orientation in the vehicle frame
    clock_offset: float = 0.0  # s, added to the joint recorder's time stamps (joint time = mocap time - offset)
    joint_smoothing: float = JOINT_SMOOTHING
    velocity_window: float = 0.5  # s of mocap fitted for the initial velocity
    tether: TetherConfig | None = None  # a tether on the vehicle (:class:`TetherConfig`); None: none

    def __post_init__(self):
        if not (math.isfinite(self.dt) and 0.0 < self.dt <= 0.1):
            raise ConfigError(f"dt: expected a step in (0, 0.1] s, got {plain(self.dt)}")
        for k in ("p_BM", "rpy_BM"):
            v = getattr(self, k)
            if len(v) != 3 or not all(math.isfinite(float(x)) for x in v):
                raise ConfigError(f"{k}: expected 3 finite numbers, got {plain(v)}")
        for k in ("clock_offset", "joint_smoothing", "velocity_window"):
            if not math.isfinite(float(getattr(self, k))):
                raise ConfigError(f"{k}: expected a finite number, got {getattr(self, k)!r}")
        if not self.joint_smoothing > 0 or not self.velocity_window > 0:
            raise ConfigError("joint_smoothing and velocity_window: expected positive numbers")

    @property
    def T_BM(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = Rotation.from_euler("xyz", self.rpy_BM).as_matrix()
        T[:3, 3] = self.p_BM
        return T

    def as_dict(self) -> dict:
        d = asdict(self)
        d.pop("tether")
        out = {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}
        if self.tether is not None:  # absent when off: the files of a replay without one are as they were
            out["tether"] = self.tether.as_dict()
        return out

    @classmethod
    def from_dict(cls, d: dict, where: str = "replay") -> ReplayConfig:
        unknown = set(d) - set(cls.__dataclass_fields__)
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}; expected {sorted(cls.__dataclass_fields__)}")
        kw: dict = {}
        for k, v in d.items():
            if k == "tether":
                kw[k] = None if v is None else TetherConfig.from_dict(v, f"{where}: key 'tether'")
                continue
            want = "a list of 3 numbers" if k in ("p_BM", "rpy_BM") else "a number"
            if v is None or isinstance(v, bool) or isinstance(v, str):
                raise ConfigError(f"{where}: key '{k}': expected {want}, got {'nothing' if v is None else plain(v)}")
            try:
                kw[k] = tuple(float(x) for x in v) if k in ("p_BM", "rpy_BM") else float(v)
            except (TypeError, ValueError):
                raise ConfigError(f"{where}: key '{k}': expected {want}, got {plain(v)}") from None
        return cls(**kw)


_FITS: dict = {}


def cached_fit(run: H.Run, joint_names: tuple, lam: float) -> JointFit:
    """:func:`fit_joints`, kept per process (the fit costs more than the simulation)."""
    key = (str(run.prefix), id(run), joint_names, lam)
    f = _FITS.get(key)
    if f is None:
        if len(_FITS) > 256:
            _FITS.clear()
        f = _FITS[key] = fit_joints(run, joint_names, lam)
    return f


# ---------------------------------------------------------------------- initial state
def initial_state(run: H.Run, cfg: ReplayConfig):
    """Vehicle pose (p_WB, quat_WB) and body velocity (v_B, omega_B) at the run's first sample."""
    T_BM = cfg.T_BM
    R_BM, p_BM = T_BM[:3, :3], T_BM[:3, 3]
    t = run.t
    w = run.valid & (t <= t[0] + cfg.velocity_window)
    if w.sum() < 3:
        w = np.zeros(len(t), dtype=bool)
        w[: min(len(t), 5)] = True
    tt = t[w] - t[0]
    # quadratic fits (unbiased rate at t0 under a constant acceleration): position in W,
    # rotation vector of R_WM(t0)^T R_WM(t) (body M axes)
    P = run.p_WM[w]
    A = np.column_stack([np.ones_like(tt), tt, tt**2]) if len(tt) >= 6 else np.column_stack([np.ones_like(tt), tt])
    coef_p = np.linalg.lstsq(A, P, rcond=None)[0]
    R0 = Rotation.from_quat(run.quat_WM[0])
    rv = (R0.inv() * Rotation.from_quat(run.quat_WM[w])).as_rotvec()
    coef_r = np.linalg.lstsq(A, rv, rcond=None)[0]
    R_WM0 = (R0 * Rotation.from_rotvec(coef_r[0])).as_matrix()
    p_WM0 = coef_p[0]
    v_WM = coef_p[1]
    omega_M = coef_r[1]
    R_WB = R_WM0 @ R_BM.T
    p_WB = p_WM0 - R_WB @ p_BM
    omega_B = R_BM @ omega_M
    v_B = R_WB.T @ v_WM - np.cross(omega_B, p_BM)
    return p_WB, Rotation.from_matrix(R_WB).as_quat(), v_B, omega_B


# ---------------------------------------------------------------------- one run
@dataclass
class ReplayResult:
    name: str
    t: np.ndarray  # mocap stamps
    p_WM: np.ndarray  # simulated pose of the mocap body, uvms conventions
    quat_WM: np.ndarray
    joint_fit_rms_deg: np.ndarray
    joint_names: tuple
    t_sim: np.ndarray  # RK4 grid
    q_sim: np.ndarray
    v_sim: np.ndarray
    wall_s: float
    metrics: dict = field(default_factory=dict)


def replay_run(
    run: H.Run, model, cfg: ReplayConfig | None = None, data=None, dynamics=None, at: np.ndarray | None = None
) -> ReplayResult:
    """Replay one run (module docstring). ``dynamics`` defaults to :func:`uvms.dynamics.simulate_prescribed`.

    ``at``: indices of the mocap samples wanted (default all); with ``at`` the result holds the
    simulated pose only there and no metrics (the identification's fast path)."""
    cfg = cfg or ReplayConfig()
    if dynamics is None:
        from uvms.dynamics import simulate_prescribed as dynamics
    data = data or model.create_data()
    t_wall = time.perf_counter()
    fit = cached_fit(run, tuple(model.joint_names), cfg.joint_smoothing)
    t0, t1 = float(run.t[0]), float(run.t[-1])
    n = max(1, int(math.ceil((t1 - t0) / cfg.dt - 1e-9)))
    ts = t0 + 0.5 * cfg.dt * np.arange(2 * n + 1)
    qj, qdj, qddj = fit(ts - cfg.clock_offset)
    p_WB, quat_WB, v_B, omega_B = initial_state(run, cfg)
    q0 = np.concatenate([p_WB, quat_WB, qj[0]])
    v0 = np.concatenate([v_B, omega_B, qdj[0]])
    if cfg.tether is None:
        q, v = dynamics(model, data, q0, v0, cfg.dt, qj, qdj, qddj)
    else:
        R_WB0 = Rotation.from_quat(quat_WB).as_matrix()
        tether = cfg.tether.tether(p_WB + R_WB0 @ np.asarray(cfg.tether.attach), model.water_density)
        q, v = dynamics(model, data, q0, v0, cfg.dt, qj, qdj, qddj, tether=tether)
    t_sim = ts[::2]
    # mocap body pose at the mocap stamps
    tq = run.t if at is None else run.t[at]
    k = np.clip(np.searchsorted(t_sim, tq, side="right") - 1, 0, n - 1)
    s = np.clip((tq - t_sim[k]) / cfg.dt, 0.0, 1.0)
    p_WB_t = q[k, :3] * (1 - s)[:, None] + q[k + 1, :3] * s[:, None]
    rots = Rotation.from_quat(q[:, 3:7])
    R_WB_t = Slerp(t_sim, rots)(np.clip(tq, t_sim[0], t_sim[-1]))
    T_BM = cfg.T_BM
    R_BM = Rotation.from_matrix(T_BM[:3, :3])
    p_WM = p_WB_t + R_WB_t.apply(T_BM[:3, 3])
    quat_WM = (R_WB_t * R_BM).as_quat()
    quat_WM, _ = H.continuous_sign(quat_WM)
    res = ReplayResult(
        run.name,
        tq.copy(),
        p_WM,
        quat_WM,
        fit.rms_deg,
        tuple(model.joint_names),
        t_sim,
        q,
        v,
        time.perf_counter() - t_wall,
    )
    if at is None:
        res.metrics = metrics(run, res)
    return res


# ---------------------------------------------------------------------- metrics
def pose_errors(run: H.Run, p_WM, quat_WM, at=None) -> np.ndarray:
    """(n, 6) errors roll, pitch, yaw (deg, wrapped), x, y, z (m) in the mocap's conventions
    (``at``: the mocap samples the simulated poses are for; default all)."""
    pm, qm = H.to_mocap(run.p_WM if at is None else run.p_WM[at], run.quat_WM if at is None else run.quat_WM[at])
    ps, qs = H.to_mocap(p_WM, quat_WM)
    e = H.euler_zyx_deg(qs) - H.euler_zyx_deg(qm)
    e = (e + 180.0) % 360.0 - 180.0
    return np.column_stack([e, ps - pm])


def metrics(run: H.Run, res: ReplayResult) -> dict:
    """RMSE and max |error| per channel for the replay and for a vehicle that never moves."""
    ok = run.valid
    e = pose_errors(run, res.p_WM, res.quat_WM)[ok]
    still = pose_errors(run, np.repeat(run.p_WM[:1], len(run.t), 0), np.repeat(run.quat_WM[:1], len(run.t), 0))[ok]
    out = {
        "run": run.name,
        "status": "ok",
        "duration_s": run.duration,
        "samples": int(len(run.t)),
        "samples_touched": run.touched,
    }
    for i, c in enumerate(CHANNELS):
        unit = "deg" if i < 3 else "m"
        out[f"rmse_{c}_{unit}"] = float(np.sqrt(np.mean(e[:, i] ** 2)))
        out[f"max_{c}_{unit}"] = float(np.abs(e[:, i]).max())
        out[f"still_rmse_{c}_{unit}"] = float(np.sqrt(np.mean(still[:, i] ** 2)))
    out["joint_fit_rms_deg_max"] = float(res.joint_fit_rms_deg.max())
    out["wall_s"] = res.wall_s
    out["real_time_factor"] = run.duration / max(res.wall_s, 1e-9)
    return out


def mocap_csv_frame(res: ReplayResult):
    """The simulated pose as the mocap file's columns (its world frame and conventions)."""
    from uvms.extras import require

    with require("studies", "uvms replay"):
        import pandas as pd

    p, q = H.to_mocap(res.p_WM, res.quat_WM)
    cols = dict(zip(H.MOCAP_COLUMNS, [res.t, *p.T, *q.T]))
    return pd.DataFrame(cols, columns=list(H.MOCAP_COLUMNS))


def recorded_vehicle_pose(run: H.Run, cfg: ReplayConfig) -> np.ndarray:
    """The recorded vehicle pose at the mocap stamps, (n, 7) ``[p_WB, quaternion of R_WB (x, y, z, w)]``
    in uvms conventions, from the tracked body's pose through ``T_BM``; NaN rows where the reader
    rejected the sample as a tracking fault (what the animation draws as the replay's ghost)."""
    T_BM = cfg.T_BM
    R_WB = Rotation.from_quat(run.quat_WM) * Rotation.from_matrix(T_BM[:3, :3]).inv()
    p_WB = run.p_WM - R_WB.apply(T_BM[:3, 3])
    rec = np.column_stack([p_WB, R_WB.as_quat()])
    rec[~np.asarray(run.valid, dtype=bool)] = np.nan
    return rec


# ---------------------------------------------------------------------- models in workers
def default_model() -> str:
    """The model of the recordings' rig: the built-in model whose file names the Hinsdale data set
    among its ``recordings`` (:func:`uvms.model.model.recording_model`)."""
    from uvms.model.model import recording_model
    from uvms.recordings.hinsdale import DATASET

    return recording_model(DATASET)


_MODELS: dict = {}
_RUNS: dict = {}


def model_from(ref):
    """A model from a reference a worker can receive: a built-in name, a YAML path, or a YAML
    mapping (``dict``, written to a private temporary file). Cached per process."""
    import hashlib
    import json
    import tempfile

    if isinstance(ref, dict):
        key = hashlib.sha256(json.dumps(ref, sort_keys=True, default=str).encode()).hexdigest()
    else:
        key = str(ref)
    m = _MODELS.get(key)
    if m is None:
        if isinstance(ref, dict):
            import yaml

            d = Path(tempfile.mkdtemp(prefix="uvms-model-"))
            path = d / "model.yaml"
            path.write_text(yaml.safe_dump(ref, sort_keys=False))
            m = uvms.load_model(path)
        else:
            m = uvms.load_model(ref)
        if len(_MODELS) > 64:
            _MODELS.clear()
        _MODELS[key] = m
    return m


def cached_run(prefix) -> H.Run:
    key = str(prefix)
    r = _RUNS.get(key)
    if r is None:
        r = _RUNS[key] = H.read_run(prefix)
    return r


# ---------------------------------------------------------------------- parallel map
class Pool:
    """A persistent process pool (or Dask client) whose ``map(fn, tasks)`` yields (index, result)."""

    def __init__(self, workers: int = 1, scheduler: str | None = None):
        from uvms.experiments.pool import check_workers

        self.workers, self.scheduler = check_workers(workers), scheduler
        self.client = None
        self.pool = None
        if scheduler is not None:
            from uvms.extras import require

            with require("dask", "--scheduler"):
                from distributed import Client
            try:
                self.client = Client(scheduler, timeout=10)
            except Exception as exc:  # noqa: BLE001 -- any failure to reach the cluster is one line
                raise ConfigError(f"--scheduler {scheduler}: cannot connect: {str(exc).splitlines()[0]}") from None
            self.pool = self.client.get_executor()
        elif workers > 1:
            from uvms.experiments.pool import process_pool

            self.pool = process_pool(workers)

    def map(self, fn, tasks):
        if self.pool is None:
            for i, t in enumerate(tasks):
                yield i, fn(*t)
            return
        from concurrent.futures import as_completed

        futs = {self.pool.submit(fn, *t): i for i, t in enumerate(tasks)}
        for f in as_completed(futs):
            exc = f.exception()
            yield futs[f], (exc if exc is not None else f.result())

    def close(self, kill: bool = False):
        if self.client is not None:
            self.client.close()
        elif self.pool is not None:
            if kill:
                from uvms.experiments.pool import kill_pool

                kill_pool(self.pool)
            else:
                self.pool.shutdown(wait=True)

    def __enter__(self):
        return self

    def __exit__(self, et, ev, tb):
        self.close(kill=et is not None)
        return False


def parallel_map(
    fn,
    tasks: list,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    desc: str = "replay",
    unit: str = "run",
):
    """Yield ``(index, result)`` of ``fn(*task)`` as they complete, on a :class:`Pool` of
    ``workers`` processes (``workers=1``: in this process) or on a Dask cluster (``scheduler``),
    with a progress bar on stderr. ``fn`` catches its own errors; a task whose worker died
    yields the exception (``BrokenProcessPool``) as its result."""
    import sys

    from tqdm import tqdm

    with tqdm(total=len(tasks), desc=desc, unit=unit, disable=not progress, file=sys.stderr, dynamic_ncols=True) as bar:
        with Pool(min(workers, max(len(tasks), 1)), scheduler) as pool:
            for i, r in pool.map(fn, tasks):
                yield i, r
                bar.update()


# ---------------------------------------------------------------------- many runs
def replay_task(prefix: str, model_spec, cfg: dict, keep_series: bool = True, keep_motion: bool = False) -> dict:
    """One run in a worker: metrics (status ok/error) and, when asked, the series to write
    (``keep_motion``: also the simulated configurations and the recorded vehicle pose, for the
    run's animation folder)."""
    name = H.run_name(prefix)
    try:
        run = cached_run(prefix)
        model = model_from(model_spec)
        rcfg = ReplayConfig.from_dict(cfg)
        res = replay_run(run, model, rcfg)
    except (ConfigError, SimulationError, uvms.ModelError) as exc:
        return {"metrics": {"run": name, "status": "error", "error": str(exc).splitlines()[0]}}
    except Exception as exc:  # noqa: BLE001 -- a failed run says so; the others go on
        return {
            "metrics": {
                "run": name,
                "status": "error",
                "error": f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}",
            }
        }
    out = {"metrics": {**res.metrics, "cleaning": {k: v for k, v in run.cleaning.items() if v}}}
    if keep_series:
        pm, qm = H.to_mocap(run.p_WM, run.quat_WM)
        out["csv"] = mocap_csv_frame(res)
        out["series"] = {
            "t": run.t,
            "valid": run.valid,
            "start_time": run.start_time,
            "measured_rpy_deg": H.euler_zyx_deg(qm),
            "measured_z": pm[:, 2],
            "simulated_rpy_deg": H.euler_zyx_deg(H.to_mocap(res.p_WM, res.quat_WM)[1]),
            "simulated_z": H.to_mocap(res.p_WM, res.quat_WM)[0][:, 2],
        }
    if keep_motion:
        out["motion"] = {
            "t": res.t_sim,
            "q": res.q_sim,
            "joint_names": tuple(model.joint_names),
            "t_rec": run.t,
            "q_rec": recorded_vehicle_pose(run, rcfg),
        }
    return out


def run_replay(
    prefixes,
    model_spec=None,
    cfg: ReplayConfig | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    on_result=None,
) -> list[dict]:
    """Replay every run; ``on_result(index, result)`` is called as each finishes (in this
    process). Returns the results in the order of ``prefixes`` (see :func:`replay_task`).
    ``model_spec``: a model reference (:func:`model_from`; default the rig's, :func:`default_model`)."""
    cfg = cfg or ReplayConfig()
    if model_spec is None:
        model_spec = default_model()
    tasks = [(str(p), model_spec, cfg.as_dict(), True, True) for p in prefixes]
    results: list = [None] * len(tasks)
    for i, r in parallel_map(replay_task, tasks, workers, scheduler, progress):
        if isinstance(r, BaseException):
            r = {
                "metrics": {
                    "run": H.run_name(tasks[i][0]),
                    "status": "error",
                    "error": f"the worker process died ({type(r).__name__})",
                }
            }
        results[i] = r
        if on_result is not None:
            on_result(i, r)
    return results


#: The Hinsdale rig's replay parameters: the mocap body's position in the vehicle frame and the
#: joint recorder's clock offset, identified from the 49 runs by ``uvms identify``
#: (docs/results/validation/identify/replay.yaml, +- 1 sigma: p_BM +-0.006 m, clock +-0.0004 s;
#: the spread over the cross-validation folds is larger, docs/validation.md); the initial
#: velocity from a quadratic fit of the first 1.0 s of mocap.
RIG = ReplayConfig(p_BM=(-0.242570, 0.094408, 0.033207), clock_offset=-0.000333, velocity_window=1.0)
