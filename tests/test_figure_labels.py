"""Figures speak one language: every axis of the run figures and the overview is labelled with the report's
symbol and an SI unit (θ, φ, q₁₁, F_c [N], T_c,θ [N·m]), no axis carries a separate offset or multiplier text
(the "1e−6" that collided with the panel above), and the frequency figures tell V from W and show Hz beside
rad/s."""

import pickle

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
import pytest

from flexarm import labels
from flexarm.presentation import figures
from flexarm.reporting import analysis_figures
from flexarm.results import load_run


@pytest.fixture
def captured(monkeypatch):
    """The figures the plotting functions would save (drawn, not written)."""
    figs = []

    def keep(fig, path, drawn=False):
        fig.canvas.draw()
        try:  # a snapshot: the run's coordinate figures are one figure redrawn for every coordinate
            fig = pickle.loads(pickle.dumps(fig))
            FigureCanvasAgg(fig).draw()
        except (AttributeError, TypeError, pickle.PicklingError):  # a figure with a local formatter: drawn once
            pass
        figs.append(fig)
        return path

    monkeypatch.setattr(figures, "save_figure", keep)
    monkeypatch.setattr(analysis_figures, "save_figure", keep)
    yield figs
    for fig in figs:
        figures.plt.close(fig)


def test_symbols_are_the_reports_and_render():
    expected = {"theta": "θ", "phi": "φ", "q11": "q₁₁", "q22": "q₂₂", "q1_10": "q₁,₁₀", "theta_dot": "θ̇",
                "F_c": "F_c", "T_c_theta": "T_c,θ", "T_c_phi": "T_c,φ", "z_theta": "z_θ", "tip_V": "V_tip",
                # case 1's beam 1 (columns v11, v12, …, w11, …; v1_10 from ten modes on), as q₁₁
                "v11": "v₁₁", "w12": "w₁₂", "v1_10": "v₁,₁₀", "w11_dot": "w\u0307₁₁"}
    for name, text in expected.items():
        assert labels.text_symbol(name) == text, name
    assert labels.text_label("T_c_theta", "N*m") == "T_c,θ [N·m]"
    assert labels.axis_label("q11", "m", "m") == "$q_{11}$ [mm]"
    parser = matplotlib.mathtext.MathTextParser("agg")
    assert labels.tex_symbol("v11") == "$v_{11}$" and "beam 1" in labels.describe("w12", "m")
    for name in ("r", "theta", "phi", "q11", "q1_10", "q11_dot", "theta_dot", "z_phi", "F_c", "T_c_theta",
                 "energy_total", "tip_W", "x1", "v11", "w1_10", "v12_dot"):
        parser.parse(labels.tex_symbol(name))  # raises on a broken label
    assert "N·m" in labels.describe("T_c_phi", "N*m") and labels.describe("r")


def test_si_prefix_keeps_axes_in_a_readable_range():
    assert labels.si_prefixed(2.3e-6, "m") == (1e-6, "µ")
    assert labels.si_prefixed(5.6e-3, "m") == (1e-3, "m")
    assert labels.si_prefixed(0.5, "rad") == (1.0, "")
    assert labels.si_prefixed(4e4, "N") == (1e3, "k")
    assert labels.si_prefixed(1e-4, "kg") == (1.0, "")  # never "mkg"
    assert labels.si_prefixed(0.0, "m") == (1.0, "")


@pytest.fixture
def drawn_panels(monkeypatch):
    """What each panel of the overview shows as it is drawn (the overview draws its panels with one axes)."""
    seen = []
    draw = figures._draw_panel

    def keep(ax, renderer):
        draw(ax, renderer)
        seen.append(_shown(ax))

    monkeypatch.setattr(figures, "_draw_panel", keep)
    return seen


def _shown(ax) -> dict:
    return {"ylabel": ax.get_ylabel(), "offset": ax.yaxis.get_offset_text().get_text(), "yticks": ax.get_yticks(),
            "xlabel": ax.get_xlabel(), "title": ax.get_title()}


