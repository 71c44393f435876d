"""A first hydrodynamic model from a description's geometry (``uvms model-init``).

Per link, from its collision geometry (its visual geometry where it has none), in the link frame:

* **volume and centre of buoyancy**: boxes, cylinders and spheres exactly; meshes by
  ``trimesh`` (the enclosed volume and its centroid of a watertight mesh; its convex hull's
  otherwise, and the source says so);
* **added mass** (M_A = -[X_udot, ...], about the shape's own frame): strip theory on
  cylinders (a circle's 2-D added mass rho pi r^2 per unit length across the axis; along the
  axis, the prolate spheroid of the same length and radius); the ellipsoid of the shape's
  volume and its bounding box's proportions for boxes and meshes (Lamb's coefficients), exact
  for spheres;
* **quadratic damping** D_q = 1/2 rho C_D A from the projected areas A, with the drag
  coefficient C_D of the shape (stated in each source), and its strip-theory moment for
  rotations; no linear damping and no lift (a first estimate has none to offer).

Every value's ``source`` says "estimated from geometry" and gives its formula.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uvms.errors import ModelError
from uvms.rotations import matrix_from_rpy

# Drag coefficients (Hoerner, Fluid-Dynamic Drag, 1965, ch. 3; subcritical Reynolds numbers,
# 1e4-1e5, the range of a 5-40 cm link at 0.1-1 m/s). Where a shape sits between two of
# Hoerner's cases the larger value is taken: a first model that damps a little too much is
# the cautious side for a controller's stability margins, and identification corrects it.
CD_CYLINDER_CROSS = 1.2  # circular cylinder in cross flow (L/D -> infinity; ~0.7-1.0 for short ones)
CD_CYLINDER_AXIAL = 1.0  # flat-ended cylinder end on (0.8-1.15 for L/D 0.5-4)
CD_BOX = 1.05  # cube / flat-faced block, face on
CD_SPHERE = 0.47
CD_MESH = 1.05  # a mesh: its bounding box, as a block


@dataclass
class Shape:
    """One collision (or visual) shape of a link: its estimates about its own frame."""

    kind: str
    rpy: np.ndarray  # shape frame in the link frame (as the URDF gives it)
    R: np.ndarray
    p: np.ndarray
    volume: float
    centroid: np.ndarray  # in the shape frame
    added_mass: np.ndarray  # (6,) diagonal about the shape frame (at its centroid)
    quadratic_damping: np.ndarray  # (6,)
    formula: dict  # key -> formula text


def ellipsoid_added_mass(a: float, b: float, c: float, rho: float) -> np.ndarray:
    """Added mass (6 diagonal entries) of an ellipsoid with semi-axes a, b, c along x, y, z in an
    ideal fluid: Lamb (1932) section 373-374; alpha0 = a b c int_0^inf dl / ((a^2+l) D),
    D = sqrt((a^2+l)(b^2+l)(c^2+l)), written with Carlson's R_D (scipy.special.elliprd)."""
    from scipy.special import elliprd

    a2, b2, c2 = a * a, b * b, c * c
    al = 2.0 / 3.0 * a * b * c * elliprd(b2, c2, a2)
    be = 2.0 / 3.0 * a * b * c * elliprd(c2, a2, b2)
    ga = 2.0 / 3.0 * a * b * c * elliprd(a2, b2, c2)
    m = rho * 4.0 / 3.0 * math.pi * a * b * c

    def rot(p2, q2, x0, y0):  # moment about the axis normal to the (p, q) semi-axes
        if abs(p2 - q2) < 1e-15 * max(p2, q2):
            return 0.0
        return m / 5.0 * (p2 - q2) ** 2 * (y0 - x0) / (2.0 * (p2 - q2) + (p2 + q2) * (x0 - y0))

    return np.array(
        [
            m * al / (2.0 - al),
            m * be / (2.0 - be),
            m * ga / (2.0 - ga),
            rot(b2, c2, be, ga),
            rot(c2, a2, ga, al),
            rot(a2, b2, al, be),
        ]
    )


