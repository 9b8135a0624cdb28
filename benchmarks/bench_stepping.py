"""Cost of stepping the arm from outside (flexarm.stepping, flexarm.envs) against a whole run and MuJoCo's Reacher.

    PYTHONPATH=src python3 benchmarks/bench_stepping.py              # ~2-3 min on the shared 2-core machine
    PYTHONPATH=src python3 benchmarks/bench_stepping.py --no-mujoco  # flexarm only
    PYTHONPATH=src python3 benchmarks/bench_stepping.py --repeat 9 --steps 2000
    PYTHONPATH=src python3 benchmarks/bench_stepping.py --record     # and write benchmarks/records/bench_stepping.md
    python3 -m flexarm.reporting.doc_numbers --write --only stepping-accuracy   # then docs/stepping.md's block of it
    PYTHONPATH=src python3 benchmarks/bench_stepping.py --baseline main   # the single-env rows: main against this tree

What it measures, in one invocation (CPU time of the process doing the work, user + system, with wall time
beside it; medians of ``--repeat`` measurements after one untimed warm-up; the flexarm and Reacher
measurements interleaved so that the shared machine's load hits both alike; read the ratios):

1. ``SimulatedArm.step`` alone, 1 ms steps, n = 2 (scenarios ``base`` and ``fast``, compiled kernel): µs per
   step, with the servo inside (``inputs="none"``: the configured run, advanced in steps) and with held
   efforts (``inputs="efforts"``: the servo's efforts computed by the caller, here held constant: they drive r
   out of the model within 0.1-0.5 s, after which a step does nothing); and the hardware-in-the-loop sample,
   ``step`` then ``observe()``, with the servo inside (an arm that moves through the horizon), and observe()'s
   share of it (the configured sensors: encoders, strain gauges, the tip accelerometer; the state, tip, efforts
   and validity record);
2. the per-step overhead against a whole run: the same configuration and horizon run once by
   :func:`flexarm.runner.run` (``flexarm run``'s simulation, without writing files), the stepped run's CPU
   minus it, per step;
3. environment steps per second: ``gymnasium.make("flexarm/Reach-v0")`` (scenario ``fast``, n = 2, 1 ms
   control step, Gymnasium's default wrappers: order enforcing, passive checker; Reacher's time limit) under
   four seeded policies (:data:`POLICIES`), and Gymnasium's MuJoCo ``Reacher-v5`` made the same way with uniform
   random actions (its own 20 ms control step), run in a virtual environment under the temporary folder
   (``--venv``, made with ``--system-site-packages`` and ``pip install gymnasium[mujoco]``: MuJoCo is installed
   for this benchmark only, never into the project's environment or extras), timed inside its process; each
   policy with the environments' default integration (adaptive at ``ENV_TOLERANCE``), with the configuration's
   own tolerances (``tolerance=None``: the report reproductions' rtol = 1e-8) and with ``fixed_substeps=1`` (the
   explicit fixed-step option); the kernel's DOP853 steps per control step are counted;
4. ``gymnasium.make_vec("flexarm/Reach-v0", num_envs=64, vectorization_mode="vector_entry_point")``: arm steps per
   second (64 per call) against the single environment's, in the same three integrations (the arms in SIMD lanes,
   flexarm.compiled.lanes), and with the default integration each arm through the kernel (``lanes=False``), the
   lanes in two threads (``threads=2``: wall time) and the arms at rest (zero actions: none moves, so no screw
   locks and every arm steps in the batch);
5. the accuracy behind the environments' default tolerance: for each candidate (rtol from 1e-8 to 1e-3, and the
   fixed steps), the tip's largest distance from a tight reference (adaptive, rtol = 1e-12) over an episode of
   each policy (untimed), and the CPU per step of each (interleaved among themselves).

The headline policy is uniform random actions in [-1, 1]³ drawn every 1 ms: the way Gymnasium's environments are
benchmarked (Reacher here too) and what an agent's first exploration looks like (PPO's and SAC's initial
Gaussian has σ ≈ 1 in the action's units).  It is the hardest of the three for the integrator (full-scale
efforts switched every ms excite the beam and drive r out of the model within ~0.4 s: the episodes end and
reset); the gentler ones bracket it: exploration noise σ = 0.1, the arm at rest, and ``flexarm/Settle-v0``'s
servo move with a residual of σ = 0.3 (the training example's task: a policy that does the task, the arm inside
its model, the workload of learning on this arm).  None is chosen to flatter: they are all printed.

``--baseline REV`` measures the single environment's rows and ``SimulatedArm.step``'s before and after a change,
in one invocation: the working tree's ``src`` and REV's (``git archive`` into a temporary folder) each in child
processes of their own, alternating with each other and with Reacher-v5 (``--repeat`` rounds, medians): µs per
``SimulatedArm.step`` (scenarios ``base`` and ``fast``: servo inside, held efforts) and per environment step
under :data:`BASELINE_STREAMS` (uniform random actions of 8 seeds, exploration, at rest, Settle's residual), per
arm step of the vector environment of ``--arms`` arms under :data:`BASELINE_VECTOR_STREAMS` (uniform random, at
rest), the environment steps per second against Reacher's, CPU and wall, the load before and after.

``--baseline REV --record`` writes its report to ``benchmarks/records/bench_stepping_baseline.md``.

``--record`` writes the printed report with its measurements (JSON) to ``benchmarks/records/bench_stepping.md``:
the dated record docs/stepping.md points to (tests/test_stepping_records.py checks that its text is what
:func:`render` makes of its measurements).

The speed goals of the stepping API: the single environment at least Reacher's steps per second; the vector environment
of 64 arms at least 10x the single environment's arm steps per second.  Exit status 0 either way (a benchmark reports;
it does not fail the build).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))
sys.path.insert(0, str(HERE))  # the sibling _timing (also when a test loads this file)

import _timing  # noqa: E402

import gymnasium as gym

import flexarm.envs  # noqa: F401 - registers flexarm/Reach-v0
from flexarm.envs.arm_env import ENV_TOLERANCE, ReachEnv, SettleEnv
from flexarm.parameters import apply_overrides
from flexarm.runner import run
from flexarm.scenarios import load_scenario
from flexarm.stepping import SimulatedArm

GYMNASIUM_VERSION = gym.__version__

#: Reacher-v5 steps timed in its own process: argv = steps, repeat; prints one line of CPU and wall medians.
REACHER_SCRIPT = r'''
import statistics, sys, time
import numpy as np
import gymnasium as gym
steps, repeat = int(sys.argv[1]), int(sys.argv[2])
env = gym.make("Reacher-v5")
rng = np.random.default_rng(0)
actions = rng.uniform(-1, 1, (steps, 2)).astype(np.float32)
def episode():
    env.reset(seed=0)
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
episode()
cpu, wall = [], []
for _ in range(repeat):
    c0, w0 = time.process_time(), time.perf_counter()
    episode()
    cpu.append(time.process_time() - c0); wall.append(time.perf_counter() - w0)
print(statistics.median(cpu) / steps, statistics.median(wall) / steps, env.unwrapped.dt)
'''


RECORD = HERE / "records" / "bench_stepping.md"
#: ``--baseline REV --record`` writes its report here.
BASELINE_RECORD = HERE / "records" / "bench_stepping_baseline.md"

#: name -> (environment id, how the actions are drawn): the benchmark's policies (see the module docstring).
POLICIES = {
    "uniform random": ("flexarm/Reach-v0", "uniform"),
    "exploration sigma 0.1": ("flexarm/Reach-v0", "gauss0.1"),
    "at rest (zero actions)": ("flexarm/Reach-v0", "zeros"),
    "Settle-v0: servo + residual sigma 0.3": ("flexarm/Settle-v0", "gauss0.3"),
}


#: The rows of the report, in order.
SCENARIOS = ("base", "fast")
ARM_ROWS = ("servo inside (inputs=none)", "held efforts (inputs=efforts)", "held efforts, fixed_step = 1 ms",
            "whole run (runner.run), per ms", "servo inside, step + observe()")
#: The rows a record may lack (written before the row was measured): rendered only where measured.
LATER_ROWS = ("servo inside, step + observe()",)
#: The environments' integrations timed (label -> the environment's keyword arguments): the default (adaptive at
#: ENV_TOLERANCE), the configuration's own tolerances (the report reproductions') and the explicit fixed steps.
MODES = {"adaptive": {}, "adaptive, tolerance=None": {"tolerance": None}, "fixed_substeps=1": {"fixed_substeps": 1}}
#: Variants of the vector environment's default row (label -> make_vec keyword arguments): each arm through the
#: kernel (flexarm.compiled.batch, one call for all; the SIMD lanes off), the lanes in two threads.
VECTOR_VARIANTS = {"lanes=False": {"lanes": False}, "threads=2": {"threads": 2}}
#: The label of the vector environment's row at rest (the default integration, zero actions; data["vector_rest"]).
REST_VARIANT = "at rest (zero actions)"
#: The accuracy study's episodes (case -> environment class name, policy): the tip against a tight reference.
ACCURACY_CASES = {"Reach-v0, uniform random": ("ReachEnv", "uniform"),
                  "Reach-v0, exploration sigma 0.1": ("ReachEnv", "gauss0.1"),
                  "Settle-v0, residual sigma 0.3": ("SettleEnv", "gauss0.3")}
#: The reference of the accuracy study: the adaptive steps at tolerances far tighter than any candidate's.
TIGHT = (1e-12, 3e-15)
#: The candidate integrations of the environments (label -> keyword arguments): tolerances from the scenarios'
#: (1e-8, 3e-11) down to 1e-3 (atol / rtol kept at the scenarios' 3e-3), and the fixed steps.
CANDIDATES = {f"rtol={r:.0e}, atol={3e-3 * r:.0e}": {"tolerance": (r, float(f"{3e-3 * r:.0e}"))}
              for r in (1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3)}
CANDIDATES["fixed_substeps=1"] = {"fixed_substeps": 1}


def actions_of(kind: str, shape, rng) -> np.ndarray:
    if kind == "uniform":
        a = rng.uniform(-1, 1, shape)
    elif kind.startswith("gauss"):
        a = np.clip(rng.normal(0.0, float(kind[5:]), shape), -1, 1)
    else:
        a = np.zeros(shape)
    return a.astype(np.float32)


def timed(fn):
    c0, w0 = time.process_time(), time.perf_counter()
    fn()
    return time.process_time() - c0, time.perf_counter() - w0


def median_pair(samples):
    return statistics.median(s[0] for s in samples), statistics.median(s[1] for s in samples)


def mujoco_python(venv: Path) -> Path | None:
    """The interpreter of the benchmark's own environment with gymnasium[mujoco] (made on first use)."""
    python = venv / "bin" / "python"
    probe = [str(python), "-c", "import mujoco, gymnasium; gymnasium.make('Reacher-v5')"]
    if python.exists() and subprocess.run(probe, capture_output=True).returncode == 0:
        return python
    print(f"installing gymnasium[mujoco]=={GYMNASIUM_VERSION} into {venv} (for this benchmark only)", flush=True)
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    done = subprocess.run([str(python), "-m", "pip", "install", "-q", f"gymnasium[mujoco]=={GYMNASIUM_VERSION}"])
    if done.returncode != 0 or subprocess.run(probe, capture_output=True).returncode != 0:
        print("could not install gymnasium[mujoco]: Reacher-v5 not measured", flush=True)
        return None
    return python


