"""A uvms run as a rosbag2 bag of ROS 2 messages (``uvms run --mcap``; docs/sensing.md).

``run.mcap`` (rosbag2's MCAP storage: profile ``ros2``, CDR messages, ``ros2msg`` schemas, each
channel's ``offered_qos_profiles``) and rosbag2's ``metadata.yaml`` beside it, so that
``ros2 bag``, ``rosbags``, Foxglove and PlotJuggler open the folder or the file. The messages are
encoded with ``mcap-ros2-support`` from the ROS 2 message definitions below (the interfaces' own
field lists, as ROS 2 publishes them).

Frames (REP 103, REP 105). uvms is NED (world) and FRD (vehicle); ROS tools expect ENU and FLU.
The conversion is made once, here, and only here. The tree, one root ``map``:

* ``map`` (ENU) -> ``odom`` (ENU) on ``/tf``: the map estimate (the navigation's filter with the
  acoustic position fixes) composed with the inverse of the odometry (its second filter, without
  the fixes: continuous, drifting slowly), so that ``map -> odom -> base_link`` is the map
  estimate and ``odom -> base_link`` is the odometry. Without sensing the controller has the
  truth: ``map -> odom`` is the identity and ``odom -> base_link`` the true pose;
* ``base_link`` (FLU) -> the model's root link (FRD, the exported URDF's first link) is static;
  below it the arm's joint chain exactly as ``uvms export-urdf`` has it (``Model.to_urdf``): each
  moving joint's parent link -> child link on ``/tf`` at the control ticks, at the true joint
  angles; each fixed joint (merged links, ``end_effector``) on ``/tf_static``;
* ``dvl_link`` (FLU axes at the DVL's mount) below the root link, static;
* ``map`` -> ``base_link_true`` (FLU) on ``/tf``: the true pose of the vehicle;
* ``map`` -> ``map_ned`` (x_ENU = y_NED, y_ENU = x_NED, z_ENU = -z_NED), static: uvms's world.

``/tf_static`` and ``/robot_description`` (std_msgs/String, the exported URDF) are latched:
transient-local durability, keep-last 1, in their channels' QoS metadata.

Topics: ``/tf``, ``/tf_static`` (tf2_msgs/TFMessage), ``/robot_description``,
``/uvms/odometry/truth`` (nav_msgs/Odometry, map -> base_link_true), ``/uvms/joint_states``
(sensor_msgs/JointState: the joints' names of the URDF; the encoders with sensing on, else the
truth at the control rate). With sensing on, at the control rate ``/uvms/odometry/estimate``
(map -> base_link, the map estimate) and ``/uvms/odometry/odom`` (odom -> base_link, the
odometry), each with the filter's covariances; and every reading at its own rate, stamped with
its sample time and logged at its arrival: ``/uvms/imu`` and ``/uvms/ahrs`` (sensor_msgs/Imu),
``/uvms/pressure`` (sensor_msgs/FluidPressure, absolute: 101325 Pa at the surface plus rho g
times the depth below it, ``z - surface_z``; uvms.sensing.sensors.absolute_pressure),
``/uvms/dvl`` (geometry_msgs/TwistWithCovarianceStamped), ``/uvms/acoustic_fix``
(geometry_msgs/PoseWithCovarianceStamped, the acoustic position fixes in ``map``),
``/uvms/wrench`` (geometry_msgs/WrenchStamped, the wrist sensor in the end-effector's frame).

What a message does not measure is marked as ROS does: -1 in the first element of a
sensor_msgs/Imu covariance (REP 145), elsewhere a variance of :data:`UNMEASURED_VARIANCE`
(the DVL's angular rate, the acoustic fix's orientation), never a zero one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from uvms.rotations import matrix_from_quat, quat_from_matrix
from uvms.sensing.sensors import absolute_pressure

_SEP = "=" * 80 + "\n"
_DEPS = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Quaternion": "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    "geometry_msgs/Pose": "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
    "geometry_msgs/PoseWithCovariance": "geometry_msgs/Pose pose\nfloat64[36] covariance\n",
    "geometry_msgs/Twist": "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
    "geometry_msgs/TwistWithCovariance": "geometry_msgs/Twist twist\nfloat64[36] covariance\n",
    "geometry_msgs/Wrench": "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n",
    "geometry_msgs/Transform": "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
    "geometry_msgs/TransformStamped": "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
}
_MSGS = {
    "sensor_msgs/msg/Imu": (
        "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
        "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n"
        "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n"
        "float64[9] linear_acceleration_covariance\n",
        ["std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Quaternion", "geometry_msgs/Vector3"],
    ),
    "sensor_msgs/msg/FluidPressure": (
        "std_msgs/Header header\nfloat64 fluid_pressure\nfloat64 variance\n",
        ["std_msgs/Header", "builtin_interfaces/Time"],
    ),
    "sensor_msgs/msg/JointState": (
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        ["std_msgs/Header", "builtin_interfaces/Time"],
    ),
    "geometry_msgs/msg/WrenchStamped": (
        "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
        ["std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Wrench", "geometry_msgs/Vector3"],
    ),
    "geometry_msgs/msg/TwistWithCovarianceStamped": (
        "std_msgs/Header header\ngeometry_msgs/TwistWithCovariance twist\n",
        [
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ],
    ),
    "nav_msgs/msg/Odometry": (
        "std_msgs/Header header\nstring child_frame_id\n"
        "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
        [
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ],
    ),
    "geometry_msgs/msg/PoseWithCovarianceStamped": (
        "std_msgs/Header header\ngeometry_msgs/PoseWithCovariance pose\n",
        [
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
        ],
    ),
    "std_msgs/msg/String": ("string data\n", []),
    "tf2_msgs/msg/TFMessage": (
        "geometry_msgs/TransformStamped[] transforms\n",
        [
            "geometry_msgs/TransformStamped",
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/Transform",
            "geometry_msgs/Vector3",
            "geometry_msgs/Quaternion",
        ],
    ),
}

R_ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # x_ENU = R_ENU_NED x_NED
R_FRD_FLU = np.diag([1.0, -1.0, -1.0])  # v_FRD = R_FRD_FLU v_FLU (and back: its own inverse)


def msgdef(name: str) -> str:
    """The concatenated ROS 2 message definition of ``name`` (the MCAP ros2msg encoding)."""
    text, deps = _MSGS[name]
    return text + "".join(f"{_SEP}MSG: {d}\n{_DEPS[d]}" for d in deps)


def _stamp(t: float) -> dict:
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _header(t: float, frame: str) -> dict:
    return {"stamp": _stamp(t), "frame_id": frame}


def _vec(v) -> dict:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _quat(R) -> dict:
    x, y, z, w = quat_from_matrix(R)
    return {"x": float(x), "y": float(y), "z": float(z), "w": float(w)}


def _tf(t: float, parent: str, child: str, R, p) -> dict:
    return {
        "header": _header(t, parent),
        "child_frame_id": child,
        "transform": {"translation": _vec(p), "rotation": _quat(R)},
    }


def _cov3(c) -> list:
    return [float(x) for x in np.asarray(c, dtype=float).reshape(9)]


def _cov6(c=None) -> list:
    """A 6 x 6 covariance, row-major (zeros when None)."""
    c = np.zeros((6, 6)) if c is None else np.asarray(c, dtype=float)
    return [float(x) for x in c.reshape(36)]


def _odometry(t, parent, child, p_W, R_WB, v_B, w_B, *, pose_cov=None, twist_cov=None) -> dict:
    """nav_msgs/Odometry of the NED/FRD pose and body velocities (ENU/FLU in the message); the
    covariances (6 x 6, already ENU/FLU) or zeros (the truth)."""
    return {
        "header": _header(t, parent),
        "child_frame_id": child,
        "pose": {
            "pose": {"position": _point(R_ENU_NED @ p_W), "orientation": _quat(R_ENU_NED @ R_WB @ R_FRD_FLU)},
            "covariance": _cov6(pose_cov),
        },
        "twist": {
            "twist": {"linear": _vec(R_FRD_FLU @ v_B), "angular": _vec(R_FRD_FLU @ w_B)},
            "covariance": _cov6(twist_cov),
        },
    }


def _point(p) -> dict:
    return {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])}


def _pose_T(p_W, R_WB) -> tuple[np.ndarray, np.ndarray]:
    """The NED/FRD pose as the ENU/FLU transform (R, p) of the ROS frame."""
    return R_ENU_NED @ R_WB @ R_FRD_FLU, R_ENU_NED @ np.asarray(p_W, dtype=float)


def covariances(P, R_WB, v_B, gyro_var) -> tuple[np.ndarray, np.ndarray]:
    """The 6 x 6 pose and twist covariances of nav_msgs/Odometry from the navigation filter's
    error-state covariance ``P`` (uvms.sensing.navigation: dp_W, dv_W, dtheta_W, db_g, ...).

    Pose: (dp, dtheta) of the world frame, to ENU (the rotation's error about the header frame's
    axes). Twist, in the child frame (FLU): v_B = R^T v_W, so dv_B = R^T dv + R^T [v_W]x dtheta;
    omega_B = gyro - b_g, so domega = -db_g plus the gyro's white noise per sample (``gyro_var``)."""
    P = np.asarray(P, dtype=float)
    J = np.zeros((6, P.shape[0]))
    J[0:3, 0:3] = R_ENU_NED
    J[3:6, 6:9] = R_ENU_NED
    pose = J @ P @ J.T
    R = np.asarray(R_WB, dtype=float)
    v_W = R @ np.asarray(v_B, dtype=float)
    K = np.zeros((6, P.shape[0]))
    K[0:3, 3:6] = R_FRD_FLU @ R.T
    K[0:3, 6:9] = R_FRD_FLU @ R.T @ _skew(v_W)
    K[3:6, 9:12] = -R_FRD_FLU
    twist = K @ P @ K.T
    twist[3:6, 3:6] += np.eye(3) * gyro_var
    return 0.5 * (pose + pose.T), 0.5 * (twist + twist.T)


