"""Symbolic model of the report's arm (case 2): kinematics, energies, virtual work, Lagrange's equations.

Everything here follows Section 2 of the report; nothing is transcribed from the printed equations of
motion (Appendix II) or the FORTRAN listing, which serve only as cross-checks (see ``docs/errata.md``).

Generalized coordinates (the report's symbols), in this order::

    r, theta, phi, q1_1 .. q1_n, q2_1 .. q2_n

``q1_i`` (the report's ``q1i``) are the modal coordinates of the deflection V in the plane of θ (along j),
``q2_i`` those of the deflection W out of that plane (along k).  The body frame (i, j, k) has i along the
arm, rotates with Ω = φ̇ sinθ i + φ̇ cosθ j + θ̇ k (report eq. 2), and gravity is −g(sinθ i + cosθ j).

Shape-function integrals are kept as symbols (``I_x{a}_{factors}``) and filled numerically from Gauss
quadrature at run time; that keeps the expressions small and the same derivation valid for any mode set.
Factor letters: ``P{i}`` = Φ_i(ξ), ``D{i}`` = Φ_i'(ξ), ``E{i}`` = Φ_i''(ξ) (derivatives with respect to
ξ = y/r).  Tip values Φ_i(1) are ``Pt{i}``; midpoint values Φ_i(1/2) are ``Pm{i}``.

The derivation's steps (each derivative, each integral and its terms, each row of the equations, the stages of
:func:`derive`) call :func:`flexarm.interrupts.check`: a Ctrl-C whose KeyboardInterrupt something swallowed
(a finaliser) ends the derivation at its next step, not after minutes of SymPy (n = 8), and nothing else
changes (the check reads a flag).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp
from sympy.polys.domains import QQ
from sympy.polys.rings import ring

from .. import interrupts
from .terms import coefficients_by_monomial, factor_terms, is_expanded

#: Constant parameters that enter the equations, in the order of the generated code's ``p`` vector
#: (the modal symbols follow them).  Units: kg, m, kg/m, N·m², m/s².
PHYSICAL_PARAMETERS = ("m1", "mp", "L1", "L2", "mu", "EI", "g")


@dataclass
class DerivedModel:
    """Symbolic results of the derivation for ``n`` modes per transverse direction."""

    n: int
    q: list  # generalized coordinates
    qd: list  # generalized velocities
    params: list  # physical parameter symbols, PHYSICAL_PARAMETERS order
    modal: list = field(default_factory=list)  # modal constant symbols (integrals, tip, midpoint values)
    integrals: dict = field(default_factory=dict)  # symbol name -> (power of ξ, ((derivative, mode), ...))
    kinetic: sp.Expr = None
    potential_gravity_distributed: sp.Expr = None
    potential_gravity_lumped: sp.Expr = None
    potential_strain: sp.Expr = None
    # Axial-force (geometric) stiffening, eq. 30–31: the "potential" ½∫T (V'² + W'²) split by the
    # origin of the tension T: centripetal part and gravity part (the latter with the report's sign).
    axial_energy_centripetal: sp.Expr = None
    axial_energy_gravity: sp.Expr = None
    mass_matrix: sp.Matrix = None
    inertial_forces: sp.Matrix = None  # ∂T/∂q − Ṁ q̇  (so that M q̈ = inertial + generalized forces)
    # The rows of inertial_forces expanded (each equal to its sp.expand), where the derivation has them at no
    # cost; the code generator starts from them (None: it expands inertial_forces itself).
    inertial_forces_expanded: list | None = None
    forces: dict = field(default_factory=dict)  # name -> sp.Matrix generalized force vector

    @property
    def dof(self) -> int:
        return 3 + 2 * self.n


def body_velocity_squared(axial_rate, thd, phd, s, c, x, V, W, V_dot, W_dot):
    """|Ṙ|² of a point at R = x i + V j + W k of the body frame, Ṙ = δR/δt + Ω × R (report eqs. 3, 5, 7).

    ``axial_rate`` is ẋ (ṙ for material of beam 2, which slides; 0 for beam 1), ``V_dot``, ``W_dot`` the
    material rates of the deflections, Ω = φ̇ sinθ i + φ̇ cosθ j + θ̇ k (eq. 2) with ``s``, ``c`` = sinθ, cosθ.
    """
    v_i = axial_rate + phd * c * W - thd * V
    v_j = V_dot + thd * x - phd * s * W
    v_k = W_dot + phd * s * V - phd * c * x
    return v_i**2 + v_j**2 + v_k**2


def total_derivative(expr, var, dependents=None, differentiators: dict | None = None):
    """∂expr/∂var including symbols that depend on ``var``: ``dependents`` maps a symbol d to
    {variable: ∂d/∂variable} (e.g. the start of the overlap of the two beams, a function of r).
    ``differentiators``: as :func:`derivative`."""
    interrupts.check()  # (a step of the derivation: a swallowed Ctrl-C ends it here)
    out = derivative(expr, var, differentiators)
    for d, grads in (dependents or {}).items():
        g = grads.get(var, 0)
        if g != 0:
            out += g * derivative(expr, d, differentiators)
    return out


def derivative(expr, var, differentiators: dict | None = None):
    """``sp.diff(expr, var)`` for a symbol ``var``: the same expression, built by SymPy's own rules for the nodes
    the derivation has (Add, Mul by the Leibniz rule, integer powers, sin, cos, symbols, numbers) with the same
    constructors in the same order, without ``Derivative``'s dispatch (its checks and the walk of every result
    for unevaluated derivatives, most of ``diff``'s time on these expressions); any other node is left to
    ``sp.diff``.  ``differentiators`` (optional, {var: differentiator}) keeps the derivatives of the
    subexpressions for the next call: the Jacobians differentiate many expressions that share terms (M is
    symmetric)."""
    if not isinstance(var, sp.Symbol):
        return sp.diff(expr, var)
    if differentiators is None:
        return _Differentiator(var)(sp.sympify(expr))
    if var not in differentiators:
        differentiators[var] = _Differentiator(var)
    return differentiators[var](sp.sympify(expr))


class _Differentiator:
    """∂/∂var by SymPy's rules (see :func:`derivative`), each distinct subexpression differentiated once."""

    def __init__(self, var):
        self.var = var
        self._done = {}

    def __call__(self, e):
        if self.var not in e.free_symbols:  # Derivative's quick exit
            return sp.S.Zero
        try:
            return self._done[e]
        except KeyError:
            pass
        out = self._done[e] = self._rule(e)
        return out

    def _rule(self, e):
        d = self
        if e.is_Symbol:  # (var itself: the other symbols left above)
            return sp.S.One
        if e.is_Add:  # Add._eval_derivative
            return sp.Add(*[d(a) for a in e.args])
        if e.is_Mul:  # Mul._eval_derivative_n_times, n = 1 (general Leibniz rule; SymPy's Add and Mul are canonical)
            args = e.args
            # A factor free of var contributes the product with a 0 in it, which is 0 unless another factor is
            # infinite (then nan, as SymPy's Mul makes it): left out of the sum, it changes nothing, and most
            # factors of a term are free of any one variable, so most of the products are never built.
            zero_product_is_zero = not any(a.is_finite is False for a in args)
            terms = []
            for i in range(len(args)):
                di = d(args[i])
                if di is sp.S.Zero and zero_product_is_zero:
                    continue
                terms.append(sp.Mul(*[di if j == i else a for j, a in enumerate(args)]))
            return sp.Add(*terms)
        if e.is_Pow and e.exp.is_Integer:  # Pow._eval_derivative with a constant exponent (dexp·log(base) = 0)
            return e * (sp.S.Zero + d(e.base) * e.exp / e.base)
        if isinstance(e, (sp.sin, sp.cos)):  # Function._eval_derivative
            da = d(e.args[0])
            if da.is_zero:
                return sp.Add()
            df = sp.cos(e.args[0]) if isinstance(e, sp.sin) else -sp.sin(e.args[0])
            return sp.Add(df * da)
        return sp.diff(e, self.var)


