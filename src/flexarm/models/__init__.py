"""Arm models beyond the report's case 2 (which lives in :mod:`flexarm.derivation`): one subpackage each.

``case1``
    Both beams flexible (report Section 2, case 1): :mod:`flexarm.models.case1`.
"""
