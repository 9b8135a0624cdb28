"""Many closed loops advanced LANES at a time with SIMD: the vectorised environment's fast path.

:class:`LaneAdvance` advances the arms of a :class:`~flexarm.compiled.batch.BatchAdvance` table in a pool of
:data:`LANES` lanes, in structure-of-arrays form (``_lanes_template.py``), with DOP853 with each lane's own step
size and error control.  The closed loop's right-hand side is generated for the model and the arms' structure
(:func:`rhs_source`): the same SymPy-derived expressions the kernel emits, with the drives, the state checks and
the Cholesky solve of the free coordinates, as one straight-line loop body over a block of lanes
(:func:`vector_block`: 4 with AVX2, 8 with AVX-512), every index a constant, which LLVM compiles to one vector
instruction of the host's width per operation; the error norms and the condition-number witness likewise.  Each
arm takes the steps the kernel would take for it, the operations in the kernel's order, so its bits.

A step it does not take (an event's witness changing sign, a failed evaluation, the initial-step rule after a
reset, a grid sample inside the step, a structure it does not cover: :func:`lane_structure`) leaves the arm's
arrays as they were and is reported as ``LANE_DECLINED``: the caller takes it through the kernel
(:class:`~flexarm.compiled.batch.BatchAdvance`), which handles everything.

Compiled once per model, structure, lane count, block and host (numba, ``cache=True``: the assembled module is
written to the artefact cache, ``flexarm.compiled.build.cache_dir()``, and its machine code cached beside it by numba).
"""

from __future__ import annotations

import ast
import re
from functools import cache
from pathlib import Path

import numpy as np

from . import _dop853 as _dop
from . import _layout as _L
from ._intrinsics import parse_block
from .build import target_cpu
from .modules import cached_module, module_digest

__all__ = ["BLOCK_AVX2", "BLOCK_AVX512", "LANES", "LANE_DECLINED", "LaneAdvance", "lane_structure", "rhs_source",
           "vector_block"]

#: Lanes of the pool.  Measured on an AVX2 machine (Reach-v0, 64 arms, uniform random actions, blocks of 4): 8 lanes
#: 13.6-14.7 us per arm step, 4 lanes 15.7 (more loop overhead), 16 lanes 15.3-15.7 and 32 lanes 19.9 (lanes idle at
#: the end of a step: the last arms to finish hold them).  Measured again on an AVX-512 host (AMD EPYC znver5, blocks
#: of 8, the lanes' CPU per arm step alternating in one process): 8 lanes 4.27 us, 16 lanes 5.41 (the same reason).
LANES = 8
#: Lanes evaluated together (:func:`vector_block`): one vector register of float64, 4 with AVX2, 8 with AVX-512.
#: The right-hand side, the error norms and the condition-number witness are evaluated for the blocks of BLOCK
#: lanes up to the last running lane (with LANES > BLOCK the running lanes are moved down as the others finish,
#: once no arm is waiting): an arm that needs more attempts than the rest then runs at the cost of one block, not
#: of LANES lanes.  LLVM compiles a block's straight-line body to one vector instruction per operation (the machine
#: code of the generated right-hand side: AVX2 ymm registers for blocks of 4; for blocks of 8 on an AVX-512 host
#: zmm registers, the same ~2000 arithmetic instructions for twice the lanes): on the AVX-512 host (AMD EPYC
#: znver5) 8 lanes in one block of 8 took 4.27 us of the lanes' CPU per arm step against 5.12 in two blocks of 4
#: (alternating in one process, medians of 9; the same steps and bits).
BLOCK_AVX2 = 4
BLOCK_AVX512 = 8
#: Code of an arm whose step the lanes left to the kernel (its arrays untouched).
LANE_DECLINED = -2
_TEMPLATE = Path(__file__).with_name("_lanes_template.py")
_SUPPORTED_EVENTS = (_L.EVENT_LINEAR, _L.EVENT_CONDITION)


def vector_block(target: str | None = None) -> int:
    """The lanes evaluated together (the generated loops' block): one vector register of float64 of the target.

    Part of the lanes' module text, so of its digest: a host of the other kind (or ``NUMBA_CPU_NAME=generic``)
    builds and caches its own module.  Each lane's operations are the same either way (the width of the vector
    instructions does not change a lane's arithmetic), so its bits.

    Parameters
    ----------
    target : str, optional
        The compilation target of numba, as :func:`flexarm.compiled.build.target_cpu` gives it (``name|features``,
        ``|avx=...`` where NUMBA_ENABLE_AVX is set); default: this process's.

    Returns
    -------
    int
        :data:`BLOCK_AVX512` (8) where the target has AVX-512 (``+avx512f``, AVX not disabled), else
        :data:`BLOCK_AVX2` (4).
    """
    target = target_cpu() if target is None else target
    parts = target.split("|")
    features = parts[1].split(",") if len(parts) > 1 else []
    avx_off = any(p in ("avx=0", "avx=") for p in parts[2:])
    return BLOCK_AVX512 if "+avx512f" in features and not avx_off else BLOCK_AVX2