def _skew(a) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


#: the frames this writer adds to the model's links (REP 105 and the sensors' mounts)
FRAMES = ("map", "map_ned", "odom", "base_link", "base_link_true", "dvl_link")


def arm_joints(model) -> tuple[list, list]:
    """The exported URDF's joints (``Model.to_urdf``) as TF edges: ``(moving, fixed)``, moving
    ``[(parent link, child link)]`` (placed at each tick from the kinematics), fixed
    ``[(parent link, child link, R, p)]`` (the merged links and ``end_effector``: static)."""
    moving = [(model.body_names[int(model.parent[i])], model.body_names[i]) for i in range(1, model.nb)]
    fixed = [
        (model.body_names[int(b)], f, np.asarray(R), np.asarray(p))
        for f, b, R, p in zip(model.frame_names, model.frame_body, model.frame_R, model.frame_p)
        if f not in model.body_names and f != "end_effector"
    ]
    fixed.append((model.body_names[model.ee_body], "end_effector", np.asarray(model.R_ee), np.asarray(model.p_ee)))
    clash = sorted(({model.body_names[0]} | {c for _, c in moving} | {f[1] for f in fixed}) & set(FRAMES))
    if clash:
        raise ValueError(
            f"model: link {clash[0]!r} has the name of a frame the MCAP adds (REP 105: {', '.join(FRAMES)})"
        )
    return moving, fixed