def _same_volume_ellipsoid(ext, volume: float) -> np.ndarray:
    """Semi-axes of the ellipsoid with the given volume and the proportions of a box ``ext``."""
    half = np.asarray(ext, dtype=float) / 2.0
    s = (volume / (4.0 / 3.0 * math.pi * float(np.prod(half)))) ** (1.0 / 3.0)
    return s * half


def _box_drag(ext, cd: float, rho: float) -> np.ndarray:
    """1/2 rho C_D A per axis; rotation: strips of each face sweeping, K = rho C_D w l^4 / 64."""
    a, b, c = ext
    k = rho * cd / 64.0
    return np.array(
        [
            0.5 * rho * cd * b * c,
            0.5 * rho * cd * a * c,
            0.5 * rho * cd * a * b,
            k * (c * b**4 + b * c**4),
            k * (c * a**4 + a * c**4),
            k * (b * a**4 + a * b**4),
        ]
    )


def box(ext, rho: float) -> tuple:
    a, b, c = (float(x) for x in ext)
    V = a * b * c
    a_e, b_e, c_e = _same_volume_ellipsoid(ext, V)
    ma = ellipsoid_added_mass(a_e, b_e, c_e, rho)
    return (
        V,
        np.zeros(3),
        ma,
        _box_drag(ext, CD_BOX, rho),
        {
            "volume": "a b c (box)",
            "added_mass": "ellipsoid of the box's volume and proportions (semi-axes (6/pi)^(1/3) a/2, b/2, c/2), Lamb's coefficients",
            "quadratic_damping": f"1/2 rho C_D A per face (C_D = {CD_BOX}, a block face on); rotation rho C_D w l^4 / 64 per face pair",
        },
    )


def cylinder(r: float, L: float, rho: float) -> tuple:
    """Axis z (URDF's cylinder)."""
    V = math.pi * r * r * L
    cross = rho * math.pi * r * r * L  # strip theory: rho pi r^2 per unit length
    axial = ellipsoid_added_mass(L / 2.0, r, r, rho)[0]  # the prolate spheroid of the same length and radius
    pitch = rho * math.pi * r * r * L**3 / 12.0  # int rho pi r^2 x^2 dx over the length
    qd = 0.5 * rho * CD_CYLINDER_CROSS * 2.0 * r * L
    qa = 0.5 * rho * CD_CYLINDER_AXIAL * math.pi * r * r
    rot = rho * CD_CYLINDER_CROSS * 2.0 * r * L**4 / 64.0
    return (
        V,
        np.zeros(3),
        np.array([cross, cross, axial, pitch, pitch, 0.0]),
        np.array([qd, qd, qa, rot, rot, 0.0]),
        {
            "volume": "pi r^2 L (cylinder)",
            "added_mass": "strip theory: rho pi r^2 L across the axis, rho pi r^2 L^3 / 12 about a transverse axis, 0 about "
            "its own; along it the prolate spheroid of semi-axes L/2, r, r (Lamb)",
            "quadratic_damping": f"1/2 rho C_D A: across 2 r L with C_D = {CD_CYLINDER_CROSS}, along pi r^2 with C_D = "
            f"{CD_CYLINDER_AXIAL}; rotation by strips rho C_D 2r L^4 / 64",
        },
    )


def sphere(r: float, rho: float) -> tuple:
    V = 4.0 / 3.0 * math.pi * r**3
    q = 0.5 * rho * CD_SPHERE * math.pi * r * r
    return (
        V,
        np.zeros(3),
        np.array([rho * V / 2.0] * 3 + [0.0] * 3),
        np.array([q, q, q, 0.0, 0.0, 0.0]),
        {
            "volume": "4/3 pi r^3 (sphere)",
            "added_mass": "rho V / 2 per axis (sphere, exact in an ideal fluid)",
            "quadratic_damping": f"1/2 rho C_D pi r^2 (C_D = {CD_SPHERE})",
        },
    )


