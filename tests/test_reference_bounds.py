"""The r reference is checked against the arm, by one function for the configuration's reference and a stepped
arm's held one (RunConfig.check_reference_r): r is the protruding length of beam 2, so a goal at or below
solver.r_min (where every run stops) or beyond arm.L2 (beam 2 out of beam 1) is refused naming the range; a
goal beyond the end stops' stroke stays a run (the physical base run's), warned of."""

import math

import pytest

from flexarm.cli import main
from flexarm.errors import ParameterError
from flexarm.scenarios import load_scenario
from cli_checks import one_line_error


@pytest.mark.parametrize("value", ["-1", "0", "5", "1e300", "0.1"])
def test_an_r_reference_outside_the_beam_model_is_one_line_and_exit_2(capsys, value):
    # 0.1 m: positive, but below the protruding length at which the run stops (10·sqrt(A2) = 0.13 m)
    r_min = 10 * math.sqrt(load_scenario("base").arm.A2)
    one_line_error(capsys, main(["config", "base", "--set", f"reference.r={value}"]),
                   f"reference.r = {float(value)!r} is out of range: must be > solver.r_min = {r_min:.6g} m ('auto': "
                   "10·sqrt(arm.A2)) and <= arm.L2 = 2 m")


def test_the_range_is_the_model_s_from_solver_r_min_to_L2():
    base = load_scenario("base")
    assert base.reference.r == base.arm.L2 == 2.0  # the report's goal is the range's upper end, inside it
    assert base.reference_r_range() == (10 * math.sqrt(base.arm.A2), base.arm.L2)
    # a shorter arm or a larger solver.r_min moves the range; the message gives the numbers it was checked with
    with pytest.raises(ParameterError, match=r"^reference.r = 2.0 is out of range: .* <= arm.L2 = 1.5 m"):
        load_scenario("base", ["arm.L2=1.5"])
    assert load_scenario("base", ["arm.L2=1.5", "reference.r=1.5"]).reference.r == 1.5
    with pytest.raises(ParameterError, match=r"^reference.r = 0.5 is out of range: must be > solver.r_min = 0.5 m "
                                             r"and <= arm.L2 = 2 m"):
        load_scenario("base", ["solver.r_min=0.5", "reference.r=0.5"])
    # the two-mass model has no telescoping r: its reference.r is not the arm's
    assert load_scenario("two-mass", ["reference.r=-1"]).reference.r == -1.0


def test_a_reference_beyond_the_stroke_stays_a_run_of_the_physical_model():
    """base-physical asks for r = L2 = 2 m beyond its stroke's 1.9 m on purpose (the report's reference on the
    physical model): accepted, and a run of it warns (reference_beyond_stroke, tests/test_sampling_warnings.py)."""
    physical = load_scenario("base-physical")
    lo, hi = physical.stroke()
    assert physical.reference.r > hi and physical.reference_r_range()[1] == physical.arm.L2
    below = load_scenario("base-physical", ["reference.r=0.15"])  # below the stroke's 0.2 m, above r_min
    assert below.reference.r < lo


@pytest.fixture(scope="module")
def held_arm():
    import flexarm

    return flexarm.SimulatedArm("fast", inputs="reference")


@pytest.mark.parametrize("r", [-1.0, 0.05, 2.5])
def test_a_held_r_reference_gets_the_configuration_s_check_word_for_word(held_arm, r):
    import numpy as np

    held_arm.reset()
    config = held_arm.config
    with pytest.raises(ParameterError) as expected:
        config.check_reference_r(r)
    for inputs in (np.array([r, 0.5, 0.5]), [r, 0.5, 0.5]):  # the fast check of a float array, and a list
        with pytest.raises(ParameterError) as caught:
            held_arm.step(inputs, 1e-3)
        assert str(caught.value) == str(expected.value).replace(
            "reference.r", "inputs ref_r (the held r reference)", 1)
    assert held_arm.t == 0.0  # refused before anything moved
    held_arm.step(np.array([1.5, 0.5, 0.5]), 1e-3)  # within the range
    assert held_arm.t == pytest.approx(1e-3)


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


def test_a_table_reference_whose_r_leaves_the_range_is_refused_before_the_run(tmp_path, capsys):
    """Each r of a table profile is an r reference: a dip to 0.05 m (below solver.r_min) on the way to the goal
    stopped the run when r got there."""
    table = tmp_path / "dip.csv"
    table.write_text("t,r\n0,1.0\n0.5,0.05\n1,2.0\n")
    line = one_line_error(capsys, main(["run", "base", "--set", "reference.profile_r=table", "--set",
                                        f"reference.table={table}", "--set", "solver.t_end=0.05", "--no-figures",
                                        "--out", str(tmp_path / "o")]),
                          "reference.table's r at t = 0.5 s = 0.05 is out of range: must be > solver.r_min")
    assert not (tmp_path / "o").exists(), line
    table.write_text("t,r\n0,1.0\n0.5,1.5\n1,2.0\n")  # within the range: it runs
    assert main(["run", "base", "--set", "reference.profile_r=table", "--set", f"reference.table={table}", "--set",
                 "solver.t_end=0.05", "--no-figures", "--quiet", "--out", str(tmp_path / "o")]) == 0