# ---------------------------------------------------------------------------------------------- generation
class _Rewrite(ast.NodeTransformer):
    """One block's expressions over the lanes: its subexpressions renamed per block, ``math.sin(θ)`` … read from
    the trigonometric rows (computed in a loop of their own: a call in the loop would keep LLVM from vectorising
    it), ``x ** k`` (k a positive integer) as the products numba's integer power computes (its loop would too)."""

    def __init__(self, local, prefix, trig, row="IN[(TRIG + {k}) * LANES + i]"):
        self.local, self.prefix, self.trig, self.row = local, prefix, trig, row

    def visit_Name(self, node):
        if node.id in self.local:
            return ast.copy_location(ast.Name(self.prefix + node.id, node.ctx), node)
        return node

    def visit_BinOp(self, node):
        self.generic_visit(node)
        if (isinstance(node.op, ast.Pow) and isinstance(node.right, ast.Constant) and type(node.right.value) is int
                and node.right.value >= 1):
            # numba's int_power: r = 1; while e: (r *= a if e odd); e >>= 1; a *= a  (1 * a is a, exactly)
            e, a, r = node.right.value, node.left, None
            while e:
                if e & 1:
                    r = a if r is None else ast.BinOp(r, ast.Mult(), a)
                e >>= 1
                if e:
                    a = ast.BinOp(a, ast.Mult(), a)
            return r
        return node

    def visit_Call(self, node):
        self.generic_visit(node)
        f = node.func
        if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and f.value.id == "math":
            key = (f.attr, ast.unparse(node.args[0]) if len(node.args) == 1 else None)
            if key[1] is None:
                raise ValueError(f"math.{f.attr} with {len(node.args)} arguments")
            if key not in self.trig:
                self.trig[key] = len(self.trig)
            return ast.Name(self.row.format(k=self.trig[key]), ast.Load())
        return node


# the rows of the lanes' parameter and scratch block R (one row of LANES values each), after the trigonometric rows:
# an arm's own values first (P up to PIVR: the template's _store keeps R_P up to R_BAD), then the scratch
_R_NAMES = ("P", "W", "U", "HELD", "AX", "PIVR", "BAD", "M", "LC", "KAPPA", "RUN")


def _r_rows(st, dof: int, ntrig: int) -> dict:
    """{row name: first row} of R for the structure ``st``, and "ROWS": R's rows.  TRIG: the trigonometric rows;
    P: the equations' parameters; W: the force weights; U: sat(u) per input; HELD per axis; AX per axis the
    leadscrew's inertia coefficients (a, b, c); PIVR: the pivot-ratio limit; BAD: the attempt's failure flag (NaN:
    an evaluation failed); M: the mass matrix and LC: its free block's Cholesky factor (row-major, LC lower) at the
    last evaluation, for the event witnesses; KAPPA: the free block's condition number (``_kappa``); RUN: 1.0 for
    a lane whose results are used (set before each evaluation's calls), 0.0 for an idle one (its trigonometric
    rows are not computed: the libm calls are about a quarter of an evaluation of a block of 8)."""
    nu, nf, naxes, nterms, npar = (int(st[k]) for k in (ST_NU, ST_NF, ST_NAXES, ST_NTERMS, ST_NP))
    sizes = {"P": npar, "W": nterms, "U": max(nu, 1), "HELD": max(naxes, 1), "AX": 3 * max(naxes, 1), "PIVR": 1,
             "BAD": 1, "M": dof * dof, "LC": max(nf * nf, 1), "KAPPA": 1, "RUN": 1}
    rows, at = {"TRIG": 0}, ntrig
    for name in _R_NAMES:
        rows[name] = at
        at += sizes[name]
    rows["ROWS"] = at
    return rows


# the structure vector's entries (lane_structure; the template's ST_* names)
ST_NX, ST_NZ, ST_NU, ST_NF, ST_ND, ST_NAXES, ST_GEOM, ST_NEV, ST_NTERMS, ST_NP = range(10)
ST_FREE = 10


