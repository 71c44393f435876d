"""How the numba kernels of uvms compile: Python's cyclic garbage collector is paused while one
of them compiles, and the ``uvms`` program compiles them at LLVM's ``-O1``.

numba's compiler builds and drops large graphs of Python objects (its IR, type constraints,
lowering state), and the collector's full passes over them took 12-14% of the compilation of the
dynamics kernels (sampled with py-spy: ``gc_collect_main``; 25.5 -> 21.7 s of CPU, medians of
three, for a cold compile of uvms.dynamics.kernels). The pause lasts from the start of a ``uvms``
kernel's compilation (numba's ``numba:compile`` event, which fires only when a kernel is really
compiled, never when it loads from numba's cache) to its end, including the helpers it compiles on
the way; then the collector is enabled again, as it was. The cost is memory for the
pause: ~250 MB more at the peak of the dynamics kernels' compilation. A compilation of another
package's kernel is left alone, and so is a collector the program had disabled itself.

The optimisation level (numba's ``NUMBA_OPT``, default 3) is the program's choice, not the
library's: :func:`use_program_opt_level` sets ``NUMBA_OPT=1`` for the ``uvms`` command and the
processes it starts, unless the user set ``NUMBA_OPT`` or numba is already imported. A script that
imports uvms keeps numba's own default. The level changes how long a kernel takes to compile, not
what it computes: the kernels' floating-point operations carry no fast-math flag that would let
LLVM reorder them (the dynamics' carry ``contract`` only, fused multiply-adds), and
``tests/test_compilation.py`` compares a run compiled at ``-O1`` with one compiled at numba's
default, byte for byte. The measurements behind the choice are in the design notes.
"""

from __future__ import annotations

import gc
import os
import sys
import threading

# NUMBA_OPT of the uvms program (use_program_opt_level): -O1 compiles the kernels in about 30% less
# CPU than numba's default -O3 and steps the plant as fast (docs/design/2026-12-25-speed.md, Compilation)
PROGRAM_NUMBA_OPT = "1"

_LOCK = threading.Lock()
_STATE = {"registered": False}


def use_program_opt_level() -> bool:
    """Set ``NUMBA_OPT`` to :data:`PROGRAM_NUMBA_OPT` for this process and the processes it starts,
    unless ``NUMBA_OPT`` is set already (the user's choice) or numba is imported (its configuration
    is read: a level set now would apply to some passes only). Called by the ``uvms`` program
    before it imports anything compiled; returns whether it set the level."""
    if "NUMBA_OPT" in os.environ or "numba" in sys.modules:
        return False
    os.environ["NUMBA_OPT"] = PROGRAM_NUMBA_OPT
    return True


def is_uvms_kernel(ev) -> bool:
    """Whether the numba ``numba:compile`` event ``ev`` is the compilation of a kernel of a ``uvms``
    module (its dispatcher's Python function)."""
    func = getattr((ev.data or {}).get("dispatcher"), "py_func", None)
    return (getattr(func, "__module__", None) or "").startswith("uvms.")


def pause_gc_while_compiling() -> None:
    """Register (once per process) the numba event listener that pauses the garbage collector
    while a kernel of a ``uvms`` module compiles. Called by each kernel module at import."""
    with _LOCK:
        if _STATE["registered"]:
            return
        _STATE["registered"] = True
    from numba.core import event

    class _GCPause(event.Listener):
        def __init__(self):
            self.depth = 0  # nested compilations (a kernel compiling its callees), ours outermost
            self.paused = False

        def on_start(self, ev):
            if self.depth == 0:
                if not is_uvms_kernel(ev):
                    return
                self.paused = gc.isenabled()
                if self.paused:
                    gc.disable()
            self.depth += 1

        def on_end(self, ev):
            if self.depth == 0:
                return  # the end of a compilation that is not ours
            self.depth -= 1
            if self.depth == 0 and self.paused:
                self.paused = False
                gc.enable()  # its own thresholds collect the compilation's garbage from here

    event.register("numba:compile", _GCPause())
