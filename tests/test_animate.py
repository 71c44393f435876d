"""``uvms animate``: link poses against uvms's own kinematics, the HTML in headless Chromium
(the robot is drawn, it moves, nothing is fetched, no console errors), a second model with URDF
visual geometry of every kind, a replay ghost, and bad run folders."""

from __future__ import annotations

import base64
import io
import json
import math
import os
import select
import shlex
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pinocchio as pin
import pytest

import uvms
from uvms.cli import main
from uvms.files import read_manifest, recorded_files, verify_manifest
from uvms.viz import animate as A

DATA = Path(__file__).parent / "data"
RIG = DATA / "animate_rig"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs Debian's)")


# ------------------------------------------------------------------------------------------- helpers
def _rig():
    """The test rig: its model YAML, or the bare URDF where the loader takes one (kernel redesign)."""
    try:
        return uvms.load_model(RIG / "rig.yaml")
    except uvms.ModelError:
        return uvms.load_model(RIG / "rig.urdf")


def _f32(b64: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(b64), dtype="<f4")


def _same_rotation(qa: np.ndarray, R: np.ndarray) -> float:
    from scipy.spatial.transform import Rotation

    return float(np.max(np.abs(Rotation.from_quat(qa).as_matrix() - R)))


@pytest.fixture(scope="module")
def nessie_run(tmp_path_factory):
    """A 12 s coupled run of nessie-hdt, written as `uvms run` writes it; the arm unfolds in it."""
    from uvms.scenario import run_scenario

    out = run_scenario(dict(strategy="coupled", goal=(2.0, 0.0, -2.0), stiffness=1e4, force_des=50.0, duration=12.0))
    d = tmp_path_factory.mktemp("run")
    (d / "config.json").write_text(out.config.model_dump_json(indent=2))
    (d / "summary.json").write_text(json.dumps(out.summary, default=float))
    out.result.to_pandas().to_csv(d / "timeseries.csv", index=False)
    return d


def _rig_run(d: Path, model, n: int = 121) -> Path:
    """A made-up run of the rig: the hull drifts and turns, both joints swing (columns out of order)."""
    t = np.linspace(0.0, 12.0, n)
    yaw = 0.3 * np.sin(0.4 * t)
    cols = {
        "t": t,
        "q_knuckle": 1.2 * np.sin(0.5 * t),
        "x": 0.05 * t,
        "y": 0.0 * t,
        "z": 0.5 + 0.0 * t,
        "qx": 0 * t,
        "qy": 0 * t,
        "qz": np.sin(yaw / 2),
        "qw": np.cos(yaw / 2),
        "q_turret": 1.5 * np.sin(0.3 * t),
    }
    d.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(cols).to_csv(d / "timeseries.csv", index=False)
    (d / "config.json").write_text(json.dumps({"model": str(model.source_path)}))
    return d


