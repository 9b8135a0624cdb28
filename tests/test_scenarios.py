"""Tests of flexarm.scenarios: the bundled report runs and loading user TOML files."""

from __future__ import annotations

from pathlib import Path

import pytest

from flexarm.motion import SpinUp
from flexarm.parameters import ParameterError, default_config
from flexarm.scenarios import list_scenarios, load_scenario, scenario_path


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in d.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and key != "motion":
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


def _differences(name: str) -> dict:
    base = _flatten(load_scenario("base").to_dict())
    other = _flatten(load_scenario(name).to_dict())
    assert set(base) == set(other)
    # [report] only says which report figures the plots reproduce; it changes no number
    return {k: other[k] for k in base
            if base[k] != other[k] and k not in ("name", "description") and not k.startswith("report.")}


#: The documented difference of each scenario from the base run.
EXPECTED = {
    "base": {},
    "rigid": {"modes.n": 0},
    "base-g0": {"arm.g": 0.0},
    "soft": {"arm.g": 0.0, "arm.EI": 17.04},
    "fast": {
        "arm.g": 0.0,
        "servo.omega_r": 20.0, "servo.omega_theta": 20.0, "servo.omega_phi": 40.0,
        "servo.ki_r": 1192.0, "servo.ki_theta": 692.0, "servo.ki_phi": 5537.0,
    },
    "two-mass": {"plant": "two-mass", "solver.output_step": 0.01},
    # the soft run with the report's integrator (errata C15)
    "soft-gear": {"arm.g": 0.0, "arm.EI": 17.04, "solver.method": "BDF", "solver.rtol": 1e-5, "solver.atol": 1e-5},
    # the base run with both beams flexible (case 1; its EI1 and n1 are pinned in the file at the defaults)
    "base-case1": {"model.case": 1},
    # the base run on the physical model (model.preset = 'physical'): the preset's choices, nothing else
    "base-physical": {"model.preset": "physical", "model.gravity_on_beam": "distributed",
                      "model.axial_gravity_sign": "physical", "model.distributed_load": False,
                      "axes.r.end_stop": "elastic", "solver.validity": "strict"},
}


def test_list_scenarios() -> None:
    assert list_scenarios() == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_scenario_loads_with_its_name_description_and_differences(name: str) -> None:
    config = load_scenario(name)
    assert config.name == name
    assert config.description
    assert _differences(name) == EXPECTED[name]
    text = scenario_path(name).read_text(encoding="utf-8")
    assert "Figure" in text  # each file cites the report figures it reproduces


def test_base_scenario_is_the_default_configuration() -> None:
    base = load_scenario("base")
    expected = {**default_config().to_dict(), "name": "base", "description": base.description}
    got = base.to_dict()
    assert got.pop("report")["fig_r"] == 12  # the base run's r plot is the report's Figure 12
    expected.pop("report")
    assert got == expected


def test_scenario_with_overrides() -> None:
    config = load_scenario("soft", ["g=9.81", "servo.omega_phi=12"])
    assert (config.arm.g, config.arm.EI, config.servo.omega_phi) == (9.81, 17.04, 12.0)
    assert config.name == "soft"


def test_unknown_scenario_lists_known_and_suggests() -> None:
    with pytest.raises(ParameterError) as info:
        load_scenario("sotf")
    message = str(info.value)
    assert "unknown scenario 'sotf'" in message
    assert "did you mean 'soft'?" in message
    for name in EXPECTED:
        assert name in message
    with pytest.raises(ParameterError, match="known scenarios"):
        scenario_path("nothing_like_it")


def test_user_toml_file_is_merged_over_the_defaults(tmp_path: Path) -> None:
    path = tmp_path / "spin.toml"
    path.write_text(
        'name = "spin"\n'
        "[arm]\n"
        "g = 0.0\n"
        "m2 = 1.0\n"
        "[axes]\n"
        'r = "free"\n'
        "[axes.phi]\n"
        'drive = "prescribed"\n'
        'motion = { profile = "spinup", final_rate = 6.0, duration = 15.0 }\n',
        encoding="utf-8",
    )
    for given in (path, str(path)):
        config = load_scenario(given, ["solver.t_end=20"])
        assert config.name == "spin"
        assert config.arm.g == 0.0 and config.arm.EI == 1121.9
        assert config.arm.rho == pytest.approx(1.0 / (0.000173 * 2.0))  # only m2 given
        assert config.axes.r.drive == "free"
        assert config.axes.phi.motion == SpinUp(final_rate=6.0, duration=15.0)
        assert config.solver.t_end == 20.0


def test_bad_key_in_user_file_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "typo.toml"
    path.write_text("[arm]\nEII = 17.04\n", encoding="utf-8")
    with pytest.raises(ParameterError) as info:
        load_scenario(path)
    assert str(info.value) == f"{path}: unknown parameter 'arm.EII'; did you mean 'arm.EI'?"


def test_bad_value_and_bad_toml_in_user_file_name_the_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[initial]\nr = 2.5\n", encoding="utf-8")
    with pytest.raises(ParameterError) as info:
        load_scenario(str(path))
    assert str(info.value).startswith(f"{path}: initial.r = 2.5 is out of range")
    path.write_text("[arm\ng = 0\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="invalid TOML") as info:
        load_scenario(path)
    assert str(path) in str(info.value)


def test_missing_user_file(tmp_path: Path) -> None:
    path = tmp_path / "absent.toml"
    with pytest.raises(ParameterError) as info:
        load_scenario(path)
    assert str(path) in str(info.value) and "not found" in str(info.value)


def test_a_changed_value_is_described_exactly_so_two_different_runs_never_read_the_same() -> None:
    """The description and caption of a run with overrides rounded a value to 6 digits (``format(x, 'g')``):
    ``omega_phi=8.000000001`` read "omega_phi = 8", the text of ``omega_phi=8``, while run.json kept the exact
    value.  The shortest text that reads back as the value is shown; a whole number stays plain; the folder
    name (the override as typed) is unchanged."""
    from flexarm.scenarios import load_variant

    texts = {}
    for value in ("9", "9.0", "8.000000001", "0.3", "1234567.5", "1e-05"):  # (the base's is 8)
        variant = load_variant("base", [f"servo.omega_phi={value}"])
        used = variant.config.servo.omega_phi
        shown = variant.config.description.rpartition("omega_phi = ")[2]
        assert float(shown) == used and variant.config.report.caption.endswith(f"omega_phi = {shown}")
        assert variant.config.name == f"base+omega_phi={value}"  # (the folder: as typed, as before)
        texts[value] = shown
    assert texts["9"] == texts["9.0"] == "9" and texts["0.3"] == "0.3" and texts["1e-05"] == "1e-05"
    assert texts["8.000000001"] == "8.000000001" and texts["1234567.5"] == "1234567.5"  # (were 8 and 1.23457e+06)
