"""One configuration run on the reference path and on the compiled kernel, for the tests that compare the two
(tests/test_compiled_plants.py, tests/test_compiled_events.py).  Needs numba (import it after
``pytest.importorskip("numba")``)."""

from flexarm import compiled
from flexarm.runner import build_controller, build_plant, initial_state
from flexarm.simulator import simulate


def run_parts(config) -> tuple:
    """(plant, controller, q0, q̇0) of ``config``, built afresh: each run gets objects of its own."""
    plant = build_plant(config)
    controller = build_controller(config, plant)
    q0, qd0 = initial_state(config, plant)
    return plant, controller, q0, qd0


def reference_and_compiled(config, **options) -> list:
    """[the reference path's run (SciPy's DOP853), the compiled kernel's (with SciPy's step rule, so that both
    take the same steps)] of ``config``; ``options``: :func:`flexarm.simulator.simulate`'s keywords (t_end,
    output_step, tolerances, ...), the same for both."""
    return [simulate(*run_parts(config), method="DOP853", **options),
            compiled.simulate(*run_parts(config), step_control="scipy", **options)]