def kernel_steps(env, acts) -> float:
    """The kernel's DOP853 steps per environment step (untimed)."""
    raw = env.unwrapped
    env.reset(seed=0)
    total = 0
    for a in acts:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            total += raw.arm.run.statistics()["steps"]
            env.reset()
    return (total + raw.arm.run.statistics()["steps"]) / len(acts)


#: Steps before an episode's end left out of the accuracy's second figure: the approach to the model's limit (a
#: near-singular mass matrix, short r), where the adaptive steps shrink and fixed steps blow up.
EARLY = 10
ENV_CLASSES = {"ReachEnv": ReachEnv, "SettleEnv": SettleEnv}


def tip_path(env_class, acts, **kwargs):
    """(the tip at each step of an episode under the actions ``acts``, m; how it ended: (step, status), the step
    None if it ran through)."""
    env = env_class(**kwargs)
    env.reset(seed=0)
    out, end = [env.arm.observe().tip], (None, "running")
    for k, a in enumerate(acts, 1):
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            end = (k, env.arm.status if terminated else "truncated")
            break
        out.append(env.arm.tip.position(env.arm.x[: env.arm.dof]))
    return np.array(out), end


def tip_error(reference, candidate) -> dict:
    """The candidate episode against the reference under the same actions (both :func:`tip_path`): ``error`` the
    tip's largest distance between them (m) over the steps both ran, ``error_early`` until :data:`EARLY` steps
    before the first end, ``travel`` the reference tip's (m), ``steps`` compared, and each one's end."""
    (a, end_a), (b, end_b) = reference, candidate
    n = min(len(a), len(b))
    apart = np.linalg.norm(a[:n] - b[:n], axis=1)
    ended = end_a[0] is not None or end_b[0] is not None
    early = apart[: max(1, n - EARLY)] if ended else apart
    return {"error": float(apart.max()), "error_early": float(early.max()),
            "travel": float(np.max(np.linalg.norm(a[:n] - a[0], axis=1))), "steps": n - 1, "reference_end": end_a,
            "end": end_b}


