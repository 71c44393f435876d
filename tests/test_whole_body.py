"""Whole-body contact (docs/contact.md, "Whole-body contact"): every link's collision shape
against the task's objects, checked against coal's distances, and in the plant: a link swung
through an object is recorded and fails the run, a vehicle driven into a plane is stopped, a
start in collision is refused, the energy never rises, and with it off nothing changes."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import uvms
from uvms.dynamics import kernels as K
from uvms.dynamics.params import shape_rows
from uvms.model.collision import CollisionShape
from uvms.rotations import matrix_from_rpy
from uvms.sim.contact import CylinderContact, PlaneContact, SphereContact, contact_array

coal = pytest.importorskip("coal")

KINDS = ("sphere", "capsule", "cylinder", "box")


def random_shape(rng, kind) -> CollisionShape:
    r = float(rng.uniform(0.03, 0.2))
    kw = {"radius": r, "half_length": float(rng.uniform(0.05, 0.4))} if kind in ("capsule", "cylinder") else {}
    if kind == "sphere":
        kw = {"radius": r}
    if kind == "box":
        kw = {"half_extents": tuple(float(x) for x in rng.uniform(0.03, 0.3, 3))}
    return CollisionShape(link="l", body=0, kind=kind, R_B=np.eye(3), p_B=np.zeros(3), **kw)


def coal_shape(s: CollisionShape):
    if s.kind == "sphere":
        return coal.Sphere(s.radius)
    if s.kind == "capsule":
        return coal.Capsule(s.radius, 2 * s.half_length)
    if s.kind == "cylinder":
        return coal.Cylinder(s.radius, 2 * s.half_length)
    return coal.Box(*(2 * np.asarray(s.half_extents)))


def coal_object(obj, side: bool = False):
    """The object as coal's geometry and pose; ``side``: a cylinder as the capsule of its radius and
    length, whose curved side is the cylinder's (coal's capsule pairs are closed forms or a GJK on
    a polytope; its GJK between two curved shapes converges to ~1e-6 only)."""
    if isinstance(obj, PlaneContact):
        n = np.asarray(obj.normal_W) / np.linalg.norm(obj.normal_W)
        return coal.Halfspace(-n, float(-n @ np.asarray(obj.point_W))), coal.Transform3s()
    if isinstance(obj, SphereContact):
        return coal.Sphere(obj.radius), coal.Transform3s(np.eye(3), np.asarray(obj.center_W, dtype=float))
    e = np.asarray(obj.axis_W, dtype=float) / np.linalg.norm(obj.axis_W)
    z = np.array([0.0, 0.0, 1.0])
    # a rotation that takes z to e (Rodrigues)
    v, c = np.cross(z, e), float(z @ e)
    V = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    R = np.eye(3) + V + V @ V / (1 + c)
    g = coal.Capsule(obj.radius, obj.length) if side else coal.Cylinder(obj.radius, obj.length)
    return g, coal.Transform3s(R, np.asarray(obj.point_W, dtype=float))


def random_object(rng, kind):
    if kind == "plane":
        return PlaneContact(tuple(rng.normal(size=3) * 0.3), tuple(rng.normal(size=3)), stiffness=1e4)
    if kind == "sphere":
        return SphereContact(tuple(rng.normal(size=3) * 0.3), float(rng.uniform(0.1, 0.5)), stiffness=1e4)
    return CylinderContact(
        tuple(rng.normal(size=3) * 0.3),
        tuple(rng.normal(size=3)),
        float(rng.uniform(0.1, 0.4)),
        stiffness=1e4,
        length=float(rng.uniform(0.5, 3.0)),
    )


def ours(shape, obj, R, c):
    """(d, u, w_shape, w_object) by the kernel."""
    S = shape_rows([shape])
    C = contact_array(obj)
    d, u, w = K.shape_object(C, 0, S, 0, tuple(R.ravel()), tuple(c))
    u, w = np.array(u), np.array(w)
    return d, u, w, w + d * u


def theirs(shape, obj, R, c, side=False):
    """(signed distance, normal from the shape to the object, witness on the shape, on the object);
    ``side``: the object's and a cylinder shape's curved sides as capsules' (``coal_object``)."""
    g, T = coal_object(obj, side)
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    req.gjk_tolerance = 1e-15
    req.epa_tolerance = 1e-15
    req.gjk_max_iterations = 10000
    req.epa_max_iterations = 10000
    res = coal.DistanceResult()
    mine = coal.Capsule(shape.radius, 2 * shape.half_length) if side and shape.kind == "cylinder" else coal_shape(shape)
    dist = coal.distance(mine, coal.Transform3s(R, c), g, T, req, res)
    return dist, np.array(res.normal), np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2())


