"""Frequencies as users read them: rad/s with Hz beside it, f = ω/2π to the printed digits, in what the commands
print and the reports show; and the small command-line defects of the same pass (a group's metavar, the aligned
scenario list, "1 arm").  Cheap: small n, two r values, short runs (7-11 s CPU in all on a shared 2-core machine)."""

from __future__ import annotations

import json
import math
import re
from types import SimpleNamespace

import pytest

from flexarm.cli import main

# what the figures are is checked here, not their pixels or size (tests/conftest.py: coarse_figures)
pytestmark = pytest.mark.usefixtures("coarse_figures")


_NUM = r"(-?\d+(?:\.\d*)?(?:e[-+]?\d+)?)"
#: "135.9 rad/s (21.63 Hz)", the form of flexarm.labels.frequency_text.
PAIR = re.compile(_NUM + r" rad/s \(" + _NUM + r" Hz\)")


def _unit(text: str) -> float:
    """One unit of the last printed digit (``21.63`` -> 0.01, ``6`` -> 1)."""
    mantissa, _, exponent = text.lower().partition("e")
    return 10.0 ** (int(exponent or 0) - len(mantissa.partition(".")[2]))


def assert_hz_matches(rad_s: str, hz: str) -> None:
    """The printed Hz is the printed rad/s over 2π, within the rounding of both (half a unit of each)."""
    w, f = float(rad_s), float(hz)
    assert abs(f - w / (2 * math.pi)) <= 0.5 * _unit(hz) + 0.5 * _unit(rad_s) / (2 * math.pi) + 1e-12, (rad_s, hz)


def pairs_in(text: str) -> list[tuple[str, str]]:
    found = PAIR.findall(text)
    for w, f in found:
        assert_hz_matches(w, f)
    return found


def test_the_check_itself_catches_a_wrong_hz():
    assert_hz_matches("135.9", "21.63")
    with pytest.raises(AssertionError):
        assert_hz_matches("135.9", "21.73")
    with pytest.raises(AssertionError):  # rad/s printed as if it were Hz
        assert_hz_matches("8", "8")