def measure(args) -> dict:
    """Every measurement of the report (see the module docstring), as a dict of plain numbers and text."""
    dt, steps, repeat = 1e-3, args.steps, args.repeat
    horizon = steps * dt
    data = {"date": f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC",
            "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs",
            "python": platform.python_version(), "gymnasium": GYMNASIUM_VERSION,
            "load": round(os.getloadavg()[0], 2), "repeat": repeat, "steps": steps, "arms": args.arms,
            "commit": _commit(), "arm": {}, "env": {}, "vector": {}, "kernel_steps": {}, "accuracy": {},
            "accuracy_cpu": {}, "env_tolerance": list(ENV_TOLERANCE), "tight": list(TIGHT)}

    # ---- 1 and 2: SimulatedArm.step alone, and the whole run of the same horizon
    for scenario in SCENARIOS:
        config = apply_overrides(load_scenario(scenario), [f"solver.t_end={horizon!r}"])
        stepped = SimulatedArm(config, inputs="none")
        held = SimulatedArm(config, inputs="efforts")
        fixed = SimulatedArm(config, inputs="efforts", fixed_step=dt)
        # (the servo inside: an arm that moves through the horizon; the servo's first efforts held, the rows above,
        # drive r out of the model within 0.1-0.5 s, after which a step does nothing)
        observed = SimulatedArm(config, inputs="none")
        stepped.reset()
        u0 = np.asarray(stepped.efforts(), dtype=float)  # the servo's first efforts, held by the caller

        def run_stepped(arm=stepped):
            arm.reset()
            for k in range(1, steps + 1):
                arm.step(None, dt)

        def run_held(arm=held, u=u0):
            arm.reset()
            for k in range(1, steps + 1):
                arm.step(u, dt)

        def run_fixed(arm=fixed, u=u0):
            arm.reset()
            for k in range(1, steps + 1):
                arm.step(u, dt)

        def run_whole(c=config):
            run(c)

        def run_observed(arm=observed):  # the hardware-in-the-loop sample: step, then read the sensors
            arm.reset()
            for k in range(1, steps + 1):
                arm.step(None, dt)
                arm.observe()

        fns = dict(zip(ARM_ROWS, (run_stepped, run_held, run_fixed, run_whole, run_observed)))
        for fn in fns.values():
            fn()  # warm-up: kernels loaded, caches filled
        samples: dict = {k: [] for k in fns}
        for _ in range(repeat):  # interleaved
            for k, fn in fns.items():
                samples[k].append(timed(fn))
        assert stepped.backend.startswith("compiled"), stepped.backend
        data["arm"][scenario] = {k: [c / steps * 1e6, w / steps * 1e6] for k, (c, w) in
                                 ((k, median_pair(v)) for k, v in samples.items())}

    # ---- 3 and 4: environments, interleaved with Reacher-v5 in its own process
    python = None if args.no_mujoco else mujoco_python(args.venv)
    rng = np.random.default_rng(0)
    envs = {(mode, env_id): gym.make(env_id, **kwargs) for mode, kwargs in MODES.items()
            for env_id in {e for e, _ in POLICIES.values()}}
    acts = {name: actions_of(kind, (steps, 3), rng) for name, (_, kind) in POLICIES.items()}

    def episode(env, a):
        def fn():
            env.reset(seed=0)
            for action in a:
                _, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    env.reset()
        return fn

    single = {(mode, name): episode(envs[mode, env_id], acts[name]) for mode in MODES
              for name, (env_id, _) in POLICIES.items()}
    vec_steps = steps  # (the same episodes as the single environment's: one reset per arm per measurement)
    vec_actions = actions_of("uniform", (vec_steps, args.arms, 3), rng)
    venvs = {mode: gym.make_vec("flexarm/Reach-v0", num_envs=args.arms, vectorization_mode="vector_entry_point",
                                **kwargs) for mode, kwargs in MODES.items()}
    # the default integration's variants: every arm through the kernel (no SIMD lanes), the lanes in two threads
    variants = {label: gym.make_vec("flexarm/Reach-v0", num_envs=args.arms, vectorization_mode="vector_entry_point",
                                    **kwargs) for label, kwargs in VECTOR_VARIANTS.items()}

    def vector(v):
        def fn():
            v.reset(seed=0)
            for a in vec_actions:
                v.step(a)
        return fn

    vectors = {mode: vector(v) for mode, v in venvs.items()}
    vector_variants = {label: vector(v) for label, v in variants.items()}
    # the default integration's arms at rest (zero actions; an environment of its own: the adaptive row's lanes'
    # statistics stay those of its uniform random actions)
    rest_venv = gym.make_vec("flexarm/Reach-v0", num_envs=args.arms, vectorization_mode="vector_entry_point",
                             **MODES["adaptive"])
    rest_actions = np.zeros_like(vec_actions)

    def vector_rest(v=rest_venv):
        v.reset(seed=0)
        for a in rest_actions:
            v.step(a)

    vector_variants[REST_VARIANT] = vector_rest
    for fn in (*single.values(), *vectors.values(), *vector_variants.values()):
        fn()
    s_samples: dict = {k: [] for k in single}
    v_samples: dict = {k: [] for k in vectors}
    vv_samples: dict = {k: [] for k in vector_variants}
    reacher = []
    for _ in range(repeat):
        for k, fn in single.items():
            s_samples[k].append(timed(fn))
        for k, fn in vectors.items():
            v_samples[k].append(timed(fn))
        for k, fn in vector_variants.items():
            vv_samples[k].append(timed(fn))
        if python is not None:
            out = subprocess.run([str(python), "-c", REACHER_SCRIPT, str(steps), "1"], capture_output=True,
                                 text=True, check=True)
            c, w, reacher_dt = (float(v) for v in out.stdout.split())
            reacher.append((c, w))
            data["reacher_dt"] = reacher_dt
    for (mode, name), v in s_samples.items():
        c, w = median_pair(v)
        data["env"][f"{mode}: {name}"] = [c / steps * 1e6, w / steps * 1e6]
    for mode, v in v_samples.items():
        c, w = median_pair(v)
        data["vector"][mode] = [c / (vec_steps * args.arms) * 1e6, w / (vec_steps * args.arms) * 1e6]
    data["vector_variants"] = {}
    for label, v in vv_samples.items():
        c, w = median_pair(v)
        row = [c / (vec_steps * args.arms) * 1e6, w / (vec_steps * args.arms) * 1e6]
        if label == REST_VARIANT:
            data["vector_rest"] = row
        else:
            data["vector_variants"][label] = row
    lanes = getattr(venvs["adaptive"], "_lanes", None)
    if lanes is not None:  # the lanes' pool: attempts, lane attempts used, arms finished, declined (to the kernel)
        data["lanes"] = {"lanes": lanes.lanes, "block": lanes.block, "stats": [int(v) for v in lanes.stats]}
    if reacher:
        rc, rw = median_pair(reacher)
        data["reacher"] = [rc * 1e6, rw * 1e6]
    for mode in MODES:
        for name, (env_id, _) in POLICIES.items():
            data["kernel_steps"][f"{mode}: {name}"] = kernel_steps(envs[mode, env_id], acts[name])

    # ---- 5: the accuracy of the candidate integrations: the tip against a tight reference (untimed), and their
    # CPU per step (interleaved among themselves, Reacher's not: their ratios to the rows above' adaptive default)
    acc_acts = {case: actions_of(kind, (steps, 3), rng) for case, (_, kind) in ACCURACY_CASES.items()}
    for case, (cls, _) in ACCURACY_CASES.items():
        reference = tip_path(ENV_CLASSES[cls], acc_acts[case], tolerance=TIGHT)
        data["accuracy"][case] = {label: tip_error(reference, tip_path(ENV_CLASSES[cls], acc_acts[case], **kwargs))
                                  for label, kwargs in CANDIDATES.items()}
    cand_envs = {(label, case): ENV_CLASSES[cls](**kwargs) for label, kwargs in CANDIDATES.items()
                 for case, (cls, _) in ACCURACY_CASES.items()}
    cand_fns = {key: episode(env, acc_acts[key[1]]) for key, env in cand_envs.items()}
    for fn in cand_fns.values():
        fn()
    c_samples: dict = {k: [] for k in cand_fns}
    for _ in range(repeat):
        for k, fn in cand_fns.items():
            c_samples[k].append(timed(fn))
    for (label, case), v in c_samples.items():
        data["accuracy_cpu"].setdefault(label, {})[case] = median_pair(v)[0] / steps * 1e6
    return data