def side_contact(obj, w_object) -> bool:
    """A cylinder object's witness on its curved side, away from the caps' rims (the pairs whose
    exact answer the kernel gives; docs/contact.md names the rest)."""
    if not isinstance(obj, CylinderContact):
        return True
    e = np.asarray(obj.axis_W, dtype=float) / np.linalg.norm(obj.axis_W)
    return abs((w_object - np.asarray(obj.point_W)) @ e) < 0.5 * obj.length - 1e-3


@pytest.mark.parametrize("obj_kind", ["plane", "sphere", "cylinder"])
@pytest.mark.parametrize("kind", KINDS)
def test_agrees_with_coal(kind, obj_kind):
    """On random configurations, each shape against each kind of object: the distance, the
    normal and both witness points equal coal's to 1e-9, apart and overlapping alike, but for a
    capsule, a cylinder or a box against a cylinder object. There the kernel's law takes the
    curved side: compared apart, where both witnesses are on the object's side (coal: the
    object's capsule, and a cylinder shape's, where its witness is on its own side); the depth of
    an overlap there is the deepest point's, not coal's penetration (EPA). A ball against a
    cylinder is compared while the ball's centre is outside the other: deeper, coal's EPA on a
    curved shape is not exact, and the kernel's depth, r - sd(centre), is the least translation
    that separates them (the signed distance is 1-Lipschitz)."""
    rng = np.random.default_rng(sum(map(ord, kind + obj_kind)))
    side = obj_kind == "cylinder" and kind != "sphere"
    checked = overlaps = 0
    for _ in range(300):
        shape, obj = random_shape(rng, kind), random_object(rng, obj_kind)
        R = matrix_from_rpy(rng.uniform(-math.pi, math.pi, 3))
        c = rng.normal(size=3) * 0.6
        d, u, w_s, w_o = ours(shape, obj, R, c)
        dist, n, p1, p2 = theirs(shape, obj, R, c, side)
        ball = shape.radius if kind == "sphere" else obj.radius if obj_kind == "sphere" else math.inf
        if {kind, obj_kind} == {"sphere", "cylinder"} and d >= ball:
            continue  # a ball's centre inside the cylinder: coal's EPA on a curved shape is not exact there
        if side:
            if dist <= 1e-6 or not (side_contact(obj, w_o) and side_contact(obj, p2)):
                continue
            if kind == "cylinder" and abs((w_s - c) @ R[:, 2]) > shape.half_length - 1e-3:
                continue
        assert -d == pytest.approx(dist, abs=1e-9), (kind, obj_kind)
        assert u == pytest.approx(-n, abs=1e-9)
        assert w_s == pytest.approx(p1, abs=1e-9)
        assert w_o == pytest.approx(p2, abs=1e-9)
        checked += 1
        overlaps += d > 0
    assert checked >= 25
    assert side or overlaps >= 10


# ---------------------------------------------------------------------------------- in the plant
@pytest.fixture(scope="module")
def nessie():
    return uvms.load_model("nessie-hdt")


def _segment_line(A, B, p0, e):
    """Distance between the segment A-B and the line p0 + t e (NumPy, by dense sampling refined)."""
    lam = np.linspace(0.0, 1.0, 20001)
    X = A + lam[:, None] * (B - A) - p0
    perp = X - (X @ e)[:, None] * e
    return float(np.min(np.linalg.norm(perp, axis=1)))


