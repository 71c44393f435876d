"""``uvms bench``: how fast the uvms plant is, next to MuJoCo on the same body tree.

Measured in one run, medians over ``--repeats``:

* one forward-dynamics evaluation: the compiled kernel
  :func:`uvms.dynamics.kernels.forward_dynamics` called from a numba-compiled loop, and the
  Python-level :func:`uvms.forward_dynamics`; next to MuJoCo's ``mj_forward`` called from a
  compiled loop (through ``ctypes``; a Python loop if that is unavailable) and from Python;
* one RK4 physics step at dt = 1 ms: :func:`uvms.dynamics.kernels.rk4_steps` per step, next
  to ``mj_step`` with ``integrator = RK4`` (``mj_step(m, d, nstep=N)``, a loop in C);
* the real-time factor of the plant alone (simulated seconds per wall second, dt = 1 ms,
  physics only), of the plant with a zero controller (:func:`scenario_realtime_factor`) and of
  the closed loop of each strategy on the paper's stiff case (:func:`full_scenario_times`), each
  next to the plant alone measured in the same run;
* the whole ``uvms run`` command of that 150 s scenario as a user runs it (a new process:
  imports, cached kernels, simulation, default outputs; :func:`run_command_times`), with the
  same command for 0.1 s next to it (its start-up and outputs alone);
* batched stepping (:class:`uvms.sim.batch.BatchPhysics`, 64 environments, dt = 1 ms, 10 Hz)
  next to the single-environment compiled rate, and each public dynamics function from Python
  next to ``mj_forward`` from Python (:func:`time_batch_and_api`; docs/contact.md); the batch's
  and the vector environment's speed-ups each next to what two plain threads of the same kernel
  get from the machine at that moment (:func:`two_thread_probe`).

The MuJoCo model is built from :meth:`uvms.Model.to_urdf` with the ``mujoco.MjSpec`` API:
a free joint on the vehicle, the URDF inertials unchanged (geoms carry no mass and collide
with nothing), a cylinder (r 0.15 m, half-length 0.85 m, along x) on the vehicle and a capsule
(r 0.07 m) along each arm link with MuJoCo's ellipsoid fluid model, water (density 1025,
viscosity 1e-3), buoyancy as per-body gravity compensation (rho V / m), the uvms joint
friction as joint damping. It is the same tree doing comparable work, not the same
hydrodynamic model; the comparison is one of cost.

* MuJoCo simulating the same tree for the scenario's 150 s, RK4 at 1 ms, in one
  ``mj_step(nstep=150000)`` (:func:`mujoco_scenario_time`), right after each whole ``uvms
  run``: a shared machine's load changes by the minute, so each ratio is a median over pairs
  timed back to back (the closed loop's over its own physics: every ``Simulator.step`` of the
  same run timed);
* the first command after an install (:func:`first_compile_times`): ``uvms run`` of the paper's
  coupled case in a new process whose numba cache is empty (``NUMBA_CACHE_DIR`` a temporary
  folder: the kernels cached beside the package are left alone), then a decoupled run on that
  cache (which compiles the decoupled strategy's kernels alone), then a coupled one, which must
  compile nothing.

Targets: our RK4 step <= 0.5 x MuJoCo's RK4 step; >= 100x real time at dt = 1 ms; and,
as ratios measured in the same run: the closed loop of both strategies at >= 90% of the
plant alone's rate, the whole ``uvms run`` of the 150 s case in <= 0.6x the time MuJoCo takes to
simulate it, and the first command (its kernels compiled) in <= 25 s of wall time. A miss is
printed (MISS), never raised: benchmarks print, tests never time.
"""

from __future__ import annotations

import ctypes
import glob
import os
import platform
import statistics
import time
from typing import Any

import numpy as np

from uvms.errors import ConfigError
from uvms.model import DEFAULT_MODEL

DT = 1e-3
STEP_RATIO_TARGET = 0.5  # our RK4 step / MuJoCo's RK4 step
RTF_TARGET = 100.0  # simulated seconds per wall second at dt = 1 ms
CLOSED_LOOP_RATIO_TARGET = 0.9  # closed loop (plant + compiled controller + log) / plant alone, rates
RUN_VS_MUJOCO_TARGET = 0.6  # the whole `uvms run` process / MuJoCo simulating the same 150 s, RK4, 1 ms
FIRST_COMPILE_TARGET_S = 25.0  # the first `uvms run` after an install (its kernels compiled), wall time
SCENARIO_DURATION = 150.0
# batch sizes: calls (or steps) timed together in one repeat
N_FD_KERNEL = 20000
N_FD_PYTHON = 5000
N_STEPS = 2000

LINK_RADIUS = 0.07
MJ_DENSITY = 1025.0
MJ_VISCOSITY = 1e-3


# ---------------------------------------------------------------------- states
def bench_state(model):
    """The state every figure is measured at: vehicle at the origin, level, arm at its rest posture
    (:meth:`uvms.Model.rest_posture`),
    a small velocity on every coordinate (so every velocity term does work), zero command."""
    q = model.neutral()
    q[7 : 7 + model.nj] = model.rest_posture()
    v = np.zeros(model.nv)
    v[:6] = [0.2, 0.02, 0.05, 0.01, 0.02, 0.03]
    v[6:] = 0.05
    tau = np.zeros(model.nv)
    return q, v, tau


# ---------------------------------------------------------------------- MuJoCo model
def _vehicle_cylinder(model) -> tuple[float, float]:
    """The vehicle's collision cylinder in the MuJoCo mirror, (radius, half length) in m: its model
    file's cylinder hull (``scenario.hull``); a box hull gives the cylinder through its corners'
    cross-section along x."""
    hull = model.scenario_value("hull")
    if hull is None:
        raise ConfigError(
            f"uvms bench: model {model.name!r}: its model file gives no scenario.hull, the vehicle's "
            f"shape the MuJoCo mirror needs (docs/model-files.md)"
        )
    if hull.shape == "cylinder":
        return float(hull.radius), float(hull.length) / 2
    return float(np.hypot(hull.size[1], hull.size[2])) / 2, float(hull.size[0]) / 2


def _require_mujoco():
    from uvms.extras import require

    with require("bench", "uvms bench"):
        import mujoco
    return mujoco


