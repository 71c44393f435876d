"""A 3D animation of a run in one self-contained HTML file: three.js, offline, no server.

Two levels (docs/animation.md):

* :func:`animation_html` (or :func:`animation_data` + :func:`animation_fragment` to embed several
  views in one page) draws any time series of configurations ``q`` of a uvms model: the vehicle
  and every link from the URDF's visual geometry (boxes, cylinders, spheres, meshes), or simple
  shapes sized from the links where the URDF has none; optionally a ghost (a recorded pose), the
  end-effector's trail, a reference path, the contact plane and the contact force;
* :func:`load_run` / :func:`write_animation` read a run folder of ``uvms run``, ``uvms sweep`` or
  ``uvms replay`` (``timeseries.csv`` or ``.parquet`` with ``config.json`` or ``summary.json``).

Link poses come from the model's own forward kinematics (:func:`body_trajectories`), with joints
matched by name; the shapes from Pinocchio's reading of the URDF, kept in the per-user cache
(:func:`drawing`). The world is NED (z down); the page's camera has -z as its up vector,
so the sea surface is up on the screen. The HTML inlines three.js (``static/three-uvms.min.js``,
MIT licence beside it) and ``static/animate.js``: it opens from ``file://`` without network.
"""

from __future__ import annotations

import base64
import html
import json
import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from uvms.errors import ConfigError, ModelError
from uvms.model import DEFAULT_MODEL
from uvms.rotations import quat_from_matrix, rpy_from_quat

MAX_FPS = 30.0
FORCE_ARROW_LENGTH = 0.5  # m: the arrow of a force of F_des
VEHICLE_COLOR = (0.96, 0.74, 0.12, 1.0)
LINK_COLORS = ((0.78, 0.80, 0.83, 1.0), (0.42, 0.45, 0.50, 1.0))
JOINT_COLOR = (0.18, 0.19, 0.21, 1.0)
_STATIC = "static"


# ---------------------------------------------------------------------------------------- model
def urdf_path(model) -> Path:
    """The URDF of a uvms model: ``model.urdf_path`` where the model has it, else the ``urdf`` key of
    its model YAML (resolved beside the YAML), or the source itself when it is a URDF."""
    p = getattr(model, "urdf_path", None)
    if p:
        return Path(p)
    src = Path(model.source_path)
    if src.suffix.lower() == ".urdf":
        return src
    from uvms.files import read_yaml

    try:
        return (src.parent / read_yaml(src, "model", "a model file (YAML)", error=ModelError)["urdf"]).resolve()
    except (KeyError, TypeError) as exc:
        raise ModelError(f"model: cannot find the URDF of {src}: {exc}") from None


@dataclass(frozen=True)
class Robot:
    """What the animation draws of a model: Pinocchio's model of its URDF, the bodies (one per
    Pinocchio joint, the vehicle first), the shapes attached to them, and where each uvms joint
    sits in Pinocchio's configuration vector."""

    pin_model: object
    body_names: tuple[str, ...]
    shapes: tuple[dict, ...]
    # per moving body's joint (mimic followers too): (index in Pinocchio's q, nq 1 or 2)
    joint_q: tuple[tuple[int, int], ...]
    # the files Pinocchio read: the URDF, then each visual mesh
    files: tuple[str, ...] = ()


@lru_cache(maxsize=8)
def _robot_cached(urdf: str, joint_names: tuple[str, ...]) -> Robot:
    import pinocchio as pin

    try:
        pm = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
        gm = pin.buildGeomFromUrdf(pm, urdf, pin.GeometryType.VISUAL, package_dirs=[str(Path(urdf).parent)])
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"model: Pinocchio cannot read {urdf}: {str(exc).splitlines()[0]}") from None
    bodies = []
    for j in range(1, pm.njoints):
        link = next((f.name for f in pm.frames if f.parentJoint == j and f.type == pin.FrameType.BODY), pm.names[j])
        bodies.append(link)
    joint_q = []
    for name in joint_names:
        if not pm.existJointName(name):
            raise ModelError(f"model: joint '{name}' is not a moving joint of {urdf}")
        jid = pm.getJointId(name)
        joint_q.append((int(pm.idx_qs[jid]), int(pm.nqs[jid])))
    missing = [pm.names[j] for j in range(2, pm.njoints) if pm.names[j] not in joint_names]
    if missing:
        raise ModelError(f"model: the URDF {urdf} has joints {missing} that the model does not list")
    shapes = [s for o in gm.geometryObjects for s in _shapes_of(o)]
    drawn = {s["body"] for s in shapes}
    for j in range(1, pm.njoints):
        if j - 1 not in drawn:
            shapes += _fallback_shapes(pm, j)
    for j in range(2, pm.njoints):  # a dark ball at every arm joint
        r = 1.1 * _link_radius(pm, j)
        shapes.append(
            dict(
                body=j - 1,
                kind="sphere",
                radius=r,
                pos=[0.0, 0.0, 0.0],
                quat=[0.0, 0.0, 0.0, 1.0],
                color=list(JOINT_COLOR),
                name=f"{pm.names[j]} (joint)",
            )
        )
    meshes = [o.meshPath for o in gm.geometryObjects if _is_mesh(o.geometry)]
    return Robot(
        pin_model=pm,
        body_names=tuple(bodies),
        shapes=tuple(shapes),
        joint_q=tuple(joint_q),
        files=tuple(dict.fromkeys([urdf, *meshes])),
    )


