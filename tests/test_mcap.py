"""The MCAP writer (uvms.viz.mcap): a rosbag2 bag that decodes with mcap-ros2-support and with
rosbags' own type store, every topic at its rate with monotonic stamps, one TF tree (REP 105)
whose arm chain is export-urdf's, the filter's covariances, and what is not measured marked."""

import math

import numpy as np
import pytest

pytest.importorskip("mcap_ros2")

import uvms  # noqa: E402
from uvms.dynamics.api import frame_pose  # noqa: E402
from uvms.rotations import matrix_from_quat  # noqa: E402
from uvms.scenario import build, parse_config  # noqa: E402
from uvms.viz.mcap import R_ENU_NED, R_FRD_FLU, UNMEASURED_VARIANCE, write_bag  # noqa: E402

DURATION = 4.0


def _read(folder):
    """Every message of ``folder/run.mcap`` decoded by mcap-ros2-support: {topic: [Msg]}."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    msgs = {}
    with open(folder / "run.mcap", "rb") as f:
        for _, channel, message, decoded in make_reader(
            f, decoder_factories=[DecoderFactory()]
        ).iter_decoded_messages():
            msgs.setdefault(channel.topic, []).append(Msg(decoded, message.log_time))
    return msgs


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    cfg = parse_config(
        dict(
            strategy="coupled",
            goal=[2.0, 0.0, -2.0],
            stiffness=1e3,
            force_des=50.0,
            sensors="nominal",
            duration=DURATION,
        )
    )
    plant, est, sim, ctrl, q0 = build(cfg)
    result = uvms.simulate(sim, ctrl, DURATION, q0=q0)
    folder = tmp_path_factory.mktemp("mcap")
    write_bag(folder, plant, result, sensing=sim.sensing)
    return plant, result, _read(folder), folder, sim.sensing


@pytest.fixture(scope="module")
def run_truth(tmp_path_factory):
    """A run without sensing: the controller has the true state."""
    cfg = parse_config(dict(strategy="coupled", goal=[2.0, 0.0, -2.0], stiffness=1e3, force_des=50.0, duration=1.0))
    plant, est, sim, ctrl, q0 = build(cfg)
    result = uvms.simulate(sim, ctrl, 1.0, q0=q0)
    folder = tmp_path_factory.mktemp("mcap_truth")
    write_bag(folder, plant, result)
    return plant, result, _read(folder), folder


class Msg:
    def __init__(self, ros_msg, log_time_ns):
        self.ros_msg, self.log_time_ns = ros_msg, log_time_ns


def stamp(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def test_topics_counts_and_monotonic_stamps(run):
    plant, result, msgs = run[:3]
    spec = plant.sensors
    expected = {
        "/uvms/imu": "imu",
        "/uvms/ahrs": "ahrs",
        "/uvms/pressure": "depth",
        "/uvms/dvl": "dvl",
        "/uvms/acoustic_fix": "position",
        "/uvms/joint_states": "encoders",
        "/uvms/wrench": "wrench",
    }
    assert set(expected) | {
        "/tf",
        "/tf_static",
        "/robot_description",
        "/uvms/odometry/truth",
        "/uvms/odometry/estimate",
        "/uvms/odometry/odom",
    } == set(msgs)
    n_ticks = len(result.t)
    for topic in ("/tf", "/uvms/odometry/truth", "/uvms/odometry/estimate", "/uvms/odometry/odom"):
        assert len(msgs[topic]) == n_ticks == int(DURATION * 10) + 1
    for topic, name in expected.items():
        block = getattr(spec, name)
        rate, lat = block.rate_hz.value, block.latency_s.value
        n = math.floor((DURATION - lat) * rate + 1e-9) + 1  # every sample that has arrived by the end
        got = msgs[topic]
        assert len(got) == n, topic
        stamps = np.array([stamp(m.ros_msg) for m in got])
        assert np.all(np.diff(stamps) > 0), topic
        assert np.allclose(np.diff(stamps), 1.0 / rate, atol=1e-9), topic
        logs = np.array([m.log_time_ns for m in got]) * 1e-9
        assert np.allclose(logs - stamps, lat, atol=1e-9), topic  # logged at arrival
    assert msgs["/uvms/joint_states"][0].ros_msg.name == list(plant.joint_names)
    p = np.array([m.ros_msg.fluid_pressure for m in msgs["/uvms/pressure"]])
    # absolute pressure from the depth below the surface: above atmospheric in every sample, and the
    # readings' depth (the depth channel's z) through the hydrostatic law
    z = np.array([r.value[0] for r in run[4].readings_log if r.sensor == "depth"])
    assert np.all(p > 101325.0)
    np.testing.assert_allclose(
        np.sort(p), np.sort(101325.0 + plant.water_density * plant.gravity * (z - plant.surface_z)), rtol=1e-12
    )


def _tf_lookup(tf_msgs, static, t_ns):
    """Every transform at time t (ns): {child: (parent, R, p)}."""
    edges = {}
    for m in static + [m for m in tf_msgs if m.log_time_ns == t_ns]:
        for tr in m.ros_msg.transforms:
            r = tr.transform.rotation
            R = matrix_from_quat([r.x, r.y, r.z, r.w])
            p = np.array([tr.transform.translation.x, tr.transform.translation.y, tr.transform.translation.z])
            edges[tr.child_frame_id] = (tr.header.frame_id, R, p)
    return edges


def _in_map(edges, frame):
    R, p = np.eye(3), np.zeros(3)
    while frame in edges:
        parent, Rp, pp = edges[frame]
        R, p = Rp @ R, Rp @ p + pp
        frame = parent
    assert frame == "map"
    return R, p


def _pose(msg):
    o, x = msg.pose.pose.orientation, msg.pose.pose.position
    return matrix_from_quat([o.x, o.y, o.z, o.w]), np.array([x.x, x.y, x.z])


def _urdf_joints(urdf: str):
    """The URDF's joints, parsed here on their own: [(name, type, parent, child, R, p, axis, mimic)]."""
    import xml.etree.ElementTree as ET

    from uvms.rotations import matrix_from_rpy

    out = []
    for j in ET.fromstring(urdf).findall("joint"):
        o = j.find("origin")
        xyz = [float(a) for a in o.get("xyz").split()]
        rpy = [float(a) for a in o.get("rpy").split()]
        ax = j.find("axis")
        mim = j.find("mimic")
        out.append(
            (
                j.get("name"),
                j.get("type"),
                j.find("parent").get("link"),
                j.find("child").get("link"),
                matrix_from_rpy(rpy),
                np.array(xyz),
                None if ax is None else np.array([float(a) for a in ax.get("xyz").split()]),
                None if mim is None else (mim.get("joint"), float(mim.get("multiplier")), float(mim.get("offset"))),
            )
        )
    return out


