"""Train a vibration damper for the fast servo's move, end to end, in about a minute on two cores.

The environment is ``flexarm/Settle-v0`` (the ``fast`` scenario: the servo moves the arm r 1 -> 2 m, θ and φ
0 -> 0.5 rad; the agent adds a residual to the servo's efforts).  The policy is linear in the four strain-gauge
channels (the root strains and their rates, in plane V and W):

    a = clip(K s, -1, 1),    K: 3 x 4,    residual efforts = a · 0.25 · u_max

and it is found by the cross-entropy method (Rubinstein; here in plain NumPy): each generation evaluates a
population of gain matrices, one per arm of the vectorised environment (``gymnasium.make_vec``: every arm steps
in one compiled call), keeps the best fifth and refits a Gaussian to them.  At the end the servo alone (K = 0) and
the servo with the trained damper are run once more, recorded (``reset(options={"record": True})``) and judged by
``flexarm compare``'s figures of merit (:func:`flexarm.analysis.metrics.run_metrics`): the residual tip vibration
after the move, RMS and peak, and the tip's late error.

    PYTHONPATH=src python3 examples/train_settle_cem.py [--generations 12] [--population 32] [--seed 0]
    PYTHONPATH=src python3 examples/train_settle_cem.py --record   # and write docs/stepping.md's recorded run

Needs the ``gym`` extra (``pip install 'flexarm[gym]'``).  Prints the table and exits 0 when the damper beats the
servo on the residual vibration (RMS), 1 otherwise.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np


def features(obs: np.ndarray, index) -> np.ndarray:
    """The policy's inputs: the normalised strain channels of each arm's observation, shape (arms, 4)."""
    return obs[:, index]


def evaluate(envs, gains: np.ndarray, index, seed: int) -> np.ndarray:
    """The return of one episode per arm, arm i with gain matrix gains[i] (3 x 4)."""
    obs, _ = envs.reset(seed=seed)
    total = np.zeros(envs.num_envs)
    alive = np.ones(envs.num_envs, dtype=bool)
    while alive.any():
        actions = np.clip(np.einsum("nij,nj->ni", gains, features(obs, index)), -1.0, 1.0).astype(np.float32)
        obs, reward, terminated, truncated, _ = envs.step(actions)
        total += np.where(alive, reward, 0.0)
        alive &= ~(terminated | truncated)
    return total


def rollout(K: np.ndarray, index, horizon: float):
    """The servo with the damper K, recorded: (run metrics, episode return)."""
    from flexarm.analysis.metrics import run_metrics
    from flexarm.envs.arm_env import SettleEnv

    env = SettleEnv(horizon=horizon)
    obs, _ = env.reset(seed=0, options={"record": True})
    total, done = 0.0, False
    while not done:
        a = np.clip(K @ obs[index], -1.0, 1.0).astype(np.float32)
        obs, reward, terminated, truncated, _ = env.step(a)
        total += reward
        done = terminated or truncated
    return run_metrics(env.arm.result(goal=env.goal), env.arm.config), total


#: The example's budget (docs/stepping.md records a run of it).
DEFAULTS = {"generations": 12, "population": 32, "horizon": 2.0, "seed": 0}
#: docs/stepping.md's block of the recorded run (``--record``; tests/test_stepping_records.py re-renders it).
DOC = Path(__file__).resolve().parents[1] / "docs" / "stepping.md"
BLOCK = "train-settle-cem"
#: The metrics of the table: run_metrics key, what docs/stepping.md calls it, unit.  Every metric the script
#: prints, the ones the damper does not improve included (the trained policy is judged, not advertised).
TABLE = (("residual_rms_tip", "residual tip vibration after the move, RMS", "m"),
         ("residual_peak_tip", "residual tip vibration after the move, peak", "m"),
         ("tip_late_rms", "tip's distance from the goal over the episode's last 20 %, RMS", "m"),
         ("move_end_time", "move end", "s"), ("peak_T_c_theta", "peak T_c_theta", "N·m"),
         ("peak_T_c_phi", "peak T_c_phi", "N·m"))


def render_record(data: dict) -> str:
    """The text of docs/stepping.md's recorded run from its measurements ``data`` (what ``--record`` writes)."""
    better = data["damped"]["residual_rms_tip"] < data["servo"]["residual_rms_tip"]
    lines = [f"Recorded {data['date']} ({data['machine']}, load average {data['load']:.2f}, shared; seed "
             f"{data['seed']}, {data['generations']} generations x {data['population']} episodes of "
             f"{data['horizon']:g} s: the script's own output, written by `--record`): {data['cpu']:.1f} s CPU "
             f"({data['wall']:.1f} s wall) for {data['generations'] * data['population']} episodes "
             f"({data['arm_steps']:,} arm steps); the episode return rose from {data['servo_return']:.3f} (the servo "
             f"alone, K = 0) to {data['damped_return']:.3f}, and the damper "
             + ("beats" if better else "does NOT beat") + " the servo on the residual vibration:", "",
             "| metric (`flexarm compare`) | servo | servo + damper |", "|---|---|---|"]
    for key, name, unit in TABLE:
        lines.append(f"| {name} ({unit}) | {data['servo'][key]:.3g} | {data['damped'][key]:.3g} |")
    return "\n".join(lines) + "\n"