def robot(model) -> Robot:
    """The drawable :class:`Robot` of a uvms model (cached per URDF and joint list)."""
    # every moving body's joint, mimic followers included (the URDF's joints; body_poses moves them)
    return _robot_cached(str(urdf_path(model)), tuple(model.body_joint_names))


#: what a kept drawing depends on besides its files: this module and the readers of the files
DRAWING_FORMAT = 1
DRAWING_VERSIONS = ("pin", "coal", "cmeel-assimp", "numpy")


def drawing(model) -> tuple[tuple[str, ...], tuple[dict, ...]]:
    """The bodies and the shapes the page draws of a uvms model: :func:`robot`'s, kept in the
    per-user cache (:func:`uvms.files.cache_dir`, as loaded models are, uvms.model.cache) so that
    drawing a model already drawn needs no Pinocchio (its import alone is ~0.1 s of ``uvms run``).
    The entry's key: sha256 of the URDF's path, the joint list, this module's source and the
    versions of Pinocchio, Coal, Assimp and NumPy; it is used only when it verifies and the URDF
    and every mesh Pinocchio read still have their content (else the drawing is made again and
    kept). The same objects either way: a cached drawing gives the same page, byte for byte."""
    return _drawing_cached(str(urdf_path(model)), tuple(model.body_joint_names))


@lru_cache(maxsize=8)
def _drawing_cached(urdf: str, joint_names: tuple[str, ...]) -> tuple[tuple[str, ...], tuple[dict, ...]]:
    import pickle

    from uvms.files import file_digests, files_unchanged, read_entry, write_entry

    entry = _drawing_entry(urdf, joint_names)
    payload = read_entry(entry) if entry is not None else None
    if payload is not None:
        try:
            files, bodies, shapes = pickle.loads(payload)
            if files_unchanged(files):
                return bodies, shapes
        except Exception:  # noqa: BLE001 - a damaged or outdated entry: draw it again
            pass
    rb = _robot_cached(urdf, joint_names)
    files = file_digests(rb.files) if entry is not None else None
    if entry is not None and files is not None:
        write_entry(entry, pickle.dumps((files, rb.body_names, rb.shapes), protocol=pickle.HIGHEST_PROTOCOL))
    return rb.body_names, rb.shapes


def _drawing_entry(urdf: str, joint_names: tuple[str, ...]) -> Path | None:
    import hashlib

    from uvms.files import cache_dir, hash_sources, hash_versions

    d = cache_dir()
    if d is None:
        return None
    h = hashlib.sha256(f"format {DRAWING_FORMAT};{Path(urdf).resolve()};{joint_names!r};".encode())
    hash_versions(h, DRAWING_VERSIONS)
    hash_sources(h, ("viz/animate.py",))
    return d / "drawing" / f"{h.hexdigest()}.pkl"


def _color(o, body: int) -> list[float]:
    if o.overrideMaterial:
        return [float(c) for c in o.meshColor]
    return list(VEHICLE_COLOR if body == 0 else LINK_COLORS[(body - 1) % 2])


def _pose_list(M) -> tuple[list[float], list[float]]:
    import pinocchio as pin

    q = pin.Quaternion(M.rotation).coeffs()  # x, y, z, w
    return [float(x) for x in M.translation], [float(x) for x in q]


def _shapes_of(o) -> list[dict]:
    """The shapes of one Pinocchio visual geometry object, placed in its joint's frame."""
    import coal
    import pinocchio as pin

    body = int(o.parentJoint) - 1
    pos, quat = _pose_list(o.placement)
    base = dict(body=body, pos=pos, quat=quat, color=_color(o, body), name=o.name)
    g = o.geometry
    if isinstance(g, coal.Box):
        return [dict(base, kind="box", size=[float(2 * h) for h in g.halfSide])]
    if isinstance(g, coal.Sphere):
        return [dict(base, kind="sphere", radius=float(g.radius))]
    if isinstance(g, coal.Cylinder):
        return [dict(base, kind="cylinder", radius=float(g.radius), length=float(2 * g.halfLength))]
    if isinstance(g, coal.Capsule):
        out = [dict(base, kind="cylinder", radius=float(g.radius), length=float(2 * g.halfLength))]
        for s in (-1.0, 1.0):
            M = o.placement * pin.SE3(np.eye(3), np.array([0.0, 0.0, s * g.halfLength]))
            p, qq = _pose_list(M)
            out.append(dict(base, kind="sphere", radius=float(g.radius), pos=p, quat=qq))
        return out
    if _is_mesh(g):  # a mesh (BVH or convex), already scaled
        V = np.asarray(g.vertices(), dtype=np.float32).reshape(-1, 3)
        F = np.array([[tr[0], tr[1], tr[2]] for tr in map(g.tri_indices, range(g.num_tris))], dtype=np.uint32).reshape(
            -1, 3
        )
        return [dict(base, kind="mesh", vertices=_b64(V), faces=_b64(F), ntris=int(len(F)))]
    raise ModelError(f"model: visual '{o.name}': geometry type {type(g).__name__} is not drawable")


