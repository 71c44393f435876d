"""Reader of the Hinsdale 2023 pool recordings (BlueROV2 Heavy + Reach Alpha 5).

A run ``PREFIX`` is three CSV files and, for the arm trajectories, a metadata file::

    PREFIX_mocap.csv         time_secs, x_pose, y_pose, z_pose, x_ori, y_ori, z_ori, w_ori [, roll, pitch, yaw ...]
    PREFIX_imu.csv           time_secs, x_ori..w_ori, x_angvel..z_angvel, x_linacc..z_linacc
    PREFIX_joint_states.csv  time_secs, axis_a_pos..axis_e_pos, axis_a_vel..axis_e_vel
    metadata_CODE.yml        start_time (s, the files' clock): traj005-1 -> metadata_005-1.yml,
                             traj_alt_001-0 -> metadata__alt_001-0.yml; baselines have none

Conventions are converted ONCE, here (docs/validation.md):

* The motion-capture world M is z-up (the vehicle's ``z_pose`` grows as it rises) and the
  tracked body, the IMU and the source's URDF are ROS/REP-103 FLU (x forward, y left, z up;
  the accelerometer reads +g on z at rest). Both are turned into uvms conventions by the
  rotation ``C = diag(1, -1, -1)`` (pi about x): world W = NED-like (x along the pool's mocap
  x, z down), body FRD. Positions ``p_W = C p_M``, attitudes ``R_WB = C R_MB C``, i.e. the
  quaternion (x, y, z, w) becomes (x, -y, -z, w); body vectors ``omega_B = C omega``.
  ZYX Euler angles: roll is unchanged, pitch and yaw change sign. :func:`to_mocap` undoes it.
* Joint angles are the arm's raw readings, keyed by the URDF joint they drive
  (:data:`JOINT_COLUMNS`); the source's offsets (base yaw ``axis_e - 3.07``, wrist
  ``axis_b - 2.879``) are built into the rig model's URDF joint origins (the built-in model whose file names
  :data:`DATASET` in its ``recordings``, :func:`uvms.model.model.recording_model`), so the
  model's joint angle equals the reading. The jaw (``axis_a``) is fixed in the model.

Faults are cleaned and counted (:attr:`Run.cleaning`): rows with a zero or non-finite
quaternion or position are dropped; non-increasing time stamps are dropped; quaternion signs
are made continuous (the double cover, not counted as a fault); mocap tracking flips and jumps
(a pose change between consecutive samples that no vehicle can make: more than
``JUMP_DEG + MAX_RATE_DEG_S * dt`` of rotation or ``JUMP_M + MAX_SPEED_M_S * dt`` of
translation) split the record into segments, the longest segment is trusted and every other
segment is kept only when it connects to the trusted ones within the same bound; rejected
samples are marked invalid (excluded from every metric) and filled by interpolation between
trusted neighbours (a segment lasting ``PERSIST_S`` or more after a step below ``BIG_JUMP_DEG``
is a persistent, slightly biased track and kept). Sensors that start late or stop early are held at their first/last
sample (counted). A missing file, a missing column or too little data is a
:class:`~uvms.errors.ConfigError` whose one-line message names the file.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from uvms.errors import ConfigError
from uvms.extras import require
from uvms.files import read_text, read_yaml

with require("studies", "uvms.recordings.hinsdale"):
    import pandas as pd

__all__ = [
    "Run",
    "read_run",
    "run_name",
    "to_mocap",
    "from_mocap",
    "JOINT_COLUMNS",
    "MOCAP_COLUMNS",
    "IMU_COLUMNS",
    "JOINT_FILE_COLUMNS",
    "C_FLU_FRD",
    "MIN_DURATION_S",
    "MIN_SAMPLES",
    "euler_zyx_deg",
    "find_runs",
]

#: the name of these recordings, as a model file's ``recordings`` key names them
DATASET = "hinsdale-2023"

#: the URDF joint driven by each recorded axis (raw reading, rad); axis_a (jaw) is fixed
JOINT_COLUMNS = (
    ("r5m_joint5", "axis_e_pos"),  # base yaw
    ("r5m_joint4", "axis_d_pos"),  # shoulder
    ("r5m_joint3", "axis_c_pos"),  # elbow
    ("r5m_joint2", "axis_b_pos"),  # wrist roll
)
MOCAP_COLUMNS = ("time_secs", "x_pose", "y_pose", "z_pose", "x_ori", "y_ori", "z_ori", "w_ori")
IMU_COLUMNS = (
    "time_secs",
    "x_ori",
    "y_ori",
    "z_ori",
    "w_ori",
    "x_angvel",
    "y_angvel",
    "z_angvel",
    "x_linacc",
    "y_linacc",
    "z_linacc",
)
JOINT_FILE_COLUMNS = ("time_secs",) + tuple(c for _, c in JOINT_COLUMNS) + ("axis_a_pos",)

#: FLU <-> FRD and z-up <-> z-down: a rotation of pi about x (its own inverse)
C_FLU_FRD = np.diag([1.0, -1.0, -1.0])

# tracking-jump detector: a real vehicle of this rig turns at most ~14 deg/s and moves at most
# ~0.2 m/s in the clean runs; 30 deg/s and 0.5 m/s leave a margin. The mocap alternates between
# marker solutions 2-3.5 deg / 1 cm apart (noise, kept); a larger step splits the record.
JUMP_DEG = 4.0
MAX_RATE_DEG_S = 30.0
JUMP_M = 0.03
MAX_SPEED_M_S = 0.5
# a segment lasting PERSIST_S or longer after a step of less than BIG_JUMP_DEG / BIG_JUMP_M is
# a persistent (slightly biased) track and kept; shorter excursions and wrong locks are faults
PERSIST_S = 1.0
BIG_JUMP_DEG = 20.0
BIG_JUMP_M = 0.10

MIN_DURATION_S = 2.0  # a run shorter than this (after cleaning) is too little data
MIN_SAMPLES = 50
GAP_S = 0.1  # a mocap interval longer than this is reported as a gap


@dataclass(frozen=True)
class Run:
    """One pool recording in uvms conventions (world W z-down, body FRD, SI).

    Mocap arrays have one row per time stamp of the mocap file that carried a usable pose
    (``t``); ``valid`` is False where the pose was a tracking fault, filled by interpolation.
    """

    name: str
    prefix: Path
    t: np.ndarray  # (n,) s, mocap time stamps (file clock)
    p_WM: np.ndarray  # (n, 3) position of the tracked body M in W, m
    quat_WM: np.ndarray  # (n, 4) attitude of M in W, quaternion (x, y, z, w), sign-continuous
    valid: np.ndarray  # (n,) bool, False for rejected tracking faults
    t_joint: np.ndarray  # (nj_samples,) s
    joints: dict  # URDF joint name -> (nj_samples,) rad, raw reading
    jaw: np.ndarray  # (nj_samples,) axis_a, rad (held fixed by the model)
    t_imu: np.ndarray  # (ni,) s
    quat_WI: np.ndarray  # (ni, 4) IMU attitude, its own heading reference, z-down, FRD
    omega_I: np.ndarray  # (ni, 3) IMU angular velocity, FRD, rad/s
    acc_I: np.ndarray  # (ni, 3) IMU specific force + gravity as recorded, FRD, m/s^2
    start_time: float | None  # when the commanded arm trajectory starts (metadata), s
    files: dict = field(default_factory=dict)  # role -> path
    cleaning: dict = field(default_factory=dict)  # fault -> number of samples touched

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def joint_matrix(self, joint_names) -> np.ndarray:
        """Recorded joint angles in the order ``joint_names``, (nj_samples, len(joint_names))."""
        try:
            return np.column_stack([self.joints[n] for n in joint_names])
        except KeyError as exc:
            raise ConfigError(
                f"{self.name}: the model has joint {exc.args[0]!r}, which the recording does not drive "
                f"(recorded: {', '.join(self.joints)})"
            ) from None

    @property
    def touched(self) -> int:
        """Samples removed, replaced or held by the cleaning, over all three files."""
        return int(sum(v for k, v in self.cleaning.items() if not k.startswith("info_")))


# ---------------------------------------------------------------------- conventions
def from_mocap(p, quat) -> tuple[np.ndarray, np.ndarray]:
    """Mocap world (z-up) and FLU body -> uvms W (z-down) and FRD body: (p_W, quat_WB)."""
    p = np.asarray(p, dtype=float) * np.array([1.0, -1.0, -1.0])
    q = np.asarray(quat, dtype=float) * np.array([1.0, -1.0, -1.0, 1.0])
    return p, q


def to_mocap(p_W, quat_WB) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`from_mocap` (the conversion is an involution)."""
    return from_mocap(p_W, quat_WB)