def lagrange(T, q, qd, dependents=None, expanded: bool = False):
    """Mass matrix and inertial forces of Lagrange's equations for a kinetic energy T quadratic in q̇.

    Returns ``(M, h)`` with M = ∂²T/∂q̇∂q̇ and h = ∂T/∂q − (∂p/∂q) q̇, p = ∂T/∂q̇, so that
    M q̈ = h − ∂V/∂q + Q (all constraints scleronomic).  ``dependents`` as :func:`total_derivative`.
    With ``expanded``, ``(M, h, h_expanded)``: also the list of h's rows expanded (each equal to ``sp.expand`` of
    the row, computed in the polynomial ring without expanding), or None where the ring does not apply.
    """
    dof = len(q)
    fast = _PolynomialDerivatives.of(T, [*q, *qd]) if not dependents else None
    if fast is not None:
        # the same derivatives as sp.diff's, term by term, in a sparse polynomial ring (~100 times faster for the
        # expanded T of n >= 2 modes); the expressions are then combined exactly as below
        momentum = [fast.diff(fast.element, v) for v in qd]
        Mmat = sp.Matrix(dof, dof, lambda i, j: fast.expr(fast.diff(momentum[i], qd[j])))
        h = sp.Matrix(
            [fast.expr(fast.diff(fast.element, q[k]))
             - sum(fast.expr(fast.diff(momentum[k], q[l])) * qd[l] for l in range(dof)) for k in range(dof)]
        )
        if not expanded:
            return Mmat, h
        # the ring's sum of monomials is the canonical sum sp.expand makes of the row: the same monomials with the
        # same rational coefficients (1/x is a ring generator of its own, but no monomial of T has both x and 1/x,
        # so no derivative has, and ring monomials and SymPy's correspond one to one)
        h_expanded = [fast.expr(fast.diff(fast.element, q[k])
                                - sum((fast.diff(momentum[k], q[l]) * fast.generator(qd[l]) for l in range(dof)),
                                      fast.ring.zero))
                      for k in range(dof)]
        return Mmat, h, h_expanded
    momentum = [sp.diff(T, v) for v in qd]
    Mmat = sp.Matrix(dof, dof, lambda i, j: sp.diff(momentum[i], qd[j]))
    h = sp.Matrix(
        [total_derivative(T, q[k], dependents)
         - sum(total_derivative(momentum[k], q[l], dependents) * qd[l] for l in range(dof)) for k in range(dof)]
    )
    return (Mmat, h, None) if expanded else (Mmat, h)


