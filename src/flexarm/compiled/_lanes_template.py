# Template of the lane-parallel (SIMD) advance of many closed loops; NOT imported on its own.
#
# flexarm.compiled.lanes writes a header (LANES, BLOCK, DOF, the rows R_* of the lanes' parameter block R, and
# C callbacks generated for the model's equations and the loops' structure: ``_rhs``, the closed loop's
# derivative: the same SymPy-derived expressions the kernel emits, with the drives, checks and Cholesky solve of
# the kernel's right-hand side for this structure, as straight-line code over a block of BLOCK lanes; ``_kappa``,
# the condition-number witness; ``_norms``, the error norms; DOP853's stages) followed by this text into the
# artefact cache and imports it (numba, cache=True).
#
# What it does: the vectorised environment's batched step (flexarm.compiled.batch.BatchAdvance's batch_advance,
# one closed loop after the other) for LANES arms at once, in structure-of-arrays form: every quantity of the
# right-hand side and of the DOP853 step is a row of LANES values (row r of a block at [r * LANES, (r + 1) * LANES)),
# and every loop's innermost loop runs over the lanes, so that LLVM turns it into vector instructions (the
# stride of a row is the compile-time constant LANES: no run-time alias checks).  Each lane keeps its own step
# size and error control: the same steps, error norms and step-size rule as the kernel's MODE_ADVANCE
# (_kernel_template.py) for its own arm, the operations in the kernel's order; a lane whose arm reached its
# step's end takes the next arm, and once none waits the running lanes move down so that the evaluations cover
# only the blocks of BLOCK lanes still running.  So each arm's step is the one the kernel takes for it
# (tests/test_envs.py compares them).
#
# The closed loops it takes (flexarm.compiled.lanes.lane_structure decides): a linear controller whose output
# is held inputs (no bus, no block state derivative: u = C z, sat(u)), leadscrew and free axes, no force elements,
# no sampled controller, linear and condition-number event witnesses, DOP853.  Anything else in a step (an event
# sign change, a failed evaluation, a collapsing or too small step, a step that needs the initial-step rule or
# a grid sample) leaves the arm untouched with code LANE_DECLINED: the caller takes that step with the kernel.
import math as _math

import numba as _numba
import numpy as _np

from flexarm.compiled._intrinsics import address_intrinsic as _address_intrinsic
from flexarm.compiled._intrinsics import call_intrinsic as _call_intrinsic
from flexarm.compiled._layout import *  # the layout constants

_i64, _f64 = _numba.types.int64, _numba.types.float64
_as_pf = _address_intrinsic(_numba.types.CPointer(_f64))
_as_pi = _address_intrinsic(_numba.types.CPointer(_i64))
_call_rhs = _call_intrinsic(RHS_SIGNATURE)  # (the header's _rhs, through its address)
_call_kappa = _call_intrinsic(KAPPA_SIGNATURE)  # (the header's _kappa)
_call_norms = _call_intrinsic(NORMS_SIGNATURE)  # (the header's _norms)
# _NoAlias (the header's): no two array or pointer arguments of these functions overlap (a view of one, or a
# pointer into it, is never passed beside it), so LLVM vectorises their lane loops without run-time overlap checks
_jit = _numba.njit(error_model="numpy", cache=True, nogil=True, pipeline_class=_NoAlias)

LANE_DECLINED = -2  # the arm's step is left to the kernel (its arrays untouched)
# the structure vector (flexarm.compiled.lanes.lane_structure): the same for every arm of a table
ST_NX, ST_NZ, ST_NU, ST_NF, ST_ND, ST_NAXES, ST_GEOM, ST_NEV, ST_NTERMS, ST_NP = range(10)
ST_FREE = 10  # then nf free coordinates, nd driven, per axis (coordinate, input, kind, variable), per input its
#               target, per event its kind



# per-lane scalars: rows of the block's array PL (one row of LANES values each)
(P_T, P_TEND, P_TOLD, P_HSTEP, P_HABS, P_HCUR, P_TNEW, P_ERRP, P_MINSTEP, P_RTOL, P_ATOL, P_MAXSTEP, P_SAFETY,
 P_MINF, P_MAXF, P_BETA, P_COLLAPSE, P_ROWS) = range(18)
