"""A kernel compiles only the template's feature groups its run uses (flexarm.compiled.build.FEATURES).

The base run's kernel leaves out the "extended" group (contact and friction witnesses, a sampled controller's
updates, friction screws, rigid stops, prescribed motions, force elements), so that the first run after an
install compiles a third less; a run that needs the group gets the kernel with it.  The code left out is
code such a run never executes: the lean and the full kernel give the same bits.
"""

import ast

import numpy as np
import pytest

from flexarm.compiled import build
from flexarm.runner import build_controller, build_plant, initial_state
from flexarm.scenarios import load_scenario

pytest.importorskip("numba")
from flexarm import compiled  # noqa: E402
from flexarm.compiled import _layout  # noqa: E402
from flexarm.compiled.loop import CompiledLoop, required_features  # noqa: E402

TEMPLATE = build.TEMPLATE.read_text(encoding="utf-8")
MARKERS = ("# <extended>", "# </extended>", "#|")


def test_the_kernel_with_every_feature_is_the_template_code_line_for_line():
    full = build.select_features(TEMPLATE, build.ALL_FEATURES)
    assert full == "".join(line for line in TEMPLATE.splitlines(keepends=True)
                           if not line.strip().startswith(MARKERS))
    assert ast.dump(ast.parse(full)) == ast.dump(ast.parse(TEMPLATE))  # (the FMU's C translator reads the raw one)


def test_the_lean_kernel_is_valid_python_without_the_extended_code():
    lean = build.select_features(TEMPLATE, ())
    tree = ast.parse(lean)
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    for gone in ("EVENT_IMPACT", "EVENT_FRICTION_BREAKAWAY", "EVENT_SCREW_STOP", "DRIVE_FRICTION", "DRIVE_PRESCRIBED",
                 "ELEMENT_END_STOP", "CI_DELAY", "CF_SAMPLE_TIME"):
        assert gone not in names, gone
    for kept in ("EVENT_CONDITION", "DRIVE_LEADSCREW", "RHS_SINGULAR", "MODE_DENSE"):
        assert kept in names, kept
    assert len(lean.splitlines()) < 0.85 * len(TEMPLATE.splitlines())


def test_the_features_are_part_of_the_digest_and_bad_templates_are_refused():
    eom = "DOF = 2\n"
    (full, d_full), (lean, d_lean) = build.assemble(eom, "x"), build.assemble(eom, "x", ())
    assert d_full != d_lean
    assert "FEATURES = ('extended',)" in full and "FEATURES = ()" in lean
    with pytest.raises(ValueError, match="kernel features"):
        build.select_features(TEMPLATE, ("fast",))
    with pytest.raises(ValueError, match="not closed"):
        build.select_features("# <extended>\nx = 1\n", ())
    with pytest.raises(ValueError, match="closes no open group"):
        build.select_features("x = 1\n# </extended>\n", ())
    assert build.select_features("# <extended>\nif a:\n#| if b:\n# </extended>\n    y\n", ()) == "if b:\n    y\n"


def _loop(name, overrides=()):
    config = load_scenario(name, overrides)
    plant = build_plant(config)
    return config, plant, build_controller(config, plant)


def test_which_runs_need_the_extended_group():
    _, plant, controller = _loop("base")
    base = CompiledLoop(plant, controller)
    assert base._features([_layout.EVENT_LINEAR, _layout.EVENT_CONDITION]) == frozenset()
    assert base._features([_layout.EVENT_IMPACT]) == {"extended"}
    tables = {"dynamic": False, "axes": [{"kind": _layout.DRIVE_LEADSCREW}]}
    assert required_features(tables, False, 0) == frozenset()
    assert required_features(tables, True, 0) == {"extended"}  # a sampled controller
    assert required_features(tables, False, 1) == {"extended"}  # a force element
    assert required_features({**tables, "dynamic": True}, False, 0) == {"extended"}
    assert required_features({"dynamic": False, "axes": [{"kind": _layout.DRIVE_PRESCRIBED}]}, False, 0) == {
        "extended"}


def test_the_base_run_gets_the_lean_kernel_and_the_same_bits_as_the_full_one(monkeypatch):
    config, plant, controller = _loop("base", ["solver.t_end=0.5"])
    q0, qd0 = initial_state(config, plant)
    s = config.solver
    args = dict(t_end=s.t_end, output_step=s.output_step, rtol=s.rtol, atol=s.atol)
    assert CompiledLoop(plant, controller).kernel.features == frozenset()  # the library's choice for this loop
    lean = compiled.simulate(plant, controller, q0, qd0, **args)
    monkeypatch.setattr(CompiledLoop, "_features", lambda self, codes=(): build.ALL_FEATURES)
    full = compiled.simulate(plant, controller, q0, qd0, **args)
    assert lean.status == full.status == "completed"
    # (the returns to Python depend on the wall clock: each call's evaluation budget is sized to ~CALL_SECONDS)
    wall_clock = ("compile_or_load_s", "wall_time_s", "kernel_returns")
    assert lean.solver_stats == {**full.solver_stats, **{name: lean.solver_stats[name] for name in wall_clock}}
    assert list(lean.data) == list(full.data) and len(lean.t) == 11
    for column in lean.data:
        assert np.array_equal(lean.data[column], full.data[column], equal_nan=True), column
    kernels = {build.kernel_for(plant.kernel_equations, f).features for f in ((), build.ALL_FEATURES)}
    assert kernels == {frozenset(), build.ALL_FEATURES}
