"""The frozen description of a UVMS: rigid-body tree, hydrodynamics, restoring terms, actuation.

A :class:`Model` is immutable, like Pinocchio's ``Model``; scratch space lives in a separate
:class:`~uvms.dynamics.Data` made by :meth:`Model.create_data`. Variants (hydrodynamic terms
switched off, a perturbed estimate for a controller, an ambient current) are new models.

Layout (Pinocchio free-flyer convention):

* ``q = [p_WB (3, NED), quaternion of R_WB (x, y, z, w), 6 joint angles]``, ``nq = 13``;
* ``v = [v_B (3), omega_B (3), 6 joint rates]`` in the vehicle body frame B (FRD), ``nv = 12``;
* ``tau`` has the layout of ``v``.

Body 0 is the vehicle; bodies 1..6 are the arm links, each carried by one revolute joint.
"""
from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import ValidationError

from uvms.errors import ModelError
from uvms.model.schema import ModelFile

BUILTIN_MODELS = {"nessie-hdt": "nessie_hdt.yaml"}


def rpy_to_matrix(rpy) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed axes x, y, z) to a rotation matrix."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rpy(R: np.ndarray) -> tuple[float, float, float]:
    p = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    if abs(math.cos(p)) > 1e-9:
        r = math.atan2(R[2, 1], R[2, 2])
        y = math.atan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put everything in yaw
        r = 0.0
        y = math.atan2(-R[0, 1], R[1, 1])
    return r, p, y


def _ro(a, dtype=float) -> np.ndarray:
    a = np.array(a, dtype=dtype)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class HydroFlags:
    """Which hydrodynamic and dissipative terms are on. Each can be switched off for ablations."""

    added_mass: bool = True
    damping: bool = True
    lift: bool = True
    restoring: bool = True
    joint_friction: bool = True


