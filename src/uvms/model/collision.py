"""Every link's collision geometry, from the description's ``<collision>`` elements.

Each element becomes one :class:`CollisionShape` on the body its link was merged into, posed in
that body's frame: a ``box``, a ``cylinder`` and a ``capsule`` (both along the shape frame's z
axis, URDF's convention), a ``sphere``. A ``mesh`` becomes its fitted box: the axis-aligned
bounding box of its vertices in the mesh's frame (scale applied), read by ``trimesh`` (the
``geometry`` extra); without it, or a mesh it cannot read, the mesh is left out and the model's
notes say so (a model loads without its collision geometry: only whole-body contact needs it). The compiled
plant's whole-body contact takes them as the kernel array ``P.shapes``
(``uvms.dynamics.params.shape_rows``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from uvms.dynamics import kernels as K
from uvms.rotations import matrix_from_rpy

KINDS = {"sphere": K.SK_SPHERE, "capsule": K.SK_CAPSULE, "cylinder": K.SK_CYLINDER, "box": K.SK_BOX}


@dataclass(frozen=True, eq=False)
class CollisionShape:
    """One collision shape: ``kind`` (sphere, capsule, cylinder, box), its ``link`` and the
    ``body`` it belongs to, its pose in the body frame (``R_B``, ``p_B``) and its size: ``radius``
    (m) and ``half_length`` (m, along the shape frame's z) or the box's ``half_extents`` (m)."""

    link: str
    body: int
    kind: str
    R_B: np.ndarray
    p_B: np.ndarray
    radius: float = 0.0
    half_length: float = 0.0
    half_extents: tuple[float, float, float] = (0.0, 0.0, 0.0)
    fitted: str = ""  # a mesh: which file the box was fitted to

    def __eq__(self, other) -> bool:
        if not isinstance(other, CollisionShape):
            return NotImplemented
        return (self.link, self.body, self.kind, self.radius, self.half_length, self.half_extents, self.fitted) == (
            other.link,
            other.body,
            other.kind,
            other.radius,
            other.half_length,
            other.half_extents,
            other.fitted,
        ) and bool(np.array_equal(self.R_B, other.R_B) and np.array_equal(self.p_B, other.p_B))

    __hash__ = None  # type: ignore[assignment]  # (equal by value, arrays inside)

    def row(self) -> np.ndarray:
        """The kernels' row (K.SH_N columns) of this shape."""
        r = np.zeros(K.SH_N)
        r[K.SH_BODY] = self.body
        r[K.SH_KIND] = KINDS[self.kind]
        r[K.SH_R : K.SH_R + 9] = np.asarray(self.R_B, dtype=float).reshape(9)
        r[K.SH_P : K.SH_P + 3] = self.p_B
        r[K.SH_A] = self.radius
        r[K.SH_H] = self.half_length
        r[K.SH_X : K.SH_Z + 1] = self.half_extents
        return r


class _LeftOut(ValueError):
    """A collision element uvms cannot take: left out, with a note."""


def _floats(el: ET.Element, key: str, n: int) -> list[float]:
    try:
        x = [float(v) for v in (el.get(key) or "").split()]
    except ValueError:
        x = []
    if len(x) != n or not all(np.isfinite(x)) or not all(v > 0 for v in x):
        raise _LeftOut(f"<{el.tag} {key}>: expected {n} positive number(s), got {el.get(key)!r}")
    return x


def _origin(el: ET.Element) -> tuple[np.ndarray, np.ndarray]:
    o = el.find("origin")
    if o is None:
        return np.eye(3), np.zeros(3)
    xyz = np.array([float(v) for v in o.get("xyz", "0 0 0").split()])
    rpy = np.array([float(v) for v in o.get("rpy", "0 0 0").split()])
    return matrix_from_rpy(rpy), xyz


def _mesh_box(el: ET.Element, where: str, notes: list) -> tuple | None:
    """(centre, half extents) of a mesh's vertices' bounding box in its frame; None without trimesh."""
    try:
        import trimesh
    except ImportError:
        notes.append(f"{where}: mesh collision shape left out (install the 'geometry' extra, trimesh, for it)")
        return None
    path = el.get("filename") or ""
    scale = np.array([float(v) for v in (el.get("scale") or "1 1 1").split()])
    try:
        m = trimesh.load(path, force="mesh")
        v = np.array(getattr(m, "vertices", ()), dtype=np.float64).reshape(-1, 3) * scale
    except Exception as exc:  # trimesh raises many kinds for a file it cannot read
        v, why = np.zeros((0, 3)), f"trimesh cannot read it ({type(exc).__name__})"
    else:
        why = "it has no vertices"
    if v.size == 0 or not np.all(np.isfinite(v)):
        # a model loads without its collision geometry: only whole-body contact needs it
        notes.append(f"{where}: collision mesh {path} left out: {why}")
        return None
    lo, hi = v.min(axis=0), v.max(axis=0)
    return 0.5 * (lo + hi), np.maximum(0.5 * (hi - lo), 1e-6)


def read_shapes(root: ET.Element, frame_names, frame_body, frame_R, frame_p, path) -> tuple[tuple, list]:
    """The collision shapes of every link of the URDF document ``root`` (a prepared description),
    on the bodies of the merged tree (``frame_*``: each link's body and placement in it), and the
    notes (meshes fitted or left out)."""
    index = {n: k for k, n in enumerate(frame_names)}
    shapes: list[CollisionShape] = []
    notes: list[str] = []
    for link in root.iter("link"):
        name = link.get("name") or ""
        if name not in index:
            continue
        k = index[name]
        b, Rl, pl = int(frame_body[k]), np.asarray(frame_R[k]), np.asarray(frame_p[k])
        for j, col in enumerate(link.findall("collision")):
            where = f"{path}: link '{name}': collision {j}"
            geo = col.find("geometry")
            g = geo[0] if geo is not None and len(geo) else None
            # a shape uvms cannot take (_LeftOut, a bad number) is left out: only whole-body contact
            # needs the collision geometry, and the model loads without it
            try:
                shape = _shape(g, col, name, (b, Rl, pl), where, notes)
            except ValueError as exc:
                notes.append(f"{where}: collision shape left out: {exc}")
                continue
            if shape is not None:
                shapes.append(shape)
    fitted = [s.link for s in shapes if s.fitted]
    if fitted:
        notes.append(f"collision meshes as their fitted boxes (bounding box in the mesh frame): {', '.join(fitted)}")
    return tuple(shapes), notes


def _shape(g, col, name, pose, where, notes) -> CollisionShape | None:
    """The shape of one <collision> (its geometry element ``g``) of link ``name`` at ``pose`` (its
    body, the link's placement in it); None for a mesh left out; _LeftOut for a shape uvms cannot
    take."""
    b, Rl, pl = pose
    if g is None:
        raise _LeftOut("expected a <geometry> with a shape")
    Ro, po = _origin(col)
    R, p = Rl @ Ro, pl + Rl @ po
    kw: dict = {}
    if g.tag == "sphere":
        kw = dict(radius=_floats(g, "radius", 1)[0])
    elif g.tag in ("cylinder", "capsule"):
        kw = dict(radius=_floats(g, "radius", 1)[0], half_length=0.5 * _floats(g, "length", 1)[0])
    elif g.tag == "box":
        kw = dict(half_extents=tuple(0.5 * x for x in _floats(g, "size", 3)))
    elif g.tag == "mesh":
        box = _mesh_box(g, where, notes)
        if box is None:
            return None
        centre, half = box
        p = p + R @ centre
        kw = dict(half_extents=tuple(float(x) for x in half), fitted=g.get("filename") or "")
    else:
        raise _LeftOut(f"unknown geometry <{g.tag}>; expected box, cylinder, sphere, capsule or mesh")
    kind = "box" if g.tag == "mesh" else g.tag
    return CollisionShape(link=name, body=b, kind=kind, R_B=R, p_B=p, **kw)
