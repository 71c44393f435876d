"""uvms: simulator and force/motion control of lightweight underwater vehicle-manipulator systems.

Quick start::

    import uvms
    model = uvms.load_model()  # the default model, uvms.model.DEFAULT_MODEL
    data = model.create_data()
    q = model.neutral()
    M = uvms.mass_matrix(model, data, q)
"""

from uvms.errors import ConfigError, ModelError, SimulationError, UVMSError
from uvms.lazy import lazy_names

TYPE_CHECKING = False  # (typing is not imported at run time: `uvms --help` loads this module)
if TYPE_CHECKING:  # the names __getattr__ gives (_LAZY), for the type checker
    from uvms.dynamics import (
        Data,
        bias_forces,
        body_poses,
        end_effector_jacobian,
        end_effector_pose,
        forward_dynamics,
        frame_jacobian,
        frame_pose,
        inverse_dynamics,
        kinetic_energy,
        mass_matrix,
        simulate_prescribed,
    )
    from uvms.episode import Episode, EpisodeResult, Physics, StartAt, StepOutcome, Task, simulate
    from uvms.model import HydroFlags, Model, load_model
    from uvms.sim import Measurement, PlaneContact, Simulator, ThrusterLag, TimeSeries, ZeroController
    from uvms.sim.contact import CylinderContact, SphereContact
    from uvms.sim.simulator import Controller, as_controller
del TYPE_CHECKING

__version__ = "0.1.0"

# The public names, imported on first use (PEP 562): ``import uvms`` and ``uvms --help`` do not
# load NumPy, numba or the kernels until something needs them.
_LAZY = {
    "uvms.dynamics": (
        "Data",
        "bias_forces",
        "body_poses",
        "end_effector_jacobian",
        "end_effector_pose",
        "forward_dynamics",
        "frame_jacobian",
        "frame_pose",
        "inverse_dynamics",
        "kinetic_energy",
        "mass_matrix",
        "simulate_prescribed",
    ),
    "uvms.model": ("HydroFlags", "Model", "load_model"),
    "uvms.sim": ("Measurement", "PlaneContact", "TimeSeries", "Simulator", "ThrusterLag", "ZeroController"),
    "uvms.sim.simulator": ("Controller", "as_controller"),
    "uvms.episode": ("Episode", "EpisodeResult", "Physics", "StartAt", "StepOutcome", "Task", "simulate"),
    "uvms.sim.contact": ("CylinderContact", "SphereContact"),
}
_WHERE = {name: mod for mod, names in _LAZY.items() for name in names}

__all__ = [
    "load_model",
    "Model",
    "HydroFlags",
    "Data",
    "mass_matrix",
    "bias_forces",
    "inverse_dynamics",
    "forward_dynamics",
    "end_effector_pose",
    "end_effector_jacobian",
    "frame_pose",
    "frame_jacobian",
    "body_poses",
    "kinetic_energy",
    "simulate_prescribed",
    "Simulator",
    "PlaneContact",
    "ThrusterLag",
    "Measurement",
    "TimeSeries",
    "Controller",
    "ZeroController",
    "as_controller",
    "Task",
    "StartAt",
    "Episode",
    "EpisodeResult",
    "Physics",
    "StepOutcome",
    "simulate",
    "CylinderContact",
    "SphereContact",
    "UVMSError",
    "ModelError",
    "ConfigError",
    "SimulationError",
]


__getattr__, __dir__ = lazy_names("uvms", globals(), _WHERE)
