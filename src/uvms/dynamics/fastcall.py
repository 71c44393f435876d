"""Calling a compiled kernel in a loop without numba's per-call type resolution.

At every call, numba's dispatcher works out the type of each argument (for a named structure of
parameters, of each of its fields) to pick the compiled overload: for the control tick's three
structures that is ~10% of the tick, and ~1% of a control period's physics per kernel. A loop
that calls the same kernel with arguments of the same types every time resolves them once:
:func:`bind` returns the overload's compiled entry point for the types of example arguments
(the same machine code the dispatcher would run, so results are bit-identical).

The bound function trusts its arguments' types: call it only with arguments of exactly the
example's types (the caller's own buffers, and numbers it converts itself; :func:`f64` for
arrays that come from outside).
"""
from __future__ import annotations

import numpy as np


def bind(dispatcher, *example_args):
    """The compiled function of the numba ``dispatcher`` for the types of ``example_args``
    (compiled, or loaded from numba's cache, if it is not yet), or the dispatcher itself where
    numba keeps no overload under those types."""
    types = tuple(dispatcher.typeof_pyval(a) for a in example_args)
    cres = dispatcher.overloads.get(types)
    if cres is None:
        dispatcher.compile(types)
        cres = dispatcher.overloads.get(types)
    return dispatcher if cres is None else cres.entry_point


_F64 = np.dtype(np.float64)


def is_f64(x) -> bool:
    """``x`` is a writable C-contiguous 1-D float64 array (the type the loops bind their vectors to)."""
    return type(x) is np.ndarray and x.dtype is _F64 and x.strides == (8,) and x.flags.writeable


def f64(x, name: str = "vector") -> np.ndarray:
    """``x`` as a writable C-contiguous 1-D float64 array: itself when it already is one (no copy)."""
    if is_f64(x):
        return x
    a = np.array(x, dtype=np.float64, order="C")
    if a.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array of numbers, got shape {a.shape}")
    return a