#: a ROS 2 QoS profile as rosbag2 records a publisher's (``offered_qos_profiles``, metadata
#: version 8: the rmw enums as integers): reliable, volatile, keep-last 10; latched: transient
#: local, keep-last 1 (what tf2's static broadcaster and robot_state_publisher offer)
_INFINITE = {"sec": 9223372036, "nsec": 854775807}


def qos_profile(latched: bool) -> dict:
    """rosbag2's record of one offered QoS profile (history 1 keep-last, reliability 1 reliable,
    durability 1 transient local or 2 volatile, liveliness 1 automatic)."""
    return {
        "history": 1,
        "depth": 1 if latched else 10,
        "reliability": 1,
        "durability": 1 if latched else 2,
        "deadline": dict(_INFINITE),
        "lifespan": dict(_INFINITE),
        "liveliness": 1,
        "liveliness_lease_duration": dict(_INFINITE),
        "avoid_ros_namespace_conventions": False,
    }


LATCHED = ("/tf_static", "/robot_description")
UNMEASURED_VARIANCE = 1e6  # (rad/s)^2, rad^2: what a message carries but its sensor does not measure
ROSBAG2_VERSION = 8  # metadata.yaml's format (rosbag2 of ROS 2 Jazzy)


def _qos_yaml(topic: str) -> str:
    import yaml

    return yaml.safe_dump([qos_profile(topic in LATCHED)], sort_keys=False).strip()