def test_overview_and_run_figures_label_every_axis_without_offset_text(short_runs, captured, drawn_panels, tmp_path):
    result = load_run(short_runs["base"])
    result.data["r"] = 2.0 + 1e-7 * np.sin(result.t)  # a tiny change on a large value: matplotlib would offset it
    figures.overview_figure(result, tmp_path / "overview.png", "base")
    figures.coordinate_figures(result, tmp_path, {"q22": 18}, "base run")
    overview, *singles = captured
    singles = [_shown(fig.axes[0]) for fig in singles]
    names = result.metadata["coordinates"] + ["F_c", "T_c_theta", "T_c_phi", "energy_total"]
    assert len(drawn_panels) == len(names) and len(singles) == 7
    for panel, name in zip(drawn_panels + singles, names + result.metadata["coordinates"]):
        values = np.abs(result[name])
        factor, prefix = labels.si_prefixed(values.max(), result.units[name])
        assert panel["ylabel"] == labels.axis_label(name, result.units[name], prefix), name
        assert panel["offset"] == "", (name, panel["offset"])
        assert "*" not in panel["ylabel"] and "_c_" not in panel["ylabel"]
        ticks = np.abs(panel["yticks"])
        assert ticks.max() < 1e4 and (ticks.max() > 0.05 or values.max() == 0), (name, ticks)
    # the time axis is labelled under the last panel of each column, and only there
    assert [k for k, panel in enumerate(drawn_panels) if panel["xlabel"]] == [len(names) - 2, len(names) - 1]
    assert all(panel["xlabel"] in ("", "$t$ [s]") for panel in drawn_panels)
    assert singles[-1]["title"].startswith("Figure 18. $q_{22}$")


def test_frequency_figure_tells_v_from_w_and_shows_hz(captured, tmp_path):
    r = np.linspace(0.5, 2.0, 7)
    w = np.column_stack([100 / r**2, 100.5 / r**2, 600 / r**2, 601 / r**2])  # V and W nearly coincide
    sweep = {"r": r.tolist(), "curves": [{"frequencies_rad_s": w.tolist(), "directions": [["V", "W", "V", "W"]],
                                          "parameter": None, "value": None}]}
    analysis_figures.frequency_figure(sweep, {"r": 4.0, "theta": 4.0, "phi": 8.0}, tmp_path / "f.png")
    fig = captured[-1]
    ax = fig.axes[0]
    lines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == len(r)]
    v = [ln for ln in lines if ln.get_linestyle() == "-"]
    wl = [ln for ln in lines if ln.get_linestyle() == "--"]
    assert len(v) == 2 and len(wl) == 2
    assert all(ln.get_marker() not in (None, "None", "") for ln in wl)
    assert v[0].get_linewidth() > 2 * wl[0].get_linewidth()  # the dashed W shows on top of the wide V
    assert "rad/s" in ax.get_ylabel()
    secondary = ax.child_axes
    assert secondary and "Hz" in secondary[0].get_ylabel()
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("4 rad/s (0.6366 Hz)" in t for t in legend) and any(t.startswith("servo ω_θ") for t in legend)


def test_a_varied_parameter_is_labelled_with_its_unit(captured, tmp_path):
    # `analyze frequencies --vary arm.mp` labelled its curves 'arm.mp = 0.5: V modes', without the kg
    r = np.linspace(0.5, 2.0, 4)
    curves = [{"frequencies_rad_s": (np.column_stack([100 / r**2, 101 / r**2]) * (1 + v)).tolist(),
               "directions": [["V", "W"]], "parameter": name, "value": v}
              for name, v in (("arm.mp", 0.5), ("servo.zeta_phi", 0.7), ("servo_scale", 2.0))]
    analysis_figures.frequency_figure({"r": r.tolist(), "curves": curves}, {}, tmp_path / "f.png")
    legend = [t.get_text() for t in captured[-1].axes[0].get_legend().get_texts()]
    assert "arm.mp = 0.5 kg: V modes" in legend, legend
    assert "servo.zeta_phi = 0.7: W modes" in legend and "servo_scale = 2: V modes" in legend, legend  # factors
    # and a map's axis over a parameter other than the three with their own words: 'servo.omega_phi' alone
    assert analysis_figures._axis_label("servo.omega_phi") == "servo.omega_phi [rad/s]"
    assert analysis_figures._axis_label("arm.EI") == "flexural rigidity EI [N·m²]"
