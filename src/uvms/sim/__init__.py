"""Simulation: fixed-step RK4 plant, sampled controllers, contact, logging."""
from uvms.sim.result import Result
from uvms.sim.simulator import Measurement, PlaneContact, Simulator, ThrusterLag, ZeroController

__all__ = ["Simulator", "PlaneContact", "ThrusterLag", "Measurement", "ZeroController", "Result"]