class _PolynomialDerivatives:
    """An expanded expression that is a polynomial in symbols, their reciprocals and sin/cos of symbols, held as an
    element of a sparse polynomial ring over QQ (sin x, cos x and 1/x are generators of their own), so that its
    partial derivatives are ring operations instead of SymPy's term-by-term ``diff``.  :meth:`expr` turns a ring
    element back into the SymPy expression that ``sp.diff`` of the expression gives: the Add of the canonical
    monomials (SymPy's Add and Mul are canonical, so the same terms give the same expression)."""

    def __init__(self, poly_ring, element, placeholders, chain):
        self.ring, self.element = poly_ring, element
        self._back = placeholders  # ring generator -> the SymPy factor it stands for (with its exponent's sign)
        self._chain = chain  # variable -> [(ring generator g, ring element dg/dvariable)]

    @classmethod
    def of(cls, expr, variables):
        """The ring form of ``expr``, or None where it is not a sum of monomials of that kind (then SymPy's diff
        is used)."""
        terms = []
        symbols, trig, inverse = set(), set(), set()
        for term in sp.Add.make_args(expr):
            coeff, factors = term.as_coeff_mul()
            if not coeff.is_Rational:
                return None
            parsed = []
            for factor in factors:
                base, exp = factor.as_base_exp()
                if not (exp.is_Integer and exp != 0):
                    return None
                if base.is_Symbol:
                    (symbols if exp > 0 else inverse).add(base)
                elif isinstance(base, (sp.sin, sp.cos)) and base.args[0].is_Symbol and exp > 0:
                    trig.add(base.args[0])
                else:
                    return None
                parsed.append((base, int(exp)))
            terms.append((coeff, parsed))
        symbols |= {v for v in variables if v.is_Symbol}
        gens = sorted(symbols, key=sp.default_sort_key)
        factor_of = {s: s for s in gens}
        for x in sorted(trig, key=sp.default_sort_key):
            factor_of[sp.Dummy(f"sin_{x}")] = sp.sin(x)
            factor_of[sp.Dummy(f"cos_{x}")] = sp.cos(x)
        for x in sorted(inverse, key=sp.default_sort_key):
            factor_of[sp.Dummy(f"inv_{x}")] = 1 / x
        names = list(factor_of)
        R, *ring_gens = ring(names, QQ)
        index = {factor_of[g]: i for i, g in enumerate(names)}
        data = {}
        for coeff, parsed in terms:
            monomial = [0] * len(names)
            for base, exp in parsed:
                key = base if exp > 0 else 1 / base
                monomial[index[key]] += abs(exp)
            monomial = tuple(monomial)
            data[monomial] = data.get(monomial, QQ.zero) + QQ(int(coeff.p), int(coeff.q))
        element = R.from_dict({m: c for m, c in data.items() if c})
        gen_of = {factor_of[g]: ring_gens[i] for i, g in enumerate(names)}
        chain = {}
        for x in trig:
            s, c = gen_of[sp.sin(x)], gen_of[sp.cos(x)]
            chain.setdefault(x, []).extend([(s, c), (c, -s)])
        for x in inverse:
            u = gen_of[1 / x]
            chain.setdefault(x, []).append((u, -u**2))
        back = {ring_gens[i]: factor_of[g] for i, g in enumerate(names)}
        return cls(R, element, back, {v: ([(gen_of[v], None)] if v in gen_of else []) + chain.get(v, [])
                                     for v in variables})

    def generator(self, variable):
        """The ring generator of a symbol among the variables."""
        return next(g for g, dg in self._chain[variable] if dg is None)

    def diff(self, element, variable):
        """∂element/∂variable (a ring element)."""
        interrupts.check()
        out = self.ring.zero
        for g, dg in self._chain[variable]:
            d = element.diff(g)
            if d:
                out += d if dg is None else d * dg
        return out

    def expr(self, element):
        """The SymPy expression of a ring element (the Add of its monomials)."""
        interrupts.check()
        factors = list(self._back.values())
        domain = self.ring.domain
        return sp.Add(*[sp.Mul(domain.to_sympy(coeff), *[f**e for f, e in zip(factors, monomial) if e])
                        for monomial, coeff in element.terms()])