@dataclass(frozen=True, eq=False)
class Model:
    """Frozen UVMS description. Build it with :func:`uvms.load_model`."""

    name: str
    source_path: str
    body_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    parent: np.ndarray  # (nb,) int, -1 for the vehicle
    R_parent: np.ndarray  # (nb, 3, 3) joint frame in parent body frame (at q = 0)
    p_parent: np.ndarray  # (nb, 3)
    axis: np.ndarray  # (nb, 3) joint axis in the joint frame (row 0 unused)
    mass: np.ndarray  # (nb,)
    com: np.ndarray  # (nb, 3) centre of gravity in the body frame
    inertia_com: np.ndarray  # (nb, 3, 3) rotational inertia about the centre of gravity
    volume: np.ndarray  # (nb,) displaced volume, m^3
    cob: np.ndarray  # (nb, 3) centre of buoyancy in the body frame
    R_hydro: np.ndarray  # (nb, 3, 3) hydrodynamic frame in the body frame
    p_hydro: np.ndarray  # (nb, 3)
    added_mass_h: np.ndarray  # (nb, 6, 6) M_A in the hydrodynamic frame
    linear_damping: np.ndarray  # (nb, 6), in the hydrodynamic frame
    quadratic_damping: np.ndarray  # (nb, 6)
    lift_coefficient: np.ndarray  # (nb,)
    center_of_pressure: np.ndarray  # (nb, 3) in the hydrodynamic frame
    ee_body: int
    R_ee: np.ndarray  # end-effector frame in its body frame
    p_ee: np.ndarray
    lower: np.ndarray  # (6,) arm joint position limits, rad
    upper: np.ndarray
    velocity_limit: np.ndarray  # (6,) rad/s
    effort_limit: np.ndarray  # (6,) N m
    vehicle_force_limits: np.ndarray  # (6,) N, N m
    joint_friction: np.ndarray  # (6,) N m s/rad
    joint_stop_stiffness: float
    joint_stop_damping: float
    speed_governor_time_constant: float
    gravity: float
    water_density: float
    current_W: np.ndarray  # (3,) m/s, NED
    flags: HydroFlags = field(default_factory=HydroFlags)
    sources: dict = field(default_factory=dict, repr=False)

    # ------------------------------------------------------------------ sizes
    @property
    def nb(self) -> int:
        return len(self.body_names)

    @property
    def nq(self) -> int:
        return 7 + self.nj

    @property
    def nv(self) -> int:
        return 6 + self.nj

    @property
    def nj(self) -> int:
        return len(self.joint_names)

    @property
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Arm joint position limits ``(lower, upper)`` in rad."""
        return self.lower.copy(), self.upper.copy()

    @property
    def arm_length(self) -> float:
        """Extended length of the arm: sum of the link lengths from the base to the tool point, m."""
        return float(sum(np.linalg.norm(self.p_parent[i]) for i in range(2, self.nb)) + np.linalg.norm(self.p_ee))

    @property
    def arm_base_B(self) -> np.ndarray:
        """Position of the arm base (first joint) in the vehicle frame, m."""
        return self.p_parent[1].copy()

    # ------------------------------------------------------------------ states
    def neutral(self) -> np.ndarray:
        """Vehicle at the world origin, level, arm joints at zero."""
        q = np.zeros(self.nq)
        q[6] = 1.0
        return q

    def create_data(self):
        from uvms.dynamics.data import Data

        return Data(self)

    # ------------------------------------------------------------------ variants
    def replace(self, **changes: Any) -> "Model":
        return dataclasses.replace(self, **changes)

    def with_hydrodynamics(
        self,
        added_mass: bool | None = None,
        damping: bool | None = None,
        lift: bool | None = None,
        restoring: bool | None = None,
        joint_friction: bool | None = None,
    ) -> "Model":
        """A copy with some hydrodynamic or dissipative terms switched off (or back on).

        ``restoring=False`` removes gravity and buoyancy both.
        """
        f = self.flags
        new = HydroFlags(
            added_mass=f.added_mass if added_mass is None else bool(added_mass),
            damping=f.damping if damping is None else bool(damping),
            lift=f.lift if lift is None else bool(lift),
            restoring=f.restoring if restoring is None else bool(restoring),
            joint_friction=f.joint_friction if joint_friction is None else bool(joint_friction),
        )
        return self.replace(flags=new)

    def with_current(self, current_W) -> "Model":
        """A copy in a constant ambient current ``current_W`` (m/s, NED world frame)."""
        c = np.asarray(current_W, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ModelError(f"current_W: expected 3 finite numbers in m/s, got {current_W!r}")
        return self.replace(current_W=_ro(c))

    def perturbed(
        self,
        mass_scale: float = 1.0,
        added_mass_scale: float = 1.0,
        damping_scale: float = 1.0,
        lift_scale: float = 1.0,
        volume_scale: float = 1.0,
    ) -> "Model":
        """A copy with scaled parameters, for a controller's estimated model."""
        for k, s in dict(mass_scale=mass_scale, added_mass_scale=added_mass_scale,
                         damping_scale=damping_scale, lift_scale=lift_scale,
                         volume_scale=volume_scale).items():
            if not (np.isfinite(s) and s > 0):
                raise ModelError(f"{k}: expected a positive finite scale factor, got {s!r}")
        return self.replace(
            mass=_ro(self.mass * mass_scale),
            inertia_com=_ro(self.inertia_com * mass_scale),
            added_mass_h=_ro(self.added_mass_h * added_mass_scale),
            linear_damping=_ro(self.linear_damping * damping_scale),
            quadratic_damping=_ro(self.quadratic_damping * damping_scale),
            lift_coefficient=_ro(self.lift_coefficient * lift_scale),
            volume=_ro(self.volume * volume_scale),
        )

    # ------------------------------------------------------------------ export
    def to_urdf(self) -> str:
        """URDF of the rigid-body tree: root link = vehicle, tool link named ``end_effector``."""
        lines = ['<?xml version="1.0"?>', f'<robot name="{self.name.replace("-", "_")}">']

        def inertial(i: int) -> list[str]:
            I = self.inertia_com[i]
            c = self.com[i]
            return [
                "    <inertial>",
                f'      <origin xyz="{c[0]:.17g} {c[1]:.17g} {c[2]:.17g}" rpy="0 0 0"/>',
                f'      <mass value="{self.mass[i]:.17g}"/>',
                f'      <inertia ixx="{I[0,0]:.17g}" ixy="{I[0,1]:.17g}" ixz="{I[0,2]:.17g}" '
                f'iyy="{I[1,1]:.17g}" iyz="{I[1,2]:.17g}" izz="{I[2,2]:.17g}"/>',
                "    </inertial>",
            ]

        lines += [f'  <link name="{self.body_names[0]}">', *inertial(0), "  </link>"]
        for i in range(1, self.nb):
            j = i - 1
            p = self.p_parent[i]
            r = matrix_to_rpy(self.R_parent[i])
            a = self.axis[i]
            lines += [
                f'  <joint name="{self.joint_names[j]}" type="revolute">',
                f'    <parent link="{self.body_names[int(self.parent[i])]}"/>',
                f'    <child link="{self.body_names[i]}"/>',
                f'    <origin xyz="{p[0]:.17g} {p[1]:.17g} {p[2]:.17g}" rpy="{r[0]:.17g} {r[1]:.17g} {r[2]:.17g}"/>',
                f'    <axis xyz="{a[0]:.17g} {a[1]:.17g} {a[2]:.17g}"/>',
                f'    <limit lower="{self.lower[j]:.17g}" upper="{self.upper[j]:.17g}" '
                f'effort="{self.effort_limit[j]:.17g}" velocity="{self.velocity_limit[j]:.17g}"/>',
                "  </joint>",
                f'  <link name="{self.body_names[i]}">',
                *inertial(i),
                "  </link>",
            ]
        p, r = self.p_ee, matrix_to_rpy(self.R_ee)
        lines += [
            '  <joint name="end_effector_joint" type="fixed">',
            f'    <parent link="{self.body_names[self.ee_body]}"/>',
            '    <child link="end_effector"/>',
            f'    <origin xyz="{p[0]:.17g} {p[1]:.17g} {p[2]:.17g}" rpy="{r[0]:.17g} {r[1]:.17g} {r[2]:.17g}"/>',
            "  </joint>",
            '  <link name="end_effector"/>',
            "</robot>",
        ]
        return "\n".join(lines) + "\n"

    def describe(self) -> str:
        return (
            f"model {self.name!r}: {self.nb} bodies, nq={self.nq}, nv={self.nv}, "
            f"dry mass {self.mass.sum():.1f} kg, displaced {self.water_density * self.volume.sum():.1f} kg, "
            f"arm length {self.arm_length:.2f} m"
        )


