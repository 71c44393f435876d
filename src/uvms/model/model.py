"""The frozen description of a UVMS: rigid-body tree, hydrodynamics, restoring terms, actuation.

A :class:`Model` is immutable, like Pinocchio's ``Model``; scratch space lives in a separate
:class:`~uvms.dynamics.Data` made by :meth:`Model.create_data`. Variants (hydrodynamic terms
switched off, a perturbed estimate for a controller, an ambient current) are new models.

The rigid-body tree comes from a URDF, parsed by Pinocchio with a free-flyer root: the root
link is the vehicle; revolute, continuous and prismatic joints make bodies; fixed joints are
merged into their parent body (inertia lumped) and their child links stay as named frames;
any tree (branches such as two jaws) is allowed. Layout (Pinocchio's free-flyer convention):

* ``q = [p_WB (3, NED), quaternion of R_WB (x, y, z, w), one coordinate per joint]``,
  ``nq = 7 + nj`` (a continuous joint has one angle here; Pinocchio stores cos and sin);
* ``v = [v_B (3), omega_B (3), one rate per joint]`` in the vehicle body frame B (FRD),
  ``nv = 6 + nj``; ``tau`` has the layout of ``v``.

Joints are in Pinocchio's order for the URDF (``model.joint_names``); body ``i >= 1`` is
carried by joint ``body_joint_names[i - 1]``, which is joint ``i - 1`` of ``joint_names``
unless the model has mimic joints: a mimic follower has no coordinate, its body moves with
``q = body_multiplier[i] q[7 + body_coord[i]] + body_offset[i]``. A model file (YAML) adds
the water to a URDF: per-link hydrodynamics keyed by link name, ballast, the vehicle's
actuation, the end-effector frame.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from uvms.errors import ModelError, format_validation_error
from uvms.files import read_yaml
from uvms.model import DEFAULT_MODEL
from uvms.model.collision import read_shapes
from uvms.model.schema import ModelFile
from uvms.model.urdf import (
    Description,
    attach,
    captured_stderr,
    frd_root,
    joint_axis,
    lock_joints,
    mimic_of,
    one_line,
    path_list,
    read_description,
    set_inertials,
    xacro_arg_dict,
)
from uvms.rotations import matrix_from_rpy, rpy_from_matrix

JOINT_TYPES = ("revolute", "continuous", "prismatic")


# URDF rpy <-> rotation matrix: the one attitude module (URDF's rpy is Fossen's R = Rz Ry Rx)
rpy_to_matrix = matrix_from_rpy
matrix_to_rpy = rpy_from_matrix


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
    """Frozen UVMS description. Build it with :func:`uvms.load_model`.

    Per body (``nb``): the rigid-body tree and restoring terms; per hydrodynamic element
    (``ne``, one per URDF link that has hydrodynamics, attached to the body the link was
    merged into): added mass, damping and lift in the element's hydrodynamic frame; per joint
    (``nj``): limits and friction; per frame (every URDF link): its body and placement.
    """

    name: str
    source_path: str
    urdf_path: str
    body_names: tuple[str, ...]  # the URDF link of each body (body 0: the vehicle)
    joint_names: tuple[str, ...]  # the coordinates' joints, Pinocchio's order (mimic followers not among them)
    joint_types: tuple[str, ...]  # 'revolute' | 'continuous' | 'prismatic'
    parent: np.ndarray  # (nb,) int, -1 for the vehicle
    jtype: np.ndarray  # (nb,) int, kernels' code: 0 rotation, 1 translation (row 0 unused)
    R_parent: np.ndarray  # (nb, 3, 3) joint frame in parent body frame (at q = 0)
    p_parent: np.ndarray  # (nb, 3)
    axis: np.ndarray  # (nb, 3) unit joint axis in the joint frame (row 0 unused)
    mass: np.ndarray  # (nb,) merged links and ballast included
    com: np.ndarray  # (nb, 3) centre of gravity in the body frame
    inertia_com: np.ndarray  # (nb, 3, 3) rotational inertia about the centre of gravity
    volume: np.ndarray  # (nb,) displaced volume, m^3 (links and ballast)
    cob: np.ndarray  # (nb, 3) centre of buoyancy in the body frame
    element_body: np.ndarray  # (ne,) int, body of each hydrodynamic element (sorted)
    element_link: tuple[str, ...]  # (ne,) URDF link of each element
    R_hydro: np.ndarray  # (ne, 3, 3) hydrodynamic frame in the body frame
    p_hydro: np.ndarray  # (ne, 3)
    added_mass_h: np.ndarray  # (ne, 6, 6) M_A in the hydrodynamic frame
    linear_damping: np.ndarray  # (ne, 6), in the hydrodynamic frame
    quadratic_damping: np.ndarray  # (ne, 6)
    lift_coefficient: np.ndarray  # (ne,)
    center_of_pressure: np.ndarray  # (ne, 3) in the hydrodynamic frame
    frame_names: tuple[str, ...]  # every URDF link, in Pinocchio's order
    frame_body: np.ndarray  # (nf,) int
    frame_R: np.ndarray  # (nf, 3, 3) frame in its body frame
    frame_p: np.ndarray  # (nf, 3)
    ee_frame: str
    lower: np.ndarray  # (nj,) joint position limits, rad or m (-inf, inf: continuous)
    upper: np.ndarray
    velocity_limit: np.ndarray  # (nj,) rad/s or m/s (inf where the URDF gives none)
    effort_limit: np.ndarray  # (nj,) N m or N (inf where the URDF gives none)
    vehicle_force_limits: np.ndarray  # (6,) N, N m
    joint_friction: np.ndarray  # (nj,) N m s/rad or N s/m
    joint_stop_stiffness: float
    joint_stop_damping: float
    speed_governor_time_constant: float
    gravity: float
    water_density: float
    current_W: np.ndarray  # (3,) m/s, NED
    sea: Any = None  # uvms.dynamics.sea.Sea: the surface, waves, current profile and variation; None: still water, the default surface
    thrusters: tuple = ()  # schema.Thruster entries (body frame), empty when not modelled
    thruster_response: Any = None  # schema.ThrusterResponse (cutoff_hz, delay_s); None: the file has none
    # (the thrusters then give their command at once: uvms.control.allocation.thruster_set)
    sensors: Any = None  # schema.Sensors of the model file's sensors: block (docs/sensing.md); None: none given
    scenario: Any = None  # schema.ScenarioBlock (postures, hull, scenario defaults); None: the file has none
    flags: HydroFlags = field(default_factory=HydroFlags)
    sources: dict = field(default_factory=dict, repr=False)
    notes: tuple[str, ...] = ()  # what the loader assumed (links without hydrodynamics, ...)
    kinematic_only: bool = False  # a description without inertials: kinematics only
    locked_joints: dict = field(default_factory=dict)  # joint -> the value it is locked at (now fixed)
    # per body i >= 1: its joint (mimic followers included) and how the coordinates move it,
    # q_body = body_multiplier q[7 + body_coord] + body_offset (1, own coordinate, 0 but for mimics)
    body_joint_names: tuple[str, ...] = ()
    body_joint_types: tuple[str, ...] = ()
    body_coord: np.ndarray | None = None  # (nb,) int, index into joint_names (-1 for the vehicle)
    body_multiplier: np.ndarray | None = None  # (nb,)
    body_offset: np.ndarray | None = None  # (nb,)
    mimics: dict = field(default_factory=dict)  # follower joint -> (its root leader, multiplier, offset)
    # every link's collision shape (uvms.model.collision.CollisionShape), on the bodies: whole-body contact
    collision: tuple = ()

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

    @functools.cached_property
    def _ee_index(self) -> int:
        return self.frame_names.index(self.ee_frame)

    @property
    def ee_body(self) -> int:
        """Body that carries the end-effector frame."""
        return int(self.frame_body[self._ee_index])

    @property
    def R_ee(self) -> np.ndarray:
        """Orientation of the end-effector frame in its body frame."""
        return self.frame_R[self._ee_index]

    @property
    def p_ee(self) -> np.ndarray:
        """Position of the end-effector frame in its body frame, m."""
        return self.frame_p[self._ee_index]

    @property
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Arm joint position limits ``(lower, upper)`` in rad (m for prismatic joints)."""
        return self.lower.copy(), self.upper.copy()

    def chain(self, frame: str | None = None) -> list[int]:
        """Bodies from the vehicle's first child down to the body of ``frame`` (default: the
        end-effector), in order."""
        b = int(self.frame_body[self._frame_index(frame or self.ee_frame)])
        out = []
        while b > 0:
            out.append(b)
            b = int(self.parent[b])
        return out[::-1]

    @property
    def arm_length(self) -> float:
        """Extended length of the arm: sum of the link lengths from the base to the tool point, m."""
        ch = self.chain()
        return float(sum(np.linalg.norm(self.p_parent[i]) for i in ch[1:]) + np.linalg.norm(self.p_ee))

    @property
    def arm_base_B(self) -> np.ndarray:
        """Position of the arm base (first joint towards the end-effector) in the vehicle frame, m."""
        ch = self.chain()
        return self.p_parent[ch[0]].copy() if ch else np.zeros(3)

    def _frame_index(self, name: str) -> int:
        try:
            return self.frame_names.index(name)
        except ValueError:
            raise ValueError(
                f"name: no frame {name!r} in model {self.name!r}; frames: {', '.join(self.frame_names)}"
            ) from None

    @functools.cached_property
    def kernel(self):
        """The compiled kernels' parameters (:class:`uvms.dynamics.params.KernelModel`), built once."""
        from uvms.dynamics.params import kernel_model

        return kernel_model(self)

    def use_governor_gain(self, governor_gain) -> None:
        """Build :attr:`kernel` (unless built already) with ``governor_gain`` (nj, 1/s), the gain
        :func:`uvms.dynamics.params.kernel_model` computes from the mass matrix at the neutral
        configuration: a copy of it kept from an earlier computation (uvms.control.cache), so
        that no kernel is loaded to compute it again."""
        if "kernel" not in vars(self):
            from uvms.dynamics.params import kernel_model

            self.__dict__["kernel"] = kernel_model(self, governor_gain=governor_gain)  # (the cached property's slot)

    def require_dynamics(self, what: str = "dynamics") -> None:
        """ModelError (one line) when the model is kinematic only (its description has no inertials)."""
        if self.kinematic_only:
            raise ModelError(
                f"model {self.name!r}: {what} needs masses, and {Path(self.source_path).name} has no "
                f"<inertial> on any link: it loads for kinematics only (frame_pose, frame_jacobian, "
                f"animate); give the links inertials (the model file's 'inertials')"
            )

    # ------------------------------------------------------------------ states
    def neutral(self) -> np.ndarray:
        """Vehicle at the world origin, level, joints at zero (clipped into their limits)."""
        q = np.zeros(self.nq)
        q[6] = 1.0
        q[7:] = np.clip(0.0, self.lower, self.upper)
        return q

    def joint_middle(self) -> np.ndarray:
        """The middle of every joint's range (nj); 0 for a joint without limits (continuous)."""
        lo, hi = np.asarray(self.lower, dtype=float), np.asarray(self.upper, dtype=float)
        finite = np.isfinite(lo) & np.isfinite(hi)
        return np.where(finite, 0.5 * (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0)), 0.0)

    def scenario_value(self, key: str):
        """The value of ``key`` (``stowed_posture``, ``working_posture``, ``hull``, ``defaults``) in
        the model file's ``scenario:`` block (docs/model-files.md), or None where the file gives
        none."""
        entry = getattr(self.scenario, key, None) if self.scenario is not None else None
        return entry.value if entry is not None else None

    def rest_posture(self) -> np.ndarray:
        """A bent working posture of the arm (rad, nj): the model file's
        ``scenario.working_posture``, else the middle of every joint's range. What the demo and the
        benchmark hold the arm at."""
        q = self.scenario_value("working_posture")
        return np.array(q, dtype=float) if q is not None else self.joint_middle()

    def create_data(self):
        """A new workspace (:class:`uvms.dynamics.data.Data`) for this model's dynamics functions."""
        from uvms.dynamics.data import Data

        return Data(self)

    # ------------------------------------------------------------------ variants
    def replace(self, **changes: Any) -> Model:
        """A copy of the model with the fields in ``changes`` replaced (``dataclasses.replace``)."""
        return dataclasses.replace(self, **changes)

    def with_hydrodynamics(
        self,
        added_mass: bool | None = None,
        damping: bool | None = None,
        lift: bool | None = None,
        restoring: bool | None = None,
        joint_friction: bool | None = None,
    ) -> Model:
        """A copy with some hydrodynamic or dissipative terms switched off (or back on).

        ``restoring=False`` removes gravity and buoyancy both. :meth:`rigid` switches all off.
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

    def rigid(self) -> Model:
        """A copy with every water and dissipative term off: no added mass, damping, lift,
        gravity, buoyancy or joint friction; the rigid-body tree alone (Pinocchio's model)."""
        return self.with_hydrodynamics(
            added_mass=False, damping=False, lift=False, restoring=False, joint_friction=False
        )

    def with_current(self, current_W) -> Model:
        """A copy in a constant ambient current ``current_W`` (m/s, NED world frame)."""
        c = np.asarray(current_W, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ModelError(f"current_W: expected 3 finite numbers in m/s, got {current_W!r}")
        return self.replace(current_W=_ro(c))

    def with_sea(self, sea) -> Model:
        """A copy in ``sea`` (a :class:`uvms.dynamics.sea.Sea`: the surface, waves, the current's
        profile and slow variation; docs/sea.md), or in still water under the default surface
        (``None``)."""
        from uvms.dynamics.sea import Sea

        if sea is not None and not isinstance(sea, Sea):
            raise ModelError(f"sea: expected a uvms.dynamics.sea.Sea or None, got {type(sea).__name__}")
        return self.replace(sea=sea)

    @property
    def surface_z(self) -> float:
        """The sea surface's height, world NED z (m): a point's depth is its z minus this."""
        from uvms.dynamics.sea import DEFAULT_SURFACE_Z

        return float(self.sea.surface_z) if self.sea is not None else DEFAULT_SURFACE_Z

    def perturbed(
        self,
        mass_scale: float = 1.0,
        added_mass_scale: float = 1.0,
        damping_scale: float = 1.0,
        lift_scale: float = 1.0,
        volume_scale: float = 1.0,
    ) -> Model:
        """A copy with scaled parameters, for a controller's estimated model."""
        for k, s in dict(
            mass_scale=mass_scale,
            added_mass_scale=added_mass_scale,
            damping_scale=damping_scale,
            lift_scale=lift_scale,
            volume_scale=volume_scale,
        ).items():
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
        """URDF of the merged rigid-body tree: one link per body, each frame merged into a body
        (a fixed link of the source) as a massless link on a fixed joint, and the end-effector
        frame as a fixed link named ``end_effector``. Visuals and collision shapes are not kept."""
        lines = ['<?xml version="1.0"?>', f'<robot name="{self.name.replace("-", "_")}">']

        def g(x) -> str:
            return " ".join(f"{float(v):.17g}" for v in x)

        def inertial(i: int) -> list[str]:
            I = self.inertia_com[i]
            return [
                "    <inertial>",
                f'      <origin xyz="{g(self.com[i])}" rpy="0 0 0"/>',
                f'      <mass value="{self.mass[i]:.17g}"/>',
                f'      <inertia ixx="{I[0, 0]:.17g}" ixy="{I[0, 1]:.17g}" ixz="{I[0, 2]:.17g}" '
                f'iyy="{I[1, 1]:.17g}" iyz="{I[1, 2]:.17g}" izz="{I[2, 2]:.17g}"/>',
                "    </inertial>",
            ]

        lines += [f'  <link name="{self.body_names[0]}">', *inertial(0), "  </link>"]
        coord, mult, off = self.body_coord, self.body_multiplier, self.body_offset
        assert coord is not None and mult is not None and off is not None  # (a loaded model's)
        for i in range(1, self.nb):
            j, name = int(coord[i]), self.body_joint_names[i - 1]
            kind = self.body_joint_types[i - 1]
            m, o = float(mult[i]), float(off[i])
            # a mimic follower: the limits its leader's coordinate allows it (the intersection)
            lo, hi = sorted((m * self.lower[j] + o, m * self.upper[j] + o))
            eff, vel = _urdf_num(self.effort_limit[j]), _urdf_num(abs(m) * self.velocity_limit[j])
            lim = (
                f'    <limit effort="{eff}" velocity="{vel}"/>'
                if kind == "continuous" or not np.isfinite(lo + hi)
                else f'    <limit lower="{lo:.17g}" upper="{hi:.17g}" effort="{eff}" velocity="{vel}"/>'
            )
            if name in self.mimics:
                lim += f'\n    <mimic joint="{self.joint_names[j]}" multiplier="{m:.17g}" offset="{o:.17g}"/>'
            lines += [
                f'  <joint name="{name}" type="{kind}">',
                f'    <parent link="{self.body_names[int(self.parent[i])]}"/>',
                f'    <child link="{self.body_names[i]}"/>',
                f'    <origin xyz="{g(self.p_parent[i])}" rpy="{g(matrix_to_rpy(self.R_parent[i]))}"/>',
                f'    <axis xyz="{g(self.axis[i])}"/>',
                lim,
                "  </joint>",
                f'  <link name="{self.body_names[i]}">',
                *inertial(i),
                "  </link>",
            ]
        # the frames merged into the bodies (fixed links of the source URDF: a camera, a jaw, the
        # ballast), each a massless link on a fixed joint at its pose in its body (their inertia is
        # in the body's already), so that a model file naming them loads the exported URDF too
        taken = {*self.body_joint_names, "end_effector_joint"}
        for f, b, R, p in zip(self.frame_names, self.frame_body, self.frame_R, self.frame_p):
            if f in self.body_names or f == "end_effector":
                continue
            jn, k = f"{f}_fixed", 1
            while jn in taken:
                jn, k = f"{f}_fixed_{k}", k + 1
            taken.add(jn)
            lines += [
                f'  <joint name="{jn}" type="fixed">',
                f'    <parent link="{self.body_names[int(b)]}"/>',
                f'    <child link="{f}"/>',
                f'    <origin xyz="{g(p)}" rpy="{g(matrix_to_rpy(R))}"/>',
                "  </joint>",
                f'  <link name="{f}"/>',
            ]
        lines += [
            '  <joint name="end_effector_joint" type="fixed">',
            f'    <parent link="{self.body_names[self.ee_body]}"/>',
            '    <child link="end_effector"/>',
            f'    <origin xyz="{g(self.p_ee)}" rpy="{g(matrix_to_rpy(self.R_ee))}"/>',
            "  </joint>",
            '  <link name="end_effector"/>',
            "</robot>",
        ]
        return "\n".join(lines) + "\n"

    def describe(self) -> str:
        """A few lines on the model: sizes, joints, masses, and what the loader assumed."""
        joints = ", ".join(f"{n} ({t})" for n, t in zip(self.joint_names, self.joint_types)) or "none"
        lines = [
            f"model {self.name!r}: {self.nb} bodies, {len(self.frame_names)} frames, nq={self.nq}, nv={self.nv}, "
            f"dry mass {self.mass.sum():.2f} kg, displaced {self.water_density * self.volume.sum():.2f} kg, "
            f"arm length {self.arm_length:.2f} m, end-effector frame {self.ee_frame!r}",
            f"joints: {joints}",
        ]
        if self.mimics:
            lines.append(
                "mimic joints (not in q, v; q = multiplier q_leader + offset): "
                + ", ".join(
                    f"{f} = {m:.6g} {l} {'+' if o >= 0 else '-'} {abs(o):.6g}" for f, (l, m, o) in self.mimics.items()
                )
            )
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)


def _urdf_num(x: float) -> str:
    """A URDF limit value; 'no limit' (inf) is written as a very large number."""
    return f"{float(x):.17g}" if math.isfinite(x) else "1e300"


# ---------------------------------------------------------------------- loading
def builtin_models() -> dict[str, str]:
    """The built-in models, name -> file name: every model file shipped in ``uvms/model/data``,
    by the ``name:`` it declares (read once per process, without parsing the files)."""
    global _BUILTIN
    if _BUILTIN is None:
        found = {}
        for f in sorted(resources.files("uvms.model").joinpath("data").iterdir(), key=lambda f: f.name):
            if f.name.endswith(".yaml"):
                m = re.search(r"^name:\s*([^\s#]+)", f.read_text(encoding="utf-8"), re.MULTILINE)
                if m:
                    found[m.group(1).strip("\"'")] = f.name
        _BUILTIN = found
    return dict(_BUILTIN)


_BUILTIN: dict[str, str] | None = None


def recording_model(dataset: str) -> str:
    """The built-in model whose file names ``dataset`` among its ``recordings`` (the rig the data
    set was recorded on): the default model of ``uvms replay`` for it."""
    for name in builtin_models():
        raw = read_yaml(resolve_model_path(name), what="a model file", error=ModelError)
        entry = raw.get("recordings") if isinstance(raw, dict) else None
        if isinstance(entry, dict) and dataset in (entry.get("value") or ()):
            return name
    raise ModelError(
        f"no built-in model is the rig of the recordings {dataset!r} (a model file's "
        f"'recordings' key names them); give the model"
    )


def resolve_model_path(name_or_path: str | Path) -> Path:
    s = str(name_or_path)
    builtin = builtin_models()
    if s in builtin:
        return Path(str(resources.files("uvms.model") / "data" / builtin[s]))
    p = Path(s)
    if p.is_dir():
        raise ModelError(f"{s}: is a directory; expected a model file (.yaml) or a URDF (.urdf, .urdf.xacro)")
    if not p.exists():
        raise ModelError(f"{s}: no such model file, and not a built-in model (built-in: {', '.join(builtin)})")
    return p


@dataclass
class _Tree:
    """The rigid-body tree of a URDF as Pinocchio reads it (fixed joints merged)."""

    robot: str
    body_names: list
    joint_names: list
    joint_types: list
    parent: np.ndarray
    R_parent: np.ndarray
    p_parent: np.ndarray
    axis: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia_com: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    frame_names: list
    frame_body: np.ndarray
    frame_R: np.ndarray
    frame_p: np.ndarray
    notes: list
    body_coord: np.ndarray  # (nb,) the coordinate (index into joint_names) that moves body i
    body_multiplier: np.ndarray  # (nb,) q_body = multiplier q_coord + offset (1, 0 but for mimics)
    body_offset: np.ndarray
    body_joint_names: list = field(default_factory=list)  # the joint of each body i >= 1 (followers included)
    body_joint_types: list = field(default_factory=list)
    mimics: dict = field(default_factory=dict)  # follower -> (root leader, multiplier, offset)
    kinematic_only: bool = False
    urdf_file: str = ""  # the URDF Pinocchio read (a prepared copy when it was changed)
    files: list = field(default_factory=list)  # every file the description was read from
    locked: dict = field(default_factory=dict)
    collision: tuple = ()  # uvms.model.collision.CollisionShape of every link's <collision>


# Pinocchio joint models -> uvms joint type (the axis is read from the URDF: any direction)
_PIN_JOINTS = {
    "JointModelRX": "revolute",
    "JointModelRY": "revolute",
    "JointModelRZ": "revolute",
    "JointModelRevoluteUnaligned": "revolute",
    "JointModelRUBX": "continuous",
    "JointModelRUBY": "continuous",
    "JointModelRUBZ": "continuous",
    "JointModelRevoluteUnboundedUnaligned": "continuous",
    "JointModelPX": "prismatic",
    "JointModelPY": "prismatic",
    "JointModelPZ": "prismatic",
    "JointModelPrismaticUnaligned": "prismatic",
}


def read_urdf(
    urdf_path: str | Path, locked_joints: dict | None = None, package_paths=(), xacro_args: dict | None = None
) -> _Tree:
    """Parse a URDF (or xacro) with Pinocchio (free-flyer root) into the merged body tree.

    Raises ModelError naming the file and the joint or link for what uvms cannot simulate.
    """
    d = read_description(urdf_path, package_paths, xacro_args)
    lock_joints(d, locked_joints, str(urdf_path))
    return tree_of(d)


def tree_of(d: Description) -> _Tree:
    """The merged body tree of a prepared description (:mod:`uvms.model.urdf`)."""
    import pinocchio as pin

    urdf_path = d.source
    _check_urdf_numbers(d.root, urdf_path)
    xml_joints = {j.get("name"): j for j in d.root.findall("joint")}
    kinematic_only = not any(l.find("inertial") is not None for l in d.root.findall("link"))
    with captured_stderr() as err:
        try:
            pm = pin.buildModelFromXML(d.xml(), pin.JointModelFreeFlyer())
            exc = None
        except Exception as e:  # Pinocchio raises ValueError / RuntimeError with urdfdom's text
            exc = e
    if exc is not None:
        raise ModelError(
            f"{urdf_path}: cannot parse URDF: {one_line(f'{exc} {err[0]}') or type(exc).__name__}"
        ) from None
    notes = list(d.notes)
    if err and err[0]:
        notes.append(f"the URDF parser said: {one_line(err[0])}")
    nb = pm.njoints - 1  # joint 0 is the universe
    names, jnames, jtypes, parent = [], [], [], np.full(nb, -1, dtype=np.int64)
    Rp, pp, ax = np.zeros((nb, 3, 3)), np.zeros((nb, 3)), np.zeros((nb, 3))
    mass, com, Ic = np.zeros(nb), np.zeros((nb, 3)), np.zeros((nb, 3, 3))
    lower, upper, vel, eff = (np.zeros(nb - 1) for _ in range(4))
    # the link of each joint: the BODY frame attached to it with an identity placement
    body_link = {}
    for f in pm.frames:
        if f.type == pin.FrameType.BODY and f.parentJoint >= 1 and f.parentJoint not in body_link:
            if np.allclose(f.placement.homogeneous, np.eye(4), atol=1e-12):
                body_link[f.parentJoint] = f.name
    for b in range(nb):
        jid = b + 1
        jm = pm.joints[jid]
        names.append(body_link.get(jid, pm.names[jid]))
        M = pm.jointPlacements[jid]
        Rp[b], pp[b] = M.rotation, M.translation
        inert = pm.inertias[jid]
        mass[b], com[b], Ic[b] = inert.mass, inert.lever, inert.inertia
        if b == 0:
            Rp[b], pp[b] = np.eye(3), np.zeros(3)
            continue
        parent[b] = pm.parents[jid] - 1
        short = jm.shortname()
        if short not in _PIN_JOINTS:
            raise ModelError(
                f"{urdf_path}: joint '{pm.names[jid]}': type {short.replace('JointModel', '')} "
                f"is not supported (revolute, continuous, prismatic and fixed are)"
            )
        kind = _PIN_JOINTS[short]
        ax[b] = joint_axis(xml_joints[pm.names[jid]])  # the URDF's axis, any direction (unit)
        jnames.append(pm.names[jid])
        jtypes.append(kind)
        j = b - 1
        iq, iv = jm.idx_q, jm.idx_v
        if kind == "continuous":
            lower[j], upper[j] = -np.inf, np.inf
        else:
            lower[j], upper[j] = pm.lowerPositionLimit[iq], pm.upperPositionLimit[iq]
            if not (
                np.isfinite(lower[j])
                and np.isfinite(upper[j])
                and abs(lower[j]) < 1e300
                and abs(upper[j]) < 1e300
                and lower[j] < upper[j]
            ):
                raise ModelError(
                    f"{urdf_path}: joint '{pm.names[jid]}': expected <limit lower upper> "
                    f"with lower < upper (lower == upper locks the joint), got {lower[j]:.6g}, {upper[j]:.6g}"
                )
        vel[j], eff[j] = pm.velocityLimit[iv], pm.effortLimit[iv]
        if not (0.0 < vel[j] < 1e300):
            vel[j] = np.inf
            notes.append(f"joint '{pm.names[jid]}' has no velocity limit in the URDF: none is applied")
        if not (0.0 < eff[j] < 1e300):
            eff[j] = np.inf
            if mimic_of(xml_joints[pm.names[jid]]) is None:  # a follower's is never applied (_reduce_mimics)
                notes.append(f"joint '{pm.names[jid]}' has no effort limit in the URDF: none is applied")
    if kinematic_only:
        notes.append(
            "no link has an <inertial>: a kinematic model (frame poses, Jacobians, animation); "
            "dynamics need an inertial on every moving link (the model file's 'inertials')"
        )
    for b, n in enumerate([] if kinematic_only else names):
        if mass[b] < 0 or not np.isfinite(mass[b]):
            raise ModelError(
                f"{urdf_path}: link '{n}': mass: expected a positive mass in kg (fixed links merged), got {mass[b]}"
            )
        if not mass[b] > 0:
            what = "the root link (the vehicle)" if b == 0 else f"moved by joint '{jnames[b - 1]}'"
            fix = (
                "give it an inertial (the model file's 'inertials')"
                if b == 0
                else f"lock its joint (locked_joints: {{{jnames[b - 1]}: value}} in the model file) or give it "
                f"an inertial (the model file's 'inertials')"
            )
            raise ModelError(f"{urdf_path}: link '{n}' ({what}) has no mass (fixed links merged): {fix}")
        w = np.linalg.eigvalsh(Ic[b])
        if w.min() < -1e-12 * max(1.0, w.max()):
            raise ModelError(
                f"{urdf_path}: link '{n}': inertia: expected a positive semi-definite "
                f"inertia matrix, smallest eigenvalue {w.min():.4g}"
            )
        if w.max() > w.sum() - w.max() + 1e-12:
            raise ModelError(f"{urdf_path}: link '{n}': inertia: violates the triangle inequality")
    fr = [f for f in pm.frames if f.type == pin.FrameType.BODY]
    red = _reduce_mimics(xml_joints, jnames, jtypes, lower, upper, vel, eff, urdf_path)
    notes += red.pop("notes")
    shapes, shape_notes = read_shapes(
        d.root,
        [f.name for f in fr],
        [f.parentJoint - 1 for f in fr],
        [f.placement.rotation for f in fr],
        [f.placement.translation for f in fr],
        urdf_path,
    )
    notes += shape_notes
    return _Tree(
        robot=pm.name,
        body_names=names,
        parent=parent,
        R_parent=Rp,
        p_parent=pp,
        axis=ax,
        mass=mass,
        com=com,
        inertia_com=Ic,
        **red,
        frame_names=[f.name for f in fr],
        frame_body=np.array([f.parentJoint - 1 for f in fr], dtype=np.int64),
        frame_R=np.array([f.placement.rotation for f in fr]),
        frame_p=np.array([f.placement.translation for f in fr]),
        notes=notes,
        kinematic_only=kinematic_only,
        urdf_file=str(d.write()),
        files=list(d.files),
        locked=dict(d.locked),
        collision=shapes,
    )


def _reduce_mimics(xml_joints: dict, jnames: list, jtypes: list, lower, upper, vel, eff, where) -> dict:
    """The joints' coordinates once mimic joints follow their leaders: the _Tree fields
    ``joint_*`` (one per coordinate), ``body_joint_*`` (one per moving body), ``body_coord``,
    ``body_multiplier``, ``body_offset`` (q of body i = multiplier q[7 + coord] + offset), and
    ``mimics`` (follower -> (leader, multiplier, offset)), with the notes for ``describe()``.

    A chain of mimics is folded to its root leader: q_2 = m_2 (m_1 q_l + o_1) + o_2. A
    follower's position and velocity limits bound its leader (the intersection; the URDF gives
    them for the follower's own motion). A follower has no effort limit of its own: it is
    driven through the linkage by its leader's actuator, whose limit is the coordinate's."""
    follows: dict[str, tuple[str, float, float]] = {}
    for name in jnames:
        m, o, cur, seen = 1.0, 0.0, name, [name]
        while (mm := mimic_of(xml_joints[cur])) is not None:
            leader, mk, ok = mm
            if leader not in xml_joints:
                raise ModelError(f"{where}: joint '{cur}': mimics joint '{leader}', which is not defined")
            if leader in seen:
                raise ModelError(f"{where}: joint '{name}': its mimic chain {' -> '.join(seen + [leader])} is a cycle")
            if leader not in jnames:
                raise ModelError(
                    f"{where}: joint '{cur}': mimics joint '{leader}', which is "
                    f"{xml_joints[leader].get('type')}, not a moving joint"
                )
            m, o = m * mk, m * ok + o  # q_name = m q_cur + o, q_cur = mk q_leader + ok
            seen.append(leader)
            cur = leader
        if cur != name:
            follows[name] = (cur, m, o)
    coords = [n for n in jnames if n not in follows]
    k_of = {n: k for k, n in enumerate(coords)}
    pos = {n: j for j, n in enumerate(jnames)}
    lo, hi, ve, ef = (np.array([a[pos[n]] for n in coords], dtype=float) for a in (lower, upper, vel, eff))
    notes = []
    for f, (l, m, o) in follows.items():
        j, k = pos[f], k_of[l]
        a, b = sorted(((lower[j] - o) / m, (upper[j] - o) / m))
        lo[k], hi[k], ve[k] = max(lo[k], a), min(hi[k], b), min(ve[k], vel[j] / abs(m))
        if not lo[k] < hi[k]:
            raise ModelError(
                f"{where}: joint '{f}' mimics '{l}' (q = {m:g} q_{l} + {o:g}): its limits "
                f"[{lower[j]:.6g}, {upper[j]:.6g}] leave its leader no range of motion"
            )
        notes.append(
            f"joint '{f}' mimics '{l}': q = {m:.6g} q_{l} {'+' if o >= 0 else '-'} {abs(o):.6g}; "
            f"its limits [{lower[j]:.6g}, {upper[j]:.6g}] bound '{l}' within [{a:.6g}, {b:.6g}], "
            f"its effort limit is not applied (the leader's actuator drives it)"
        )
    # per body (body 0, the vehicle, has none): its coordinate, multiplier and offset
    coord = np.array([-1] + [k_of[follows[n][0] if n in follows else n] for n in jnames], dtype=np.int64)
    mult = np.array([1.0] + [follows[n][1] if n in follows else 1.0 for n in jnames])
    off = np.array([0.0] + [follows[n][2] if n in follows else 0.0 for n in jnames])
    return dict(
        joint_names=coords,
        joint_types=[jtypes[pos[n]] for n in coords],
        lower=lo,
        upper=hi,
        velocity=ve,
        effort=ef,
        body_joint_names=list(jnames),
        body_joint_types=list(jtypes),
        body_coord=coord,
        body_multiplier=mult,
        body_offset=off,
        mimics=follows,
        notes=notes,
    )


def _check_urdf_numbers(root, urdf_path: Path) -> None:
    """Every number of the URDF is well formed and finite, or a ModelError naming the element.

    urdfdom (inside Pinocchio) reads a malformed number as 0 without a word (a mass "abc"
    becomes a massless link), so the numbers are checked here first; the model itself is
    built by Pinocchio.
    """

    def nums(where: str, text, n: int, finite: bool = True) -> None:
        try:
            vals = [float(x) for x in str(text).split()]
        except ValueError:
            vals = []
        if len(vals) != n or (finite and not all(math.isfinite(x) for x in vals)):
            raise ModelError(f"{urdf_path}: {where}: expected {n} finite number{'s' if n > 1 else ''}, got {text!r}")

    def origin(where: str, el) -> None:
        if el is not None:
            for k in ("xyz", "rpy"):
                if el.get(k) is not None:
                    nums(f"{where} origin {k}", el.get(k), 3)

    for link in root.iter("link"):
        ln = f"link '{link.get('name')}'"
        inertial = link.find("inertial")
        if inertial is None:
            continue
        origin(f"{ln}: inertial", inertial.find("origin"))
        m = inertial.find("mass")
        if m is not None:
            nums(f"{ln}: mass value (kg)", m.get("value"), 1)
        i = inertial.find("inertia")
        if i is not None:
            for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                nums(f"{ln}: inertia {k}", i.get(k, "0"), 1)
    for j in root.iter("joint"):
        jn = f"joint '{j.get('name')}'"
        origin(jn + ":", j.find("origin"))
        a = j.find("axis")
        if a is not None:
            nums(f"{jn}: axis xyz", a.get("xyz", "1 0 0"), 3)
            if not any(float(x) != 0.0 for x in a.get("xyz", "1 0 0").split()):
                raise ModelError(f"{urdf_path}: {jn}: axis xyz: expected a non-zero axis")
        lim = j.find("limit")
        if lim is not None:
            for k in ("lower", "upper", "effort", "velocity"):
                if lim.get(k) is not None:
                    nums(f"{jn}: limit {k}", lim.get(k), 1)


def _lump_point_masses(mass, com, Ic, points):
    """Mass, centre and rotational inertia of a body plus point masses [(m, p), ...]."""
    mt = mass + sum(m for m, _ in points)
    if not points or mt == mass:
        return mass, com, Ic
    c = (mass * com + sum(m * np.asarray(p) for m, p in points)) / mt
    I = Ic + mass * _parallel(com - c)
    for m, p in points:
        I = I + m * _parallel(np.asarray(p) - c)
    return mt, c, I


def _parallel(d) -> np.ndarray:
    """Steiner term (|d|^2 1 - d d^T) for a unit mass displaced by d."""
    d = np.asarray(d, dtype=float)
    return float(d @ d) * np.eye(3) - np.outer(d, d)


def load_model(name_or_path: str | Path = DEFAULT_MODEL, package_paths=(), xacro_args: dict | None = None) -> Model:
    """Load a built-in model by name (:data:`DEFAULT_MODEL`, :func:`builtin_models`), a model YAML file, or a bare URDF.

    A bare URDF (``.urdf``) loads as a dry model: gravity, no water, no joint friction,
    unlimited vehicle actuation, the end-effector at the URDF's last link. A model file names
    its URDF and adds the water (see ``docs/model.md``).

    A bare description may be xacro (``robot.urdf.xacro``, expanded without ROS with
    ``xacro_args``); ``package://``, ``file://`` and ``$(find pkg)`` paths are looked for in
    ``package_paths`` (one folder, ``str`` or ``os.PathLike``, or a list of them), then
    ``ROS_PACKAGE_PATH`` (a model file has keys for both: ``docs/model-files.md``).

    Loaded models are kept per process (a Model is immutable): loading the same file again,
    unchanged (same size and modification time of the model file and its URDF), returns the
    same object without parsing. They are kept on disk too (:mod:`uvms.model.cache`): a new
    process loading an unchanged file (the same content of every file it reads) gets the same
    model without parsing.

    Raises
    ------
    ModelError
        Naming the file, the key and what was expected.
    """
    package_paths, xacro_args = path_list(package_paths), xacro_arg_dict(xacro_args)
    path = resolve_model_path(name_or_path)
    opts = (
        tuple(str(p) for p in package_paths),
        tuple(sorted((str(k), str(v)) for k, v in (xacro_args or {}).items())),
        os.environ.get("ROS_PACKAGE_PATH", ""),
    )
    key = (str(path.resolve()), opts)
    hit = _LOADED.get(key)
    if hit is not None and all(_stamp(f) == st for f, st in hit[1]):
        return hit[0]
    from uvms.model import cache

    model = cache.load(path, opts)  # the same model, kept on disk by an earlier process
    if model is None:
        model = _load(path, package_paths, xacro_args)
        cache.store(path, opts, model)
    files = list(dict.fromkeys([path, *(Path(f) for f in model.sources.get("files", ()))]))
    _LOADED[key] = (model, [(f, _stamp(f)) for f in files])
    return model


_LOADED: dict[tuple, tuple[Model, list]] = {}


def _stamp(f: Path):
    try:
        st = f.stat()
    except OSError:
        return None
    return st.st_size, st.st_mtime_ns


def _is_description(path: Path) -> bool:
    return path.suffix.lower() in (".urdf", ".xacro")


def _load(path: Path, package_paths=(), xacro_args=None) -> Model:
    if _is_description(path):
        return _dry_model(path, package_paths, xacro_args)
    if package_paths or xacro_args:
        raise ModelError(
            f"{path}: package paths and xacro arguments of a model file are its keys "
            f"'package_paths' and 'xacro_args', not options"
        )
    raw = read_yaml(path, what="a model file (.yaml) or a URDF (.urdf)", error=ModelError)
    if raw is None:
        raise ModelError(f"{path}: the file is empty; expected a model file (.yaml) or a URDF (.urdf)")
    if not isinstance(raw, dict):
        raise ModelError(f"{path}: expected a mapping at the top level of a model file, got {type(raw).__name__}")
    try:
        mf = ModelFile.model_validate(raw)
    except ValidationError as exc:
        raise ModelError(format_validation_error(str(path), exc)) from None

    urdf_path = (path.parent / mf.urdf).resolve()
    if not urdf_path.exists():
        raise ModelError(f"{path}: key 'urdf': file {urdf_path} does not exist")
    t = _file_tree(path, mf, urdf_path)
    nb, nj = len(t.body_names), len(t.joint_names)
    unknown = [n for n in mf.links if n not in t.frame_names]
    if unknown:
        raise ModelError(f"{path}: key 'links': unknown link(s) {unknown}; the URDF has {t.frame_names}")
    if mf.end_effector_frame not in t.frame_names:
        raise ModelError(
            f"{path}: key 'end_effector_frame': no link named '{mf.end_effector_frame}' in "
            f"{urdf_path}; links: {', '.join(t.frame_names)}"
        )
    act = mf.actuation
    bad = [n for n in act.joint_friction.value if n not in t.body_joint_names]
    if bad:
        raise ModelError(
            f"{path}: key 'actuation.joint_friction': unknown joint(s) {bad}; "
            f"the URDF's joints are {t.body_joint_names}"
        )
    # a mimic follower's viscous friction b_f acts on its leader's coordinate as m^2 b_f (G^T B G)
    friction = np.zeros(nj)
    for n, b_f in act.joint_friction.value.items():
        i = t.body_joint_names.index(n) + 1
        friction[t.body_coord[i]] += t.body_multiplier[i] ** 2 * b_f

    fidx = {n: k for k, n in enumerate(t.frame_names)}
    mass, com, Ic = t.mass.copy(), t.com.copy(), t.inertia_com.copy()
    vol, vc = np.zeros(nb), np.zeros((nb, 3))  # volume and first moment of volume per body
    points: dict[int, list] = {}
    elems = []
    sources: dict[str, dict] = {}
    for link, h in mf.links.items():
        k = fidx[link]
        b, R, p = int(t.frame_body[k]), t.frame_R[k], t.frame_p[k]
        vol[b] += h.volume.value
        vc[b] += h.volume.value * (p + R @ np.asarray(h.center_of_buoyancy.value))
        for bl in h.ballast.value if h.ballast is not None else []:
            pb = p + R @ np.asarray(bl.xyz)
            points.setdefault(b, []).append((bl.mass, pb))
            vol[b] += bl.volume
            vc[b] += bl.volume * pb
        Rh = rpy_to_matrix(h.hydro_frame.value.rpy)
        a = np.asarray(h.added_mass.value, dtype=float)
        elems.append(
            dict(
                body=b,
                link=link,
                R=R @ Rh,
                p=p + R @ np.asarray(h.hydro_frame.value.xyz),
                MA=np.diag(a) if a.shape == (6,) else a,
                Dl=h.linear_damping.value,
                Dq=h.quadratic_damping.value,
                cl=h.lift.value.coefficient,
                cp=h.lift.value.center_of_pressure,
            )
        )
        sources[link] = {k2: getattr(h, k2).source for k2 in type(h).model_fields if getattr(h, k2) is not None}
    for b, pts in points.items():
        mass[b], com[b], Ic[b] = _lump_point_masses(mass[b], com[b], Ic[b], pts)
    cob = np.where(vol[:, None] > 0, vc / np.where(vol > 0, vol, 1.0)[:, None], 0.0)
    elems.sort(key=lambda e: e["body"])  # stable: URDF order within a body
    dry = [n for n in t.frame_names if n not in mf.links]
    notes = list(t.notes)
    if dry:
        notes.append(f"links without hydrodynamics (no entry in {path.name}): {', '.join(dry)}")
    env = mf.environment
    return Model(
        name=mf.name,
        source_path=str(path),
        urdf_path=t.urdf_file,
        **_tree_fields(t),
        mass=_ro(mass),
        com=_ro(com),
        inertia_com=_ro(Ic),
        volume=_ro(vol),
        cob=_ro(cob),
        **_element_fields(elems),
        ee_frame=mf.end_effector_frame,
        vehicle_force_limits=_ro(act.vehicle_force_limits.value),
        joint_friction=_ro(friction),
        joint_stop_stiffness=float(act.joint_stop_stiffness.value),
        joint_stop_damping=float(act.joint_stop_damping.value),
        speed_governor_time_constant=float(act.speed_governor_time_constant.value),
        gravity=float(env.gravity.value),
        water_density=float(env.water_density.value),
        current_W=_ro(env.current_W.value),
        thrusters=tuple(act.thrusters.value) if act.thrusters is not None else (),
        thruster_response=act.thruster_response.value if act.thruster_response is not None else None,
        sensors=mf.sensors,
        scenario=mf.scenario,
        sources={
            "links": sources,
            "actuation": {k: getattr(act, k).source for k in type(act).model_fields if getattr(act, k) is not None},
            "environment": {k: getattr(env, k).source for k in type(env).model_fields},
            "files": [str(f) for f in t.files],
        },
        notes=tuple(notes),
        kinematic_only=t.kinematic_only,
        locked_joints=dict(t.locked),
    )


def _file_tree(path: Path, mf: ModelFile, urdf_path: Path) -> _Tree:
    """The body tree of a model file: its description, the attached ones, its inertials and
    locked joints (docs/model-files.md, "Descriptions as published")."""
    where = str(path)
    pk = [str(path.parent / p) for p in mf.package_paths]
    d = read_description(urdf_path, pk, mf.xacro_args)
    if mf.root_frame == "FLU":
        frd_root(d, where)
    for k, a in enumerate(mf.attach):
        arm_path = (path.parent / a.urdf).resolve()
        if not arm_path.is_file():
            raise ModelError(f"{path}: key 'attach[{k}].urdf': file {arm_path} does not exist")
        arm = read_description(arm_path, pk, a.xacro_args)
        attach(d, arm, a.parent, a.xyz, a.rpy, a.prefix, f"{where}: attach[{k}]")
    set_inertials(
        d,
        {n: dict(mass=i.value.mass, com=i.value.com, inertia=i.value.matrix()) for n, i in mf.inertials.items()},
        where,
    )
    lock_joints(d, mf.locked_joints, where)
    return tree_of(d)


def _tree_fields(t: _Tree) -> dict:
    jt = np.array([0] + [1 if k == "prismatic" else 0 for k in t.body_joint_types], dtype=np.int64)
    return dict(
        body_names=tuple(t.body_names),
        joint_names=tuple(t.joint_names),
        joint_types=tuple(t.joint_types),
        body_joint_names=tuple(t.body_joint_names),
        body_joint_types=tuple(t.body_joint_types),
        body_coord=_ro(t.body_coord, dtype=np.int64),
        body_multiplier=_ro(t.body_multiplier),
        body_offset=_ro(t.body_offset),
        mimics=dict(t.mimics),
        parent=_ro(t.parent, dtype=np.int64),
        jtype=_ro(jt),
        R_parent=_ro(t.R_parent),
        p_parent=_ro(t.p_parent),
        axis=_ro(t.axis),
        frame_names=tuple(t.frame_names),
        frame_body=_ro(t.frame_body, dtype=np.int64),
        frame_R=_ro(t.frame_R),
        frame_p=_ro(t.frame_p),
        lower=_ro(t.lower),
        upper=_ro(t.upper),
        velocity_limit=_ro(t.velocity),
        effort_limit=_ro(t.effort),
        collision=tuple(t.collision),
    )


def _element_fields(elems: list[dict]) -> dict:
    ne = len(elems)

    def arr(key, shape):
        return _ro(np.array([e[key] for e in elems], dtype=float).reshape((ne, *shape)))

    return dict(
        element_body=_ro([e["body"] for e in elems], dtype=np.int64),
        element_link=tuple(e["link"] for e in elems),
        R_hydro=arr("R", (3, 3)),
        p_hydro=arr("p", (3,)),
        added_mass_h=arr("MA", (6, 6)),
        linear_damping=arr("Dl", (6,)),
        quadratic_damping=arr("Dq", (6,)),
        lift_coefficient=arr("cl", ()),
        center_of_pressure=arr("cp", (3,)),
    )


def _dry_model(urdf_path: Path, package_paths=(), xacro_args=None) -> Model:
    """A bare URDF as a model in air: gravity on, no water, no friction, no actuation limits."""
    t = read_urdf(urdf_path, package_paths=package_paths, xacro_args=xacro_args)
    ee = t.frame_names[-1]
    notes = list(t.notes) + [
        "loaded from a bare URDF: a dry model (gravity, no water: no buoyancy, added mass, damping or lift)",
        f"end-effector frame: the URDF's last link '{ee}' (give a model file to choose another)",
        "vehicle actuation unlimited; no joint friction",
    ]
    nj = len(t.joint_names)
    src = "bare URDF default"
    return Model(
        name=t.robot or urdf_path.stem,
        source_path=str(urdf_path),
        urdf_path=t.urdf_file,
        **_tree_fields(t),
        mass=_ro(t.mass),
        com=_ro(t.com),
        inertia_com=_ro(t.inertia_com),
        volume=_ro(np.zeros(len(t.body_names))),
        cob=_ro(np.zeros((len(t.body_names), 3))),
        **_element_fields([]),
        ee_frame=ee,
        vehicle_force_limits=_ro(np.full(6, np.inf)),
        joint_friction=_ro(np.zeros(nj)),
        joint_stop_stiffness=2000.0,
        joint_stop_damping=2.0,
        speed_governor_time_constant=0.005,
        gravity=9.81,
        water_density=0.0,
        current_W=_ro(np.zeros(3)),
        sources={
            "defaults": {
                k: src
                for k in ("joint_stop_stiffness", "joint_stop_damping", "speed_governor_time_constant", "gravity")
            },
            "files": [str(f) for f in t.files],
        },
        notes=tuple(notes),
        kinematic_only=t.kinematic_only,
        locked_joints=dict(t.locked),
    )
