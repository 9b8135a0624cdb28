"""State events (flexarm.events) on the reference path: located crossings, resets, modes, and the rules that
keep a hybrid run finite (simultaneous events, chattering, Zeno), proved on a test-only toy with a closed
form: a ball on a vertical axis bouncing on a floor with restitution e."""

import numpy as np
import pytest

from flexarm.controllers import ZeroInput
from flexarm.events import EventAction, LinearEvent, StateEvent
from flexarm.simulator import output_grid, simulate

G = 9.81
H0 = 1.0  # drop height, m
T1 = np.sqrt(2 * H0 / G)  # first impact, s
V1 = G * T1  # first impact speed, m/s
TIGHT = {"method": "DOP853", "rtol": 1e-11, "atol": 1e-13}


class Floor(StateEvent):
    """y falls through 0: v ← −e v (a rigid impact with restitution e); with a ``rest_speed`` (m/s), a slower
    impact puts the ball to rest (mode "rest", in which this event is inactive)."""

    kind = "impact"
    direction = -1

    def __init__(self, ball, e, rest_speed=None):
        self.ball, self.e, self.rest_speed = ball, e, rest_speed

    def witness(self, t, x):
        return 1.0 if self.ball.discrete_modes["contact"] == "rest" else x[0]

    def handle(self, t, x, context):
        speed = abs(x[1])
        x = x.copy()
        x[0] = 0.0  # onto the floor
        if self.rest_speed is not None and speed < self.rest_speed:  # comes to rest: a mode that changes the equations
            context.plant.discrete_modes["contact"] = "rest"
            x[1] = 0.0
            return EventAction(state=x, kind="rest", data={"impact_speed": speed})
        x[1] = self.e * speed
        return EventAction(state=x, data={"impact_speed": speed})


class Ball:
    """Test-only plant: y'' = −g in flight, y'' = 0 at rest (mode "rest"); one coordinate y (m)."""

    dof = 1
    n = 0
    checks_telescoping_geometry = False
    coordinate_labels = ("y",)
    coordinate_units = ("m",)
    rate_units = ("m/s",)
    input_names = ("F",)
    input_units = ("N",)
    axis_drives = ()  # (the Plant protocol's: no drive, so nothing the integration stops where an input is held)

    def __init__(self, e, rest_speed=None, extra_events=()):
        self.e, self.rest_speed = e, rest_speed
        self.discrete_modes = {"contact": "flight"}
        self._extra = list(extra_events)

    def state_derivative(self, t, q, qd, u):
        resting = self.discrete_modes["contact"] == "rest"
        return qd.copy(), np.array([0.0 if resting else -G + u[0]])

    def energies(self, q, qd):
        kinetic, gravity = 0.5 * qd[0] ** 2, G * q[0]
        return {"kinetic": kinetic, "gravity": gravity, "strain": 0.0, "total": kinetic + gravity}

    def events(self):
        return [Floor(self, self.e, self.rest_speed)] + self._extra


def _bounce_times(e, count):
    """Closed form: t_k = t_1 + Σ_{j=1}^{k-1} 2 e^j v_1 / g."""
    return T1 + np.concatenate([[0.0], np.cumsum(2 * e ** np.arange(1, count) * V1 / G)])


def _drop(ball, t_end, output_step=0.01, **kw):
    return simulate(ball, ZeroInput(1), [H0], [0.0], t_end=t_end, output_step=output_step, **{**TIGHT, **kw})


def test_bounce_times_speeds_and_energy_follow_the_closed_form():
    e = 0.8
    res = _drop(Ball(e), 3.0)
    assert res.ok
    impacts = [ev for ev in res.events if ev["kind"] == "impact"]
    times = np.array([ev["time"] for ev in impacts])
    want = _bounce_times(e, len(want_count := [t for t in _bounce_times(e, 40) if t <= 3.0]))
    assert len(impacts) == len(want_count) == 6
    np.testing.assert_allclose(times, want, atol=1e-9)
    speeds = np.array([ev["impact_speed"] for ev in impacts])
    np.testing.assert_allclose(speeds, V1 * e ** np.arange(len(impacts)), rtol=1e-9)
    # the kinetic energy changes by e² at each impact (the recorded states before and after)
    for ev in impacts:
        assert ev["state_after"][1] ** 2 == pytest.approx(e**2 * ev["state"][1] ** 2, rel=1e-12)
    # between impacts the integrated motion conserves energy, which drops by e² per impact
    E = res["energy_total"]
    phase = np.searchsorted(times, res.t)  # number of impacts before each sample
    for k in range(len(impacts) + 1):
        chosen = phase == k
        np.testing.assert_allclose(E[chosen], G * H0 * e ** (2 * k), rtol=1e-8)
    assert np.all(res["y"] >= -1e-9)  # never through the floor
    np.testing.assert_allclose(res.t, output_grid(3.0, 0.01))
    assert res.solver_stats["restarts"] == len(impacts)