def _axis_angle(u, a):
    u = np.asarray(u, dtype=float) / np.linalg.norm(u)
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return np.eye(3) + math.sin(a) * K + (1.0 - math.cos(a)) * K @ K


def _check_single_tree(msgs):
    """Over the whole run (/tf and /tf_static): every child has one parent, one root, no cycle."""
    parent = {}
    for topic in ("/tf", "/tf_static"):
        for m in msgs[topic]:
            for tr in m.ros_msg.transforms:
                assert parent.setdefault(tr.child_frame_id, tr.header.frame_id) == tr.header.frame_id, tr.child_frame_id
    roots = set(parent.values()) - set(parent)
    assert roots == {"map"}
    for f in parent:
        seen = {f}
        while f in parent:
            f = parent[f]
            assert f not in seen
            seen.add(f)
    return parent


@pytest.mark.parametrize("which", ["run", "run_truth"])
def test_tf_is_one_tree_whose_arm_chain_is_export_urdfs(which, request):
    """The TF tree over the run is a single tree rooted at ``map`` (REP 105: map -> odom ->
    base_link -> the URDF's root link), and each joint of ``Model.to_urdf`` (parsed here) is an
    edge parent link -> child link at its origin moved by the joint's true angle at the tick."""
    plant, result, msgs = request.getfixturevalue(which)[:3]
    parent = _check_single_tree(msgs)
    joints = _urdf_joints(plant.to_urdf())
    root = plant.body_names[0]
    assert parent["odom"] == "map" and parent["base_link"] == "odom" and parent[root] == "base_link"
    assert parent["base_link_true"] == "map"
    children = {j[3] for j in joints}
    assert {root} | children == {
        f for f in parent if f not in ("map_ned", "odom", "base_link", "base_link_true", "dvl_link")
    }
    names = list(plant.joint_names)
    static = msgs["/tf_static"]
    for k in (0, len(result.t) // 2, len(result.t) - 1):
        edges = _tf_lookup(msgs["/tf"], static, int(round(result.t[k] * 1e9)))
        qj = dict(zip(names, result.q[k, 7:]))
        for name, kind, par, child, R0, p0, axis, mimic in joints:
            got_parent, R, p = edges[child]
            assert got_parent == par, child
            a = qj[mimic[0]] * mimic[1] + mimic[2] if mimic else qj.get(name, 0.0)
            if kind in ("revolute", "continuous"):
                R_exp, p_exp = R0 @ _axis_angle(axis, a), p0
            elif kind == "prismatic":
                R_exp, p_exp = R0, p0 + R0 @ (axis * a)
            else:
                R_exp, p_exp = R0, p0
            assert np.allclose(R, R_exp, atol=1e-9) and np.allclose(p, p_exp, atol=1e-9), name


def test_tf_places_the_robot_at_the_estimate_and_the_truth_on_its_own_frame(run):
    """map -> odom -> base_link is the map estimate (/uvms/odometry/estimate), odom -> base_link
    the odometry (/uvms/odometry/odom), base_link_true the truth; every link lies where
    uvms.frame_pose puts it for the estimated vehicle pose and the true joint angles."""
    plant, result, msgs, _, sensing = run
    data = plant.create_data()
    static = msgs["/tf_static"]
    for k in (0, len(result.t) // 2, len(result.t) - 1):
        t_ns = int(round(result.t[k] * 1e9))
        edges = _tf_lookup(msgs["/tf"], static, t_ns)
        est = next(m.ros_msg for m in msgs["/uvms/odometry/estimate"] if m.log_time_ns == t_ns)
        odo = next(m.ros_msg for m in msgs["/uvms/odometry/odom"] if m.log_time_ns == t_ns)
        tru = next(m.ros_msg for m in msgs["/uvms/odometry/truth"] if m.log_time_ns == t_ns)
        assert (est.header.frame_id, est.child_frame_id, odo.header.frame_id, tru.child_frame_id) == (
            "map",
            "base_link",
            "odom",
            "base_link_true",
        )
        R, p = _in_map(edges, "base_link")
        Re, pe = _pose(est)
        assert np.allclose(R, Re, atol=1e-9) and np.allclose(p, pe, atol=1e-9)
        _, Ro, po = edges["base_link"]
        Rd, pd = _pose(odo)
        assert np.allclose(Ro, Rd, atol=1e-12) and np.allclose(po, pd, atol=1e-12)
        R, p = _in_map(edges, "base_link_true")
        assert np.allclose(p, R_ENU_NED @ result.q[k, :3], atol=1e-12)  # ENU: x east = y NED, z up = -z NED
        assert np.allclose(R, R_ENU_NED @ matrix_from_quat(result.q[k, 3:7]) @ R_FRD_FLU, atol=1e-9)
        e = sensing.nav_log[k].estimate
        assert abs(sensing.nav_log[k].t - result.t[k]) < 1e-9
        q_est = np.concatenate([e.p_WB, e.quat_WB, result.q[k, 7:]])
        for f in plant.frame_names:
            T = frame_pose(plant, data, q_est, f)
            R, p = _in_map(edges, f)
            assert np.allclose(p, R_ENU_NED @ T[:3, 3], atol=1e-9), f
            assert np.allclose(R, R_ENU_NED @ T[:3, :3], atol=1e-9), f


def test_without_sensing_odom_is_the_truth(run_truth):
    """Without sensing the controller has the truth: map -> odom is the identity, odom -> base_link
    the true pose, and /uvms/joint_states the true joint state at every tick."""
    plant, result, msgs, _ = run_truth
    assert "/uvms/odometry/estimate" not in msgs and "/uvms/imu" not in msgs
    for k in (0, len(result.t) - 1):
        edges = _tf_lookup(msgs["/tf"], msgs["/tf_static"], int(round(result.t[k] * 1e9)))
        _, R, p = edges["odom"]
        assert np.allclose(R, np.eye(3)) and np.allclose(p, 0.0)
        assert all(
            np.allclose(a, b, atol=1e-12) for a, b in zip(_in_map(edges, "base_link"), _in_map(edges, "base_link_true"))
        )
    js = msgs["/uvms/joint_states"]
    assert len(js) == len(result.t)
    assert np.allclose(js[-1].ros_msg.position, result.q[-1, 7:], atol=0)


def test_robot_description_and_joint_states_match_the_exported_urdf(run):
    """/robot_description is Model.to_urdf, latched (transient local, in the MCAP channel's QoS
    and in metadata.yaml), as is /tf_static; /uvms/joint_states names the URDF's moving joints."""
    import yaml
    from mcap.reader import make_reader

    plant, result, msgs, folder, _ = run
    urdf = plant.to_urdf()
    assert [m.ros_msg.data for m in msgs["/robot_description"]] == [urdf]
    moving = [j[0] for j in _urdf_joints(urdf) if j[1] != "fixed" and j[7] is None]
    assert sorted(msgs["/uvms/joint_states"][0].ros_msg.name) == sorted(moving)
    with open(folder / "run.mcap", "rb") as f:
        channels = make_reader(f).get_summary().channels.values()
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    in_yaml = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
        for t in meta["topics_with_message_count"]
    }
    for ch in channels:
        for text in (ch.metadata["offered_qos_profiles"], in_yaml[ch.topic]):
            (qos,) = yaml.safe_load(text)
            latched = ch.topic in ("/tf_static", "/robot_description")
            assert qos["durability"] == (1 if latched else 2), ch.topic  # rmw: 1 transient local, 2 volatile
            assert qos["reliability"] == 1 and qos["history"] == 1  # reliable, keep last
            assert qos["depth"] == (1 if latched else 10)


def test_every_message_decodes_with_rosbags_and_the_counts_match(run):
    """The run folder opens as a rosbag2 bag with rosbags' Reader (metadata.yaml), its message
    counts per topic are those in the file, and every message deserialises with rosbags' own
    type store (ROS 2 Jazzy's definitions) to the values mcap-ros2-support decodes."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    plant, result, msgs, folder, _ = run
    store = get_typestore(Stores.ROS2_JAZZY)
    got: dict = {}
    with Reader(folder) as bag:
        counts = {c.topic: c.msgcount for c in bag.connections}
        assert bag.message_count == sum(len(v) for v in msgs.values())
        for conn, t_ns, raw in bag.messages():
            got.setdefault(conn.topic, []).append((t_ns, store.deserialize_cdr(raw, conn.msgtype)))
    assert counts == {k: len(v) for k, v in msgs.items()}
    assert {k: len(v) for k, v in got.items()} == counts
    for topic, ours in msgs.items():
        for (t_ns, a), b in zip(got[topic], ours):
            assert t_ns == b.log_time_ns
            if hasattr(a, "header"):
                assert (a.header.stamp.sec, a.header.stamp.nanosec, a.header.frame_id) == (
                    b.ros_msg.header.stamp.sec,
                    b.ros_msg.header.stamp.nanosec,
                    b.ros_msg.header.frame_id,
                )
    a, b = got["/uvms/odometry/estimate"][-1][1], msgs["/uvms/odometry/estimate"][-1].ros_msg
    assert list(a.pose.covariance) == list(b.pose.covariance) and a.pose.pose.position.x == b.pose.pose.position.x
    a, b = got["/tf"][-1][1], msgs["/tf"][-1].ros_msg
    assert [t.child_frame_id for t in a.transforms] == [t.child_frame_id for t in b.transforms]
    assert [t.transform.translation.z for t in a.transforms] == [t.transform.translation.z for t in b.transforms]


def test_odometry_covariances_are_the_filters(run):
    """The estimates carry the filter's covariance: positive definite, non-zero, and the pose's
    position block has the trace of the filter's position covariance (a rotation keeps it)."""
    plant, result, msgs, _, sensing = run
    for topic, field in (("/uvms/odometry/estimate", "P_map"), ("/uvms/odometry/odom", "P_odom")):
        for k in (1, len(result.t) - 1):
            m = msgs[topic][k].ros_msg
            P = getattr(sensing.nav_log[k], field)
            C = np.array(m.pose.covariance).reshape(6, 6)
            W = np.array(m.twist.covariance).reshape(6, 6)
            for c in (C, W):
                assert np.allclose(c, c.T) and np.linalg.eigvalsh(c).min() > 0, topic
            assert math.isclose(np.trace(C[:3, :3]), np.trace(P[:3, :3]), rel_tol=1e-12)
            assert math.isclose(np.trace(C[3:, 3:]), np.trace(P[6:9, 6:9]), rel_tol=1e-12)
    assert not np.any(msgs["/uvms/odometry/truth"][-1].ros_msg.pose.covariance)  # the truth is exact


def test_sensor_messages_mark_what_they_do_not_measure(run):
    """REP 145: an Imu covariance not provided starts with -1; every other covariance's diagonal
    is positive, and what the sensor does not measure (the DVL's angular rate, the acoustic
    fix's orientation) has a large variance, never zero."""
    msgs = run[2]
    imu, ahrs = msgs["/uvms/imu"][0].ros_msg, msgs["/uvms/ahrs"][0].ros_msg
    assert imu.orientation_covariance[0] == -1.0
    assert ahrs.angular_velocity_covariance[0] == -1.0 and ahrs.linear_acceleration_covariance[0] == -1.0
    for c in (imu.angular_velocity_covariance, imu.linear_acceleration_covariance, ahrs.orientation_covariance):
        assert np.all(np.diag(np.array(c).reshape(3, 3)) > 0)
    for topic, cov in (
        ("/uvms/dvl", lambda m: m.twist.covariance),
        ("/uvms/acoustic_fix", lambda m: m.pose.covariance),
    ):
        for m in msgs[topic]:
            d = np.diag(np.array(cov(m.ros_msg)).reshape(6, 6))
            assert np.all(d[:3] > 0) and np.all(d[:3] < 1.0), topic  # measured: its noise figure
            assert np.all(d[3:] == UNMEASURED_VARIANCE), topic
    for m in msgs["/uvms/dvl"]:
        assert m.ros_msg.twist.twist.angular.x == 0.0
    p = np.array([m.ros_msg.fluid_pressure for m in msgs["/uvms/pressure"]])
    assert all(m.ros_msg.variance > 0 for m in msgs["/uvms/pressure"]) and p.size


def test_cli_run_writes_mcap_and_rejects_bad_sensor_flags(tmp_path, capsys):
    """``uvms run --sensors nominal --mcap`` writes run.mcap beside the summary, whose nav_* keys
    report the estimate's error; a negative noise scale is one line on stderr, exit status 2."""
    import json

    from uvms.cli import main

    out = tmp_path / "run"
    rc = main(
        [
            "run",
            "--strategy",
            "coupled",
            "--goal",
            "2",
            "0",
            "-2",
            "--stiffness",
            "1e3",
            "--force",
            "50",
            "--sensors",
            "nominal",
            "--sensor-latency",
            "0.05",
            "--mcap",
            "--duration",
            "2",
            "--no-animation",
            "--out",
            str(out),
        ]
    )
    assert rc == 1  # a 2 s run never reaches the object: a failed run (docs/conventions.md), its files written
    assert (out / "run.mcap").stat().st_size > 0
    from rosbags.rosbag2 import Reader

    with Reader(out) as bag:  # the run folder is a rosbag2 bag
        assert "/uvms/acoustic_fix" in {c.topic for c in bag.connections}
    recorded = set(json.loads((out / "run.json").read_text())["files"])
    assert {"run.mcap", "metadata.yaml"} <= recorded
    s = json.loads((out / "summary.json").read_text())
    assert 0 < s["nav_position_rms_m"] < 0.1
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "run",
                "--strategy",
                "coupled",
                "--goal",
                "2",
                "0",
                "-2",
                "--stiffness",
                "1e3",
                "--force",
                "50",
                "--sensor-noise-scale",
                "-1",
            ]
        )
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--sensor-noise-scale" in err[0]


