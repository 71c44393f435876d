"""Simulation: fixed-step RK4 plant, sampled controllers, contact, logging."""

from uvms.sim.contact import CylinderContact, PlaneContact, SphereContact
from uvms.sim.result import TimeSeries
from uvms.sim.simulator import Measurement, Simulator, ThrusterLag, ZeroController

__all__ = [
    "Simulator",
    "PlaneContact",
    "CylinderContact",
    "SphereContact",
    "ThrusterLag",
    "Measurement",
    "ZeroController",
    "TimeSeries",
]
