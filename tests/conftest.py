"""Shared helpers for the physics tests."""

import numpy as np
import pytest

from flexarm.parameters import config_from_dict


def locked(value):
    """An axis clamped at ``value`` (prescribed constant)."""
    return {"drive": "prescribed", "motion": {"profile": "constant", "value": value}}


@pytest.fixture
def make_config():
    def _make(**sections):
        return config_from_dict(sections)

    return _make


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


# Short runs written as `flexarm run` writes them, shared by the kinematics, labelled-data, animation and
# viewer tests (0.5 s; the arm's first bending period is ~25 ms at r = 2 m, so 5 ms samples resolve it).
SHORT_RUN = ["solver.t_end=0.5", "solver.output_step=0.005"]


@pytest.fixture(scope="session")
def short_runs(tmp_path_factory):
    """Folders of short runs: ``base``, ``fast``, ``rigid`` (the arm) and ``two-mass``, as ``flexarm run`` writes them
    (CSV only, no figures)."""
    from flexarm.reporting.summary import write_run_outputs
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    root = tmp_path_factory.mktemp("short_runs")
    folders = {}
    for name in ("base", "fast", "rigid", "two-mass"):
        config = load_scenario(name, SHORT_RUN)
        write_run_outputs(run(config), config, root / name, figures=False)
        folders[name] = root / name
    return folders


# A short case-1 run (both beams flexible) on the reference path: the compiled case-1 kernel takes minutes to
# build the first time, and the viewers need only samples of a real run (tip columns from the model).  30 ms
# at 2 ms samples, loose tolerances (~4 s CPU): the step's first bending swing of both beams.
CASE1_RUN = ["solver.t_end=0.03", "solver.output_step=0.002", "solver.backend=reference", "solver.rtol=1e-5",
             "solver.atol=1e-8"]
# A case-2 run whose reference moves (trapezoid profile): the viewers draw the moving reference tip.
MOVING_REFERENCE_RUN = ["solver.t_end=0.5", "solver.output_step=0.005", "reference.profile=trapezoid"]


@pytest.fixture(scope="session")
def viewer_runs(tmp_path_factory):
    """Folders of ``case1`` (base-case1, :data:`CASE1_RUN`) and ``trapezoid`` (base, :data:`MOVING_REFERENCE_RUN`)
    as ``flexarm run`` writes them (CSV only, no figures), for the viewer and animation tests."""
    from flexarm.reporting.summary import write_run_outputs
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    root = tmp_path_factory.mktemp("viewer_runs")
    folders = {}
    for label, name, overrides in (("case1", "base-case1", CASE1_RUN), ("trapezoid", "base", MOVING_REFERENCE_RUN)):
        config = load_scenario(name, overrides)
        write_run_outputs(run(config), config, root / label, figures=False)
        folders[label] = root / label
    return folders
