"""flexarm: dynamic simulation of a flexible spherical-coordinate robot arm and its servo.

The pipeline, one module (or package) per stage::

    parameters -> modes -> derivation/generated -> plant -> controllers -> simulator -> results
                                                                              -> analysis, reporting

See ``docs/`` for the model, the modelling choices and the errata against the report.
"""

__version__ = "0.1.0"


def __getattr__(name):
    # lazy exports: ``import flexarm`` stays cheap (no NumPy, xarray or Dask until used)
    if name == "load_sweep":
        from .sweep import load_sweep

        return load_sweep
    raise AttributeError(f"module 'flexarm' has no attribute {name!r}")
