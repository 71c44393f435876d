"""Robot descriptions as they are published, made into one clean URDF tree for Pinocchio.

The steps, each on the XML document (``xml.etree``) before Pinocchio reads it:

* **xacro** (``*.xacro``) is expanded by the ``xacro`` package from the package index, without
  ROS, with the caller's xacro arguments; ``$(find pkg)`` is answered from the search paths;
* every **mesh path** (``package://pkg/...``, ``file://...``, relative or absolute) is resolved
  through the search paths (:func:`search_paths`) and written back as an absolute path; a mesh
  that cannot be found is a :class:`~uvms.errors.ModelError` naming the link and the path;
* the **tree** is checked: every joint names existing links, no link has two parents, every
  link is connected to the one root, no cycle;
* **simulator tags** (``<gazebo>``, ``<transmission>``, ``<ros2_control>``) are removed, and the
  notes say so;
* **attached descriptions** (a model file's ``attach:``) are mounted on a parent link;
* **locked joints** (``lower == upper``, the model file's ``locked_joints``, and mimic joints
  whose leader is locked) become fixed joints at their value, like Pinocchio's
  ``buildReducedModel``;
* **inertials** given in the model file replace or add a link's ``<inertial>``.
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import math
import os
import re
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np

from uvms.errors import ModelError
from uvms.rotations import matrix_from_rpy, rpy_from_matrix

SIMULATOR_TAGS = ("gazebo", "transmission", "ros2_control")
MOVING = ("revolute", "continuous", "prismatic")


@dataclass
class Description:
    """A URDF document made ready for Pinocchio, and what was done to it."""

    root: ET.Element
    source: Path  # the file the user named
    files: list = field(default_factory=list)  # every file read (for the load cache)
    notes: list = field(default_factory=list)
    locked: dict = field(default_factory=dict)  # joint -> value it is locked at
    changed: bool = False  # the document differs from the file on disk

    def xml(self) -> str:
        return ET.tostring(self.root, encoding="unicode")

    def write(self) -> Path:
        """The document as a URDF file (the source itself when unchanged; else a file named by
        its content in the temporary folder, which Pinocchio's geometry reader and the
        animation read)."""
        if not self.changed:
            return self.source.resolve()
        text = '<?xml version="1.0"?>\n' + self.xml()
        digest = hashlib.sha256(text.encode()).hexdigest()[:20]
        folder = Path(tempfile.gettempdir()) / "uvms-urdf"
        folder.mkdir(parents=True, exist_ok=True)
        out = folder / f"{self.source.name.split('.')[0]}-{digest}.urdf"
        if not out.exists():
            tmp = out.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(text)
            os.replace(tmp, out)
        return out


# ---------------------------------------------------------------------------------- search paths
def path_list(paths, name: str = "package_paths") -> tuple[str, ...]:
    """``paths`` as a tuple of folder names: one path (``str`` or ``os.PathLike``) or an iterable
    of them. Anything else is a TypeError naming ``name``: a string is one path, never its
    characters."""
    if paths is None:
        return ()
    if isinstance(paths, (str, os.PathLike)):
        paths = (paths,)
    try:
        items = tuple(paths)
    except TypeError:
        raise TypeError(f"{name}: expected a folder path or a list of them, got {type(paths).__name__}") from None
    bad = [p for p in items if not isinstance(p, (str, os.PathLike))]
    if bad:
        raise TypeError(f"{name}: expected folder paths (str or os.PathLike), got {type(bad[0]).__name__} {bad[0]!r}")
    return tuple(os.fspath(p) for p in items)


def xacro_arg_dict(args, name: str = "xacro_args") -> dict:
    """``args`` (None or a mapping of xacro argument names to values) as a dict; a TypeError naming
    ``name`` otherwise."""
    if args is None:
        return {}
    if not isinstance(args, Mapping):
        raise TypeError(f"{name}: expected a mapping of argument names to values, got {type(args).__name__}")
    return dict(args)


def search_paths(extra=(), base: Path | None = None) -> _Packages:
    """Where ROS packages are looked for: the folders ``extra`` (an option or the model file's
    ``package_paths``) and ``ROS_PACKAGE_PATH``, each searched through like ROS does; then the
    folders above ``base`` (a description kept inside its own package finds that package)."""
    paths = [Path(p).expanduser() for p in extra]
    paths += [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    up = [] if base is None else [Path(base).resolve(), *Path(base).resolve().parents]
    return _Packages(paths, up)


class _Packages:
    """ROS packages found in the search paths (``rospkg``, the ROS tools' own crawler; a folder
    named like the package is accepted where it has no ``package.xml``), then in the folders
    above the description (their own ``package.xml`` only: nothing is crawled there)."""

    def __init__(self, paths, up=()):
        self.paths = list(paths)
        self.up = list(up)
        self._pack = None

    def find(self, pkg: str) -> Path | None:
        from uvms.extras import require

        with require("urdf", "package:// paths"):
            import rospkg

        if self._pack is None:
            self._pack = rospkg.RosPack(ros_paths=[str(p) for p in self.paths if p.is_dir()])
        try:
            return Path(self._pack.get_path(pkg))
        except rospkg.ResourceNotFound:
            pass
        for p in self.paths:
            if p.name == pkg and p.is_dir():
                return p
            if (p / pkg).is_dir():
                return p / pkg
        for p in self.up:
            if p.name == pkg or _package_name(p / "package.xml") == pkg:
                return p
        return None

    def describe(self) -> str:
        shown = ", ".join(str(p) for p in self.paths[:4]) or "no package paths"
        return (
            f"searched {shown} and the folders above the file; name the folder that holds it in a model "
            f"file's key package_paths (`uvms model-init URDF --package-path DIR -o model.yaml` writes "
            f"one; every command's --model takes it), in load_model(..., package_paths=[DIR]), or in "
            f"ROS_PACKAGE_PATH"
        )


def _package_name(package_xml: Path) -> str | None:
    if not package_xml.is_file():
        return None
    try:
        el = ET.parse(package_xml).getroot().find("name")
    except (ET.ParseError, OSError):
        return None
    return el.text.strip() if el is not None and el.text else None


def resolve_uri(uri: str, base: Path, packages: _Packages, where: str) -> Path:
    """The file a URDF or xacro path names: ``package://pkg/rel``, ``file:///abs``, absolute or
    relative to ``base``. A ``file://`` path of another machine is looked for by its trailing
    part in the search paths (from the package folder down). ModelError naming it otherwise."""
    if uri.startswith("package://"):
        rest = uri[len("package://") :]
        pkg, _, rel = rest.partition("/")
        root = packages.find(pkg)
        if root is None:
            raise ModelError(f"{where}: {uri}: package '{pkg}' not found; {packages.describe()}")
        p = root / rel
        if not p.exists():
            raise ModelError(f"{where}: {uri}: no file {p}")
        return p
    if uri.startswith("file://"):
        p = Path(unquote(urlparse(uri).path))
    else:
        p = Path(uri)
        if not p.is_absolute():
            p = base / p
    if p.exists():
        return p
    # the same trailing path under a search path: 'file:///home/them/ws/src/x/pkg/meshes/a.stl'
    parts = p.parts
    for k in range(1, len(parts) - 1):
        for sp in packages.paths + packages.up[:1]:
            cand = sp.joinpath(*parts[k:])
            if cand.exists():
                return cand
    raise ModelError(f"{where}: {uri}: no such file; {packages.describe()}")


# --------------------------------------------------------------------------------- reading
@contextlib.contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Collect what C/C++ code (urdfdom, console_bridge) writes to file descriptor 2, so that
    its multi-line output can be given as one line. Yields a list filled with the text."""
    out: list[str] = []
    try:
        fd = os.dup(2)
    except OSError:  # no stderr to capture
        yield out
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(fd, 2)
            os.close(fd)
            tmp.seek(0)
            out.append(" ".join(tmp.read().decode(errors="replace").split()))


