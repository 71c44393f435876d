"""uvms: simulator and force/motion control of lightweight underwater vehicle-manipulator systems.

Quick start::

    import uvms
    model = uvms.load_model("nessie-hdt")
    data = model.create_data()
    q = model.neutral()
    M = uvms.mass_matrix(model, data, q)
"""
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
from uvms.errors import ConfigError, ModelError, SimulationError, UVMSError
from uvms.model import HydroFlags, Model, load_model
from uvms.sim import Measurement, PlaneContact, Result, Simulator, ThrusterLag, ZeroController

__version__ = "0.1.0"

__all__ = [
    "load_model", "Model", "HydroFlags", "Data",
    "mass_matrix", "bias_forces", "inverse_dynamics", "forward_dynamics",
    "end_effector_pose", "end_effector_jacobian", "frame_pose", "frame_jacobian", "body_poses",
    "kinetic_energy", "simulate_prescribed",
    "Simulator", "PlaneContact", "ThrusterLag", "Measurement", "Result", "ZeroController",
    "UVMSError", "ModelError", "ConfigError", "SimulationError",
]