def rhs_source(eom_text: str, st) -> tuple[str, dict]:
    """(source of ``_rhs(X, D, R)``, R's rows (:func:`_r_rows`)) for the generated equations module text
    ``eom_text`` and the structure vector ``st`` (:func:`lane_structure`'s, its ST_NP entry the number of the
    equations' parameters): the closed loop's derivative D of the LANES lanes' states X (rows q, q̇, z), as one
    straight-line loop body over the lanes, every index a constant (the structure is the module's): the checks of
    the state, the drives, M and f = h + Σ_j w_j G[j] + the inputs (the generated expressions), the free block's
    Cholesky solve, q̈; each lane's operations in the order of the kernel's ``_rhs_body`` for this structure (so
    its bits).  BAD (R's row) accumulates NaN where the kernel's evaluation would fail (v * 0 is 0 for a finite v
    and NaN otherwise: which failure does not matter, the kernel takes that step again)."""
    names = ("mass_matrix", "inertial_forces", "generalized_forces")
    blocks = [parse_block(eom_text, name) for name in names]
    args = {}
    for block in blocks:
        args.update(dict(block.arguments))
    dof = len(args["q"])
    nx, nu, nf, nd, naxes, geom = (int(st[k]) for k in (ST_NX, ST_NU, ST_NF, ST_ND, ST_NAXES, ST_GEOM))
    if nx != 2 * dof + int(st[ST_NZ]):
        raise ValueError(f"{nx} states: expected q, q̇ ({2 * dof}) and {int(st[ST_NZ])} held inputs")
    free = [int(v) for v in st[ST_FREE : ST_FREE + nf]]
    driven = [int(v) for v in st[ST_FREE + nf : ST_FREE + nf + nd]]
    oaxes = ST_FREE + nf + nd
    axes = [tuple(int(v) for v in st[oaxes + 4 * a : oaxes + 4 * a + 4]) for a in range(naxes)]
    targets = [int(v) for v in st[oaxes + 4 * naxes : oaxes + 4 * naxes + nu]]
    if len(args["p"]) != int(st[ST_NP]):
        raise ValueError(f"{len(args['p'])} parameters in the equations, {int(st[ST_NP])} in the structure")
    trig: dict = {}
    body: list = []
    out_m: dict = {}
    out_h: dict = {}
    out_g: dict = {}
    # the trigonometric rows of R first (their own loop: a call in the loop would keep LLVM from vectorising it)
    for prefix, block, out in zip(("m_", "h_", "g_"), blocks, (out_m, out_h, out_g)):
        rw = _Rewrite({n for n, _ in block.body}, prefix, trig, "R[({k}) * LANES + i]")
        for name, expr in block.body:
            body.append(f"{prefix}{name} = {ast.unparse(rw.visit(expr))}")
        for flat, expr in block.outputs:
            out[flat] = ast.unparse(rw.visit(expr))
    rows = _r_rows(st, dof, len(trig))
    grows = blocks[2].shape[0]
    taken = set(args["p"]) | set(args["q"]) | set(args.get("qd", ())) | {n for b in blocks for n, _ in b.body}
    if any(n.startswith("rhs_") for n in taken):
        raise ValueError("a name of the generated equations begins with rhs_")

    def r(name, k=0):
        return f"R[{rows[name] + k} * LANES + i]"

    x = [f"rhs_x{j}" for j in range(nx)]
    lines = [f"{x[j]} = X[{j} * LANES + i]" for j in range(nx)]
    # ---- checks of the state (the kernel's RHS_* failures)
    lines.append(f"rhs_bad = {r('BAD')}")
    lines += [f"rhs_bad = rhs_bad + {x[j]} * 0.0" for j in range(nx)]
    if geom >= 0:
        lines.append(f"rhs_bad = rhs_bad if {x[geom]} > 0.0 else math.nan")
    # ---- drives: q̈ of the driven coordinates
    d = [x[dof + c] for c in range(dof)] + ["0.0"] * (nx - dof)  # (D's rows: q̇, then q̈ and ż below)
    qdd = ["0.0"] * dof
    for a, (ca, ia, kind, var) in enumerate(axes):
        if kind == _L.DRIVE_LEADSCREW:
            lines.append(f"rhs_acc{a} = {r('U', ia)} / ({r('AX', 3 * a)} + {r('AX', 3 * a + 1)} * {x[var]} "
                         f"+ {r('AX', 3 * a + 2)} * {x[var]} * {x[var]})")
            lines.append(f"rhs_held{a} = {r('HELD', a)} != 0.0")
            lines.append(f"rhs_d{ca} = 0.0 if rhs_held{a} else {d[ca]}")
            lines.append(f"rhs_qdd{ca} = 0.0 if rhs_held{a} else rhs_acc{a}")
            d[ca], qdd[ca] = f"rhs_d{ca}", f"rhs_qdd{ca}"
        elif kind != _L.DRIVE_FREE:
            raise ValueError(f"axis {a}: drive kind {kind}")
    # ---- the equations: M, f = h + Σ w G, then the inputs' forces
    lines += [f"{n} = {x[k]}" for k, n in enumerate(args["q"])]
    lines += [f"{n} = {x[dof + k]}" for k, n in enumerate(args.get("qd", ()))]
    lines += [f"{n} = {r('P', k)}" for k, n in enumerate(args["p"])]
    lines += body
    lines += [f"rhs_m{k} = {out_m[k]}" for k in range(dof * dof)]
    for k in range(dof):
        lines.append(f"rhs_f{k} = {out_h[k]}")
        for j in range(grows):
            w = r("W", j)
            lines.append(f"rhs_f{k} = (rhs_f{k} + {w} * ({out_g[j * dof + k]})) if {w} != 0.0 else rhs_f{k}")
    for kk, target in enumerate(targets):
        lines.append(f"rhs_f{target} = rhs_f{target} + {r('U', kk)}")
    lines += [f"rhs_bad = rhs_bad + rhs_m{k} * 0.0" for k in range(dof * dof)]
    lines += [f"rhs_bad = rhs_bad + rhs_f{k} * 0.0" for k in range(dof)]
    # ---- M_FF q̈_F = f_F − M_FC q̈_C (Cholesky)
    for a, i in enumerate(free):
        lines.append(f"rhs_b{a} = rhs_f{i}")
        for j in driven:
            lines.append(f"rhs_b{a} = rhs_b{a} - rhs_m{i * dof + j} * {qdd[j]}")
    for i in range(nf):
        for j in range(i + 1):
            lines.append(f"rhs_l{i}_{j} = rhs_m{free[i] * dof + free[j]}")
    if nf > 0:
        lines += ["rhs_dmin = math.inf", "rhs_dmax = 0.0"]
    for j in range(nf):
        for i in range(j, nf):  # column j of the factor: its diagonal (i = j), then the rows below
            lines.append(f"rhs_sm = rhs_l{i}_{j}")
            lines += [f"rhs_sm = rhs_sm - rhs_l{i}_{kk} * rhs_l{j}_{kk}" for kk in range(j)]
            if i == j:
                lines += ["rhs_bad = rhs_bad if rhs_sm > 0.0 else math.nan", "rhs_dj = math.sqrt(rhs_sm)",
                          f"rhs_l{j}_{j} = rhs_dj", "rhs_dmin = min(rhs_dmin, rhs_dj)", "rhs_dmax = max(rhs_dmax, rhs_dj)"]
            else:
                lines.append(f"rhs_l{i}_{j} = rhs_sm / rhs_l{j}_{j}")
    if nf > 0:
        lines.append(f"rhs_bad = math.nan if rhs_dmin <= {r('PIVR')} * rhs_dmax else rhs_bad")
    for i in range(nf):  # forward substitution L y = b
        lines.append(f"rhs_sm = rhs_b{i}")
        lines += [f"rhs_sm = rhs_sm - rhs_l{i}_{kk} * rhs_b{kk}" for kk in range(i)]
        lines.append(f"rhs_b{i} = rhs_sm / rhs_l{i}_{i}")
    for i in range(nf - 1, -1, -1):  # back substitution L^T x = y
        lines.append(f"rhs_sm = rhs_b{i}")
        lines += [f"rhs_sm = rhs_sm - rhs_l{kk}_{i} * rhs_b{kk}" for kk in range(i + 1, nf)]
        lines.append(f"rhs_b{i} = rhs_sm / rhs_l{i}_{i}")
    for a, i in enumerate(free):
        qdd[i] = f"rhs_b{a}"
    d[dof : 2 * dof] = qdd  # (then ż = 0: held inputs)
    lines += [f"D[{j} * LANES + i] = {d[j]}" for j in range(nx)]
    lines += [f"rhs_bad = rhs_bad + {d[j]} * 0.0" for j in range(nx)]
    lines.append(f"{r('BAD')} = rhs_bad")
    # ---- M's free block and its factor, for the event witnesses (the condition number)
    lines += [f"{r('M', fi * dof + fj)} = rhs_m{fi * dof + fj}" for fi in free for fj in free]
    lines += [f"{r('LC', i * nf + j)} = rhs_l{i}_{j}" for i in range(nf) for j in range(i + 1)]
    # (libm's sin and cos, one call per lane, the kernel's bits: computed for the lanes whose results are used)
    trig_lines = [f"if {r('RUN')} != 0.0:"] + [f"    R[{k} * LANES + i] = math.{fn}({arg})"
                                               for (fn, arg), k in trig.items()]
    if not trig:
        trig_lines = []
    text = [f"R_{name} = {rows[name]}" for name in ("TRIG", *_R_NAMES, "ROWS")] + [f"NX = {nx}"]
    text += _callback("_rhs", "RHS_SIGNATURE", "X, D, R, NB", [
        "The closed loop's derivative D of the first NB BLOCK lanes' states X, R their parameters and scratch",
        "(generated by flexarm.compiled.lanes.rhs_source for this model and structure); a C callback, called",
        "through its address: compiled once (a jitted callee is optimised again inside each caller)."])
    text += _lanes_loop([f"{n} = X[{k} * LANES + i]" for k, n in enumerate(args["q"])] + trig_lines, vector=False)
    text += _lanes_loop(lines) + ["    return 0"]
    text += _callback("_kappa", "KAPPA_SIGNATURE", "R, NB", [
        "kappa_1 of the free block of M of the first NB BLOCK lanes (R's M and LC rows: the last evaluation's)",
        "into R's KAPPA row: ||M_FF||_1 ||L^-T L^-1||_1, the kernel's EVENT_CONDITION witness, its operations in",
        "the order of the kernel's (generated by flexarm.compiled.lanes.rhs_source)."])
    text += _lanes_loop(_kappa_lines(free, dof, r)) + ["    return 0"]
    norm = ["n5 = 0.0", "n3 = 0.0"]
    for k in range(nx):
        norm += [f"sc = ATOL[i] + max(abs(Y[{k} * LANES + i]), abs(X[{k} * LANES + i])) * RTOL[i]",
                 f"a5 = E5[{k} * LANES + i] / sc", f"a3 = E3[{k} * LANES + i] / sc", "n5 = n5 + a5 * a5", "n3 = n3 + a3 * a3"]
    norm += ["OUT[i] = n5", "OUT[LANES + i] = n3"]
    text += _callback("_norms", "NORMS_SIGNATURE", "Y, X, E5, E3, ATOL, RTOL, OUT, NB", [
        "The squared scaled norms of the error estimates E5 and E3 of the first NB BLOCK lanes into OUT[:LANES]",
        "and OUT[LANES:2 LANES]: the kernel's sums over the state's rows in their order, scaled by ATOL + max(|Y|,",
        "|X|) RTOL (generated by flexarm.compiled.lanes.rhs_source)."])
    text += _lanes_loop(norm) + ["    return 0"]
    return "\n".join(text) + "\n", rows


