"""What `flexarm run base --no-figures` imports (issue 12, start-up): nothing a warm compiled run does not need.

python-control (~0.9 s with matplotlib), SciPy's optimize and interpolate (~0.2-0.5 s each), SymPy, numba and
matplotlib crept into the run path once through module-level imports of the controller and reference
plug-ins; this holds the line in a fresh process."""

import json
import os
import subprocess
import sys
from pathlib import Path

SRC = str(Path(__file__).resolve().parents[1] / "src")

_PROBE = """
import json, sys
from flexarm.cli import main
code = main(["run", "base", "--out", sys.argv[1], "--no-figures", "--quiet", "--set", "solver.t_end=0.2"])
heavy = ["control", "matplotlib", "scipy.optimize", "scipy.interpolate", "scipy.integrate", "sympy", "numba"]
print(json.dumps({"code": code, "backend": json.load(open(sys.argv[1] + "/run.json"))["solver"]["backend"],
                  "imported": [m for m in heavy if m in sys.modules]}))
"""


def test_a_warm_compiled_run_without_figures_imports_no_heavy_module(tmp_path):
    env = {**os.environ, "PYTHONPATH": SRC}
    out = subprocess.run([sys.executable, "-c", _PROBE, str(tmp_path / "run")], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    info = json.loads(out.stdout.strip().splitlines()[-1])
    assert info["code"] == 0 and info["backend"] == "compiled"
    assert info["imported"] == [], f"the run path imported {info['imported']}"
