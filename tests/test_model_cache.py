"""The on-disk cache of loaded models (uvms.model.cache) and the other start-up shortcuts of a
whole command (issue 16, section 5): a model read back from the cache is the model its files
give, field by field and bit for bit; a changed file, a damaged entry or a cache turned off
reads the files; the imports a run's outputs need are made in a thread while it simulates. No
timings are asserted (``uvms bench`` measures them)."""

from __future__ import annotations

import dataclasses
import shutil
import sys

import numpy as np
import pytest

import uvms
from uvms.model import cache
from uvms.model import model as M

DATA = M.Path(M.__file__).parent / "data"


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    d = tmp_path / "uvms-cache"
    monkeypatch.setenv("UVMS_CACHE_DIR", str(d))
    monkeypatch.delenv("UVMS_NO_CACHE", raising=False)
    monkeypatch.setattr(M, "_LOADED", {})  # as a new process: nothing loaded yet
    return d


def _same(a, b) -> None:
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), f.name
            assert x.flags.writeable == y.flags.writeable, f.name
        else:
            assert x == y, f.name


def _no_parsing(monkeypatch):
    def fail(*a, **k):
        raise AssertionError("the model was parsed although the cache holds it")

    monkeypatch.setattr(M, "_load", fail)


@pytest.mark.parametrize("name", ["nessie-hdt", "bluerov2-alpha5"])
def test_cached_model_is_the_model_of_its_files(name, cache_dir, monkeypatch):
    parsed = M.load_model(name)  # parsed, kept
    assert len(list((cache_dir / "model").glob("*.pkl"))) == 1
    monkeypatch.setattr(M, "_LOADED", {})
    with monkeypatch.context() as mp:
        _no_parsing(mp)
        cached = M.load_model(name)  # read back
    assert cached is not parsed
    _same(parsed, cached)
    # and it simulates the same: the forward dynamics at a moving state, bit for bit
    q, v = parsed.neutral(), np.linspace(-0.2, 0.3, parsed.nv)
    tau = np.linspace(1.0, -1.0, parsed.nv)
    a = uvms.forward_dynamics(parsed, parsed.create_data(), q, v, tau)
    b = uvms.forward_dynamics(cached, cached.create_data(), q, v, tau)
    assert np.array_equal(a, b) and np.all(np.isfinite(a))


def test_changed_file_damaged_entry_or_no_cache_reads_the_files(tmp_path, cache_dir, monkeypatch):
    for f in ("nessie_hdt.yaml", "nessie_hdt.urdf"):
        shutil.copy(DATA / f, tmp_path / f)
    path = tmp_path / "nessie_hdt.yaml"
    first = M.load_model(path)
    # the URDF changes (same size, as an edit of one digit would): the entry is not used
    urdf = tmp_path / "nessie_hdt.urdf"
    text = urdf.read_text()
    i = text.index('mass value="') + len('mass value="')
    new = text[:i] + ("2" if text[i] != "2" else "3") + text[i + 1 :]
    urdf.write_text(new)
    monkeypatch.setattr(M, "_LOADED", {})
    changed = M.load_model(path)
    assert changed.mass[0] != first.mass[0]
    # a damaged entry is ignored (and written again)
    (entry,) = (cache_dir / "model").glob("*.pkl")
    entry.write_bytes(entry.read_bytes()[:-10])
    monkeypatch.setattr(M, "_LOADED", {})
    again = M.load_model(path)
    _same(changed, again)
    monkeypatch.setattr(M, "_LOADED", {})
    with monkeypatch.context() as mp:
        _no_parsing(mp)
        _same(changed, M.load_model(path))  # the rewritten entry verifies
    # the cache turned off: nothing read or written
    shutil.rmtree(cache_dir)
    monkeypatch.setenv("UVMS_NO_CACHE", "1")
    monkeypatch.setattr(M, "_LOADED", {})
    _same(changed, M.load_model(path))
    assert not cache_dir.exists()


def test_prefetch_imports_in_a_thread_and_restores_the_switch_interval(monkeypatch):
    from uvms.cli.common import Prefetch

    monkeypatch.delitem(sys.modules, "colorsys", raising=False)  # a module nothing has imported
    before = sys.getswitchinterval()
    with Prefetch(("colorsys", "uvms_no_such_module")):  # one that does not import: no error here
        assert sys.getswitchinterval() <= Prefetch.SWITCH_INTERVAL_S
    assert "colorsys" in sys.modules
    assert sys.getswitchinterval() == before
    # deferred: nothing before start() (a block left before it imports nothing), then once
    monkeypatch.delitem(sys.modules, "colorsys")
    calls = []
    with Prefetch(("colorsys",), deferred=True):
        assert sys.getswitchinterval() == before and "colorsys" not in sys.modules
    assert "colorsys" not in sys.modules
    with Prefetch(("colorsys", lambda: calls.append(1)), deferred=True) as p:
        p.start()
        p.start()
        assert sys.getswitchinterval() <= Prefetch.SWITCH_INTERVAL_S
    assert "colorsys" in sys.modules and calls == [1]  # a function item is called, once
    assert sys.getswitchinterval() == before


def test_cache_key_follows_the_options(cache_dir):
    path = DATA / "nessie_hdt.yaml"
    a = cache._entry(path, ((), (), ""))
    assert a == cache._entry(path, ((), (), ""))
    assert a != cache._entry(path, (("pkgs",), (), ""))
    assert a != cache._entry(DATA / "bluerov2_alpha5.yaml", ((), (), ""))


@pytest.mark.parametrize("name", ["nessie-hdt", "bluerov2-alpha5"])
def test_setup_mass_matrices_from_the_cache_are_the_computed_ones(name, cache_dir, monkeypatch):
    """The speed governor's gain (uvms.control.cache.prime_kernel) and the neutral mass matrix's
    diagonal the coupled attitude law is sized from (neutral_mass_diagonal): read back from the
    cache, with the kernels that compute them made to fail, they are the computed ones bit for
    bit (the whole kernel model too)."""
    from uvms.control import cache as control_cache
    from uvms.dynamics import kernels as K
    from uvms.dynamics.params import kernel_model

    model = uvms.load_model(name)
    want = kernel_model(model.replace())
    diag = np.diag(uvms.mass_matrix(model, model.create_data(), model.neutral()))
    first, again = model.replace(), model.replace()
    control_cache.prime_kernel(first)  # computed, and kept
    assert control_cache.neutral_mass_diagonal(first).tobytes() == diag.tobytes()

    def fail(*a, **k):
        raise AssertionError("a kernel ran although the cache holds its result")

    monkeypatch.setattr(K, "crba", fail)
    monkeypatch.setattr(uvms, "mass_matrix", fail)
    control_cache.prime_kernel(again)
    assert control_cache.neutral_mass_diagonal(again).tobytes() == diag.tobytes()
    assert want.governor_gain.any()
    for f, x in zip(want._fields, want):
        y = getattr(again.kernel, f)
        assert (x.tobytes() == y.tobytes() and x.dtype == y.dtype) if isinstance(x, np.ndarray) else x == y, f
