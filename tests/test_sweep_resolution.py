"""A sweep's points, resolved the fast way (flexarm.parameters.prepared: keys resolved once, a point's sections made
from the base's with only its own values validated, run ids from the memo's pieces), are the points a plain
per-point resolution gives: the same configurations (fields of the same types and values), the same run ids, the
same problems for the invalid points, word for word.

The slow path here is independent of the fast one: ``apply_overrides`` (which goes through ``config_from_dict``,
validating every field of every touched section) per point, the derived variable's overrides applied the same way,
``check_inputs`` per point, and the run id as its definition says: 12 hex digits of the SHA-256 of
``json.dumps(config.to_dict(), sort_keys=True, separators=(",", ":"))``.
"""

from __future__ import annotations

import hashlib
import json

import pytest

from flexarm.errors import ParameterError, format_value
from flexarm.parameters import apply_overrides
from flexarm.parameters._spec import _coerce, _section_dict
from flexarm.parameters.config import _SECTION_SPECS
from flexarm.parameters.prepared import PreparedOverrides
from flexarm.runner import check_inputs
from flexarm.scenarios import list_scenarios, load_scenario
from flexarm.sweep import Sweep, SweepError
from flexarm.sweep.sampling import SampleSpec
from flexarm.sweep.spec import DERIVED_VARIABLES
from flexarm.sweep.values import toml_literal


def slow_run_id(config) -> str:
    text = json.dumps(config.to_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:12]


def slow_points(sweep: Sweep):
    """(index, values, overrides, config, run id) of each valid point, and the problems of the others, resolved
    point by point with apply_overrides."""
    base = load_scenario(sweep.scenario, sweep.overrides)
    points, problems = [], []
    for index, values in enumerate(sweep.expand()):
        plain = [f"{k}={toml_literal(v)}" for k, v in values.items() if k not in DERIVED_VARIABLES]
        try:
            config = apply_overrides(base, plain)
            derived = []
            for k, v in values.items():
                if k in DERIVED_VARIABLES:
                    extra = DERIVED_VARIABLES[k][2](config, v)
                    config = apply_overrides(config, extra)
                    derived += extra
            check_inputs(config)
        except ParameterError as exc:
            shown = ", ".join(f"{k}={format_value(v)}" for k, v in values.items())
            problems.append(f"point {index} ({shown}): {exc}")
            continue
        points.append((index, values, tuple(sweep.overrides) + tuple(plain) + tuple(derived), config,
                       slow_run_id(config)))
    return points, problems


def assert_same_resolution(sweep: Sweep) -> int:
    expected, problems = slow_points(sweep)
    if problems:
        with pytest.raises(SweepError) as caught:
            sweep.resolve()
        assert caught.value.problems == problems
        return len(problems)
    got = sweep.resolve()
    assert len(got) == len(expected)
    for point, (index, values, overrides, config, rid) in zip(got, expected):
        assert (point.index, point.values, point.overrides, point.run_id) == (index, values, overrides, rid)
        rebuilt = point.config  # (a point keeps no configuration: rebuilt from the base and its values)
        assert rebuilt == config and slow_run_id(rebuilt) == point.run_id  # the id computed at resolve time
        assert repr(rebuilt) == repr(config)  # the same types too (2707 is not 2707.0)
    return 0


def test_a_point_rebuilds_its_configuration_and_a_callers_configuration_is_kept():
    """A resolved point holds no configuration (each read rebuilds it, the same); a point of a configuration list
    holds the caller's object; points are immutable and pickle whole."""
    import pickle

    from flexarm.sweep.plan import Plan
    from flexarm.sweep.spec import PointConfigs

    points = Sweep(scenario="fast", grid={"servo.frequency_scale": [0.5, 2.0], "arm.mp": [0.1]}).resolve()
    first, again = points[1].config, points[1].config
    assert first is not again and first == again and slow_run_id(again) == points[1].run_id
    assert first.servo.omega_phi == 4 * points[0].config.servo.omega_phi
    configs = PointConfigs(points)
    assert len(configs) == 2 and [slow_run_id(c) for c in configs] == [p.run_id for p in points]
    assert configs[1:][0] == first
    with pytest.raises(AttributeError):
        points[0].run_id = "0" * 12
    copy = pickle.loads(pickle.dumps(points[1]))
    assert copy == points[1] and copy.config == first
    mine = load_scenario("fast", ["arm.mp=0.2"])
    (kept,) = Plan.from_configs([("mine", mine)]).points
    assert kept.config is mine and kept.run_id == slow_run_id(mine)


def test_a_grid_resolves_as_point_by_point():
    sweep = Sweep(scenario="fast", overrides=["solver.t_end=2"],
                  grid={"arm.EI": [300.0, 1121.9, 2000], "arm.mp": [0.0, 0.07, -0.0, 0.5],
                        "servo.omega_phi": [8.0, 12]})
    assert assert_same_resolution(sweep) == 0