# ---------------------------------------------------------------------- loading
def _resolve(name_or_path: str | Path) -> Path:
    s = str(name_or_path)
    if s in BUILTIN_MODELS:
        return Path(str(resources.files("uvms.model") / "data" / BUILTIN_MODELS[s]))
    p = Path(s)
    if not p.exists():
        raise ModelError(
            f"{s}: no such model file, and not a built-in model (built-in: {', '.join(BUILTIN_MODELS)})"
        )
    return p


def _fmt_pydantic(path: Path, err: ValidationError) -> str:
    msgs = []
    short: dict[str, list[int]] = {}  # a too-short fixed-length list reports each missing index
    for e in err.errors():
        if e["type"] == "missing" and e["loc"] and isinstance(e["loc"][-1], int):
            short.setdefault(".".join(str(x) for x in e["loc"][:-1]), []).append(e["loc"][-1])
    for loc, idx in short.items():
        msgs.append(f"{path}: key '{loc}': expected a list of {max(idx) + 1} numbers, got {min(idx)}")
    for e in err.errors():
        loc = ".".join(str(x) for x in e["loc"])
        kind = e["type"]
        if kind == "missing" and e["loc"] and isinstance(e["loc"][-1], int):
            continue
        if kind == "missing":
            msgs.append(f"{path}: key '{loc}' is missing")
        elif kind == "extra_forbidden":
            msgs.append(f"{path}: unknown key '{loc}'")
        else:
            msgs.append(f"{path}: key '{loc}': {e['msg']}")
    return "; ".join(msgs)


def _floats(urdf_path: Path, where: str, text, n: int, finite: bool = True) -> list[float]:
    """``n`` numbers of a URDF attribute, or a ModelError naming the file and the element."""
    try:
        vals = [float(x) for x in text.split()]
    except (AttributeError, ValueError):
        vals = []
    if len(vals) != n or (finite and not all(math.isfinite(x) for x in vals)):
        raise ModelError(f"{urdf_path}: {where}: expected {n} finite number{'s' if n > 1 else ''}, got {text!r}")
    return vals