#: The action streams of ``--baseline`` (name -> environment id, how the actions are drawn, seed): uniform random
#: actions of 8 seeds (episodes end at different steps and in different ways: a near-singular mass matrix, r at
#: r_min, the horizon), and the gentler policies.
BASELINE_STREAMS = {**{f"uniform random, seed {k}": ("flexarm/Reach-v0", "uniform", k) for k in range(8)},
                    "exploration sigma 0.1": ("flexarm/Reach-v0", "gauss0.1", 8),
                    "at rest (zero actions)": ("flexarm/Reach-v0", "zeros", 9),
                    "Settle-v0: servo + residual sigma 0.3": ("flexarm/Settle-v0", "gauss0.3", 10)}
#: The vector environment's rows of ``--baseline`` (name -> how the actions are drawn, seed): flexarm/Reach-v0 of
#: ``--arms`` arms, per arm step.
BASELINE_VECTOR_STREAMS = {"uniform random": ("uniform", 11), "at rest (zero actions)": ("zeros", 12)}
#: SimulatedArm.step rows of ``--baseline`` (scenario, inputs).
BASELINE_ARMS = (("base", "none"), ("base", "efforts"), ("fast", "none"), ("fast", "efforts"))

#: One round of ``--baseline`` in a child process: argv = src, steps, streams (JSON), arms (JSON), vector streams
#: (JSON), the vector environment's arms; prints JSON of {row: [CPU us/step, wall us/step]} (each row once after an
#: untimed warm-up of all of them; the vector environment's per arm step).
BASELINE_SCRIPT = r'''
import json, sys, time, warnings
sys.path.insert(0, sys.argv[1])
warnings.simplefilter("ignore")
import numpy as np
import gymnasium as gym
import flexarm.envs
from flexarm.parameters import apply_overrides
from flexarm.scenarios import load_scenario
from flexarm.stepping import SimulatedArm
steps, streams, arms = int(sys.argv[2]), json.loads(sys.argv[3]), json.loads(sys.argv[4])
vector_streams, n_arms = json.loads(sys.argv[5]), int(sys.argv[6])
def actions(kind, seed, shape=(steps, 3)):
    rng = np.random.default_rng(seed)
    if kind == "uniform":
        a = rng.uniform(-1, 1, shape)
    elif kind.startswith("gauss"):
        a = np.clip(rng.normal(0.0, float(kind[5:]), shape), -1, 1)
    else:
        a = np.zeros(shape)
    return a.astype(np.float32)
envs = {e: gym.make(e) for e in sorted({v[0] for v in streams.values()})}
rows = {}
for name, (env_id, kind, seed) in streams.items():
    env, acts = envs[env_id], actions(kind, seed)
    def run(env=env, acts=acts):
        env.reset(seed=0)
        for a in acts:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
    rows["env: " + name] = run
per_step = {}
if vector_streams:
    venv = gym.make_vec("flexarm/Reach-v0", num_envs=n_arms, vectorization_mode="vector_entry_point")
for name, (kind, seed) in vector_streams.items():
    acts = actions(kind, seed, (steps, n_arms, 3))
    def run(venv=venv, acts=acts):
        venv.reset(seed=0)
        for a in acts:
            venv.step(a)
    rows[f"vector x {n_arms}, per arm step: {name}"] = run
    per_step[f"vector x {n_arms}, per arm step: {name}"] = steps * n_arms
for scenario, inputs in arms:
    config = apply_overrides(load_scenario(scenario), [f"solver.t_end={steps * 1e-3!r}"])
    arm = SimulatedArm(config, inputs=inputs)
    u = None if inputs == "none" else np.asarray(SimulatedArm(config, inputs="none").efforts(), dtype=float)
    def run(arm=arm, u=u):
        arm.reset()
        for _ in range(steps):
            arm.step(u, 1e-3)
    rows[f"SimulatedArm.step: {scenario}, inputs={inputs}"] = run
for run in rows.values():
    run()
out = {}
for name, run in rows.items():
    c0, w0 = time.process_time(), time.perf_counter()
    run()
    n = per_step.get(name, steps)
    out[name] = [(time.process_time() - c0) / n * 1e6, (time.perf_counter() - w0) / n * 1e6]
print(json.dumps(out))
'''


