"""Exceptions raised by uvms. Every message names what was wrong and what was expected."""

from __future__ import annotations

TYPE_CHECKING = False  # (typing is not imported at run time: `uvms --help` loads this module)
if TYPE_CHECKING:
    from collections.abc import Callable, Collection, Sequence
    from typing import Any

    from uvms.sim.result import TimeSeries


class UVMSError(Exception):
    """Base class of the errors uvms raises on purpose."""


class ModelError(UVMSError, ValueError):
    """A model file (YAML or URDF) is missing, malformed or physically invalid."""


class ConfigError(UVMSError, ValueError):
    """A scenario, sweep specification or command-line argument is invalid."""


class SimulationError(UVMSError, RuntimeError):
    """The simulation diverged: NaN or Inf in the state or a command, or a state that blew up.

    Attributes
    ----------
    time_s : float
        Simulated time at which the problem was detected, in seconds.
    what : str
        What diverged (for example ``"state v[3]"`` or ``"command tau[7]"``).
    """

    #: the log up to the failure, where :func:`uvms.simulate` raises it (set there, absent otherwise)
    result: TimeSeries | None

    def __init__(self, message: str, time_s: float = float("nan"), what: str = ""):
        super().__init__(message)
        self.time_s = time_s
        self.what = what

    @property
    def diverged(self) -> bool:
        """Whether the plant diverged (True), or the controller failed (False): it raised, or its
        command had the wrong shape (``what`` starts with "controller" or "command shape")."""
        return not self.what.startswith(("controller", "command shape"))

    def failure(self) -> str:
        """The failure as a run's reason: "diverged: ..." for the plant, the message itself for a
        controller's fault (no "diverged" for a controller that returned the wrong shape)."""
        return f"diverged: {self}" if self.diverged else str(self)


def _loc(loc: Sequence[Any], keyed: Collection[str] = ()) -> str:
    out = ""
    for i, seg in enumerate(loc):
        if seg == "[key]":
            continue
        if isinstance(seg, str) and ("." in seg or not seg or (i > 0 and loc[i - 1] in keyed)):
            out += f"[{seg!r}]"  # a dotted mapping key (a sweep's parameter path)
        else:
            out += ("." if out else "") + str(seg)
    return out


#: pydantic's words for a value of the wrong type, in the user's words (YAML's ``true``, a number)
_TYPE_MESSAGES = {
    "float_type": "expected a number",
    "int_type": "expected an integer",
    "bool_type": "expected true or false",
    "string_type": "expected a text value",
    "tuple_type": "expected a list",
    "list_type": "expected a list",
    "dict_type": "expected a mapping of keys",
}


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def plain(x: Any) -> str:
    """A value as a person reads it in a message: numbers plainly (``-0.45``, ``[1.0, 0.0, 0.0]``,
    never ``np.float64(-0.45)`` or ``array([...])``), text quoted, None as ``null``."""
    return _written(x)


def _written(x: Any) -> str:
    """A value as the user wrote it in YAML or JSON: ``true``, ``"50"``, ``1e+100``, never
    ``np.float64(...)``."""
    import json

    if hasattr(x, "tolist") and type(x).__module__ == "numpy":
        x = x.tolist()
    if isinstance(x, tuple):
        x = list(x)
    try:
        return json.dumps(x)
    except (TypeError, ValueError):
        return repr(x)


def format_validation_error(
    source: str, exc: Any, noun: str = "key", allowed: Sequence[str] | None = None, keyed: Collection[str] = ()
) -> str:
    """One line for a :class:`pydantic.ValidationError`: ``source: key 'a.b': what was expected
    (got X); key 'c' is missing; unknown key 'd' (expected one of: ...)``.

    ``noun`` names the entries (``key``, ``parameter``); ``allowed`` lists the valid top-level
    keys to name beside an unknown one; the keys of the mappings named in ``keyed`` are free-form
    and shown as ``grid['gains.c2']``. A fixed-length list that is too short is one message
    ("expected a list of 3 numbers, got 2"), not one per missing index.
    """
    errs = exc.errors()
    msgs = []
    short: dict[str, list[int]] = {}
    for e in errs:
        if e["type"] == "missing" and e["loc"] and isinstance(e["loc"][-1], int):
            short.setdefault(_loc(e["loc"][:-1], keyed), []).append(e["loc"][-1])
    for loc, idx in short.items():
        msgs.append(f"{noun} '{loc}': expected a list of {max(idx) + 1} numbers, got {min(idx)}")
    for e in errs:
        loc, kind = _loc(e["loc"], keyed), e["type"]
        msg = str(e["msg"]).removeprefix("Value error, ").replace("\n", " ")
        if kind == "missing" and e["loc"] and isinstance(e["loc"][-1], int):
            continue
        if kind == "missing":
            msgs.append(f"{noun} '{loc}' is missing")
        elif kind == "extra_forbidden":
            hint = f" (expected one of: {', '.join(allowed)})" if allowed and len(e["loc"]) == 1 else ""
            msgs.append(f"unknown {noun} '{loc}'{hint}")
        elif kind == "model_type" and str((e.get("ctx") or {}).get("class_name", "")).startswith("Sourced"):
            got = e.get("input")  # a bare value where a model file wants the value and its source
            value = _written(got) if not isinstance(got, (dict, list, tuple)) or isinstance(got, list) else "..."
            msgs.append(
                f"{noun} '{loc}': write {{value: {value}, source: \"where the value comes from\"}} "
                f"(every physical value of a model file carries its source)"
            )
        else:
            got = e.get("input")
            msg = _TYPE_MESSAGES.get(kind, msg)
            if kind == "model_type":
                msg = f"expected a mapping of keys ({(e.get('ctx') or {}).get('class_name', 'object')})"
            shown = (
                ""
                if isinstance(got, (dict, list, tuple)) or "input" not in e or _written(got) in msg
                else f" (got {_written(got)})"
            )
            if shown and got is None:  # YAML's empty value (``key:`` with nothing after it)
                shown = " (the key is empty)"
            if shown and kind in _TYPE_MESSAGES and isinstance(got, str) and _is_number(got):
                shown = shown[:-1] + "; write the number without quotes)"
            msgs.append(f"{noun} '{loc}': {msg}{shown}" if loc else msg)
    return f"{source}: " + "; ".join(msgs)


def run_handler(func: Callable[[Any], int | None], args: Any) -> int:
    """Run a command-line handler with the exit statuses of docs/conventions.md: the handler's own
    (0 success, 1 a run that failed for any reason), 2 a usage error (a uvms error, one line on
    stderr), 130 interrupted (Ctrl-C)."""
    import sys

    try:
        return int(func(args) or 0)
    except UVMSError as exc:
        print(f"uvms: error: {one_line(exc)}", file=sys.stderr)  # always one line
        return 2
    except KeyboardInterrupt:
        print("uvms: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (``uvms feasible ... | head``): not an error of ours. Point stdout
        # at /dev/null so the interpreter's final flush does not raise again.
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` as one line (its lines joined), or its type's name when it has none."""
    msg = " ".join(ln.strip() for ln in str(exc).splitlines() if ln.strip())
    return msg or type(exc).__name__