def test_analyze_frequencies_prints_hz_beside_every_rad_s(tmp_path, capsys):
    assert main(["analyze", "frequencies", "--count", "2", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    servo = pairs_in(lines[0])
    assert [float(w) for w, _ in servo] == [4.0, 4.0, 8.0]  # the base servo's ω_r, ω_θ, ω_φ
    for line in lines[1:]:  # r = 1 m and r = 2 m: four flexible modes (n = 2, V and W) each
        assert len(pairs_in(line)) == 4, line
    assert "37.72 rad/s (6.004 Hz)" in lines[2]  # the first pair at r = 2 m, to 4 digits in both units



def test_analyze_frequencies_prints_the_modes_of_every_varied_value(tmp_path, capsys):
    """--vary printed only the scenario's modes (the varied curves were in the figure alone): each value gets its
    own block, its modes at the initial and final r.  At θ = 0 at rest the beam's mass is EI's no more, so ω ∝ √EI:
    EI × 4 doubles every frequency, to the printed digits; the JSON keeps its curves."""
    args = ["analyze", "frequencies", "--vary", "arm.EI", "--values", "500,2000", "--count", "2", "--out",
            str(tmp_path)]
    assert main(args) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[3] == "  arm.EI = 500 N·m²:" and lines[6] == "  arm.EI = 2000 N·m²:"  # (same servo: no ω repeated)
    soft, stiff = lines[4:6], lines[7:9]
    for a, b in zip(soft, stiff):
        assert a.split(": ω = ")[0] == b.split(": ω = ")[0] and a.startswith("    r = ")  # the same r, θ, φ̇
        pa, pb = pairs_in(a), pairs_in(b)
        assert len(pa) == len(pb) == 4
        for (wa, fa), (wb, fb) in zip(pa, pb):
            assert_hz_matches(wa, fa)
            assert_hz_matches(wb, fb)
            assert abs(float(wb) - 2 * float(wa)) <= _unit(wb) / 2 + _unit(wa), (wa, wb)
    assert main(args + ["--json"]) == 0
    curves = json.loads(capsys.readouterr().out)["sweep"]["curves"]
    assert [c["value"] for c in curves] == [500.0, 2000.0]
    # r = 2 m, the grid's last point, by the other path (frequency_sweep): the printed ω to 4 digits
    assert [f"{w:.4g}" for w in curves[1]["frequencies_rad_s"][-1]] == [w for w, _ in pairs_in(stiff[-1])]

def test_design_table_2_has_f_n_and_the_json_omega_n_hz(capsys):
    assert main(["design"]) == 0
    out = capsys.readouterr().out
    table = out.split("Table 2.")[1].split("\n\n")[0].splitlines()
    header, rule, rows = table[1], table[2], table[3:]
    spans = [(m.start(), m.end()) for m in re.finditer("-+", rule)]
    names = [header[a:b].strip() for a, b in spans]
    w_col, f_col = names.index("ω_n [rad/s]"), names.index("f_n = ω_n/2π [Hz]")
    assert f_col == w_col + 1
    for row in rows:
        cells = [row[a:b].strip() for a, b in spans]
        assert_hz_matches(cells[w_col], cells[f_col])
    assert pairs_in(out) == []  # Table 2 gives Hz its own column; no other frequency is printed
    assert main(["design", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    axes = record["axes"] if "axes" in record else record
    for axis in ("r", "theta", "phi"):
        entry = axes[axis]
        assert entry["omega_n_hz"] == pytest.approx(entry["omega_n"] / (2 * math.pi), rel=1e-15)


def test_the_reports_sections_give_hz_beside_rad_s(tmp_path):
    from flexarm.reporting.servo_design import servo_design_section
    from flexarm.reporting.two_mass import two_mass_section
    from flexarm.scenarios import load_scenario

    two_mass = two_mass_section(None, tmp_path)
    assert len(pairs_in(two_mass.paragraphs[0])) == 4  # ω_n1, ω_n2, Ω and the servo's ω
    design = servo_design_section(load_scenario("base"), tmp_path, figures=False)
    assert all(len(pairs_in(f.caption)) == 1 for f in design.figures)


def test_compare_notes_give_hz_beside_rad_s():
    from flexarm.compare.report import _controller_notes

    runs = {"servo+zvd": SimpleNamespace(metadata={"controller": {
        "type": "IntegralStateFeedback", "servo": {"omega": [20.0, 20.0, 40.0]},
        "reference": {"type": "shaped", "shapers": [
            {"times_s": [0.0], "duration_s": 0.0, "modes": []},
            {"times_s": [0.0, 0.0833, 0.1666], "duration_s": 0.1666, "modes": [{"omega": 37.72, "zeta": 0.0}]},
            {"times_s": [0.0], "duration_s": 0.0, "modes": []}]}}}),
        "lqr": SimpleNamespace(metadata={"controller": {"lqr": {"poles": [[-3.0, 4.0], [-300.0, 519.6]]}}})}
    text = " ".join(" ".join(row) for row in _controller_notes(runs))
    assert "ω = 20, 20, 40 rad/s (3.183, 3.183, 6.366 Hz)" in text
    assert len(pairs_in(text)) == 1 and "37.72 rad/s (6.003 Hz)" in text  # the shaped mode
    lam = re.search(r"\|λ\| " + _NUM + "–" + _NUM + r" rad/s \(" + _NUM + "–" + _NUM + r" Hz\)", text)
    assert lam, text
    assert_hz_matches(lam.group(1), lam.group(3))
    assert_hz_matches(lam.group(2), lam.group(4))


def test_each_command_group_names_its_own_subcommand(capsys):
    for group, metavar in (("export", "FORMAT"), ("analyze", "ANALYSIS")):
        with pytest.raises(SystemExit):
            main([group, "--help"])
        usage = capsys.readouterr().out.splitlines()[0]
        assert usage == f"usage: flexarm {group} [-h] {metavar} ...", usage


@pytest.mark.parametrize("group, named", [("export", "fmu"), ("analyze", "frequencies, stability, tradeoff")])
def test_a_command_group_without_its_subcommand_is_one_line_naming_them(capsys, group, named):
    """flexarm analyze (no analysis) printed the top-level help, flexarm's every command, and exit 1."""
    assert main([group]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1, captured
    assert captured.err.startswith(f"flexarm: error: flexarm {group}: give ") and named in captured.err
    assert f"flexarm {group} --help" in captured.err


def test_list_aligns_every_description(capsys):
    assert main(["list"]) == 0
    lines = capsys.readouterr().out.split("\n\n")[0].splitlines()
    names, paths = lines[0::2], lines[1::2]
    starts = {len(line) - len(line.split(" ", 1)[1].lstrip()) for line in names}
    assert len(starts) == 1, names  # base-physical, the longest name, no longer pushes its row out
    assert {len(p) - len(p.lstrip()) for p in paths} == starts


def test_tune_says_1_arm(tmp_path, capsys):
    code = main(["tune", "fast", "--tune", "servo.omega_phi=10:50", "--budget", "5", "--jobs", "1",
                 "--set", "modes.n=1", "--set", "solver.t_end=1", "--out", str(tmp_path / "t")])
    assert code in (0, 3)
    captured = capsys.readouterr()
    assert "(1 arm) ->" in captured.err and "arms" not in captured.err.splitlines()[0]
    assert " over 1 arm (" in captured.out


def test_the_frequency_json_keeps_rad_s_and_adds_hz():
    from flexarm.analysis.modal import frequency_sweep
    from flexarm.scenarios import load_scenario

    curve = frequency_sweep(load_scenario("base"), [2.0])["curves"][0]
    assert len(curve["frequencies_rad_s"][0]) == 4  # the existing field, unchanged
    assert curve["frequencies_hz"][0] == pytest.approx([w / (2 * math.pi) for w in curve["frequencies_rad_s"][0]],
                                                       rel=1e-15)


def test_the_validation_tables_give_hz_beside_every_frequency():
    """The tables of `flexarm validate`'s report section and docs/validation.md: each cell of a frequency column
    reads ``37.7181 (6.003 Hz)``, the Hz f = ω/2π of the printed rad/s; dimensionless columns have no Hz."""
    from flexarm.validation.gravity import gravity_axial_check
    from flexarm.validation.report import frequency_study, markdown_table_objects
    from flexarm.validation.rotating import flexarm_arm_spinning

    zero = {"tip_V": [0.0], "tip_W": [0.0], "phi": [0.0]}
    empty_fem = {"elements": [], "relative_error": [], "roundoff": [], "observed_order": [], "order_meshes": [],
                 "order_roundoff": [], "exact": []}
    results = {  # small studies: what matters is how their frequencies print
        "frequencies": frequency_study(lengths=(2.0,), mode_counts=(4,), plant_modes=(1,)),
        "gravity": gravity_axial_check(thetas=(0.5,), n=1, n_elements=8),
        "rotating": {"comparison": {"speed": [], "published": [], "fem": [], "fem_error": [], "fem_roundoff": [],
                                    "flexarm": {}, "flexarm_error": {}},
                     "arm_spinning": flexarm_arm_spinning((10.0,), n=1, n_elements=8)},
        "fem_convergence": {"bare": empty_fem, "payload_r1": empty_fem},
        "payload": {"mass_ratios": [], "mode_counts": [], "relative_error": {}},
        "base_run": {"n": [1], "successive": zero, "from_highest": zero, "wall_time": {1: 0.0}, "t_end": 0.1},
    }
    tables = {t.caption.split(" ")[0]: t for t in markdown_table_objects(results)}
    cell = re.compile(_NUM + r" \(" + _NUM + r" Hz\)")
    for name, first_column, columns in (("Exact", 2, 4), ("Raised", 1, 4), ("flexarm's", 1, 4)):
        table = tables[name]
        assert table.rows
        for row in table.rows:
            assert not any("Hz" in c for c in row[:first_column])  # r, the mass ratio, θ, the spin rate φ̇
            for text in row[first_column:first_column + columns]:
                match = cell.fullmatch(text)
                assert match, (name, text)
                assert_hz_matches(*match.groups())
                assert len(match[2].replace(".", "").lstrip("0")) == 4  # four digits: 6.080, 218.0
    assert tables["Exact"].rows[0][2].startswith("37.7181 (6.003 Hz)")  # r = 2 m, ω1 = 37.72 rad/s


def test_the_validation_page_check_accepts_the_hz_of_a_fem_cell_within_its_round_off_only():
    from flexarm.validation.report import _fmt_fem_value, _shows

    cell = _fmt_fem_value(50.08586, 1e-5, ".4f", frequency=True)  # 7.97148 Hz
    assert cell == "50.0859 (7.971 Hz)"
    assert _shows("50.0858 (7.971 Hz)", cell)  # another machine: the last digit within the FEM's round-off
    assert not _shows("50.0859 (7.981 Hz)", cell)  # a Hz that is not f = ω/2π
    assert not _shows("50.0869 (7.971 Hz)", cell)  # a rad/s beyond the round-off
    assert not _shows("50.0859", cell) and not _shows("50.0859 (7.971 rad/s)", cell)


def test_the_frequency_figure_legends_give_hz_beside_rad_s(tmp_path, monkeypatch):
    """The servo lines and mode shapes of `flexarm analyze frequencies`' figures: rad/s with Hz, both to four digits
    (flexarm.labels.frequency_text, as the command prints them)."""
    from flexarm.analysis.modal import frequency_sweep, modal_analysis
    from flexarm.reporting import analysis_figures
    from flexarm.runner import build_plant
    from flexarm.scenarios import load_scenario

    legends = []

    def keep_legend(fig, path, drawn=False):
        legends.extend(t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts())
        return path

    monkeypatch.setattr(analysis_figures, "save_figure", keep_legend)
    config = load_scenario("base")
    analysis_figures.frequency_figure(frequency_sweep(config, [1.0, 2.0]), {"phi": 8.0}, tmp_path / "f.png")
    assert legends[-1] == "servo ω_φ = 8 rad/s (1.273 Hz)"
    analysis_figures.mode_shape_figure(modal_analysis(build_plant(config), (2.0, 0.0, 0.0)), tmp_path / "m.png",
                                       count=1)
    assert len(pairs_in(legends[-1])) == 1 and "37.72 rad/s (6.004 Hz)" in legends[-1], legends[-1]


def test_the_shaper_sensitivity_title_gives_hz_beside_rad_s(tmp_path, monkeypatch):
    from flexarm.reporting import shaping_figures

    titles = []

    def keep_title(fig, path, drawn=False):
        titles.extend(ax.get_title() for ax in fig.axes)
        return path

    monkeypatch.setattr(shaping_figures, "save_figure", keep_title)
    shaping_figures.sensitivity_figure(tmp_path / "s.png", 37.72, chosen="zvd")
    assert "design mode 37.72 rad/s (6.003 Hz)" in titles[0], titles  # four digits of each, as the command prints


def test_analyze_frequencies_warns_of_an_angle_beyond_one_turn(tmp_path, capsys):
    """--theta 90 (degrees typed for radians) is a valid elevation, 14.3 turns: the frequencies of θ = 90 rad were
    drawn without a word.  A warning names the option, the turns and what 90° is in radians; the study runs."""
    assert main(["analyze", "frequencies", "base", "--theta", "90", "--count", "2", "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    warning = [line for line in err.splitlines() if "warning" in line]
    assert len(warning) == 1, err
    assert "--theta 90 rad is 14.3 turns" in warning[0] and "90° = 1.571 rad" in warning[0]
    assert main(["analyze", "frequencies", "base", "--theta", "1.5", "--phi", "-3", "--count", "2",
                 "--out", str(tmp_path)]) == 0
    assert "warning" not in capsys.readouterr().err  # within a turn: no word


def test_analyze_frequencies_of_a_physical_arm_stays_within_its_stroke(tmp_path, capsys):
    """The physical base run's r moves within its end stops' stroke, [0.1·L2, L2 − min_overlap] = [0.2, 1.9] m,
    and stops at 1.9 m short of its reference r = 2 m: the frequencies were drawn from the report's 0.5 m to 2 m
    and its mode shapes taken at r = 2 m, where the arm never is; the closed loop "at the reference" is held at
    reference.r, and says that it lies beyond the stroke.  The report's runs (no end stops) keep the report's
    range, 0.5 m to L2, and say nothing of it."""
    from flexarm.reporting.analysis_figures import (REPORT_R_MIN, frequency_r_range, frequency_study_files,
                                                    reference_stroke_note, stroke_note)
    from flexarm.scenarios import load_scenario

    physical, report = load_scenario("base-physical"), load_scenario("base")
    bottom, top = physical.arm.L2 * 0.1, physical.arm.L2 - physical.arm.min_overlap
    assert main(["analyze", "frequencies", "base-physical", "--count", "2", "--json",
                 "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["sweep"]["r"] == pytest.approx([bottom, top], abs=1e-12)
    assert sorted(m["configuration"]["r"] for m in data["modes"]) == pytest.approx([physical.initial.r, top], abs=1e-12)
    assert f"over the stroke of the end stops, [{bottom:g}, {top:g}] m" in captured.err
    assert f"reference.r = 2 m lies beyond the stroke's upper end stop, {top:g} m" in captured.err
    held = data["closed_loop_at_reference"]
    assert held["r"] == physical.reference.r == 2.0 and "held at r = 2 m, where the arm never rests" in held["note"]
    assert frequency_study_files(physical)[-1] == f"mode_shapes_r{top:g}.png"
    assert frequency_r_range(report) == (REPORT_R_MIN, report.arm.L2) == (0.5, 2.0)
    assert frequency_study_files(report)[1:] == ["mode_shapes_r1.png", "mode_shapes_r2.png"]
    assert stroke_note(report) == reference_stroke_note(report) == ""
    # --r-min given, --r-max not: the note names the one end taken from the stroke; both given: no note
    assert stroke_note(physical, lower=False).startswith(f"r is drawn up to the stroke's upper end stop, {top:g} m")
    assert stroke_note(physical, lower=False, upper=False) == ""
    assert reference_stroke_note(load_scenario("base-physical", ["reference.r=1.5"])) == ""  # within the stroke