class Chromium:
    """Headless Chromium driven over the DevTools protocol on a pipe (stdlib only)."""

    FLAGS = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--hide-scrollbars",
        "--mute-audio",
    ]

    def __init__(self, size=(900, 600)):
        self.size = size
        self.profile = tempfile.mkdtemp(prefix="uvms-chromium-")
        r_in, self._w = os.pipe()
        self._r, w_out = os.pipe()
        args = [
            CHROMIUM,
            *self.FLAGS,
            f"--user-data-dir={self.profile}",
            f"--window-size={size[0]},{size[1]}",
            "--remote-debugging-pipe",
            "about:blank",
        ]
        cmd = "exec " + " ".join(shlex.quote(a) for a in args) + f" 3<&{r_in} 4>&{w_out}"
        self.proc = subprocess.Popen(
            ["bash", "-c", cmd],
            pass_fds=(r_in, w_out),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(r_in)
        os.close(w_out)
        self._buf, self._id, self.events = b"", 0, []

    def send(self, method, params=None, session=None, timeout=60.0):
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._w, json.dumps(msg).encode() + b"\0")
        end = time.monotonic() + timeout
        while True:
            while b"\0" not in self._buf:
                left = end - time.monotonic()
                if left <= 0 or not select.select([self._r], [], [], left)[0]:
                    raise TimeoutError(f"chromium did not answer {method}")
                chunk = os.read(self._r, 1 << 20)
                if not chunk:
                    raise RuntimeError("chromium closed the DevTools pipe")
                self._buf += chunk
            raw, _, self._buf = self._buf.partition(b"\0")
            m = json.loads(raw)
            if m.get("id") == self._id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m["result"]
            self.events.append(m)

    def open(self, url: str):
        """Load ``url`` in a new tab and wait for every view to draw; returns (session, target)."""
        target = self.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        s = self.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for dom in ("Runtime", "Page", "Log", "Network"):
            self.send(f"{dom}.enable", session=s)
        self.send(
            "Emulation.setDeviceMetricsOverride",
            {"width": self.size[0], "height": self.size[1], "deviceScaleFactor": 1, "mobile": False},
            session=s,
        )
        self.send("Page.navigate", {"url": url}, session=s)
        end = time.monotonic() + 60
        while time.monotonic() < end:
            r = self.eval(
                s, "[document.readyState, window.uvmsReady || 0, document.querySelectorAll('.uvms-anim').length]"
            )
            if r and r[0] == "complete" and r[1] and r[1] == r[2]:
                return s, target
            time.sleep(0.1)
        raise TimeoutError(f"{url}: the views did not draw within 60 s")

    def eval(self, session, expr):
        return self.send("Runtime.evaluate", {"expression": expr, "returnByValue": True}, session=session)[
            "result"
        ].get("value")

    def shot(self, url: str) -> np.ndarray:
        import matplotlib.image as mpimg

        s, target = self.open(url)
        png = base64.b64decode(self.send("Page.captureScreenshot", {"format": "png"}, session=s)["data"])
        self.send("Target.closeTarget", {"targetId": target})
        return mpimg.imread(io.BytesIO(png), format="png")[:, :, :3]

    def problems(self) -> list[str]:
        """Console errors and warnings, uncaught exceptions, error log entries, and any request
        that is not for a file: or data: URL (the page must work offline)."""
        out = []
        for e in self.events:
            m, p = e.get("method"), e.get("params", {})
            if m == "Runtime.exceptionThrown":
                out.append("exception: " + json.dumps(p["exceptionDetails"])[:300])
            elif m == "Runtime.consoleAPICalled" and p["type"] in ("error", "warning", "assert"):
                out.append(
                    f"console.{p['type']}: " + " ".join(str(a.get("value", a.get("description"))) for a in p["args"])
                )
            elif m == "Log.entryAdded" and p["entry"]["level"] == "error":
                out.append("log: " + p["entry"]["text"])
            elif m == "Network.requestWillBeSent" and not p["request"]["url"].startswith(("file:", "data:")):
                out.append("request: " + p["request"]["url"])
        return out

    def close(self):
        try:
            self.send("Browser.close", timeout=10)
        except (RuntimeError, TimeoutError, OSError):
            pass
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._w)
        os.close(self._r)
        shutil.rmtree(self.profile, ignore_errors=True)


@pytest.fixture(scope="module")
def chromium():
    b = Chromium()
    yield b
    b.close()


def _diff(a: np.ndarray, b: np.ndarray, tol: float = 0.06) -> np.ndarray:
    """Pixels whose colour differs by more than ``tol`` (0..1) in any channel."""
    return np.max(np.abs(a - b), axis=2) > tol


# ------------------------------------------------------------------------------------------- kinematics
BLUEROV = Path(uvms.__file__).parent / "model" / "data" / "bluerov2_alpha5.yaml"