def euler_zyx_deg(quat) -> np.ndarray:
    """(n, 3) roll, pitch, yaw in degrees (ZYX Euler, as the mocap file's columns) of (n, 4) quaternions."""
    from uvms.rotations import rpy_from_quat

    return np.degrees(rpy_from_quat(np.atleast_2d(quat)))


# ---------------------------------------------------------------------- naming
def run_name(prefix: str | Path) -> str:
    return Path(prefix).name


def _metadata_path(prefix: Path) -> Path | None:
    name = prefix.name
    if not name.startswith("traj"):
        return None
    return prefix.parent / f"metadata_{name[len('traj') :]}.yml"


# ---------------------------------------------------------------------- reading
def _read_csv(path: Path, columns: tuple[str, ...]) -> pd.DataFrame:
    if not path.is_file():
        raise ConfigError(f"{path}: no such file")
    try:
        df = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, OSError) as exc:
        read_text(path, "", "a CSV file")  # binary, or not UTF-8: the offset, in the words of every reader
        raise ConfigError(f"{path}: cannot read CSV: {str(exc).splitlines()[0]}") from None
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ConfigError(f"{path}: missing column(s) {', '.join(missing)}")
    if df.empty:
        raise ConfigError(f"{path}: no rows of data, only the header")
    return df[list(columns)].apply(pd.to_numeric, errors="coerce").astype(float)  # a cell that is not a number: NaN