def _callback(name: str, signature: str, params: str, doc: list) -> list:
    """The head of the generated C callback ``name`` (its docstring's lines ``doc``)."""
    quotes = '"' * 3
    doc = ["    " + (quotes if k == 0 else "") + line for k, line in enumerate(doc)]
    doc[-1] += quotes
    return ["", "", f"@_numba.cfunc({signature}, error_model='numpy', cache=True, nogil=True, pipeline_class=_NoAlias)",
            f"def {name}({params}):", *doc]


def _lanes_loop(body: list, vector: bool = True) -> list:
    """``body`` (straight-line statements of lane i) in the loop over the first NB blocks of BLOCK lanes; vector:
    in single-assignment form (:func:`_single_assignment`), the loop LLVM vectorises (one vector of BLOCK lanes)."""
    head = ["    for b in range(NB):", "        for j in range(BLOCK):" + ("  # (one vector of BLOCK lanes)" if vector else ""),
            "            i = b * BLOCK + j"]
    return head + ["            " + line for line in (_single_assignment(body) if vector else body)]


_NAME = re.compile(r"(?<![.\w])[A-Za-z_]\w*")


def _single_assignment(lines: list) -> list:
    """``lines`` (statements ``name = expression``, or stores into an array) with every name assigned once: a name
    assigned again gets a new version, and the uses after it read that version.  The same operations, but numba's
    SSA reconstruction (which revisits every block for each name assigned more than once) has nothing to do: it
    took most of the compile time of the straight-line functions."""
    taken = {m.group(0) for line in lines for m in _NAME.finditer(line)}
    version: dict = {}
    count: dict = {}
    out = []
    for line in lines:
        target, expression = line.split(" = ", 1)
        expression = _NAME.sub(lambda m: version.get(m.group(0), m.group(0)), expression)
        if "[" in target:  # a store: its index may read names
            target = _NAME.sub(lambda m: version.get(m.group(0), m.group(0)), target)
        elif target in version:
            count[target] = count.get(target, 0) + 1
            new = f"{target}__{count[target]}"
            if new in taken:
                raise ValueError(f"generated name {new} is taken")
            version[target] = new
            target = new
        else:
            version[target] = target
        out.append(f"{target} = {expression}")
    return out