def test_a_sample_resolves_as_point_by_point():
    sample = SampleSpec.from_dict({"method": "lhs", "n": 40, "seed": 5, "parameters": {
        "arm.mp": {"distribution": "uniform", "low": 0.0, "high": 1.0},
        "arm.rho": {"distribution": "loguniform", "low": 2000.0, "high": 4000.0},
        "servo.omega_r": {"distribution": "normal", "mean": 10.0, "std": 1.0, "low": 8.0, "high": 12.0},
        "solver.t_end": {"distribution": "uniform", "low": 1.0, "high": 3.0}}})
    assert assert_same_resolution(Sweep(scenario="base", sample=sample)) == 0


@pytest.mark.parametrize("rule", ["given", "breakaway"])
def test_a_derived_variable_resolves_as_point_by_point(rule):
    sweep = Sweep(scenario="fast", overrides=[f"servo.ki_rule={rule}"],
                  grid={"servo.frequency_scale": [0.5, 1.0, 3.0], "arm.EI": [500.0, 1121.9],
                        "servo.omega_theta": [6.0, 9.0]})
    assert assert_same_resolution(sweep) == 0


def test_mixed_sections_strings_auto_values_and_the_beam_mass_rule_resolve_as_point_by_point():
    sweep = Sweep(scenario="base", overrides=["solver.t_end=2"],
                  grid={"controller.type": ["servo", "lqr"], "controller.sample_time": [0.001, "continuous"]},
                  zipped={"reference.theta": [0.1, 0.2, 0.3], "initial.theta": [0, -0.0, 1e-3],
                          "arm.rho": [2707.0, 2800.0, 2707]},
                  points=[{"arm.g": 0, "servo.omega_phi": 9}, {"arm.m2": 0.9366}, {"arm.A2": 0.000173},
                          {"arm.m2": 0.9366, "arm.rho": 2707.0}, {"model.case": 1, "arm.EI1": 5000.0},
                          {"axes.phi.drive": "prescribed"}, {"model.preset": "physical"}])
    assert assert_same_resolution(sweep) == 0


def test_bad_points_give_the_same_problems_word_for_word():
    sweep = Sweep(scenario="base", overrides=["solver.output_step=0.01"],
                  grid={"solver.t_end": [1.0, 1e9], "controller.sample_time": [0.001, 1e-9, "continuous"],
                        "arm.m2": [0.9366, 1.2]},
                  points=[{"arm.rho": 3000.0, "arm.L2": 1.5}, {"initial.r": 2.5},
                          {"sensors.encoder_resolution_r": 1e-6}, {"servo.zeta_r": 0.5, "servo.ki_rule": "breakaway"},
                          {"arm.EI1": 1e12, "model.case": 1}, {"arm.EI": -5.0}, {"servo.frequency_scale": 0.0},
                          {"controller.type": "nope"}, {"arm.mp": "heavy"}, {"axes.phi.drive": "nope"}])
    assert assert_same_resolution(sweep) > 30


def test_points_made_by_index_are_the_expanded_points():
    # the list part (explicit points, zipped entries, samples) crossed with a two-variable grid; point k made
    # alone (what a dry run of a large sweep shows) is expand()'s point k, values and resolution alike
    sample = SampleSpec.from_dict({"method": "lhs", "n": 3, "seed": 2, "parameters": {
        "arm.mp": {"distribution": "uniform", "low": 0.0, "high": 0.2}}})
    sweep = Sweep(scenario="fast", overrides=["solver.t_end=2"], grid={"arm.EI": [500.0, 1121.9, 2000.0],
                                                                         "servo.omega_phi": [8.0, 12.0]},
                  zipped={"arm.rho": [2707.0, 2800.0]}, points=[{"arm.g": 0}], sample=sample)
    expanded = sweep.expand()
    assert sweep.count() == len(expanded) == (1 + 2 + 3) * 3 * 2
    indices = [0, 1, 5, 6, 13, 20, len(expanded) - 1]
    assert sweep.values_at(indices) == [expanded[k] for k in indices]
    every = {p.index: p for p in sweep.resolve()}
    for point in sweep.resolve(indices):
        assert (point.values, point.overrides, point.run_id) == (every[point.index].values,
                                                                  every[point.index].overrides,
                                                                  every[point.index].run_id)
        assert point.config == every[point.index].config
    assert Sweep(scenario="base").values_at([0]) == [{}] and Sweep(scenario="base").count() == 1
    with pytest.raises(IndexError):
        sweep.values_at([len(expanded)])


def test_a_bad_point_made_by_index_is_named_by_its_index():
    sweep = Sweep(scenario="base", grid={"arm.EI": [1000.0, -5.0, 1100.0], "arm.mp": [0.1, 0.2]})
    with pytest.raises(SweepError) as caught:
        sweep.resolve([1, 2, 3])
    assert [p.split(" (")[0] for p in caught.value.problems] == ["point 2", "point 3"]
    assert "arm.EI = -5" in caught.value.problems[0]


