"""The Gymnasium environments (flexarm.envs): Gymnasium's own checker, registration, the vectorised environment
against the single one, terminations with a reason, clear errors for bad actions, seeded randomisation."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import flexarm.envs  # noqa: E402,F401 - registers the environments
from flexarm.envs.arm_env import ReachEnv, SettleEnv  # noqa: E402
from flexarm.envs.vector import ReachVectorEnv, SettleVectorEnv  # noqa: E402
from flexarm.errors import ParameterError  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning", "ignore::RuntimeWarning")
#: The subprocesses import this checkout's flexarm.
_ENV = {**os.environ, "PYTHONPATH": str(Path(flexarm.envs.__file__).parents[2])}


@pytest.mark.parametrize("env_id", ["flexarm/Reach-v0", "flexarm/Settle-v0"])
def test_gymnasium_check_env_passes(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id, horizon=0.05)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs) and info["tip_error"] > 0


def test_registered_through_the_entry_point_and_the_module_prefix():
    code = ("import gymnasium as gym; env = gym.make('flexarm.envs:flexarm/Reach-v0', horizon=0.01); "
            "print(type(env.unwrapped).__name__, gym.spec('flexarm/Reach-v0').vector_entry_point)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=_ENV)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["ReachEnv", "flexarm.envs.vector:ReachVectorEnv"]
    envs = gym.make_vec("flexarm/Settle-v0", num_envs=2, vectorization_mode="vector_entry_point", horizon=0.01)
    assert isinstance(envs, SettleVectorEnv) and envs.num_envs == 2


_NOISY = {"encoder_noise_r": 1e-4, "strain_noise": 1e-6, "strain_resolution": 1e-7}


@pytest.mark.parametrize("vector, single, scale, sensors, horizon, steps",
                         [(ReachVectorEnv, ReachEnv, 0.05, None, 0.06, 150), (SettleVectorEnv, SettleEnv, 1.0, None, 0.06, 150),
                          (ReachVectorEnv, ReachEnv, 1.0, _NOISY, 1.5, 420)])
def test_vector_env_steps_each_arm_as_the_single_env(vector, single, scale, sensors, horizon, steps):
    """Arms in one compiled call, with autoresets: every arm's trajectory, observations, rewards, ends and infos
    are the single environment's, bit for bit (the same compiled observation, flexarm.envs._batch_observe); with
    noisy and quantised sensors too (past a block of noise rows), under full-scale efforts that end episodes early
    (the arm's own driver)."""
    n = 3
    venv = vector(n, horizon=horizon, sensors=sensors)
    envs = [single(horizon=horizon, sensors=sensors) for _ in range(n)]
    vobs, _ = venv.reset(seed=10)
    np.testing.assert_array_equal(vobs, np.array([e.reset(seed=10 + i)[0] for i, e in enumerate(envs)]))
    rng = np.random.default_rng(1)
    autoreset = [False] * n
    ends = 0
    for _ in range(steps):  # two and a half episodes, or more than one ended by a failure
        actions = (rng.uniform(-1, 1, (n, 3)) * scale).astype(np.float32)
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(actions)
        for i, env in enumerate(envs):
            if autoreset[i]:  # (Gymnasium's next-step autoreset: the reset's info in the step's infos)
                obs, info = env.reset()
                rew, term, trunc = 0.0, False, False
            else:
                obs, rew, term, trunc, info = env.step(actions[i])
            autoreset[i] = term or trunc
            ends += term
            if term:  # the episode's end: where and why it stopped, the single environment's (time, state, message)
                varm = venv.envs[i].arm
                assert varm.records == env.arm.records and varm.records and varm.message == env.arm.message
                assert (varm.status, varm.t) == (env.arm.status, env.arm.t) and varm.status != "running"
                np.testing.assert_array_equal(varm.x, env.arm.x)
            np.testing.assert_array_equal(vobs[i], obs)
            assert (vrew[i], vterm[i], vtrunc[i]) == (rew, term, trunc)
            for key in ("t", "tip_error", "vibration", "reason", "status", "goal", "payload", "EI"):
                assert bool(vinfo.get("_" + key, np.zeros(n, bool))[i]) == (key in info), (key, info)  # key, _key
                if key in info:
                    np.testing.assert_array_equal(vinfo[key][i], info[key])
    assert venv._batch is not None and (ends > 0 or sensors is None)
    for i, env in enumerate(envs):
        venv._sync(i)
        np.testing.assert_array_equal(venv.envs[i].arm.x, env.arm.x)
        largest, at = venv.envs[i].arm.observe().validity["max_relative_deflection"], env.arm._largest[1]
        assert largest == env.arm._largest[0] and largest > 0  # the validity record
        assert venv.envs[i].arm._largest[1] == at


def test_the_vector_envs_returned_arrays_are_new_at_each_step():
    """Gymnasium's vector API: a step's observations, rewards, ends and info arrays (with their bool masks) are the
    caller's, never a buffer the next step writes (the compiled step keeps its own)."""
    venv = ReachVectorEnv(2, horizon=0.01)
    first = venv.reset(seed=0)[0]
    outs = [venv.step(np.zeros((2, 3), dtype=np.float32)) for _ in range(2)]
    (o1, r1, te1, tr1, i1), (o2, r2, te2, tr2, i2) = outs
    assert not np.shares_memory(first, o1)
    for a, b in ((o1, o2), (r1, r2), (te1, te2), (tr1, tr2), *((i1[k], i2[k]) for k in i1)):
        assert not np.shares_memory(a, b)
    assert sorted(i1) == ["_t", "_tip_error", "_vibration", "t", "tip_error", "vibration"]
    assert i1["_t"].dtype == bool and i1["_t"].all() and i1["t"].tolist() == [0.001, 0.001]
    assert venv.observation_space.contains(o2) and o2.dtype == np.float32


def test_an_arm_reset_through_call_steps_as_a_fresh_single_env():
    """``call("reset", ...)`` resets every arm's environment itself: the batch then steps the new runs (it kept
    stepping the old episode's arrays, at the old step count, before)."""
    venv = ReachVectorEnv(2, horizon=0.05)
    venv.reset(seed=0)
    for _ in range(5):
        venv.step(np.full((2, 3), 0.1, dtype=np.float32))
    venv.call("reset", seed=7)
    env = ReachEnv(horizon=0.05)
    env.reset(seed=7)
    for _ in range(5):
        a = np.full((2, 3), 0.2, dtype=np.float32)
        (vobs, vrew, _, _, vinfo), (obs, rew, _, _, info) = venv.step(a), env.step(a[0])
        np.testing.assert_array_equal(vobs, [obs, obs])
        assert vrew.tolist() == [rew, rew] and vinfo["t"].tolist() == [info["t"]] * 2
    assert venv.get_attr("_k") == (5, 5)


@pytest.mark.parametrize("fixed", [None, 1])
def test_the_simd_lanes_take_the_kernels_steps(fixed):
    """The lanes (flexarm.compiled.lanes: arms in SIMD lanes, each with its own steps) against every arm through
    the kernel (lanes=False), under full-scale random efforts (the arms' steps differ; terminations, autoresets,
    randomised payloads and truncations at a short horizon), in two threads, adaptive and with fixed steps: the
    same bits, arm by arm.  More arms than two pools' lanes, so lanes are refilled as arms finish their step, and
    the attempts with at most one block of lanes running (where a pool holds more than one block, 4 lanes with
    AVX2: the running lanes moved down into one block once no arm waits)."""
    from flexarm.compiled.lanes import LANES

    n, horizon = 2 * LANES + 1, 0.04
    venvs = [ReachVectorEnv(n, horizon=horizon, lanes=lanes, threads=threads, randomize={"payload": (0.0, 0.3)},
                            fixed_substeps=fixed)
             for lanes, threads in ((False, 1), (True, 1), (True, 2))]
    assert venvs[0]._lanes is None and venvs[1]._lanes is not None and venvs[2]._lanes.threads == 2
    outs = [v.reset(seed=3)[0] for v in venvs]
    rng = np.random.default_rng(5)
    ends = 0
    for _ in range(100):
        actions = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
        outs = [v.step(actions) for v in venvs]
        for out in outs[1:]:
            for a, b in zip(out[:4], outs[0][:4]):
                np.testing.assert_array_equal(a, b)
        ends += int(np.sum(outs[0][2] | outs[0][3]))
    for i in range(n):
        for v in venvs:
            v._sync(i)
        for v in venvs[1:]:
            np.testing.assert_array_equal(v.envs[i].arm.x, venvs[0].envs[i].arm.x)
            assert v.envs[i].arm.run.statistics() == venvs[0].envs[i].arm.run.statistics()
    stats = venvs[1]._lanes.stats  # [attempts, lane attempts, arms finished, arms declined]
    assert ends > n and stats[2] > 0.9 * 100 * n * 0.8, (ends, stats)
    occupancy = venvs[1]._lanes.occupancy  # the pool's attempts by running lanes: full ones, and the tails'
    block = venvs[1]._lanes.block
    # the block (the host's vector width) is part of the module's text, so of its digest: a host of the other kind
    # builds its own module, never this one's
    from pathlib import Path

    from flexarm.compiled.lanes import assemble, vector_block

    own = Path(venvs[1]._lanes.module.__file__)  # (compiled/lanes/lanes_<digest>.py)
    assert block == vector_block() and f"\nBLOCK = {block}\n" in own.read_text(encoding="utf-8")
    if fixed is None:
        eom = Path(venvs[1].envs[0].arm.plant.model.eom.__file__).read_text(encoding="utf-8")
        other, digest = assemble(eom, venvs[1]._lanes.structure, LANES, 12 - block)  # (4 <-> 8)
        assert f"\nBLOCK = {12 - block}\n" in other and digest not in own.name
        with pytest.raises(ValueError, match="multiple of the block"):
            assemble(eom, venvs[1]._lanes.structure, 12, 8)
    assert occupancy.sum() == stats[0] and occupancy[LANES] > 0 and occupancy[1 : min(block, LANES - 1) + 1].sum() > 0, occupancy
    for v in venvs:
        v.close()


def test_the_lanes_block_is_the_compilation_targets_vector_width():
    """Blocks of 8 lanes (one AVX-512 vector of float64) where numba compiles for AVX-512, of 4 (AVX2) elsewhere,
    NUMBA_CPU_NAME=generic (no optional feature) and NUMBA_ENABLE_AVX=0 included (the module's text, digest and
    cache key follow it: test_the_simd_lanes_take_the_kernels_steps)."""
    from flexarm.compiled.lanes import vector_block

    assert vector_block("znver5|+avx,+avx2,+avx512f,+fma") == 8
    assert vector_block("haswell|+avx,+avx2,-avx512f,+fma") == 4
    assert vector_block("generic|") == 4
    assert vector_block("znver5|+avx2,+avx512f|avx=0") == 4


def test_lane_options_get_a_clear_error():
    with pytest.raises(ParameterError, match="threads"):
        ReachVectorEnv(2, horizon=0.01, threads=0)
    with pytest.raises(ParameterError, match=r"lanes = 'no' is invalid: must be true or false"):
        ReachVectorEnv(2, horizon=0.01, lanes="no")


@pytest.mark.parametrize("env_class, noisy", [(ReachEnv, False), (SettleEnv, True)])
def test_the_fast_step_is_the_step_through_the_arm(env_class, noisy):
    """The single environment's fast step (one compiled call: held inputs, the kernel resumed, the end state;
    the arm's bookkeeping lazily) against every step through SimulatedArm.advance_held: observations, rewards,
    terminations, reasons, the arm's state and step statistics, bit for bit.  Full-scale random efforts stop
    the Reach arm (a singular mass matrix, r at r_min: the fast step puts the loop back, the arm's driver stops
    it) and autoreset it; Settle with noisy and quantized sensors."""
    sensors = {"encoder_noise_r": 1e-4, "strain_noise": 1e-6, "strain_resolution": 1e-7} if noisy else None
    fast, slow = env_class(horizon=0.5, sensors=sensors), env_class(horizon=0.5, sensors=sensors)
    slow._fast_step = lambda: None
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, (900, 3)).astype(np.float32)
    a, b = fast.reset(seed=4)[0], slow.reset(seed=4)[0]
    np.testing.assert_array_equal(a, b)
    assert fast._fast is not None and slow._fast is None
    ends = []
    for action in actions:
        one, two = fast.step(action), slow.step(action)
        np.testing.assert_array_equal(one[0], two[0])
        assert one[1:4] == two[1:4] and one[4].get("reason") == two[4].get("reason"), (one[1:], two[1:])
        if one[2] or one[3]:
            ends.append(one[4].get("status", "truncated"))
            np.testing.assert_array_equal(fast.arm.x, slow.arm.x)
            assert fast.arm.run.statistics() == slow.arm.run.statistics() and fast.arm.steps == slow.arm.steps
            np.testing.assert_array_equal(fast.reset()[0], slow.reset()[0])
    assert ends and (noisy or "failed" in ends), ends


