"""Equations of motion of the two-mass model (the report's Figure 19), in the generated modules' form.

Written by hand, not by ``python -m flexarm.derivation``: the report states these equations itself (Section 5),
``m1 ẍ1 = k (x2 − x1) + c (ẋ2 − ẋ1) + F1`` and ``m2 ẍ2 = −k (x2 − x1) − c (ẋ2 − ẋ1) + F2``.  The form is the one
of ``flexarm.generated.eom_n*`` (the functions ``mass_matrix``, ``inertial_forces``, ``generalized_forces`` and
``energies`` as straight-line code, the constants ``DOF``, ``COORDINATES``, ``PARAMETERS``, ``FORCE_TERMS``,
``ENERGY_TERMS``), so that the compiled kernel (:func:`flexarm.compiled.build.kernel_for`) compiles them as it
compiles the arm's: M(q) q̈ = inertial_forces + Σ w_j generalized_forces_j + the inputs F1, F2 on x1, x2.
:class:`flexarm.models.two_mass.TwoMassSystem` offers this module to the kernel; its Python methods (the
reference path) compute the same forces.  SI units: m, m/s, kg, N/m, N·s/m, N, J.
"""

import numpy

DOF = 2
COORDINATES = ('x1', 'x2')
#: Order of the constant vector ``p``: m1, m2 (kg), k (N/m), c (N·s/m).
PARAMETERS = ('m1', 'm2', 'k', 'c')
FORCE_TERMS = ('spring', 'damper')
ENERGY_TERMS = ('kinetic', 'strain')
#: What the equations are, for the kernel's build messages.
DESCRIPTION = "the two-mass model"


def mass_matrix(q, p):
    """diag(m1, m2), kg."""
    (x1, x2) = q
    (m1, m2, k, c) = p
    out = numpy.empty((2, 2))
    out[0, 0] = m1
    out[0, 1] = 0
    out[1, 0] = 0
    out[1, 1] = m2
    return out


def inertial_forces(q, qd, p):
    """No velocity-dependent inertial terms (constant mass matrix), N."""
    (x1, x2) = q
    (x1_dot, x2_dot) = qd
    (m1, m2, k, c) = p
    out = numpy.empty(2)
    out[0] = 0
    out[1] = 0
    return out


def generalized_forces(q, qd, p):
    """The spring's and the damper's forces on (x1, x2), one row per FORCE_TERMS, N."""
    (x1, x2) = q
    (x1_dot, x2_dot) = qd
    (m1, m2, k, c) = p
    x0 = k*(x2 - x1)
    x3 = c*(x2_dot - x1_dot)
    out = numpy.empty((2, 2))
    out[0, 0] = x0
    out[0, 1] = -x0
    out[1, 0] = x3
    out[1, 1] = -x3
    return out


def energies(q, qd, p):
    """Kinetic and strain (spring) energy, J, in the order of ENERGY_TERMS."""
    (x1, x2) = q
    (x1_dot, x2_dot) = qd
    (m1, m2, k, c) = p
    out = numpy.empty(2)
    out[0] = (1/2)*m1*x1_dot**2 + (1/2)*m2*x2_dot**2
    out[1] = (1/2)*k*(x2 - x1)**2
    return out