def _kappa_lines(free, dof: int, r) -> list:
    """The straight-line body of ``_kappa`` for the free coordinates ``free`` (r: R's row of a name)."""
    nf = len(free)
    if nf == 0:
        return [f"{r('KAPPA')} = 1.0"]
    lines = [f"k_lc{i}_{j} = {r('LC', i * nf + j)}" for i in range(nf) for j in range(i + 1)]
    lines.append("k_n1 = 0.0")
    for j in range(nf):
        lines.append("k_col = 0.0")
        lines += [f"k_col = k_col + abs({r('M', free[i] * dof + free[j])})" for i in range(nf)]
        lines.append("k_n1 = max(k_n1, k_col)")
    for c in range(nf):  # X = L^-1, column by column
        for i in range(c, nf):
            lines.append(f"k_sm = {1.0 if i == c else 0.0}")
            lines += [f"k_sm = k_sm - k_lc{i}_{kk} * k_li{kk}_{c}" for kk in range(c, i)]
            lines.append(f"k_li{i}_{c} = k_sm / k_lc{i}_{i}")
    lines.append("k_inv = 0.0")
    for j in range(nf):
        lines.append("k_col = 0.0")
        for i in range(nf):
            lines.append("k_sm = 0.0")
            lines += [f"k_sm = k_sm + k_li{kk}_{i} * k_li{kk}_{j}" for kk in range(max(i, j), nf)]
            lines.append("k_col = k_col + abs(k_sm)")
        lines.append("k_inv = max(k_inv, k_col)")
    lines.append(f"{r('KAPPA')} = k_n1 * k_inv")
    return lines


