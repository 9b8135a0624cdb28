"""The r reference against the arm (RunConfig.reference_r_range: solver.r_min < r <= arm.L2): r is the
protruding length of beam 2, so a reference at or below solver.r_min (where every run stops) or beyond arm.L2
(beam 2 out of beam 1) is a command the arm moves towards until the model's validity ends — a run that stops
with what it computed and says when and why (exit 3), warned of beforehand (reference_outside_model), configured
or held; a goal that must be reached (an environment's) is refused; a goal beyond the end stops' stroke stays a
run (the physical base run's), warned of."""

import math

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.errors import ParameterError
from flexarm.scenarios import load_scenario


def test_an_r_reference_below_r_min_is_a_run_that_stops_there_and_says_why(tmp_path, capsys):
    # (a user's "retract fully": r moves in and the run stops where the beam model ends, keeping the motion)
    out = tmp_path / "o"
    assert main(["run", "base", "--set", "reference.r=-1", "--set", "solver.t_end=1", "--no-figures",
                 "--out", str(out)]) == 3
    said = capsys.readouterr()
    err = said.out + said.err
    r_min = 10 * math.sqrt(load_scenario("base").arm.A2)
    assert f"reference.r = -1.0 m is at or below solver.r_min = {r_min:.6g} m" in err
    assert "protruding length r reached solver.r_min" in err
    import json

    record = json.loads((out / "run.json").read_text())
    assert record["warning_kinds"][0] == "reference_outside_model"
    assert (out / "timeseries.csv").exists()  # what it computed is kept


@pytest.mark.parametrize("value, needle", [("-1", "is at or below solver.r_min"), ("0.1", "is at or below"),
                                           ("5", "lies beyond arm.L2 = 2 m"), ("1e300", "lies beyond arm.L2")])
def test_the_note_of_an_r_reference_outside_the_model_names_its_end(value, needle):
    config = load_scenario("base", [f"reference.r={value}"])  # a valid configuration
    assert needle in config.reference_r_note(config.reference.r)
    assert config.reference_r_note(1.5) == config.reference_r_note(2.0) == ""  # inside: no word


def test_the_range_is_the_model_s_from_solver_r_min_to_L2():
    base = load_scenario("base")
    assert base.reference.r == base.arm.L2 == 2.0  # the report's goal is the range's upper end, inside it
    assert base.reference_r_range() == (10 * math.sqrt(base.arm.A2), base.arm.L2)
    # a shorter arm or a larger solver.r_min moves the range; the goals' refusal gives the numbers
    with pytest.raises(ParameterError, match=r"^goal = 2.0 is out of range: .* <= arm.L2 = 1.5 m"):
        load_scenario("base", ["arm.L2=1.5", "initial.r=1"]).check_reference_r(2.0, "goal")
    with pytest.raises(ParameterError, match=r"^goal = 0.5 is out of range: must be > solver.r_min = 0.5 m "
                                             r"and <= arm.L2 = 2 m"):
        load_scenario("base", ["solver.r_min=0.5"]).check_reference_r(0.5, "goal")
    # the two-mass model has no telescoping r: its reference.r is not the arm's
    assert load_scenario("two-mass", ["reference.r=-1"]).reference.r == -1.0


@pytest.mark.parametrize("r", [2.5, 0.05])
def test_a_stepped_arms_goal_out_of_range_is_refused_as_a_goal_not_as_a_start(r):
    # (it was refused by the start's check first, whose reason, "a run started at or below solver.r_min stops at
    # once", is not a goal's: a goal beyond L2 is no start below r_min)
    from flexarm import SimulatedArm

    arm = SimulatedArm("fast", inputs="efforts")
    with pytest.raises(ParameterError) as refused:
        arm.check_r(r, "goal[0] (r)", goal=True)
    said = str(refused.value)
    assert said.startswith(f"goal[0] (r) = {r} is out of range") and "the r goal" in said
    assert "run started" not in said
    with pytest.raises(ParameterError, match="a run started at or below solver.r_min"):  # a start: the start's
        arm.check_r(r, "state[0] (r)")


def test_a_reference_beyond_the_stroke_stays_a_run_of_the_physical_model():
    """base-physical asks for r = L2 = 2 m beyond its stroke's 1.9 m on purpose (the report's reference on the
    physical model): accepted, and a run of it warns (reference_beyond_stroke, tests/test_sampling_warnings.py)."""
    physical = load_scenario("base-physical")
    lo, hi = physical.stroke()
    assert physical.reference.r > hi and physical.reference_r_range()[1] == physical.arm.L2
    assert physical.reference_r_note(physical.reference.r) == ""  # within what the model follows
    below = load_scenario("base-physical", ["reference.r=0.15"])  # below the stroke's 0.2 m, above r_min
    assert below.reference.r < lo


@pytest.fixture(scope="module")
def held_arm():
    import flexarm

    return flexarm.SimulatedArm("fast", inputs="reference")


@pytest.mark.parametrize("r", [-1.0, 0.05, 2.5])
def test_a_held_r_reference_outside_the_model_is_warned_of_as_the_configuration_s(held_arm, r):
    import warnings

    held_arm.reset(record=True)
    said = held_arm.config.reference_r_note(r, "inputs ref_r")
    assert said  # outside the range
    # the fast check of a float array, then a list: once per held value, the second step holding it says nothing
    for inputs, expected in ((np.array([r, 0.5, 0.5]), [said]), ([r, 0.5, 0.5], [])):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            held_arm.step(inputs, 1e-3)
        assert [str(w.message) for w in caught] == expected
    assert held_arm.t == pytest.approx(2e-3)  # it moved: a command, not an input error
    assert [w.kind for w in held_arm.result().warning_records() if "ref_r" in w.text] == ["reference_outside_model"]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        held_arm.step(np.array([1.5, 0.5, 0.5]), 1e-3)  # within the range: no word
    assert not caught


def test_a_held_angle_beyond_one_turn_is_warned_of_once(held_arm):
    import warnings

    import numpy as np

    held_arm.reset(record=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(2):
            held_arm.step(np.array([1.5, 30.0, 0.5]), 1e-3)  # degrees typed for radians: a valid reference
    assert [str(w.message) for w in caught] == [
        "inputs ref_theta = 30 rad is 4.77 turns; angles are in radians (30° = 0.5236 rad)"]
    assert [w.kind for w in held_arm.result().warning_records() if "ref_theta" in w.text] == ["angle_turns"]


def test_reset_to_a_state_beyond_one_turn_warns_as_the_configuration_does(held_arm):
    """initial.theta = 1e300 warns (angle_turns); reset(state=) with θ = 1e300 said nothing."""
    import warnings

    import numpy as np

    from flexarm.runner import angle_warnings

    [said] = angle_warnings(load_scenario("fast", ["initial.theta=1e300"]))
    x = held_arm._x_config[: 2 * held_arm.dof].copy()
    x[1] = 1e300
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        held_arm.reset(state=x, record=True)
    assert [str(w.message) for w in caught] == [said.text.replace("initial.theta", "state[1] (theta)")]
    assert [w.kind for w in held_arm.result().warning_records() if "state[1]" in w.text] == ["angle_turns"]
    x[1] = 1.0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        held_arm.reset(state=x)
    assert not caught  # within a turn: no word