class _Out:
    """The MCAP writer: rosbag2's layout (channels with their QoS), messages encoded by
    mcap-ros2-support from the definitions above."""

    def __init__(self, f) -> None:
        from uvms.extras import require

        with require("mcap", "run.mcap"):
            from mcap.well_known import SchemaEncoding
            from mcap.writer import CompressionType, Writer
            from mcap_ros2._dynamic import serialize_dynamic  # mcap-ros2-support's encoders (its Writer's own)

        self._serializer = serialize_dynamic
        self.w = Writer(f, compression=CompressionType.ZSTD)
        self.w.start(profile="ros2", library="uvms")
        self._encoding = SchemaEncoding.ROS2
        self.schemas: dict = {}  # type -> (schema id, encoder)
        self.channels: dict[str, int] = {}
        self.types: dict[str, str] = {}  # topic -> type
        self.counts: dict[str, int] = {}
        self.t_min: int | None = None  # ns, the first and last messages' log times
        self.t_max: int | None = None

    def write(self, topic: str, kind: str, msg: dict, log_t: float, pub_t: float | None = None) -> None:
        if kind not in self.schemas:
            text = msgdef(kind)
            sid = self.w.register_schema(kind, self._encoding, text.encode())
            self.schemas[kind] = (sid, self._serializer(kind, text)[kind])
        sid, encode = self.schemas[kind]
        if topic not in self.channels:
            self.channels[topic] = self.w.register_channel(
                topic, "cdr", sid, metadata={"offered_qos_profiles": _qos_yaml(topic)}
            )
            self.types[topic] = kind
        ns = int(round(log_t * 1e9))
        self.w.add_message(
            self.channels[topic],
            log_time=ns,
            data=encode(msg),
            publish_time=int(round((log_t if pub_t is None else pub_t) * 1e9)),
            sequence=self.counts.get(topic, 0),
        )
        self.counts[topic] = self.counts.get(topic, 0) + 1
        self.t_min = ns if self.t_min is None else min(self.t_min, ns)
        self.t_max = ns if self.t_max is None else max(self.t_max, ns)

    def bag_info(self, file_name: str) -> dict:
        """rosbag2's ``rosbag2_bagfile_information`` of what was written."""
        t0 = self.t_min or 0
        duration = (self.t_max or 0) - t0
        n = sum(self.counts.values())
        return {
            "version": ROSBAG2_VERSION,
            "storage_identifier": "mcap",
            "relative_file_paths": [file_name],
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": t0},
            "message_count": n,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": topic,
                        "type": self.types[topic],
                        "serialization_format": "cdr",
                        "offered_qos_profiles": _qos_yaml(topic),
                        "type_description_hash": "",
                    },
                    "message_count": self.counts[topic],
                }
                for topic in self.channels
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [
                {
                    "path": file_name,
                    "starting_time": {"nanoseconds_since_epoch": t0},
                    "duration": {"nanoseconds": duration},
                    "message_count": n,
                }
            ],
            "custom_data": None,
            "ros_distro": "jazzy",
        }