def one_line(text: object, limit: int = 300) -> str:
    s = " ".join(str(text).split())
    return s if len(s) <= limit else s[: limit - 3] + "..."


def _expand_xacro(path: Path, packages: _Packages, args: dict) -> tuple[ET.Element, list[Path]]:
    """The expanded document and the files it included (xacro's own list of them)."""
    from uvms.extras import require

    with require("urdf", f"xacro description {path}"):
        import xacro
        from xacro import substitution_args as sa

    missing: list[str] = []

    def find(pkg):
        p = packages.find(pkg)
        if p is None:
            missing.append(pkg)  # xacro wraps what this raises in its own exception: said below
            raise ModelError(f"{path}: $(find {pkg}): package '{pkg}' not found; {packages.describe()}")
        return str(p)

    bad: Exception | None
    saved = sa._eval_find
    sa._eval_find = find  # xacro's own hook for $(find pkg); restored below
    try:
        with captured_stderr() as err:
            try:
                doc = xacro.process_file(str(path), mappings={str(k): str(v) for k, v in (args or {}).items()})
            except ModelError:
                raise
            except Exception as exc:  # xacro raises XacroException, NameError, ... with its own text
                bad = exc
            else:
                bad = None
    finally:
        sa._eval_find = saved
    if bad is not None and missing:
        raise ModelError(
            f"{path}: {_find_arg(path, missing[0])}$(find {missing[0]}): package '{missing[0]}' "
            f"not found; {packages.describe()}"
        ) from None
    if isinstance(bad, UnicodeDecodeError):  # the file itself (else an included one: xacro's words)
        from uvms.files import read_text

        read_text(path, "", "a xacro file", ModelError)
    if bad is not None:
        detail = one_line(f"{bad} {' '.join(err)}")
        hint = _missing_arg_file(path, str(bad), args or {})
        raise ModelError(f"{path}: cannot expand xacro: {hint}{detail}") from None
    return ET.fromstring(doc.toxml()), [Path(f) for f in dict.fromkeys(xacro.all_includes)]


