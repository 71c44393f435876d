"""Exceptions raised by uvms. Every message names what was wrong and what was expected."""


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

    def __init__(self, message: str, time_s: float = float("nan"), what: str = ""):
        super().__init__(message)
        self.time_s = time_s
        self.what = what


def run_handler(func, args) -> int:
    """Run a command-line handler: a uvms error becomes one line on stderr and exit status 2."""
    import sys

    try:
        return int(func(args) or 0)
    except UVMSError as exc:
        print(f"uvms: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("uvms: interrupted", file=sys.stderr)
        return 130