def write_mcap(path, model, result, sensing=None) -> Path:
    """Write ``result`` (a uvms.sim.TimeSeries of ``model``) to ``path`` as MCAP; with ``sensing``
    (the run's uvms.sensing.Sensing), its readings and the estimates too. Messages are written in
    order of their log time (their arrival). :func:`write_bag` also writes rosbag2's
    ``metadata.yaml``."""
    return _write(Path(path), model, result, sensing)[0]


def write_bag(folder, model, result, sensing=None, name: str = "run.mcap") -> list[Path]:
    """``folder/name`` (:func:`write_mcap`) and rosbag2's ``folder/metadata.yaml`` beside it,
    so that the folder opens as a bag (``ros2 bag info``, ``rosbags.rosbag2.Reader``)."""
    import yaml

    folder = Path(folder)
    path, info = _write(folder / name, model, result, sensing)
    meta = folder / "metadata.yaml"
    tmp = meta.with_name(meta.name + ".part")
    tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False))
    tmp.replace(meta)
    return [path, meta]


def _write(path: Path, model, result, sensing) -> tuple[Path, dict]:
    from uvms.dynamics.api import frame_pose

    root = model.body_names[0]
    moving, fixed = arm_joints(model)
    events: list[tuple[float, int, str, str, dict]] = []  # (log time, order, topic, type, message)
    data = model.create_data()
    t_arr = np.asarray(result.t, dtype=float)
    static = [
        _tf(0.0, "map", "map_ned", R_ENU_NED, np.zeros(3)),  # x_map = R_ENU_NED x_map_ned
        _tf(0.0, "base_link", root, R_FRD_FLU, np.zeros(3)),
    ]  # x_base_link = R_FRD_FLU x_root
    static += [_tf(0.0, parent, child, R, p) for parent, child, R, p in fixed]
    if sensing is not None:
        static.append(_tf(0.0, root, "dvl_link", R_FRD_FLU, np.asarray(model.sensors.dvl.xyz.value, float)))
    events.append((0.0, 0, "/tf_static", "tf2_msgs/msg/TFMessage", {"transforms": static}))
    events.append((0.0, 0, "/robot_description", "std_msgs/msg/String", {"data": model.to_urdf()}))
    nav = _nav_at(sensing, t_arr)
    gyro_var = 0.0
    if sensing is not None:
        imu = sensing.estimate.sensors.imu
        gyro_var = float((sensing.noise_scale * imu.gyro_noise_density.value) ** 2 * imu.rate_hz.value)
    for k, t in enumerate(t_arr):
        q, v = result.q[k], result.v[k]
        R_WB = matrix_from_quat(q[3:7])
        rec = nav[k]
        if rec is None:  # the controller's state is the truth: odom -> base_link is the true pose
            tfs = [_tf(t, "map", "odom", np.eye(3), np.zeros(3)), _tf(t, "odom", "base_link", *_pose_T(q[:3], R_WB))]
        else:
            e = rec.estimate
            R_map, p_map = _pose_T(e.p_WB, matrix_from_quat(e.quat_WB))
            R_odo, p_odo = _pose_T(e.p_OB, matrix_from_quat(e.quat_OB))
            R_mo = R_map @ R_odo.T  # map -> odom = (map -> base_link) (odom -> base_link)^-1
            tfs = [_tf(t, "map", "odom", R_mo, p_map - R_mo @ p_odo), _tf(t, "odom", "base_link", R_odo, p_odo)]
        tfs.append(_tf(t, "map", "base_link_true", *_pose_T(q[:3], R_WB)))
        poses = {}
        for parent, child in moving:
            for f in (parent, child):
                if f not in poses:
                    poses[f] = frame_pose(model, data, q, f)
            T = np.linalg.solve(poses[parent], poses[child])
            tfs.append(_tf(t, parent, child, T[:3, :3], T[:3, 3]))
        events.append((t, 1, "/tf", "tf2_msgs/msg/TFMessage", {"transforms": tfs}))
        events.append(
            (
                t,
                2,
                "/uvms/odometry/truth",
                "nav_msgs/msg/Odometry",
                _odometry(t, "map", "base_link_true", q[:3], R_WB, v[:3], v[3:6]),
            )
        )
        if rec is not None:
            e = rec.estimate
            for topic, parent, p, quat, v_B, P in (
                ("/uvms/odometry/estimate", "map", e.p_WB, e.quat_WB, e.v_B, rec.P_map),
                ("/uvms/odometry/odom", "odom", e.p_OB, e.quat_OB, e.v_B_odom, rec.P_odom),
            ):
                R = matrix_from_quat(quat)
                pc, tc = covariances(P, R, v_B, gyro_var)
                events.append(
                    (
                        t,
                        3,
                        topic,
                        "nav_msgs/msg/Odometry",
                        _odometry(t, parent, "base_link", p, R, v_B, e.omega_B, pose_cov=pc, twist_cov=tc),
                    )
                )
        if sensing is None:
            events.append(
                (
                    t,
                    4,
                    "/uvms/joint_states",
                    "sensor_msgs/msg/JointState",
                    {
                        "header": _header(t, ""),
                        "name": list(model.joint_names),
                        "position": [float(x) for x in q[7:]],
                        "velocity": [float(x) for x in v[6:]],
                        "effort": [],
                    },
                )
            )
    if sensing is not None:
        events += _readings(model, sensing)
    events.sort(key=lambda e: (e[0], e[1]))
    tmp = path.with_name(path.name + ".part")
    with open(tmp, "wb") as f:
        out = _Out(f)
        for log_t, _, topic, kind, msg in events:
            out.write(topic, kind, msg, log_t)
        info = out.bag_info(path.name)
        import yaml

        out.w.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(info, sort_keys=False)})
        out.w.finish()
    tmp.replace(path)
    return path, info