def test_a_diverging_action_terminates_with_a_reason():
    env = ReachEnv()
    env.reset(seed=0)
    for k in range(2000):
        obs, reward, terminated, truncated, info = env.step(np.ones(3, dtype=np.float32))
        if terminated:
            break
    assert terminated and not truncated and info["reason"] and info["status"] in ("failed", "diverged")
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)


def test_truncated_at_the_horizon():
    env = SettleEnv(horizon=0.02)
    env.reset(seed=0)
    flags = [env.step(np.zeros(3, dtype=np.float32))[2:4] for _ in range(20)]
    assert flags[-1] == (False, True) and all(f == (False, False) for f in flags[:-1])


@pytest.mark.parametrize("bad, words", [
    (np.zeros(2, dtype=np.float32), "shape"), (np.array([0.0, np.nan, 0.0]), "not finite"),
    (np.array([np.inf, 0.0, 0.0], dtype=np.float32), "not finite"), (["a", "b", "c"], "real numbers"),
    (np.array([1j, 0, 0]), "real numbers"), (np.zeros((1, 3)), "shape"),
])
def test_bad_actions_get_a_clear_error(bad, words):
    env = ReachEnv(horizon=0.01)
    env.reset(seed=0)
    with pytest.raises(ParameterError, match=words):
        env.step(bad)
    venv = ReachVectorEnv(2, horizon=0.01)
    venv.reset(seed=0)
    with pytest.raises(ParameterError):
        venv.step(np.stack([bad, bad]) if np.ndim(bad) == 1 and not isinstance(bad, list) else bad)