def lagrange_from_mass_matrix(T, q, qd, dependents=None):
    """:func:`lagrange` by way of the mass matrix: M read off T's coefficients in q̇, then
    h_k = −Σ_ij Γ_kij q̇_i q̇_j with Γ_kij = ∂M_kj/∂q_i − ½ ∂M_ij/∂q_k (M symmetric), each h_k returned
    grouped by the monomials q̇_i q̇_j (as :func:`flexarm.derivation.codegen.grouped_by_monomials` would).

    The same equations in a different symbolic form, about 2.5 times faster to derive for the larger case-1
    models than differentiating the whole expanded T (case 2 keeps :func:`lagrange`, so its generated code
    stays as shipped).
    """
    dof = len(q)
    M = sp.zeros(dof, dof)
    # T's coefficients in q̇ as sp.Poly(T, *qd).terms() gives them (T comes expanded: Poly would not change it)
    coefficients = coefficients_by_monomial(T, tuple(qd)) if is_expanded(T) else None
    for monomial, coeff in (sp.Poly(T, *qd).terms() if coefficients is None else coefficients.items()):
        idx = [i for i, e in enumerate(monomial) for _ in range(e)]
        if len(idx) != 2:
            raise ValueError("the kinetic energy is not a quadratic form in the rates")
        i, j = idx
        if i == j:
            M[i, i] += 2 * coeff
        else:
            M[i, j] += coeff
            M[j, i] += coeff
    dM = [[[sp.Integer(0)] * dof for _ in range(dof)] for _ in range(dof)]
    for i in range(dof):
        for j in range(i, dof):
            if M[i, j] == 0:
                continue
            present = M[i, j].free_symbols
            for l in range(dof):
                if q[l] in present or any(q[l] in g and d in present for d, g in (dependents or {}).items()):
                    dM[l][i][j] = dM[l][j][i] = total_derivative(M[i, j], q[l], dependents)
    h = []
    for k in range(dof):
        interrupts.check()
        terms = []
        for i in range(dof):
            for j in range(i, dof):
                gamma = dM[k][i][j] / 2 - dM[i][k][j]
                if j != i:
                    gamma += dM[k][j][i] / 2 - dM[j][k][i]
                if gamma != 0:
                    coeff = gamma if is_expanded(gamma) else sp.expand(gamma)  # (expand would not change it)
                    if coeff != 0:
                        # already in the form codegen.grouped_by_monomials gives (common factors pulled out)
                        terms.append(factor_terms(coeff) * qd[i] * qd[j])
        h.append(sp.Add(*terms))
    return M, sp.Matrix(h)