def test_a_bounce_and_landing_inside_one_long_step_is_seen():
    """DOP853 integrates a parabola exactly, so its steps grow far beyond a flight of the ball; every
    landing is still found, in order, at the closed-form times."""
    e = 0.3  # Zeno time 0.8386 s
    res = _drop(Ball(e), 0.83, output_step=0.83)
    assert res.ok
    times = np.array([ev["time"] for ev in res.events if ev["kind"] == "impact"])
    want = [t for t in _bounce_times(e, 12) if t <= 0.83]
    assert len(want) == 4
    np.testing.assert_allclose(times, want, atol=1e-9)
    # one step per flight after the first: each rebound, its flight and the landing lie in one step
    assert res.solver_stats["steps"] <= len(want) + 5


def test_zeno_bouncing_stops_at_the_accumulation_time():
    e = 0.5
    t_zeno = T1 + 2 * e * V1 / (G * (1 - e))
    res = _drop(Ball(e), 3.0)
    assert res.status == "failed" and res.solver_stats["stop_reason"] == "zeno"
    assert res.events[-1]["kind"] == "zeno" and "Zeno" in res.message
    assert res.events[-1]["time"] == pytest.approx(t_zeno, abs=1e-6)
    assert res.t[-1] <= t_zeno + 1e-6 and np.all(res["y"] >= -1e-9)


def test_a_handler_switches_a_mode_that_changes_the_equations_and_the_run_records_it():
    """Below a rebound speed the ball comes to rest (mode "rest": y'' = 0): the run then completes."""
    e, rest_speed = 0.5, 0.5
    res = _drop(Ball(e, rest_speed=rest_speed), 3.0)
    assert res.ok
    kinds = [ev["kind"] for ev in res.events]
    n = int(np.ceil(np.log(rest_speed / V1) / np.log(e)))  # impacts with a speed >= rest_speed
    assert kinds == ["impact"] * n + ["rest"]
    t_rest = res.events[-1]["time"]
    assert t_rest == pytest.approx(_bounce_times(e, n + 1)[-1], abs=1e-9)
    after = res.t > t_rest
    assert np.all(res["y"][after] == 0.0) and np.all(res["y_dot"][after] == 0.0)
    assert res.events[-1]["modes"] == {"plant": {"contact": "rest"}}
    history = res.metadata["modes"]
    assert history[0] == {"time": 0.0, "plant": {"contact": "flight"}}
    assert history[-1] == {"time": t_rest, "plant": {"contact": "rest"}}


def test_simultaneous_events_are_handled_in_declared_order_on_the_updated_state():
    seen = []

    def probe(t, x, context):
        seen.append(("probe", t, x[1]))

    probe_event = LinearEvent("probe", [1.0, 0.0], 0.0, direction=-1, handler=probe)
    res = _drop(Ball(0.8, extra_events=[probe_event]), 0.5)
    impacts = [ev for ev in res.events if ev["kind"] == "impact"]
    probes = [ev for ev in res.events if ev["kind"] == "probe"]
    assert len(impacts) == len(probes) == 1
    # same instant, the plant's floor first (declared first), the probe sees the velocity after the reset
    assert probes[0]["time"] == impacts[0]["time"]
    assert res.events.index(impacts[0]) < res.events.index(probes[0])
    assert seen[0][2] == pytest.approx(0.8 * V1, rel=1e-9)


def test_min_interval_suppresses_chattering():
    """A witness that changes sign every 10 ms, with min_interval = 0.105 s: handled at most that often."""
    chatter = LinearEvent("chatter", [0.0, 0.0], 0.0, direction=0)
    chatter.witness = lambda t, x: np.sin(2 * np.pi * 50.0 * t + 0.3)
    chatter.min_interval = 0.105
    res = _drop(Ball(0.8, extra_events=[chatter]), 0.4, max_step=1e-3)
    times = np.array([ev["time"] for ev in res.events if ev["kind"] == "chatter"])
    # zeros every 10 ms from 9.05 ms: handled the 1st, 12th, 23rd and 34th of the 40
    np.testing.assert_allclose(times, (np.pi - 0.3) / (100 * np.pi) + 0.01 * np.array([0, 11, 22, 33]), atol=1e-9)
    assert res.solver_stats["suppressed_events"] == 40 - 4
    np.testing.assert_allclose(np.sin(2 * np.pi * 50.0 * times + 0.3), 0.0, atol=1e-9)


def test_a_stopping_handler_ends_the_run_at_the_crossing_with_the_samples_so_far():
    def stop(t, x, context):
        return EventAction(stop=True, message=f"y reached 0.5 m at t = {t:.6g} s")

    half = LinearEvent("half_height", [1.0, 0.0], 0.5, direction=-1, handler=stop)
    res = _drop(Ball(0.8, extra_events=[half]), 1.0)
    t_half = np.sqrt(2 * 0.5 / G)
    assert res.status == "failed" and res.solver_stats["stop_reason"] == "half_height"
    assert res.events[-1]["time"] == pytest.approx(t_half, abs=1e-10)
    assert res.events[-1]["state"][0] == pytest.approx(0.5, abs=1e-9)
    assert res.t[-1] <= t_half < res.t[-1] + 0.01
