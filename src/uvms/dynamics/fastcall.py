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

from collections.abc import Callable
from typing import Any

import numpy as np

# No NRT reference counting in the dynamics kernels: every kernel works on arrays its caller owns
# and allocates nothing, so the increments and decrements numba would emit for each array taken
# out of the P and W tuples (atomic, through function calls; ~100 per derivative, because numba's
# pruning of them gives up on large functions) are pure overhead: ~0.6 us of a 2 us derivative.
# ``_nrt=False`` is numba's internal switch for this (numba uses it for its own allocation-free
# helpers); a numba without it gets the default (slower, same results).
try:
    from numba.core.options import DefaultOptions as _Opts

    NO_REFCOUNT: dict = {"_nrt": False} if hasattr(_Opts, "_nrt") else {}
except ImportError:  # pragma: no cover - numba internals moved
    NO_REFCOUNT = {}


def bind(dispatcher, *example_args):
    """The compiled function of the numba ``dispatcher`` for the types of ``example_args``
    (compiled, or loaded from numba's cache, if it is not yet), or the dispatcher itself where
    numba keeps no overload under those types."""
    try:
        types = tuple(dispatcher.typeof_pyval(a) for a in example_args)
        cres = dispatcher.overloads.get(types)
        if cres is None:
            dispatcher.compile(types)
            cres = dispatcher.overloads.get(types)
    except AttributeError:  # numba's internals moved: keep the dispatcher
        return dispatcher
    return dispatcher if cres is None else cres.entry_point


class Entry:
    """A compiled kernel called through the overload bound (:func:`bind`) to the argument types
    of its first call, skipping numba's type resolution of every argument on each later call.

    Measured: resolving the types of the P and W named tuples (43 arrays) is ~80 % of a kernel
    call from Python (``api_kinematics`` 22.5 us through the dispatcher, 2.8 us through the
    entry point, on the shared 2-core machine). Safe where every call site passes the same
    types: P and W are built by uvms.dynamics.params with fixed dtypes and layouts, and the
    callers pass float64 C-contiguous vectors (checked before the call).

    With ``by_model``, for a kernel whose first argument is a kernel model ``P``: P has one of
    two types (uvms.dynamics.params: ``MimicKernelModel`` for a model with mimic joints,
    ``KernelModel`` for any other), and ``call`` picks the overload bound to the class of the
    ``P`` it is given (one dictionary lookup, ~0.1 us)."""

    __slots__ = ("kernel", "call", "_bound")

    def __init__(self, kernel, by_model: bool = False):
        self.kernel = kernel
        self._bound: dict[type, Callable[..., Any]] = {}
        self.call = self._by_model if by_model else self._first

    def _first(self, *args):
        out = self.kernel(*args)  # compiles or loads the overload, checks the types
        self.call = bind(self.kernel, *args)
        return out

    def _by_model(self, *args):
        f = self._bound.get(args[0].__class__)
        if f is not None:
            return f(*args)
        out = self.kernel(*args)
        self._bound[args[0].__class__] = bind(self.kernel, *args)
        return out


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