# per-lane counters and flags: rows of the block's int array PI
(I_ARM, I_RUNNING, I_DECLINED, I_BOUNDARY, I_REJECTED, I_STEPS, I_NFEV, I_REJECTS, I_SMALL, I_ROWS) = range(10)


@_jit
def _gather(l, i, records, values, nheld, t_ends, Y, R, SIGN, PL, PI, st):
    """Load arm i's step into lane l: its state with the new held inputs, step size, tolerances, event signs, and
    into R's rows (the header's R_*) its parameters, force weights, inputs sat(u), screw locks and leadscrew
    inertias; returns whether the lanes can take its step (else the kernel's)."""
    L = LANES
    dof = DOF
    nx, nu, naxes, nev, nterms, npar = st[ST_NX], st[ST_NU], st[ST_NAXES], st[ST_NEV], st[ST_NTERMS], st[ST_NP]
    rec = i * BATCH_REC
    W = _as_pf(records[rec + BR_W])
    IW = _as_pi(records[rec + BR_IW])
    CF = _as_pf(records[rec + BR_CF])
    CI = _as_pi(records[rec + BR_CI])
    grid = _as_pf(records[rec + BR_GRID])
    ngrid = records[rec + BR_NGRID]
    oy = CI[CI_W_Y]
    ho = records[rec + BR_HELD]
    for j in range(nx):
        Y[j * L + l] = W[oy + j]
    for j in range(nheld):
        Y[(ho + j) * L + l] = values[i * nheld + j]
    t, t_end = W[W_T], t_ends[i]
    PL[P_T * L + l], PL[P_TEND * L + l] = t, t_end
    first = min(W[W_H], t_end - t)  # (batch_advance's first step; 0: the initial-step rule, the kernel's)
    PL[P_HABS * L + l] = first
    PL[P_ERRP * L + l] = 1e-4
    ok = first > 0.0
    filled = IW[IW_FILLED]
    if filled < ngrid and grid[filled] <= t_end + 1e-12 * max(1.0, t_end):
        ok = False  # a sample falls in this step: the kernel's (dense output)
    PL[P_RTOL * L + l], PL[P_ATOL * L + l], PL[P_MAXSTEP * L + l] = CF[CF_RTOL], CF[CF_ATOL], CF[CF_MAX_STEP]
    PL[P_SAFETY * L + l], PL[P_MINF * L + l] = CF[CF_SAFETY], CF[CF_MIN_FACTOR]
    PL[P_MAXF * L + l], PL[P_BETA * L + l] = CF[CF_MAX_FACTOR], CF[CF_BETA]
    PL[P_COLLAPSE * L + l] = CF[CF_MIN_STEP]
    R[R_PIVR * L + l] = CF[CF_PIVOT_RATIO]
    PI[I_ARM * L + l] = i
    PI[I_SMALL * L + l] = IW[IW_SMALL]
    PI[I_STEPS * L + l] = 0
    PI[I_NFEV * L + l] = 0
    PI[I_REJECTS * L + l] = 0
    PI[I_BOUNDARY * L + l] = 1
    PI[I_REJECTED * L + l] = 0
    op, ofw = CI[CI_F_P], CI[CI_F_FW]
    for k in range(npar):
        R[(R_P + k) * L + l] = CF[op + k]
    for k in range(nterms):
        R[(R_W + k) * L + l] = CF[ofw + k]
    # u = C z (the controller's only nonzero matrix), sat(u) = clip(u, -u_max, u_max), NaN kept
    le, fe = CI[CI_I_COLS + 1], CI[CI_F_D + 1]
    fmax = CI[CI_F_UMAX]
    U = R[R_U * L : R_HELD * L]
    for kk in range(nu):
        U[kk * L + l] = 0.0
    for e in range(CI[le]):
        j, kk = CI[le + 1 + 2 * e], CI[le + 2 + 2 * e]
        U[kk * L + l] = U[kk * L + l] + CF[fe + e] * Y[(2 * dof + j) * L + l]
    for kk in range(nu):
        v = U[kk * L + l]
        if v < -CF[fmax + kk]:  # noqa: PLR1730
            v = -CF[fmax + kk]
        if v > CF[fmax + kk]:  # noqa: PLR1730
            v = CF[fmax + kk]
        U[kk * L + l] = v
        if not _math.isfinite(v):
            ok = False
    ia, fa = CI[CI_I_AXES], CI[CI_F_AXES]
    for a in range(naxes):
        ra, fra = ia + a * AXIS_REC, fa + a * AXIS_FREC
        R[(R_AX + 3 * a) * L + l] = CF[fra + 1]
        R[(R_AX + 3 * a + 1) * L + l] = CF[fra + 2]
        R[(R_AX + 3 * a + 2) * L + l] = CF[fra + 3]
        state = CF[fra + 4]
        ua = U[CI[ra + 1] * L + l]
        held = False
        if state < 0.0:  # LOCK_LISTING (the kernel's _screw_held)
            held = abs(ua) <= CF[fra]
        elif state == LOCK_AT_REST_TEST:
            ok = False  # held or not depends on the rate at each evaluation: the kernel's
        else:
            held = state == LOCK_LOCKED
        if CF[fra + 6] != 0.0:
            ok = False
        R[(R_HELD + a) * L + l] = 1.0 if held else 0.0
    osg = CI[CI_W_SIGNS]
    for ev in range(nev):
        SIGN[ev * L + l] = W[osg + ev]
    return ok