def _time_clean(path: Path, t: np.ndarray, what: str, counts: dict) -> np.ndarray:
    """Indices of rows with finite, strictly increasing time stamps (after a stable sort)."""
    fin = np.isfinite(t)
    idx = np.flatnonzero(fin)
    order = idx[np.argsort(t[idx], kind="stable")]
    ts = t[order]
    keep = np.ones(len(order), dtype=bool)
    keep[1:] = np.diff(ts) > 0
    counts[f"{what}_bad_or_repeated_time"] = int((~fin).sum() + (~keep).sum())
    counts[f"{what}_out_of_order"] = int(np.sum(order != idx))
    return order[keep]


def _too_little(path: Path, t: np.ndarray) -> None:
    if len(t) < MIN_SAMPLES or t[-1] - t[0] < MIN_DURATION_S:
        span = float(t[-1] - t[0]) if len(t) else 0.0
        raise ConfigError(
            f"{path}: too little data: {len(t)} usable samples over {span:.2f} s "
            f"(need at least {MIN_SAMPLES} over {MIN_DURATION_S:g} s)"
        )


def continuous_sign(q: np.ndarray) -> tuple[np.ndarray, int]:
    """Quaternions on the hemisphere of their predecessor (q and -q are one rotation)."""
    if len(q) < 2:
        return q.copy(), 0
    flip = np.sum(q[1:] * q[:-1], axis=1) < 0
    sign = np.concatenate([[1.0], np.where(np.cumsum(flip) % 2 == 1, -1.0, 1.0)])
    return q * sign[:, None], int(flip.sum())