def _parse_urdf(urdf_path: Path):
    try:
        tree = ET.parse(urdf_path)
    except (ET.ParseError, OSError) as exc:
        raise ModelError(f"{urdf_path}: cannot parse URDF: {exc}") from None
    root = tree.getroot()
    links = {}
    for link in root.findall("link"):
        name = link.get("name")
        inertial = link.find("inertial")
        if inertial is None:
            links[name] = None
            continue
        org = inertial.find("origin")
        xyz = _floats(urdf_path, f"link '{name}': inertial origin xyz", org.get("xyz", "0 0 0") if org is not None else "0 0 0", 3)
        rpy = _floats(urdf_path, f"link '{name}': inertial origin rpy", org.get("rpy", "0 0 0") if org is not None else "0 0 0", 3)
        m_el = inertial.find("mass")
        i_el = inertial.find("inertia")
        if m_el is None or i_el is None:
            raise ModelError(f"{urdf_path}: link '{name}': <inertial> needs <mass> and <inertia>")
        m = _floats(urdf_path, f"link '{name}': mass value (kg)", m_el.get("value"), 1)[0]
        g = {k: _floats(urdf_path, f"link '{name}': inertia {k}", i_el.get(k, "0"), 1)[0]
             for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        I = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]], [g["ixz"], g["iyz"], g["izz"]]])
        R = rpy_to_matrix(rpy)
        links[name] = (m, np.array(xyz), R @ I @ R.T)
    joints = []
    for j in root.findall("joint"):
        org = j.find("origin")
        jn = f"joint '{j.get('name')}'"
        xyz = _floats(urdf_path, f"{jn}: origin xyz", org.get("xyz", "0 0 0") if org is not None else "0 0 0", 3)
        rpy = _floats(urdf_path, f"{jn}: origin rpy", org.get("rpy", "0 0 0") if org is not None else "0 0 0", 3)
        ax = j.find("axis")
        axis = _floats(urdf_path, f"{jn}: axis xyz", ax.get("xyz", "1 0 0") if ax is not None else "1 0 0", 3)
        lim = j.find("limit")
        joints.append(
            dict(
                name=j.get("name"),
                type=j.get("type"),
                parent=j.find("parent").get("link"),
                child=j.find("child").get("link"),
                xyz=np.array(xyz),
                R=rpy_to_matrix(rpy),
                axis=np.array(axis),
                limit=None if lim is None else {k: _floats(urdf_path, f"{jn}: limit {k}", lim.get(k, "nan"), 1, finite=False)[0]
                                                for k in ("lower", "upper", "velocity", "effort")},
            )
        )
    return root.get("name"), links, joints