def recorded_block(text: str) -> tuple[str, dict]:
    """(the text, the measurements) of the recorded block in ``text`` (docs/stepping.md)."""
    begin = f"<!-- begin recorded {BLOCK} "
    body = text.split(begin, 1)[1].split("-->\n", 1)[1].split(f"<!-- end recorded {BLOCK} -->", 1)[0]
    data_line, rendered = body.split("\n", 1)
    return rendered, json.loads(data_line.removeprefix("<!-- data ").removesuffix(" -->"))


def write_record(data: dict) -> None:
    """Replace docs/stepping.md's recorded block by ``data`` and its text (atomically)."""
    from flexarm.fileio import atomic_write_text

    text = DOC.read_text(encoding="utf-8")
    head, rest = text.split(f"<!-- begin recorded {BLOCK} ", 1)
    rest = rest.split(f"<!-- end recorded {BLOCK} -->", 1)[1]
    block = (f"<!-- begin recorded {BLOCK} (PYTHONPATH=src python3 examples/train_settle_cem.py --record) -->\n"
             f"<!-- data {json.dumps(data, sort_keys=True)} -->\n{render_record(data)}"
             f"<!-- end recorded {BLOCK} -->")
    atomic_write_text(DOC, head + block + rest)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--generations", type=int, default=DEFAULTS["generations"])
    parser.add_argument("--population", type=int, default=DEFAULTS["population"])
    parser.add_argument("--horizon", type=float, default=DEFAULTS["horizon"], help="episode length, s")
    parser.add_argument("--seed", type=int, default=DEFAULTS["seed"])
    parser.add_argument("--record", action="store_true", help=f"write the run into {DOC.name}'s recorded block")
    args = parser.parse_args(argv)

    import gymnasium as gym

    import flexarm.envs  # noqa: F401 - registers flexarm/Settle-v0
    from flexarm.envs.arm_env import CHANNELS

    index = [CHANNELS.index(c) for c in ("strain_V", "strain_W", "strain_V_dot", "strain_W_dot")]
    rng = np.random.default_rng(args.seed)
    envs = gym.make_vec("flexarm/Settle-v0", num_envs=args.population, vectorization_mode="vector_entry_point",
                        horizon=args.horizon)
    mean, std = np.zeros((3, 4)), np.full((3, 4), 1.0)
    elite = max(2, args.population // 5)
    c0, w0 = time.process_time(), time.perf_counter()
    for g in range(args.generations):
        gains = mean + std * rng.standard_normal((args.population, 3, 4))
        gains[0] = mean  # the current mean is always evaluated
        returns = evaluate(envs, gains, index, seed=args.seed)
        best = gains[np.argsort(returns)[-elite:]]
        mean, std = best.mean(axis=0), best.std(axis=0) + 0.02
        print(f"generation {g + 1:2d}: best return {returns.max():9.5f}, mean {returns.mean():9.5f}, "
              f"mean policy {returns[0]:9.5f}  ({time.process_time() - c0:5.1f} s CPU)", flush=True)
    train_cpu, train_wall = time.process_time() - c0, time.perf_counter() - w0
    servo, servo_return = rollout(np.zeros((3, 4)), index, args.horizon)
    damped, damped_return = rollout(mean, index, args.horizon)
    print(f"\ntrained in {train_cpu:.1f} s CPU ({train_wall:.1f} s wall), {args.generations} x {args.population} "
          f"episodes of {args.horizon:g} s at dt = 1 ms")
    print(f"gains K (rows F_c, T_c_theta, T_c_phi; columns strain_V, strain_W, strain_V_dot, strain_W_dot):\n{mean}")
    print(f"\n{'metric (flexarm compare)':28s} {'servo':>12s} {'servo+damper':>14s}")
    for key, _, unit in TABLE:
        print(f"{key + ' (' + unit + ')':28s} {servo[key]:12.4g} {damped[key]:14.4g}")
    print(f"{'episode return':28s} {servo_return:12.5f} {damped_return:14.5f}")
    better = damped["residual_rms_tip"] < servo["residual_rms_tip"]
    print("\nthe damper " + ("beats" if better else "does NOT beat") + " the servo on residual vibration (RMS)")
    if args.record:
        data = {"date": f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC",
                "machine": f"{platform.machine()}, {os.cpu_count()} CPUs", "load": round(os.getloadavg()[0], 2),
                "seed": args.seed, "generations": args.generations, "population": args.population,
                "horizon": args.horizon, "cpu": train_cpu, "wall": train_wall,
                "arm_steps": args.generations * args.population * round(args.horizon / 1e-3),
                "servo_return": servo_return, "damped_return": damped_return,
                "servo": {k: float(servo[k]) for k, _, _ in TABLE}, "damped": {k: float(damped[k]) for k, _, _ in TABLE}}
        write_record(data)
        print(f"recorded in {DOC}")
    return 0 if better else 1


if __name__ == "__main__":
    sys.exit(main())
