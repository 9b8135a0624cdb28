"""SciPy's DOP853 coefficient tables (``scipy/integrate/_ivp/dop853_coefficients.py``) for the compiled loop,
loaded without importing :mod:`scipy.integrate`.

The compiled integration loop (:mod:`flexarm.compiled.loop`) uses SciPy's own tables so that it takes the
same steps as :class:`scipy.integrate.DOP853`; importing them the normal way imports all of
:mod:`scipy.integrate` (with :mod:`scipy.optimize`, :mod:`scipy.sparse`, :mod:`scipy.linalg`, about 0.4 s of
CPU), more than the whole base run.  The table module itself only needs NumPy, so it is executed from its
file; if :mod:`scipy.integrate` is already imported, its module is used.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

_NAME = "scipy.integrate._ivp.dop853_coefficients"


def _load():
    if _NAME in sys.modules:
        return sys.modules[_NAME]
    import scipy

    path = Path(scipy.__file__).resolve().parent / "integrate" / "_ivp" / "dop853_coefficients.py"
    spec = importlib.util.spec_from_file_location("flexarm._scipy_dop853_coefficients", path)
    if spec is None or not path.is_file():  # pragma: no cover - another SciPy layout: import it normally
        from scipy.integrate._ivp import dop853_coefficients

        return dop853_coefficients
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


dop853_coefficients = _load()