def _is_mesh(g) -> bool:
    """A Coal geometry that is a mesh (BVH or convex) rather than a primitive."""
    return hasattr(g, "vertices") and hasattr(g, "tri_indices")


def _link_radius(pm, j: int) -> float:
    """Radius of a solid cylinder with the link's mass and inertia about its own axis, clipped."""
    I = pm.inertias[j]
    m = float(I.mass)
    axis = _segments(pm, j)
    d = axis[0] / np.linalg.norm(axis[0]) if axis else np.array([1.0, 0.0, 0.0])
    Ia = float(d @ np.asarray(I.inertia) @ d)
    r = math.sqrt(2.0 * Ia / m) if m > 0 and Ia > 0 else 0.03
    return float(np.clip(r, 0.01, 0.25))


def _segments(pm, j: int) -> list[np.ndarray]:
    """From the joint's origin to each child joint and each fixed (merged) link on the body."""
    import pinocchio as pin

    ends = [np.array(pm.jointPlacements[c].translation) for c in range(j + 1, pm.njoints) if pm.parents[c] == j]
    ends += [
        np.array(f.placement.translation) for f in pm.frames if f.parentJoint == j and f.type == pin.FrameType.BODY
    ]
    return [e for e in ends if np.linalg.norm(e) > 1e-3]


def _fallback_shapes(pm, j: int) -> list[dict]:
    """Shapes for a body without visual geometry. The vehicle (root): a solid cylinder (when two
    principal moments agree within 10% and it is at least 2.5 diameters long: a torpedo hull) or
    else a box, with the body's mass and inertia about its centre of mass; a link: a cylinder from
    its joint to each child joint (or, with none, through its centre of mass), its radius that of a
    solid cylinder with the link's inertia about the segment."""
    I = pm.inertias[j]
    m = float(I.mass)
    c = np.asarray(I.lever, dtype=float)
    color = list(VEHICLE_COLOR if j == 1 else LINK_COLORS[(j - 2) % 2])
    name = f"{pm.names[j]} (shape from inertia)"
    if j == 1:
        w, E = np.linalg.eigh(np.asarray(I.inertia))
        if m <= 0 or w.min() <= 0:
            return [
                dict(
                    body=0,
                    kind="box",
                    size=[0.5, 0.3, 0.3],
                    pos=c.tolist(),
                    quat=[0, 0, 0, 1.0],
                    color=color,
                    name=name,
                )
            ]
        if np.linalg.det(E) < 0:
            E[:, 2] *= -1
        s = 12.0 * w / m  # box: I_i = m (a_j^2 + a_k^2) / 12
        sq = np.array([s[1] + s[2] - s[0], s[0] + s[2] - s[1], s[0] + s[1] - s[2]]) / 2.0
        box = np.sqrt(np.clip(sq, 1e-4, None))
        pairs = [(0, 1, 2), (1, 2, 0), (2, 0, 1)]  # (axis, other, other)
        for a, b, k in pairs:
            if abs(w[b] - w[k]) <= 0.1 * max(w[b], w[k]) and w[a] < w[b]:  # axisymmetric about a
                r = math.sqrt(2.0 * w[a] / m)
                length = math.sqrt(max(12.0 * (w[b] + w[k]) / 2.0 / m - 3.0 * r * r, 1e-4))
                if length < 2.5 * 2 * r:  # not slender: a box reads better (an ROV frame)
                    break
                R = np.column_stack([E[:, b], E[:, k], E[:, a]])  # cylinder axis (z) along a
                if np.linalg.det(R) < 0:
                    R[:, 0] *= -1
                return [
                    dict(
                        body=0,
                        kind="cylinder",
                        radius=r,
                        length=length,
                        pos=c.tolist(),
                        quat=_quat(R),
                        color=color,
                        name=name,
                    )
                ]
        return [dict(body=0, kind="box", size=box.tolist(), pos=c.tolist(), quat=_quat(E), color=color, name=name)]
    r = _link_radius(pm, j)
    segs = _segments(pm, j) or ([2.0 * c] if np.linalg.norm(c) > 1e-3 else [])
    if not segs:
        return [
            dict(body=j - 1, kind="sphere", radius=r, pos=[0.0, 0.0, 0.0], quat=[0, 0, 0, 1.0], color=color, name=name)
        ]
    out = []
    for e in segs:
        L = float(np.linalg.norm(e))
        out.append(
            dict(
                body=j - 1,
                kind="cylinder",
                radius=r,
                length=L,
                pos=(e / 2).tolist(),
                quat=_quat(_z_to(e / L)),
                color=color,
                name=name,
            )
        )
    return out


def _z_to(d: np.ndarray) -> np.ndarray:
    """A rotation taking the z axis to the unit vector d."""
    z = np.array([0.0, 0.0, 1.0])
    v = np.cross(z, d)
    s, c = np.linalg.norm(v), float(z @ d)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K * ((1 - c) / s**2)