def baseline(args) -> str:
    """The ``--baseline`` report (see the module docstring): REV's src against this tree's, rounds interleaved."""
    root = HERE.parent
    folder = Path(tempfile.mkdtemp(prefix="flexarm-bench-baseline-"))
    archive = subprocess.run(["git", "-C", str(root), "archive", args.baseline, "src"], capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive.stdout, check=True)
    rev = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", args.baseline], capture_output=True,
                         text=True, check=True).stdout.strip()
    sources = {f"{args.baseline} ({rev})": folder / "src", f"this tree ({_commit()})": root / "src"}
    python = None if args.no_mujoco else mujoco_python(args.venv)
    streams = json.dumps(BASELINE_STREAMS)
    arms = json.dumps(BASELINE_ARMS)
    vector_streams = json.dumps(BASELINE_VECTOR_STREAMS)
    env = {**os.environ, "PYTHONPATH": ""}
    load0 = os.getloadavg()
    samples: dict = {label: [] for label in sources}
    reacher = []
    for r in range(args.repeat):
        order = list(sources.items()) if r % 2 == 0 else list(reversed(sources.items()))
        for label, src in order:
            out = subprocess.run([sys.executable, "-c", BASELINE_SCRIPT, str(src), str(args.steps), streams, arms,
                                  vector_streams, str(args.arms)], capture_output=True, text=True, env=env)
            if out.returncode != 0:
                raise SystemExit(f"{label}: {out.stderr[-2000:]}")
            samples[label].append(json.loads(out.stdout.strip().splitlines()[-1]))
        if python is not None:
            out = subprocess.run([str(python), "-c", REACHER_SCRIPT, str(args.steps), "1"], capture_output=True,
                                 text=True, check=True)
            c, w, _ = (float(v) for v in out.stdout.split())
            reacher.append((c * 1e6, w * 1e6))
    load1 = os.getloadavg()
    (old_label, old), (new_label, new) = samples.items()
    med = {label: {row: [statistics.median(s[row][i] for s in v) for i in (0, 1)] for row in v[0]}
           for label, v in samples.items()}
    lines = [f"flexarm stepping before/after, {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
             f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, load average {load0[0]:.2f} before, "
             f"{load1[0]:.2f} after (shared machine: read the ratios)",
             f"each round: {old_label}, {new_label}{', Reacher-v5' if reacher else ''} in processes of their own "
             f"(alternating order); medians of {args.repeat} rounds; {args.steps} steps of 1 ms per row; "
             "CPU = process time", "",
             f"{'row (us per step)':52s} {'before CPU':>10s} {'after CPU':>10s} {'ratio':>6s} {'before wall':>12s} "
             f"{'after wall':>11s}"]
    for row in med[old_label]:
        (bc, bw), (ac, aw) = med[old_label][row], med[new_label][row]
        lines.append(f"{row:52s} {bc:10.1f} {ac:10.1f} {bc / ac:6.2f} {bw:12.1f} {aw:11.1f}")
    if reacher:
        rc, rw = statistics.median(c for c, _ in reacher), statistics.median(w for _, w in reacher)
        lines += ["", f"Reacher-v5 (MuJoCo, dt = 20 ms), uniform random: {rc:.1f} us/step CPU, {rw:.1f} wall", "",
                  f"{'env steps/s / Reacher-v5 steps/s (CPU; goal >= 1)':52s} {'before':>10s} {'after':>10s}"]
        for row in med[old_label]:
            if row.startswith("env: "):
                lines.append(f"{row[5:]:52s} {rc / med[old_label][row][0]:10.2f} {rc / med[new_label][row][0]:10.2f}")
        uniform = [row for row in med[old_label] if row.startswith("env: uniform")]
        for label in (old_label, new_label):
            ratios = sorted(rc / med[label][row][0] for row in uniform)
            lines.append(f"  {label}: uniform random over {len(uniform)} seeds: median {statistics.median(ratios):.2f}, "
                         f"lowest {ratios[0]:.2f}")
    return "\n".join(lines) + "\n"


