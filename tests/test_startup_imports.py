"""What a command imports (start-up time): nothing it does not use.

python-control (~0.9 s with matplotlib), SciPy's optimize and interpolate (~0.2-0.5 s each), SymPy, numba and
matplotlib crept into the run path once through module-level imports of the controller and reference
plug-ins, and `flexarm run` imported the trade-off study (~0.3 s) and the controller comparison only because
the parser built every command's options, whose help texts show those modules' defaults; this holds the
line in fresh processes."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SRC = str(Path(__file__).resolve().parents[1] / "src")

#: Third-party modules a warm compiled run without figures does not need.
HEAVY = ["control", "matplotlib", "scipy.optimize", "scipy.interpolate", "scipy.integrate", "sympy", "numba"]
#: flexarm's studies, reports and tools above the runner: a single run uses none of them.
STUDIES = ["flexarm.analysis", "flexarm.compare", "flexarm.sweep", "flexarm.validation", "flexarm.viz",
           "flexarm.reporting.study", "flexarm.reporting.providers", "flexarm.reporting.section_cache",
           "flexarm.derivation", "flexarm.presentation.figures", "flexarm.reporting.reproduce"]

_PROBE = """
import json, sys
from flexarm.cli import main
argv, watched = json.loads(sys.argv[1]), json.loads(sys.argv[2])
try:
    code = main(argv)
except SystemExit as exc:  # --help
    code = exc.code
loaded = [m for m in sys.modules if any(m == w or m.startswith(w + ".") for w in watched)]
print(json.dumps({"code": code, "imported": sorted(loaded)}))
"""


def _imports(argv, watched):
    env = {**os.environ, "PYTHONPATH": SRC}
    out = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(argv), json.dumps(watched)], env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def warm_base():
    """The base arm's compiled kernel built, in this process, before a probe measures a warm run: on a cold kernel
    cache (a fresh machine, another Python or numba) the probe's own run built it, importing numba, so the result
    depended on which test had run first (Python 3.10's first run of these files failed so)."""
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    assert run(load_scenario("base", ["solver.t_end=0.01", "solver.output_step=0.01"])).status == "completed"


def test_a_warm_compiled_run_without_figures_imports_no_heavy_module(tmp_path, warm_base):
    run = tmp_path / "run"
    info = _imports(["run", "base", "--out", str(run), "--no-figures", "--quiet", "--set", "solver.t_end=0.2"],
                    HEAVY + STUDIES)
    assert info["code"] == 0
    assert json.loads((run / "run.json").read_text())["solver"]["backend"] == "compiled"
    assert info["imported"] == [], f"the run path imported {info['imported']}"


def test_a_run_with_figures_draws_without_pyplot_or_the_studies(tmp_path, warm_base):
    info = _imports(["run", "base", "--out", str(tmp_path / "run"), "--quiet", "--set", "solver.t_end=0.2"],
                    ["matplotlib.pyplot", "control", "sympy", "numba"] + STUDIES[:-2])
    assert info["code"] == 0
    assert info["imported"] == [], f"the run with figures imported {info['imported']}"


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["config", "base"]])
def test_commands_that_need_no_study_import_none(argv):
    """The parser builds only the options of the command given: `flexarm --help` and `flexarm run --help`
    import neither NumPy's users above the runner nor the studies whose defaults other commands' help shows."""
    info = _imports(argv, HEAVY + STUDIES)
    assert info["code"] == 0
    assert info["imported"] == [], f"flexarm {' '.join(argv)} imported {info['imported']}"


def test_a_command_built_alone_keeps_its_options_and_defaults():
    # what the lazy parser must not lose: the study's defaults in the trade-off command's options
    from flexarm.analysis.tradeoff import DEFAULT_SCALES, DEFAULT_SCENARIO
    from flexarm.cli import _parser

    args = _parser(["analyze", "tradeoff"]).parse_args(["analyze", "tradeoff"])
    assert args.scenario == DEFAULT_SCENARIO
    assert args.scales == ",".join(f"{s:g}" for s in DEFAULT_SCALES)
    full = _parser().parse_args(["analyze", "tradeoff"])  # every command built: the same
    assert (full.scenario, full.scales) == (args.scenario, args.scales)
