"""The MCAP writer (uvms.viz.mcap): decodes with mcap-ros2-support, every topic at its rate with
monotonic stamps, and its TF tree puts the end-effector where uvms.frame_pose does."""
import math

import numpy as np
import pytest

pytest.importorskip("mcap_ros2")

from uvms.dynamics.api import frame_pose  # noqa: E402
from uvms.experiments.scenario import build, parse_config  # noqa: E402
from uvms.rotations import matrix_from_quat  # noqa: E402
from uvms.viz.mcap import R_ENU_NED, write_mcap  # noqa: E402

DURATION = 4.0


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    cfg = parse_config(dict(strategy="coupled", goal=[2.0, 0.0, -2.0], stiffness=1e3, force_des=50.0,
                            sensors="nominal", duration=DURATION))
    plant, est, sim, ctrl, q0 = build(cfg)
    result = sim.run(ctrl, DURATION, q0=q0)
    path = write_mcap(tmp_path_factory.mktemp("mcap") / "run.mcap", plant, result, sensing=sim.sensing)
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    msgs = {}
    with open(path, "rb") as f:
        for _, channel, message, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            msgs.setdefault(channel.topic, []).append(Msg(decoded, message.log_time))
    return plant, result, msgs


class Msg:
    def __init__(self, ros_msg, log_time_ns):
        self.ros_msg, self.log_time_ns = ros_msg, log_time_ns


def stamp(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def test_topics_counts_and_monotonic_stamps(run):
    plant, result, msgs = run
    spec = plant.sensors
    expected = {"/uvms/imu": "imu", "/uvms/ahrs": "ahrs", "/uvms/pressure": "depth", "/uvms/dvl": "dvl",
                "/uvms/joint_states": "encoders", "/uvms/wrench": "wrench"}
    assert set(expected) | {"/tf", "/tf_static", "/uvms/odometry/truth", "/uvms/odometry/estimate"} <= set(msgs)
    n_ticks = len(result.t)
    for topic in ("/tf", "/uvms/odometry/truth", "/uvms/odometry/estimate"):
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
    assert np.all(p > 101325.0 - plant.water_density * plant.gravity * 3.0)  # z ~ -1.5 m: above the origin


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


def test_tf_tree_puts_the_end_effector_where_frame_pose_does(run):
    plant, result, msgs = run
    data = plant.create_data()
    static = msgs["/tf_static"]
    for k in (0, len(result.t) // 2, len(result.t) - 1):
        t_ns = int(round(result.t[k] * 1e9))
        edges = _tf_lookup(msgs["/tf"], static, t_ns)
        assert set(plant.frame_names) <= set(edges)
        R, p = _in_map(edges, plant.ee_frame)
        T = frame_pose(plant, data, result.q[k], plant.ee_frame)
        assert np.allclose(p, R_ENU_NED @ T[:3, 3], atol=1e-9)
        assert np.allclose(R, R_ENU_NED @ T[:3, :3], atol=1e-9)
    odo = msgs["/uvms/odometry/truth"][-1].ros_msg
    pos = np.array([odo.pose.pose.position.x, odo.pose.pose.position.y, odo.pose.pose.position.z])
    assert np.allclose(pos, R_ENU_NED @ result.q[-1, :3], atol=1e-12)  # ENU: x east = y NED, z up = -z NED
    b = _in_map(_tf_lookup(msgs["/tf"], static, int(round(result.t[-1] * 1e9))), "base_link")
    o = odo.pose.pose.orientation
    assert np.allclose(matrix_from_quat([o.x, o.y, o.z, o.w]), b[0], atol=1e-9)


def test_cli_run_writes_mcap_and_rejects_bad_sensor_flags(tmp_path, capsys):
    """``uvms run --sensors nominal --mcap`` writes run.mcap beside the summary, whose nav_* keys
    report the estimate's error; a negative noise scale is one line on stderr, exit status 2."""
    import json

    from uvms.cli import main

    out = tmp_path / "run"
    rc = main(["run", "--strategy", "coupled", "--goal", "2", "0", "-2", "--stiffness", "1e3", "--force", "50",
               "--sensors", "nominal", "--sensor-latency", "0.05", "--mcap", "--duration", "2", "--no-animation",
               "--out", str(out)])
    assert rc == 1  # a 2 s run never reaches the object: a failed run (docs/conventions.md), its files written
    assert (out / "run.mcap").stat().st_size > 0
    s = json.loads((out / "summary.json").read_text())
    assert 0 < s["nav_position_rms_m"] < 0.1
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(["run", "--strategy", "coupled", "--goal", "2", "0", "-2", "--stiffness", "1e3", "--force", "50",
              "--sensor-noise-scale", "-1"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--sensor-noise-scale" in err[0]


def test_joint_states_carry_the_drives_velocities(run):
    """The encoders' velocity channel (the drives' joint rates) fills JointState.velocity, within
    a few sigma of the logged true joint rates at the sample times."""
    plant, result, msgs = run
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
    spec.write_text("name: m\nbase: {strategy: coupled, goal: [2.0, 0.0, -2.0], stiffness: 1.0e+3, force_des: 50.0, "
                    "sensors: nominal, duration: 1.0}\ngrid: {sensor_seed: [0, 1]}\n")
    out = tmp_path / "out"
    args = ["sweep", str(spec), "--out", str(out), "--workers", "1", "--no-progress", "--mcap"]
    assert main(args) == 0
    runs = sorted((out / "runs").iterdir())
    assert len(runs) == 2
    for d in runs:
        assert "run.mcap" in (d / "run.json").read_text()  # in the manifest: verified on resume
        with open(d / "run.mcap", "rb") as f:
            topics = {ch.topic for _, ch, _, _ in make_reader(f, decoder_factories=[DecoderFactory()])
                      .iter_decoded_messages()}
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