def mujoco_spec(model):
    """``mujoco.MjSpec`` of the uvms body tree (see the module docstring for what is added)."""
    mujoco = _require_mujoco()
    from uvms.errors import ConfigError

    if model.mimics:  # MuJoCo would take them as free joints (or soft equality constraints), not the map
        raise ConfigError(
            f"model {model.name!r}: uvms bench compares with MuJoCo on models without mimic "
            f"joints; this one has {', '.join(model.mimics)}"
        )
    spec = mujoco.MjSpec.from_string(model.to_urdf())
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    vehicle = spec.body(model.body_names[0])
    if vehicle is None:
        raise RuntimeError(f"MuJoCo dropped the root link {model.body_names[0]!r}")
    vehicle.add_freejoint(name=f"{model.body_names[0]}_free")

    def add_geom(body, gtype, a, b, radius):
        g = body.add_geom()
        g.type = gtype
        g.fromto = np.r_[a, b]
        g.size = [radius, 0.0, 0.0]
        g.mass = 0.0  # never changes inertias (inertiafromgeom is off anyway)
        g.contype = 0  # no collisions: the uvms plant has no self-contact either
        g.conaffinity = 0
        g.fluid_ellipsoid = 1.0  # fluidshape="ellipsoid", default fluidcoef

    radius, half_length = _vehicle_cylinder(model)
    add_geom(vehicle, mujoco.mjtGeom.mjGEOM_CYLINDER, [-half_length, 0, 0], [half_length, 0, 0], radius)
    rho = model.water_density
    vehicle.gravcomp = rho * model.volume[0] / model.mass[0]
    for i in range(1, model.nb):
        body = spec.body(model.body_names[i])
        children = [k for k in range(model.nb) if int(model.parent[k]) == i]
        if children:
            end = np.asarray(model.p_parent[children[0]])
        elif i == model.ee_body:
            end = np.asarray(model.p_ee)
        else:
            end = 2.0 * np.asarray(model.com[i])
        if np.linalg.norm(end) > 1e-6:
            add_geom(body, mujoco.mjtGeom.mjGEOM_CAPSULE, [0, 0, 0], end, LINK_RADIUS)
        else:  # a point-like link: a sphere
            g = body.add_geom()
            g.type = mujoco.mjtGeom.mjGEOM_SPHERE
            g.size = [LINK_RADIUS, 0.0, 0.0]
            g.mass, g.contype, g.conaffinity, g.fluid_ellipsoid = 0.0, 0, 0, 1.0
        body.gravcomp = rho * model.volume[i] / model.mass[i]  # buoyancy at the centre of mass
        joint = spec.joint(model.body_joint_names[i - 1])
        if joint is not None:
            damping = np.zeros(len(joint.damping))  # MuJoCo 4: [linear, higher-order terms]
            damping[0] = float(model.joint_friction[model.body_coord[i]])
            joint.damping = damping
    o = spec.option
    o.density = MJ_DENSITY
    o.viscosity = MJ_VISCOSITY
    o.gravity = [0.0, 0.0, -9.81]
    o.integrator = mujoco.mjtIntegrator.mjINT_RK4
    o.timestep = DT
    return spec


def mujoco_model(model):
    """Compiled ``mujoco.MjModel`` of the uvms body tree, RK4 at 1 ms, ellipsoid fluid model."""
    return mujoco_spec(model).compile()


def check_mujoco_model(model, mjm) -> dict:
    """Sizes and masses of the MuJoCo model against the uvms model."""
    mujoco = _require_mujoco()
    mass_uvms = float(np.sum(model.mass))
    mass_mj = float(np.sum(mjm.body_mass))
    names = [mujoco.mj_id2name(mjm, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(mjm.nbody)]
    per_body = all(
        n in names and abs(float(mjm.body_mass[names.index(n)]) - float(model.mass[k])) < 1e-9
        for k, n in enumerate(model.body_names)
    )
    ok = mjm.nq == model.nq and mjm.nv == model.nv and abs(mass_mj - mass_uvms) < 1e-9 and per_body
    return dict(
        nq=int(mjm.nq),
        nv=int(mjm.nv),
        nbody=int(mjm.nbody),
        ngeom=int(mjm.ngeom),
        expected_nq=model.nq,
        expected_nv=model.nv,
        total_mass_kg=mass_mj,
        expected_total_mass_kg=mass_uvms,
        per_body_masses_match=per_body,
        fluid_ellipsoid_geoms=int(np.sum(mjm.geom_fluid[:, 0] > 0)),
        integrator="RK4" if mjm.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 else str(mjm.opt.integrator),
        timestep_s=float(mjm.opt.timestep),
        density=float(mjm.opt.density),
        viscosity=float(mjm.opt.viscosity),
        ok=bool(ok),
    )


def _mj_set_state(mujoco, mjm, d, q, v, tau):
    """Load the uvms state into MuJoCo: free joint qpos = [p, quat (w, x, y, z)], qvel =
    [world linear velocity, body angular velocity]."""
    mujoco.mj_resetData(mjm, d)
    x, y, z, w = q[3:7]
    d.qpos[:3] = q[:3]
    d.qpos[3:7] = [w, x, y, z]
    d.qpos[7:] = q[7:]
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, np.array([w, x, y, z]))
    d.qvel[:3] = R.reshape(3, 3) @ v[:3]
    d.qvel[3:] = v[3:]
    d.qfrc_applied[:] = tau


# ---------------------------------------------------------------------- timing helpers
def _median_per_call(run, n: int, repeats: int, reset=None) -> tuple[float, list[float]]:
    samples = []
    for _ in range(repeats):
        if reset is not None:
            reset()
        t0 = time.perf_counter()
        run(n)
        samples.append((time.perf_counter() - t0) / n)
    return statistics.median(samples), samples


_FD_LOOP = None


def _fd_loop():
    global _FD_LOOP
    if _FD_LOOP is None:
        from numba import njit

        from uvms.dynamics import kernels as K

        fd = K.forward_dynamics

        @njit(cache=False)
        def loop(P, W, q, v, tau, fext, dv, n):
            ok = True
            for _ in range(n):
                ok &= fd(P, W, q, v, tau, fext, dv)
            return ok

        _FD_LOOP = loop
    return _FD_LOOP


def _mj_c_forward_loop(mujoco):
    """A compiled loop calling libmujoco's ``mj_forward`` (no Python in between), or None."""
    try:
        from numba import njit

        libs = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
        if not libs:
            return None
        lib = ctypes.CDLL(libs[0])
        fwd = lib.mj_forward
        fwd.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        fwd.restype = None

        @njit(cache=False)
        def loop(pm, pd, n):
            for _ in range(n):
                fwd(pm, pd)

        return loop
    except Exception:  # noqa: BLE001 - optional fast path, fall back to the Python loop
        return None


# ---------------------------------------------------------------------- measurements
def time_uvms(model, repeats: int) -> dict:
    import uvms
    from uvms.dynamics import kernels as K

    data = model.create_data()
    P, W = data.P, data.W
    q0, v0, tau = bench_state(model)
    fext = np.zeros(6)
    dv = np.zeros(model.nv)
    C = np.zeros((0, K.C_N))
    f_out = np.zeros(3)
    loop = _fd_loop()
    # warm-up: compile (or load from cache) every kernel on these argument types
    if not loop(P, W, q0, v0, tau, fext, dv, 10):
        raise RuntimeError("forward_dynamics: mass matrix not positive definite at the bench state")
    uvms.forward_dynamics(model, data, q0, v0, tau)
    q, v = q0.copy(), v0.copy()
    rc = K.rk4_steps(P, W, C, (q, v), tau, K.RK4Step(DT, 10, 100.0), f_out)
    if rc != 0:
        raise RuntimeError(f"rk4_steps failed during warm-up (code {rc})")

    fd_kernel, fd_kernel_s = _median_per_call(lambda n: loop(P, W, q0, v0, tau, fext, dv, n), N_FD_KERNEL, repeats)

    def py_loop(n):
        for _ in range(n):
            uvms.forward_dynamics(model, data, q0, v0, tau)

    fd_python, fd_python_s = _median_per_call(py_loop, N_FD_PYTHON, repeats)

    def reset():
        q[:] = q0
        v[:] = v0

    def steps(n):
        rc = K.rk4_steps(P, W, C, (q, v), tau, K.RK4Step(DT, n, 100.0), f_out)
        if rc != 0:
            raise RuntimeError(f"rk4_steps failed (code {rc})")

    rk4, rk4_s = _median_per_call(steps, N_STEPS, repeats, reset)
    return dict(
        forward_dynamics_kernel_s=fd_kernel,
        forward_dynamics_python_s=fd_python,
        rk4_step_s=rk4,
        samples=dict(forward_dynamics_kernel_s=fd_kernel_s, forward_dynamics_python_s=fd_python_s, rk4_step_s=rk4_s),
    )