def test_swinging_elbow_through_a_pipe_fails_the_run(nessie):
    """The forearm swung by its elbow through a pipe across its path (the push task's object
    replaced): the record names the forearm (link3) first, at a time between the last logged
    sample where an independent closest-point computation (NumPy) finds it clear of the pipe and the
    first where it finds it inside; the verdict fails with the reason ``collision``; with
    ``collisions: allow`` it is recorded and does not fail the run for it."""
    from uvms.episode import Episode, Physics
    from uvms.scenario import ReachAndPush

    pipe = CylinderContact((0.198, 0.0, 0.488), (0, 1, 0), 0.025, stiffness=1e3, length=0.6)

    class PipeTask(ReachAndPush):
        def contacts(self, model):
            return (pipe,)

    def swing(meas):
        tau = np.zeros(nessie.nv)
        tau[8] = 30.0  # elbow pitch
        return tau

    for mode in ("fail", "allow"):
        cfg = {"strategy": "coupled", "goal": [1.5, 0.0, 0.5], "stiffness": 1e4, "force_des": 50, "collisions": mode}
        task = PipeTask(cfg)
        ep = Episode(Physics.for_task(nessie, task, whole_body=True), task, swing)
        res = ep.run(2.0)
        rec = res.metrics["collisions"]
        assert rec and rec[0]["body"] == "link3" and rec[0]["object"] == 0 and rec[0]["peak_force_n"] > 0
        reasons = [r for r in res.reasons if r.startswith("collision")]
        assert (len(reasons) == 1) if mode == "fail" else not reasons
    # the first contact against an independent distance along the logged states
    sh = next(s for s in nessie.collision if s.link == "link3")
    d = nessie.create_data()
    t1 = rec[0]["first_time_s"]
    gaps = []
    for q in res.result.q:
        K.kinematics(d.P, d.W, np.ascontiguousarray(q))
        R, p = d.W.Rw[sh.body] @ sh.R_B, d.W.pw[sh.body] + d.W.Rw[sh.body] @ sh.p_B
        a = R[:, 2] * sh.half_length
        gaps.append(
            _segment_line(p - a, p + a, np.asarray(pipe.point_W), np.array([0.0, 1.0, 0.0])) - 0.025 - sh.radius
        )
    t = np.asarray(res.result.t)
    before, after = t[np.asarray(gaps) > 1e-4], t[np.asarray(gaps) < -1e-4]
    assert before[before < t1].size and after.size
    assert before[before < t1].max() < t1 <= after.min()


def test_vehicle_driven_into_a_plane_is_stopped(nessie):
    """The vehicle driven backwards into a plane behind it with a constant 50 N: it stops against
    it (velocity 1e-3 m/s), the plane's push Ke d balances the thrust's part along its normal (2%),
    and the vehicle's record names it; without whole-body contact it goes through."""
    from uvms.episode import Physics

    plane = PlaneContact((-0.9, 0.0, 0.0), (-1.0, 0.0, 0.0), stiffness=1e4, damping=1e3)
    tau = np.zeros(nessie.nv)
    tau[0] = -50.0
    out = {}
    for on in (True, False):
        sim = uvms.Simulator(nessie, contact=plane, whole_body=on)
        ph = Physics(sim)
        ph.reset(nessie.neutral())
        for k in range(300):  # 30 s
            sim.step(ph.q, ph.v, tau, t=0.1 * k)
        out[on] = (ph.q.copy(), ph.v.copy(), sim)
    q, v, sim = out[True]
    assert abs(v[0]) < 1e-3
    C = sim._C
    D = np.zeros((len(nessie.collision), 1))
    K.kinematics(sim.data.P, sim.data.W, q)
    K.shape_depths(sim.data.P, sim.data.W, C, D)
    depth = D[0, 0]  # the vehicle's cylinder
    R_WB = sim.data.W.Rw[0]  # the vehicle pitches under the arm's weight: the thrust's world x part
    assert 1e4 * depth == pytest.approx(50.0 * abs(R_WB[0, 0]), rel=0.02)
    assert [r["body"] for r in sim.collisions()] == ["vehicle"]
    assert out[False][0][0] < -1.0  # through the plane


def _coupled_run(out, goal, stiffness, *extra) -> int:
    """``uvms run`` of the coupled strategy at F_des 50 N, with its summary on stdout."""
    from uvms.cli import main

    args = ["run", "--strategy", "coupled", "--goal", *goal, "--stiffness", stiffness, "--force", "50"]
    return main([*args, "--out", str(out), "--no-animation", "--json", *extra])


