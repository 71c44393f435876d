"""The fast paths of ``uvms run`` (issue 9, "Speed of everyday commands"): the on-disk cache of the
start-up optimisations gives bit-identical results, verifies its entries and recomputes bad ones;
the scenario's summary needs no pandas; the coupled run imports neither SciPy's optimisers nor
pandas before it needs them. No timings are asserted (``uvms bench`` and the report measure them)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import uvms
from uvms.control import cache
from uvms.control import capacity as C

GOAL = (2.0, 0.0, -2.0)
# a small optimisation: two starting postures, SLSQP to the maximum, then the margin refinement
KW = dict(free_attitude=("roll",), n_random=0)


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    d = tmp_path / "uvms-cache"
    monkeypatch.setenv("UVMS_CACHE_DIR", str(d))
    monkeypatch.delenv("UVMS_NO_CACHE", raising=False)
    return d


@pytest.fixture(scope="module")
def model():
    return uvms.load_model("nessie-hdt")


@pytest.fixture(scope="module")
def direct(model):
    return C.max_contact_force(model, GOAL, **KW)


def _same(a: C.Capacity, b: C.Capacity) -> None:
    assert a.force_n == b.force_n
    for f in ("q", "tau"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
        assert getattr(b, f).dtype == np.float64
    assert (a.binding, a.free, a.reserve, a.joint_names) == (b.binding, b.free, b.reserve, b.joint_names)
    assert (a.thrust is None) == (b.thrust is None)


def _entries(d):
    return sorted((d / "capacity").glob("*.json"))


def _no_compute(monkeypatch):
    def fail(*a, **k):
        raise AssertionError("computed although a valid cache entry exists")

    monkeypatch.setattr(C, "max_contact_force", fail)


def test_cached_result_is_bit_identical_computed_or_read(model, direct, cache_dir, monkeypatch):
    first = C.cached_max_contact_force(model, GOAL, **KW)  # computed, stored
    _same(direct, first)
    assert len(_entries(cache_dir)) == 1
    _no_compute(monkeypatch)
    second = C.cached_max_contact_force(model, GOAL, **KW)  # read back
    _same(direct, second)
    assert direct.force_n > 0  # a real optimum, not the empty result


@pytest.mark.parametrize("damage", ["garbage", "truncated", "payload", "key", "not-a-dict"])
def test_bad_entry_is_ignored_and_recomputed(model, direct, cache_dir, damage):
    C.cached_max_contact_force(model, GOAL, **KW)
    (path,) = _entries(cache_dir)
    text = path.read_text()
    entry, original = json.loads(text), json.loads(text)
    if damage == "garbage":
        path.write_bytes(b"\x00\xff not json")
    elif damage == "truncated":
        path.write_text(text[: len(text) // 2])
    elif damage == "payload":  # a changed number: the stored sha256 no longer matches
        entry["payload"] = entry["payload"].replace('"force_n": ', '"force_n": 1')
        path.write_text(json.dumps(entry))
    elif damage == "key":  # an entry of another key moved onto this name
        entry["key"] = "0" * 64
        path.write_text(json.dumps(entry))
    else:
        p = json.dumps([1, 2, 3])
        path.write_text(json.dumps({"key": entry["key"], "sha256": cache._digest(p), "payload": p}))
    again = C.cached_max_contact_force(model, GOAL, **KW)
    _same(direct, again)
    assert json.loads(path.read_text()) == original  # rewritten, valid
    assert cache.load("capacity", original["key"]) is not None


def test_key_follows_every_input(model):
    base = cache.key("capacity", model, np.array(GOAL), sorted(KW.items()))
    assert base == cache.key("capacity", uvms.load_model("nessie-hdt"), np.array(GOAL), sorted(KW.items()))
    others = [
        cache.key("capacity", model.perturbed(mass_scale=1.0 + 1e-12), np.array(GOAL), sorted(KW.items())),
        cache.key("capacity", model.with_current((0.1, 0.0, 0.0)), np.array(GOAL), sorted(KW.items())),
        cache.key("capacity", model, np.array(GOAL) + [0.0, 0.0, 1e-15], sorted(KW.items())),
        cache.key("capacity", model, np.array(GOAL), sorted({**KW, "reserve": 0.0}.items())),
        cache.key("capacity", model, np.array(GOAL), sorted({**KW, "n_random": 1}.items())),
        cache.key("feasible", model, np.array(GOAL), sorted(KW.items())),
    ]
    assert len({base, *others}) == len(others) + 1
    with pytest.raises(TypeError, match="fingerprint"):
        cache.key("capacity", object())


def test_unknown_input_type_is_computed_without_the_cache(cache_dir):
    calls = []
    compute = lambda: calls.append(1) or {"x": 1.0}  # noqa: E731
    for _ in range(2):
        assert cache.cached("t", (object(),), compute, dict, dict) == {"x": 1.0}
    assert len(calls) == 2 and not cache_dir.exists()
    for _ in range(2):  # a known input: computed once, then read back
        assert cache.cached("t", (1.5, "a"), compute, dict, dict) == {"x": 1.0}
    assert len(calls) == 3 and len(list((cache_dir / "t").glob("*.json"))) == 1


def test_cache_off_or_unwritable_still_computes(model, direct, tmp_path, monkeypatch):
    monkeypatch.setenv("UVMS_CACHE_DIR", str(tmp_path / "c"))
    monkeypatch.setenv("UVMS_NO_CACHE", "1")
    assert cache.cache_dir() is None
    _same(direct, C.cached_max_contact_force(model, GOAL, **KW))
    assert not (tmp_path / "c").exists()
    monkeypatch.delenv("UVMS_NO_CACHE")
    blocker = tmp_path / "file"
    blocker.write_text("a file where the cache folder would be")
    monkeypatch.setenv("UVMS_CACHE_DIR", str(blocker))
    _same(direct, C.cached_max_contact_force(model, GOAL, **KW))


def test_cache_folder_follows_xdg(tmp_path, monkeypatch):
    monkeypatch.delenv("UVMS_CACHE_DIR", raising=False)
    monkeypatch.delenv("UVMS_NO_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache.cache_dir() == tmp_path / "uvms"


def test_summary_from_arrays_matches_the_dataframe(cache_dir):
    """The metrics (ReachAndPush.metrics) read the TimeSeries's arrays; the same figures from TimeSeries.to_pandas's columns."""
    from uvms.scenario import grms, run_scenario

    out = run_scenario(dict(strategy="coupled", goal=GOAL, duration=3.0))
    df = out.result.to_pandas()
    e = df[["ref_x", "ref_y", "ref_z"]].to_numpy() - df[["ee_x", "ee_y", "ee_z"]].to_numpy()
    assert out.summary["position_grms_m"] == grms(e)
    last = df["t"] >= df["t"].iloc[-1] - 10.0
    assert out.summary["steady_force_n"] == float(np.mean(df["f_n"][last]))
    assert out.summary["position_grms_m"] > 0


def test_coupled_scenario_defers_heavy_imports(cache_dir):
    """Building a coupled scenario whose optimisations are cached loads neither scipy.optimize nor
    pandas (each ~0.2-0.4 s of a `uvms run`)."""
    code = (
        "import sys; from uvms.scenario import build, parse_config; "
        f"build(parse_config(dict(strategy='coupled', goal={GOAL!r}))); "
        "print(sorted(m for m in ('scipy.optimize', 'pandas') if m in sys.modules))"
    )
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "scipy.optimize" in first.stdout  # it did optimise, and filled the cache
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == "[]", res.stdout + res.stderr


def test_capacity_cache_key_covers_every_uvms_module_the_optimiser_imports():
    """The cache's code key (uvms.control.cache.CODE) hashes the sources a cached optimum depends
    on: every uvms module capacity.py imports, at its top or inside a function (the fixed-vehicle
    starts' inverse kinematics, uvms.control.reach), is among them, so that an edit to any of them
    gives a new key and a user's cached figures of the old code are not reused."""
    import ast
    from pathlib import Path

    root = Path(uvms.__file__).parent
    tree = ast.parse(Path(C.__file__).read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("uvms"):
            for alias in node.names:  # `from uvms.control import cache` imports the module uvms.control.cache
                sub = f"{node.module}.{alias.name}"
                imported.add(sub if (root / Path(*sub.split(".")[1:])).with_suffix(".py").exists() else node.module)
    assert "uvms.control.reach" in imported and "uvms.dynamics" in imported
    for mod in sorted(imported):
        rel = Path(*mod.split(".")[1:])
        rel = rel if (root / rel).is_dir() else rel.with_suffix(".py")
        assert any(rel == Path(c) or Path(c) in rel.parents for c in cache.CODE), (
            f"{mod} ({rel}) is imported by uvms.control.capacity but not in uvms.control.cache.CODE"
        )
