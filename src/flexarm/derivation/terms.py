"""``sp.factor_terms`` of the derivation's sums of monomials, the same expression in a fraction of the time.

The code generator pulls the common factors out of every coefficient of the equations (for n = 3 about 230
sums of up to a few hundred monomials) and case 1's Lagrange step does the same for every Christoffel
coefficient. SymPy's ``factor_terms`` spends most of that time in ``gcd_terms``, whose ``Term``/``Factors``
objects compare each exponent dictionary with ``S.One`` (``factors in (None, S.One)``), which sympifies the
dictionary into a sorted ``Dict``. :func:`factor_terms` follows SymPy's own steps, with SymPy's functions, and
only that ``gcd_terms`` step is done on plain dictionaries of exponents, for sums whose terms are monomials
(:func:`is_plain_monomial`); anything else goes to ``sp.factor_terms`` itself. A test compares the two on
every coefficient of the shipped models.
"""

from __future__ import annotations

import sympy as sp
from sympy.core.mul import _keep_coeff


def is_plain_factor(factor: sp.Expr) -> bool:
    """A symbol, or sin/cos of a symbol, or one of these to a nonzero integer power."""
    base, exp = factor.as_base_exp()
    if factor is not base and not exp.is_Integer:
        return False
    return base.is_Symbol or (isinstance(base, (sp.sin, sp.cos)) and base.args[0].is_Symbol)


def is_plain_monomial(term: sp.Expr) -> bool:
    """A rational number times :func:`is_plain_factor` factors (the terms of the expanded equations)."""
    coeff, factors = term.as_coeff_mul()
    return coeff.is_Rational and all(is_plain_factor(f) for f in factors)


def factor_terms(expr: sp.Expr) -> sp.Expr:
    """``sp.factor_terms(expr)`` (default options), exactly; faster for a sum of plain monomials.

    SymPy's steps for an Add (``exprtools.factor_terms``, inner ``do``): the content and primitive part
    (``as_content_primitive``); each term of the primitive part through ``do``, which leaves a plain monomial
    as it is; a common sign pulled out; ``gcd_terms(isprimitive=True, clear=False, fraction=False)``
    (:func:`_gcd_terms_of_monomials`); the content put back (``_keep_coeff``).
    """
    expr = sp.sympify(expr)
    if not expr.is_Add or not all(is_plain_monomial(t) for t in expr.args):
        return sp.factor_terms(expr)
    cont, p = expr.as_content_primitive(radical=False, clear=False)
    if not p.is_Add:
        return sp.factor_terms(expr)
    list_args = list(p.args)
    if not any(a.as_coeff_Mul()[0].extract_multiplicatively(-1) is None for a in list_args):
        cont = -cont
        list_args = [-a for a in list_args]
    return _keep_coeff(cont, _gcd_terms_of_monomials(list_args), clear=False, sign=True)


def _gcd_terms_of_monomials(terms: list) -> sp.Expr:
    """``gcd_terms(Add(*terms), isprimitive=True, clear=False, fraction=False)`` for two or more plain
    monomials: SymPy's ``_gcd_terms`` (each term as coefficient, numerator and denominator exponents; their gcd,
    the rational gcd and the least power of each common base; each term divided by it) on dictionaries, then
    ``gcd_terms``'s own ending."""
    parsed = []
    for t in terms:
        coeff, factors = t.as_coeff_mul()
        numer: dict = {}
        denom: dict = {}
        for f in factors:
            base, exp = f.as_base_exp()
            exp = int(exp)
            if exp > 0:
                numer[base] = numer.get(base, 0) + exp
            else:
                denom[base] = denom.get(base, 0) - exp
        parsed.append((coeff, numer, denom))
    g_coeff, g_numer, g_denom = parsed[0]
    for coeff, numer, denom in parsed[1:]:
        g_coeff = g_coeff.gcd(coeff)
        g_numer = {b: min(e, numer[b]) for b, e in g_numer.items() if b in numer}
        g_denom = {b: min(e, denom[b]) for b, e in g_denom.items() if b in denom}

    def as_expr(coeff, numer, denom):  # Term.as_expr
        return coeff * (sp.Mul(*[b**e for b, e in numer.items()]) / sp.Mul(*[b**e for b, e in denom.items()]))

    numers = []
    for coeff, numer, denom in parsed:
        q_numer = {b: e - g_numer.get(b, 0) for b, e in numer.items()}
        q_denom = {b: e - g_denom.get(b, 0) for b, e in denom.items()}
        numers.append(as_expr(coeff / g_coeff, {b: e for b, e in q_numer.items() if e},
                              {b: e for b, e in q_denom.items() if e}))
    cont = as_expr(g_coeff, g_numer, g_denom)
    numer_sum = sp.Add(*numers)
    # gcd_terms after _gcd_terms (clear=False; the denominator is 1 without fraction)
    coeff, factors = cont.as_coeff_Mul()
    c, _coeff = coeff.as_coeff_Mul()
    if not c.is_Integer and numer_sum.is_Add:
        n, d = c.as_numer_denom()
        _numer = numer_sum / d
        if any(a.as_coeff_Mul()[0].is_Integer for a in _numer.args):
            numer_sum = _numer
            coeff = n * _coeff
    return _keep_coeff(coeff, factors * numer_sum / sp.S.One, clear=False)