def tableau_source() -> str:
    """Source of ``_stage(K, Y, X, HB, row)`` (X = Y + (Σ_j a_j K[j]) h per lane for DOP853's row ``row`` 1..12)
    and ``_estimates(K, E5, E3)`` (Σ_j E5_j K[j], Σ_j E3_j K[j]): the kernel's sums over the nonzero coefficients
    in the order of their columns from 0.0, written out with the coefficients as constants (one pass over the
    stages' rows, vectorised; a loop over a coefficient table would reload X for every coefficient)."""

    def terms(coefficients):
        acc = "0.0"
        for j, a in enumerate(coefficients):
            if a != 0.0:
                acc = f"({acc} + K[{j} * n + i] * {float(a)!r})"
        return acc

    # one flat loop over the nx LANES values of a stage (HB: each lane's h repeated for every row), no inner loop
    text = ["@_numba.njit(error_model='numpy', cache=True, nogil=True, pipeline_class=_NoAlias)",
            "def _stage(K, Y, X, HB, row):",
            '    """X = Y + (Σ_j a_j K[j]) h per lane, DOP853\'s row ``row`` (generated by flexarm.compiled.lanes); HB holds',
            '    each lane\'s h in every row."""',
            "    n = Y.size  # (one stage: nx rows of LANES lanes)"]
    for r in range(1, 13):
        text.append(f"    {'if' if r == 1 else 'elif'} row == {r}:")
        text.append("        for i in range(n):")
        text.append(f"            X[i] = Y[i] + {terms(_dop.A[r][:r])} * HB[i]")
    text += ["", "",
             "@_numba.njit(error_model='numpy', cache=True, nogil=True, pipeline_class=_NoAlias)",
             "def _estimates(K, E5, E3):",
             '    """The error estimates Σ_j E5_j K[j] and Σ_j E3_j K[j] (generated by flexarm.compiled.lanes)."""',
             "    n = E5.size",
             "    for i in range(n):",
             f"        E5[i] = {terms(_dop.E5)}",
             f"        E3[i] = {terms(_dop.E3)}"]
    return "\n".join(text) + "\n"


_HEADER = '''# GENERATED by flexarm.compiled.lanes from the model's equations and _lanes_template.py; do not edit.
import math

import numba as _numba
from numba.core import compiler as _compiler


#: _rhs(X, D, R, NB) -> 0 on raw pointers to float64 (NB: the blocks of BLOCK lanes to evaluate)
RHS_SIGNATURE = _numba.types.int64(_numba.types.CPointer(_numba.types.float64),
                                   _numba.types.CPointer(_numba.types.float64),
                                   _numba.types.CPointer(_numba.types.float64), _numba.types.int64)
#: _norms(Y, X, E5, E3, ATOL, RTOL, OUT, NB) -> 0
NORMS_SIGNATURE = _numba.types.int64(*[_numba.types.CPointer(_numba.types.float64)] * 7, _numba.types.int64)
#: _kappa(R, NB) -> 0
KAPPA_SIGNATURE = _numba.types.int64(_numba.types.CPointer(_numba.types.float64), _numba.types.int64)


class _NoAlias(_compiler.CompilerBase):
    """numba's nopython pipeline with its array and pointer arguments marked noalias (X, D and R are distinct
    arrays): LLVM vectorises the lanes' loop without run-time overlap checks."""

    def define_pipelines(self):
        self.state.flags.noalias = True
        return [_compiler.DefaultPassBuilder.define_nopython_pipeline(self.state)]


'''


