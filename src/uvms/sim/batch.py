"""Batched stepping: N environments of one model advanced in one compiled call.

``BatchPhysics(model, num_envs, dt, substeps, contacts)`` holds one workspace and one contact
array per environment; :meth:`BatchPhysics.step` advances arrays ``q[N, nq]``, ``v[N, nv]`` in
place by one control period (``substeps`` RK4 steps of ``dt``) with the held commands
``tau[N, nv]``, in parallel over the environments (numba ``prange``, the interpreter lock
released: :func:`uvms.dynamics.kernels.rk4_batch`). Row i equals :meth:`uvms.Simulator.step`
on environment i bit for bit: both run the same compiled ``rk4_steps``.
"""

from __future__ import annotations

import numba
import numpy as np
from numba.typed import List

from uvms.dynamics import kernels as K
from uvms.dynamics.params import new_workspace
from uvms.errors import ConfigError, plain
from uvms.sim.contact import as_contacts, contact_array


class BatchPhysics:
    """N environments of ``model`` stepped together.

    ``contacts`` is None (no object in any environment) or a list of ``num_envs`` contact specs,
    each what :class:`uvms.Simulator` takes as ``contact`` (None, one object or a sequence).
    ``max_speed`` bounds every generalised velocity as in the Simulator.
    """

    def __init__(
        self, model, num_envs: int, dt: float = 1e-3, substeps: int = 100, contacts=None, max_speed: float = 100.0
    ):
        if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise ConfigError(f"num_envs: expected a whole number >= 1, got {plain(num_envs)}")
        if not (np.isfinite(dt) and dt > 0):
            raise ConfigError(f"dt: expected a positive physics step in s, got {plain(dt)}")
        if not (isinstance(substeps, (int, np.integer)) and substeps >= 1):
            raise ConfigError(
                f"substeps: expected a whole number >= 1 of physics steps per control period, got {plain(substeps)}"
            )
        if not (np.isfinite(max_speed) and max_speed > 0):
            raise ConfigError(f"max_speed: expected a positive speed, got {plain(max_speed)}")
        sea = getattr(model, "sea", None)
        if sea is not None and sea.current_variation is not None:
            raise ConfigError(
                "model: its sea has a current_variation, which only uvms.Simulator draws; a batch "
                "runs waves and a current profile (each environment's clock from 0), not the variation"
            )
        self.model = model
        self.num_envs = int(num_envs)
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.max_speed = float(max_speed)
        self._P = model.kernel
        self._ws = [new_workspace(model.nb, model.nv) for _ in range(self.num_envs)]  # for a batch of one
        ws = List()
        for w in self._ws:
            ws.append(w)
        self._W = ws
        self._C = np.zeros((self.num_envs, 0, K.C_N))
        self.set_contacts(contacts)
        self._f = np.zeros((self.num_envs, 3))
        self._rc = np.zeros(self.num_envs, dtype=np.int64)

    def set_contacts(self, contacts) -> None:
        """Replace every environment's objects: None or a list of ``num_envs`` contact specs."""
        if contacts is None:
            specs = [()] * self.num_envs
        else:
            if isinstance(contacts, (str, bytes)) or not hasattr(contacts, "__len__"):
                raise ConfigError(
                    f"contacts: expected None or a list of {self.num_envs} contact specs "
                    f"(one per environment), got {type(contacts).__name__}"
                )
            if len(contacts) != self.num_envs:
                raise ConfigError(
                    f"contacts: expected {self.num_envs} contact specs (one per environment), got {len(contacts)}"
                )
            specs = [as_contacts(c, f"contacts[{i}]") for i, c in enumerate(contacts)]
        rows = max(len(c) for c in specs)
        C = np.zeros((self.num_envs, rows, K.C_N))
        for i, c in enumerate(specs):
            C[i] = contact_array(c, rows, f"contacts[{i}]")
        self._C = C

    def set_env_contacts(self, i: int, contact) -> None:
        """Replace the objects of environment ``i`` (a contact spec, as ``Simulator(contact=...)``)."""
        if not (isinstance(i, (int, np.integer)) and 0 <= i < self.num_envs):
            raise ConfigError(f"i: expected an environment index in [0, {self.num_envs}), got {plain(i)}")
        objs = as_contacts(contact, f"contacts[{i}]")
        if len(objs) > self._C.shape[1]:
            C = np.zeros((self.num_envs, len(objs), K.C_N))
            C[:, : self._C.shape[1]] = self._C
            self._C = C
        self._C[i] = contact_array(objs, self._C.shape[1], f"contacts[{i}]")

    @property
    def has_friction(self) -> bool:
        """Whether an object of any environment has friction (a state carried between steps)."""
        return bool((self._C[:, :, K.C_MUS] > 0.0).any())

    def contact_state(self, i: int) -> np.ndarray:
        """Environment ``i``'s friction state (anchor, mode: columns ``K.C_AX:K.C_MODE + 1``),
        (rows, 4), a copy; the simulator's rows first (:meth:`set_contact_state`)."""
        return self._C[i, :, K.C_AX : K.C_MODE + 1].copy()

    def set_contact_state(self, i: int, state: np.ndarray) -> None:
        """Environment ``i``'s friction state from ``state`` (n <= rows, 4): a single simulator's
        (``Simulator.contact_state``), the remaining (padding) rows cleared."""
        n = state.shape[0]
        self._C[i, :n, K.C_AX : K.C_MODE + 1] = state
        self._C[i, n:, K.C_AX : K.C_MODE + 1] = 0.0

    def _state(self, name: str, x, n: int) -> None:
        shape = (self.num_envs, n)
        if not (
            isinstance(x, np.ndarray)
            and x.dtype == np.float64
            and x.shape == shape
            and x.flags.c_contiguous
            and x.flags.writeable
        ):
            got = f"shape {x.shape}, dtype {x.dtype}" if isinstance(x, np.ndarray) else type(x).__name__
            raise ValueError(
                f"{name}: expected a writable C-contiguous float64 array of shape {shape} "
                f"(advanced in place), got {got}"
            )

    def step(self, q: np.ndarray, v: np.ndarray, tau) -> tuple[np.ndarray, np.ndarray]:
        """Advance ``q`` (N, nq) and ``v`` (N, nv) in place by one control period with the held
        commands ``tau`` (N, nv). Returns ``(f_W (N, 3), rc (N,))``: each environment's contact
        force on the end-effector (world frame) at the end of the period and its return code
        (0 ok; as ``uvms.dynamics.kernels.rk4_steps``: 1 + k the state became non-finite or
        too fast at step k, -(1 + k) the mass matrix stopped being positive definite)."""
        m = self.model
        self._state("q", q, m.nq)
        self._state("v", v, m.nv)
        tau = np.ascontiguousarray(tau, dtype=np.float64)
        if tau.shape != (self.num_envs, m.nv):
            raise ValueError(f"tau: expected an array of shape {(self.num_envs, m.nv)}, got shape {tau.shape}")
        steps = K.RK4Step(self.dt, self.substeps, self.max_speed)
        if self.num_envs == 1:  # no threads to start and join for one environment: rk4_batch's row 0 itself
            self._f[0] = 0.0
            self._rc[0] = K.rk4_steps(self._P, self._ws[0], self._C[0], (q[0], v[0]), tau[0], steps, self._f[0])
        else:
            # environments handed out one at a time (dynamic scheduling) rather than in one block per
            # thread: on a shared machine a thread that loses its core would hold up a whole block
            chunk = numba.set_parallel_chunksize(1)
            try:
                K.rk4_batch(self._P, self._W, self._C, (q, v), tau, steps, self._f, self._rc)
            finally:
                numba.set_parallel_chunksize(chunk)
        return self._f.copy(), self._rc.copy()