@pytest.mark.parametrize("which", ["nessie", "rig", "bluerov2-alpha5", "tree"])
def test_link_poses_agree_with_uvms_kinematics(which, nessie):
    """What the page draws (uvms.body_poses) against Pinocchio's forward kinematics of the URDF;
    "tree" is a bare URDF with a branch and prismatic, revolute and continuous joints (Pinocchio's
    cos/sin pair for the continuous one), in an order unlike the URDF's."""
    model = {
        "nessie": nessie,
        "rig": _rig(),
        "bluerov2-alpha5": uvms.load_model(BLUEROV),
        "tree": uvms.load_model(RIG / "tree.urdf"),
    }[which]
    rng = np.random.default_rng(7)
    qs = np.empty((20, model.nq))
    qs[:, :3] = rng.uniform(-2.0, 2.0, (20, 3))
    quat = rng.normal(size=(20, 4))
    qs[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    qs[:, 7:] = rng.uniform(np.maximum(model.lower, -3.0), np.minimum(model.upper, 3.0), (20, model.nj))
    P = A.body_trajectories(model, qs)
    rb = A.robot(model)
    assert rb.body_names == tuple(model.body_names)
    pm = rb.pin_model
    d = pm.createData()
    for k, q in enumerate(qs):
        qp = pin.neutral(pm)
        qp[:7] = q[:7]
        for (iq, nq), a in zip(rb.joint_q, q[7:]):  # a continuous joint is Pinocchio's (cos, sin)
            qp[iq : iq + nq] = (math.cos(a), math.sin(a)) if nq == 2 else (a,)
        pin.forwardKinematics(pm, d, qp)
        for b in range(model.nb):
            np.testing.assert_allclose(P[k, b, :3], d.oMi[b + 1].translation, atol=1e-10)
            assert _same_rotation(P[k, b, 3:], d.oMi[b + 1].rotation) < 1e-9
    # a NaN row is not drawn; a vehicle-only pose gives the vehicle's body alone
    q_nan = qs[:3].copy()
    q_nan[1, 4] = np.nan
    assert np.isnan(A.body_trajectories(model, q_nan)[1]).all()
    veh = A.body_trajectories(model, qs[:, :7])
    assert veh.shape == (20, 1, 7)
    np.testing.assert_allclose(veh[:, 0, :3], P[:, 0, :3], atol=1e-12)


def test_rig_shapes_from_urdf_visuals():
    """Every URDF visual becomes a shape on the right body, at the URDF's placement; the fixed
    tool link's box rides on its parent's body, offset by the fixed joint."""
    rb = A.robot(_rig())
    by_name = {s["name"]: s for s in rb.shapes}
    assert rb.body_names == ("hull", "upper", "fore")
    hull, cyl, ball, wedge, tool = (by_name[n] for n in ("hull_0", "upper_0", "fore_0", "fore_1", "tool_0"))
    assert hull["kind"] == "box" and hull["body"] == 0
    np.testing.assert_allclose(hull["size"], [0.8, 0.4, 0.25])
    np.testing.assert_allclose(hull["color"][:3], [1.0, 0.5, 0.1], atol=1e-6)
    assert cyl["kind"] == "cylinder" and cyl["body"] == 1 and cyl["radius"] == pytest.approx(0.04)
    assert cyl["length"] == pytest.approx(0.3)
    np.testing.assert_allclose(cyl["pos"], [0.15, 0, 0], atol=1e-12)
    # rpy (0, pi/2, 0): the cylinder's z axis along the link's x axis
    from scipy.spatial.transform import Rotation

    np.testing.assert_allclose(Rotation.from_quat(cyl["quat"]).apply([0, 0, 1]), [1, 0, 0], atol=1e-9)
    assert ball["kind"] == "sphere" and ball["body"] == 2
    assert wedge["kind"] == "mesh" and wedge["body"] == 2 and wedge["ntris"] == 8
    V = _f32(wedge["vertices"]).reshape(-1, 3)
    np.testing.assert_allclose(V.max(axis=0), [0.2, 0.05, 0.05], atol=1e-6)  # the URDF's scale applied
    assert tool["kind"] == "box" and tool["body"] == 2
    np.testing.assert_allclose(tool["pos"], [0.27, 0, 0], atol=1e-12)
    assert not any("(shape from inertia)" in s["name"] for s in rb.shapes)


def test_drawing_is_kept_and_drawn_again_when_a_mesh_changes(tmp_path, monkeypatch):
    """The animation's drawing (bodies and shapes) comes from the per-user cache once made: the
    same objects as Pinocchio's (robot()), without building them again; a changed mesh file makes
    it a miss (drawn again from the new mesh, and kept); with the cache off it is robot()'s."""
    rig = tmp_path / "rig"
    shutil.copytree(RIG, rig)
    monkeypatch.setenv("UVMS_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("UVMS_NO_CACHE", raising=False)
    model = uvms.load_model(rig / "rig.urdf")
    built = A._robot_cached

    def fresh():
        A._drawing_cached.cache_clear()
        A._robot_cached.cache_clear()

    fresh()
    made = A.drawing(model)
    rb = A.robot(model)
    assert made == (rb.body_names, rb.shapes)
    assert str(rig / "wedge.obj") in rb.files and len(list((tmp_path / "cache" / "drawing").iterdir())) == 1
    fresh()
    monkeypatch.setattr(A, "_robot_cached", lambda *a: pytest.fail("a kept drawing was built again"))
    assert A.drawing(model) == made
    monkeypatch.setattr(A, "_robot_cached", built)
    lines = [
        " ".join(["v", *(f"{2 * float(x):g}" for x in ln.split()[1:])]) if ln.startswith("v ") else ln
        for ln in (rig / "wedge.obj").read_text().splitlines()
    ]
    (rig / "wedge.obj").write_text("\n".join(lines) + "\n")  # the wedge twice as large
    fresh()
    again = A.drawing(model)
    mesh = lambda d: next(s for s in d[1] if s["kind"] == "mesh")  # noqa: E731
    np.testing.assert_allclose(_f32(mesh(again)["vertices"]), 2 * _f32(mesh(made)["vertices"]), rtol=1e-6)
    assert again == (A.robot(model).body_names, A.robot(model).shapes)
    monkeypatch.setenv("UVMS_NO_CACHE", "1")
    fresh()
    assert A.drawing(model) == again


def test_nessie_fallback_shapes_sized_from_inertia(nessie):
    """nessie-hdt has no visual geometry: its hull is the solid cylinder of its inertia (the
    URDF's r = 0.15 m, L = 1.7 m), each link a cylinder from its joint to the next."""
    rb = A.robot(nessie)
    hull = [s for s in rb.shapes if s["body"] == 0]
    assert len(hull) == 1 and hull[0]["kind"] == "cylinder"
    assert hull[0]["radius"] == pytest.approx(0.15, rel=1e-6)
    assert hull[0]["length"] == pytest.approx(1.7, rel=1e-6)
    links = [s for s in rb.shapes if s["kind"] == "cylinder" and s["body"] > 0]
    lengths = sorted(round(s["length"], 6) for s in links)
    # link2..link6 reach the next joint or the end-effector (0.35, 0.30, 0.08, 0.04, 0.03 m); link1,
    # whose child joint sits at its origin, spans twice its centre of mass (0.08 m)
    assert lengths == sorted([0.08, 0.35, 0.30, 0.08, 0.04, 0.03])


def test_subsample_at_most_30_fps():
    t = np.arange(0.0, 10.0005, 0.001)
    k = A.subsample(t, 30.0)
    assert k[0] == 0 and k[-1] == len(t) - 1
    assert np.all(np.diff(t[k]) >= 1 / 30 - 1e-9)
    assert len(k) <= 30 * 10 + 1
    t10 = np.arange(0.0, 5.01, 0.1)  # a 10 Hz log is kept whole
    assert len(A.subsample(t10)) == len(t10)


def test_api_errors_name_the_argument(nessie):
    t = np.arange(5) * 0.1
    q = np.tile(nessie.neutral(), (5, 1))
    with pytest.raises(uvms.ConfigError, match="q_sim"):
        A.animation_data(nessie, t, q[:, :9])
    with pytest.raises(uvms.ConfigError, match="q_sim: expected an array of shape"):
        A.animation_data(nessie, t, None)  # (a TypeError from deep inside, before)
    with pytest.raises(uvms.ConfigError, match="times"):
        A.animation_data(nessie, t[::-1], q)
    with pytest.raises(uvms.ConfigError, match="q_ghost"):
        A.animation_data(nessie, t, q, q_ghost=q[:, :5])
    with pytest.raises(uvms.ConfigError, match="f_W"):
        A.animation_data(nessie, t, q, f_W=np.zeros((5, 3)))
    with pytest.raises(uvms.ConfigError, match="plane"):
        A.animation_data(nessie, t, q, plane=((0, 0, 0), (0, 0, 0)))
    bad = q.copy()
    bad[2, 0] = np.nan
    with pytest.raises(uvms.ConfigError, match="q_sim"):
        A.animation_data(nessie, t, bad)


# ------------------------------------------------------------------------------------------- run folders
def test_run_folder_data_match_the_time_series(nessie_run, nessie):
    model, kw = A.load_run(nessie_run)
    df = pd.read_csv(nessie_run / "timeseries.csv")
    assert model.name == nessie.name and len(kw["times"]) == len(df)
    d = A.animation_data(model, **kw)
    np.testing.assert_allclose(_f32(d["ee"]).reshape(-1, 3), df[["ee_x", "ee_y", "ee_z"]], atol=1e-6)
    np.testing.assert_allclose(_f32(d["force"]).reshape(-1, 3), -df[["fx", "fy", "fz"]].to_numpy(), atol=1e-4)
    assert d["plane"]["point"] == [2.0, 0.0, -2.0] and d["plane"]["normal"] == [1.0, 0.0, 0.0]
    assert d["forceDes"] == 50.0
    # the end-effector logged by the simulator lies at the tip of the drawn arm: Pinocchio's pose of
    # the last link plus the URDF's fixed offset of the end-effector (0.03 m along its x)
    from scipy.spatial.transform import Rotation

    P = _f32(d["poses"]).reshape(len(df), model.nb, 7)
    tip = P[:, -1, :3] + Rotation.from_quat(P[:, -1, 3:]).apply([0.03, 0.0, 0.0])
    np.testing.assert_allclose(tip, df[["ee_x", "ee_y", "ee_z"]], atol=1e-5)


def test_animate_command_writes_one_offline_file(nessie_run, tmp_path, capsys):
    out = tmp_path / "a.html"
    assert main(["animate", str(nessie_run), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"wrote {out}" in err and "MB" in err
    text = out.read_text()
    assert text == A.animation_html(*A.load_run(nessie_run)[:1], **A.load_run(nessie_run)[1])  # deterministic
    assert text.count("<script src") == 0 and "<link" not in text and "importmap" not in text
    assert "THREE" in text and "UVMS.view" in text
    assert main(["animate", str(nessie_run), "-o", str(out)]) == 2  # an existing -o file is kept ...
    assert "--overwrite" in capsys.readouterr().err
    assert main(["animate", str(nessie_run), "-o", str(out), "--overwrite"]) == 0  # ... unless asked
    assert not list(tmp_path.glob(".*"))  # no temporary file left
    assert main(["animate", str(nessie_run)]) == 0  # default RUN_DIR/animation.html
    assert (nessie_run / "animation.html").stat().st_size == out.stat().st_size


def _bad(tmp_path, capsys, argv) -> str:
    assert main(["animate", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("uvms: error: ")
    return err


def test_bad_run_folders(tmp_path, capsys, nessie_run):
    assert "not a folder" in _bad(tmp_path, capsys, [str(tmp_path / "nope")])
    empty = tmp_path / "empty"
    empty.mkdir()
    assert "no time series" in _bad(tmp_path, capsys, [str(empty)])
    (empty / "sweep" / "runs").mkdir(parents=True)  # the top folder of a sweep or reproduction
    assert "the runs of a sweep or replay are in" in _bad(tmp_path, capsys, [str(empty)])
    # no config: which model ran is unknown
    d = tmp_path / "noconfig"
    d.mkdir()
    shutil.copy(nessie_run / "timeseries.csv", d)
    assert "neither config.json nor summary.json" in _bad(tmp_path, capsys, [str(d)])
    # an unknown model
    (d / "config.json").write_text(json.dumps({"model": "nessie-xyz"}))
    assert "nessie-xyz" in _bad(tmp_path, capsys, [str(d)])
    # the wrong model: the rig's joints are not in nessie's time series
    (d / "config.json").write_text(json.dumps({"model": str(_rig().source_path)}))
    err = _bad(tmp_path, capsys, [str(d)])
    assert "q_turret" in err and "wrong model" in err
    # a missing column
    df = pd.read_csv(nessie_run / "timeseries.csv").drop(columns=["q_elbow_pitch"])
    shutil.copy(nessie_run / "config.json", d)
    df.to_csv(d / "timeseries.csv", index=False)
    assert "q_elbow_pitch" in _bad(tmp_path, capsys, [str(d)])
    # a corrupt time series and a corrupt config
    (d / "timeseries.csv").write_bytes(b"\x00\xff garbage")
    assert "timeseries.csv" in _bad(tmp_path, capsys, [str(d)])
    (d / "config.json").write_text("{not json")
    assert "config.json" in _bad(tmp_path, capsys, [str(d)])
    # a bad output name
    assert "-o" in _bad(tmp_path, capsys, [str(nessie_run), "-o", str(tmp_path / "x.png")])


def test_sweep_run_folder_with_parquet(nessie_run, tmp_path):
    """A sweep's run folder (timeseries.parquet) gives the same view as the CSV."""
    d = tmp_path / "key"
    d.mkdir()
    shutil.copy(nessie_run / "config.json", d)
    pd.read_csv(nessie_run / "timeseries.csv").to_parquet(d / "timeseries.parquet", index=False)
    m1, k1 = A.load_run(nessie_run)
    m2, k2 = A.load_run(d)
    assert A.animation_html(m1, **k1) == A.animation_html(m2, **k2)


def test_diverged_run_drawn_up_to_its_last_finite_sample(nessie_run, tmp_path):
    d = tmp_path / "div"
    d.mkdir()
    shutil.copy(nessie_run / "config.json", d)
    df = pd.read_csv(nessie_run / "timeseries.csv")
    df.loc[50:, "x"] = np.nan
    df.to_csv(d / "timeseries.csv", index=False)
    _, kw = A.load_run(d)
    assert len(kw["times"]) == 50 and "diverged at t = 5.0 s" in kw["title"]
    df = pd.read_csv(nessie_run / "timeseries.csv")
    df.loc[70:, "fx"] = np.inf  # a drawn column, not the state, blows up first
    df.to_csv(d / "timeseries.csv", index=False)
    _, kw = A.load_run(d)
    assert len(kw["times"]) == 70 and "diverged at t = 7.0 s" in kw["title"]


# ------------------------------------------------------------------------------------------- the browser
HIDE = "hide=trail,ref,force,overlay,ui,plane,grid"


@needs_chromium
def test_browser_draws_the_robot_and_it_moves(nessie_run, chromium, tmp_path):
    html = tmp_path / "nessie.html"
    assert main(["animate", str(nessie_run), "-o", str(html)]) == 0
    df = pd.read_csv(nessie_run / "timeseries.csv")
    t1, t2 = 2.0, 11.0
    j1 = df.loc[np.isclose(df.t, t1), [f"q_{j}" for j in uvms.load_model("nessie-hdt").joint_names]].to_numpy()
    j2 = df.loc[np.isclose(df.t, t2), [f"q_{j}" for j in uvms.load_model("nessie-hdt").joint_names]].to_numpy()
    assert np.max(np.abs(j1 - j2)) > 0.5  # the arm really moves between the two times
    url = html.as_uri()
    full = [chromium.shot(f"{url}#t={t}&{HIDE}") for t in (t1, t2)]
    arm = [chromium.shot(f"{url}#t={t}&{HIDE},vehicle") for t in (t1, t2)]
    empty = chromium.shot(f"{url}#t={t1}&{HIDE},robot")
    n = empty.shape[0] * empty.shape[1]
    robot_px = [_diff(f, empty) for f in full]
    arm_px = [_diff(a, empty) for a in arm]
    for r, a in zip(robot_px, arm_px):
        assert r.sum() > 0.002 * n  # the robot is drawn
        assert a.sum() > 0.0005 * n  # and its arm
    moved = _diff(arm[0], arm[1])
    assert moved.sum() > 0.0005 * n  # the arm moves ...
    assert (moved & (arm_px[0] | arm_px[1])).sum() >= 0.95 * moved.sum()  # ... and only where the arm is
    assert not _diff(full[0], chromium.shot(f"{url}#t={t1}&{HIDE}")).any()  # a seek is deterministic
    # the whole page as a user opens it: everything on, playing; the play button and slider work
    s, target = chromium.open(url)
    time.sleep(0.5)
    clock = chromium.eval(s, "document.querySelector('.uvms-bar span').textContent")
    assert float(clock.split("/")[0]) > 0.0  # it plays on opening
    chromium.eval(s, "document.querySelector('.uvms-bar button').click()")  # pause
    c1 = chromium.eval(s, "document.querySelector('.uvms-bar span').textContent")
    time.sleep(0.3)
    assert chromium.eval(s, "document.querySelector('.uvms-bar span').textContent") == c1
    ov = chromium.eval(s, "document.querySelector('.uvms-overlay').textContent")
    assert all(k in ov for k in ("normal force", "depth", "roll", "pitch"))
    chromium.send("Target.closeTarget", {"targetId": target})
    assert chromium.problems() == []


@needs_chromium
def test_browser_second_model_and_ghost(tmp_path, chromium, capsys):
    """The rig (URDF boxes, cylinder, sphere, OBJ mesh, fixed link) from `uvms animate`, and a
    replay-style ghost.csv drawn beside it."""
    rig = _rig()
    d = _rig_run(tmp_path / "rig", rig)
    assert main(["animate", str(d)]) == 0
    url = (d / "animation.html").as_uri()
    empty = chromium.shot(f"{url}#t=3&{HIDE},robot")
    a, b = (chromium.shot(f"{url}#t={t}&{HIDE}") for t in (3, 9))
    n = empty.size / 3
    assert _diff(a, empty).sum() > 0.002 * n and _diff(a, b).sum() > 0.0005 * n
    # a ghost: the hull 0.6 m to starboard of the simulated one
    df = pd.read_csv(d / "timeseries.csv")
    g = df[["t", "x", "y", "z", "qx", "qy", "qz", "qw"]].copy()
    g["y"] += 0.6
    g.to_csv(d / "ghost.csv", index=False)
    assert main(["animate", str(d)]) == 0
    _, kw = A.load_run(d)
    np.testing.assert_allclose(kw["q_ghost"][:, 1], df["y"] + 0.6, atol=1e-12)
    ghost = chromium.shot(f"{url}#t=3&{HIDE},robot")
    assert _diff(ghost, empty).sum() > 0.002 * n  # the ghost is drawn where no robot is
    assert chromium.problems() == []


@needs_chromium
def test_several_views_in_one_page(nessie_run, chromium, tmp_path):
    """The embedding API (one library, several views), as report pages use it."""
    model, kw = A.load_run(nessie_run)
    t, q = kw.pop("times"), kw.pop("q_sim")
    views = [
        A.animation_fragment(A.animation_data(model, t, q, autoplay=False, **kw), element_id=f"v{i}", height="300px")
        for i in range(2)
    ]
    page = tmp_path / "two.html"
    page.write_text(
        "<!doctype html><html><head><meta charset='utf-8'>"
        + A.animation_scripts()
        + "</head><body>"
        + "".join(views)
        + "</body></html>"
    )
    s, target = chromium.open(page.as_uri() + "#t=5")
    assert chromium.eval(s, "window.uvmsReady") == 2
    chromium.send("Target.closeTarget", {"targetId": target})
    assert chromium.problems() == []


def test_uvms_run_writes_the_animation(tmp_path, capsys):
    """`uvms run` leaves animation.html in its folder (same as `uvms animate` would write);
    --no-animation leaves it out."""
    run = [
        "run",
        "--strategy",
        "coupled",
        "--goal",
        "2",
        "0",
        "-2",
        "--stiffness",
        "1e4",
        "--force",
        "50",
        "--duration",
        "1",
    ]
    assert main([*run, "--out", str(tmp_path / "a")]) == 1  # 1 s: no contact, a failed run (docs/conventions.md)
    html = (tmp_path / "a" / "animation.html").read_text()
    assert main(["animate", str(tmp_path / "a")]) == 0  # replaces it, identically
    assert (tmp_path / "a" / "animation.html").read_text() == html
    assert main([*run, "--out", str(tmp_path / "c"), "--no-animation"]) == 1
    assert not (tmp_path / "c" / "animation.html").exists()
    # an animation written later into the run folder is recorded in its run.json: the manifest stays
    # true, and a rerun (which writes none) removes it with the earlier run's other files
    assert main(["animate", str(tmp_path / "c")]) == 0
    assert verify_manifest(tmp_path / "c") == (True, "ok")
    assert "animation.html" in recorded_files(read_manifest(tmp_path / "c"))
    assert main([*run, "--out", str(tmp_path / "c"), "--no-animation"]) == 1
    assert not (tmp_path / "c" / "animation.html").exists() and verify_manifest(tmp_path / "c")[0]


def test_resample_q_interpolates_poses():
    """Positions linearly; the quaternion halfway between two yaws is the mean yaw, whichever
    sign the recording gives it; NaN outside the recording."""
    from scipy.spatial.transform import Rotation

    t_src = np.array([0.0, 1.0])
    qa = Rotation.from_euler("z", 0.2).as_quat()
    qb = -Rotation.from_euler("z", 0.6).as_quat()  # the same rotation as +q
    Q = np.array([[0, 0, 0, *qa], [1, 2, 3, *qb]])
    out = A.resample_q(t_src, Q, [0.5, 2.0])
    np.testing.assert_allclose(out[0, :3], [0.5, 1.0, 1.5])
    assert Rotation.from_quat(out[0, 3:7]).as_euler("ZYX")[0] == pytest.approx(0.4, abs=1e-9)
    assert np.isnan(out[1]).all()
    with pytest.raises(uvms.ConfigError, match="q_src"):
        A.resample_q(t_src, Q[:, :5], [0.5])


@pytest.fixture(scope="module")
def replay_out(tmp_path_factory):
    """`uvms replay` of the shipped Hinsdale excerpt (6 s of a pool run, BlueROV2 + Alpha 5)."""
    out = tmp_path_factory.mktemp("replay") / "out"
    assert (
        main(["replay", str(DATA / "hinsdale" / "traj012-3"), "--out", str(out), "--workers", "1", "--no-progress"])
        == 0
    )
    return out


def test_replay_output_folder_plays_with_its_ghost(replay_out, tmp_path, capsys):
    """`uvms animate DIR/runs/RUN` of a replay: the simulated UVMS and the recorded vehicle pose
    (ghost.csv) at the run's times, the recorded numbers in the overlay; the report's view is the same."""
    d = replay_out / "runs" / "traj012-3"
    assert main(["animate", str(d), "-o", str(tmp_path / "r.html")]) == 0
    capsys.readouterr()
    model, kw = A.load_run(d)
    assert model.name == "bluerov2-alpha5" and "replay of traj012-3" in kw["title"]
    g = pd.read_csv(d / "ghost.csv")
    inside = kw["times"] <= g.t.iloc[-1]
    np.testing.assert_allclose(kw["q_ghost"][inside, 2], np.interp(kw["times"][inside], g.t, g.z), atol=1e-12)
    assert np.isnan(kw["q_ghost"][~inside]).all()  # not drawn after the recording ends
    labels = [o[0] for o in kw["overlay"]]
    assert labels == ["depth z", "depth z (recorded)", "roll", "roll (recorded)", "pitch", "pitch (recorded)"]
    report = (replay_out / "report.html").read_text()
    view = json.dumps(A.animation_data(model, autoplay=False, **kw), separators=(",", ":")).replace("</", "<\\/")
    assert view in report
    # the top folder says where the runs are
    assert "the runs of a sweep or replay are in" in _bad(tmp_path, capsys, [str(replay_out)])
    # a cell that is not a number in the ghost or the time series, a ghost without the pose: one line each
    bad = tmp_path / "bad"
    shutil.copytree(d, bad)

    def spoil(name):
        lines = (d / name).read_text().splitlines()
        lines[5] = lines[5].replace(",", ",x", 1)
        (bad / name).write_text("\n".join(lines) + "\n")

    spoil("ghost.csv")
    assert "ghost.csv" in _bad(tmp_path, capsys, [str(bad)])
    (bad / "ghost.csv").write_text("t,x,y\n0,1,2\n")
    assert "ghost.csv needs columns" in _bad(tmp_path, capsys, [str(bad)])
    shutil.copy(d / "ghost.csv", bad)
    spoil("timeseries.csv")
    assert "not a number" in _bad(tmp_path, capsys, [str(bad)])


@needs_chromium
def test_browser_draws_the_replay_ghost(replay_out, chromium, tmp_path):
    """The ghost of `uvms animate` on a replay folder is drawn (pixels differ from the view with the
    ghost hidden too), and the report's embedded view draws in the browser without errors."""
    d = replay_out / "runs" / "traj012-3"
    html = tmp_path / "replay.html"
    assert main(["animate", str(d), "-o", str(html)]) == 0
    url = html.as_uri()
    ghost = chromium.shot(f"{url}#t=3&{HIDE},robot")
    empty = chromium.shot(f"{url}#t=3&{HIDE},robot,ghost")
    robot = chromium.shot(f"{url}#t=3&{HIDE},ghost")
    n = empty.shape[0] * empty.shape[1]
    g, r = _diff(ghost, empty), _diff(robot, empty)
    assert g.sum() > 0.002 * n  # the ghost is drawn ...
    assert (g & r).sum() > 0.5 * g.sum()  # ... around the simulated vehicle (the replay follows the recording)
    s, target = chromium.open((replay_out / "report.html").as_uri() + "#t=3")
    assert chromium.eval(s, "window.uvmsReady") == 1
    chromium.send("Target.closeTarget", {"targetId": target})
    assert chromium.problems() == []