def test_joint_states_carry_the_drives_velocities(run):
    """The encoders' velocity channel (the drives' joint rates) fills JointState.velocity, within
    a few sigma of the logged true joint rates at the sample times."""
    plant, result, msgs = run[:3]
    js = msgs["/uvms/joint_states"]
    sigma = plant.sensors.encoders.velocity_noise_rad_s.value
    k = len(js) // 2
    m = js[k].ros_msg
    t = stamp(m)
    i = int(np.argmin(np.abs(result.t - t)))
    assert len(m.velocity) == plant.nj
    if abs(result.t[i] - t) < 1e-9:  # a sample at a control tick: the log holds its truth
        assert np.all(np.abs(np.array(m.velocity) - result.v[i, 6:]) < 6 * sigma + 1e-4)


def test_cli_sweep_mcap_writes_each_runs_mcap(tmp_path, capsys):
    """``uvms sweep SPEC --mcap`` writes run.mcap into every run's folder (listed in its manifest,
    decodable); a resumed sweep keeps it; --mcap with another runner is one line, exit status 2."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from uvms.cli import main

    spec = tmp_path / "s.yaml"
    spec.write_text(
        "name: m\nbase: {strategy: coupled, goal: [2.0, 0.0, -2.0], stiffness: 1.0e+3, force_des: 50.0, "
        "sensors: nominal, duration: 1.0}\ngrid: {sensor_seed: [0, 1]}\n"
    )
    out = tmp_path / "out"
    args = ["sweep", str(spec), "--out", str(out), "--workers", "1", "--no-progress", "--mcap"]
    assert main(args) == 0
    runs = sorted((out / "runs").iterdir())
    assert len(runs) == 2
    for d in runs:
        listed = (d / "run.json").read_text()
        assert "run.mcap" in listed and "metadata.yaml" in listed  # in the manifest: verified on resume
        with open(d / "run.mcap", "rb") as f:
            topics = {
                ch.topic for _, ch, _, _ in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()
            }
        assert {"/tf", "/uvms/imu", "/uvms/joint_states", "/uvms/odometry/estimate"} <= topics
    before = {d.name: (d / "run.mcap").stat().st_mtime_ns for d in runs}
    assert main(args) == 0  # resumed: nothing runs again
    assert {d.name: (d / "run.mcap").stat().st_mtime_ns for d in runs} == before
    settle = tmp_path / "settle.yaml"
    settle.write_text("name: s\nrunner: settle\nbase: {duration: 1.0}\n")
    capsys.readouterr()
    assert main(["sweep", str(settle), "--out", str(tmp_path / "s"), "--mcap", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--mcap" in err[0]