def _quat(R: np.ndarray) -> list[float]:
    return [float(x) for x in quat_from_matrix(R, canonical=False)]  # x, y, z, w


# ---------------------------------------------------------------------------------------- poses
def body_trajectories(model, q: np.ndarray) -> np.ndarray:
    """World poses of every drawn body along ``q`` (n, model.nq): array (n, nb, 7) of
    ``[x, y, z, qx, qy, qz, qw]`` (NED), by the model's own forward kinematics
    (:func:`uvms.body_poses`; the drawn bodies are the model's, Pinocchio's joints of the URDF,
    tests/test_animate.py checks them against Pinocchio's forward kinematics of the file).
    A row of ``q`` with a NaN gives NaN poses (not drawn). ``q`` may also hold only the vehicle
    pose (n, 7): then only the vehicle's body is returned, (n, 1, 7)."""
    from uvms.dynamics import body_poses
    from uvms.sim.simulator import kinematics

    q = np.asarray(q, dtype=float)
    n = len(q)
    vehicle_only = q.shape[1] == 7
    nb = 1 if vehicle_only else model.nb
    out = np.full((n, nb, 7), np.nan)
    ok = np.isfinite(q).all(axis=1)
    if vehicle_only:
        out[ok, 0, :3] = q[ok, :3]
        out[ok, 0, 3:] = q[ok, 3:7] / np.linalg.norm(q[ok, 3:7], axis=1, keepdims=True)
        return out
    data = model.create_data()
    rows = np.flatnonzero(ok)
    if len(rows):
        body_poses(model, data, q[rows[0]])  # checks the configuration's size and values once
    Rs = np.empty((n, nb, 3, 3))
    W = data.W
    for k in rows:  # the compiled kinematics itself (its entry point: no type resolution per call)
        kinematics(data, np.ascontiguousarray(q[k]))
        Rs[k], out[k, :, :3] = W.Rw, W.pw
    if ok.any():
        out[ok, :, 3:] = quat_from_matrix(Rs[ok].reshape(-1, 3, 3), canonical=False).reshape(-1, nb, 4)
    return out


def subsample(times: np.ndarray, max_fps: float = MAX_FPS) -> np.ndarray:
    """Indices of ``times`` at most ``max_fps`` per second apart (the first and last kept)."""
    times = np.asarray(times, dtype=float)
    keep, last = [0], times[0]
    step = 1.0 / max_fps - 1e-9
    for i in range(1, len(times)):
        if times[i] - last >= step:
            keep.append(i)
            last = times[i]
    if keep[-1] != len(times) - 1:
        if len(keep) > 1 and times[-1] - times[keep[-1]] < step:
            keep[-1] = len(times) - 1
        else:
            keep.append(len(times) - 1)
    return np.asarray(keep)


def _b64(a: np.ndarray) -> str:
    """Base64 of little-endian float32 (or uint32 for integer arrays), as animate.js reads it."""
    a = np.asarray(a)
    return base64.b64encode(np.ascontiguousarray(a, dtype="<u4" if a.dtype.kind in "ui" else "<f4").tobytes()).decode()


def _arr(name: str, a, n: int, width: int | None, allow_nan: bool = False) -> np.ndarray | None:
    if a is None:
        return None
    a = np.asarray(a, dtype=float)
    shape = (n,) if width is None else (n, width)
    if a.shape != shape:
        raise ConfigError(f"{name}: expected an array of shape {shape}, got {a.shape}")
    if not allow_nan and not np.isfinite(a).all():
        raise ConfigError(
            f"{name}: expected finite numbers, row {int(np.argmax(~np.isfinite(a).reshape(n, -1).all(1)))} is not"
        )
    return a