def assemble(eom_text: str, structure, lanes: int = LANES, block: int | None = None) -> tuple[str, str]:
    """(module text, digest) of the lanes' advance for the generated equations ``eom_text`` and the structure
    vector ``structure`` (:class:`LaneAdvance`'s: its ST_NP entry the number of the equations' parameters), pools of
    ``lanes`` lanes evaluated in blocks of ``block`` (default: :func:`vector_block`, the host's)."""
    block = vector_block() if block is None else int(block)
    if block < 1 or lanes % block:
        raise ValueError(f"lanes = {lanes} is invalid: must be a multiple of the block, {block}")
    rhs, _ = rhs_source(eom_text, structure)
    dof = len(dict(parse_block(eom_text, "mass_matrix").arguments)["q"])
    text = (_HEADER + f"LANES = {int(lanes)}\nBLOCK = {block}\nDOF = {dof}\n\n" + rhs + "\n\n" + tableau_source() + "\n\n"
            + _TEMPLATE.read_text(encoding="utf-8"))
    return text, module_digest(text)


@cache
def _module(eom_text: str, structure: tuple, lanes: int, block: int):
    text, _ = assemble(eom_text, structure, lanes, block)
    return cached_module(text, "lanes")  # (compiled/lanes/lanes_<digest>.py, numba's code beside it)


# ---------------------------------------------------------------------------------------------- structure
def lane_structure(loop) -> tuple[np.ndarray | None, str]:
    """(the structure vector of the closed loop ``loop`` (a CompiledLoop), "") if the lanes take its steps, else
    (None, why not).  Every arm of a table must have the same structure (compare the vectors)."""
    CI = loop.CI
    k = _L
    if CI[k.CI_DYNAMIC] or CI[k.CI_SAMPLED] or CI[k.CI_UPDATES] or CI[k.CI_PAIR] != k.PAIR_DOP853:
        return None, "dynamic drive partition, sampled controller or another pair"
    if CI[k.CI_NW] or CI[k.CI_NSENSORS] or CI[CI[k.CI_I_ELEMENTS]] > 0:
        return None, "a controller with block inputs or sensors, or force elements"
    for m in (0, 2, 3, 4):  # D, A, B, K_aw: none (held inputs: u = C z, ż = 0)
        if CI[CI[k.CI_I_COLS + m]] != 0:
            return None, "a controller with dynamics"
    dof, nx, nz, nu = int(CI[k.CI_DOF]), int(CI[k.CI_NX]), int(CI[k.CI_NZ]), int(CI[k.CI_NU])
    if nx != 2 * dof + nz:
        return None, "states other than q, q̇ and the held inputs"
    nf, nd, naxes = int(CI[k.CI_NFREE]), int(CI[k.CI_NDRIVEN]), int(CI[k.CI_NAXES])
    free = CI[CI[k.CI_I_FREE] : CI[k.CI_I_FREE] + nf]
    driven = CI[CI[k.CI_I_DRIVEN] : CI[k.CI_I_DRIVEN] + nd]
    axes = []
    for a in range(naxes):
        ra = CI[k.CI_I_AXES] + a * k.AXIS_REC
        kind = int(CI[ra + 2])
        if kind not in (k.DRIVE_LEADSCREW, k.DRIVE_FREE):
            return None, "a drive other than a leadscrew or a free axis"
        axes += [int(CI[ra]), int(CI[ra + 1]), kind, int(CI[ra + 6])]
    inputs = CI[CI[k.CI_I_INPUTS] : CI[k.CI_I_INPUTS] + nu]
    if np.any(inputs < 0):
        return None, "an input on a friction screw"
    iev = CI[k.CI_I_EVENTS]
    kinds = [int(CI[iev + 1 + e * k.EVENT_REC]) for e in range(CI[iev])]
    if any(kind not in _SUPPORTED_EVENTS for kind in kinds):
        return None, "events other than linear witnesses and the condition limit"
    events = []
    for e, kind in enumerate(kinds):  # the state indices of the linear witnesses (per arm: their weights)
        rec = iev + 1 + e * k.EVENT_REC
        nnz, oi = int(CI[rec + 1]), int(CI[rec + 2])
        events.append((kind, tuple(int(v) for v in CI[oi : oi + nnz])))
    st = [nx, nz, nu, nf, nd, naxes, int(CI[k.CI_GEOM]), len(kinds), int(CI[k.CI_NTERMS]), -1]
    st += [int(v) for v in free] + [int(v) for v in driven] + axes + [int(v) for v in inputs] + kinds
    signature = np.array(st + [hash(tuple(events))], dtype=np.int64)
    return signature, ""


