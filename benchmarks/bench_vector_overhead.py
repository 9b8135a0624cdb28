"""The vector environment's CPU per arm step outside the integration: ``flexarm/Reach-v0`` and
``flexarm/Settle-v0`` vectorised (64 arms by default), uniform random actions, with the time inside the lanes'
and the kernel's batch calls measured apart (process time around each call) and subtracted; beside it the single
environment's CPU per step, in the same invocation (interleaved rounds, medians).

Run: ``PYTHONPATH=src python3 benchmarks/bench_vector_overhead.py [--arms 64] [--steps 400] [--rounds 5]``.
Prints CPU and wall microseconds per arm step: the whole vector step, its integration calls, the rest; and the
vector/single ratio of arm steps per second.  On a shared machine read the ratios, not the absolute figures.

``--split`` prints instead where the CPU of a ``flexarm/Reach-v0`` vector step goes, per arm step (process time
around each part, medians of the rounds): the SIMD lanes; the kernel's calls for the steps the lanes declined
(the first step after a reset, which needs the initial-step rule; a step in which a witness changed sign), with
how many; the arms' own drivers for the steps the batch put back (an event: located and handled in Python), by
what the step met; the autoresets; and the rest (the compiled bookkeeping of the step and the Python around
it), beside the single environment's CPU per step.  Its "n" column: calls of the lanes, arms the kernel stepped,
arm steps through their own drivers, arms reset; "us each" the CPU of one.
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


class _Split:
    """Process time of the parts of a vector step (see the module docstring's ``--split``), by wrapping the lanes,
    the batch, the autoresets and the arms' own steps of ``venv``."""

    def __init__(self, venv):
        self.venv = venv
        self.cpu: dict = {}
        self.count: dict = {}
        self._first: set = set()  # the arms whose step the lanes declined with no step size yet (just reset)
        lanes, batch = venv._lanes, venv._batch
        split = self

        class Lanes:
            def __call__(self, try_lane, values, t_ends):
                out = split._timed("lanes (SIMD)", lanes, try_lane, values, t_ends)
                split._first = {int(i) for i in np.flatnonzero(out == -2)
                                if venv.envs[int(i)]._arm_now.loop.W[1] == 0.0}  # (W_H = 0: the initial-step rule)
                return out

            def __getattr__(self, name):
                return getattr(lanes, name)

        class Batch:
            def __call__(self, values, t_ends):
                rest = np.flatnonzero(venv._rest)
                kind = "first step after a reset" if set(rest.tolist()) <= split._first else "an event's step"
                split.count[f"kernel: {kind}"] = split.count.get(f"kernel: {kind}", 0) + len(rest) - 1
                return split._timed(f"kernel: {kind}", batch, values, t_ends)

            def __getattr__(self, name):
                return getattr(batch, name)

        venv._lanes, venv._batch = Lanes(), Batch()
        reset_one = venv._reset_one
        venv._reset_one = lambda i, *a, **k: self._timed("autoresets", reset_one, i, *a, **k)
        for env in venv.envs:
            env.step = self._own_step(env, env.step)

    def _timed(self, label, fn, *args, **kwargs):
        c0 = time.process_time()
        try:
            return fn(*args, **kwargs)
        finally:
            self._add(label, time.process_time() - c0)

    def _add(self, label, spent) -> None:
        self.cpu[label] = self.cpu.get(label, 0.0) + spent
        self.count[label] = self.count.get(label, 0) + 1

    def _own_step(self, env, step):
        def timed(action):
            n = len(env._arm_now.run.events)
            c0 = time.process_time()
            out = step(action)
            spent = time.process_time() - c0
            kinds = sorted({e["kind"] for e in env._arm_now.run.events[n:]}) or ["no event"]
            self._add("own driver: " + ", ".join(kinds) + (" (episode end)" if out[2] else ""), spent)
            return out
        return timed


def split_main(args) -> int:
    """The ``--split`` table (see the module docstring)."""
    venv = gym.make_vec("flexarm/Reach-v0", num_envs=args.arms, vectorization_mode="vector_entry_point")
    env = gym.make("flexarm/Reach-v0").unwrapped
    split = _Split(venv)
    va = _actions((args.arms, 3), args.steps, 1, 1.0)
    sa = _actions((3,), args.steps * 4, 2, 1.0)
    venv.reset(seed=0)
    env.reset(seed=0)
    for a in va[:50]:  # warm-up (compilation, caches, the starts' witness signs)
        venv.step(a)
    rows: list = []
    singles = []
    n = args.steps * args.arms
    for _ in range(args.rounds):
        venv.reset(seed=0)
        split.cpu.clear()
        split.count.clear()
        c0 = time.process_time()
        for a in va:
            venv.step(a)
        total = time.process_time() - c0
        parts = {k: v / n * 1e6 for k, v in split.cpu.items()}
        parts["the rest: the step's compiled bookkeeping and Python"] = total / n * 1e6 - sum(parts.values())
        parts["vector step (total)"] = total / n * 1e6
        rows.append((parts, dict(split.count)))
        c0 = time.process_time()
        for a in sa:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        singles.append((time.process_time() - c0) / len(sa) * 1e6)
    labels = sorted({k for parts, _ in rows for k in parts},
                    key=lambda k: (k.startswith("vector"), k.startswith("the rest"), k))
    print(f"flexarm/Reach-v0 x {args.arms}, uniform random actions, {args.steps} steps x {args.rounds} rounds, load "
          f"average {os.getloadavg()[0]:.2f} (shared machine: read the ratios); CPU us per arm step, medians")
    print(f"{'part of the vector step':58s} {'us/arm step':>11s} {'n':>7s} {'us each':>8s}")
    for k in labels:
        us = statistics.median(parts.get(k, 0.0) for parts, _ in rows)
        calls = statistics.median(count.get(k, 0) for _, count in rows)
        per = f"{us * n / calls:8.1f}" if calls and not k.startswith(("vector", "the rest", "lanes")) else ""
        print(f"{k:58s} {us:11.2f} {calls:7.0f} {per}")
    single = statistics.median(singles)
    vector = statistics.median(parts["vector step (total)"] for parts, _ in rows)
    print(f"{'single environment, us per step':58s} {single:11.2f}")
    print(f"vector / single, arm steps per second (CPU): {single / vector:.2f}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arms", type=int, default=64)
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--split", action="store_true", help="where the CPU of a Reach-v0 vector step goes (docstring)")
    args = ap.parse_args(argv)
    if args.split:
        return split_main(args)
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
