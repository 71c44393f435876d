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