def mesh(path: Path, scale, rho: float, where: str) -> tuple:
    from uvms.extras import require

    with require("urdf", "a mesh's volume (uvms model-init)"):
        import trimesh

    try:
        m: Any = trimesh.load(str(path), force="mesh")  # (a Trimesh with force="mesh"; typed as any Geometry)
    except Exception as exc:  # trimesh raises many kinds for a file it cannot read
        raise ModelError(f"{where}: cannot read mesh {path}: {' '.join(str(exc).split())[:160]}") from None
    if not hasattr(m, "volume") or len(getattr(m, "faces", ())) == 0:
        raise ModelError(f"{where}: mesh {path} has no triangles")
    m.apply_scale(np.asarray(scale, dtype=float))
    how = "enclosed volume of the mesh (trimesh)"
    if not m.is_watertight:
        m = m.convex_hull
        how = "volume of the mesh's convex hull (trimesh; the mesh is not closed)"
    V = float(abs(m.volume))
    c = np.asarray(m.center_mass, dtype=float)
    lo, hi = m.bounds
    ext = hi - lo
    mid = (lo + hi) / 2.0
    a_e, b_e, c_e = _same_volume_ellipsoid(ext, V)
    ma = ellipsoid_added_mass(a_e, b_e, c_e, rho)
    return (
        V,
        c,
        ma,
        _box_drag(ext, CD_MESH, rho),
        {
            "volume": how,
            "mid": mid,
            "added_mass": "ellipsoid of the mesh's volume and its bounding box's proportions, Lamb's coefficients",
            "quadratic_damping": f"1/2 rho C_D A of the mesh's bounding box faces (C_D = {CD_MESH})",
        },
    )


def link_shapes(link, rho: float, where: str) -> list[Shape]:
    """The estimates of each collision shape of a URDF <link> (visual shapes if none)."""
    els = link.findall("collision") or link.findall("visual")
    out = []
    for el in els:
        o = el.find("origin")
        xyz = np.array([float(x) for x in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])
        rpy = np.array([float(x) for x in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()])
        R = matrix_from_rpy(rpy)
        g = el.find("geometry")
        shape = next(iter(g), None) if g is not None else None
        if shape is None:
            continue
        if shape.tag == "box":
            est = box([float(x) for x in shape.get("size").split()], rho)
        elif shape.tag == "cylinder":
            est = cylinder(float(shape.get("radius")), float(shape.get("length")), rho)
        elif shape.tag == "sphere":
            est = sphere(float(shape.get("radius")), rho)
        elif shape.tag == "mesh":
            scale = [float(x) for x in shape.get("scale", "1 1 1").split()]
            est = mesh(Path(shape.get("filename")), scale, rho, where)
        else:
            continue
        V, c, ma, dq, formula = est
        p = xyz
        if "mid" in formula:  # a mesh: its ellipsoid and drag at its bounding box's middle
            p = xyz + R @ formula.pop("mid")
            c = c - (p - xyz) @ R  # centroid in the shifted frame
        out.append(
            Shape(
                kind=shape.tag,
                rpy=rpy,
                R=R,
                p=p,
                volume=V,
                centroid=np.asarray(c),
                added_mass=ma,
                quadratic_damping=dq,
                formula=formula,
            )
        )
    return out


def _motion(R, p) -> np.ndarray:
    """6x6 X mapping a velocity [v; w] at the link frame to the shape frame (v_s = R^T (v + w x p))."""
    X = np.zeros((6, 6))
    S = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
    X[:3, :3] = R.T
    X[:3, 3:] = -R.T @ S
    X[3:, 3:] = R.T
    return X