def _commit() -> str:
    return _timing.commit(HERE)


def render(data: dict) -> str:
    """The report of the measurements ``data`` (:func:`measure`), as printed and recorded."""
    steps = data["steps"]
    arms = data["arms"]
    lines = [f"flexarm stepping benchmark, {data['date']}, commit {data['commit']}, {data['machine']}, Python "
             f"{data['python']}, gymnasium {data['gymnasium']}, load average {data['load']:.2f} (shared machine: "
             "read the ratios)",
             f"CPU = process time (user + system); medians of {data['repeat']} after one warm-up; dt = 1 ms, "
             f"{steps} steps ({steps * 1e-3:g} s)", ""]
    lines.append(f"{'SimulatedArm.step, n = 2':48s} {'CPU us/step':>12s} {'wall us/step':>13s}")
    for scenario in SCENARIOS:  # (fixed orders: the record's JSON has its keys sorted)
        rows = data["arm"][scenario]
        for name in ARM_ROWS:
            if name in LATER_ROWS and name not in rows:
                continue
            c, w = rows[name]
            lines.append(f"{scenario + ', ' + name:48s} {c:12.1f} {w:13.1f}")
        stepped, whole = rows["servo inside (inputs=none)"], rows["whole run (runner.run), per ms"]
        lines.append(f"{'  per-step overhead (servo inside - whole)':48s} {stepped[0] - whole[0]:12.1f} "
                     f"{stepped[1] - whole[1]:13.1f}   stepped / whole = {stepped[0] / whole[0]:.2f} (CPU)")
        if "servo inside, step + observe()" in rows:
            observed = rows["servo inside, step + observe()"]
            lines.append(f"{'  observe() (step + observe - servo inside)':48s} {observed[0] - stepped[0]:12.1f} "
                         f"{observed[1] - stepped[1]:13.1f}")
    lines += ["", f"{'environment (gym.make; Reach-v0 unless named; dt = 1 ms, n = 2)':64s} {'CPU steps/s':>12s} "
              f"{'wall steps/s':>13s} {'CPU us/step':>12s} {'DOP853/step':>12s}"]
    for key in (f"{mode}: {name}" for mode in MODES for name in POLICIES):
        c, w = data["env"][key]
        lines.append(f"{key:64s} {1e6 / c:12.0f} {1e6 / w:13.0f} {c:12.1f} {data['kernel_steps'][key]:12.2f}")
    for mode in MODES:
        c, w = data["vector"][mode]
        label = f"x {arms} (make_vec), {mode}: uniform random, per arm step"
        lines.append(f"{label:64s} {1e6 / c:12.0f} {1e6 / w:13.0f} {c:12.2f}")
    for variant, (c, w) in data.get("vector_variants", {}).items():  # (records before them lack these rows)
        label = f"x {arms} (make_vec), adaptive, {variant}: uniform random, per arm step"
        lines.append(f"{label:64s} {1e6 / c:12.0f} {1e6 / w:13.0f} {c:12.2f}")
    if "vector_rest" in data:  # (records before it lack this row)
        c, w = data["vector_rest"]
        label = f"x {arms} (make_vec), adaptive: {REST_VARIANT}, per arm step"
        lines.append(f"{label:64s} {1e6 / c:12.0f} {1e6 / w:13.0f} {c:12.2f}")
    if "lanes" in data:
        attempts, used, finished, declined = data["lanes"]["stats"]
        block = f", blocks of {data['lanes']['block']}" if "block" in data["lanes"] else ""  # (older records: none)
        lines.append(f"  the adaptive row's SIMD lanes ({data['lanes']['lanes']} per pool{block}): {finished} arm steps by the "
                     f"lanes, {declined} declined to the kernel; lanes busy {used / max(1, attempts * data['lanes']['lanes']):.0%}"
                     " of the pool's attempts")
    if "reacher" in data:
        c, w = data["reacher"]
        label = f"Reacher-v5 (MuJoCo, dt = {data['reacher_dt'] * 1e3:g} ms), uniform random"
        lines.append(f"{label:64s} {1e6 / c:12.0f} {1e6 / w:13.0f} {c:12.1f}")
    lines.append("")
    env = data["env"]
    for mode in MODES:
        single = env[f"{mode}: uniform random"][0]
        if "reacher" in data:
            ratios = ", ".join(f"{name} {data['reacher'][0] / env[f'{mode}: {name}'][0]:.2f}" for name in POLICIES)
            lines.append(f"Reach-v0 ({mode}) / Reacher-v5 steps/s (CPU; goal >= 1 for uniform random): {ratios}")
        lines.append(f"vector x {arms} ({mode}) / single, arm steps/s (CPU; goal >= 10): "
                     f"{single / data['vector'][mode][0]:.2f}, wall: "
                     f"{env[f'{mode}: uniform random'][1] / data['vector'][mode][1]:.2f}")
    for variant, (c, w) in data.get("vector_variants", {}).items():
        lines.append(f"vector x {arms} (adaptive, {variant}) / single, arm steps/s (CPU): "
                     f"{env['adaptive: uniform random'][0] / c:.2f}, wall: {env['adaptive: uniform random'][1] / w:.2f}")
    default = f"rtol={data['env_tolerance'][0]:.0e}, atol={data['env_tolerance'][1]:.0e}"
    lines += ["", f"Accuracy of the environments' integration: the tip's largest distance (m) from the adaptive steps at "
              f"rtol={data['tight'][0]:.0e}, atol={data['tight'][1]:.0e} under the same actions, over the steps both ran (in "
              f"brackets: until {EARLY} steps before an episode's end), and CPU us per env step (ReachEnv/SettleEnv "
              "unwrapped, interleaved); * the environments' default"]
    cases = [c for c in ACCURACY_CASES if c in data["accuracy"]]  # (fixed orders: the record's JSON has its keys sorted)
    labels = [label for label in CANDIDATES if label in data["accuracy_cpu"]]
    lines.append(f"{'integration':24s}" + "".join(f" {case:>34s}" for case in cases))
    for label in labels:
        cells = []
        for case in cases:
            f = data["accuracy"][case][label]
            cells.append(f" {f['error']:8.1e} ({f['error_early']:7.1e}) {data['accuracy_cpu'][label][case]:6.1f} us")
        lines.append(f"{(label + (' *' if label == default else '')):24s}" + "".join(f"{c:>35s}" for c in cells))

    def end(e):
        return "ran through" if e[0] is None else f"{e[1]} at step {e[0]}"

    ends = []
    for case in cases:
        ref = data["accuracy"][case][labels[0]]
        diff = [f"{label} {end(f['end'])}" for label, f in ((k, data["accuracy"][case][k]) for k in labels)
                if f["end"] != f["reference_end"]]
        ends.append(f"  {case}: the reference {end(ref['reference_end'])} (tip travel {ref['travel']:.3f} m)"
                    + ("; all alike" if not diff else "; but " + ", ".join(diff)))
    lines += ["how the episodes ended:"] + ends
    return "\n".join(lines) + "\n"