class LaneAdvance:
    """Advance the arms of a :class:`~flexarm.compiled.batch.BatchAdvance` table LANES at a time.

    Parameters
    ----------
    batch : flexarm.compiled.batch.BatchAdvance
        The table (its records, held inputs and ``yout``).
    eom_text : str
        The text of the generated equations module of the arms' model.
    structure : ndarray of int64
        The arms' common :func:`lane_structure` vector.
    lanes : int
        Lanes of a pool.
    threads : int
        Pools run in parallel threads (the arms split into as many contiguous groups; at most one per LANES
        arms): the wall time of a step, not its CPU time (a little more: the threads' handover).
    """

    def __init__(self, batch, eom_text: str, structure: np.ndarray, lanes: int = LANES, threads: int = 1):
        self.batch = batch
        st = np.array(structure[:-1], dtype=np.int64)  # (the last entry is the events' digest)
        st[ST_NP] = len(dict(parse_block(eom_text, "mass_matrix").arguments)["p"])
        self.structure = st
        #: lanes evaluated together (:func:`vector_block`: the host's vector width)
        self.block = vector_block()
        self.module = _module(eom_text, tuple(int(v) for v in st), int(lanes), self.block)  # (the structure's own code)
        self.lanes = int(lanes)
        self.codes = np.zeros(batch.n, dtype=np.int64)
        #: [attempts of the pools, lane attempts used, arms finished, arms declined] (accumulated)
        self.stats = np.zeros(4, dtype=np.int64)
        #: the pools' attempts by the number of lanes running in them (0..lanes; accumulated)
        self.occupancy = np.zeros(self.lanes + 1, dtype=np.int64)
        self._flat_records = batch.records.reshape(-1)
        self._flat_yout = batch.yout.reshape(-1)
        # threads: the arms split into contiguous groups, one pool of lanes each (the compiled advance releases
        # the GIL); each group its own codes and statistics
        self.threads = max(1, min(int(threads), batch.n // self.lanes or 1))
        bounds = np.linspace(0, batch.n, self.threads + 1).astype(int)
        self._groups = [np.arange(batch.n) >= lo for lo in bounds[:-1]]
        self._groups = [g & (np.arange(batch.n) < hi) for g, hi in zip(self._groups, bounds[1:])]
        self._codes = [np.zeros(batch.n, dtype=np.int64) for _ in self._groups]
        self._stats = [np.zeros(4, dtype=np.int64) for _ in self._groups]
        self._occupancy = [np.zeros(self.lanes + 1, dtype=np.int64) for _ in self._groups]
        self._pool = None
        if self.threads > 1:
            from concurrent.futures import ThreadPoolExecutor

            self._pool = ThreadPoolExecutor(self.threads - 1, thread_name_prefix="flexarm-lanes")

    def __call__(self, try_lane: np.ndarray, values: np.ndarray, t_ends: np.ndarray) -> np.ndarray:
        """Advance the arms with ``try_lane`` (bool per arm) to ``t_ends`` with held inputs ``values`` ((n, nheld)
        float64); returns the codes (ADV_FINISHED: advanced; LANE_DECLINED: untouched; -1: not asked)."""
        b = self.batch
        values = np.ascontiguousarray(values, dtype=np.float64).reshape(-1)
        t_ends = np.ascontiguousarray(t_ends, dtype=np.float64)
        try_lane = np.asarray(try_lane, dtype=bool)
        advance, eq = self.module.advance, self.module._rhs.address
        kq, nq = self.module._kappa.address, self.module._norms.address
        if self._pool is None:
            advance(b.n, self._flat_records, try_lane.astype(np.int64), values, b.nheld, t_ends, self.codes,
                    self._flat_yout, self.structure, self.stats, self.occupancy, eq, kq, nq)
            return self.codes

        def run(g):
            advance(b.n, self._flat_records, (try_lane & self._groups[g]).astype(np.int64), values, b.nheld, t_ends,
                    self._codes[g], self._flat_yout, self.structure, self._stats[g], self._occupancy[g], eq, kq, nq)

        futures = [self._pool.submit(run, g) for g in range(1, self.threads)]
        run(0)
        for f in futures:
            f.result()
        self.codes[:] = -1
        for g, group in enumerate(self._groups):
            self.codes[group] = self._codes[g][group]
        self.stats[:] = np.sum(self._stats, axis=0)
        self.occupancy[:] = np.sum(self._occupancy, axis=0)
        return self.codes

    def close(self) -> None:
        """Stop the worker threads (if any)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