def _find_arg(path: Path, pkg: str) -> str:
    """``xacro argument NAME (default ...): `` when the default of a ``<xacro:arg>`` of ``path``
    holds ``$(find pkg)``; '' otherwise."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return ""
    for el in root.iter():
        default = el.attrib.get("default", "")
        if str(el.tag).endswith("}arg") and f"$(find {pkg})" in default:
            name = el.attrib.get("name", "?")
            return (
                f"xacro argument {name} defaults to {default!r} (give it a value: --xacro-arg {name}:=PATH "
                f"of uvms model-init, or a model file's xacro_args): "
            )
    return ""


def _missing_arg_file(path: Path, message: str, args: dict) -> str:
    """What to give when xacro stopped at a file that does not exist and a xacro argument names
    it: the value given (a relative one is read relative to the xacro file that reads it), or
    the default (a published description's config, installed by ROS beside it), with the three
    ways to pass it; '' otherwise."""
    m = re.search(r"No such file or directory: '([^']+)'", message)
    if m is None:
        return ""
    for n, v in args.items():
        if str(v) and Path(m.group(1)).as_posix().endswith(Path(str(v)).as_posix().lstrip("./")):
            return (
                f"its xacro argument {n}:={v} names the missing file {m.group(1)} (xacro reads a relative "
                f"path relative to the xacro file that reads it); "
            )
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return ""
    for el in root.iter():
        if not str(el.tag).endswith("}arg") or "default" not in el.attrib:
            continue
        tail = re.sub(r"^\$\(find [^)]+\)", "", el.attrib["default"]).lstrip("/")
        if tail and Path(m.group(1)).as_posix().endswith(tail):
            n = el.get("name")
            return (
                f"its xacro argument '{n}' (default {el.get('default')}) names the missing file {m.group(1)}: "
                f"give it (model file: xacro_args: {{{n}: FILE}}; --xacro-arg {n}:=FILE; "
                f"load_model(..., xacro_args={{'{n}': FILE}})); "
            )
    return ""


def read_description(path, package_paths=(), xacro_args=None) -> Description:
    """Read a URDF or xacro file into a :class:`Description` (expanded, paths resolved,
    simulator tags removed, tree checked). ModelError naming the file and element otherwise."""
    path = Path(path)
    package_paths, xacro_args = path_list(package_paths), xacro_arg_dict(xacro_args)
    if not path.is_file():
        raise ModelError(f"{path}: no such URDF file")
    packages = search_paths(package_paths, path.parent)
    d = Description(root=None, source=path, files=[path])  # type: ignore[arg-type]
    if path.name.endswith(".xacro"):
        d.root, included = _expand_xacro(path, packages, xacro_args or {})
        d.files += included  # a change to an included file is a change to the model
        d.changed = True
        d.notes.append(
            f"expanded from xacro ({path.name})"
            + (f" with {', '.join(f'{k}:={v}' for k, v in xacro_args.items())}" if xacro_args else "")
        )
    else:
        if xacro_args:
            raise ModelError(f"{path}: xacro arguments {sorted(xacro_args)} given for a file that is not xacro")
        try:
            d.root = ET.parse(path).getroot()
        except (ET.ParseError, OSError) as exc:
            raise ModelError(f"{path}: cannot parse URDF: {one_line(exc)}") from None
    if d.root.tag != "robot":
        raise ModelError(f"{path}: expected a <robot> element at the top of a URDF, got <{d.root.tag}>")
    _strip_simulator_tags(d)
    _resolve_meshes(d, packages)
    check_tree(d.root, path)
    return d


def _strip_simulator_tags(d: Description) -> None:
    found = {}
    for tag in SIMULATOR_TAGS:
        els = d.root.findall(tag)
        for el in els:
            d.root.remove(el)
        if els:
            found[tag] = len(els)
    if found:
        d.changed = True
        d.notes.append(
            "ignored (simulator-specific, no part of the dynamics): "
            + ", ".join(f"{n} <{t}> tag{'s' if n > 1 else ''}" for t, n in found.items())
        )


def _resolve_meshes(d: Description, packages: _Packages) -> None:
    base = d.source.parent
    for link in d.root.iter("link"):
        for kind in ("visual", "collision"):
            for el in link.findall(kind):
                for mesh in el.iter("mesh"):
                    uri = mesh.get("filename")
                    if not uri:
                        raise ModelError(f"{d.source}: link '{link.get('name')}': {kind} mesh without a filename")
                    p = resolve_uri(uri, base, packages, f"{d.source}: link '{link.get('name')}': {kind} mesh")
                    resolved = str(p.resolve())
                    if resolved != uri:
                        mesh.set("filename", resolved)
                        d.changed = True


def check_tree(root: ET.Element, path) -> str:
    """The URDF is one tree: every joint joins two existing links, no link has two parents,
    one root, every link connected to it (no cycle). Returns the root link's name."""
    links: list[str] = []
    seen = set()
    for el in root.findall("link"):
        n = el.get("name")
        if not n:
            raise ModelError(f"{path}: a <link> without a name")
        if n in seen:
            raise ModelError(f"{path}: link '{n}' is defined twice")
        seen.add(n)
        links.append(n)
    parent_of: dict[str, str] = {}
    children: dict[str, list] = {n: [] for n in links}
    jnames = set()
    for j in root.findall("joint"):
        jn = j.get("name")
        if not jn:
            raise ModelError(f"{path}: a <joint> without a name")
        if jn in jnames:
            raise ModelError(f"{path}: joint '{jn}' is defined twice")
        jnames.add(jn)
        pe, ce = j.find("parent"), j.find("child")
        p = pe.get("link") if pe is not None else None
        c = ce.get("link") if ce is not None else None
        for role, ln in (("parent", p), ("child", c)):
            if not ln:
                raise ModelError(f"{path}: joint '{jn}': expected a <{role} link=...>")
            if ln not in children:
                raise ModelError(f"{path}: joint '{jn}': {role} link '{ln}' is not defined")
        assert p and c  # both checked just above
        if c in parent_of:
            raise ModelError(f"{path}: link '{c}' has two parents: joints '{parent_of[c]}' and '{jn}'")
        parent_of[c] = jn
        children[p].append((jn, c))
    if not links:
        raise ModelError(f"{path}: the URDF has no links")
    roots = [n for n in links if n not in parent_of]
    reach = {}
    for r in roots:
        stack, got = [r], set()
        while stack:
            n = stack.pop()
            got.add(n)
            stack += [c for _, c in children[n] if c not in got]
        reach[r] = got
    if not roots:
        raise ModelError(f"{path}: links {', '.join(repr(n) for n in links)} form a cycle: the URDF has no root link")
    root_link = max(roots, key=lambda r: len(reach[r]))
    lone = [n for n in links if n not in reach[root_link]]
    if lone:
        cyc = [n for n in lone if n in parent_of and not any(n in reach[r] for r in roots)]
        if cyc:
            raise ModelError(
                f"{path}: links {', '.join(repr(n) for n in cyc)} form a cycle "
                f"(joint '{parent_of[cyc[0]]}'), not connected to the root link '{root_link}'"
            )
        raise ModelError(
            f"{path}: link{'s' if len(lone) > 1 else ''} {', '.join(repr(n) for n in lone)} "
            f"not connected to the root link '{root_link}' (no joint joins them to the tree)"
        )
    return root_link


def _name(el: ET.Element) -> str:
    """The name of a link or joint of a checked description (:func:`check_tree`: every one has one)."""
    n = el.get("name")
    assert n is not None, "check_tree: every link and joint is named"
    return n


def _joint_link(j: ET.Element, role: str) -> ET.Element:
    """The ``<parent>`` or ``<child>`` element of a joint of a checked description."""
    el = j.find(role)
    assert el is not None and el.get("link") is not None, "check_tree: every joint names its two links"
    return el


def _link_name(j: ET.Element, role: str) -> str:
    """The name of a joint's parent or child link (``role``) in a checked description."""
    return str(_joint_link(j, role).get("link"))


# ------------------------------------------------------------------------------- transforms
def _origin(el) -> tuple[np.ndarray, np.ndarray]:
    o = el.find("origin") if el is not None else None
    xyz = np.array([float(x) for x in o.get("xyz", "0 0 0").split()]) if o is not None else np.zeros(3)
    rpy = np.array([float(x) for x in o.get("rpy", "0 0 0").split()]) if o is not None else np.zeros(3)
    return matrix_from_rpy(rpy), xyz


def _set_origin(el, R, p) -> None:
    o = el.find("origin")
    if o is None:
        o = ET.SubElement(el, "origin")
    o.set("xyz", " ".join(f"{v:.17g}" for v in p))
    o.set("rpy", " ".join(f"{v:.17g}" for v in rpy_from_matrix(R)))


def joint_axis(j) -> np.ndarray:
    a = j.find("axis")
    v = np.array([float(x) for x in (a.get("xyz", "1 0 0") if a is not None else "1 0 0").split()])
    return v / np.linalg.norm(v)


def _axis_rotation(axis, angle) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(np.asarray(axis) * angle).as_matrix()


def joint_limits(j) -> tuple[float, float] | None:
    lim = j.find("limit")
    if j.get("type") == "continuous" or lim is None:
        return None
    return float(lim.get("lower", "0")), float(lim.get("upper", "0"))


def lock_joint(j, value: float) -> None:
    """Make a moving joint fixed at ``value`` (rad or m): its origin becomes the joint frame
    moved by the joint, as Pinocchio's buildReducedModel places the merged body."""
    R, p = _origin(j)
    a = joint_axis(j)
    if j.get("type") == "prismatic":
        p = p + R @ (a * value)
    else:
        R = R @ _axis_rotation(a, value)
    _set_origin(j, R, p)
    for tag in ("axis", "limit", "mimic", "dynamics", "safety_controller", "calibration"):
        for el in j.findall(tag):
            j.remove(el)
    j.set("type", "fixed")


def mimic_of(j) -> tuple[str, float, float] | None:
    m = j.find("mimic")
    if m is None:
        return None
    return m.get("joint"), float(m.get("multiplier", "1")), float(m.get("offset", "0"))


def lock_joints(d: Description, requested: dict | None, where: str) -> None:
    """Lock the joints with ``lower == upper``, those the model file asks for, and the mimic
    joints whose leader is locked (q_f = multiplier q_l + offset, down a chain of mimics)."""
    joints = {_name(j): j for j in d.root.findall("joint")}
    locked: dict[str, float] = {}
    for name, value in (requested or {}).items():
        j = joints.get(name)
        if j is None:
            raise ModelError(f"{where}: key 'locked_joints': no joint '{name}'; joints: {', '.join(joints)}")
        if j.get("type") not in MOVING:
            raise ModelError(f"{where}: key 'locked_joints': joint '{name}' is {j.get('type')}, not a moving joint")
        if not math.isfinite(value):
            raise ModelError(f"{where}: key 'locked_joints': joint '{name}': expected a finite value, got {value}")
        locked[name] = float(value)
        d.notes.append(f"joint '{name}' locked at {value:g} (locked_joints in the model file)")
    for name, j in joints.items():
        lim = joint_limits(j) if j.get("type") in ("revolute", "prismatic") else None
        if name not in locked and lim is not None and lim[0] == lim[1] and mimic_of(j) is None:
            locked[name] = lim[0]
            d.notes.append(f"joint '{name}' locked at {lim[0]:g}: its URDF limits have lower == upper")
    grew = True
    while grew:  # followers of locked leaders, through chains of mimics
        grew = False
        for name, j in joints.items():
            mm = mimic_of(j)
            if name in locked or mm is None or j.get("type") not in MOVING:
                continue
            if mm[0] not in joints:
                raise ModelError(f"{where}: joint '{name}': mimics joint '{mm[0]}', which is not defined")
            if mm[0] in locked:
                locked[name] = mm[1] * locked[mm[0]] + mm[2]
                d.notes.append(f"joint '{name}' locked at {locked[name]:g}: it mimics '{mm[0]}', which is locked")
                grew = True
            elif mm[1] == 0.0:  # q_f = 0 q_l + offset: it does not move
                locked[name] = mm[2]
                d.notes.append(f"joint '{name}' locked at {mm[2]:g}: it mimics '{mm[0]}' with multiplier 0")
                grew = True
    for name, value in locked.items():
        lock_joint(joints[name], value)
    if locked:
        d.changed = True
    d.locked.update(locked)


def set_inertials(d: Description, inertials: dict, where: str) -> None:
    """Give links the inertials of the model file (``inertials: {link: {mass, com, inertia}}``),
    replacing the URDF's."""
    links = {_name(l): l for l in d.root.findall("link")}
    for name, it in inertials.items():
        link = links.get(name)
        if link is None:
            raise ModelError(f"{where}: key 'inertials': no link '{name}'; links: {', '.join(links)}")
        for el in link.findall("inertial"):
            link.remove(el)
        el = ET.SubElement(link, "inertial")
        ET.SubElement(el, "origin", xyz=" ".join(f"{v:.17g}" for v in it["com"]), rpy="0 0 0")
        ET.SubElement(el, "mass", value=f"{it['mass']:.17g}")
        I = np.asarray(it["inertia"], dtype=float)
        ET.SubElement(
            el,
            "inertia",
            attrib={
                k: f"{I[a, b]:.17g}"
                for k, (a, b) in dict(ixx=(0, 0), ixy=(0, 1), ixz=(0, 2), iyy=(1, 1), iyz=(1, 2), izz=(2, 2)).items()
            },
        )
        d.notes.append(f"link '{name}': inertial from the model file")
        d.changed = True


def frd_root(d: Description, where: str) -> None:
    """Give a vehicle described in ROS's body axes (REP 103, FLU: x forward, y left, z up) the
    FRD vehicle frame uvms works in: a new root link ``<root>_frd`` without inertial, joined to
    the description's root link by a fixed joint turned by pi about x. The description's root
    link, its values and its children stay as published (a frame of the merged vehicle body)."""
    root = check_tree(d.root, d.source)
    name = f"{root}_frd"
    taken = {el.get("name") for el in d.root if el.tag in ("link", "joint")}
    if name in taken or f"{name}_joint" in taken:
        raise ModelError(f"{where}: key 'root_frame': the link or joint name '{name}' is already in {d.source.name}")
    d.root.insert(0, ET.Element("link", name=name))
    j = ET.SubElement(d.root, "joint", name=f"{name}_joint", type="fixed")
    ET.SubElement(j, "parent", link=name)
    ET.SubElement(j, "child", link=root)
    _set_origin(j, np.diag([1.0, -1.0, -1.0]), np.zeros(3))
    d.notes.append(f"root_frame FLU: vehicle frame '{name}' (FRD) added above '{root}' (FLU), turned by pi about x")
    d.changed = True


def attach(d: Description, arm: Description, parent: str, xyz, rpy, prefix: str, where: str) -> None:
    """Mount the description ``arm`` on link ``parent`` of ``d`` at (xyz, rpy), names prefixed.

    A standalone arm's ``world`` root (a link without inertial, joined to the arm by one fixed
    joint or one joint with lower == upper: the "anchor") is dropped with its joint: the arm's
    base is placed at the mount pose instead."""
    links = {_name(l) for l in d.root.findall("link")}
    if parent not in links:
        raise ModelError(
            f"{where}: key 'attach': parent link '{parent}' is not in {d.source.name}; "
            f"links: {', '.join(sorted(links))}"
        )
    aroot = arm.root
    root_link = check_tree(aroot, arm.source)
    joints = aroot.findall("joint")
    out = [j for j in joints if _link_name(j, "parent") == root_link]
    rl = next(l for l in aroot.findall("link") if l.get("name") == root_link)
    base = root_link
    if rl.find("inertial") is None and len(out) == 1:
        j = out[0]
        lim = joint_limits(j)
        if j.get("type") == "fixed" or (j.get("type") in ("revolute", "prismatic") and lim and lim[0] == lim[1]):
            base = _link_name(j, "child")
            aroot.remove(rl)
            aroot.remove(j)
            d.notes.append(
                f"attach {arm.source.name}: its root link '{root_link}' and anchor joint "
                f"'{j.get('name')}' dropped; '{prefix}{base}' mounted on '{parent}'"
            )
    names = {l.get("name") for l in aroot.findall("link")} | {j.get("name") for j in aroot.findall("joint")}
    for el in aroot.findall("link"):
        el.set("name", prefix + _name(el))
    for j in aroot.findall("joint"):
        j.set("name", prefix + _name(j))
        for tag in ("parent", "child"):
            _joint_link(j, tag).set("link", prefix + _link_name(j, tag))
        m = j.find("mimic")
        mimicked = m.get("joint") if m is not None else None
        if m is not None and mimicked is not None and mimicked in names:
            m.set("joint", prefix + mimicked)
    clash = sorted(
        {_name(el) for el in aroot if el.tag in ("link", "joint")}
        & {_name(el) for el in d.root if el.tag in ("link", "joint")}
    )
    if clash:
        raise ModelError(
            f"{where}: key 'attach': names {clash} of {arm.source.name} are already in the "
            f"vehicle's description; give a 'prefix'"
        )
    for el in list(aroot):
        if el.tag in ("link", "joint"):
            d.root.append(copy.deepcopy(el))
    mount = ET.SubElement(d.root, "joint", name=f"{prefix}mount", type="fixed")
    ET.SubElement(mount, "parent", link=parent)
    ET.SubElement(mount, "child", link=prefix + base)
    _set_origin(mount, matrix_from_rpy(np.asarray(rpy, dtype=float)), np.asarray(xyz, dtype=float))
    d.files += arm.files
    d.notes += [f"attach {arm.source.name}: {n}" for n in arm.notes]
    d.locked.update({prefix + k: v for k, v in arm.locked.items()})
    d.changed = True
    check_tree(d.root, where)
