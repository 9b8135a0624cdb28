"""A controller's design costs less than its run: servo+strain's gain search reuses one linearization per path
point (and still finds the best gain), and designs with equal inputs are computed once (memory and disk)."""

import math

import numpy as np
import pytest

from flexarm.controllers import design_cache, strain_feedback
from flexarm.controllers.lqg import kalman_design
from flexarm.controllers.model import design_config, design_plant, goal_linearization
from flexarm.controllers.strain_feedback import (GAIN_RANGE, MIN_GAIN_BENEFIT, _closed_loop, _GainFamily,
                                                 _min_damping, auto_gains, path_points)
from flexarm.runner import build_controller
from flexarm.scenarios import load_scenario


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    """An empty design cache (disk records in tmp_path, nothing in memory); counts the gain searches."""
    monkeypatch.setenv("FLEXARM_CACHE", str(tmp_path))
    monkeypatch.delenv("FLEXARM_DESIGN_CACHE", raising=False)
    design_cache.clear_memory()
    searches = []
    real = strain_feedback._search_gains

    def counting(*args):
        searches.append(args)
        return real(*args)

    monkeypatch.setattr(strain_feedback, "_search_gains", counting)
    yield tmp_path, searches
    design_cache.clear_memory()


def _families(name):
    config = design_config(load_scenario(name, ["controller.type=servo+strain"]))
    plant = design_plant(config)
    return config, plant, [_GainFamily(config, plant, pt, goal_linearization(plant, pt)) for pt in path_points(config)]


def test_a_trial_gain_gives_the_same_closed_loop_as_a_new_linearization():
    config, plant, families = _families("fast")
    for pt, family in zip(path_points(config), families):
        gl = goal_linearization(plant, pt)
        for gains in [(0.0, 0.0), (1722.0, 0.0), (3.3, -77.7), (-1e5, 1e-3)]:
            assert np.array_equal(family.state_matrix(gains), _closed_loop(config, plant, gains, pt, gl).A)


@pytest.mark.parametrize("name", ["fast", "base"])
def test_automatic_gains_are_the_best_on_a_fine_grid(name):
    # independent of the search's bracketing: the damping at the chosen gains is the maximum over 1200 gains
    # per sign and axis (log-spaced over GAIN_RANGE), to the grid's resolution
    config, _, families = _families(name)
    g_theta, g_phi, report = auto_gains(config)

    def damping(gains):
        return min(_min_damping(f.state_matrix(gains)) for f in families)

    grid = np.logspace(math.log10(GAIN_RANGE[0]), math.log10(GAIN_RANGE[1]), 1200)
    for k, found in ((0, [0.0, 0.0]), (1, [g_theta, 0.0])):
        def along(g, k=k, found=found):
            gains = list(found)
            gains[k] = g
            return damping(gains)
        chosen = (g_theta, g_phi)[k]
        without = along(0.0)
        best = max(along(s * g) for s in (1.0, -1.0) for g in grid)
        if chosen == 0.0:
            assert best < without + MIN_GAIN_BENEFIT  # no gain helps enough
        else:
            assert along(chosen) >= best - 2e-3 and along(chosen) >= without + MIN_GAIN_BENEFIT
            assert report[("theta", "phi")[k]]["min_zeta_along_move"] == along(chosen)
    assert g_theta > 0  # the in-plane modes behind the leadscrew are damped


def test_a_cached_design_is_reused_until_an_input_it_reads_changes(fresh_cache):
    folder, searches = fresh_cache
    config = load_scenario("fast", ["controller.type=servo+strain"])
    first = auto_gains(config)
    assert len(searches) == 1 and list((folder / "designs").glob("strain_feedback_gains-*.json"))
    for _ in range(20):  # a sweep of runs with equal design inputs: one design
        assert auto_gains(config) == first
    build_controller(load_scenario("fast", ["controller.type=servo+strain", "solver.t_end=3"]))  # unread section
    assert len(searches) == 1
    design_cache.clear_memory()  # a new process: read back from disk, bit for bit
    assert auto_gains(config) == first and len(searches) == 1
    moved = auto_gains(load_scenario("fast", ["controller.type=servo+strain", "initial.theta=0.3"]))
    assert len(searches) == 2 and moved[:2] != first[:2]
    heavier = auto_gains(load_scenario("fast", ["controller.type=servo+strain", "design.arm_mp=0.2"]))
    assert len(searches) == 3 and heavier[:2] != first[:2]


def test_changed_code_invalidates_a_cached_design(fresh_cache, monkeypatch):
    _, searches = fresh_cache
    config = load_scenario("base", ["controller.type=servo+strain"])
    first = auto_gains(config)
    monkeypatch.setattr(design_cache, "code_fingerprint", lambda: "other code")
    assert auto_gains(config) == first and len(searches) == 2


def test_kalman_filter_from_the_cache_equals_a_new_solve(fresh_cache, monkeypatch):
    config = load_scenario("fast", ["controller.type=lqg"])
    a = kalman_design(config)
    design_cache.clear_memory()
    b = kalman_design(config)  # read back from disk
    monkeypatch.setenv("FLEXARM_DESIGN_CACHE", "0")
    design_cache.clear_memory()
    c = kalman_design(config)  # solved again
    for x in (b, c):
        assert np.array_equal(a.L, x.L) and np.array_equal(a.poles, x.poles)
    other = kalman_design(load_scenario("fast", ["controller.type=lqg", "lqg.modal_disturbance=0.3"]))
    assert not np.allclose(other.L, a.L)
