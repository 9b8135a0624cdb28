"""Tests of flexarm.parameters: defaults, validation messages, m2/rho rule, overrides, round trip."""

from __future__ import annotations

import json
import math
import sys
from dataclasses import fields

import pytest

from flexarm.motion import Constant, SpinUp
from flexarm.parameters import (
    PARAMETER_DOCS,
    ArmParameters,
    AxisDrive,
    InitialState,
    ParameterError,
    RunConfig,
    SolverSettings,
    apply_overrides,
    config_from_dict,
    default_config,
    load_config,
    parameter_table_markdown,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


# --------------------------------------------------------------------------- defaults


def test_defaults_are_the_reports_standard_set() -> None:
    c = default_config()
    a = c.arm
    assert (a.m1, a.mp, a.A2, a.L1, a.L2, a.rho, a.EI, a.g) == (0.465, 0.07, 0.000173, 0.361, 2.0, 2707.0, 1121.9, 9.81)
    # The report prints m2 = 0.9366; it is rho·A2·L2 = 0.936622, stored exactly.
    assert a.m2 == pytest.approx(0.9366, rel=1e-4)
    assert a.m2 == 2707.0 * 0.000173 * 2.0
    assert a.mass_per_length == pytest.approx(2707.0 * 0.000173)
    assert (c.modes.n, c.modes.quadrature_points) == (2, 40)
    m = c.model
    assert (m.gravity_on_beam, m.axial_stiffening, m.axial_gravity_sign, m.distributed_load) == (
        "lumped", True, "report", True)
    assert (c.axes.r.drive, c.axes.theta.drive, c.axes.phi.drive) == ("leadscrew", "leadscrew", "free")
    assert c.axes.r.lock_threshold == 0.0 and c.axes.phi.motion is None
    i = c.initial
    assert (i.r, i.theta, i.phi, i.r_dot, i.theta_dot, i.phi_dot) == (1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert i.q1 == i.q2 == i.q1_dot == i.q2_dot == ()
    assert (c.reference.r, c.reference.theta, c.reference.phi) == (2.0, 0.5, 0.5)
    s = c.servo
    assert (s.omega_r, s.omega_theta, s.omega_phi) == (4.0, 4.0, 8.0)
    assert (s.zeta_r, s.zeta_theta, s.zeta_phi) == (1.0, 1.0, 1.0)
    assert (s.ki_r, s.ki_theta, s.ki_phi) == (8.8, 5.8, 44.2)
    assert (s.ki_rule, s.linearization_r) == ("given", 1.0)
    assert (s.proportional_on_r, s.proportional_on_theta, s.proportional_on_phi) == ("error", "state", "state")
    v = c.solver
    assert (v.method, v.rtol, v.atol, v.t_end, v.output_step) == ("DOP853", 1e-8, 3e-11, 10.0, 0.05)
    assert v.max_step == math.inf and v.first_step is None and v.strict_geometry is False
    assert (c.name, c.description) == ("custom", "")


def test_servo_for_axis_and_modal_helper() -> None:
    c = default_config()
    assert c.servo.for_axis("phi") == {"omega": 8.0, "zeta": 1.0, "ki": 44.2, "proportional_on": "state",
                                       "rate_on": "state"}
    assert c.initial.modal("q1", 2) == (0.0, 0.0)
    assert c.motion_for("phi") == Constant(0.0)


# --------------------------------------------------------------------------- ranges

BAD_VALUES = [
    ("arm.m1", -0.1, ">= 0", "kg"),
    ("arm.mp", -0.01, ">= 0", "kg"),
    ("arm.L1", -0.5, ">= 0", "m"),
    ("arm.EI", 0.0, "> 0", "N·m²"),
    ("arm.EI", -1.0, "> 0", "N·m²"),
    ("arm.A2", 0.0, "> 0", "m²"),
    ("arm.A2", -1e-4, "> 0", "m²"),
    ("arm.rho", 0.0, "> 0", "kg/m³"),
    ("arm.rho", -2707.0, "> 0", "kg/m³"),
    ("arm.L2", 0.0, "> 0", "m"),
    ("arm.L2", -2.0, "> 0", "m"),
    ("arm.g", -9.81, ">= 0", "m/s²"),
    ("initial.r", 0.0, "> 0 and <= arm.L2", "m"),
    ("initial.r", 2.5, "> solver.r_min = 0.131529 m ('auto': 10·sqrt(arm.A2)) and <= arm.L2 = 2", "m"),
    ("servo.zeta_r", -0.1, ">= 0", ""),
    ("servo.zeta_phi", -1.0, ">= 0", ""),
    ("servo.omega_theta", 0.0, "> 0", "rad/s"),
    ("servo.ki_phi", -1.0, ">= 0", "N·m/(rad·s)"),
    ("servo.linearization_r", 0.0, "> 0", "m"),
    ("arm.EI", float("nan"), "a finite number > 0", "N·m²"),
    ("arm.m1", float("inf"), "a finite number >= 0", "kg"),
    ("initial.theta", float("nan"), "a finite number", "rad"),
    ("arm.EI", "stiff", "a finite number > 0", "N·m²"),
    ("arm.g", True, "a finite number >= 0", "m/s²"),
    ("solver.rtol", 1.0, ">= 1e-13 and < 1", ""),
    ("solver.rtol", 1e-20, ">= 1e-13 and < 1", ""),
    ("solver.atol", 0.0, "> 0", ""),
    ("solver.t_end", -1.0, "> 0", "s"),
    ("solver.output_step", 20.0, "<= solver.t_end = 10", "s"),
    ("solver.max_step", 0.0, "> 0 (inf allowed)", "s"),
    ("solver.first_step", -1e-3, "> 0", "s"),
    ("modes.n", -1, "an integer >= 0", ""),
    ("modes.n", 2.0, "an integer >= 0", ""),
    ("modes.quadrature_points", 1, "an integer >= 2", ""),
    ("axes.r.lock_threshold", -1.0, ">= 0", "N"),
    ("axes.theta.lock_threshold", -1.0, ">= 0", "N·m"),
    ("axes.phi.drive", "motor", "one of 'leadscrew', 'free', 'prescribed'", ""),
    ("model.gravity_on_beam", "smeared", "one of 'lumped', 'distributed'", ""),
    ("model.axial_stiffening", "true", "true or false", ""),
    ("model.axial_gravity_sign", "up", "one of 'report', 'physical'", ""),
    ("servo.ki_rule", "magic", "one of 'given', 'breakaway'", ""),
    ("servo.proportional_on_r", "both", "one of 'error', 'state'", ""),
    ("solver.method", "euler", "one of 'LSODA'", ""),
    ("solver.strict_geometry", 1, "true or false", ""),
    ("initial.q1", [0.01], "modes.n = 2 entries", "m"),
    ("initial.q2_dot", [0.0, 0.0, 0.0], "modes.n = 2 entries", "m/s"),
    ("initial.q1", "0.01", "a list of finite numbers", "m"),
    ("name", 3, "a plain folder name", ""),
]


def _nest(dotted: str, value):
    parts = dotted.split(".")
    out = value
    for part in reversed(parts):
        out = {part: out}
    return out


@pytest.mark.parametrize(("name", "value", "rng", "unit"), BAD_VALUES,
                         ids=[f"{n}={v!r}" for n, v, _, _ in BAD_VALUES])
def test_bad_value_is_rejected_with_name_value_and_range(name, value, rng, unit) -> None:
    with pytest.raises(ParameterError) as info:
        config_from_dict(_nest(name, value))
    message = str(info.value)
    assert f"{name} = {value!r} " in message
    assert rng in message
    if unit:
        assert f"{unit})" in message
    assert type(info.value) is ParameterError


def test_bad_list_element_is_named_by_index() -> None:
    with pytest.raises(ParameterError) as info:
        config_from_dict({"initial": {"q1": [0.0, float("nan")]}})
    assert str(info.value).startswith("initial.q1[1] = nan is invalid: must be a finite number (")
    assert str(info.value).endswith(", m)")


def test_message_format_matches_the_documented_example() -> None:
    with pytest.raises(ParameterError) as info:
        config_from_dict({"arm": {"EI": -1.0}})
    assert str(info.value) == "arm.EI = -1.0 is out of range: must be > 0 (flexural rigidity of beam 2, N·m²)"


def test_direct_construction_is_validated_too() -> None:
    with pytest.raises(ParameterError, match=r"arm\.EI = -1 is out of range"):
        ArmParameters(EI=-1)
    with pytest.raises(ParameterError, match=r"solver\.method = 'euler'"):
        SolverSettings(method="euler")
    with pytest.raises(ParameterError, match=r"lock_threshold = -1\.0"):
        AxisDrive("leadscrew", lock_threshold=-1.0)
    with pytest.raises(ParameterError,
                       match=r"initial\.r = 3\.0 is out of range: must be > solver\.r_min = 0\.131529 m .* <= arm\.L2 = 2 m"):
        RunConfig(initial=InitialState(r=3.0))


@pytest.mark.parametrize(("data", "check"), [
    ({"arm": {"mp": 0.0}}, lambda c: c.arm.mp == 0.0),
    ({"arm": {"L1": 0}}, lambda c: c.arm.L1 == 0.0 and isinstance(c.arm.L1, float)),
    ({"arm": {"g": 0}}, lambda c: c.arm.g == 0.0),
    ({"modes": {"n": 0}}, lambda c: c.modes.n == 0),
    ({"initial": {"r": 2.0}}, lambda c: c.initial.r == 2.0),  # r = L2 is inside (0, L2]
    ({"servo": {"zeta_theta": 0.0}}, lambda c: c.servo.zeta_theta == 0.0),
    ({"initial": {"q1": [0.01, 0], "q2_dot": (0, 0)}}, lambda c: c.initial.q1 == (0.01, 0.0)),
    ({"solver": {"method": "bdf"}}, lambda c: c.solver.method == "BDF"),
    ({"solver": {"method": "radau"}}, lambda c: c.solver.method == "Radau"),
    ({"solver": {"max_step": "inf", "first_step": 1e-4}}, lambda c: c.solver.first_step == 1e-4),
    ({"solver": {"first_step": "auto"}}, lambda c: c.solver.first_step is None),
])
def test_edge_values_are_accepted(data, check) -> None:
    assert check(config_from_dict(data))


# --------------------------------------------------------------------------- m2 / rho


def test_only_m2_given_derives_rho() -> None:
    c = config_from_dict({"arm": {"m2": 1.2}})
    assert c.arm.rho == pytest.approx(1.2 / (0.000173 * 2.0))
    assert c.arm.m2 == pytest.approx(1.2, rel=1e-15)


def test_only_rho_given_derives_m2() -> None:
    c = config_from_dict({"arm": {"rho": 7800.0}})
    assert c.arm.m2 == pytest.approx(7800.0 * 0.000173 * 2.0)


def test_inconsistent_m2_and_rho_are_rejected() -> None:
    with pytest.raises(ParameterError) as info:
        config_from_dict({"arm": {"m2": 1.2, "rho": 2707.0}})
    assert str(info.value) == (
        "arm.m2 = 1.2 is inconsistent with arm.rho·arm.A2·arm.L2 = 0.936622 kg "
        "(relative tolerance 1e-3): give one of them"
    )


def test_consistent_m2_and_rho_are_accepted_and_m2_is_made_exact() -> None:
    c = config_from_dict({"arm": {"m2": 0.9366, "rho": 2707.0}})
    assert c.arm.m2 == 2707.0 * 0.000173 * 2.0
    with pytest.raises(ParameterError, match="inconsistent"):
        ArmParameters(m2=0.94)  # 3.6e-3 off the default rho


def test_changing_geometry_keeps_rho_and_rederives_m2() -> None:
    c = config_from_dict({"arm": {"L2": 1.5}, "initial": {"r": 1.0}, "reference": {"r": 1.5}})
    assert c.arm.rho == 2707.0
    assert c.arm.m2 == pytest.approx(2707.0 * 0.000173 * 1.5)
    c = apply_overrides(default_config(), ["arm.A2=2e-4"])
    assert c.arm.rho == 2707.0 and c.arm.m2 == pytest.approx(2707.0 * 2e-4 * 2.0)


def test_overriding_m2_or_rho_alone_rederives_the_other() -> None:
    c = apply_overrides(default_config(), ["arm.m2=1.2"])
    assert c.arm.rho == pytest.approx(1.2 / (0.000173 * 2.0))
    c2 = apply_overrides(c, ["rho=2707"])
    assert c2.arm.m2 == pytest.approx(0.936622)
    with pytest.raises(ParameterError, match="inconsistent"):
        apply_overrides(default_config(), ["arm.m2=1.2", "arm.rho=2707"])


# --------------------------------------------------------------------------- unknown keys


@pytest.mark.parametrize(("data", "expected"), [
    ({"arm": {"EII": 1.0}}, "unknown parameter 'arm.EII'; did you mean 'arm.EI'?"),
    ({"arm": {"ei": 1.0}}, "unknown parameter 'arm.ei'; did you mean 'arm.EI'?"),
    ({"servo": {"omega_ph": 1.0}}, "unknown parameter 'servo.omega_ph'; did you mean 'servo.omega_phi'?"),
    ({"axes": {"phi": {"drve": "free"}}}, "did you mean 'axes.phi.drive'?"),
    ({"axes": {"psi": "free"}}, "unknown parameter 'axes.psi'; did you mean 'axes.phi'?"),
    ({"solvr": {}}, "unknown parameter 'solvr'; did you mean 'solver'?"),
])
def test_unknown_key_suggests_the_closest(data, expected) -> None:
    with pytest.raises(ParameterError) as info:
        config_from_dict(data)
    assert expected in str(info.value)


@pytest.mark.parametrize(("override", "message"), [
    ("solver.t_ned", "unknown parameter 'solver.t_ned'; did you mean 'solver.t_end'?"),
    ("servo.omega_ph", "unknown parameter 'servo.omega_ph'; did you mean 'servo.omega_phi'?"),
    ("axes.phi.lead_angel", "unknown parameter 'axes.phi.lead_angel'; did you mean 'axes.phi.lead_angle'?"),
    ("arm.t_end", "unknown parameter 'arm.t_end'; did you mean 'solver.t_end'?"),  # the name in another section
    ("sovler.t_end", "unknown parameter 'sovler'; did you mean 'solver'?"),  # a misspelt section
    # garbage: the section's keys, no 'did you mean' (were 'solver.rtol', 'axes.phi.lead', 'servo', 'lqr')
    ("solver.qqqqq", "unknown parameter 'solver.qqqqq'; valid keys of [solver]: method, rtol"),
    ("axes.phi.qqqqq", "unknown parameter 'axes.phi.qqqqq'; valid keys of [axes.phi]: "),
    ("servo.qqqqq", "unknown parameter 'servo.qqqqq'; valid keys of [servo]: "),
    ("lqr.qqq", "unknown parameter 'lqr.qqq'; valid keys of [lqr]: "),
])
def test_a_misspelt_parameter_is_matched_on_its_last_name_within_its_section(override, message) -> None:
    """Matched as whole dotted names, a section's names share its prefix, which made any word close to one of
    them (solver.qqqqq: "did you mean 'solver.rtol'?"): the last part is matched within the section."""
    with pytest.raises(ParameterError) as info:
        apply_overrides(default_config(), [f"{override}=1"])
    assert str(info.value).startswith(message), str(info.value)


def test_closest_dotted_matches_the_last_part_within_the_section() -> None:
    from flexarm.errors import closest_dotted

    names = ["motion.start", "motion.rate", "solver.t_end", "solver.rtol", "solver", "motion"]
    assert closest_dotted("motion.rat", names) == "motion.rate"
    assert closest_dotted("motion.qqqqq", names) is None  # (was 'motion.rate' on the whole name: ratio 0.61)
    assert closest_dotted("motion.t_end", names) == "solver.t_end"  # the one section that has it
    assert closest_dotted("sovler.t_end", names) == "solver.t_end"  # no section 'sovler': the whole name
    assert closest_dotted("solvr", names) == "solver" and closest_dotted("qqqqq", names) is None
    assert closest_dotted("solver.qqqqq", names) is None  # (not the section 'solver' itself)


def test_every_did_you_mean_is_the_one_helpers_in_the_foundations() -> None:
    """flexarm.errors words the hint and picks the closest name (difflib's ratio >= 0.6) for every message; no other
    module of the package matches names itself (there were seven copies of the wording)."""
    import ast
    from pathlib import Path

    import flexarm
    from flexarm.errors import closest_name, did_you_mean, unknown_names

    assert closest_name("omega_ph", ["omega_phi", "omega_r"]) == "omega_phi" and closest_name("zzz", ["abc"]) is None
    assert did_you_mean("base") == "; did you mean 'base'?" and did_you_mean(None) == ""
    assert did_you_mean("t", " (", ")") == " (did you mean 't'?)"
    assert unknown_names({"zz", "scenaro", "EI"}, ["scenario", "ei"]) == (
        "'EI' (did you mean 'ei'?), 'scenaro' (did you mean 'scenario'?), 'zz'")  # (a case-only mismatch too)
    root = Path(flexarm.__file__).parent
    texts = {p: p.read_text(encoding="utf-8") for p in root.rglob("*.py")}
    # (only a module whose text names difflib can import it: the others, the generated equations among them, are
    # not parsed: 3 s of the suite's CPU)
    users = sorted(p.relative_to(root).as_posix() for p, text in texts.items() if "difflib" in text
                   and any(isinstance(n, (ast.Import, ast.ImportFrom)) and "difflib" in ast.unparse(n)
                           for n in ast.walk(ast.parse(text))))
    assert users == ["errors.py"], users


def test_unknown_key_without_close_match_lists_the_section() -> None:
    with pytest.raises(ParameterError) as info:
        config_from_dict({"arm": {"zzzzzz": 1.0}})
    assert str(info.value) == (
        "unknown parameter 'arm.zzzzzz'; valid keys of [arm]: m1, mp, A2, L1, L2, rho, m2, EI, g, EI1, min_overlap, "
        "damping_ratio"
    )


def test_a_quoted_dotted_key_names_the_parameter_of_its_dotted_name(tmp_path) -> None:
    """``[axes]`` then ``"r.drive" = "free"`` (one TOML key named ``r.drive``) was "unknown parameter 'axes.r.drive';
    did you mean 'axes.r.drive'?": no configuration key holds a dot, so it is the dotted name, as in a sweep file's
    grid; ``"model.preset"`` at the top names the file's preset (a file without one gets the physical model)."""
    def loaded(text: str) -> RunConfig:
        path = tmp_path / "quoted.toml"
        path.write_text(text, encoding="utf-8")
        return load_config(path)

    nested = loaded('[model]\npreset = "report"\n[axes.r]\ndrive = "free"\nlead = 0.01\npitch_diameter = 0.02\n'
                    '[arm]\nEI = 900.0\n')
    assert nested.axes.r.drive == "free" and nested.arm.EI == 900.0 and nested.model.preset == "report"
    for text in ('"model.preset" = "report"\n"arm.EI" = 900.0\n[axes]\n"r.drive" = "free"\n'
                 '"r.lead" = 0.01\n"r.pitch_diameter" = 0.02\n',
                 '"model.preset" = "report"\n"arm.EI" = 900.0\n[axes]\nr = "free"\n"r.lead" = 0.01\n'
                 '"r.pitch_diameter" = 0.02\n',  # (an axis given as its drive, then fields of it)
                 '"axes.r" = { drive = "free", lead = 0.01 }\n[model]\npreset = "report"\n[arm]\nEI = 900.0\n'
                 '[axes.r]\npitch_diameter = 0.02\n'):
        assert loaded(text) == nested, text
    assert config_from_dict({"axes": {"phi.drive": "free"}}) == config_from_dict({"axes": {"phi": {"drive": "free"}}})


@pytest.mark.parametrize("data, message", [
    ({"arm.EI": 900.0, "arm": {"EI": 800.0}},
     'arm.EI is given twice: by the quoted key "arm.EI" and in its table; give it once'),
    ({"axes": {"r": {"drive": "leadscrew"}, "r.drive": "free"}},
     'axes.r.drive is given twice: by the quoted key "r.drive" and in its table; give it once'),
    ({"axes": {"r": "free", "r.drive": "free"}},  # (the same value twice too: one of them would be dead text)
     'axes.r.drive is given twice: by the quoted key "r.drive" and in its table; give it once'),
    ({"axes": {"r.drve": "free"}}, "unknown parameter 'axes.r.drve'; did you mean 'axes.r.drive'?"),
])
def test_a_quoted_dotted_key_given_twice_or_misspelt_is_refused_saying_so(data, message) -> None:
    with pytest.raises(ParameterError) as info:
        config_from_dict(data)
    assert str(info.value) == message


def test_a_dict_that_holds_itself_is_an_unknown_key_not_an_endless_search_for_dotted_keys() -> None:
    """Dotted keys are looked for only as deep as a configuration's keys go (a motion's fields)."""
    data: dict = {}
    data["arm"] = data
    with pytest.raises(ParameterError, match=r"^unknown parameter 'arm\.arm'"):
        config_from_dict(data)


def test_section_must_be_a_table() -> None:
    with pytest.raises(ParameterError, match=r"arm = 3 is invalid: must be a table"):
        config_from_dict({"arm": 3})


# --------------------------------------------------------------------------- axes


def test_axis_as_bare_string_and_prescribed_motion() -> None:
    c = config_from_dict({
        "axes": {
            "r": "free",
            "phi": {"drive": "prescribed", "motion": {"profile": "spinup", "final_rate": 6.0, "duration": 15.0}},
        }
    })
    assert c.axes.r.drive == "free"
    assert c.axes.phi.drive == "prescribed"
    assert c.motion_for("phi") == SpinUp(final_rate=6.0, duration=15.0)
    # Prescribed without a motion table holds the initial value.
    c = config_from_dict({"axes": {"theta": "prescribed"}, "initial": {"theta": 0.3}})
    assert c.motion_for("theta") == Constant(0.3)


def test_bad_motion_table_names_the_full_path() -> None:
    with pytest.raises(ParameterError) as info:
        config_from_dict({"axes": {"phi": {"drive": "prescribed",
                                           "motion": {"profile": "spinup", "final_rate": 6.0, "duration": 0.0}}}})
    assert "axes.phi.motion.duration = 0.0 is out of range: must be > 0" in str(info.value)


# --------------------------------------------------------------------------- overrides


def test_overrides_dotted_and_bare() -> None:
    base = default_config()
    c = apply_overrides(base, ["arm.g=0", "servo.omega_phi=40", "EI=17.04", "n=3", "t_end=2.5"])
    assert (c.arm.g, c.servo.omega_phi, c.arm.EI, c.modes.n, c.solver.t_end) == (0.0, 40.0, 17.04, 3, 2.5)
    assert base.arm.g == 9.81  # the input is not modified
    assert apply_overrides(base, ["g=0"]).arm.g == 0.0


def test_override_parses_lists_bools_strings_and_tables() -> None:
    c = apply_overrides(default_config(), [
        "initial.q1=[0.01,0]",
        "model.axial_stiffening=false",
        "solver.strict_geometry=true",
        "model.gravity_on_beam=distributed",
        'name="my run"',
        "description=bare words here",
        "solver.method=radau",
        "axes.phi.drive=prescribed",
        "axes.phi.motion={profile = 'spinup', final_rate = 6, duration = 15}",
        "axes.phi.motion.final_rate=8",
        "solver.first_step=1e-4",
    ])
    assert c.initial.q1 == (0.01, 0.0)
    assert c.model.axial_stiffening is False and c.solver.strict_geometry is True
    assert c.model.gravity_on_beam == "distributed"
    assert (c.name, c.description, c.solver.method) == ("my run", "bare words here", "Radau")
    assert c.axes.phi.drive == "prescribed"
    # The later field override updates the profile without losing its duration.
    assert c.axes.phi.motion == SpinUp(final_rate=8.0, duration=15.0)
    assert c.solver.first_step == 1e-4


def test_override_of_axis_with_a_bare_drive_keeps_its_other_settings() -> None:
    c = apply_overrides(default_config(), ["axes.r.lock_threshold=0.5", "axes.r=free"])
    assert c.axes.r == AxisDrive("free", lock_threshold=0.5)


def test_ambiguous_bare_name_is_rejected_with_candidates() -> None:
    with pytest.raises(ParameterError) as info:
        apply_overrides(default_config(), ["r=1"])
    message = str(info.value)
    assert "ambiguous parameter 'r'" in message
    for candidate in ("initial.r", "reference.r", "axes.r"):
        assert candidate in message


@pytest.mark.parametrize(("override", "fragment"), [
    ("arm.EII=1", "did you mean 'arm.EI'?"),
    ("gg=0", "did you mean 'arm.g'?"),
    ("ei=1", "did you mean 'arm.EI'?"),
    ("arm.g", "not of the form key=value"),
    ("=3", "has no key"),
    ("arm.g=abc", "arm.g = 'abc' is invalid: must be a finite number >= 0"),
    ("model.axial_stiffening=yes", "model.axial_stiffening = 'yes' is invalid: must be true or false"),
    ("arm.EI=nan", "arm.EI = nan is invalid"),
])
def test_bad_overrides(override, fragment) -> None:
    with pytest.raises(ParameterError) as info:
        apply_overrides(default_config(), [override])
    assert fragment in str(info.value)


# --------------------------------------------------------------------------- round trip and docs


def test_to_dict_round_trip_through_json_and_toml(tmp_path) -> None:
    c = apply_overrides(default_config(), [
        "axes.phi=prescribed", "axes.phi.motion={profile='spinup', final_rate=6, duration=15}",
        "initial.q1=[0.01, 0.0]", "solver.first_step=1e-3", "name=round", "arm.m2=1.0",
    ])
    d = c.to_dict()
    assert config_from_dict(d) == c
    assert config_from_dict(json.loads(json.dumps(d))) == c
    assert config_from_dict(default_config().to_dict()) == default_config()
    assert d["solver"]["max_step"] == "inf"

    # The dict is TOML-ready: write it by hand (stdlib has no TOML writer) and load it back.
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        return repr(v)

    lines = [f"{k} = {value(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for section, table in d.items():
        if section == "axes":
            for axis, t in table.items():
                lines.append(f"[axes.{axis}]")
                lines += [f"{k} = {value(v)}" for k, v in t.items()]
        elif isinstance(table, dict):
            lines.append(f"[{section}]")
            lines += [f"{k} = {value(v)}" for k, v in table.items()]
    path = tmp_path / "round.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert tomllib.loads(path.read_text(encoding="utf-8"))["arm"]["m2"] == d["arm"]["m2"]
    assert load_config(path) == c


def test_parameter_docs_cover_every_field() -> None:
    from flexarm.parameters.axes import R_AXIS_ONLY

    c = default_config()
    expected = {"name", "description", "plant"}
    for section in ("arm", "modes", "model", "initial", "reference", "servo", "solver", "report", "two_mass",
                    "controller", "shaper", "sensors", "limits", "strain_feedback", "lqr", "lqg", "design",
                    "feedforward"):
        expected |= {f"{section}.{f.name}" for f in fields(getattr(c, section))}
    for axis in ("r", "theta", "phi"):
        expected |= {f"axes.{axis}.{f.name}" for f in fields(AxisDrive)
                     if axis == "r" or f.name not in R_AXIS_ONLY}  # stroke and end stops: r only
    assert set(PARAMETER_DOCS) == expected
    for name, (unit, description, allowed) in PARAMETER_DOCS.items():
        assert description and allowed, name
    assert PARAMETER_DOCS["arm.EI"] == ("N·m²", "flexural rigidity of beam 2", "> 0")


def test_parameter_table_markdown() -> None:
    table = parameter_table_markdown()
    lines = table.strip().splitlines()
    assert lines[0] == "| Parameter | Default | Unit | Allowed range | Description |"
    assert len(lines) == 2 + len(PARAMETER_DOCS)
    assert all(line.count("|") - line.count("\\|") == 6 for line in lines)
    assert "| `arm.EI` | 1121.9 | N·m² | > 0 | flexural rigidity of beam 2 |" in lines
    assert any(line.startswith("| `solver.max_step` | inf |") for line in lines)
    assert any(line.startswith('| `model.gravity_on_beam` | "lumped" |') for line in lines)


@pytest.mark.parametrize("override", [
    "arm.EI=900.0", "arm.m2=30.0", "arm.rho=2500.0", "servo.omega_r=6.0", "modes.n=3", "solver.t_end=1.5",
    "axes.phi.drive=prescribed", "axes.theta.drive=free", "model.preset=physical", "initial.theta=0.2",
    "arm.damping_ratio=0.02", "controller.type=lqr",
])
def test_an_override_rebuilds_what_it_touches_and_equals_a_full_rebuild(override) -> None:
    """apply_overrides validates only the sections an override touches and reuses the base's others; the
    result must be the configuration that a complete rebuild from its full tree gives (every section
    validated again), for every bundled scenario."""
    from flexarm.scenarios import list_scenarios, load_scenario

    for name in list_scenarios():
        base = load_scenario(name)
        changed = apply_overrides(base, [override])
        assert config_from_dict(changed.to_dict()) == changed, (name, override)  # from the defaults, everything
        untouched = {s for s in ("arm", "servo", "solver", "initial") if s != override.split(".")[0]
                     and override.split(".")[0] != "model"}
        for section in untouched:
            if getattr(changed, section) == getattr(base, section):
                assert getattr(changed, section) is getattr(base, section)  # reused, not rebuilt


def test_a_plain_number_override_is_read_exactly_as_toml_reads_it():
    """The fast path for plain decimal numbers (parameters.loading._PLAIN_NUMBER) gives TOML's value and type
    for every text it takes, and leaves every other text (underscores, hex, leading zeros, 1., .5, inf) to TOML."""
    import math
    import random
    import sys

    from flexarm.errors import read_float
    from flexarm.parameters import loading

    if sys.version_info >= (3, 11):
        import tomllib
    else:
        import tomli as tomllib

    rng = random.Random(7)
    texts = ["0", "-0", "+0", "7", "-12", "0.0", "-0.0", "1e-08", "1E+300", "3.25e4", "2.5", "1e400", "-1e-400",
             "0e0", "00", "01", "1.", ".5", "1_000", "0x1f", "inf", "-inf", "nan", "1e", "1.5e", "+", "-", "1e+-3",
             "9" * 30, "1.0e-5.0"]
    texts += [repr(rng.uniform(-1e3, 1e3) * 10.0 ** rng.randint(-300, 300)) for _ in range(300)]
    texts += [str(rng.randint(-10**18, 10**18)) for _ in range(100)]
    for text in texts:
        got = loading._parse_override_value(text)
        try:
            # (with the parse_float of flexarm's TOML documents: 1e400 is an OverflowedNumber, inf as typed)
            want = tomllib.loads(f"v = {text}", parse_float=read_float)["v"]
        except ValueError:
            want = text
        assert type(got) is type(want), text
        assert got == want or (isinstance(want, float) and math.isnan(want) and math.isnan(got)), text
        if isinstance(want, float):
            assert math.copysign(1.0, got) == math.copysign(1.0, want), text  # -0.0 stays -0.0
    assert loading._PLAIN_NUMBER.fullmatch("1_000") is None and loading._PLAIN_NUMBER.fullmatch("01") is None


def test_a_servo_linearization_r_whose_inertia_overflows_is_refused_by_name(capsys):
    # servo.linearization_r = 1e300 (in range: > 0) made the nominal inertia D(r_lin) overflow in Python floats:
    # an OverflowError traceback from flexarm run, design and analyze frequencies
    from cli_checks import one_line_error
    from flexarm.cli import main

    one_line_error(capsys, main(["config", "base", "--set", "servo.linearization_r=1e300"]),
                   "servo.linearization_r = 1e+300 m gives no finite nominal inertia", "arm.L2 = 2 m")


def test_a_parameters_unit_is_the_one_the_parameter_table_states():
    # what `flexarm tune` and the analysis legends print beside a value: the unit of docs/parameters.md
    from flexarm.parameters import parameter_text, parameter_unit

    rows = [line.split(" | ") for line in parameter_table_markdown().splitlines()[2:]]
    table = {row[0].strip("|` "): row[2] for row in rows}
    assert len(table) > 100
    for name, unit in table.items():
        assert (parameter_unit(name) or "—") == unit.replace("\\|", "|"), name
    assert (parameter_unit("arm.mp"), parameter_unit("mp"), parameter_unit("arm.EI")) == ("kg", "kg", "N·m²")
    assert parameter_unit("servo.omega_phi") == "rad/s" and parameter_unit("servo.zeta_phi") == ""
    assert parameter_text("arm.mp", 0.5) == "arm.mp = 0.5 kg"
    assert parameter_text("servo.omega_phi", 2 * math.pi, 4) == "servo.omega_phi = 6.283 rad/s (1 Hz)"
    assert parameter_text("servo.zeta_phi", 0.7) == "servo.zeta_phi = 0.7"
    with pytest.raises(ParameterError, match="did you mean 'arm.mp'"):
        parameter_unit("arm.mpp")