def animation_data(
    model,
    times,
    q_sim,
    *,
    q_ghost=None,
    p_WE=None,
    ref_W=None,
    f_W=None,
    force_des=None,
    plane=None,
    overlay=None,
    title: str = "",
    max_fps: float = MAX_FPS,
    speed: float = 4.0,
    autoplay: bool = True,
) -> dict:
    """The JSON-able description of one animated view (what ``static/animate.js`` draws).

    Parameters
    ----------
    model : uvms.Model
        The model whose configurations ``q_sim`` are (its URDF gives the geometry).
    times : (n,) array
        Sample times, s, increasing.
    q_sim : (n, model.nq) array
        Configurations in uvms's layout ``[p_WB, quaternion x y z w, joints in model.joint_names order]``.
    q_ghost : (n, 7) or (n, model.nq) array, optional
        A second pose drawn translucent (e.g. the recorded vehicle pose of a replay): the vehicle
        only for (n, 7), the whole robot for (n, nq). Rows with NaN are not drawn.
    p_WE, ref_W : (n, 3) arrays, optional
        The end-effector's position (its trail; default: not drawn) and its reference (a path).
    f_W : (n, 3) array, optional
        Contact force on the end-effector, world frame, N. Drawn at the end-effector as the force it
        applies on the object (-f_W), FORCE_ARROW_LENGTH m long at ``force_des``. Needs ``p_WE``.
    force_des : float, optional
        The desired force, N (default: the largest |f_W|).
    plane : (point (3,), normal (3,)), optional
        The contact plane, world NED.
    overlay : list of (label, unit, values (n,), digits), optional
        Numbers shown as the run plays, after the time. Default: |force| (with ``f_W``), depth z,
        roll and pitch of the vehicle.
    max_fps : float
        At most this many frames per second of run time are kept (the page interpolates between).
    """
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or len(t) < 1 or not np.isfinite(t).all():
        raise ConfigError(f"times: expected a 1-D array of finite times, got shape {t.shape}")
    if len(t) > 1 and not (np.diff(t) > 0).all():
        raise ConfigError("times: expected strictly increasing times")
    n = len(t)
    q = _arr("q_sim", q_sim, n, model.nq)
    if q is None:
        raise ConfigError(f"q_sim: expected an array of shape {(n, model.nq)} (the configurations), got None")
    if q_ghost is not None:
        qg = np.asarray(q_ghost, dtype=float)
        if qg.shape not in ((n, 7), (n, model.nq)):
            raise ConfigError(f"q_ghost: expected shape {(n, 7)} or {(n, model.nq)}, got {qg.shape}")
    p_WE = _arr("p_WE", p_WE, n, 3)
    ref_W = _arr("ref_W", ref_W, n, 3, allow_nan=True)
    f_W = _arr("f_W", f_W, n, 3)
    if f_W is not None and p_WE is None:
        raise ConfigError("f_W: drawing the contact force needs p_WE (where the end-effector is)")
    if not (math.isfinite(max_fps) and max_fps > 0):
        raise ConfigError(f"max_fps: expected a positive number, got {max_fps!r}")
    if force_des is None:
        force_des = float(np.max(np.linalg.norm(f_W, axis=1))) if f_W is not None else 1.0
        force_des = force_des if force_des > 0 else 1.0
    elif not (math.isfinite(force_des) and force_des > 0):
        raise ConfigError(f"force_des: expected a positive force in N, got {force_des!r}")
    bodies, shapes = drawing(model)
    if overlay is None:
        overlay = []
        if f_W is not None:
            overlay.append(("force", "N", np.linalg.norm(f_W, axis=1), 1))
        overlay += _pose_rows(q)
    for i, o in enumerate(overlay):
        if len(o) != 4 or np.shape(o[2]) != (n,):
            raise ConfigError(f"overlay[{i}]: expected (label, unit, values of shape ({n},), digits)")

    keep = subsample(t, max_fps)
    poses = body_trajectories(model, q[keep])
    pts = [poses[:, :, :3].reshape(-1, 3)]
    data = {
        "title": title,
        "speed": float(speed),
        "autoplay": bool(autoplay),
        "t": _b64(t[keep]),
        "bodies": list(bodies),
        "shapes": list(shapes),
        "poses": _b64(poses.reshape(-1)),
        "ghost": None,
        "ee": None,
        "ref": None,
        "force": None,
        "forceDes": float(force_des),
        "forceLength": FORCE_ARROW_LENGTH,
        "plane": None,
        "overlay": [
            dict(label=str(lab), unit=str(u), values=_b64(np.asarray(v, dtype=float)[keep]), digits=int(dg))
            for lab, u, v, dg in overlay
        ],
    }
    if q_ghost is not None:
        gp = body_trajectories(model, qg[keep])
        data["ghost"] = {"bodies": list(range(gp.shape[1])), "poses": _b64(gp.reshape(-1))}
        pts.append(gp[:, :, :3].reshape(-1, 3))
    if p_WE is not None:
        data["ee"] = _b64(p_WE[keep])
        pts.append(p_WE)
    if ref_W is not None:
        r = ref_W[keep]
        r = r[np.isfinite(r).all(axis=1)]
        data["ref"] = _b64(r) if len(r) else None
        pts.append(r)
    if f_W is not None:
        data["force"] = _b64(-f_W[keep])
    if plane is not None:
        try:
            point, normal = (np.asarray(v, dtype=float).reshape(3) for v in plane)
        except (TypeError, ValueError):
            raise ConfigError("plane: expected (point, normal), two 3-vectors") from None
        if not (np.isfinite(point).all() and np.isfinite(normal).all() and np.linalg.norm(normal) > 0):
            raise ConfigError(f"plane: expected a finite point and a non-zero normal, got {plane!r}")
        data["plane"] = {"point": point.tolist(), "normal": (normal / np.linalg.norm(normal)).tolist(), "size": 1.2}
        pts.append(point[None])
    P = np.concatenate(pts)
    P = P[np.isfinite(P).all(axis=1)]
    reach = max(
        (
            float(np.max(np.abs(s.get("size", [0.0]))))
            if s["kind"] == "box"
            else float(s.get("length", 0.0)) / 2 + float(s.get("radius", 0.0))
        )
        for s in shapes
    )
    data["bounds"] = {"min": (P.min(axis=0) - reach).tolist(), "max": (P.max(axis=0) + reach).tolist()}
    return data


