"""Turn the symbolic derivation into plain numeric Python (``flexarm/generated/eom_n{n}.py``).

The generated functions take flat sequences (coordinates ``q``, velocities ``qd`` and the constant vector
``p`` in the order of ``PARAMETERS``) and use only :mod:`math` on scalars, so one right-hand-side
evaluation costs one straight-line function call with no symbolic work and no loops over modes.
Common subexpressions are shared within each function.  Each step (a row regrouped, a coefficient factored,
a common-subexpression pass, a line printed) calls :func:`flexarm.interrupts.check`, as the derivation does.
"""

from __future__ import annotations

from pathlib import Path

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from .. import interrupts
from ..fileio import atomic_write_text
from .model import DerivedModel, derive
from .terms import coefficients_by_monomial, factor_terms, is_expanded

#: Order of the rows returned by the generated ``generalized_forces``.
FORCE_TERMS = (
    "gravity_distributed",
    "gravity_lumped",
    "elastic",
    "axial_centripetal",
    "axial_gravity",
    "distributed_load",
)
#: Order of the entries returned by the generated ``energies``.
ENERGY_TERMS = (
    "kinetic",
    "gravity_distributed",
    "gravity_lumped",
    "strain",
    "axial_centripetal",
    "axial_gravity",
)

GENERATED_DIR = Path(__file__).resolve().parent.parent / "generated"
#: Mode counts whose generated code ships with the package; others are generated on first use.
SHIPPED_MODE_COUNTS = (0, 1, 2, 3, 4)


class _Printer(PythonCodePrinter):
    def __init__(self):
        super().__init__({"fully_qualified_modules": True, "standard": "python3"})


def _cse_block(exprs: list[sp.Expr], printer: _Printer, indent: str = "    ") -> tuple[list[str], list[str]]:
    """Common-subexpression elimination; returns (assignment lines, printed outputs)."""
    temps = sp.numbered_symbols("x")
    interrupts.check()
    replacements, reduced = sp.cse(exprs, symbols=temps, order="canonical")
    lines = []
    for sym, val in replacements:
        interrupts.check()
        lines.append(f"{indent}{sym} = {printer.doprint(val)}")
    outs = []
    for e in reduced:
        interrupts.check()
        outs.append(printer.doprint(e))
    return lines, outs


def grouped_by_monomials(expr: sp.Expr, variables, factored: dict | None = None) -> sp.Expr:
    """``expr`` regrouped as a polynomial in ``variables``, each coefficient's common factors pulled out.

    The equations are polynomials in the rates (h is quadratic in q̇, the forces at most quadratic) and the
    mass matrix is a polynomial in the modal coordinates, but Lagrange's equations deliver them as sums of
    products in which the same monomial appears under many coefficients. Grouping by the monomials first lets
    the common-subexpression pass see each coefficient once: for n = 2, 3174 -> 1179 operations for h,
    600 -> 413 for the forces, 452 -> 244 for M (docs/performance.md: one right-hand-side evaluation is mostly
    this arithmetic). The value is the same expression, regrouped (a test compares it with the derivation).

    The result is exactly that of :func:`_grouped_by_poly` (``sp.Poly`` of the expansion, ``sp.factor_terms`` of
    each coefficient), which the shipped modules were generated with, in a fraction of its time: the expansion
    is skipped where the expression is expanded already, and :mod:`.terms` does Poly's grouping and
    ``factor_terms`` on plain dictionaries. ``factored`` (optional) memoizes ``factor_terms`` across calls: the
    mass matrix is symmetric and the two gravity potentials share terms, so many coefficients come twice.
    """
    interrupts.check()
    expr = sp.sympify(expr)
    if not variables or expr == 0:
        return expr
    variables = tuple(variables)
    expanded = expr if is_expanded(expr) else sp.expand(expr)
    interrupts.check()
    coefficients = coefficients_by_monomial(expanded, variables)
    if coefficients is None:  # not of the derivation's usual form: let Poly do it
        return _grouped_by_poly(expanded, variables)
    if factored is None:
        factored = {}
    terms = []
    for monomial, coeff in coefficients.items():
        interrupts.check()
        if coeff not in factored:
            factored[coeff] = factor_terms(coeff)
        terms.append(factored[coeff] * sp.Mul(*[v**k for v, k in zip(variables, monomial)]))
    return sp.Add(*terms)


def _grouped_by_poly(expr: sp.Expr, variables) -> sp.Expr:
    """The reference form of :func:`grouped_by_monomials`, by way of ``sp.Poly``."""
    poly = sp.Poly(sp.expand(expr), *variables, expand=False)  # (Poly would expand the expanded expression again)
    return sp.Add(*[sp.factor_terms(coeff) * sp.Mul(*[v**k for v, k in zip(variables, monomial)])
                    for monomial, coeff in poly.terms()])


def _unpack(names: list[str], source: str, indent: str = "    ") -> str:
    return f"{indent}{', '.join(names)}, = {source}" if len(names) == 1 else (
        f"{indent}({', '.join(names)}) = {source}" if names else f"{indent}pass"
    )


