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