def _segments(t, p, rot) -> list[tuple[int, int]]:
    """Split at jumps no vehicle can make: [(start, stop), ...] index ranges."""
    dt = np.diff(t)
    ang = np.degrees((rot[1:] * rot[:-1].inv()).magnitude())
    dist = np.linalg.norm(np.diff(p, axis=0), axis=1)
    brk = (ang > JUMP_DEG + MAX_RATE_DEG_S * dt) | (dist > JUMP_M + MAX_SPEED_M_S * dt)
    cuts = np.flatnonzero(brk) + 1
    bounds = np.concatenate([[0], cuts, [len(t)]])
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


def _consistent(t, p, rot, i: int, j: int, persistent: bool) -> bool:
    dt = abs(t[j] - t[i])
    ang = math.degrees((rot[j] * rot[i].inv()).magnitude())
    dist = float(np.linalg.norm(p[j] - p[i]))
    a0, d0 = (BIG_JUMP_DEG, BIG_JUMP_M) if persistent else (JUMP_DEG, JUMP_M)
    return ang <= a0 + MAX_RATE_DEG_S * dt and dist <= d0 + MAX_SPEED_M_S * dt


def _reject_jumps(t, p, q) -> np.ndarray:
    """Boolean mask of trusted samples (see the module docstring)."""
    rot = Rotation.from_quat(q)
    segs = _segments(t, p, rot)
    good = np.zeros(len(t), dtype=bool)
    order = sorted(range(len(segs)), key=lambda k: (-(t[segs[k][1] - 1] - t[segs[k][0]]), segs[k][0]))
    first = True
    for k in order:
        a, b = segs[k]
        if first:
            good[a:b] = True
            first = False
            continue
        before = np.flatnonzero(good[:a])
        after = np.flatnonzero(good[b:]) + b
        ok = True
        persistent = t[b - 1] - t[a] >= PERSIST_S
        if len(before):
            ok &= _consistent(t, p, rot, int(before[-1]), a, persistent)
        if len(after):
            ok &= _consistent(t, p, rot, b - 1, int(after[0]), persistent)
        if ok:
            good[a:b] = True
    return good


def _fill(t, p, q, good) -> tuple[np.ndarray, np.ndarray]:
    """Replace untrusted samples by interpolation between trusted ones (held at the ends)."""
    if good.all():
        return p, q
    tg = t[good]
    tc = np.clip(t, tg[0], tg[-1])
    p2 = np.column_stack([np.interp(tc, tg, p[good, k]) for k in range(3)])
    if good.sum() >= 2:
        q2 = Slerp(tg, Rotation.from_quat(q[good]))(tc).as_quat()
    else:
        q2 = np.repeat(q[good], len(t), axis=0)
    p2[good], q2[good] = p[good], q[good]
    q2, _ = continuous_sign(q2)
    return p2, q2


def _read_metadata(path: Path | None) -> float | None:
    if path is None or not path.is_file():
        return None
    raw = read_yaml(path, "", "a YAML mapping with a numeric 'start_time' (s)")
    try:
        st = float(raw["start_time"])
    except (TypeError, KeyError, ValueError) as exc:
        raise ConfigError(
            f"{path}: expected a YAML mapping with a numeric 'start_time' (s), got an error: {exc}".splitlines()[0]
        ) from None
    if not math.isfinite(st):
        raise ConfigError(f"{path}: 'start_time' must be finite, got {st}")
    return st


