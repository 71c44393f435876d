"""Validators the modules share: an array argument checked once, with errors that name it.

``is_f64_vector(x, n)`` is the fast test of the compiled calls' common path (an array that is
already what the kernels take); ``vector(name, x, shape)`` and ``configuration(model, q)`` are the
full checks, run when that test fails, that say which argument and which entry is wrong.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

_F64 = np.dtype(np.float64)

__all__ = ["is_f64_vector", "is_real", "is_integral", "vector", "configuration", "variant_keys"]


def is_real(x: Any) -> bool:
    """Whether ``x`` is a real number (``numbers.Real``: int, float, NumPy's scalars). A plain bool
    rather than an ``isinstance`` the type checker narrows on: the type stubs do not register
    float as a ``numbers.Real``, so that ``isinstance`` would make a float argument's check
    unreachable."""
    return isinstance(x, numbers.Real)


def is_integral(x: Any) -> bool:
    """Whether ``x`` is a whole number (``numbers.Integral``: int, NumPy's integers), as
    :func:`is_real`."""
    return isinstance(x, numbers.Integral)


def is_f64_vector(x: Any, n: int) -> bool:
    """Whether ``x`` is already what the kernels take: a float64 C-contiguous vector of length n."""
    return type(x) is np.ndarray and x.dtype is _F64 and x.shape == (n,) and x.strides == (8,)


def vector(name: str, x: Any, shape: int | tuple[int, ...]) -> np.ndarray:
    """``x`` as a float64 C-contiguous array of ``shape`` with finite entries, or a ValueError
    naming ``name``, the shape expected and the first bad entry."""
    try:
        a = np.ascontiguousarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected an array of numbers of shape {shape}, got {type(x).__name__}") from None
    shape = (shape,) if isinstance(shape, int) else tuple(shape)
    if a.shape != shape:
        what = f"a vector of length {shape[0]}" if len(shape) == 1 else f"an array of shape {shape}"
        raise ValueError(f"{name}: expected {what}, got shape {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a.reshape(-1)))
    if bad.size:
        idx = np.unravel_index(bad[0], a.shape)
        where = idx[0] if len(idx) == 1 else tuple(int(i) for i in idx)
        raise ValueError(
            f"{name}[{where}]: expected a finite number, got {a[idx]}"
            + (f" ({bad.size} non-finite entries)" if bad.size > 1 else "")
        )
    return a


def configuration(model: Any, q: Any, name: str = "q") -> np.ndarray:
    """``q`` as a configuration of ``model`` (nq finite numbers, a non-zero attitude quaternion at
    ``q[3:7]``), or a ValueError naming ``name``."""
    out = vector(name, q, model.nq)
    n = np.linalg.norm(out[3:7])
    if not n > 0:
        raise ValueError(f"{name}[3:7]: the attitude quaternion (x, y, z, w) must be non-zero")
    return out


def variant_keys(obj: Any, keys: dict[str, tuple[str, ...]], variant: str, takes: str, noun: str) -> None:
    """The keys of a model with variants (a hull's shape, a sea's kind): ``obj`` of variant
    ``variant`` must set every key of ``keys[variant]`` and none that only the other variants take;
    else a ValueError: "``takes`` a and b; missing a; c belongs to the other ``noun``"."""
    need = keys[variant]
    other = tuple(k for v, ks in keys.items() if v != variant for k in ks if k not in need)
    missing = [k for k in need if getattr(obj, k) is None]
    extra = [k for k in other if getattr(obj, k) is not None]
    if missing or extra:
        raise ValueError(
            f"{takes} {' and '.join(need)}"
            + (f"; missing {', '.join(missing)}" if missing else "")
            + (f"; {', '.join(extra)} belongs to the other {noun}" if extra else "")
        )
