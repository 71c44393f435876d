"""On-disk cache of the deterministic optimisations a run makes before it simulates.

``uvms run`` solves two SLSQP problems at start-up (the feasible force of
uvms.scenario.feasibility and the coupled controller's capacity posture,
uvms.control.capacity), ~1.7 s of a 4 s command. Their results depend only on their inputs, so
they are kept in a per-user cache and reused, as are the two mass matrices at the neutral
configuration its set-up reads (the speed governor's gain of each model's kernel parameters,
:func:`prime_kernel`, and the coupled attitude law's sizing, :func:`neutral_mass_diagonal`),
whose kernels a warm run then does not load:

* folder: ``$UVMS_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/uvms`` (default ``~/.cache/uvms``);
  ``UVMS_NO_CACHE=1`` turns the cache off (every result is computed);
* key: sha256 of every input, the model's parameters included (every field of the
  :class:`uvms.model.Model` but its provenance texts and file paths, array bytes exactly), and of
  the code that computes the result (the sources of the modules listed in ``CODE``, the package
  version, NumPy, SciPy and numba versions and the machine type). Any change gives a new key;
* entry: one JSON file per key, written atomically (temporary file, ``os.replace``); it holds its
  key and the sha256 of its payload, and an entry that does not verify (corrupt, truncated,
  another key) is ignored and recomputed. Floats are stored as Python writes them (the shortest
  text that reads back to the same double), so a cached result is bit-identical to a computed one.

A cache that cannot be written (read-only home, full disk) is not an error: the result is used
and not kept.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import hashlib
import json
import os
import platform
from collections.abc import Callable
from typing import Any

import numpy as np

from uvms.files import cache_dir, hash_sources

# the sources a cached result depends on (package-relative): the optimiser, the dynamics it
# evaluates, the model's derived quantities, the thruster sets and the inverse kinematics its
# fixed-vehicle starts take (every uvms module capacity.py imports, tests/test_speed_paths.py)
CODE = (
    "control/capacity.py",
    "control/allocation.py",
    "control/clearance.py",
    "control/cache.py",
    "control/reach.py",
    "dynamics",
    "model/model.py",
    "rotations.py",
    "errors.py",
    "validate.py",
)
_SKIP_FIELDS = frozenset({"sources", "notes", "source_path", "urdf_path"})  # provenance, not numbers


def _feed(h, x: Any) -> None:
    """Feed an unambiguous encoding of ``x`` to the hash ``h``."""
    if x is None or isinstance(x, (bool, int, float, str, bytes, enum.Enum)):
        h.update(f"{type(x).__name__}:{x!r};".encode())
    elif isinstance(x, os.PathLike):
        _feed(h, os.fspath(x))
    elif isinstance(x, np.ndarray):
        a = np.ascontiguousarray(x)
        h.update(f"nd:{a.dtype.str}:{a.shape};".encode())
        h.update(a.tobytes())
    elif isinstance(x, np.generic):
        _feed(h, x.item())
    elif isinstance(x, (tuple, list)):
        h.update(f"seq:{len(x)}[".encode())
        for v in x:
            _feed(h, v)
        h.update(b"]")
    elif isinstance(x, (set, frozenset)):
        _feed(h, sorted(x, key=repr))
    elif isinstance(x, dict):
        h.update(f"map:{len(x)}{{".encode())
        for k in sorted(x, key=repr):
            _feed(h, k)
            _feed(h, x[k])
        h.update(b"}")
    elif dataclasses.is_dataclass(x) and not isinstance(x, type):
        h.update(f"dc:{type(x).__module__}.{type(x).__qualname__}(".encode())
        for f in dataclasses.fields(x):
            if f.name in _SKIP_FIELDS:
                continue
            h.update(f"{f.name}=".encode())
            _feed(h, getattr(x, f.name))
        h.update(b")")
    elif hasattr(x, "model_dump_json"):  # pydantic models
        h.update(f"pd:{type(x).__qualname__}:".encode())
        h.update(x.model_dump_json().encode())
    else:
        raise TypeError(f"cache key: cannot fingerprint a {type(x).__name__}")


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """sha256 of the code a cached result depends on (module docstring)."""
    import numba
    import scipy

    import uvms

    h = hashlib.sha256()
    hash_sources(h, CODE)
    for v in (uvms.__version__, np.__version__, scipy.__version__, numba.__version__, platform.machine()):
        h.update(f"{v};".encode())
    return h.hexdigest()


def key(kind: str, *parts: Any) -> str:
    """The cache key of a result of ``kind`` computed from ``parts`` by the current code."""
    h = hashlib.sha256()
    _feed(h, (kind, code_version(), parts))
    return h.hexdigest()


def _digest(payload_text: str) -> str:
    return hashlib.sha256(payload_text.encode()).hexdigest()


def load(kind: str, k: str) -> dict | None:
    """The payload stored under key ``k``, or None (no cache, no entry, or an entry that does not verify)."""
    d = cache_dir()
    if d is None:
        return None
    path = d / kind / f"{k}.json"
    try:
        entry = json.loads(path.read_text())
        payload_text = entry["payload"]
        if entry.get("key") != k or entry.get("sha256") != _digest(payload_text):
            return None
        payload = json.loads(payload_text)
        return payload if isinstance(payload, dict) else None
    except (OSError, ValueError, KeyError, TypeError):
        return None


def store(kind: str, k: str, payload: dict) -> None:
    """Keep ``payload`` (JSON-able: floats, strings, lists, dicts) under key ``k``; silently skipped
    when the cache is off or cannot be written."""
    d = cache_dir()
    if d is None:
        return
    from uvms.files import atomic_write_text

    payload_text = json.dumps(payload)
    entry = json.dumps({"key": k, "sha256": _digest(payload_text), "payload": payload_text})
    try:
        (d / kind).mkdir(parents=True, exist_ok=True)
        atomic_write_text(d / kind / f"{k}.json", entry)
    except OSError:
        pass


def cached(
    kind: str, parts: tuple, compute: Callable[[], Any], encode: Callable[[Any], dict], decode: Callable[[dict], Any]
) -> Any:
    """``compute()``, or its stored result: looked up under the key of ``(kind, parts)``;
    ``encode``/``decode`` turn the result into a JSON payload and back (exactly). A payload that
    does not decode is recomputed; inputs the key cannot fingerprint (a type :func:`key` does not
    know) are computed without the cache."""
    try:
        k = key(kind, *parts)
    except TypeError:
        return compute()
    payload = load(kind, k)
    if payload is not None:
        try:
            return decode(payload)
        except (KeyError, TypeError, ValueError):
            pass
    result = compute()
    store(kind, k, encode(result))
    return result


def _floats(n: int) -> Callable[[dict], np.ndarray]:
    """The decoder of a payload ``{"values": [n floats]}`` (a ValueError for another length)."""

    def decode(payload: dict) -> np.ndarray:
        a = np.array(payload["values"], dtype=float)
        if a.shape != (n,):
            raise ValueError(f"expected {n} values, got shape {a.shape}")
        return a

    return decode


def _encode_floats(a) -> dict:
    return {"values": [float(x) for x in np.asarray(a, dtype=float)]}


def prime_kernel(model) -> None:
    """Build ``model.kernel`` with its speed governor's gain (the mass matrix's diagonal at the
    neutral configuration, uvms.dynamics.params.kernel_model) from this cache: a warm run
    then loads no kernel (kinematics, crba) for it. A model whose kernel is built already, or
    that has no dynamics, is left as it is."""
    if "kernel" in vars(model) or model.kinematic_only:
        return
    built = []

    def compute() -> np.ndarray:
        built.append(model.kernel)
        return model.kernel.governor_gain

    gain = cached("governor_gain", (model,), compute, _encode_floats, _floats(model.nj))
    if not built:
        model.use_governor_gain(gain)


def neutral_mass_diagonal(model) -> np.ndarray:
    """The diagonal of ``uvms.mass_matrix(model, ...)`` at ``model.neutral()`` (nv), from this cache."""

    def compute() -> np.ndarray:
        import uvms

        return np.diag(uvms.mass_matrix(model, model.create_data(), model.neutral())).copy()

    return cached("neutral_mass_diagonal", (model,), compute, _encode_floats, _floats(model.nv))
