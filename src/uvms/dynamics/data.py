"""Scratch space for the dynamics algorithms (like Pinocchio's ``Data``)."""
from __future__ import annotations

import numpy as np

from uvms.dynamics import kernels as K
from uvms.dynamics.params import kernel_params, new_workspace


class Data:
    """Workspace for one :class:`~uvms.model.Model`. Results of a call are only valid until the
    next call; the public functions return copies."""

    def __init__(self, model):
        self.model_id = id(model)
        self._model = model  # holds the model alive, so no other model can reuse its id
        self.P = _params_with_governor(model)
        self.W = new_workspace(model.nb, model.nv)
        self.J = np.zeros((6, model.nv))
        self.zero6 = np.zeros(6)

    def check(self, model) -> None:
        if self.model_id != id(model):
            raise ValueError("data was created by another model: use model.create_data()")


def _params_with_governor(model) -> tuple:
    """Kernel parameters with the speed-governor gains b_j = M_jj(neutral) / time constant."""
    P = kernel_params(model)
    W = new_workspace(model.nb, model.nv)
    K.kinematics(P, W, model.neutral())
    K.crba(P, W)
    M = W[7]
    govb = np.array([M[6 + j, 6 + j] for j in range(model.nj)]) / model.speed_governor_time_constant
    return kernel_params(model, govb)