def load_model(name_or_path: str | Path = "nessie-hdt") -> Model:
    """Load a built-in model by name (``"nessie-hdt"``) or a model YAML file by path.

    Raises
    ------
    ModelError
        Naming the file, the key and what was expected.
    """
    path = _resolve(name_or_path)
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ModelError(f"{path}: not valid YAML: {exc}") from None
    if not isinstance(raw, dict):
        raise ModelError(f"{path}: expected a mapping at the top level, got {type(raw).__name__}")
    try:
        mf = ModelFile.model_validate(raw)
    except ValidationError as exc:
        raise ModelError(_fmt_pydantic(path, exc)) from None

    urdf_path = (path.parent / mf.urdf).resolve()
    if not urdf_path.exists():
        raise ModelError(f"{path}: key 'urdf': file {urdf_path} does not exist")
    _, links, joints = _parse_urdf(urdf_path)

    # walk the chain from the root link
    children = {j["parent"]: [] for j in joints}
    for j in joints:
        children.setdefault(j["parent"], []).append(j)
    child_links = {j["child"] for j in joints}
    roots = [n for n in links if n not in child_links]
    if len(roots) != 1:
        raise ModelError(f"{urdf_path}: expected one root link (the vehicle), found {roots}")
    root = roots[0]
    body_names, joint_names, parent, Rp, pp, axis = [root], [], [-1], [np.eye(3)], [np.zeros(3)], [np.zeros(3)]
    limits = []
    ee = None
    stack = [(root, 0)]
    while stack:
        lname, idx = stack.pop()
        for j in children.get(lname, []):
            if j["type"] == "revolute":
                a = j["axis"]
                n = np.linalg.norm(a)
                if n == 0:
                    raise ModelError(f"{urdf_path}: joint '{j['name']}': axis must be non-zero")
                body_names.append(j["child"])
                joint_names.append(j["name"])
                parent.append(idx)
                Rp.append(j["R"])
                pp.append(j["xyz"])
                axis.append(a / n)
                lim = j["limit"]
                if lim is None or not all(np.isfinite([lim["lower"], lim["upper"], lim["velocity"]])):
                    raise ModelError(
                        f"{urdf_path}: joint '{j['name']}': expected <limit lower upper velocity effort>"
                    )
                if not lim["lower"] < lim["upper"]:
                    raise ModelError(f"{urdf_path}: joint '{j['name']}': expected lower < upper limit")
                if not lim["velocity"] > 0:
                    raise ModelError(f"{urdf_path}: joint '{j['name']}': expected a positive velocity limit")
                limits.append(lim)
                stack.append((j["child"], len(body_names) - 1))
            elif j["type"] == "fixed" and j["child"] == mf.end_effector_frame:
                ee = (idx, j["R"], j["xyz"])
            else:
                raise ModelError(
                    f"{urdf_path}: joint '{j['name']}': only revolute joints and the fixed "
                    f"'{mf.end_effector_frame}' joint are supported, got type '{j['type']}'"
                )
    if ee is None:
        raise ModelError(f"{path}: key 'end_effector_frame': no fixed joint to a link named '{mf.end_effector_frame}' in {urdf_path}")
    if sorted(parent[1:]) != list(range(len(body_names) - 1)):
        raise ModelError(f"{urdf_path}: expected a serial chain from the vehicle to the end-effector")

    nb = len(body_names)
    mass, com, Icom = np.zeros(nb), np.zeros((nb, 3)), np.zeros((nb, 3, 3))
    for i, n in enumerate(body_names):
        li = links.get(n)
        if li is None:
            raise ModelError(f"{urdf_path}: link '{n}': expected an <inertial> block")
        m, c, I = li
        if not m > 0:
            raise ModelError(f"{urdf_path}: link '{n}': mass: expected a positive mass in kg, got {m}")
        w = np.linalg.eigvalsh(I)
        if w.min() <= 0:
            raise ModelError(
                f"{urdf_path}: link '{n}': inertia: expected a positive-definite inertia matrix, "
                f"smallest eigenvalue {w.min():.4g}"
            )
        if w.max() > w.sum() - w.max() + 1e-12:
            raise ModelError(f"{urdf_path}: link '{n}': inertia: violates the triangle inequality")
        mass[i], com[i], Icom[i] = m, c, I

    missing = [n for n in body_names if n not in mf.bodies]
    unknown = [n for n in mf.bodies if n not in body_names]
    if missing:
        raise ModelError(f"{path}: key 'bodies': missing hydrodynamics for link(s) {missing}")
    if unknown:
        raise ModelError(f"{path}: key 'bodies': unknown link(s) {unknown}; the URDF has {body_names}")
    nj = nb - 1
    act = mf.actuation
    if len(act.joint_friction.value) != nj:
        raise ModelError(
            f"{path}: key 'actuation.joint_friction': expected {nj} values (one per arm joint), "
            f"got {len(act.joint_friction.value)}"
        )

    vol, cob, Rh, ph, MA, Dl, Dq, cl, cp = (np.zeros(nb), np.zeros((nb, 3)), np.zeros((nb, 3, 3)), np.zeros((nb, 3)),
                                            np.zeros((nb, 6, 6)), np.zeros((nb, 6)), np.zeros((nb, 6)), np.zeros(nb),
                                            np.zeros((nb, 3)))
    sources = {}
    for i, n in enumerate(body_names):
        b = mf.bodies[n]
        vol[i] = b.volume.value
        cob[i] = b.center_of_buoyancy.value
        Rh[i] = rpy_to_matrix(b.hydro_frame.value.rpy)
        ph[i] = b.hydro_frame.value.xyz
        a = np.asarray(b.added_mass.value, dtype=float)
        MA[i] = np.diag(a) if a.shape == (6,) else a
        Dl[i] = b.linear_damping.value
        Dq[i] = b.quadratic_damping.value
        cl[i] = b.lift.value.coefficient
        cp[i] = b.lift.value.center_of_pressure
        sources[n] = {k: getattr(b, k).source for k in type(b).model_fields}

    return Model(
        name=mf.name,
        source_path=str(path),
        body_names=tuple(body_names),
        joint_names=tuple(joint_names),
        parent=_ro(parent, dtype=np.int64),
        R_parent=_ro(np.array(Rp)),
        p_parent=_ro(np.array(pp)),
        axis=_ro(np.array(axis)),
        mass=_ro(mass),
        com=_ro(com),
        inertia_com=_ro(Icom),
        volume=_ro(vol),
        cob=_ro(cob),
        R_hydro=_ro(Rh),
        p_hydro=_ro(ph),
        added_mass_h=_ro(MA),
        linear_damping=_ro(Dl),
        quadratic_damping=_ro(Dq),
        lift_coefficient=_ro(cl),
        center_of_pressure=_ro(cp),
        ee_body=int(ee[0]),
        R_ee=_ro(ee[1]),
        p_ee=_ro(ee[2]),
        lower=_ro([l["lower"] for l in limits]),
        upper=_ro([l["upper"] for l in limits]),
        velocity_limit=_ro([l["velocity"] for l in limits]),
        effort_limit=_ro([l["effort"] for l in limits]),
        vehicle_force_limits=_ro(act.vehicle_force_limits.value),
        joint_friction=_ro(act.joint_friction.value),
        joint_stop_stiffness=float(act.joint_stop_stiffness.value),
        joint_stop_damping=float(act.joint_stop_damping.value),
        speed_governor_time_constant=float(act.speed_governor_time_constant.value),
        gravity=float(mf.environment.gravity.value),
        water_density=float(mf.environment.water_density.value),
        current_W=_ro(mf.environment.current_W.value),
        sources=sources,
    )