def test_start_in_collision_is_refused(tmp_path, capsys):
    """``uvms run`` with whole-body contact and a plane through the vehicle's nose: one line naming
    the body and the object, exit status 2; with the option off it starts."""
    rc = _coupled_run(tmp_path / "r", ("0.3", "0", "-2"), "1e4", "--collisions", "fail", "--duration", "1")
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("uvms: error")]
    assert rc == 2
    assert len(err) == 1 and "body 'vehicle'" in err[0] and "object 0" in err[0]
    rc = _coupled_run(tmp_path / "r2", ("0.3", "0", "-2"), "1e4", "--duration", "1")
    assert rc in (0, 1)  # it runs (and is judged)


def _pair_energy(model, sim, C, objs):
    """1/2 Ke d^2 + 1/2 Ke |s|^2 of every shape-object pair (NumPy from the kernel's depths and the
    pair rows' state) and of the end-effector point's contacts: d the penetration, s the
    tangential deflection of the bristle's point from its anchor, its force capped as the step
    ahead caps it (as tests/test_friction.py)."""
    W = sim.data.W
    n = len(objs)
    E = 0.0
    p_E = uvms.end_effector_pose(model, sim.data, sim.data.kinematics_q)[:3, 3]
    for o, obj in enumerate(objs):  # the end-effector point's own contact (its object rows)
        d = obj.penetration(p_E)
        if d > 0.0:
            E += 0.5 * obj.stiffness * d * d
            mode = C[o, K.C_MODE]
            if mode != K.FM_FREE:
                u = -np.asarray(obj.normal_at(p_E))
                x = p_E - C[o, K.C_AX : K.C_AZ + 1]
                s = x - (x @ u) * u
                fn, ft = obj.stiffness * d, obj.stiffness * np.linalg.norm(s)
                mu_s, mu_k = obj.friction
                ft = mu_k * fn if ft > (mu_s if mode == K.FM_STICK else mu_k) * fn else ft
                E += 0.5 * ft * ft / obj.stiffness
    for si, sh in enumerate(model.collision):
        Rb, pb = W.Rw[sh.body], W.pw[sh.body]
        R, c = Rb @ sh.R_B, pb + Rb @ sh.p_B
        for o, obj in enumerate(objs):
            d, u, w = K.shape_object(C, o, K_rows(model), si, tuple(R.ravel()), tuple(c))
            if d <= 0.0:
                continue
            ke = obj.stiffness
            E += 0.5 * ke * d * d
            row = C[n + si * n + o]
            mode = row[K.C_MODE]
            if mode == K.FM_FREE:
                continue
            u = np.asarray(u)
            pm = pb + Rb @ row[K.C_NX : K.C_NZ + 1]
            x = pm - row[K.C_AX : K.C_AZ + 1]
            s = x - (x @ u) * u
            fn, ft = ke * d, ke * np.linalg.norm(s)
            mu_s, mu_k = obj.friction
            ft = mu_k * fn if ft > (mu_s if mode == K.FM_STICK else mu_k) * fn else ft
            E += 0.5 * ft * ft / ke
    return E


def K_rows(model):
    return model.kernel.shapes


def test_energy_never_rises_with_friction(nessie):
    """Water off, current zero, contacts undamped with friction: the vehicle coasts obliquely and
    turning into a plane behind it and a sphere beside the arm, is caught and bounces off. The
    energy, 1/2 v^T M v plus every pair's normal and tangential springs and the joints' end stops
    (the ball swings the arm onto a limit), never rises in a period
    by more than the RK4 error at the force's kinks (1e-5 of the start, the point contact's bound),
    and friction takes a share of it."""
    model = nessie.rigid()
    plane = PlaneContact((-0.9, 0.0, 0.0), (-1.0, 0.0, 0.0), stiffness=5e3, friction=(0.6, 0.4))
    ball = SphereContact((0.55, 0.3, 0.15), 0.1, stiffness=5e3, friction=0.5)
    objs = (plane, ball)
    sim = uvms.Simulator(model, dt=1e-3, control_rate=100.0, contact=objs, whole_body=True)
    q, v = model.neutral(), np.zeros(model.nv)
    v[0], v[1], v[5] = -0.08, 0.12, 0.15  # back into the plane, sway along it, yaw toward the ball
    sim.initial_contact(q, v)
    C = sim._C

    def energy():
        K.kinematics(sim.data.P, sim.data.W, q)
        sim.data.kinematics_q = q
        x = q[7:]  # the joints' end stops, springs beyond the limits (their damping only takes)
        over = np.maximum(x - model.upper, 0.0) + np.maximum(model.lower - x, 0.0)
        stops = 0.5 * model.joint_stop_stiffness * float(over @ over)
        return uvms.kinetic_energy(model, sim.data, q, v) + _pair_energy(model, sim, C, objs) + stops

    E = [energy()]
    for k in range(400):
        sim.step(q, v, np.zeros(model.nv), k * 0.01)
        E.append(energy())
    E = np.array(E)
    touched = {r["body"] for r in sim.collisions()}
    assert "vehicle" in touched and len(touched) >= 2, touched
    assert np.all(np.diff(E) <= 1e-5 * E[0])
    assert E[-1] < 0.99 * E[0], "friction should take some energy"