@pytest.mark.parametrize("items", [
    ["arm.EI=200.0", "arm.mp=0.5"], ["arm.EI=1121.9"], ["EI=700", "servo.omega_r=4"], [], ["arm.m2=1.0"],
    ["arm.m2=0.9366", "arm.rho=2707"], ["arm.rho=2707.0"], ["arm.EI=-1"], ["arm.EII=3"], ["arm.EI=1", "arm.EI=2"],
    ["arm.EI"], ["=3"], ["arm.EI=[1, 2]"], ["arm.EI=inf"], ["arm.EI=nan"], ["solver.t_end=1e9"],
    ["controller.sample_time=continuous"], ["controller.sample_time=1e-9"], ["initial.r=3", "arm.L2=4"],
    ["model.preset=physical"], ["axes.phi.drive=prescribed"], ["name=other"], ["servo.ki_rule=breakaway"],
    ["arm.mp=true"], ['controller.type="lqr"'], ["arm.damping_ratio=[0.01, 0.02]"], ["arm.g=0", "modes.n=3"],
])
def test_prepared_overrides_are_apply_overrides(items):
    base = load_scenario("base", ["solver.t_end=2"])
    prepared = PreparedOverrides()
    for _ in range(2):  # (the second time from what it kept)
        try:
            expected = apply_overrides(base, items)
        except ParameterError as exc:
            with pytest.raises(ParameterError) as caught:
                prepared.apply(base, items)
            assert str(caught.value) == str(exc)
            continue
        got = prepared.apply(base, items)
        assert got == expected and repr(got) == repr(expected)


@pytest.mark.parametrize("name", list_scenarios())
def test_a_stored_value_coerced_from_its_table_entry_is_itself(name):
    """What the fast path builds on: a section's table entry, validated again, gives back the stored value (of the
    same type), so a point's unchanged fields may keep the base's values unvalidated."""
    config = load_scenario(name)
    for section, specs in _SECTION_SPECS.items():
        obj = getattr(config, section)
        for field, entry in _section_dict(obj, specs).items():
            again = _coerce(f"{section}.{field}", specs[field], entry)
            stored = getattr(obj, field)
            assert type(again) is type(stored) and repr(again) == repr(stored), (section, field)


@pytest.mark.parametrize("overrides", [[], ["reference.profile=trapezoid", "reference.start=0.2"],
                                       ["reference.profile=minimum_jerk", "initial.r=1.2"]])
@pytest.mark.parametrize("name", list_scenarios())
def test_check_inputs_reads_only_what_check_inputs_reads_says(name, overrides):
    """A sweep checks each distinct (plant, [reference], [initial]) once (runner.check_inputs_reads): that holds only
    while check_inputs reads no other part of the configuration, which this records attribute by attribute."""
    from flexarm.runner import check_inputs_reads

    config = apply_overrides(load_scenario(name), overrides) if overrides else load_scenario(name)
    read = set()

    class Recorder:
        def __getattr__(self, attribute):
            read.add(attribute)
            return getattr(config, attribute)

    check_inputs(Recorder())
    shared = check_inputs_reads(config)
    named = {a for a in ("plant", "reference", "initial") if any(getattr(config, a) is part for part in shared)}
    assert read <= named, f"check_inputs reads {sorted(read - named)}, which check_inputs_reads leaves out"


def test_a_sweep_rebuilds_each_runs_configuration_at_most_twice(tmp_path, monkeypatch):
    """execute read every configuration three times (the warm-up's, the engine's start's and the submission's
    walks; ~25 us a rebuild): now the representatives are found in one walk, which the warm-up and the engine
    share, and the engine is told the number of runs (its worker count)."""
    from flexarm.analysis.metrics import MetricSettings
    from flexarm.sweep import execution
    from flexarm.sweep import spec as spec_module
    from flexarm.sweep.engine import BatchDone, Engine
    from flexarm.sweep.plan import Plan

    builds = []
    build = spec_module._PointBuilder.build
    monkeypatch.setattr(spec_module._PointBuilder, "build", lambda self, values: builds.append(1) or build(self, values))
    warmed = []
    monkeypatch.setattr(execution, "warm_up", lambda configs: warmed.append(list(configs)) or {})

    class AllSubmitted(BaseException):
        pass

    class Stub(Engine):
        workers = 2

        def start(self, representatives, runs, context):
            self.representatives, self.runs, self.done, self.submitted = representatives, runs, [], 0

        def submit(self, batch_id, items):
            self.done.append(batch_id)
            self.submitted += len(items)
            if self.submitted == self.runs:
                raise AllSubmitted

        def events(self, timeout):
            done, self.done = [BatchDone(b) for b in self.done], []
            return done

    values = [500.0 + k for k in range(30)]
    plan = Plan.from_sweep(Sweep(scenario="fast", grid={"arm.EI": values, "modes.n": [1, 2]}))
    builds.clear()
    engine = Stub()
    with pytest.raises(AllSubmitted):
        execution.execute(plan, tmp_path / "s", settings=MetricSettings(), engine=engine, progress=False,
                          figures=False, batch=7)
    assert engine.runs == engine.submitted == 60
    assert sorted(c.modes.n for c in engine.representatives) == [1, 2]  # one per kernel
    assert warmed == [engine.representatives]
    assert len(builds) <= 2 * 60, len(builds) / 60