# ---------------------------------------------------------------------------------------- HTML
CSS = """\
.uvms-anim{position:relative;background:#0b2a40;font:13px/1.35 sans-serif;color:#e8f1f7;overflow:hidden}
.uvms-canvas{position:absolute;inset:0 0 38px 0}
.uvms-overlay{position:absolute;top:8px;left:10px;white-space:pre;font-family:monospace;font-size:14px;
 background:rgba(0,0,0,.35);padding:6px 9px;border-radius:4px;pointer-events:none}
.uvms-legend{position:absolute;bottom:46px;left:10px;font-size:12px;background:rgba(0,0,0,.35);padding:5px 8px;
 border-radius:4px;pointer-events:none}
.uvms-title{position:absolute;top:8px;right:10px;max-width:55%;text-align:right;opacity:.85}
.uvms-bar{position:absolute;left:0;right:0;bottom:0;height:38px;display:flex;align-items:center;gap:8px;
 padding:0 10px;background:#06192a}
.uvms-bar input[type=range]{flex:1}
.uvms-bar button,.uvms-bar select{background:#1d4663;color:#e8f1f7;border:1px solid #3b6d8f;border-radius:3px;
 padding:3px 8px}
"""


def _static(name: str) -> str:
    return (resources.files("uvms.viz") / _STATIC / name).read_text(encoding="utf-8")


def animation_scripts() -> str:
    """The ``<style>`` and ``<script>`` elements every page with views needs, once (about 590 kB)."""
    return (
        f"<style>{CSS}</style>\n<script>{_static('three-uvms.min.js')}</script>\n"
        f"<script>{_static('animate.js')}</script>\n"
    )


def animation_fragment(data: dict, element_id: str = "uvms-view", height: str = "560px") -> str:
    """One view as an HTML fragment (a ``<div>`` and its data); the page must contain
    :func:`animation_scripts` before it. ``element_id`` must be unique in the page."""
    if not element_id.replace("-", "").replace("_", "").isalnum():
        raise ConfigError(f"element_id: expected letters, digits, '-' or '_', got {element_id!r}")
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return (
        f'<div id="{element_id}" style="height:{html.escape(height)}"></div>\n'
        f'<script type="application/json" id="{element_id}-data">{payload}</script>\n'
        f'<script>UVMS.view(document.getElementById("{element_id}"), '
        f'JSON.parse(document.getElementById("{element_id}-data").textContent));</script>\n'
    )


def animation_html(model, times, q_sim, **kwargs) -> str:
    """A whole self-contained HTML page playing one run; arguments as :func:`animation_data`."""
    data = animation_data(model, times, q_sim, **kwargs)
    title = html.escape(kwargs.get("title") or f"uvms: {model.name}")
    return (
        "<!doctype html>\n<html><head><meta charset='utf-8'><title>" + title + "</title>\n"
        "<style>html,body{margin:0;height:100%;background:#0b2a40}</style>\n"
        + animation_scripts()
        + "</head><body>\n"
        + animation_fragment(data, height="100vh")
        + "</body></html>\n"
    )


# ---------------------------------------------------------------------------------------- run folders
TIMESERIES = ("timeseries.parquet", "timeseries.csv")
GHOST = "ghost.csv"


def load_run(run_dir) -> tuple[object, dict]:
    """Read a run folder: ``(model, kwargs)`` for :func:`animation_data` / :func:`animation_html`.

    The folder holds ``timeseries.parquet`` or ``timeseries.csv`` (columns of
    :class:`uvms.TimeSeries`: ``t, x, y, z, qx, qy, qz, qw, q_<joint>``; optional ``ee_*``, ``ref_*``,
    ``fx, fy, fz``, ``f_n``) and ``config.json`` or ``summary.json`` naming the model (key ``model``; a scenario's
    configuration without it ran the default model, ``uvms.model.DEFAULT_MODEL``; any other folder
    without it is an error) and, for a contact scenario, ``goal`` and ``force_des``. An optional ``ghost.csv``
    (``t, x, y, z, qx, qy, qz, qw`` and optionally ``q_<joint>``, uvms conventions) is drawn as a ghost,
    interpolated to the run's times. A run that diverged is drawn up to its last finite sample.

    Raises
    ------
    ConfigError
        One line naming the folder and what is missing or wrong.
    """
    from uvms.extras import require
    from uvms.model import load_model

    with require("studies", "the animation of a run folder"):
        import pandas as pd

    d = Path(run_dir)
    if not d.is_dir():
        raise ConfigError(f"RUN_DIR: {d} is not a folder")
    ts = next((d / f for f in TIMESERIES if (d / f).is_file()), None)
    if ts is None:
        hint = next(
            (
                f"; the runs of a sweep or replay are in {p}/<run>"
                for p in (d / "runs", d / "sweep" / "runs")
                if p.is_dir()
            ),
            "; is it a run folder?",
        )
        raise ConfigError(f"RUN_DIR: {d} has no time series ({' or '.join(TIMESERIES)}){hint}")
    cfg: dict = {}
    for name in ("config.json", "summary.json"):
        p = d / name
        if p.is_file():
            from uvms.files import read_text

            try:
                c = json.loads(read_text(p, "RUN_DIR", "a JSON file"))
            except ValueError as exc:  # (a ConfigError of read_text is one too: its own message)
                if isinstance(exc, ConfigError):
                    raise
                raise ConfigError(f"RUN_DIR: {p} is not valid JSON: {exc}") from None
            cfg = {**(c if isinstance(c, dict) else {}), **cfg}
    if not cfg:
        raise ConfigError(f"RUN_DIR: {d} has neither config.json nor summary.json (which model ran?)")
    model_name = cfg.get("model")
    if model_name is None and "strategy" in cfg:  # a scenario (a sweep's run): one without the key runs
        model_name = DEFAULT_MODEL  # the default model (uvms.scenario.ScenarioConfig.model)
    if not isinstance(model_name, str) or not model_name:
        raise ConfigError(
            f"RUN_DIR: {d}: its config.json and summary.json name no model (key 'model'); "
            f'add it, e.g. "model": "{DEFAULT_MODEL}"'
        )
    try:
        model = load_model(model_name)
    except ModelError as exc:
        raise ConfigError(f"RUN_DIR: model {model_name!r} of {d}: {exc}") from None
    try:
        df = pd.read_parquet(ts) if ts.suffix == ".parquet" else pd.read_csv(ts)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is the same error for the user
        if ts.suffix != ".parquet":
            from uvms.files import read_text

            read_text(ts, "RUN_DIR", "a CSV file")  # binary, or not UTF-8: the offset, as every reader says it
        raise ConfigError(
            f"RUN_DIR: cannot read {ts}: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
        ) from None
    kw = run_kwargs(df, cfg, model, where=f"RUN_DIR: {ts}")
    if (d / GHOST).is_file():
        kw["q_ghost"] = _ghost(d / GHOST, kw["times"], model)
        if "overlay" not in kw:  # the recorded numbers beside the simulated ones (NaN where not recorded)
            kw["overlay"] = (
                [("force", "N", np.linalg.norm(kw["f_W"], axis=1), 1)] if kw["f_W"] is not None else []
            ) + [r for pair in zip(_pose_rows(kw["q_sim"]), _pose_rows(kw["q_ghost"], " (recorded)")) for r in pair]
    return model, kw