def record_text(data: dict) -> str:
    """benchmarks/records/bench_stepping.md: the dated report and its measurements."""
    return _timing.record_text("bench_stepping.py", data, render(data), "tests/test_stepping_records.py",
                               "CPU and wall µs per step")


read_record = _timing.read_record


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--steps", type=int, default=1000, help="1 ms steps per measurement (single arm)")
    ap.add_argument("--arms", type=int, default=64, help="arms of the vector environment")
    ap.add_argument("--no-mujoco", action="store_true", help="do not measure Reacher-v5")
    ap.add_argument("--record", action="store_true", help=f"write the report to {RECORD.relative_to(HERE.parent)} "
                    f"(with --baseline: to {BASELINE_RECORD.relative_to(HERE.parent)})")
    ap.add_argument("--venv", type=Path, default=Path(tempfile.gettempdir())
                    / f"flexarm-bench-mujoco-gymnasium-{GYMNASIUM_VERSION}")
    ap.add_argument("--baseline", metavar="REV", help="the single-env and SimulatedArm.step rows of git revision REV "
                    "against this tree's, in one invocation (see the module docstring)")
    args = ap.parse_args(argv)
    if args.baseline:
        report = baseline(args)
        print(report, end="")
        if args.record:
            from flexarm.fileio import atomic_write_text

            BASELINE_RECORD.parent.mkdir(exist_ok=True)
            atomic_write_text(BASELINE_RECORD, "# benchmarks/bench_stepping.py --baseline: a dated record\n\n"
                              f"Written by `PYTHONPATH=src python3 benchmarks/bench_stepping.py --baseline {args.baseline} "
                              f"--repeat {args.repeat} --steps {args.steps} --record` (one measurement on a shared "
                              "machine: read the ratios).\n\n```text\n" + report + "```\n")
            print(f"\nrecorded in {BASELINE_RECORD}")
        return 0
    data = measure(args)
    print(render(data), end="")
    if args.record:
        from flexarm.fileio import atomic_write_text

        RECORD.parent.mkdir(exist_ok=True)
        atomic_write_text(RECORD, record_text(data))
        print(f"\nrecorded in {RECORD}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