@pytest.mark.parametrize("options, words", [
    (dict(dt=1e300, horizon=1e300), r"dt = 1e\+300 is out of range: must be > 0 s and finite and <= 1000000 s"),
    (dict(dt=1e-3, horizon=1e300), r"horizon = 1e\+300 is out of range: must be >= dt = 0.001 s and <= 1e\+06 s"),
    (dict(dt=1e-11, horizon=1e3), r"dt = 1e-11 is out of range: must be >= 2.2e-09 s with horizon = 1000 s"),
    (dict(dt=1e-12, horizon=1e-3), r"dt = 1e-12 is out of range: must be > 0 s and finite, >= 2.2e-12 s"),
    (dict(dt=0.0), r"dt = 0.0 is out of range"),
    # a dt past the task's horizon, the horizon not given: named "horizon = None is out of range"
    (dict(dt=10.0), r"^dt = 10.0 is out of range: must be <= horizon = 1.5 s \(the task's episode length; give "
                    r"horizon=\.\.\. for a longer one\)$"),
    # the reward's weights and the end stops' impact speed: a NaN, a negative or a tuple were taken (a tuple's
    # values read as unknown keys "[-1, 0]"; hard_stop_speed=-1 ended every episode at its first end-stop contact,
    # nan never)
    (dict(reward_weights=(-1, 0, 0)), r"^reward_weights = \(-1, 0, 0\) is invalid: must be a dict of the weights "
                                      r"tip, vibration, effort"),
    (dict(reward_weights={"tip": float("nan")}), r"^reward_weights\['tip'\] = nan is invalid: must be a finite "
                                                 r"number >= 0"),
    (dict(reward_weights={"effort": -0.1}), r"^reward_weights\['effort'\] = -0.1 is out of range: must be >= 0"),
    (dict(hard_stop_speed=-1.0), r"^hard_stop_speed = -1.0 is out of range: must be > 0 \(inf allowed\) \(end-stop "
                                 r"impact speed that ends the episode, m/s\)$"),
    (dict(hard_stop_speed=float("nan")), r"^hard_stop_speed = nan is invalid"),
    # channels as one text was read letter by letter ("rr": the encoder r twice), none an empty observation
    (dict(channels="rr"), r"^channels = 'rr' is invalid: must be a list of channel names, e.g. \['r', 'theta'\]"),
    (dict(channels=[]), r"^channels = \[\] is invalid: must name at least one sensor channel"),
    (dict(channels=["r", "theta", "r"]), r"^channels: 'r' is given twice"),
    # overrides as one text was applied letter by letter ("override 'a' is not of the form key=value")
    (dict(overrides="arm.EI=900"), r"^overrides = 'arm.EI=900' is invalid: must be a list of 'key=value' strings"),
    (dict(overrides={"arm.EI": 900}), r"^overrides = \{'arm.EI': 900\} is invalid: must be a list of 'key=value'"),
])
def test_the_control_step_and_horizon_are_bounded_as_the_arms(options, words):
    """The environments' dt and horizon: the stepped arm's bounds (flexarm.stepping.arm.check_time_step)."""
    with pytest.raises(ParameterError, match=words):
        ReachEnv(**options)


