"""The vector environment's CPU per arm step outside the integration (issue 25): ``flexarm/Reach-v0`` and
``flexarm/Settle-v0`` vectorised (64 arms by default), uniform random actions, with the time inside the lanes'
and the kernel's batch calls measured apart (process time around each call) and subtracted; beside it the single
environment's CPU per step, in the same invocation (interleaved rounds, medians).

Run: ``PYTHONPATH=src python3 benchmarks/bench_vector_overhead.py [--arms 64] [--steps 400] [--rounds 5]``.
Prints CPU and wall microseconds per arm step: the whole vector step, its integration calls, the rest; and the
vector/single ratio of arm steps per second.  On a shared machine read the ratios, not the absolute figures.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

import gymnasium as gym

import flexarm.envs  # noqa: F401 - registers the environments


class _Timed:
    """A proxy of the lanes or the batch that adds the process and wall time of its calls to ``spent``."""

    def __init__(self, inner, spent):
        object.__setattr__(self, "_inner", inner)
        object.__setattr__(self, "_spent", spent)

    def __call__(self, *args):
        c0, w0 = time.process_time(), time.perf_counter()
        out = self._inner(*args)
        self._spent[0] += time.process_time() - c0
        self._spent[1] += time.perf_counter() - w0
        return out

    def __getattr__(self, name):
        return getattr(self._inner, name)


def _vector(env_id, arms, kwargs):
    venv = gym.make_vec(env_id, num_envs=arms, vectorization_mode="vector_entry_point", **kwargs)
    spent = [0.0, 0.0]
    if venv._lanes is not None:
        venv._lanes = _Timed(venv._lanes, spent)
    if venv._batch is not None:
        venv._batch = _Timed(venv._batch, spent)
    return venv, spent


def _actions(shape, steps, seed, scale):
    return (np.random.default_rng(seed).uniform(-1, 1, (steps,) + shape) * scale).astype(np.float32)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arms", type=int, default=64)
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args(argv)
    noisy = {"encoder_noise_r": 1e-4, "strain_noise": 1e-6, "strain_resolution": 1e-7}
    cases = {"Reach-v0": ("flexarm/Reach-v0", {}, 1.0), "Settle-v0 (residual)": ("flexarm/Settle-v0", {}, 0.3),
             "Reach-v0, noisy+quantised": ("flexarm/Reach-v0", {"sensors": noisy}, 1.0)}
    rows: dict = {}
    for label, (env_id, kwargs, scale) in cases.items():
        venv, spent = _vector(env_id, args.arms, kwargs)
        env = gym.make(env_id, **kwargs).unwrapped
        venv.reset(seed=0)
        env.reset(seed=0)
        va = _actions((args.arms, 3), args.steps, 1, scale)
        sa = _actions((3,), args.steps * 4, 2, scale)
        for a in va[:50]:  # warm-up (compilation, caches)
            venv.step(a)
        samples = {"vector": [], "inside": [], "single": []}
        for _ in range(args.rounds):
            spent[:] = [0.0, 0.0]
            c0, w0 = time.process_time(), time.perf_counter()
            for a in va:
                venv.step(a)
            c, w = time.process_time() - c0, time.perf_counter() - w0
            n = args.steps * args.arms
            samples["vector"].append((c / n * 1e6, w / n * 1e6))
            samples["inside"].append((spent[0] / n * 1e6, spent[1] / n * 1e6))
            c0, w0 = time.process_time(), time.perf_counter()
            for a in sa:
                _, _, term, trunc, _ = env.step(a)
                if term or trunc:
                    env.reset()
            c, w = time.process_time() - c0, time.perf_counter() - w0
            samples["single"].append((c / len(sa) * 1e6, w / len(sa) * 1e6))
        med = {k: (statistics.median(s[0] for s in v), statistics.median(s[1] for s in v)) for k, v in samples.items()}
        outside = [(v[0] - i[0], v[1] - i[1]) for v, i in zip(samples["vector"], samples["inside"])]
        med["outside"] = (statistics.median(o[0] for o in outside), statistics.median(o[1] for o in outside))
        rows[label] = med
        venv.close()
    print(f"vector x {args.arms}, {args.steps} steps x {args.rounds} rounds, load average "
          f"{os.getloadavg()[0]:.2f} (shared machine: read the ratios); us per arm step, CPU / wall, medians")
    print(f"{'case':30s} {'vector step':>15s} {'integration':>15s} {'outside it':>15s} {'single env':>15s} "
          f"{'vector/single':>13s}")
    for label, m in rows.items():
        cells = "".join(f" {m[k][0]:7.2f} /{m[k][1]:6.2f}" for k in ("vector", "inside", "outside", "single"))
        print(f"{label:30s}{cells} {m['single'][0] / m['vector'][0]:13.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
