"""The shortcuts through numba's front end while a kernel is built (flexarm.compiled.build._front_end_shortcuts)
change how long a build takes, not what it builds: the same function compiled with and without them gives the
same LLVM IR (names aside), numba's own functions are back after the build, and numba's first compilation in a
process imports neither SciPy's linear algebra nor numpy.f2py while still finding that a BLAS is there.  In a
fresh process (the suite's may have imported numba's NumPy implementations already); ~1.5 s of CPU."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("numba")

SRC = str(Path(__file__).resolve().parents[1] / "src")

_SCRIPT = r'''
import re, sys
from numba import cfunc, types
from numba.core import ir
from numba.core.types import functions
from numba.core.typing import context
from flexarm.compiled import build

SOURCE = """
def body(x, n):
    s = 0.0
    for i in range(n):
        s += abs(x) * 1.5 - i
        if not s > -1e300:
            s = 0.0
    return s
"""


def compile_once():
    namespace = {}
    exec(SOURCE, namespace)
    c = cfunc(types.float64(types.float64, types.int64), error_model="numpy")(namespace["body"])
    return c.ctypes(2.0, 5), re.sub(r"_ZN\S*|cfunc\.\S*|\"[^\"]*body[^\"]*\"", "NAME", c.inspect_llvm())


numba_own = (functions.BaseFunction.get_call_type, context.BaseContext.resolve_value_type, vars(ir.Loc).get("__deepcopy__"))
with build._front_end_shortcuts():  # numba's first compilation in this process
    short = compile_once()
    scipy_then = [m for m in ("scipy.linalg", "numpy.f2py") if m in sys.modules]
import numba.np.arraymath

restored = numba_own == (functions.BaseFunction.get_call_type, context.BaseContext.resolve_value_type,
                         vars(ir.Loc).get("__deepcopy__"))
plain = compile_once()
print(repr((short[0], plain[0], short[1] == plain[1], restored, scipy_then, numba.np.arraymath._HAVE_BLAS)))
'''


def test_a_build_with_the_shortcuts_compiles_what_numba_compiles_without_them():
    env = dict(os.environ, PYTHONPATH=SRC)
    out = subprocess.run([sys.executable, "-c", _SCRIPT], env=env, capture_output=True, text=True, timeout=300,
                         check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    value_short, value_plain, same_ir, restored, scipy_then, have_blas = eval(out.stdout.strip().splitlines()[-1])
    assert value_short == value_plain == 5.0  # |2| 1.5 - i summed over i < 5: 15 - 10
    assert same_ir  # the same LLVM IR once the (per-compilation unique) names are taken out
    assert restored
    assert scipy_then == []  # the BLAS probe did not import SciPy's linear algebra (nor numpy.f2py through it)
    assert have_blas  # and numba still knows a BLAS is there (SciPy is installed), as it would have found out