def time_mujoco(model, mjm, repeats: int) -> dict:
    mujoco = _require_mujoco()
    d = mujoco.MjData(mjm)
    q0, v0, tau = bench_state(model)

    def reset():
        _mj_set_state(mujoco, mjm, d, q0, v0, tau)

    reset()
    mujoco.mj_forward(mjm, d)
    mujoco.mj_step(mjm, d, nstep=10)  # warm-up

    c_loop = _mj_c_forward_loop(mujoco)
    if c_loop is not None:
        pm, pd = mjm._address, d._address
        reset()
        c_loop(pm, pd, 10)  # compile
        fwd_c, fwd_c_s = _median_per_call(lambda n: c_loop(pm, pd, n), N_FD_KERNEL, repeats, reset)
        c_how = "compiled loop (ctypes)"
    else:
        fwd_c, fwd_c_s, c_how = None, None, None

    def py_loop(n):
        for _ in range(n):
            mujoco.mj_forward(mjm, d)

    fwd_py, fwd_py_s = _median_per_call(py_loop, N_FD_PYTHON, repeats, reset)
    if fwd_c is None:
        fwd_c, fwd_c_s, c_how = fwd_py, fwd_py_s, "Python loop (no ctypes path)"

    step, step_s = _median_per_call(lambda n: mujoco.mj_step(mjm, d, nstep=n), N_STEPS, repeats, reset)
    # Is MuJoCo's own simulation of the same state stable? (its fluid model applies the added
    # mass as a force, explicitly: a light body in water can go unstable, and the timing above
    # would then be of a state MuJoCo resets)
    reset()
    unstable_at = None
    for k in range(N_STEPS):
        mujoco.mj_step(mjm, d)
        bad = any(
            d.warning[w].number > 0
            for w in (
                mujoco.mjtWarning.mjWARN_BADQACC,
                mujoco.mjtWarning.mjWARN_BADQVEL,
                mujoco.mjtWarning.mjWARN_BADQPOS,
            )
        )
        if bad or not np.all(np.isfinite(d.qpos)):
            unstable_at = (k + 1) * mjm.opt.timestep
            break
    return dict(
        mj_forward_compiled_s=fwd_c,
        mj_forward_compiled_how=c_how,
        mj_forward_python_s=fwd_py,
        mj_step_rk4_s=step,
        mj_unstable_at_s=unstable_at,
        samples=dict(mj_forward_compiled_s=fwd_c_s, mj_forward_python_s=fwd_py_s, mj_step_rk4_s=step_s),
    )


# ---------------------------------------------------------------------- batched stepping, Python API
BATCH_ENVS = 64  # a vector of 64 of the default model, dt 1 ms, actions at 10 Hz
BATCH_SUBSTEPS = 100
BATCH_PERIODS = 5  # control periods per timed repeat (64 x 100 x 5 = 32,000 physics steps)
BATCH_SPEEDUP_TARGET = 1.8  # aggregate rate / single-environment compiled rate, 2 cores
BATCH_RATE_TARGET = 250_000.0  # physics steps per second (MarineGym's GPU figure)
API_RATIO_TARGET = 2.0  # each Python API call / mj_forward from Python