def read_run(prefix: str | Path) -> Run:
    """Read, convert and clean one run given its path prefix (e.g. ``DATA/traj005-1``).

    Raises
    ------
    ConfigError
        One line naming the file: missing file or column, unreadable CSV, too little data.
    """
    prefix = Path(prefix)
    name = prefix.name
    if not name:
        raise ConfigError(f"{prefix}: expected a run's path prefix such as DATA/traj005-1")
    files = {
        "mocap": prefix.with_name(f"{name}_mocap.csv"),
        "imu": prefix.with_name(f"{name}_imu.csv"),
        "joint_states": prefix.with_name(f"{name}_joint_states.csv"),
    }
    meta = _metadata_path(prefix)
    if meta is not None and meta.is_file():
        files["metadata"] = meta
    counts: dict[str, int] = {}

    # ------------------------------------------------------------ mocap
    fm = files["mocap"]
    m = _read_csv(fm, MOCAP_COLUMNS).to_numpy()
    rows = _time_clean(fm, m[:, 0], "mocap", counts)
    m = m[rows]
    n_q = np.linalg.norm(m[:, 4:8], axis=1)
    usable = np.isfinite(m[:, 1:8]).all(axis=1) & (n_q > 1e-6)
    counts["mocap_zero_or_nan_pose"] = int((~usable).sum())
    m = m[usable]
    _too_little(fm, m[:, 0])
    t = m[:, 0].copy()
    p_W, q_W = from_mocap(m[:, 1:4], m[:, 4:8] / np.linalg.norm(m[:, 4:8], axis=1, keepdims=True))
    q_W, flips = continuous_sign(q_W)
    counts["info_mocap_sign_flips"] = flips
    good = _reject_jumps(t, p_W, q_W)
    counts["mocap_tracking_jumps"] = int((~good).sum())
    if good.sum() < MIN_SAMPLES or t[good][-1] - t[good][0] < MIN_DURATION_S:
        _too_little(fm, t[good])
    p_W, q_W = _fill(t, p_W, q_W, good)
    dt = np.diff(t)
    counts["info_mocap_gaps"] = int(np.sum(dt > GAP_S))
    counts["info_mocap_longest_gap_ms"] = int(round(1e3 * float(dt.max()))) if len(dt) else 0

    # ------------------------------------------------------------ joints
    fj = files["joint_states"]
    j = _read_csv(fj, JOINT_FILE_COLUMNS).to_numpy()
    rows = _time_clean(fj, j[:, 0], "joint", counts)
    j = j[rows]
    fin = np.isfinite(j[:, 1:]).all(axis=1)
    counts["joint_nan_rows"] = int((~fin).sum())
    j = j[fin]
    _too_little(fj, j[:, 0])
    counts["mocap_before_joint_start"] = int(np.sum(t < j[0, 0]))
    counts["mocap_after_joint_end"] = int(np.sum(t > j[-1, 0]))
    joints = {jn: j[:, 1 + k].copy() for k, (jn, _) in enumerate(JOINT_COLUMNS)}

    # ------------------------------------------------------------ imu
    fi = files["imu"]
    im = _read_csv(fi, IMU_COLUMNS).to_numpy()
    rows = _time_clean(fi, im[:, 0], "imu", counts)
    im = im[rows]
    ok = np.isfinite(im[:, 1:]).all(axis=1) & (np.linalg.norm(im[:, 1:5], axis=1) > 1e-6)
    counts["imu_zero_or_nan_rows"] = int((~ok).sum())
    im = im[ok]
    if len(im) < 2:
        raise ConfigError(f"{fi}: too little data: {len(im)} usable samples")
    counts["info_imu_late_start_ms"] = int(round(1e3 * max(0.0, im[0, 0] - t[0])))
    _, q_I = from_mocap(np.zeros((len(im), 3)), im[:, 1:5] / np.linalg.norm(im[:, 1:5], axis=1, keepdims=True))
    q_I, _ = continuous_sign(q_I)

    return Run(
        name=name,
        prefix=prefix,
        t=t,
        p_WM=p_W,
        quat_WM=q_W,
        valid=good,
        t_joint=j[:, 0].copy(),
        joints=joints,
        jaw=j[:, len(JOINT_COLUMNS) + 1].copy(),
        t_imu=im[:, 0].copy(),
        quat_WI=q_I,
        omega_I=im[:, 5:8] @ C_FLU_FRD,
        acc_I=im[:, 8:11] @ C_FLU_FRD,
        start_time=_read_metadata(files.get("metadata")),
        files={k: str(v) for k, v in files.items()},
        cleaning=counts,
    )


def find_runs(folder: str | Path) -> list[Path]:
    """Every run prefix in ``folder`` (one per ``*_mocap.csv``), sorted by name."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ConfigError(f"{folder}: no such folder")
    return sorted(folder / re.sub(r"_mocap\.csv$", "", p.name) for p in folder.glob("*_mocap.csv"))