def test_randomised_parameters_are_seeded_and_keep_the_nominal_servo():
    env = SettleEnv(horizon=0.01, randomize={"payload": (0.5, 2.0), "EI": (800.0, 1400.0),
                                             "goal": {"theta": (0.2, 0.6)}, "initial": {"r": (0.9, 1.1)}})
    nominal = SettleEnv(horizon=0.01)
    nominal.reset(seed=0)
    draws = []
    for seed in (1, 1, 2):
        _, info = env.reset(seed=seed)
        draws.append((info["payload"], info["EI"], float(info["goal"][1]), float(env.arm.x[0])))
        assert env.arm.plant.arm.mp == info["payload"] and env.arm.plant.arm.EI == info["EI"]
        assert 0.9 <= env.arm.x[0] <= 1.1 and 0.2 <= info["goal"][1] <= 0.6
        # the servo inside keeps the gains designed on the nominal arm
        np.testing.assert_array_equal(env.arm.controller.D, nominal.arm.controller.D)
    assert draws[0] == draws[1] and draws[0] != draws[2]
    _, info = env.reset(seed=3, options={"payload": 1.25})
    assert info["payload"] == 1.25
    with pytest.raises(ParameterError, match="unknown"):
        env.reset(options={"mass": 1.0})


def test_a_refused_first_reset_leaves_the_environment_usable_without_gymnasiums_checker():
    """docs/stepping.md: a refused reset is flexarm's one-line error and the environment itself stays usable; made
    with ``disable_env_checker=True`` it steps after a valid reset (Gymnasium's checker wrapper, when a first
    reset raised, fails every later step with a TypeError of its own)."""
    import gymnasium as gym

    env = gym.make("flexarm/Reach-v0", config="fast", horizon=0.01, disable_env_checker=True)
    with pytest.raises(ParameterError, match=r"payload = -1\.0 is out of range: must be >= 0 \(arm\.mp: "):
        env.reset(options={"payload": -1.0})
    obs, _ = env.reset(seed=0)
    obs2, reward, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
    assert obs2.shape == obs.shape and np.isfinite(reward) and info["t"] == pytest.approx(1e-3)
    env.close()


