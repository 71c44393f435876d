"""Train a linear station-keeping policy with CMA-ES (the ``cma`` package; no torch).

The task: uvms/StationKeep-v0 -- hold the vehicle's pose while the arm follows a pool recording
(bluerov2-alpha5 and traj005-1 of /work/shared/data/hinsdale-2023 when present, else the generic
joint sweep). The policy: the vehicle's normalised wrench, linear in 12 features (the body-frame position and
attitude errors over 0.1 m / 0.3 rad and the body velocities over 0.1 m/s / 1 rad/s), one gain
per axis on its own error and one on its own velocity: ``a_i = clip(k_i e_i - c_i v_i)`` with
``k = x[:6]^2`` and ``c = x[6:]^2`` (12 parameters x, searched from x = 0, the zero action; the
squares keep the signs physical, pushing toward the pose and against the motion: with free signs
half of the candidates near zero destabilise the light vehicle's roll, and CMA-ES learnt little in
the same budget; a full 6 x 12 matrix, 78 parameters with biases, was tried: almost every
candidate near zero tilts the light vehicle past the 30 deg failure within a second, and CMA-ES
finds nothing in a few minutes). The joints are left to the task's servo. Each candidate is
scored by the return of one episode from the same seeded start. Baselines: zero action and a
hand-tuned PD (diagonal gains on the same features).

    pip install 'uvms[gym]'
    python examples/train_cma.py --out out/train-cma          # 250 episodes, ~4-7 min on 2 cores
    python examples/train_cma.py --generations 3 --popsize 6  # a smoke run

Writes ``learning_curve.png`` (return against environment steps) and ``result.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

RECORDING = Path("/work/shared/data/hinsdale-2023/traj005-1")
# one unit of feature: 0.1 m, 0.3 rad, 0.1 m/s, 1 rad/s (chosen so that the hand-tuned PD's gains
# are all 0.3: CMA-ES's one step size then suits every parameter)
SCALE = np.array([0.1] * 3 + [0.3] * 3 + [0.1] * 3 + [1.0] * 3)


def features(obs, layout) -> np.ndarray:
    v = obs[layout["v"]][:6]
    return np.concatenate([obs[layout["position_error_B"]], obs[layout["attitude_error_B"]], v]) / SCALE


N_PARAMS = 12


def episode_return(env, params, seed: int) -> tuple[float, int]:
    """The return of one episode of the linear policy ``params`` (x: k = x[:6]^2, c = x[6:]^2)."""
    k, c = params[:6] ** 2, params[6:] ** 2
    obs, _ = env.reset(seed=seed)
    act = np.zeros(env.action_space.shape)
    total, steps = 0.0, 0
    while True:
        f = features(obs, env.observation_layout)
        act[:6] = np.clip(k * f[:6] - c * f[6:], -1.0, 1.0)
        obs, r, terminated, truncated, _ = env.step(act)
        total += r
        steps += 1
        if terminated or truncated:
            return total, steps


def pd_params(kp: float = 0.3, kd: float = 0.3, ka: float = 0.3, kw: float = 0.3) -> np.ndarray:
    """Hand-tuned PD on the same features: each vehicle axis pushes against its own error and
    velocity, translation with (kp, kd), rotation with (ka, kw). Tuned by hand on a grid of 81
    (each of kp, kd in {0.03, 0.1, 0.3}; ka in {0.03, 0.1, 0.3}, kw in {0.03, 0.1, 0.3} in these
    features' units), seed 1, bluerov2-alpha5 on traj005-1: the best return. Stiffer gains go unstable at 10 Hz (the light
    vehicle's attitude at ka = 1 has omega T ~ 3)."""
    return np.sqrt(np.array([kp] * 3 + [ka] * 3 + [kd] * 3 + [kw] * 3))


POLICY_FILE = Path(__file__).with_name("train_cma_policy.json")


def benchmark_policy(env):
    """The trained policy (``train_cma_policy.json``, written from this script's result.json) as a
    ``uvms benchmark`` entry: ``benchmark_policy(env)(obs) -> action`` on a StationKeep environment."""
    params = np.asarray(json.loads(POLICY_FILE.read_text())["params"], dtype=float)
    k, c = params[:6] ** 2, params[6:] ** 2
    u = getattr(env, "unwrapped", env)
    act = np.zeros(u.action_space.shape)

    def policy(obs):
        f = features(obs, u.observation_layout)
        act[:6] = np.clip(k * f[:6] - c * f[6:], -1.0, 1.0)
        return act.copy()

    return policy


benchmark_policy.benchmark_tasks = ("station-keep",)


def make(model: str, recording, duration: float):
    import uvms.envs  # noqa: F401  (registers the ids)
    from uvms.envs import make_env

    return make_env("StationKeep", model=model, recording=recording, duration=duration)


def train(
    model="bluerov2-alpha5", recording=None, duration=10.0, generations=25, popsize=10, sigma0=0.3, seed=1, log=print
) -> dict:
    from uvms.extras import require

    with require("gym", "examples/train_cma.py"):
        import cma

    env = make(model, recording, duration)
    zero, _ = episode_return(env, np.zeros(N_PARAMS), seed)
    pd, _ = episode_return(env, pd_params(), seed)
    es = cma.CMAEvolutionStrategy(np.zeros(N_PARAMS), sigma0, {"popsize": popsize, "seed": seed, "verbose": -9})
    curve, steps_done = [], 0
    best = (zero, np.zeros(N_PARAMS))
    for g in range(generations):
        xs = es.ask()
        scores = []
        for x in xs:
            ret, n = episode_return(env, np.asarray(x), seed)
            scores.append(ret)
            steps_done += n
            if ret > best[0]:
                best = (ret, np.asarray(x).copy())
        es.tell(xs, [-s for s in scores])  # cma minimises
        curve.append(
            {
                "generation": g + 1,
                "steps": steps_done,
                "best": max(scores),
                "mean": float(np.mean(scores)),
                "best_so_far": best[0],
            }
        )
        log(
            f"generation {g + 1:3d}: steps {steps_done:6d}, best {max(scores):9.2f}, mean {np.mean(scores):9.2f} "
            f"(zero {zero:.2f}, PD {pd:.2f})"
        )
    return {
        "model": model,
        "recording": None if recording is None else str(recording),
        "duration_s": duration,
        "seed": seed,
        "popsize": popsize,
        "generations": generations,
        "zero_return": zero,
        "pd_return": pd,
        "learned_return": best[0],
        "params": best[1].tolist(),
        "curve": curve,
    }


def plot(res: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = [c["steps"] for c in res["curve"]]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(steps, [c["best_so_far"] for c in res["curve"]], "o-", label="CMA-ES: best so far")
    ax.plot(steps, [c["mean"] for c in res["curve"]], ".-", alpha=0.6, label="CMA-ES: population mean")
    ax.axhline(res["pd_return"], color="tab:green", ls="--", label="hand-tuned PD")
    ax.axhline(res["zero_return"], color="tab:red", ls=":", label="zero action")
    ax.set_xlabel("environment steps (0.1 s each)")
    ax.set_ylabel("episode return")
    ax.set_title(f"StationKeep on {res['model']}, {res['duration_s']:g} s episodes, seed {res['seed']}")
    lo = min(res["zero_return"], min(c["mean"] for c in res["curve"]))
    ax.set_ylim(lo - 0.05 * abs(lo), max(res["learned_return"], res["pd_return"]) + 0.05 * abs(lo))
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", default="bluerov2-alpha5")
    p.add_argument(
        "--recording",
        default=None,
        help="a pool recording's prefix (default: traj005-1 for bluerov2-alpha5 when present, else the generic sweep)",
    )
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--generations", type=int, default=25)
    p.add_argument("--popsize", type=int, default=10)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="out/train-cma")
    a = p.parse_args(argv)
    rec = a.recording
    if rec is None and a.model == "bluerov2-alpha5" and Path(f"{RECORDING}_joint_states.csv").exists():
        rec = RECORDING
    res = train(a.model, rec, a.duration, a.generations, a.popsize, seed=a.seed)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "result.json").write_text(json.dumps(res, indent=1))
    plot(res, out / "learning_curve.png")
    print(
        f"learned {res['learned_return']:.2f}, PD {res['pd_return']:.2f}, zero action {res['zero_return']:.2f}; "
        f"{out / 'learning_curve.png'}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