@_jit
def _scatter(l, records, codes, yout, Y, YO, F0, PL, PI, st):
    """Write lane l's finished step back into its arm's arrays (as the kernel leaves them after batch_advance)."""
    L = LANES
    nx = st[ST_NX]
    i = PI[I_ARM * L + l]
    rec = i * BATCH_REC
    W = _as_pf(records[rec + BR_W])
    IW = _as_pi(records[rec + BR_IW])
    CF = _as_pf(records[rec + BR_CF])
    CI = _as_pi(records[rec + BR_CI])
    oy, oyo, of = CI[CI_W_Y], CI[CI_W_YOLD], CI[CI_W_F]
    CF[CF_T_END] = PL[P_TEND * L + l]
    W[W_T] = PL[P_T * L + l]
    W[W_H] = PL[P_HABS * L + l]
    W[W_ERR_PREV] = PL[P_ERRP * L + l]
    if PI[I_STEPS * L + l] > 0:
        W[W_T_OLD] = PL[P_TOLD * L + l]
        W[W_H_STEP] = PL[P_HSTEP * L + l]
        IW[IW_DENSE_READY] = 0
        for j in range(nx):
            W[oyo + j] = YO[j * L + l]
    for j in range(nx):
        W[oy + j] = Y[j * L + l]
        W[of + j] = F0[j * L + l]
    IW[IW_STEPS] += PI[I_STEPS * L + l]
    IW[IW_NFEV] += PI[I_NFEV * L + l]
    IW[IW_REJECTED] += PI[I_REJECTS * L + l]
    IW[IW_SMALL] = PI[I_SMALL * L + l]
    IW[IW_PHASE] = PH_STEP
    codes[i] = ADV_FINISHED
    yo = records[rec + BR_YOUT]
    yout[yo] = PL[P_T * L + l]
    for j in range(nx):
        yout[yo + 1 + j] = Y[j * L + l]