def _function(name: str, args: list[tuple[list, str]], doc: str, body_exprs: list[sp.Expr], shape: tuple,
              preamble: tuple = ()) -> str:
    """Source of one generated function; ``preamble`` lines (already indented) follow the unpacking of the
    arguments (e.g. quantities of a model that are piecewise in the coordinates)."""
    printer = _Printer()
    lines = [f"def {name}({', '.join(a for _, a in args)}):", f'    """{doc}"""']
    for syms, arg in args:
        if syms:
            lines.append(_unpack([str(s) for s in syms], arg))
    lines += list(preamble)
    cse_lines, outs = _cse_block(body_exprs, printer)
    lines += cse_lines
    if len(shape) == 2:
        rows, cols = shape
        lines.append(f"    out = numpy.empty(({rows}, {cols}))")
        for i in range(rows):
            for j in range(cols):
                lines.append(f"    out[{i}, {j}] = {outs[i * cols + j]}")
    else:
        lines.append(f"    out = numpy.empty({shape[0]})")
        for i, o in enumerate(outs):
            lines.append(f"    out[{i}] = {o}")
    lines.append("    return out")
    return "\n".join(lines) + "\n"


def generate_source(n: int, model: DerivedModel | None = None) -> str:
    """Source text of the generated equations-of-motion module for ``n`` modes."""
    m = model if model is not None else derive(n)
    dof = m.dof
    pnames = [str(s) for s in m.params] + [str(s) for s in m.modal]
    q = m.q
    header = f'''"""Equations of motion of the flexarm arm with n = {n} assumed modes per direction.

GENERATED by ``python -m flexarm.derivation`` from ``flexarm/derivation/model.py``; do not edit.
A test re-derives this file and checks it is identical.

M(q) q'' = inertial_forces(q, qd) + sum of the selected rows of generalized_forces(q, qd) + controls
"""

import math

import numpy

N_MODES = {n}
DOF = {dof}
COORDINATES = {tuple(str(s) for s in q)!r}
#: Order of the constant vector ``p``: physical parameters (kg, m, kg/m, N m^2, m/s^2), then modal constants.
PARAMETERS = {tuple(pnames)!r}
#: Modal integrals: name -> (power of xi, ((derivative order, mode index), ...)).
INTEGRALS = {dict(m.integrals)!r}
FORCE_TERMS = {FORCE_TERMS!r}
ENERGY_TERMS = {ENERGY_TERMS!r}

'''
    energy_exprs = [
        m.kinetic,
        m.potential_gravity_distributed,
        m.potential_gravity_lumped,
        m.potential_strain,
        m.axial_energy_centripetal,
        m.axial_energy_gravity,
    ]
    return header + equation_functions(m, FORCE_TERMS, energy_exprs)


def equation_functions(m, force_terms, energy_exprs, preamble: tuple = (), inertial_grouped: bool = False) -> str:
    """The four generated functions (mass_matrix, inertial_forces, generalized_forces, energies) of a derived
    model ``m`` (``q``, ``qd``, ``params``, ``modal``, ``mass_matrix``, ``inertial_forces``, ``forces``), the
    force rows in the order ``force_terms``; shared by every model so that one compiled kernel runs them all.
    ``inertial_grouped``: the inertial forces come grouped by the monomials of the rates already
    (:func:`~flexarm.derivation.model.lagrange_from_mass_matrix`), so the costly regrouping is skipped."""
    dof = m.dof
    q, qd = m.q, m.qd
    p_syms = list(m.params) + list(m.modal)
    factored: dict = {}  # factor_terms of each distinct coefficient, shared by the functions below
    # h expanded by the derivation where it has that form (the same as sp.expand of each row, without its cost)
    h = m.inertial_forces if getattr(m, "inertial_forces_expanded", None) is None else m.inertial_forces_expanded
    funcs = []
    funcs.append(
        _function(
            "mass_matrix",
            [(q, "q"), (p_syms, "p")],
            "Generalized mass matrix M(q), shape (DOF, DOF); SI units of the coordinates.",
            [grouped_by_monomials(e, q[3:], factored) for e in m.mass_matrix],
            (dof, dof),
            preamble,
        )
    )
    funcs.append(
        _function(
            "inertial_forces",
            [(q, "q"), (qd, "qd"), (p_syms, "p")],
            "Velocity-dependent inertial terms h = dT/dq - (dM/dt) qd, shape (DOF,).",
            list(m.inertial_forces) if inertial_grouped else [grouped_by_monomials(e, qd, factored) for e in h],
            (dof,),
            preamble,
        )
    )
    force_exprs = []
    for term in force_terms:
        force_exprs += [grouped_by_monomials(e, qd, factored) for e in m.forces[term]]
    funcs.append(
        _function(
            "generalized_forces",
            [(q, "q"), (qd, "qd"), (p_syms, "p")],
            "Generalized forces of each term in FORCE_TERMS, shape (len(FORCE_TERMS), DOF).",
            force_exprs,
            (len(force_terms), dof),
            preamble,
        )
    )
    funcs.append(
        _function(
            "energies",
            [(q, "q"), (qd, "qd"), (p_syms, "p")],
            "Energies (J) in the order of ENERGY_TERMS.",
            energy_exprs,
            (len(energy_exprs),),
            preamble,
        )
    )
    return "\n\n".join(funcs)


def module_path(n: int, directory: Path | None = None) -> Path:
    return (directory or GENERATED_DIR) / f"eom_n{n}.py"


def write_module(n: int, directory: Path | None = None) -> Path:
    """Derive, generate and write ``eom_n{n}.py``; returns its path."""
    path = module_path(n, directory)
    atomic_write_text(path, generate_source(n))
    return path