def batch_states(model, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` copies of the bench state, (n, nq) and (n, nv), with seeded perturbations of the
    vehicle's position and the joints (1 cm, 0.01 rad): the batch's environments."""
    q0, v0, _ = bench_state(model)
    rng = np.random.default_rng(14)
    Q0 = np.tile(q0, (n, 1))
    Q0[:, :3] += rng.normal(scale=0.01, size=(n, 3))
    Q0[:, 7:] += rng.normal(scale=0.01, size=(n, model.nj))
    return Q0, np.tile(v0, (n, 1))


def two_thread_probe(model, n: int = 2, periods: int = BATCH_PERIODS):
    """The host's own two-core scaling of the plant's step, the reference of the batch and vector
    targets: a function that advances ``n`` environments of ``model`` (the bench state with seeded
    perturbations, the paper's plane in each) by ``periods`` control periods of BATCH_SUBSTEPS
    ``rk4_steps`` of DT, once one environment after another in this thread and once split between
    two Python threads (``rk4_steps`` releases the interpreter lock; each thread has its own
    workspaces and contact arrays), and returns ``(rate_one, rate_two, states_one, states_two)``:
    physics steps per second of each, and the final ``(q, v)`` of each, which are equal bit for bit.

    No batching is involved: the ratio ``rate_two / rate_one`` is what two threads of this kernel
    get from this machine at that moment. On a virtual machine whose cores are shared with other
    guests it is below 2 and changes within a second."""
    import threading

    import uvms
    from uvms.dynamics import kernels as K

    if not (isinstance(n, int) and n >= 2 and n % 2 == 0):
        raise ValueError(f"n: expected an even number of environments >= 2, got {n!r}")
    Q0, V0 = batch_states(model, n)
    tau = np.zeros((n, model.nv))
    plane = uvms.PlaneContact((2.0, 0.0, -2.0), stiffness=1e5)
    spec = K.RK4Step(DT, BATCH_SUBSTEPS, 100.0)
    P = model.create_data().P
    lanes = [(model.create_data().W, plane.array(), np.zeros(3)) for _ in range(2)]
    steps = n * BATCH_SUBSTEPS * periods
    failed: list[int] = []

    def advance(q, v, rows, lane):
        W, C, f_out = lanes[lane]
        for _ in range(periods):
            for i in rows:
                if K.rk4_steps(P, W, C, (q[i], v[i]), tau[i], spec, f_out) != 0:
                    failed.append(i)
                    return

    def measure():
        q1, v1, q2, v2 = Q0.copy(), V0.copy(), Q0.copy(), V0.copy()
        for _, C, _ in lanes:
            K.reset_friction(C)  # (a contact state, were the plane to have friction)
        t0 = time.perf_counter()
        advance(q1, v1, range(n), 0)
        one = time.perf_counter() - t0
        threads = [
            threading.Thread(target=advance, args=(q2, v2, range(k * n // 2, (k + 1) * n // 2), k)) for k in range(2)
        ]
        t0 = time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        two = time.perf_counter() - t0
        if failed:
            raise RuntimeError(f"the two-thread probe: rk4_steps failed on environment {failed[0]}")
        return steps / one, steps / two, (q1, v1), (q2, v2)

    return measure


def time_batch_and_api(model, mjm, repeats: int) -> dict:
    """Batched stepping and the Python API. (1) :class:`uvms.sim.batch.BatchPhysics` of BATCH_ENVS environments
    (the bench state with seeded perturbations, the paper's plane in each) next to the same
    physics steps of one environment by :func:`uvms.dynamics.kernels.rk4_steps` (the
    single-environment compiled rate), each repeat timing both back to back. (2) Each public
    dynamics function called from Python next to ``mj_forward`` called from Python on the
    same tree, interleaved per repeat; the ratio is the median of the per-repeat ratios (the
    machine may be shared: a ratio from one moment is steadier than two medians)."""
    import numba

    import uvms
    from uvms.dynamics import kernels as K
    from uvms.sim.batch import BatchPhysics

    mujoco = _require_mujoco()
    n = BATCH_ENVS
    q0, v0, tau0 = bench_state(model)
    Q0, V0 = batch_states(model, n)
    tau = np.zeros((n, model.nv))
    plane = uvms.PlaneContact((2.0, 0.0, -2.0), stiffness=1e5)
    batch = BatchPhysics(model, n, DT, BATCH_SUBSTEPS, contacts=[plane] * n)
    q, v = Q0.copy(), V0.copy()
    batch.step(q, v, tau)  # warm-up: compile or load
    data = model.create_data()
    P, W, C = data.P, data.W, plane.array()
    f_out = np.zeros(3)
    steps = n * BATCH_SUBSTEPS * BATCH_PERIODS
    spec = K.RK4Step(DT, BATCH_SUBSTEPS, 100.0)

    def single():
        for _ in range(BATCH_PERIODS):
            for i in range(n):
                if K.rk4_steps(P, W, C, (q[i], v[i]), tau[i], spec, f_out) != 0:
                    raise RuntimeError("rk4_steps failed in the batch bench")

    def batched():
        for _ in range(BATCH_PERIODS):
            if np.any(batch.step(q, v, tau)[1] != 0):
                raise RuntimeError("BatchPhysics.step failed in the batch bench")

    rate_single: list[float] = []
    rate_batch: list[float] = []
    cpu_single: list[float] = []
    cpu_batch: list[float] = []
    host: list[float] = []  # two threads of rk4_steps / one, right after each pair
    probe = two_thread_probe(model, n)
    for _ in range(repeats):
        for run, out, cpu in ((single, rate_single, cpu_single), (batched, rate_batch, cpu_batch)):
            q[:], v[:] = Q0, V0
            t0, c0 = time.perf_counter(), time.process_time()
            run()
            wall = time.perf_counter() - t0
            out.append(steps / wall)
            cpu.append((time.process_time() - c0) / wall)  # cores this process got, on average
        one, two, _, _ = probe()
        host.append(two / one)
    speedups = [b / a for a, b in zip(rate_single, rate_batch)]

    # Python API next to mj_forward from Python
    d = mujoco.MjData(mjm)
    _mj_set_state(mujoco, mjm, d, q0, v0, tau0)
    ee = model.ee_frame
    calls = {
        "forward_dynamics": lambda: uvms.forward_dynamics(model, data, q0, v0, tau0),
        "mass_matrix": lambda: uvms.mass_matrix(model, data, q0),
        "bias_forces": lambda: uvms.bias_forces(model, data, q0, v0),
        "frame_pose": lambda: uvms.frame_pose(model, data, q0, ee),
        "frame_jacobian": lambda: uvms.frame_jacobian(model, data, q0, ee),
    }

    def per_call(f):
        f()
        t0 = time.perf_counter()
        for _ in range(N_FD_PYTHON):
            f()
        return (time.perf_counter() - t0) / N_FD_PYTHON

    api: dict[str, list[float]] = {name: [] for name in calls}
    mj = []
    for _ in range(repeats):
        mj.append(per_call(lambda: mujoco.mj_forward(mjm, d)))
        for name, f in calls.items():
            api[name].append(per_call(f))
    api_ratio = {name: statistics.median([a / b for a, b in zip(t, mj)]) for name, t in api.items()}
    worst = max(api_ratio, key=lambda name: api_ratio[name])
    speedup = statistics.median(speedups)
    rate = statistics.median(rate_batch)
    return dict(
        envs=n,
        substeps=BATCH_SUBSTEPS,
        periods=BATCH_PERIODS,
        threads=numba.get_num_threads(),
        cpus=os.cpu_count(),
        physics_steps=steps,
        single_rate_steps_per_s=statistics.median(rate_single),
        batch_rate_steps_per_s=rate,
        speedup=speedup,
        host_two_thread_speedup=statistics.median(host),
        share_of_host=statistics.median(b / h for b, h in zip(speedups, host)),
        cores_single=statistics.median(cpu_single),
        cores_batch=statistics.median(cpu_batch),
        api_s={k: statistics.median(t) for k, t in api.items()},
        mj_forward_python_s=statistics.median(mj),
        api_ratio=api_ratio,
        samples=dict(
            single_rate=rate_single, batch_rate=rate_batch, speedup=speedups, host=host, api_s=api, mj_forward_s=mj
        ),
        targets=[
            dict(
                name=f"batch of {n}: >= {BATCH_SPEEDUP_TARGET:g} x the single-environment rate",
                value=speedup,
                limit=BATCH_SPEEDUP_TARGET,
                unit="x",
                passed=bool(speedup >= BATCH_SPEEDUP_TARGET),
            ),
            dict(
                name=f"batch of {n}: >= {BATCH_RATE_TARGET:,.0f} physics steps/s",
                value=rate,
                limit=BATCH_RATE_TARGET,
                unit="steps/s",
                passed=bool(rate >= BATCH_RATE_TARGET),
            ),
            dict(
                name=f"Python API <= {API_RATIO_TARGET:g} x mj_forward from Python (worst: {worst})",
                value=api_ratio[worst],
                limit=API_RATIO_TARGET,
                unit="x",
                passed=bool(api_ratio[worst] <= API_RATIO_TARGET),
            ),
        ],
    )


def format_batch_and_api(b: dict | None) -> list[str]:
    """Report lines of :func:`time_batch_and_api`."""
    if not b:
        return []
    return [
        "",
        f"batched stepping: {b['envs']} environments, dt = {DT * 1e3:g} ms, {b['substeps']} steps per action "
        f"(10 Hz), {b['physics_steps']:,} physics steps per repeat; {b['threads']} numba threads, {b['cpus']} CPUs:",
        f"  {'one environment (rk4_steps, one after another)':52s}{b['single_rate_steps_per_s']:12,.0f} steps/s"
        f"   (on {b['cores_single']:.2f} cores: CPU time / wall time; "
        f"{b['single_rate_steps_per_s'] / max(b['cores_single'], 1e-9):,.0f} per CPU-second)",
        f"  {'BatchPhysics.step (one prange call per action)':52s}{b['batch_rate_steps_per_s']:12,.0f} steps/s"
        f"   (on {b['cores_batch']:.2f} cores; {b['batch_rate_steps_per_s'] / max(b['cores_batch'], 1e-9):,.0f} "
        f"per CPU-second)   {b['speedup']:.2f} x",
        f"  {'reference: two threads of rk4_steps, no batch':52s}{b['host_two_thread_speedup']:12.2f} x"
        f"   (this machine's two-core scaling of the kernel; the batch: {b['share_of_host']:.0%} of it)",
        *(
            ["  (the machine is busy: this process got fewer cores than it asked for; the rates are of that share)"]
            if b["cores_batch"] < 0.9 * min(b["threads"], b["cpus"] or 1)
            else []
        ),
        f"Python API next to mj_forward from Python ({_us(b['mj_forward_python_s']).strip()} per call here):",
        *[f"  {name:38s}{_us(b['api_s'][name]):>12s}   {b['api_ratio'][name]:.2f} x" for name in b["api_s"]],
    ]


# ---------------------------------------------------------------------- environments
ENV_TASKS = ("Reach", "StationKeep", "Push")
ENV_STEPS = 40  # env.step calls per timed repeat (4 s of an episode at 10 Hz)
ENV_OVERHEAD_TARGET = 1.10  # env.step / the physics of its substeps
VECTOR_STEPS = 3  # vector steps per timed repeat (64 x 100 x 3 = 19,200 physics steps)


def time_env_steps(model_name: str, repeats: int) -> list[dict]:
    """Each task's ``env.step`` (zero action) next to the physics of its
    substeps, ``Simulator.step`` from a copy of the same state with the command the step held,
    timed alternately in one loop; the ratio is the median over repeats of (sum of env.step
    times) / (sum of physics times) of ENV_STEPS steps (paired: the machine's load hits both).
    ``cpu_ratio`` is the same ratio of the thread's CPU time (``time.thread_time``): on a loaded
    machine the wall times take the preemptions of whichever call was running, the CPU times not."""
    from uvms.extras import require

    with require("bench", "uvms bench"):
        import gymnasium as gym

    import uvms.envs  # noqa: F401 - registers the environments

    out = []
    for name in ENV_TASKS:
        env: Any = gym.make(f"uvms/{name}-v0", model=model_name).unwrapped  # (a UVMSEnv; typed as any Env)
        sim = env.simulator
        a = np.zeros(env.action_space.shape)
        env.reset(seed=0)
        env.step(a)  # warm-up: compile or load the kernels
        env.reset(seed=0)
        ratios, cpu_ratios, t_env, t_phys = [], [], [], []
        cpu = time.thread_time  # this thread's CPU time: what the load's preemptions leave out
        for r in range(repeats):
            se = sp = ce = cp = 0.0
            for _ in range(ENV_STEPS):
                q, v = env.physics.q.copy(), env.physics.v.copy()
                c0, t0 = cpu(), time.perf_counter()
                _, _, terminated, truncated, _ = env.step(a)
                t1, c1 = time.perf_counter(), cpu()
                tau = env.result().tau[-1].copy()  # the command the step held
                c2, t2 = cpu(), time.perf_counter()
                sim.step(q, v, tau)
                t3, c3 = time.perf_counter(), cpu()
                se, sp, ce, cp = se + t1 - t0, sp + t3 - t2, ce + c1 - c0, cp + c3 - c2
                t_env.append(t1 - t0)
                t_phys.append(t3 - t2)
                if terminated or truncated:
                    env.reset(seed=r)
            ratios.append(se / sp)
            cpu_ratios.append(ce / cp if cp > 0 else float("nan"))
        ratio = statistics.median(ratios)
        out.append(
            dict(
                task=name,
                env_step_s=statistics.median(t_env),
                physics_s=statistics.median(t_phys),
                ratio=ratio,
                cpu_ratio=statistics.median(cpu_ratios),
                substeps=sim.substeps,
                samples=ratios,
                cpu_samples=cpu_ratios,
                target=dict(
                    name=f"{name}: env.step <= {ENV_OVERHEAD_TARGET:.2f} x its physics",
                    value=ratio,
                    limit=ENV_OVERHEAD_TARGET,
                    unit="x",
                    passed=bool(ratio <= ENV_OVERHEAD_TARGET),
                ),
            )
        )
    return out


def time_vector_env(model_name: str, repeats: int, single_rate: float) -> dict:
    """The whole ``step`` of a vector of BATCH_ENVS Push environments
    (``gymnasium.make_vec``, zero actions, dt = 1 ms, 10 Hz) in physics steps per second, with the
    share of its batched compiled call, next to ``single_rate`` (one environment's ``rk4_steps``,
    measured in the same run by :func:`time_batch_and_api`); and one-environment BatchPhysics
    next to ``Simulator.step`` (what a batch of one costs over no batch)."""
    from uvms.extras import require

    with require("bench", "uvms bench"):
        import gymnasium as gym

    import uvms.envs  # noqa: F401
    from uvms.sim.batch import BatchPhysics

    made = gym.make_vec("uvms/Push-v0", num_envs=BATCH_ENVS, vectorization_mode="vector_entry_point", model=model_name)
    vec: Any = getattr(made, "unwrapped", made)  # (the UVMSVectorEnv; typed as any VectorEnv)
    if vec.batch is None:
        raise RuntimeError("the vector environment of the bench is not batched")
    a = np.zeros(vec.action_space.shape)
    vec.reset(seed=0)
    vec.step(a)  # warm-up
    steps = BATCH_ENVS * vec.envs[0].simulator.substeps * VECTOR_STEPS
    rates, cores, call_share, python_ms, python_cpu_ms = [], [], [], [], []
    host_one, host = [], []  # the two-thread probe right after each repeat: one thread's rate, two / one
    probe = two_thread_probe(vec.envs[0].plant, BATCH_ENVS)
    for _ in range(repeats):
        # the batched compiled call inside the vector step: its wall and this thread's CPU time,
        # which the vector environment accumulates (batch_wall_s, batch_cpu_s)
        call0, cpu0 = vec.batch_wall_s, vec.batch_cpu_s
        t0, c0, th0 = time.perf_counter(), time.process_time(), time.thread_time()
        for _ in range(VECTOR_STEPS):
            vec.step(a)
        wall = time.perf_counter() - t0
        call, call_cpu = vec.batch_wall_s - call0, vec.batch_cpu_s - cpu0
        rates.append(steps / wall)
        cores.append((time.process_time() - c0) / wall)
        call_share.append(call / wall)
        # the Python outside the batched call, per vector step: wall time and the stepping thread's CPU
        python_ms.append((wall - call) / VECTOR_STEPS * 1e3)
        python_cpu_ms.append((time.thread_time() - th0 - call_cpu) / VECTOR_STEPS * 1e3)
        one, two, _, _ = probe()
        host_one.append(one)
        host.append(two / one)
    vec.close()

    # a batch of one next to Simulator.step: the same rk4_steps, without threads
    env = vec.envs[0]
    sim = env.simulator
    one = BatchPhysics(env.plant, 1, sim.dt, sim.substeps, contacts=[env.contacts])
    q0, v0 = env.physics.q.copy(), env.physics.v.copy()
    tau = np.zeros((1, env.plant.nv))
    one.step(q0[None, :].copy(), v0[None, :].copy(), tau)  # warm-up
    one_ratio = []
    for _ in range(repeats):
        q, v = q0[None, :].copy(), v0[None, :].copy()
        t0 = time.perf_counter()
        one.step(q, v, tau)
        t1 = time.perf_counter()
        q1, v1 = q0.copy(), v0.copy()
        sim.step(q1, v1, tau[0])
        one_ratio.append((t1 - t0) / (time.perf_counter() - t1))
    rate, core = statistics.median(rates), statistics.median(cores)
    speedup = rate / single_rate
    return dict(
        envs=BATCH_ENVS,
        steps=steps,
        rate_steps_per_s=rate,
        cores=core,
        rate_per_cpu_s=rate / max(core, 1e-9),
        batch_call_share=statistics.median(call_share),
        single_rate_steps_per_s=single_rate,
        speedup=speedup,
        host_two_thread_speedup=statistics.median(host),
        share_of_host=statistics.median(r / (h * o) for r, h, o in zip(rates, host, host_one)),
        batch_of_one_ratio=statistics.median(one_ratio),
        python_ms_per_step=statistics.median(python_ms),
        python_cpu_ms_per_step=statistics.median(python_cpu_ms),
        samples=dict(
            rate=rates,
            cores=cores,
            batch_of_one_ratio=one_ratio,
            python_ms=python_ms,
            python_cpu_ms=python_cpu_ms,
            host_one_rate=host_one,
            host=host,
        ),
        targets=[
            dict(
                name=f"vector env of {BATCH_ENVS} (whole step): >= {BATCH_SPEEDUP_TARGET:g} x the single rate",
                value=speedup,
                limit=BATCH_SPEEDUP_TARGET,
                unit="x",
                passed=bool(speedup >= BATCH_SPEEDUP_TARGET),
            ),
            dict(
                name=f"vector env of {BATCH_ENVS} (whole step): >= {BATCH_RATE_TARGET:,.0f} physics steps/s",
                value=rate,
                limit=BATCH_RATE_TARGET,
                unit="steps/s",
                passed=bool(rate >= BATCH_RATE_TARGET),
            ),
        ],
    )


def format_envs(envs: list | None, vector: dict | None) -> list[str]:
    """Report lines of :func:`time_env_steps` and :func:`time_vector_env`."""
    lines = []
    if envs:
        lines += [
            "",
            f"environments ({DEFAULT_MODEL}, zero action, 10 Hz; env.step next to Simulator.step of its "
            f"{envs[0]['substeps']} substeps, medians):",
        ]
        lines += [
            f"  {e['task']:14s} env.step {_us(e['env_step_s'])}   physics {_us(e['physics_s'])}   "
            f"{e['ratio']:.2f} x (target <= {ENV_OVERHEAD_TARGET:.2f}; in CPU time of the thread: "
            f"{e.get('cpu_ratio', float('nan')):.2f} x)"
            for e in envs
        ]
    if vector:
        lines += [
            f"vector env of {vector['envs']} Push (gymnasium.make_vec, whole step):",
            f"  {vector['rate_steps_per_s']:12,.0f} physics steps/s on {vector['cores']:.2f} cores "
            f"({vector['rate_per_cpu_s']:,.0f} per CPU-second); {vector['speedup']:.2f} x the single rate "
            f"({vector['single_rate_steps_per_s']:,.0f}); the batched call {vector['batch_call_share']:.0%} of it",
            f"  the Python outside the batched call: {vector['python_ms_per_step']:.1f} ms a vector step "
            f"({vector['python_cpu_ms_per_step']:.1f} ms of the stepping thread's CPU)",
            f"  a batch of one: {vector['batch_of_one_ratio']:.2f} x Simulator.step",
            f"  reference: two threads of rk4_steps right after each repeat, {vector['host_two_thread_speedup']:.2f} x "
            f"one thread (this machine's two-core scaling of the kernel); the vector env's rate: "
            f"{vector['share_of_host']:.0%} of the two threads'",
        ]
    return lines


def scenario_realtime_factor(
    model_name: str = DEFAULT_MODEL, repeats: int = 1, duration: float = SCENARIO_DURATION
) -> dict:
    """Real-time factor of an episode (:class:`uvms.Episode`, the loop of ``uvms run``; dt = 1 ms,
    10 Hz control) with :class:`uvms.ZeroController` from the bench state: plant + the loop's
    sensing and logging.
    Returns ``dict(label, duration_s, wall_s, rtf, samples_wall_s)``, median over ``repeats``.
    """
    import uvms

    model = uvms.load_model(model_name)
    sim = uvms.Simulator(model, dt=DT)
    q0, _, _ = bench_state(model)
    episode = uvms.Episode(sim, uvms.StartAt(q0), uvms.ZeroController(model.nv))
    episode.run(1.0)  # warm-up
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        episode.run(duration)
        walls.append(time.perf_counter() - t0)
    wall = statistics.median(walls)
    return dict(
        label="plant + zero controller", duration_s=duration, wall_s=wall, rtf=duration / wall, samples_wall_s=walls
    )


def full_scenario_times(repeats: int = 1, duration: float = SCENARIO_DURATION) -> list[dict]:
    """Wall time of the closed loop of a reach-and-push scenario (the episode of ``uvms run``,
    :func:`uvms.scenario.run_episode`, with the strategy's controller: physics, ticks,
    sensing, log, the task's columns, metrics and verdict) per strategy, and within the same run
    the time its physics alone took (every ``Simulator.step``, timed around each call): on a
    shared machine whose load changes by the minute, the plant alone's rate measured in the same
    instants as the loop's. ``ratio`` = physics time / loop time (the closed loop's rate over the
    plant alone's), median over ``repeats``.

    The paper's stiff case, goal (2, 0, -2) m, Ke = 1e5 N/m, the default model, after a warm-up run
    that loads (or compiles) every kernel. Target: ratio >= 0.9."""
    from uvms.scenario import parse_config, run_episode, run_scenario, setup, strategy_controller

    out = []
    for strategy in ("coupled", "decoupled"):
        cfg = dict(strategy=strategy, goal=(2.0, 0.0, -2.0), stiffness=1e5, duration=duration)
        run_scenario({**cfg, "duration": 1.0})  # warm-up
        walls, plants = [], []
        for _ in range(repeats):
            s = setup(parse_config(cfg))  # the loop alone is timed, not the set-up
            ctrl = strategy_controller(s.config, s.estimate, s.plant)
            physics = _time_steps(s.physics.simulator)
            t0 = time.perf_counter()
            run_episode(s, ctrl)
            walls.append(time.perf_counter() - t0)
            plants.append(physics[0])
        wall = statistics.median(walls)
        out.append(
            dict(
                label=f"closed loop, {strategy}",
                duration_s=duration,
                wall_s=wall,
                rtf=duration / wall,
                samples_wall_s=walls,
                plant_wall_s=plants,
                ratio=statistics.median(p / w for p, w in zip(plants, walls)),
            )
        )
    return out


def _time_steps(sim) -> list[float]:
    """Make ``sim.step`` add its wall time to the returned one-element list."""
    step, acc = sim.step, [0.0]

    def timed(*args, **kw):
        t0 = time.perf_counter()
        try:
            return step(*args, **kw)
        finally:
            acc[0] += time.perf_counter() - t0

    sim.step = timed
    return acc


RUN_ARGS = ("run", "--strategy", "coupled", "--goal", "2", "0", "-2", "--stiffness", "1e5", "--force", "50")


def run_command_times(repeats: int = 3, mjm=None, model=None) -> dict:
    """Wall time of the whole ``uvms run`` process for the 150 s coupled scenario (a new Python
    each time, as a user runs it: start-up, imports, cached kernels, simulation, the default
    outputs written), median over ``repeats`` after one run that fills the caches. Next to it,
    the same process doing nothing but ``uvms --version`` (the interpreter's floor), and the same
    command for 0.1 s (``short_wall_s``: its start-up and outputs, next to no simulation). With the
    MuJoCo model ``mjm`` (of ``model``), each run is paired with MuJoCo simulating the same 150 s
    right after it (:func:`mujoco_scenario_time`); ``ratio`` is the median of the pairs' ratios."""
    import subprocess
    import sys
    import tempfile

    def once(args, ok=(0,)):
        t0 = time.perf_counter()
        p = subprocess.run(
            [sys.executable, "-m", "uvms", *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
        )
        if p.returncode not in ok:
            raise RuntimeError(f"run-command bench: uvms {' '.join(args)} failed: {p.stderr.strip()}")
        return time.perf_counter() - t0

    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run")
        once([*RUN_ARGS, "--out", out])  # caches: kernels, feasibility, capacity posture, the model
        walls, mj, short = [], [], []
        for _ in range(repeats):
            walls.append(once([*RUN_ARGS, "--out", out]))  # same configuration: replaced
            if mjm is not None:
                mj.append(mujoco_scenario_time(mjm, model)["wall_s"])
            # the same command for 0.1 s: its start-up and outputs with next to no simulation
            # (exit status 1: the run ends before the contact, failing its criteria)
            short.append(once([*RUN_ARGS, "--duration", "0.1", "--out", os.path.join(tmp, "short")], ok=(0, 1)))
    floor = statistics.median(once(["--version"]) for _ in range(repeats))
    return dict(
        label="uvms run, coupled, 150 s (whole process)",
        wall_s=statistics.median(walls),
        samples_wall_s=walls,
        short_wall_s=statistics.median(short),
        samples_short_wall_s=short,
        version_wall_s=floor,
        mujoco_wall_s=mj,
        ratio=statistics.median(w / m for w, m in zip(walls, mj)) if mj else None,
    )


def mujoco_scenario_time(mjm, model, repeats: int = 1, duration: float = SCENARIO_DURATION) -> dict:
    """Wall time of MuJoCo simulating ``duration`` s of the same tree from the bench state, RK4 at
    1 ms, in one ``mj_step(nstep=N)`` (a loop in C), median over ``repeats``."""
    mujoco = _require_mujoco()
    d = mujoco.MjData(mjm)
    q0, v0, tau = bench_state(model)
    n = int(round(duration / mjm.opt.timestep))
    walls = []
    for _ in range(repeats):
        _mj_set_state(mujoco, mjm, d, q0, v0, tau)
        t0 = time.perf_counter()
        mujoco.mj_step(mjm, d, nstep=n)
        walls.append(time.perf_counter() - t0)
    return dict(
        label=f"MuJoCo, {duration:g} s, RK4 at {mjm.opt.timestep * 1e3:g} ms",
        wall_s=statistics.median(walls),
        samples_wall_s=walls,
    )


def first_compile_times() -> dict:
    """The first commands after an install, each a new process on empty caches of their own
    (temporary folders: numba's, ``NUMBA_CACHE_DIR``, and uvms' per-user one, ``UVMS_CACHE_DIR``,
    with the postures, feasibility figures and drawings a run caches): ``uvms run`` of the paper's
    coupled case for 1 s (wall time: start-up, the compilation of the dynamics and the coupled
    strategy's kernels, the run), then the decoupled one on the caches the first left (its own
    strategy's kernels compile: its wall time), then the coupled one again, which should compile
    nothing (whether it said it compiled)."""
    import subprocess
    import sys
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": os.path.join(tmp, "numba"), "UVMS_CACHE_DIR": os.path.join(tmp, "uvms")}

        def once(strategy, n):
            args = [
                sys.executable,
                "-m",
                "uvms",
                *RUN_ARGS,
                "--duration",
                "1",
                "--out",
                os.path.join(tmp, f"{strategy}{n}"),
            ]
            args[args.index("coupled")] = strategy
            cpu0 = _children_cpu()
            t0 = time.perf_counter()
            p = subprocess.run(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            wall = time.perf_counter() - t0
            if p.returncode not in (0, 1):  # 1: a run that ran and failed its criteria, as 1 s of this case does
                raise RuntimeError(f"first-command bench: uvms run --strategy {strategy} failed: {p.stderr.strip()}")
            return (
                wall,
                _children_cpu() - cpu0,
                "uvms: compiling" in p.stderr,
            )  # the compile notice (uvms.cli.common.NOTICE)

        first, cpu, _ = once("coupled", 1)
        second, second_cpu, _ = once("decoupled", 1)
        third, _, compiled_again = once("coupled", 2)
    return dict(
        label="first command after an install (uvms run, empty numba and uvms caches)",
        wall_s=first,
        cpu_s=cpu,
        second_wall_s=second,
        second_cpu_s=second_cpu,
        third_wall_s=third,
        second_compiled=compiled_again,
    )


def _children_cpu() -> float:
    """CPU seconds of this process's finished children (and theirs), user + system."""
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_bench(model_name: str = DEFAULT_MODEL, repeats: int = 5, log=None) -> dict:
    """Every figure of ``uvms bench`` as a dict (seconds, ratios, PASS/MISS flags)."""
    import uvms

    mujoco = _require_mujoco()
    say = log or (lambda msg: None)
    model = uvms.load_model(model_name)
    say(f"building the MuJoCo model of {model.name!r} from model.to_urdf() ...")
    mjm = mujoco_model(model)
    check = check_mujoco_model(model, mjm)
    if not check["ok"]:
        from uvms.errors import ModelError

        raise ModelError(
            f"MuJoCo model of {model.name!r} does not match: nq {check['nq']} (expected {check['expected_nq']}), "
            f"nv {check['nv']} (expected {check['expected_nv']}), total mass {check['total_mass_kg']:.6g} kg "
            f"(expected {check['expected_total_mass_kg']:.6g} kg), per-body masses match: {check['per_body_masses_match']}"
        )
    say(f"timing uvms ({repeats} repeats; warming up numba first) ...")
    ours = time_uvms(model, repeats)
    say("timing MuJoCo ...")
    import os
    import tempfile

    here = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:  # MuJoCo writes MUJOCO_LOG.TXT into the cwd
        os.chdir(tmp)
        try:
            theirs = time_mujoco(model, mjm, repeats)
        finally:
            os.chdir(here)
    say(f"timing a {SCENARIO_DURATION:g} s scenario ...")
    scen = scenario_realtime_factor(model_name, repeats)
    say(f"timing full {SCENARIO_DURATION:g} s scenarios with the controllers ...")
    full = full_scenario_times(max(1, min(repeats, 3)))
    say("timing the whole `uvms run` command ...")
    cmd = run_command_times(max(1, min(repeats, 3)), mjm, model)  # each paired with MuJoCo's 150 s
    say("timing the first command after an install (compiling every kernel into an empty cache) ...")
    first = first_compile_times()
    say(f"timing batched stepping ({BATCH_ENVS} environments) and the Python API ...")
    batch_api = time_batch_and_api(model, mjm, repeats)
    say("timing the environments and the vector environment ...")
    envs = time_env_steps(model_name, repeats)
    vector = time_vector_env(model_name, repeats, batch_api["single_rate_steps_per_s"])

    step_ratio = ours["rk4_step_s"] / theirs["mj_step_rk4_s"]
    plant_rtf = DT / ours["rk4_step_s"]
    return dict(
        model=model.name,
        bodies=model.nb,
        nq=model.nq,
        nv=model.nv,
        repeats=repeats,
        dt_s=DT,
        batch=dict(forward_dynamics_kernel=N_FD_KERNEL, forward_dynamics_python=N_FD_PYTHON, rk4_steps=N_STEPS),
        versions=dict(
            uvms=uvms.__version__,
            mujoco=mujoco.__version__,
            numba=_version("numba"),
            numpy=np.__version__,
            python=platform.python_version(),
        ),
        machine=dict(
            platform=platform.platform(), processor=platform.processor() or platform.machine(), cpus=os.cpu_count()
        ),
        mujoco_model=check,
        uvms=ours,
        mujoco=theirs,
        batch_api=batch_api,
        envs=envs,
        vector_env=vector,
        load_average=list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        ratios=dict(
            forward_dynamics_compiled=ours["forward_dynamics_kernel_s"] / theirs["mj_forward_compiled_s"],
            forward_dynamics_python=ours["forward_dynamics_python_s"] / theirs["mj_forward_python_s"],
            rk4_step=step_ratio,
        ),
        realtime=dict(
            plant_rtf=plant_rtf,
            mujoco_rtf=DT / theirs["mj_step_rk4_s"],
            scenario=scen,
            full_scenarios=full,
            run_command=cmd,
            first_command=first,
        ),
        targets=[
            dict(
                name=f"RK4 step <= {STEP_RATIO_TARGET:g} x MuJoCo's RK4 step",
                value=step_ratio,
                limit=STEP_RATIO_TARGET,
                unit="x",
                passed=bool(step_ratio <= STEP_RATIO_TARGET),
            ),
            dict(
                name=f">= {RTF_TARGET:g}x real time at dt = 1 ms (plant alone)",
                value=plant_rtf,
                limit=RTF_TARGET,
                unit="x real time",
                passed=bool(plant_rtf >= RTF_TARGET),
            ),
            dict(
                name=f">= {RTF_TARGET:g}x real time, {scen['duration_s']:g} s scenario ({scen['label']})",
                value=scen["rtf"],
                limit=RTF_TARGET,
                unit="x real time",
                passed=bool(scen["rtf"] >= RTF_TARGET),
            ),
            *[
                dict(
                    name=f"{f['label']} >= {CLOSED_LOOP_RATIO_TARGET:g} x the plant alone's rate",
                    value=f["ratio"],
                    limit=CLOSED_LOOP_RATIO_TARGET,
                    unit="x",
                    passed=bool(f["ratio"] >= CLOSED_LOOP_RATIO_TARGET),
                )
                for f in full
            ],
            dict(
                name=f"whole `uvms run`, 150 s <= {RUN_VS_MUJOCO_TARGET:g} x MuJoCo simulating it",
                value=cmd["ratio"],
                limit=RUN_VS_MUJOCO_TARGET,
                unit="x",
                passed=bool(cmd["ratio"] <= RUN_VS_MUJOCO_TARGET),
            ),
            dict(
                name=f"first command, its kernels compiled <= {FIRST_COMPILE_TARGET_S:g} s wall",
                value=first["wall_s"],
                limit=FIRST_COMPILE_TARGET_S,
                unit="s",
                passed=bool(first["wall_s"] <= FIRST_COMPILE_TARGET_S and not first["second_compiled"]),
            ),
            *batch_api["targets"],
            *[e["target"] for e in envs],
            *vector["targets"],
        ],
    )


def _version(pkg: str) -> str:
    try:
        from importlib.metadata import version

        return version(pkg)
    except Exception:  # noqa: BLE001
        return "?"


# ---------------------------------------------------------------------- report
def _us(s: float) -> str:
    return f"{s * 1e6:8.2f} us"


def format_report(res: dict) -> str:
    c, u, m, r, rt = res["mujoco_model"], res["uvms"], res["mujoco"], res["ratios"], res["realtime"]
    v = res["versions"]
    lines = [
        f"uvms bench: model {res['model']!r} ({res['bodies']} bodies, nq={res['nq']}, nv={res['nv']}), "
        f"medians of {res['repeats']} repeats",
        f"  uvms {v['uvms']}, numba {v['numba']}, MuJoCo {v['mujoco']}, numpy {v['numpy']}, Python {v['python']}; "
        f"{res['machine']['processor']}, {res['machine']['cpus']} CPUs",
        "",
        f"MuJoCo model (MjSpec from model.to_urdf() + free joint + fluid geoms): nq={c['nq']} "
        f"(expected {c['expected_nq']}), nv={c['nv']} (expected {c['expected_nv']}), "
        f"total mass {c['total_mass_kg']:.3f} kg (uvms {c['expected_total_mass_kg']:.3f} kg), "
        f"per-body masses {'match' if c['per_body_masses_match'] else 'DIFFER'}: {'OK' if c['ok'] else 'MISMATCH'}",
        f"  {c['integrator']}, timestep {c['timestep_s'] * 1e3:g} ms, ellipsoid fluid model on "
        f"{c['fluid_ellipsoid_geoms']} geoms, density {c['density']:g}, viscosity {c['viscosity']:g}",
        "",
        f"{'':40s}{'uvms':>12s}{'MuJoCo':>12s}   ratio uvms/MuJoCo",
        f"{'forward dynamics, compiled loop':40s}{_us(u['forward_dynamics_kernel_s']):>12s}"
        f"{_us(m['mj_forward_compiled_s']):>12s}   {r['forward_dynamics_compiled']:.2f}",
        f"{'forward dynamics, Python call':40s}{_us(u['forward_dynamics_python_s']):>12s}"
        f"{_us(m['mj_forward_python_s']):>12s}   {r['forward_dynamics_python']:.2f}",
        f"{'RK4 step, dt = 1 ms':40s}{_us(u['rk4_step_s']):>12s}{_us(m['mj_step_rk4_s']):>12s}   {r['rk4_step']:.2f}",
        "  (uvms: kernels.forward_dynamics in a numba loop, uvms.forward_dynamics, kernels.rk4_steps per step;",
        f"   MuJoCo: mj_forward from a {m['mj_forward_compiled_how']}, mj_forward from Python, "
        "mj_step(nstep=N) with the RK4 integrator)",
        *(
            [
                f"  MuJoCo's simulation of this state went UNSTABLE at t = {m['mj_unstable_at_s']:.3f} s (it reset "
                "itself: its fluid model keeps added mass out of the inertia and applies the fluid forces explicitly); "
                "its times are of a diverging run"
            ]
            if m.get("mj_unstable_at_s") is not None
            else []
        ),
        "",
        "real-time factor at dt = 1 ms (simulated s per wall s):",
        f"  {'plant alone (physics only)':38s}{rt['plant_rtf']:10.0f}x   (MuJoCo RK4: {rt['mujoco_rtf']:.0f}x)",
        f"  {rt['scenario']['label'] + ', ' + format(rt['scenario']['duration_s'], 'g') + ' s':38s}"
        f"{rt['scenario']['rtf']:10.0f}x   (wall {rt['scenario']['wall_s']:.2f} s)",
        *[
            f"  {f['label'] + ', ' + format(f['duration_s'], 'g') + ' s':38s}{f['rtf']:10.0f}x   (wall {f['wall_s']:.2f} s; "
            f"{f['ratio']:.0%} of the plant alone's rate: its physics' share of the same run)"
            for f in rt.get("full_scenarios", [])
        ],
        *(
            [
                f"  {rt['run_command']['label']}: {rt['run_command']['wall_s']:.2f} s wall "
                f"(`uvms --version` in the same run: {rt['run_command']['version_wall_s']:.2f} s)",
                f"  the same command for 0.1 s (its start-up and outputs): {rt['run_command']['short_wall_s']:.2f} s wall",
            ]
            if rt.get("run_command")
            else []
        ),
        *(
            [
                f"  MuJoCo simulating the same tree 150 s, RK4 at 1 ms, after each run: "
                f"{statistics.median(rt['run_command']['mujoco_wall_s']):.2f} s wall; the run / MuJoCo: "
                f"{rt['run_command']['ratio']:.2f} (median of the pairs)"
            ]
            if rt.get("run_command", {}).get("mujoco_wall_s")
            else []
        ),
        *(
            [
                f"  {rt['first_command']['label']}: {rt['first_command']['wall_s']:.1f} s wall "
                f"({rt['first_command']['cpu_s']:.0f} s of CPU in its processes); then the first decoupled run "
                f"(its strategy's kernels): {rt['first_command']['second_wall_s']:.1f} s "
                f"({rt['first_command'].get('second_cpu_s', float('nan')):.0f} s of CPU); then a coupled run: "
                f"{rt['first_command'].get('third_wall_s', float('nan')):.1f} s, "
                f"{'COMPILED AGAIN' if rt['first_command']['second_compiled'] else 'compiled nothing'}",
                f"    (for scale, this run's RK4 step: {_us(u['rk4_step_s']).strip()}: compiling takes longer in proportion "
                f"on a slower or busier machine)",
            ]
            if rt.get("first_command")
            else []
        ),
        *format_batch_and_api(res.get("batch_api")),
        *format_envs(res.get("envs"), res.get("vector_env")),
        *(
            [f"load average at the end (1, 5, 15 min): {', '.join(f'{x:.2f}' for x in res['load_average'])}"]
            if res.get("load_average")
            else []
        ),
        "",
        "targets:",
    ]
    for t in res["targets"]:
        val = (
            f"{t['value']:.2f} x"
            if t["unit"] == "x"
            else f"{t['value']:.2f} s"
            if t["unit"] == "s"
            else f"{t['value']:,.0f}"
            if t["unit"] == "steps/s"
            else f"{t['value']:.0f}x"
        )
        lines.append(f"  {t['name']:70s}{val:>10s}   {'PASS' if t['passed'] else 'MISS'}")
    return "\n".join(lines)