@pytest.mark.parametrize("model_name", ["nessie-hdt", "bluerov2-alpha5"])
def test_off_is_the_point_contact_bit_for_bit(model_name):
    """With whole-body contact off (the default), with it on for a model without collision
    shapes, and (nessie-hdt) with it on while no shape touches, every step equals the point
    contact's to the last bit: the same q, v and force over a run whose tool point pushes on a
    plane with friction."""
    model = uvms.load_model(model_name)
    data = model.create_data()
    q0 = model.neutral()
    p_E = uvms.end_effector_pose(model, data, q0)[:3, 3]
    plane = PlaneContact(tuple(p_E + [0.01, 0.0, 0.0]), (1.0, 0.0, 0.0), stiffness=2000.0, friction=0.5)
    cases = [(model, False), (model.replace(collision=()), True)]
    if model_name == "nessie-hdt":  # (the BlueROV2's frame and arm are inside such a plane at rest)
        cases.append((model, True))
    runs = []
    for m, wb in cases:
        sim = uvms.Simulator(m, contact=plane, whole_body=wb)
        q, v = q0.copy(), np.zeros(model.nv)
        v[0], v[1] = 0.05, 0.05
        sim.initial_contact(q, v)
        out = []
        for k in range(50):
            f = sim.step(q, v, np.zeros(model.nv), 0.1 * k)
            out.append(np.concatenate([q, v, f]))
        assert not sim.collisions()
        runs.append(np.array(out))
    assert all(r.tobytes() == runs[0].tobytes() for r in runs[1:])


def test_shapes_sit_where_pinocchio_puts_the_urdf_collisions():
    """The BlueROV2's collision shapes (model file, its URDF's boxes and cylinders, fixed links
    merged): each on the body and at the pose Pinocchio's own geometry reader gives the same
    <collision> elements (its joint frames are uvms's body frames), with the URDF's sizes."""
    pin = pytest.importorskip("pinocchio")
    model = uvms.load_model("bluerov2-alpha5")
    pm = pin.buildModelFromUrdf(model.urdf_path, pin.JointModelFreeFlyer())
    gm = pin.buildGeomFromUrdf(pm, model.urdf_path, pin.GeometryType.COLLISION)
    assert len(gm.geometryObjects) == len(model.collision) == 9
    by_name = {go.name: go for go in gm.geometryObjects}  # "<link>_<k>": its k-th <collision>
    k = {}
    for sh in model.collision:
        k[sh.link] = k.get(sh.link, -1) + 1
        go = by_name[f"{sh.link}_{k[sh.link]}"]
        assert go.parentJoint - 1 == sh.body
        assert go.placement.rotation == pytest.approx(sh.R_B, abs=1e-12)
        assert go.placement.translation == pytest.approx(sh.p_B, abs=1e-12)
        g = go.geometry
        if sh.kind == "box":
            assert 2 * np.asarray(sh.half_extents) == pytest.approx(g.halfSide * 2, abs=1e-12)
        else:
            assert (sh.radius, sh.half_length) == pytest.approx((g.radius, g.halfLength), abs=1e-12)