def run_kwargs(df, config: dict, model, where: str = "timeseries") -> dict:
    """Keyword arguments of :func:`animation_data` / :func:`animation_html` for the time series
    ``df`` of a run (columns of :class:`uvms.TimeSeries`: a DataFrame, or a mapping of column name to
    1-D array such as :meth:`uvms.TimeSeries.columns`) of ``model`` with scenario ``config``
    (``goal``, ``force_des``, ``strategy``, ``stiffness`` are used where present). A run that
    diverged is drawn up to its last finite sample. ``where`` names the data in errors."""
    cfg = config or {}
    names = list(df.keys()) if isinstance(df, dict) else list(df.columns)
    qcols = ["x", "y", "z", "qx", "qy", "qz", "qw"] + [f"q_{j}" for j in model.joint_names]
    missing = [c for c in ["t"] + qcols if c not in names]
    if missing:
        have = sorted(c[2:] for c in names if c.startswith("q_"))
        raise ConfigError(
            f"{where} lacks columns {missing} of model {model.name!r} (joints in the file: {have}); wrong model?"
        )
    used = (
        ["t"]
        + qcols
        + [c for c in ("ee_x", "ee_y", "ee_z", "ref_x", "ref_y", "ref_z", "fx", "fy", "fz", "f_n") if c in names]
    )
    try:
        col = {c: np.asarray(df[c], dtype=float) for c in used}
    except (ValueError, TypeError) as exc:  # a truncated or hand-edited file
        raise ConfigError(f"{where}: not a number in the columns drawn ({str(exc).splitlines()[0]})") from None
    if len(col["t"]) == 0:
        raise ConfigError(f"{where} has no rows")
    q = np.column_stack([col[c] for c in qcols])
    t = col["t"]
    drawn = [c for c in ("ee_x", "ee_y", "ee_z", "fx", "fy", "fz") if c in names]
    bad = ~(
        np.isfinite(q).all(axis=1)
        & np.isfinite(t)
        & np.isfinite(np.column_stack([col[c] for c in drawn] or [np.zeros(len(t))])).all(axis=1)
    )
    note = ""
    if bad.any():
        k = int(np.argmax(bad))
        if k == 0:
            raise ConfigError(f"{where}: the first sample is not finite; nothing to draw")
        note = f" (diverged at t = {t[k]:.1f} s; drawn up to there)"
        col = {c: a[:k] for c, a in col.items()}
        q, t = q[:k], t[:k]

    def cols(group):
        return np.column_stack([col[c] for c in group]) if all(c in col for c in group) else None

    p_WE = cols(["ee_x", "ee_y", "ee_z"])
    kw = dict(
        times=t,
        q_sim=q,
        p_WE=p_WE,
        ref_W=cols(["ref_x", "ref_y", "ref_z"]),
        f_W=cols(["fx", "fy", "fz"]) if p_WE is not None else None,
    )
    if kw["f_W"] is not None:
        kw["force_des"] = float(cfg["force_des"]) if cfg.get("force_des") else None
        if "f_n" in col:
            kw["overlay"] = _default_overlay(q, col["f_n"], "normal force")
    if cfg.get("goal") is not None:
        from uvms.control.task import ContactGoal

        normal = cfg.get("normal_W") or ContactGoal.__dataclass_fields__["normal_W"].default
        kw["plane"] = (cfg["goal"], normal)
    parts = [
        model.name,
        f"replay of {cfg['run']}" if cfg.get("command") == "replay" and cfg.get("run") else None,
        cfg.get("strategy"),
        f"goal {list(cfg['goal'])} m" if cfg.get("goal") is not None else None,
        f"Ke {cfg['stiffness']:g} N/m" if cfg.get("stiffness") else None,
        f"F_des {cfg['force_des']:g} N" if cfg.get("force_des") else None,
    ]
    kw["title"] = ", ".join(str(p) for p in parts if p) + note
    return kw


