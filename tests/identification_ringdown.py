"""The cheap experiment several identification tests share: the base arm held at an extension, its leadscrews
locked (no effort), ringing; recorded by flexarm.identification.synthetic; and the spec that fits it."""

from __future__ import annotations

import json
from pathlib import Path

from flexarm.identification.synthetic import synthetic_record, write_csv
from flexarm.references.efforts import write_effort_table
from flexarm.runner import run
from flexarm.scenarios import load_scenario

#: The arm held at r = 2 m, θ = φ = 0 (its references there too).
HELD = ["initial.r=2.0", "reference.r=2.0", "reference.theta=0", "reference.phi=0"]
#: The efforts block of a spec: every input from its column.
EFFORTS = """[experiment.efforts]
F_c = { column = "F_c", unit = "N" }
T_c_theta = { column = "T_c_theta", unit = "N*m" }
T_c_phi = { column = "T_c_phi", unit = "N*m" }
"""


def record_ringdown(folder, overrides, channels: dict, seed: int, t_end: float, step: float = 0.002,
                    data: str = "tap.csv"):
    """Run the held arm with ``overrides`` (its zero efforts replayed open loop) for ``t_end`` s and write
    ``folder/data``: the ``channels`` (name -> noise spec) read at ``step`` with seed ``seed``.  Returns the
    truth's configuration and run."""
    folder = Path(folder)
    zero = write_effort_table(folder / "zero.csv", [0.0, 10.0 * t_end], {}, ("F_c", "T_c_theta", "T_c_phi"))
    truth = load_scenario("base", list(overrides) + ["controller.type=open-loop", f"feedforward.table={zero}",
                                                     f"solver.t_end={float(t_end)!r}", f"solver.output_step={step!r}"])
    result = run(truth)
    write_csv(folder / data, synthetic_record(result, truth, channels, seed=seed))
    return truth, result


#: The ``[fit]`` options of a ring-down spec unless a test gives its own: the model-order check (a refit with one
#: mode more) is tested where it is the subject (test_identification_coverage.py, test_identification_base_arm.py);
#: elsewhere the model is the data's and the check would only add runs.
FIT = 'model_error = "none"'


def ringdown_spec(parameters: str, channels: str, overrides, data: str = "tap.csv", extra: str = "",
                  name: str = "tap", fit: str = FIT) -> str:
    """A spec fitting ``parameters`` (TOML lines) to the ``channels`` (TOML lines) of a ring-down record, with the
    ``[fit]`` options ``fit`` (TOML lines)."""
    return f"""
name = "{name}"
[parameters]
{parameters}
[[experiment]]
name = "{name}"
data = "{data}"
scenario = "base"
set = {json.dumps(list(overrides))}
{extra}
{EFFORTS}
[experiment.channels]
{channels}
[fit]
{fit}
"""
