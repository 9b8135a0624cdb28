"""flexarm: dynamic simulation of a flexible spherical-coordinate robot arm and its servo.

The pipeline, one module (or package) per stage::

    parameters -> modes -> derivation/generated -> plant -> controllers -> simulator -> results
                                                                              -> analysis, reporting

See ``docs/`` for the model, the modelling choices and the errata against the report.
"""

__version__ = "0.1.0"