def _pose_rows(q, tag: str = ""):
    """Overlay rows of the vehicle's depth, roll and pitch (ZYX, deg) along ``q`` (n, >= 7); NaN
    where ``q`` is."""
    ok = np.isfinite(q[:, :7]).all(axis=1)
    rpy = np.full((len(q), 3), np.nan)
    if ok.any():
        rpy[ok] = np.degrees(rpy_from_quat(q[ok, 3:7]))
    return [
        (f"depth z{tag}", "m", q[:, 2], 2),
        (f"roll{tag}", "deg", rpy[:, 0], 1),
        (f"pitch{tag}", "deg", rpy[:, 1], 1),
    ]


def _default_overlay(q, force, label):
    return [(label, "N", force, 1)] + _pose_rows(q)


def resample_q(t_src, q_src, t) -> np.ndarray:
    """Poses ``q_src`` (m, 7 or more: ``[p, quaternion x y z w, joints...]``) sampled at ``t_src``,
    at the times ``t``: positions and joints linearly, quaternions by the same interpolation after
    aligning their signs, then normalised; NaN outside ``t_src``'s span. For putting a recording
    (e.g. a replay's mocap, as ``q_ghost``) on a simulation's time grid."""
    t_src = np.asarray(t_src, dtype=float)
    Q = np.array(q_src, dtype=float)
    if Q.ndim != 2 or Q.shape[1] < 7 or len(Q) != len(t_src):
        raise ConfigError(f"q_src: expected shape ({len(t_src)}, >= 7) matching t_src, got {Q.shape}")
    if len(t_src) > 1 and not (np.diff(t_src) > 0).all():
        raise ConfigError("t_src: expected strictly increasing times")
    qq = Q[:, 3:7]
    for k in range(1, len(qq)):  # one hemisphere, so the interpolation takes the short way
        if qq[k] @ qq[k - 1] < 0:
            qq[k] = -qq[k]
    t = np.asarray(t, dtype=float)
    out = np.column_stack([np.interp(t, t_src, Q[:, i], left=np.nan, right=np.nan) for i in range(Q.shape[1])])
    out[:, 3:7] /= np.linalg.norm(out[:, 3:7], axis=1, keepdims=True)
    return out


def _ghost(path: Path, t: np.ndarray, model) -> np.ndarray:
    """The ghost pose of ``ghost.csv`` at the run's times (:func:`resample_q`)."""
    from uvms.extras import require

    with require("studies", "a ghost pose (ghost.csv)"):
        import pandas as pd

    try:
        g = pd.read_csv(path)
    except Exception as exc:  # noqa: BLE001
        raise ConfigError(f"RUN_DIR: cannot read {path}: {exc}") from None
    cols = ["x", "y", "z", "qx", "qy", "qz", "qw"]
    jcols = [f"q_{j}" for j in model.joint_names]
    if not all(c in g.columns for c in ["t"] + cols):
        raise ConfigError(f"RUN_DIR: {path} needs columns t, {', '.join(cols)}")
    if all(c in g.columns for c in jcols):
        cols = cols + jcols
    try:
        return resample_q(g["t"].to_numpy(dtype=float), g[cols].to_numpy(dtype=float), t)
    except (ValueError, TypeError) as exc:  # ConfigError, or a cell that is not a number
        raise ConfigError(f"RUN_DIR: {path}: {str(exc).splitlines()[0]}") from None


def write_animation(run_dir, out=None) -> tuple[Path, int]:
    """Write the animation of a run folder; returns the path (default ``RUN_DIR/animation.html``)
    and its size in bytes. The file is written beside its place and moved in complete."""
    from uvms.files import FolderLock, atomic_write_text, read_manifest, record_in_manifest

    model, kw = load_run(run_dir)
    out = Path(out) if out is not None else Path(run_dir) / "animation.html"
    text = animation_html(model, **kw)
    # into a uvms output folder (the default): under its lock, and recorded in its run.json, so the
    # manifest stays true and a rerun of the run replaces the animation with its own files
    inside = out.resolve().parent == Path(run_dir).resolve() and read_manifest(run_dir) is not None
    lock = FolderLock(run_dir, "RUN_DIR") if inside else None
    try:
        atomic_write_text(out, text)  # a temporary file beside it, moved in complete
        if inside:
            record_in_manifest(run_dir, out)
    except OSError as exc:
        raise ConfigError(f"-o: cannot write {out}: {exc.strerror or exc}") from None
    finally:
        if lock is not None:
            lock.release()
    return out, len(text.encode())
