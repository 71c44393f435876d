"""Model description: the frozen UVMS model and its loader."""
from uvms.model.model import HydroFlags, Model, load_model

__all__ = ["Model", "HydroFlags", "load_model"]