def _nav_at(sensing, t_arr) -> list:
    """The navigation's record (uvms.sensing.NavRecord) at each tick of the log: the latest one
    at or before it (None without sensing, or before the first)."""
    if sensing is None or not getattr(sensing, "nav_log", None):
        return [None] * len(t_arr)
    from bisect import bisect_right

    log = sensing.nav_log
    ts = [r.t for r in log]
    return [log[i - 1] if (i := bisect_right(ts, t + 1e-9)) > 0 else None for t in t_arr]


def _readings(model, sensing) -> list:
    """The sensor readings as ROS messages: (arrival, order, topic, type, message)."""
    spec, s = model.sensors, sensing.noise_scale
    rho_g = model.water_density * model.gravity
    var = lambda x: float((s * x) ** 2)  # noqa: E731
    root = model.body_names[0]
    r_E = np.asarray(model.R_ee, dtype=float).T @ np.asarray(model.p_ee, dtype=float)  # the tool point in E
    out = []
    for r in sensing.readings_log:
        x, t = r.value, r.stamp
        msg: dict[str, Any]
        if r.sensor == "imu":
            g2, a2 = (
                var(spec.imu.gyro_noise_density.value) * spec.imu.rate_hz.value,
                var(spec.imu.accel_noise_density.value) * spec.imu.rate_hz.value,
            )
            msg = {
                "header": _header(t, "base_link"),
                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                "orientation_covariance": [-1.0] + [0.0] * 8,  # REP 145: no orientation
                "angular_velocity": _vec(R_FRD_FLU @ x[:3]),
                "angular_velocity_covariance": _cov3(np.eye(3) * g2),
                "linear_acceleration": _vec(R_FRD_FLU @ x[3:]),
                "linear_acceleration_covariance": _cov3(np.eye(3) * a2),
            }
            out.append((r.arrival, 10, "/uvms/imu", "sensor_msgs/msg/Imu", msg))
        elif r.sensor == "ahrs":
            from uvms.sensing.navigation import matrix_of_rpy

            c = np.diag([var(spec.ahrs.roll_pitch_noise_rad.value)] * 2 + [var(spec.ahrs.heading_noise_rad.value)])
            msg = {
                "header": _header(t, "base_link"),
                "orientation": _quat(R_ENU_NED @ matrix_of_rpy(x) @ R_FRD_FLU),
                "orientation_covariance": _cov3(c),
                "angular_velocity": _vec((0, 0, 0)),
                "angular_velocity_covariance": [-1.0] + [0.0] * 8,
                "linear_acceleration": _vec((0, 0, 0)),
                "linear_acceleration_covariance": [-1.0] + [0.0] * 8,
            }
            out.append((r.arrival, 11, "/uvms/ahrs", "sensor_msgs/msg/Imu", msg))
        elif r.sensor == "depth":
            msg = {
                "header": _header(t, root),
                "fluid_pressure": absolute_pressure(float(x[0]), model.surface_z, model.water_density, model.gravity),
                "variance": var(spec.depth.noise_m.value) * rho_g**2,
            }
            out.append((r.arrival, 12, "/uvms/pressure", "sensor_msgs/msg/FluidPressure", msg))
        elif r.sensor == "dvl":
            c = np.zeros((6, 6))
            c[:3, :3] = R_FRD_FLU @ r.covariance @ R_FRD_FLU
            c[3:, 3:] = np.eye(3) * UNMEASURED_VARIANCE  # the DVL does not measure the angular rate
            msg = {
                "header": _header(t, "dvl_link"),
                "twist": {"twist": {"linear": _vec(R_FRD_FLU @ x), "angular": _vec((0, 0, 0))}, "covariance": _cov6(c)},
            }
            out.append((r.arrival, 13, "/uvms/dvl", "geometry_msgs/msg/TwistWithCovarianceStamped", msg))
        elif r.sensor == "position":
            c = np.zeros((6, 6))
            c[:3, :3] = np.eye(3) * var(spec.position.sigma_m.value)  # isotropic: the same in ENU
            c[3:, 3:] = np.eye(3) * UNMEASURED_VARIANCE  # a position fix: no orientation
            msg = {
                "header": _header(t, "map"),
                "pose": {
                    "pose": {
                        "position": _point(R_ENU_NED @ x),
                        "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                    },
                    "covariance": _cov6(c),
                },
            }
            out.append((r.arrival, 14, "/uvms/acoustic_fix", "geometry_msgs/msg/PoseWithCovarianceStamped", msg))
        elif r.sensor == "encoders":
            qd = [] if r.velocity is None else [float(a) for a in r.velocity]  # the drives' velocities, if any
            msg = {
                "header": _header(t, ""),
                "name": list(model.joint_names),
                "position": [float(a) for a in x],
                "velocity": qd,
                "effort": [],
            }
            out.append((r.arrival, 15, "/uvms/joint_states", "sensor_msgs/msg/JointState", msg))
        elif r.sensor == "wrench":
            # the torque about the sensor's origin of the measured force at the tool point (a point
            # contact), as the controller's Measurement.wrench_E has it
            msg = {"header": _header(t, model.ee_frame), "wrench": {"force": _vec(x), "torque": _vec(np.cross(r_E, x))}}
            out.append((r.arrival, 16, "/uvms/wrench", "geometry_msgs/msg/WrenchStamped", msg))
    return out


def scenario_mcap_runner(config: dict):
    """The sweep's scenario runner that also writes each run's bag (``uvms sweep --mcap``):
    ``(summary, timeseries, {"run.mcap": bytes, "metadata.yaml": bytes})``, the run as
    :func:`write_bag` writes it for ``uvms run --mcap``."""
    import tempfile

    from uvms.scenario import ScenarioConfig, run_episode, setup, strategy_controller

    cfg = config if isinstance(config, ScenarioConfig) else ScenarioConfig.model_validate(config)
    s = setup(cfg)
    ep = run_episode(s, strategy_controller(s.config, s.estimate, s.plant))
    summary, result = ep.to_dict(), ep.result
    if result is None:
        return summary, None
    with tempfile.TemporaryDirectory() as tmp:
        paths = write_bag(tmp, s.plant, result, sensing=s.physics.simulator.sensing)
        files = {p.name: p.read_bytes() for p in paths}
    return summary, result.to_pandas(), files


scenario_mcap_runner.__dict__["runner_name"] = (
    "scenario"  # its sweep folders are the scenario runner's (uvms.experiments.sweep)
)