@_jit
def advance(n, records, try_lane, values, nheld, t_ends, codes, yout, st, stats, occupancy, eq, kq, nq_):
    """Advance the closed loops i with try_lane[i] != 0 to t_ends[i] with held inputs values[i nheld:(i+1) nheld]
    (their loops' arrays at the addresses of their BATCH_REC records; every one of structure ``st``): codes[i] =
    ADV_FINISHED and the loop's arrays advanced as the kernel's batch_advance would (yout: its time and state), or
    LANE_DECLINED and its arrays untouched; -1 for the others.  stats += [attempts, lane attempts used, arms
    finished, arms declined].

    First the arms' first derivatives F(t, y) under their new inputs, LANES arms at a time; then a pool of LANES
    lanes takes the arms one after the other, those expected to need the most steps first: a lane whose arm reached its step's end (or was declined) takes the
    next arm at once, so the lanes stay busy however many steps each arm needs (only the last arms leave lanes
    idle)."""
    L = LANES
    nx, nf, nev = st[ST_NX], st[ST_NF], st[ST_NEV]
    oaxes = ST_FREE + nf + st[ST_ND]
    oev = oaxes + 4 * st[ST_NAXES] + st[ST_NU]
    K = _np.zeros(13 * nx * L)
    Y, YO, X, F0 = _np.zeros(nx * L), _np.zeros(nx * L), _np.zeros(nx * L), _np.zeros(nx * L)
    E5, E3, HB = _np.zeros(nx * L), _np.zeros(nx * L), _np.zeros(nx * L)
    TMP = _np.zeros(4 * L)
    R = _np.zeros(R_ROWS * L)  # the lanes' parameters and scratch (the header's R_* rows)
    BAD = R[R_BAD * L : (R_BAD + 1) * L]
    RUN = R[R_RUN * L : (R_RUN + 1) * L]  # (1.0: the lane's results are used; an idle lane's trigonometric rows are
    #                                      not computed: the header's _rhs)
    p_y, p_x, p_f0, p_r = _as_pf(Y.ctypes.data), _as_pf(X.ctypes.data), _as_pf(F0.ctypes.data), _as_pf(R.ctypes.data)
    k_data = K.ctypes.data
    SIGN = _np.zeros(max(nev, 1) * L)
    PL = _np.zeros(P_ROWS * L)
    PI = _np.zeros(I_ROWS * L, dtype=_np.int64)
    queue = _np.zeros(n, dtype=_np.int64)
    # each arm's lane column after its first derivative (F0, its state, R, event signs, step control): the pool
    # takes it from here (gathering it again from the arm's arrays would cost as much again)
    fw = 2 * nx + (R_BAD - R_P) + SIGN.size // L + P_ROWS  # (_store's rows)
    FS, IS = _np.empty(n * fw), _np.empty(n * I_ROWS, dtype=_np.int64)
    nq = 0
    for i in range(n):
        codes[i] = -1
    # ---------------------------------------------------------------- the first derivatives, LANES arms at a time
    i = 0
    while i < n:
        used = 0
        arms = _np.zeros(L, dtype=_np.int64)
        for l in range(L):
            PI[I_RUNNING * L + l] = 0
        while i < n and used < L:
            if try_lane[i] != 0:
                if _gather(used, i, records, values, nheld, t_ends, Y, R, SIGN, PL, PI, st):
                    arms[used] = i
                    PI[I_RUNNING * L + used] = 1
                    used += 1
                else:
                    codes[i] = LANE_DECLINED
                    stats[3] += 1
            i += 1
        if used == 0:
            continue
        for l in range(used, L):  # (idle lanes: a copy of lane 0, their results unused)
            for j in range(nx):
                Y[j * L + l] = Y[j * L]
        for l in range(L):
            BAD[l] = 0.0
            RUN[l] = 1.0 if l < used else 0.0
        _call_rhs(eq, p_y, p_f0, p_r, (used + BLOCK - 1) // BLOCK)
        for l in range(used):
            a = arms[l]
            if _math.isfinite(BAD[l]):
                _store(l, a, F0, Y, R, SIGN, PL, PI, FS, IS, fw, True)
                queue[nq] = a
                nq += 1
            else:
                codes[a] = LANE_DECLINED
                stats[3] += 1
    # the longest steps first (the expected attempts, (t_end - t) / h, from each arm's step size): the arms that
    # finish last then leave fewer lanes idle (longest-processing-time-first scheduling)
    if nq > 1:
        expected = _np.zeros(nq)
        for q in range(nq):
            a = queue[q]
            W = _as_pf(records[a * BATCH_REC + BR_W])
            expected[q] = -(t_ends[a] - W[W_T]) / max(W[W_H], 1e-300)
        order = _np.argsort(expected, kind="mergesort")
        queue[:nq] = queue[:nq][order]
    # ---------------------------------------------------------------- the pool of lanes
    head = 0
    for l in range(L):
        PI[I_RUNNING * L + l] = 0
        PI[I_DECLINED * L + l] = 0
    while True:
        # each lane: an idle one takes the next arm (its first derivative was evaluated above; its step starts at a
        # boundary); a running one at a step boundary stops (finished, collapsed: written back or declined, and
        # the lane takes the next arm) or begins a step; then the attempt's size
        any_running = False
        for l in range(L):
            while True:
                if PI[I_RUNNING * L + l] == 0:
                    if head < nq:
                        a = queue[head]
                        head += 1
                        _store(l, a, F0, Y, R, SIGN, PL, PI, FS, IS, fw, False)
                        PI[I_NFEV * L + l] = 1
                        PI[I_RUNNING * L + l] = 1
                        PI[I_DECLINED * L + l] = 0
                    if PI[I_RUNNING * L + l] == 0:
                        PL[P_HCUR * L + l] = 0.0
                        break
                t, t_end = PL[P_T * L + l], PL[P_TEND * L + l]
                stop = False
                if PI[I_BOUNDARY * L + l] != 0:
                    if PI[I_SMALL * L + l] >= STEP_COLLAPSE_STEPS:
                        PI[I_DECLINED * L + l] = 1  # the kernel's ADV_COLLAPSE
                        stop = True
                    elif t >= t_end:
                        stop = True  # finished
                    else:
                        PL[P_MINSTEP * L + l] = 10.0 * abs(_np.nextafter(t, _np.inf) - t)
                        if PL[P_HABS * L + l] > PL[P_MAXSTEP * L + l]:
                            PL[P_HABS * L + l] = PL[P_MAXSTEP * L + l]
                        elif PL[P_HABS * L + l] < PL[P_MINSTEP * L + l]:
                            PL[P_HABS * L + l] = PL[P_MINSTEP * L + l]
                        PI[I_REJECTED * L + l] = 0
                if not stop and PL[P_HABS * L + l] < PL[P_MINSTEP * L + l]:
                    PI[I_DECLINED * L + l] = 1  # the kernel's ADV_TOO_SMALL_STEP
                    stop = True
                if not stop:
                    break
                PI[I_RUNNING * L + l] = 0
                if PI[I_DECLINED * L + l] != 0:
                    codes[PI[I_ARM * L + l]] = LANE_DECLINED
                    stats[3] += 1
                else:
                    _scatter(l, records, codes, yout, Y, YO, F0, PL, PI, st)
                    stats[2] += 1
                PI[I_DECLINED * L + l] = 0
                PI[I_ARM * L + l] = -1
            if PI[I_RUNNING * L + l] == 0:
                continue
            t = PL[P_T * L + l]
            h = PL[P_HABS * L + l]
            t_new = t + h
            if t_new - PL[P_TEND * L + l] > 0:
                t_new = PL[P_TEND * L + l]
            h = t_new - t
            PL[P_HABS * L + l] = abs(h)
            PL[P_HCUR * L + l] = h
            PL[P_TNEW * L + l] = t_new
            any_running = True
        if not any_running:
            break
        stats[0] += 1
        if LANES > BLOCK and head >= nq:  # no arm waits: the running lanes moved down into the idle ones, the
            _compact(Y, YO, F0, R, SIGN, PL, PI)  # blocks above left out (one block of lanes: nothing to leave out)
        running, top = 0, 0
        for l in range(L):
            if PI[I_RUNNING * L + l] != 0:
                running += 1
                top = l + 1
        occupancy[running] += 1
        nb = (top + BLOCK - 1) // BLOCK
        # ------------------------------------------------------------ one attempt of every running lane
        for j in range(nx):
            for l in range(L):
                HB[j * L + l] = PL[P_HCUR * L + l]
        for j in range(nx * L):
            K[j] = F0[j]
        for l in range(L):
            BAD[l] = 0.0
            RUN[l] = 1.0 if PI[I_RUNNING * L + l] != 0 else 0.0
        for row in range(1, 13):
            _stage(K, Y, X, HB, row)
            _call_rhs(eq, p_x, _as_pf(k_data + 8 * row * nx * L), p_r, nb)
        _estimates(K, E5, E3)
        _call_norms(nq_, p_y, p_x, _as_pf(E5.ctypes.data), _as_pf(E3.ctypes.data),
                    _as_pf(PL.ctypes.data + 8 * P_ATOL * L), _as_pf(PL.ctypes.data + 8 * P_RTOL * L),
                    _as_pf(TMP.ctypes.data), nb)
        for l in range(L):
            if PI[I_RUNNING * L + l] == 0:
                continue
            stats[1] += 1
            PI[I_NFEV * L + l] += 12
            if not _math.isfinite(BAD[l]):
                PI[I_RUNNING * L + l] = 0  # a failed evaluation: the kernel's
                PI[I_DECLINED * L + l] = 1
                PI[I_BOUNDARY * L + l] = 1
                continue
            n5, n3 = TMP[l], TMP[L + l]
            h = PL[P_HCUR * L + l]
            if n5 == 0.0 and n3 == 0.0:
                error_norm = 0.0
            else:
                error_norm = abs(h) * n5 / _math.sqrt((n5 + 0.01 * n3) * nx)
            beta = PL[P_BETA * L + l]
            exponent = -(1.0 / 8.0 - 0.2 * beta)
            if error_norm >= 1.0:  # rejected: a new attempt with a smaller step
                PL[P_HABS * L + l] *= max(PL[P_MINF * L + l], PL[P_SAFETY * L + l] * error_norm**exponent)
                PI[I_REJECTED * L + l] = 1
                PI[I_REJECTS * L + l] += 1
                PI[I_BOUNDARY * L + l] = 0
                continue
            if error_norm == 0.0:
                factor = PL[P_MAXF * L + l]
            else:
                factor = min(PL[P_MAXF * L + l],
                             PL[P_SAFETY * L + l] * error_norm**exponent * PL[P_ERRP * L + l] ** beta)
            if PI[I_REJECTED * L + l] != 0:
                factor = min(1.0, factor)
            PL[P_HABS * L + l] *= factor
            PL[P_ERRP * L + l] = max(error_norm, 1e-4)
            PL[P_TOLD * L + l] = PL[P_T * L + l]
            PL[P_HSTEP * L + l] = h
            PL[P_T * L + l] = PL[P_TNEW * L + l]
            PI[I_STEPS * L + l] += 1
            PI[I_BOUNDARY * L + l] = 1
            finite = True
            for j in range(nx):
                YO[j * L + l] = Y[j * L + l]
                Y[j * L + l] = X[j * L + l]
                F0[j * L + l] = K[(12 * nx + j) * L + l]
                if not _math.isfinite(Y[j * L + l]):
                    finite = False
            if not finite:
                PI[I_RUNNING * L + l] = 0  # the kernel's ADV_NONFINITE_STEP
                PI[I_DECLINED * L + l] = 1
                continue
            if PL[P_T * L + l] < PL[P_TEND * L + l]:  # (no witness changed sign, else the lane is declined below)
                PI[I_SMALL * L + l] = PI[I_SMALL * L + l] + 1 if h < PL[P_COLLAPSE * L + l] else 0
        # the event witnesses at the accepted states (the last evaluation's M and L are theirs)
        _witnesses(Y, R, nb, kq, SIGN, records, PI, st, oev, nev)
        # declined lanes: their arms are the kernel's
        for l in range(L):
            if PI[I_DECLINED * L + l] != 0 and PI[I_RUNNING * L + l] == 0 and PI[I_ARM * L + l] >= 0:
                codes[PI[I_ARM * L + l]] = LANE_DECLINED
                stats[3] += 1
                PI[I_DECLINED * L + l] = 0
                PI[I_ARM * L + l] = -1
    return 0


@_jit
def _store(l, a, F0, Y, R, SIGN, PL, PI, FS, IS, width, put):
    """Lane l's column of F0, Y, SIGN, PL and R's kept rows (R_P up to R_BAD: the parameters, weights, inputs,
    locks, inertias and pivot limit; the others are scratch, written by each evaluation or attempt before they are
    read) into FS[a width ...] and of PI into IS[a I_ROWS ...] (put), or back from there into lane l (not put)."""
    L = LANES
    o = a * width
    for A in (F0, Y, SIGN, PL):
        for r in range(A.size // L):
            if put:
                FS[o] = A[r * L + l]
            else:
                A[r * L + l] = FS[o]
            o += 1
    for r in range(R_P, R_BAD):
        if put:
            FS[o] = R[r * L + l]
        else:
            R[r * L + l] = FS[o]
        o += 1
    for r in range(I_ROWS):
        if put:
            IS[a * I_ROWS + r] = PI[r * L + l]
        else:
            PI[r * L + l] = IS[a * I_ROWS + r]


@_jit
def _compact(Y, YO, F0, R, SIGN, PL, PI):
    """Move the running lanes down into the idle lanes below them (every per-lane row: the state, its last step,
    its derivative, parameters, event signs, step control), the highest first; the lanes they leave idle."""
    L = LANES
    dst, src = 0, L - 1
    while True:
        while dst < L and PI[I_RUNNING * L + dst] != 0:
            dst += 1
        while src >= 0 and PI[I_RUNNING * L + src] == 0:
            src -= 1
        if dst >= src:
            return
        for A in (Y, YO, F0, R, SIGN, PL):
            for r in range(A.size // L):
                A[r * L + dst] = A[r * L + src]
        for r in range(I_ROWS):
            PI[r * L + dst] = PI[r * L + src]
        PI[I_RUNNING * L + src] = 0
        PI[I_DECLINED * L + src] = 0
        PI[I_ARM * L + src] = -1
        PL[P_HCUR * L + src] = 0.0


@_jit
def _witnesses(Y, R, nb, kq, SIGN, records, PI, st, oev, nev):
    """After an attempt: the event witnesses of the lanes that accepted a step (running, at a boundary, not
    rejected), at their new state Y, the condition number from R's M and its free block's Cholesky factor of the
    last evaluation (the header's _kappa, at address kq, for the first nb blocks of lanes); a sign change (the
    kernel's ADV_ATTENTION) declines the lane."""
    L = LANES
    kappa = R[R_KAPPA * L : (R_KAPPA + 1) * L]
    need = False
    for l in range(L):
        kappa[l] = -1.0
        if PI[I_RUNNING * L + l] != 0 and PI[I_BOUNDARY * L + l] != 0:
            need = True
    if not need:
        return
    for ev in range(nev):
        kind = st[oev + ev]
        if kind == EVENT_CONDITION:
            _call_kappa(kq, _as_pf(R.ctypes.data), nb)  # (R's pointer derived here: R is noalias)
    for l in range(L):
        if PI[I_RUNNING * L + l] == 0 or PI[I_BOUNDARY * L + l] == 0:
            continue
        i = PI[I_ARM * L + l]
        rec = i * BATCH_REC
        CF = _as_pf(records[rec + BR_CF])
        CI = _as_pi(records[rec + BR_CI])
        iev = CI[CI_I_EVENTS]
        attention = False
        for ev in range(nev):
            r_ = iev + 1 + ev * EVENT_REC
            e_kind = CI[r_]
            nnz, oi, ofw = CI[r_ + 1], CI[r_ + 2], CI[r_ + 3]
            g = 1.0
            if e_kind == EVENT_LINEAR:
                g = 0.0
                for c in range(nnz):
                    g += CF[ofw + c] * Y[CI[oi + c] * L + l]
                g = g - CF[ofw + nnz]
            else:  # EVENT_CONDITION
                kp = kappa[l]
                g = CF[ofw] - _math.log(kp if _math.isfinite(kp) else 1e300)
            if (g > 0.0) != (SIGN[ev * L + l] != 0.0):
                attention = True
        if attention:
            PI[I_RUNNING * L + l] = 0
            PI[I_DECLINED * L + l] = 1