@pytest.mark.parametrize("strategy", ["coupled", "decoupled"])
def test_feasibility_keeps_every_body_clear(nessie, strategy):
    """With whole-body contact the feasible posture at the paper's goal keeps every body's shapes
    2 cm behind the plane (measured by the plant's geometry), or holds no force; with the link
    origins alone the decoupled optimum puts the wrist inside it."""
    from uvms.control.clearance import body_gaps
    from uvms.scenario.feasibility import feasible_force

    goal = (2.0, 0.0, -2.0)
    cap = feasible_force(nessie, goal, strategy=strategy, body_shapes=True)
    gaps = body_gaps(nessie, cap.q, goal, (1.0, 0.0, 0.0))
    assert cap.force_n == 0.0 or min(gaps.values()) >= 0.02 - 1e-6
    if strategy == "decoupled":
        plain = feasible_force(nessie, goal, strategy=strategy)
        assert min(body_gaps(nessie, plain.q, goal, (1.0, 0.0, 0.0)).values()) < 0.0


def test_paper_coupled_run_keeps_every_body_clear(tmp_path, capsys):
    """The paper's coupled push with ``--collisions fail``: its capacity posture keeps every body's
    shapes clear of the plane, so no body but the end-effector touches it, and the run holds
    F_des (within 1%) and succeeds."""
    rc = _coupled_run(tmp_path / "r", ("2", "0", "-2"), "1e5", "--collisions", "fail")
    got = json.loads(capsys.readouterr().out)
    assert rc == 0 and got["success"] is True
    assert got["collisions"] == []
    assert got["steady_force_n"] == pytest.approx(50.0, rel=0.01)


def test_mimic_model_contact_never_makes_energy(tmp_path):
    """A model with mimic joints takes a shape's contact wrench as J^T f (the Cholesky path): the
    test gripper with a box on its vehicle, rigid, coasting backwards and turning into a
    frictionless plane behind it, undamped. The energy, 1/2 v^T M v + 1/2 Ke d^2, never rises in a
    period by more than the RK4 error at the force's kinks (1e-5 of the start) through the bounce
    (the arm's joint stops and speed governor only take), and the vehicle is recorded."""
    from tests.test_mimic import GRIPPER

    text = GRIPPER.read_text().replace(
        '<link name="vehicle">',
        '<link name="vehicle"><collision><geometry><box size="0.4 0.3 0.2"/></geometry></collision>',
    )
    urdf = tmp_path / "gripper_shapes.urdf"
    urdf.write_text(text)
    model = uvms.load_model(urdf).rigid()
    assert model.mimics and len(model.collision) == 1
    plane = PlaneContact((-0.25, 0.0, 0.0), (-1.0, 0.0, 0.0), stiffness=1e3)
    sim = uvms.Simulator(model, dt=1e-3, control_rate=100.0, contact=plane, whole_body=True)
    q, v = model.neutral(), np.zeros(model.nv)
    v[0], v[4], v[5] = -0.15, 0.1, 0.2  # back into the plane, pitching and turning
    sim.initial_contact(q, v)

    def energy():
        K.kinematics(sim.data.P, sim.data.W, q)
        sim.data.kinematics_q = q
        return uvms.kinetic_energy(model, sim.data, q, v) + _pair_energy(model, sim, sim._C, (plane,))

    E = [energy()]
    for k in range(100):
        sim.step(q, v, np.zeros(model.nv), 0.01 * k)
        E.append(energy())
    E = np.array(E)
    assert [r["body"] for r in sim.collisions()] == ["vehicle"]
    assert v[0] > 0.0  # bounced off
    assert np.all(np.diff(E) <= 1e-5 * E[0])


def test_collisions_off_unquoted_in_yaml_means_off():
    """YAML 1.1 reads an unquoted ``collisions: off`` as false: the scenario takes it as 'off', and
    an unquoted on/yes (true) is refused naming the key and the cure."""
    import yaml

    from uvms.errors import ConfigError
    from uvms.scenario import parse_config

    off, fail = parse_config(yaml.safe_load("collisions: off")), parse_config(yaml.safe_load("collisions: fail"))
    assert off.collisions == "off" and not off.whole_body  # the end-effector point alone
    assert fail.collisions == "fail" and fail.whole_body
    assert parse_config({"collisions": "allow"}).whole_body
    with pytest.raises(ConfigError, match="collisions.*quote the word"):
        parse_config(yaml.safe_load("collisions: yes"))