def negative_gradient(U, q, only_flexible=False, n_rigid=3, dependents=None):
    """−∂U/∂q as a column; with ``only_flexible`` the rows of the ``n_rigid`` rigid coordinates are 0."""
    fast = _PolynomialDerivatives.of(U, q) if not dependents else None  # sp.diff's derivatives, faster

    def derivative(k):
        return fast.expr(fast.diff(fast.element, q[k])) if fast is not None else total_derivative(U, q[k], dependents)

    return sp.Matrix([0 if (only_flexible and k < n_rigid) else -derivative(k) for k in range(len(q))])


class _IntegralRegistry:
    """Maps monomials in (ξ, Φ_i, Φ_i', Φ_i'') to named integral symbols over ξ ∈ [0, 1]."""

    def __init__(self, n: int):
        self.n = n
        self.xi = sp.Symbol("xi")
        self.P = [sp.Symbol(f"P{i + 1}") for i in range(n)]
        self.D = [sp.Symbol(f"D{i + 1}") for i in range(n)]
        self.E = [sp.Symbol(f"E{i + 1}") for i in range(n)]
        self._order = {}
        for i in range(n):
            self._order[self.P[i]] = (0, i + 1)
            self._order[self.D[i]] = (1, i + 1)
            self._order[self.E[i]] = (2, i + 1)
        self.symbols: dict[str, sp.Symbol] = {}
        self.specs: dict[str, tuple] = {}

    @property
    def gens(self):
        return [self.xi, *self.P, *self.D, *self.E]

    def integrate(self, integrand: sp.Expr) -> sp.Expr:
        """∫_0^1 integrand dξ, with every shape-function monomial replaced by a named symbol."""
        interrupts.check()
        expanded = sp.expand(integrand)
        interrupts.check()
        # sp.Poly(expanded, *self.gens, expand=False).terms()'s coefficients, without Poly's cost where it can
        coefficients = coefficients_by_monomial(expanded, tuple(self.gens))
        total = sp.Integer(0)
        for exponents, coeff in (sp.Poly(expanded, *self.gens, expand=False).terms() if coefficients is None
                                 else coefficients.items()):
            interrupts.check()
            power = exponents[0]
            factors = []
            for gen, e in zip(self.gens[1:], exponents[1:]):
                factors.extend([self._order[gen]] * e)
            factors = tuple(sorted(factors))
            total += coeff * self._symbol(power, factors)
        return total

    def _symbol(self, power: int, factors: tuple) -> sp.Expr:
        if not factors:  # a pure polynomial in ξ integrates exactly
            return sp.Rational(1, power + 1)
        letters = "PDE"
        name = f"I_x{power}_" + "".join(f"{letters[d]}{i}" for d, i in factors)
        if name not in self.symbols:
            self.symbols[name] = sp.Symbol(name)
            self.specs[name] = (power, factors)
        return self.symbols[name]


def coordinate_names(n: int) -> list[str]:
    """Names of the generalized coordinates for ``n`` modes: r, theta, phi, q1_1.., q2_1.."""
    return ["r", "theta", "phi"] + [f"q1_{i + 1}" for i in range(n)] + [f"q2_{i + 1}" for i in range(n)]


