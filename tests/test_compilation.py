"""uvms.compilation: the garbage collector rests while a uvms kernel compiles, and only then."""

import gc

import numba
import pytest
from numba.core import event

import uvms.dynamics.kernels  # noqa: F401 -- registers the pause, as every kernel module does


def _kernel(module: str):
    """A fresh (uncached) njit function that numba attributes to ``module``."""

    def f(x):
        return 2.0 * x + 1.0

    f.__module__ = module
    return numba.njit(cache=False)(f)


class _Probe(event.Listener):
    """Records whether the collector is enabled when a compilation starts (after the pause's own
    listener, registered first, has acted)."""

    def __init__(self):
        self.at_start = []

    def on_start(self, ev):
        self.at_start.append(gc.isenabled())

    def on_end(self, ev):
        pass


@pytest.fixture
def probe():
    p = _Probe()
    event.register("numba:compile", p)
    yield p
    event.unregister("numba:compile", p)


@pytest.mark.parametrize("module, paused", [("uvms.probe_kernels", True), ("someone_else.kernels", False)])
def test_the_collector_rests_only_while_a_uvms_kernel_compiles(probe, module, paused):
    assert gc.isenabled()
    k = _kernel(module)
    assert k(3.0) == 7.0  # compiles now
    assert probe.at_start and probe.at_start[0] is (not paused)
    assert gc.isenabled()  # enabled again afterwards, in either case


def test_a_collector_the_program_disabled_stays_disabled(probe):
    gc.disable()
    try:
        k = _kernel("uvms.probe_kernels_2")
        assert k(1.0) == 3.0
        assert probe.at_start and probe.at_start[0] is False
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_a_failed_compilation_enables_the_collector_again():
    def bad(x):
        return undefined_name + x  # noqa: F821 -- a typing error, on purpose

    bad.__module__ = "uvms.probe_kernels_3"
    k = numba.njit(cache=False)(bad)
    with pytest.raises(numba.core.errors.TypingError):
        k(1.0)
    assert gc.isenabled()


@pytest.mark.skipif(not __import__("os").path.isdir("/proc/self/task"), reason="reads the process tree from /proc")
def test_ctrl_c_during_the_first_compile_ends_the_warm_up_processes(tmp_path):
    """A first command interrupted while it compiles (SIGINT to the command alone, as a parent
    process or a tool sends it, not to its process group) exits 130 at once, and the strategies'
    warm-up processes it started end with it: none is left compiling."""
    import os
    import signal
    import subprocess
    import sys
    import time

    def children(pid):
        out = []
        for d in os.listdir("/proc"):
            if d.isdigit():
                try:
                    with open(f"/proc/{d}/stat") as f:
                        if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                            out.append(int(d))
                except (OSError, ValueError, IndexError):
                    pass
        return out

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}  # an empty cache: everything is cold
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "uvms",
            "run",
            "--strategy",
            "coupled",
            "--goal",
            "2",
            "0",
            "-2",
            "--stiffness",
            "1e5",
            "--force",
            "50",
            "--duration",
            "1",
            "--out",
            str(tmp_path / "run"),
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    t_end = time.monotonic() + 60
    kids = []
    while time.monotonic() < t_end and len(kids) < 2 and p.poll() is None:
        time.sleep(0.2)
        kids = children(p.pid)
    assert len(kids) == 2, "the two strategies' warm-up processes did not start"
    time.sleep(1.0)  # well inside the compilation
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=20)
    assert p.returncode == 130, err
    assert err.strip().splitlines()[-1] == "uvms: interrupted"
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(os.path.exists(f"/proc/{k}") for k in kids):
        time.sleep(0.1)
    alive = [k for k in kids if os.path.exists(f"/proc/{k}")]
    for k in alive:
        os.kill(k, signal.SIGKILL)
    assert not alive, "warm-up processes outlived the interrupted command"
    assert not (tmp_path / "run").exists()  # nothing written


# a short run of the plant through the kernels that carry the fast-math flag "contract" (the
# dynamics): a pose off the neutral one, a plane with friction 2 cm ahead of the end-effector, a
# surge force that drives it there and seeded torques on the joints that slide it along, and the
# controllers' task state along the way; prints the sha256 of every number it produced and the
# largest contact force
_LEVEL_PROBE = """
import hashlib
import numpy as np
import uvms
from uvms.control.estimate import ModelView
m = uvms.load_model(uvms.model.DEFAULT_MODEL)
q, v = m.neutral(), np.zeros(m.nv)
q[7:] += 0.3
p_WE = uvms.end_effector_pose(m, m.create_data(), q)[:3, 3]
plane = uvms.PlaneContact(tuple(p_WE + [0.02, 0.0, 0.0]), stiffness=3000.0, friction=(0.5, 0.4))
sim = uvms.Simulator(m, contact=plane)
rng = np.random.default_rng(7)
view, h, f_max = ModelView(m), hashlib.sha256(), 0.0
for k in range(40):
    tau = np.concatenate([[60.0, 0, 0, 0, 0, 0], rng.normal(scale=2.0, size=m.nv - 6)])
    f = sim.step(q, v, tau)
    f_max = max(f_max, float(np.linalg.norm(f)))
    h.update(q.tobytes() + v.tobytes() + np.asarray(f, dtype=float).tobytes())
    for a in view.task_state(q, v):
        h.update(np.asarray(a, dtype=float).tobytes())
h.update(uvms.mass_matrix(m, m.create_data(), q).tobytes())
print(h.hexdigest(), f_max)
"""


def test_the_program_opt_level_computes_what_numba_default_computes(tmp_path):
    """The kernels compiled at the ``uvms`` program's level (NUMBA_OPT=1, uvms.compilation) give
    the same bytes as at numba's default (3): each level compiles into an empty cache of its own
    in a process of its own, then runs the same seeded steps of the plant with contact and
    friction, the task state and the mass matrix."""
    import os
    import subprocess
    import sys

    from uvms.compilation import PROGRAM_NUMBA_OPT

    digests = {}
    for level in (PROGRAM_NUMBA_OPT, "3"):
        env = {**os.environ, "NUMBA_OPT": level, "NUMBA_CACHE_DIR": str(tmp_path / f"numba-O{level}")}
        p = subprocess.run([sys.executable, "-c", _LEVEL_PROBE], env=env, capture_output=True, text=True, check=False)
        assert p.returncode == 0, p.stderr
        digest, f_max = p.stdout.split()[-2:]
        assert float(f_max) > 50.0, "the probe never pressed on the plane"
        digests[level] = digest
    assert digests[PROGRAM_NUMBA_OPT] == digests["3"]


def test_the_program_sets_its_level_only_where_the_user_did_not(tmp_path):
    """``uvms`` (the program) compiles at PROGRAM_NUMBA_OPT; a NUMBA_OPT of the user's own is kept,
    and a process that imported numba before is left alone (its configuration is read)."""
    import os
    import subprocess
    import sys

    from uvms.compilation import PROGRAM_NUMBA_OPT

    probe = (
        "import os, sys\n"
        "{pre}"
        "from uvms.compilation import use_program_opt_level\n"
        "print(use_program_opt_level(), os.environ.get('NUMBA_OPT'))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_OPT"}

    def run(pre="", **extra):
        code = probe.format(pre=pre)
        out = subprocess.run([sys.executable, "-c", code], env={**env, **extra}, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        return out.stdout.split()

    assert run() == ["True", PROGRAM_NUMBA_OPT]
    assert run(NUMBA_OPT="2") == ["False", "2"]
    assert run(pre="import numba\n") == ["False", "None"]