def test_missing_gymnasium_names_the_extra():
    code = ("import sys; sys.modules['gymnasium'] = None\n"
            "try:\n    import flexarm.envs\nexcept Exception as exc:\n    print(type(exc).__name__, exc)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=_ENV)
    assert "MissingExtraError" in out.stdout and "flexarm[gym]" in out.stdout


def test_the_training_example_learns_on_a_tiny_budget(capsys):
    """examples/train_settle_cem.py end to end at 2 generations of 8 episodes of 1.5 s: the
    cross-entropy search raises the return above the servo's, and the recorded damped run has less residual
    tip vibration than the servo's in flexarm compare's terms (exit status 0)."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "examples" / "train_settle_cem.py"
    spec = importlib.util.spec_from_file_location("train_settle_cem", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    assert example.main(["--generations", "2", "--population", "8", "--horizon", "1.5"]) == 0
    out = capsys.readouterr().out
    returns = [float(v) for v in out.split("episode return")[1].split()[:2]]
    assert returns[1] > returns[0], out  # the damper's episode return above the servo's


def test_a_recorded_episode_gives_flexarm_compare_metrics():
    env = SettleEnv(horizon=0.05)
    env.reset(seed=0, options={"record": True})
    for _ in range(50):
        env.step(np.zeros(3, dtype=np.float32))
    result = env.arm.result(goal=env.goal)
    assert len(result.t) == 51 and result.t[-1] == pytest.approx(0.05)
    venv = SettleVectorEnv(2, horizon=0.05)
    with pytest.raises(ParameterError, match="single environment"):
        venv.reset(options={"record": True})


def test_noisy_episodes_are_a_function_of_the_seed():
    """With encoder and gauge noise: the same seed and actions give the same episode, bit for bit (also in the
    vector environment, whose noise rows are each arm's own); another seed other observations, the same arm."""
    noisy = {"encoder_noise_r": 1e-4, "strain_noise": 1e-6, "strain_resolution": 1e-7}  # (no sample_time needed)
    rng = np.random.default_rng(5)
    actions = (rng.uniform(-1, 1, (300, 3)) * 0.05).astype(np.float32)  # 300 steps: past a 256-row noise block

    def episode(env, seed):
        obs = [env.reset(seed=seed)[0]]
        obs += [env.step(a)[0] for a in actions]
        return np.array(obs), env.arm.x.copy()

    one, two = ReachEnv(sensors=noisy, horizon=0.5), ReachEnv(sensors=noisy, horizon=0.5)
    (o1, x1), (o2, x2), (o3, x3) = episode(one, 7), episode(two, 7), episode(one, 8)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(x1, x2)
    assert not np.array_equal(o1, o3)
    np.testing.assert_array_equal(x1, x3)  # the noise is in the observations only; the actions are the same
    venv = ReachVectorEnv(2, sensors=noisy, horizon=0.5)
    vobs = [venv.reset(seed=7)[0]]
    vobs += [venv.step(np.stack([a, a]))[0] for a in actions]
    vobs = np.array(vobs)
    np.testing.assert_allclose(vobs[:, 0], o1, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(vobs[:, 1], episode(two, 8)[0], rtol=1e-6, atol=1e-7)


def test_the_environments_tolerance_keeps_the_tip_within_its_stated_error():
    """The environments integrate at ENV_TOLERANCE by default, the scenario's tolerances one keyword away
    (tolerance=None), with error control either way; under full-scale random efforts the default's tip stays
    within 1e-7 m of the scenario-tolerance path (docs/stepping.md: the measured error of the default, ~2e-8 m
    over a whole episode against rtol = 1e-12), while taking fewer kernel steps."""
    from flexarm.envs.arm_env import ENV_TOLERANCE

    loose, tight = ReachEnv(horizon=0.15), ReachEnv(horizon=0.15, tolerance=None)
    assert (loose.arm.config.solver.rtol, loose.arm.config.solver.atol) == ENV_TOLERANCE == loose.tolerance
    assert (tight.arm.config.solver.rtol, tight.arm.config.solver.atol) == (1e-8, 3e-11)  # the scenario's
    actions = np.random.default_rng(5).uniform(-1, 1, (150, 3)).astype(np.float32)
    loose.reset(seed=0), tight.reset(seed=0)
    apart = []
    for a in actions:
        loose.step(a), tight.step(a)
        apart.append(np.linalg.norm(loose.arm.observe().tip - tight.arm.observe().tip))
    assert 0 < max(apart) < 1e-7, max(apart)
    assert loose.arm.run.statistics()["steps"] < tight.arm.run.statistics()["steps"]
    with pytest.raises(ParameterError, match="tolerance"):
        ReachEnv(tolerance=(1e-5,))
    with pytest.raises(ParameterError, match="rtol"):
        ReachEnv(tolerance=(2.0, 1e-8))


def test_an_environment_warns_once_of_its_configurations_warnings():
    """An environment built from a configuration with initial.theta = 30 (degrees typed for radians) says so as a
    UserWarning when it is made (what Gymnasium users read: gymnasium's own checks warn so), and
    ``env.arm.warnings`` keeps it typed; before, it said nothing."""
    with pytest.warns(UserWarning, match=r"initial\.theta = 30 rad is 4\.77 turns"):
        env = ReachEnv(overrides=["initial.theta=30"], horizon=0.01)
    assert [w.kind for w in env.arm.warnings] == ["angle_turns"]


def test_a_reach_environment_with_randomised_payloads_warns_of_nothing():
    """Reach drives the arm by efforts: no servo inside, so the design model that keeps Settle's servo designed
    on the nominal arm is not pinned (an arm driven by efforts would say a pinned design.arm_mp is not read, at
    every new payload); the payload is the arm's."""
    import warnings

    env = ReachEnv(horizon=0.01, randomize={"payload": (0.5, 2.0)})
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        _, info = env.reset(seed=1)
    assert env.arm.plant.arm.mp == info["payload"] != env.base_config.arm.mp
    assert env.arm.config.design == env.base_config.design