def derive(n: int) -> DerivedModel:
    """Derive the equations of motion of the report's arm with ``n`` assumed modes per direction.

    Returns the kinetic and potential energies, the generalized forces of the report's extra terms
    and the mass matrix and inertial force vector from Lagrange's equations,

        M(q) q̈ = h(q, q̇) − ∂V/∂q + Q,     h = ∂T/∂q − Ṁ q̇,

    where Q collects the control inputs and the optional report terms.
    """
    if not isinstance(n, int) or n < 0:
        raise ValueError(f"modes.n = {n!r} is out of range: must be an integer >= 0")
    names = coordinate_names(n)
    q = [sp.Symbol(s) for s in names]
    qd = [sp.Symbol(s + "_dot") for s in names]
    r, th, ph = q[:3]
    rd, thd, phd = qd[:3]
    a, b = q[3 : 3 + n], q[3 + n :]
    ad, bd = qd[3 : 3 + n], qd[3 + n :]
    m1, mp, L1, L2, mu, EI, g = params = sp.symbols(PHYSICAL_PARAMETERS, positive=True)
    reg = _IntegralRegistry(n)
    xi, P, D, E = reg.xi, reg.P, reg.D, reg.E
    Pt = [sp.Symbol(f"Pt{i + 1}") for i in range(n)]  # Φ_i(1)
    Pm = [sp.Symbol(f"Pm{i + 1}") for i in range(n)]  # Φ_i(1/2)
    s, c = sp.sin(th), sp.cos(th)
    Omega2 = thd**2 + phd**2 * c**2  # squared rate of the arm axis (centripetal factor)

    # --- Kinetic energy -------------------------------------------------------------------------
    # Beam 1: thin rod rotating about O (eqs. 18–21).
    T1 = m1 * L1**2 / 6 * (phd**2 * c**2 + thd**2)
    # Part of beam 2 inside beam 1: rigid, mass mu(L2 − r), centre at L1 − (L2 − r)/2 (eqs. 22–25).
    inside = L2 - r
    xc = L1 - inside / 2
    T2 = mu * inside / 2 * (rd**2 + xc**2 * Omega2) + mu * inside**3 / 24 * Omega2
    # Protruding part: material point at y = r ξ slides out at ṙ; V, W = Σ Φ_i(y/r) q_i, so following the
    # point, dΦ_i/dt = Φ_i'(ξ) ξ̇ with ξ̇ = ṙ (1 − ξ)/r (eqs. 6–7, 16–17, 26).
    x = L1 + r * xi
    V = sum(P[i] * a[i] for i in range(n))
    W = sum(P[i] * b[i] for i in range(n))
    V_dot = sum(P[i] * ad[i] + D[i] * (1 - xi) * rd / r * a[i] for i in range(n))
    W_dot = sum(P[i] * bd[i] + D[i] * (1 - xi) * rd / r * b[i] for i in range(n))

    def velocity_squared(x, V, W, V_dot, W_dot):
        return body_velocity_squared(rd, thd, phd, s, c, x, V, W, V_dot, W_dot)

    T3 = mu * r / 2 * reg.integrate(velocity_squared(x, V, W, V_dot, W_dot))
    # Payload: point mass at the tip ξ = 1, where the sliding term (1 − ξ) vanishes (eq. 27).
    V_tip = sum(Pt[i] * a[i] for i in range(n))
    W_tip = sum(Pt[i] * b[i] for i in range(n))
    Tp = mp / 2 * velocity_squared(
        L1 + r, V_tip, W_tip, sum(Pt[i] * ad[i] for i in range(n)), sum(Pt[i] * bd[i] for i in range(n))
    )
    T = sp.expand(T1 + T2 + T3 + Tp)
    interrupts.check()

    # --- Potential energy (eq. 32); gravity enters here only, never again as virtual work ---------
    height_rigid = (
        m1 * L1 / 2 + mu * inside * xc + mu * r * (L1 + r / 2) + mp * (L1 + r)
    ) * s  # = {m1 L1/2 + m2 (L1 + r − L2/2) + mp (L1 + r)} sinθ
    V_grav_common = g * (height_rigid + mp * c * V_tip)
    V_grav_dist = sp.expand(V_grav_common + g * c * mu * r * reg.integrate(V))
    V_grav_lumped = sp.expand(V_grav_common + g * c * mu * r * sum(Pm[i] * a[i] for i in range(n)))
    Vpp = sum(E[i] * a[i] for i in range(n))
    Wpp = sum(E[i] * b[i] for i in range(n))
    V_strain = sp.expand(EI / (2 * r**3) * reg.integrate(Vpp**2 + Wpp**2))
    interrupts.check()

    # Axial-force stiffening (eqs. 30–31): ½ ∫_0^r T(y) (V_y² + W_y²) dy = (1/2r) ∫_0^1 T (V_ξ² + W_ξ²) dξ.
    slope2 = sum(D[i] * a[i] for i in range(n)) ** 2 + sum(D[i] * b[i] for i in range(n)) ** 2
    tension_centripetal = mu * Omega2 * (L1 * r * (1 - xi) + r**2 * (1 - xi**2) / 2) + mp * (L1 + r) * Omega2
    tension_gravity = (mp + mu * r * (1 - xi)) * g * s  # the report's sign: tension when raised
    U_ax_c = sp.expand(reg.integrate(tension_centripetal * slope2) / (2 * r))
    U_ax_g = sp.expand(reg.integrate(tension_gravity * slope2) / (2 * r))
    interrupts.check()

    # --- Lagrange's equations ----------------------------------------------------------------------
    Mmat, h, h_expanded = lagrange(T, q, qd, expanded=True)
    interrupts.check()

    def neg_grad(U, only_flexible=False):
        return negative_gradient(U, q, only_flexible=only_flexible)

    # Eq. 37 distributed transverse load p(y) (the report's cumulative form), virtual work ∫ p δV dy on the
    # in-plane modes only (eq. 38f: none on q2).
    p_load = 2 * mu * thd * rd * (r * xi) + mu * phd**2 * c * s * (L1 * r * xi + (r * xi) ** 2 / 2)
    load = [0, 0, 0] + [r * reg.integrate(p_load * P[i]) for i in range(n)] + [0] * n

    return assemble_model(
        DerivedModel, n=n, q=q, qd=qd, params=params, registry=reg, tip_values=Pt, midpoint_values=Pm, kinetic=T,
        gravity_distributed=V_grav_dist, gravity_lumped=V_grav_lumped, strain=V_strain,
        axial_centripetal=U_ax_c, axial_gravity=U_ax_g, mass_matrix=Mmat, inertial_forces=h, load=load,
        neg_grad=neg_grad, inertial_forces_expanded=h_expanded)