def link_estimate(link, rho: float, where: str) -> dict | None:
    """The model-file entry of a link, estimated from its geometry (None: no geometry)."""
    shapes = link_shapes(link, rho, where)
    if not shapes:
        return None
    V = sum(s.volume for s in shapes)
    cob = sum(s.volume * (s.p + s.R @ s.centroid) for s in shapes) / V
    src = "estimated from geometry: "
    if len(shapes) == 1:
        s = shapes[0]
        frame = {"xyz": [float(x) for x in s.p], "rpy": [float(x) for x in s.rpy]}
        ma: list = [float(x) for x in s.added_mass]
        dq = [float(x) for x in s.quadratic_damping]
        f = s.formula
        frame_src = src + f"the {s.kind}'s own frame"
        ma_src, dq_src = src + f["added_mass"], src + f["quadratic_damping"]
        vol_src = src + f["volume"]
    else:  # several shapes: summed about the link frame, as independent bodies
        M = sum(_motion(s.R, s.p).T @ np.diag(s.added_mass) @ _motion(s.R, s.p) for s in shapes)
        M = 0.5 * (M + M.T)
        ma = [[float(x) for x in row] for row in M]
        D = sum(np.r_[(s.R**2) @ s.quadratic_damping[:3], (s.R**2) @ s.quadratic_damping[3:]] for s in shapes)
        dq = [float(x) for x in D]
        frame = {"xyz": [0.0, 0.0, 0.0], "rpy": [0.0, 0.0, 0.0]}
        kinds = ", ".join(s.kind for s in shapes)
        frame_src = src + "the link frame (several shapes)"
        ma_src = (
            src + f"sum of the {len(shapes)} shapes' ({kinds}) added mass moved to the link frame (X^T M_A X), "
            f"each: " + "; ".join(s.formula["added_mass"] for s in shapes)
        )
        dq_src = (
            src
            + f"sum of the {len(shapes)} shapes' drag projected on the link axes (R^2 D), each: "
            + "; ".join(s.formula["quadratic_damping"] for s in shapes)
        )
        vol_src = src + "sum of " + "; ".join(s.formula["volume"] for s in shapes)
    return {
        "volume": {"value": float(V), "source": vol_src},
        "center_of_buoyancy": {
            "value": [float(x) for x in cob],
            "source": src + "centroid of the displaced volume, link frame",
        },
        "hydro_frame": {"value": frame, "source": frame_src},
        "added_mass": {"value": ma, "source": ma_src},
        "linear_damping": {"value": [0.0] * 6, "source": src + "none (skin friction neglected); identify it"},
        "quadratic_damping": {"value": dq, "source": dq_src},
        "lift": {
            "value": {"coefficient": 0.0, "center_of_pressure": [0.0, 0.0, 0.0]},
            "source": src + "none (a first estimate has no lift)",
        },
    }


TO_FILL = "TO FILL: the vehicle's own value"
_KEYS = ("volume", "center_of_buoyancy", "hydro_frame", "added_mass", "linear_damping", "quadratic_damping", "lift")


def dump_yaml(mf: dict) -> str:
    """The model file as YAML, every list of numbers on one line."""
    import yaml

    class Dumper(yaml.SafeDumper):
        pass

    def seq(dumper, data):
        flat = all(not isinstance(x, (list, dict)) for x in data) or all(isinstance(x, list) for x in data)
        return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flat)

    Dumper.add_representer(list, seq)
    return yaml.dump(mf, Dumper=Dumper, sort_keys=False, width=120)


