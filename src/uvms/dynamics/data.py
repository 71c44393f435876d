"""Scratch space for the dynamics algorithms (like Pinocchio's ``Data``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from uvms.dynamics.params import new_workspace


class Data:
    """Workspace for one :class:`~uvms.model.Model`. Results of a call are only valid until the
    next call; the public functions return copies. Holds scratch space only: the kernels'
    model parameters are ``model.kernel``."""

    def __init__(self, model: Any) -> None:
        self.model_id = id(model)
        self._model = model  # holds the model alive, so no other model can reuse its id
        self.P = model.kernel
        self.W = new_workspace(model.nb, model.nv)
        self.J = self.W.J
        self.zero6 = np.zeros(6)
        # the configuration whose kinematics W holds (its bytes; None: unknown): set by
        # Simulator.sense and Simulator.ensure_kinematics, cleared by Simulator.step (the RK4
        # stages use W as their workspace); kept here, so that simulators sharing one Data agree
        self.kinematics_of: bytes | None = None

    def check(self, model: Any) -> None:
        """Raise ``ValueError`` unless this workspace was made by ``model`` (``model.create_data()``)."""
        if self.model_id != id(model):
            raise ValueError("data: it was created by another model: use model.create_data()")
