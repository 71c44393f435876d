"""The optional dependencies ("extras") of uvms, and the one message a missing one gives.

``pip install uvms`` installs what the dynamics, the model files, the controllers, the
navigation and ``uvms run`` need. The rest comes with an extra, named by what it serves
(``pip install "uvms[viz]"``; ``uvms[all]`` for every one): :data:`EXTRAS` lists each extra's
modules. Code that needs one imports it inside :func:`require`, which raises
:class:`MissingExtra` (an :class:`ImportError` and a :class:`uvms.UVMSError`) naming the extra:
the command line prints it as one line, ``uvms: error: uvms run --plots: install uvms[viz]
(matplotlib is not installed)``, and exits with status 2. A command checks its extras with
:func:`check` before it starts any work.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Iterator
from contextlib import contextmanager

from uvms.errors import UVMSError

#: each extra and the top-level modules it installs (pyproject.toml's optional-dependencies)
EXTRAS: dict[str, tuple[str, ...]] = {
    "viz": ("matplotlib", "mpl_toolkits", "cycler", "markdown", "pandas", "pyarrow"),  # figures, reports
    "studies": ("pandas", "pyarrow"),  # tables: sweep, animate of a run folder, TimeSeries.to_pandas
    "urdf": ("xacro", "rospkg", "trimesh", "collada"),  # xacro, package paths, meshes, model-init
    "mcap": ("mcap", "mcap_ros2"),  # uvms run --mcap
    "gym": ("gymnasium", "cma"),  # uvms.envs, examples/train_cma.py
    "rl": ("gymnasium", "stable_baselines3"),  # examples/train_ppo.py
    "dask": ("dask", "distributed"),  # --scheduler of sweep, reproduce and replay
    "bench": ("mujoco", "gymnasium"),  # uvms bench
    "plan": ("toppra",),  # trajectory: planned (uvms.control.planner)
    "tune": ("optuna", "cmaes"),  # uvms tune
}


class MissingExtra(UVMSError, ImportError):
    """A module of an extra is not installed: ``what: install uvms[extra] (module is not installed)``.

    Attributes
    ----------
    extra : str
        The extra to install (a key of :data:`EXTRAS`).
    module : str
        The module that is missing.
    """

    def __init__(self, extra: str, module: str, what: str):
        super().__init__(f"{what}: install uvms[{extra}] ({module} is not installed)", name=module)
        self.extra, self.module = extra, module


def _top(extra: str, module: str) -> str:
    top = module.partition(".")[0]
    if top not in EXTRAS[extra]:
        raise ValueError(f"extra: {module!r} is not a module of uvms[{extra}] (uvms.extras.EXTRAS)")
    return top


@contextmanager
def require(extra: str, what: str) -> Iterator[None]:
    """``with require("viz", "uvms run --plots"): import matplotlib``: the imports of the block,
    a missing module of ``extra`` raised as :class:`MissingExtra` naming ``extra`` and ``what``
    (the feature that needs it). Any other import error (a package that is installed but
    broken, a module of no extra) propagates as it is."""
    if extra not in EXTRAS:
        raise ValueError(f"extra: unknown extra {extra!r} (expected one of: {', '.join(EXTRAS)})")
    try:
        yield
    except ModuleNotFoundError as exc:
        top = (exc.name or "").partition(".")[0]
        if top in EXTRAS[extra]:
            raise MissingExtra(extra, top, what) from None
        raise


def check(extra: str, what: str, modules: tuple[str, ...] | None = None) -> None:
    """Raise :class:`MissingExtra` now if a module of ``extra`` (``modules``, by default all of
    :data:`EXTRAS`'s for it) is not installed; nothing is imported (a command checks its
    extras before it starts any work)."""
    for module in modules if modules is not None else EXTRAS[extra]:
        top = _top(extra, module)
        try:
            found = importlib.util.find_spec(top) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            raise MissingExtra(extra, top, what)