def initial_model_file(
    urdf,
    out: Path,
    package_paths=(),
    xacro_args=None,
    estimate_vehicle: bool = False,
    water_density: float = 1000.0,
    read: list | None = None,
) -> tuple[dict, list[str]]:
    """The model file ``uvms model-init`` writes for a description: per link the estimates of
    :func:`link_estimate`; the vehicle's (root link's) hydrodynamics and force limits left
    ``null`` with the place to fill them (estimated like the links with ``estimate_vehicle``).
    Returns the mapping and notes (links without geometry); ``read``, a list, receives the paths
    of every file the description was read from (the inputs an output must not replace). A
    description that :func:`uvms.load_model` refuses (lower > upper, a moving link without mass)
    is refused the same way, with the same :class:`uvms.ModelError`."""
    import os

    from uvms.model.model import tree_of
    from uvms.model.urdf import check_tree, lock_joints, read_description

    urdf = Path(urdf)
    d = read_description(urdf, package_paths, xacro_args)
    if read is not None:
        read += [Path(f) for f in d.files]
    lock_joints(d, None, str(urdf))
    root = check_tree(d.root, urdf)
    tree_of(d)  # load_model's checks of the description (limits, masses, inertias): the same ModelError
    links: dict[str | None, dict] = {}
    notes: list[str] = []
    for link in d.root.findall("link"):
        name = link.get("name")
        est = link_estimate(link, water_density, f"{urdf}: link '{name}'")
        if est is None and name == root and not estimate_vehicle:
            est = {
                k: {
                    "value": None,
                    "source": f"{TO_FILL} ({k}): from the manufacturer, a CAD model or "
                    f"`uvms identify`; the description has no geometry for it",
                }
                for k in _KEYS
            }
            links[name] = est
            continue
        if est is None:
            notes.append(f"link '{name}' has no collision or visual geometry: no entry (no water on it)")
            continue
        if name == root and not estimate_vehicle:
            est = {
                k: {
                    "value": None,
                    "source": f"{TO_FILL} ({k}): from the manufacturer, a CAD model or `uvms identify`"
                    f"; the geometry alone gives {_short(v['value'])} ({v['source']})",
                }
                for k, v in est.items()
            }
        elif name == root:
            est = {
                k: {"value": v["value"], "source": v["source"] + " (vehicle: replace by its identified value)"}
                for k, v in est.items()
            }
        links[name] = est
    frames = [l.get("name") for l in d.root.findall("link")]
    default = "uvms default, as for a bare URDF"
    rel = os.path.relpath(urdf.resolve(), Path(out).resolve().parent)
    mf = {
        "name": d.root.get("name") or urdf.name.split(".")[0],
        "urdf": rel,
        **(
            {"package_paths": [os.path.relpath(Path(p).resolve(), Path(out).resolve().parent) for p in package_paths]}
            if package_paths
            else {}
        ),
        **({"xacro_args": {str(k): str(v) for k, v in xacro_args.items()}} if xacro_args else {}),
        "end_effector_frame": frames[-1],
        "environment": {
            "gravity": {"value": 9.81, "source": "standard gravity"},
            "water_density": {"value": float(water_density), "source": "fresh water (1025 for sea water)"},
            "current_W": {"value": [0.0, 0.0, 0.0], "source": "still water"},
        },
        "links": links,
        "actuation": {
            "vehicle_force_limits": {
                "value": None if not estimate_vehicle else [math.inf] * 6,
                "source": f"{TO_FILL}: the largest force and moment of the thrusters, N and N m"
                if not estimate_vehicle
                else "unlimited: replace by the thrusters' limits",
            },
            "joint_friction": {"value": {}, "source": "TO FILL: per joint, N m s/rad (none given here)"},
            "joint_stop_stiffness": {"value": 2000.0, "source": default},
            "joint_stop_damping": {"value": 2.0, "source": default},
            "speed_governor_time_constant": {"value": 0.005, "source": default},
        },
    }
    return mf, notes + list(d.notes)


def _short(v) -> str:
    a = np.asarray(v, dtype=object) if isinstance(v, (list, tuple)) else v
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_short(x)}" for k, x in v.items()) + "}"
    if isinstance(a, np.ndarray):
        return "[" + ", ".join(_short(x) for x in v) + "]"
    return f"{v:.4g}" if isinstance(v, float) else str(v)