def assemble_model(cls, *, n, q, qd, params, registry, tip_values, midpoint_values, kinetic, gravity_distributed,
                   gravity_lumped, strain, axial_centripetal, axial_gravity, mass_matrix, inertial_forces, load,
                   neg_grad, **extra):
    """The derived model ``cls(...)`` (:class:`DerivedModel` or a subclass) from the energies, Lagrange's M and h
    and the eq. 37 load: the generalized forces of every term of
    :data:`flexarm.derivation.codegen.FORCE_TERMS`, and the modal symbols in the order of the ``p`` vector."""
    forces = {
        "gravity_distributed": neg_grad(gravity_distributed),
        "gravity_lumped": neg_grad(gravity_lumped),
        "elastic": neg_grad(strain),
        # The report applies the axial stiffening to the flexible equations only (Appendix II).
        "axial_centripetal": neg_grad(axial_centripetal, only_flexible=True),
        "axial_gravity": neg_grad(axial_gravity, only_flexible=True),
        "distributed_load": sp.Matrix([sp.expand(e) for e in load]),
    }
    interrupts.check()
    modal = sorted(registry.symbols.values(), key=lambda sym: sym.name) + list(tip_values) + list(midpoint_values)
    return cls(
        n=n,
        q=q,
        qd=qd,
        params=list(params),
        modal=modal,
        integrals=dict(sorted(registry.specs.items())),
        kinetic=kinetic,
        potential_gravity_distributed=gravity_distributed,
        potential_gravity_lumped=gravity_lumped,
        potential_strain=strain,
        axial_energy_centripetal=axial_centripetal,
        axial_energy_gravity=axial_gravity,
        mass_matrix=mass_matrix,
        inertial_forces=inertial_forces,
        forces=forces,
        **extra,
    )
