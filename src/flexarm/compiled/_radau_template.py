# Template of the compiled Radau IIA part (numba); NOT imported on its own.
#
# flexarm.compiled.build appends this text to _kernel_template.py's when it assembles the kernel every model shares,
# so the part sees the kernel's names (_call_rhs, the layout constants, FUNCTIONS); it is a PART, compiled on the
# first run that uses it (with any model: no equations here, the model's size is CI[CI_DOF] and its right-hand
# side is called through rhs_address) and cached beside the shared kernel like batch_advance.  Its Python side
# (work-array layout, driver) is flexarm.compiled._radau.
#
# radau_advance(W, CF, CI, R, RI, S, grid, ngrid, t_stop, max_steps, rhs_address) -> code
#   The implicit Runge-Kutta method Radau IIA of order 5 (Hairer & Wanner, Solving ODEs II, IV.8), step for step
#   the algorithm of scipy.integrate.Radau: the same simplified Newton iteration on the transformed collocation
#   system (one real and one complex linear system, here the complex one as a real one of twice the size), the
#   same Newton tolerance, embedded error estimate (with its second solve after a rejection), step-size rule
#   (predictive Gustafsson controller, factors 0.2 .. 10), Jacobian reuse and LU refactorisation rule, the
#   cubic collocation polynomial as dense output and SciPy's initial step (order 3).  The Jacobian of the
#   closed-loop right-hand side is a forward difference of the compiled RHS (the loop's own _rhs_body through
#   rhs_address): the closed loop (drives, controller, saturation) has no generated Jacobian of its own, and
#   scipy.integrate.Radau differences the same function when it is given none.
#   max_steps > 0: at most that many accepted steps from (R[RD_T], y), stopping at t >= t_stop (ADV_CHUNK), at
#   RD_T_BOUND (ADV_FINISHED) or when an event witness (EVENT_LINEAR, EVENT_CONDITION, EVENT_TIP_RATIO of the
#   loop's event table) changed sign in the accepted step (ADV_ATTENTION, before the step's samples are written);
#   the budget used up: ADV_BUDGET.  max_steps == 0: the start of a segment (F(t, y), the Jacobian, the initial step if
#   R[RD_H] <= 0).  max_steps < 0: write the grid samples up to t_stop from the last step's dense output.
#   A failed right-hand-side check returns its RHS_* code (RI[RDI_FAIL_STAGE] = 1 in a trial stage), the
#   failing state in W[CI_W_FAILX:] and its time in R[RD_FAIL_T].
_RD_S6 = 6.0 ** 0.5
_RD_C0, _RD_C1 = (4.0 - _RD_S6) / 10.0, (4.0 + _RD_S6) / 10.0
_RD_E0, _RD_E1, _RD_E2 = (-13.0 - 7.0 * _RD_S6) / 3.0, (-13.0 + 7.0 * _RD_S6) / 3.0, -1.0 / 3.0
_RD_MU_REAL = 3.0 + 3.0 ** (2.0 / 3.0) - 3.0 ** (1.0 / 3.0)
_RD_MU_CR = 3.0 + 0.5 * (3.0 ** (1.0 / 3.0) - 3.0 ** (2.0 / 3.0))
_RD_MU_CI = -0.5 * (3.0 ** (5.0 / 6.0) + 3.0 ** (7.0 / 6.0))
_RD_T00, _RD_T01, _RD_T02 = 0.09443876248897524, -0.14125529502095421, 0.03002919410514742
_RD_T10, _RD_T11, _RD_T12 = 0.25021312296533332, 0.20412935229379994, -0.38294211275726192
_RD_TI00, _RD_TI01, _RD_TI02 = 4.17871859155190428, 0.32768282076106237, 0.52337644549944951
_RD_TI10, _RD_TI11, _RD_TI12 = -4.17871859155190428, -0.32768282076106237, 0.47662355450055044
_RD_TI20, _RD_TI21, _RD_TI22 = 0.50287263494578682, -2.57192694985560522, 0.59603920482822492
_RD_P00, _RD_P01, _RD_P02 = 13.0 / 3.0 + 7.0 * _RD_S6 / 3.0, -23.0 / 3.0 - 22.0 * _RD_S6 / 3.0, 10.0 / 3.0 + 5.0 * _RD_S6
_RD_P10, _RD_P11, _RD_P12 = 13.0 / 3.0 - 7.0 * _RD_S6 / 3.0, -23.0 / 3.0 + 22.0 * _RD_S6 / 3.0, 10.0 / 3.0 - 5.0 * _RD_S6
_RD_P20, _RD_P21, _RD_P22 = 1.0 / 3.0, -8.0 / 3.0, 10.0 / 3.0
_RD_NEWTON_MAXITER = 6
_RD_EPS = 2.220446049250313e-16
#: Forward-difference increment of the Jacobian: sqrt(eps) max(|y_j|, _RD_JAC_FLOOR).
_RD_JAC_FLOOR = 1e-4
RADAU_SIGNATURE = _i64(_pf, _pf, _pi, _pf, _pi, _pf, _pf, _i64, _f64, _i64, _i64)


@_small
def _rd_eval(t, R, src, dst, nx, W, CF, CI, rhs_address):
    """F(t, R[src:src+nx]) into R[dst:dst+nx] through the loop's compiled RHS; its RHS_* code."""
    oX, oO = CI[CI_W_X], CI[CI_W_OUT]
    for i in range(nx):
        W[oX + i] = R[src + i]
    code = _call_rhs(rhs_address, 0, t, oX, oO, W, CF, CI)
    for i in range(nx):
        R[dst + i] = W[oO + i]
    if code != 0:
        ofx = CI[CI_W_FAILX]
        for i in range(nx):
            W[ofx + i] = R[src + i]
    return code


@_small
def _rd_lu(A, o, piv, op, n):
    """LU factorisation with partial pivoting of the n x n row-major matrix A[o:] in place; False if singular."""
    for k in range(n):
        p = k
        big = abs(A[o + k * n + k])
        for i in range(k + 1, n):
            v = abs(A[o + i * n + k])
            if v > big:
                big, p = v, i
        piv[op + k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                a = A[o + k * n + j]
                A[o + k * n + j] = A[o + p * n + j]
                A[o + p * n + j] = a
        d = A[o + k * n + k]
        for i in range(k + 1, n):
            m = A[o + i * n + k] / d
            A[o + i * n + k] = m
            if m != 0.0:
                for j in range(k + 1, n):
                    A[o + i * n + j] -= m * A[o + k * n + j]
    return True


@_small
def _rd_solve(A, o, piv, op, n, b, ob):
    """Solve (LU from _rd_lu) x = b in place at b[ob:ob+n]."""
    for k in range(n):
        p = piv[op + k]
        if p != k:
            v = b[ob + k]
            b[ob + k] = b[ob + p]
            b[ob + p] = v
    for i in range(n):
        s = b[ob + i]
        for j in range(i):
            s -= A[o + i * n + j] * b[ob + j]
        b[ob + i] = s
    for i in range(n - 1, -1, -1):
        s = b[ob + i]
        for j in range(i + 1, n):
            s -= A[o + i * n + j] * b[ob + j]
        b[ob + i] = s / A[o + i * n + i]


@_small
def _rd_jacobian(t, R, RI, oy, of, of1, otmp, oJ, nx, W, CF, CI, rhs_address):
    """J = dF/dy at (t, R[oy:]) into R[oJ:] (row-major) by forward differences from f = R[of:] (scipy's num_jac
    without its adaptive increments: sqrt(eps) max(|y_j|, _RD_JAC_FLOOR)); the counters and flags updated; the
    RHS_* code of a failed evaluation (its time in R[RD_FAIL_T], a trial stage's failure) or 0."""
    for j in range(nx):
        yj = R[oy + j]
        dy = (yj + _math.sqrt(_RD_EPS) * max(abs(yj), _RD_JAC_FLOOR)) - yj
        for i in range(nx):
            R[otmp + i] = R[oy + i]
        R[otmp + j] = yj + dy
        code = _rd_eval(t, R, otmp, of1, nx, W, CF, CI, rhs_address)
        RI[RDI_NFEV] += 1
        if code != 0:
            R[RD_FAIL_T] = t
            RI[RDI_FAIL_STAGE] = 1
            return code
        for i in range(nx):
            R[oJ + i * nx + j] = (R[of1 + i] - R[of + i]) / dy
    RI[RDI_NJEV] += 1
    RI[RDI_CURRENT_JAC] = 1
    RI[RDI_LU_VALID] = 0
    return 0


@_small
def _rd_rms(R, o, sc, n):
    """sqrt(mean((R[o+i] / R[sc+i])^2)): SciPy's norm(x / scale) / sqrt(n)."""
    s = 0.0
    for i in range(n):
        v = R[o + i] / R[sc + i]
        s += v * v
    return _math.sqrt(s / n)


def _radau_body(W, CF, CI, R, RI, S, grid, ngrid, t_stop, max_steps, rhs_address):
    """The Radau IIA part (see the comment above)."""
    nx = CI[CI_NX]
    oy, of, oyo = RD_ARRAYS, RD_ARRAYS + nx, RD_ARRAYS + 2 * nx
    oZ, oQ = oyo + nx, oyo + 4 * nx
    oJ = oQ + 3 * nx
    oLR = oJ + nx * nx
    oLC = oLR + nx * nx
    oF = oLC + 4 * nx * nx
    oWn, odW, oZ0 = oF + 3 * nx, oF + 6 * nx, oF + 9 * nx
    osc, ob, oe, otmp, of1 = oF + 12 * nx, oF + 13 * nx, oF + 15 * nx, oF + 16 * nx, oF + 17 * nx
    pr, pc = RDI_PIVOTS, RDI_PIVOTS + nx
    rtol, atol, max_step = R[RD_RTOL], R[RD_ATOL], R[RD_MAX_STEP]
    t_bound = R[RD_T_BOUND]
    # ------------------------------------------------------------------ grid samples from the dense output
    if max_steps < 0:
        filled = RI[RDI_FILLED]
        t_old, t_new = R[RD_T_OLD], R[RD_T]
        hd = t_new - t_old
        while filled < ngrid and grid[filled] <= t_stop + 1e-12 * max(1.0, t_stop):
            x = (min(grid[filled], t_new) - t_old) / hd
            for i in range(nx):
                S[filled * nx + i] = R[oyo + i] + x * (R[oQ + i] + x * (R[oQ + nx + i] + x * R[oQ + 2 * nx + i]))
            filled += 1
        RI[RDI_FILLED] = filled
        return 0
    RI[RDI_FAIL_STAGE] = 0
    # ------------------------------------------------------------------ start of a segment
    if max_steps == 0:
        t = R[RD_T]
        code = _rd_eval(t, R, oy, of, nx, W, CF, CI, rhs_address)
        RI[RDI_NFEV] += 1
        if code != 0:
            R[RD_FAIL_T] = t
            return code
        if R[RD_H] <= 0.0:  # scipy.integrate._ivp.common.select_initial_step, error order 3
            interval = abs(t_bound - t)
            if interval == 0.0:
                R[RD_H] = 0.0
            else:
                for i in range(nx):
                    R[osc + i] = atol + abs(R[oy + i]) * rtol
                d0 = _rd_rms(R, oy, osc, nx)
                d1 = _rd_rms(R, of, osc, nx)
                h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
                h0 = min(h0, interval)
                for i in range(nx):
                    R[otmp + i] = R[oy + i] + h0 * R[of + i]
                code = _rd_eval(t + h0, R, otmp, of1, nx, W, CF, CI, rhs_address)
                RI[RDI_NFEV] += 1
                if code != 0:
                    R[RD_FAIL_T] = t + h0
                    return code
                for i in range(nx):
                    R[otmp + i] = R[of1 + i] - R[of + i]
                d2 = _rd_rms(R, otmp, osc, nx) / h0
                if d1 <= 1e-15 and d2 <= 1e-15:
                    h1 = max(1e-6, h0 * 1e-3)
                else:
                    h1 = (0.01 / max(d1, d2)) ** 0.25
                R[RD_H] = min(100.0 * h0, h1, interval, max_step)
        RI[RDI_JAC_STALE] = 1
        RI[RDI_LU_VALID] = 0
        RI[RDI_HAS_SOL] = 0
        R[RD_H_OLD] = -1.0
        R[RD_ERR_OLD] = -1.0
        return 0
    # ------------------------------------------------------------------ steps
    iev, osg = CI[CI_I_EVENTS], CI[CI_W_SIGNS]
    newton_tol = R[RD_NEWTON_TOL]
    steps = 0
    while steps < max_steps:
        t = R[RD_T]
        if t >= t_bound:
            return ADV_FINISHED
        if RI[RDI_JAC_STALE] != 0:  # J at (t, y) with f = F(t, y)
            code = _rd_jacobian(t, R, RI, oy, of, of1, otmp, oJ, nx, W, CF, CI, rhs_address)
            if code != 0:
                return code
            RI[RDI_JAC_STALE] = 0
        min_step = 10.0 * _RD_EPS * abs(t)  # SciPy: 10 x the spacing of floats at t (here its upper bound)
        h_abs, h_abs_old, err_old = R[RD_H], R[RD_H_OLD], R[RD_ERR_OLD]
        if h_abs > max_step:
            h_abs, h_abs_old, err_old = max_step, -1.0, -1.0
        elif h_abs < min_step:
            h_abs, h_abs_old, err_old = min_step, -1.0, -1.0
        rejected = False
        accepted = False
        n_iter = 0
        rate = 0.0
        error_norm = 0.0
        safety = 0.9
        t_new = t
        h = 0.0
        while not accepted:
            if h_abs < min_step:
                return ADV_TOO_SMALL_STEP
            t_new = t + h_abs
            if t_new > t_bound:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            if RI[RDI_HAS_SOL] == 0:  # Z0 = 0, else the last step's collocation polynomial extrapolated
                for i in range(3 * nx):
                    R[oZ0 + i] = 0.0
            else:
                t_o, hd = R[RD_T_OLD], R[RD_T] - R[RD_T_OLD]
                for s in range(3):
                    c = _RD_C0 if s == 0 else (_RD_C1 if s == 1 else 1.0)
                    x = (t + h * c - t_o) / hd
                    for i in range(nx):
                        R[oZ0 + s * nx + i] = (R[oyo + i] + x * (R[oQ + i] + x * (R[oQ + nx + i] + x * R[
                            oQ + 2 * nx + i]))) - R[oy + i]
            for i in range(nx):
                R[osc + i] = atol + abs(R[oy + i]) * rtol
            converged = False
            while not converged:
                if RI[RDI_LU_VALID] == 0:  # MU_REAL/h I - J, and the complex MU_COMPLEX/h I - J as a real 2nx block
                    mr, cr, ci_ = _RD_MU_REAL / h, _RD_MU_CR / h, _RD_MU_CI / h
                    n2 = 2 * nx
                    for i in range(nx):
                        for j in range(nx):
                            jv = R[oJ + i * nx + j]
                            d = 1.0 if i == j else 0.0
                            R[oLR + i * nx + j] = mr * d - jv
                            R[oLC + i * n2 + j] = cr * d - jv
                            R[oLC + (i + nx) * n2 + j + nx] = cr * d - jv
                            R[oLC + i * n2 + j + nx] = -ci_ * d
                            R[oLC + (i + nx) * n2 + j] = ci_ * d
                    ok = _rd_lu(R, oLR, RI, pr, nx)
                    ok = _rd_lu(R, oLC, RI, pc, n2) and ok
                    RI[RDI_NLU] += 2
                    RI[RDI_LU_VALID] = 1 if ok else 0
                    if not ok:
                        break
                # solve_collocation_system: W = TI Z0, Newton on W
                mr, cr, ci_ = _RD_MU_REAL / h, _RD_MU_CR / h, _RD_MU_CI / h
                for i in range(nx):
                    z0, z1, z2 = R[oZ0 + i], R[oZ0 + nx + i], R[oZ0 + 2 * nx + i]
                    R[oWn + i] = _RD_TI00 * z0 + _RD_TI01 * z1 + _RD_TI02 * z2
                    R[oWn + nx + i] = _RD_TI10 * z0 + _RD_TI11 * z1 + _RD_TI12 * z2
                    R[oWn + 2 * nx + i] = _RD_TI20 * z0 + _RD_TI21 * z1 + _RD_TI22 * z2
                    R[oZ + i], R[oZ + nx + i], R[oZ + 2 * nx + i] = z0, z1, z2
                dW_norm_old = -1.0
                rate = -1.0
                converged = False
                n_iter = 0
                for k in range(_RD_NEWTON_MAXITER):
                    n_iter = k + 1
                    finite = True
                    for s in range(3):
                        c = _RD_C0 if s == 0 else (_RD_C1 if s == 1 else 1.0)
                        for i in range(nx):
                            R[otmp + i] = R[oy + i] + R[oZ + s * nx + i]
                        code = _rd_eval(t + h * c, R, otmp, oF + s * nx, nx, W, CF, CI, rhs_address)
                        RI[RDI_NFEV] += 1
                        if code != 0:
                            R[RD_FAIL_T] = t + h * c
                            RI[RDI_FAIL_STAGE] = 1
                            return code
                        for i in range(nx):
                            if not _math.isfinite(R[oF + s * nx + i]):
                                finite = False
                    if not finite:
                        break
                    for i in range(nx):
                        f0, f1, f2 = R[oF + i], R[oF + nx + i], R[oF + 2 * nx + i]
                        w0, w1, w2 = R[oWn + i], R[oWn + nx + i], R[oWn + 2 * nx + i]
                        R[ob + i] = _RD_TI00 * f0 + _RD_TI01 * f1 + _RD_TI02 * f2 - mr * w0
                        R[odW + i] = 0.0
                        R[ob + nx + i] = 0.0
                        fr = _RD_TI10 * f0 + _RD_TI11 * f1 + _RD_TI12 * f2 - (cr * w1 - ci_ * w2)
                        fi = _RD_TI20 * f0 + _RD_TI21 * f1 + _RD_TI22 * f2 - (cr * w2 + ci_ * w1)
                        R[odW + nx + i] = fr
                        R[odW + 2 * nx + i] = fi
                    _rd_solve(R, oLR, RI, pr, nx, R, ob)
                    _rd_solve(R, oLC, RI, pc, 2 * nx, R, odW + nx)
                    for i in range(nx):
                        R[odW + i] = R[ob + i]
                    s2 = 0.0
                    for s in range(3):
                        for i in range(nx):
                            v = R[odW + s * nx + i] / R[osc + i]
                            s2 += v * v
                    dW_norm = _math.sqrt(s2 / (3 * nx))
                    if dW_norm_old >= 0.0:
                        rate = dW_norm / dW_norm_old
                    if rate >= 0.0 and (rate >= 1.0 or rate ** (_RD_NEWTON_MAXITER - k) / (1.0 - rate) * dW_norm
                                        > newton_tol):
                        break
                    for i in range(nx):
                        w0 = R[oWn + i] + R[odW + i]
                        w1 = R[oWn + nx + i] + R[odW + nx + i]
                        w2 = R[oWn + 2 * nx + i] + R[odW + 2 * nx + i]
                        R[oWn + i], R[oWn + nx + i], R[oWn + 2 * nx + i] = w0, w1, w2
                        R[oZ + i] = _RD_T00 * w0 + _RD_T01 * w1 + _RD_T02 * w2
                        R[oZ + nx + i] = _RD_T10 * w0 + _RD_T11 * w1 + _RD_T12 * w2
                        R[oZ + 2 * nx + i] = w0 + w1
                    if dW_norm == 0.0 or (rate >= 0.0 and rate / (1.0 - rate) * dW_norm < newton_tol):
                        converged = True
                        break
                    dW_norm_old = dW_norm
                if not converged:
                    if RI[RDI_CURRENT_JAC] != 0:
                        break
                    # a new Jacobian at (t, y), and the same step again
                    code = _rd_jacobian(t, R, RI, oy, of, of1, otmp, oJ, nx, W, CF, CI, rhs_address)
                    if code != 0:
                        return code
            if not converged:
                h_abs *= 0.5
                RI[RDI_LU_VALID] = 0
                continue
            # the error estimate: LU_real^-1 (f + Z^T E / h), scaled by max(|y|, |y_new|)
            for i in range(nx):
                R[oe + i] = R[of + i] + (_RD_E0 * R[oZ + i] + _RD_E1 * R[oZ + nx + i] + _RD_E2 * R[oZ + 2 * nx + i]) / h
                R[osc + i] = atol + max(abs(R[oy + i]), abs(R[oy + i] + R[oZ + 2 * nx + i])) * rtol
            _rd_solve(R, oLR, RI, pr, nx, R, oe)
            error_norm = _rd_rms(R, oe, osc, nx)
            safety = 0.9 * (2 * _RD_NEWTON_MAXITER + 1) / (2 * _RD_NEWTON_MAXITER + n_iter)
            if rejected and error_norm > 1.0:
                for i in range(nx):
                    R[otmp + i] = R[oy + i] + R[oe + i]
                code = _rd_eval(t, R, otmp, of1, nx, W, CF, CI, rhs_address)
                RI[RDI_NFEV] += 1
                if code != 0:
                    R[RD_FAIL_T] = t
                    RI[RDI_FAIL_STAGE] = 1
                    return code
                for i in range(nx):
                    R[oe + i] = R[of1 + i] + (_RD_E0 * R[oZ + i] + _RD_E1 * R[oZ + nx + i] + _RD_E2 * R[
                        oZ + 2 * nx + i]) / h
                _rd_solve(R, oLR, RI, pr, nx, R, oe)
                error_norm = _rd_rms(R, oe, osc, nx)
            if error_norm > 1.0:
                factor = _rd_factor(h_abs, h_abs_old, error_norm, err_old)
                h_abs *= max(0.2, safety * factor)
                RI[RDI_LU_VALID] = 0
                rejected = True
                RI[RDI_REJECTED] += 1
            else:
                accepted = True
        # accepted: the next step size, the Jacobian and LU reuse (SciPy's rule)
        recompute_jac = n_iter > 2 and rate > 1e-3
        factor = _rd_factor(h_abs, h_abs_old, error_norm, err_old)
        factor = min(10.0, safety * factor)
        if not recompute_jac and factor < 1.2:
            factor = 1.0
        else:
            RI[RDI_LU_VALID] = 0
        for i in range(nx):
            R[oyo + i] = R[oy + i]
            R[oy + i] = R[oy + i] + R[oZ + 2 * nx + i]
        R[RD_T_OLD] = t
        R[RD_T] = t_new
        R[RD_H_STEP] = h
        code = _rd_eval(t_new, R, oy, of, nx, W, CF, CI, rhs_address)
        RI[RDI_NFEV] += 1
        if code != 0:
            R[RD_FAIL_T] = t_new
            return code
        finite = True
        for i in range(nx):
            if not _math.isfinite(R[oy + i]):
                finite = False
        if not finite:
            return ADV_NONFINITE_STEP
        RI[RDI_JAC_STALE] = 1 if recompute_jac else 0
        RI[RDI_CURRENT_JAC] = 0
        R[RD_H_OLD] = R[RD_H]
        R[RD_ERR_OLD] = error_norm
        R[RD_H] = h_abs * factor
        for i in range(nx):  # Q = Z^T P: y(t_old + x h) = y_old + Q0 x + Q1 x^2 + Q2 x^3
            z0, z1, z2 = R[oZ + i], R[oZ + nx + i], R[oZ + 2 * nx + i]
            R[oQ + i] = _RD_P00 * z0 + _RD_P10 * z1 + _RD_P20 * z2
            R[oQ + nx + i] = _RD_P01 * z0 + _RD_P11 * z1 + _RD_P21 * z2
            R[oQ + 2 * nx + i] = _RD_P02 * z0 + _RD_P12 * z1 + _RD_P22 * z2
        RI[RDI_HAS_SOL] = 1
        RI[RDI_STEPS] += 1
        steps += 1
        # the event witnesses at y_new (F(t_new, y_new) just evaluated: M and its Cholesky factor in W)
        attention = False
        for ev in range(CI[iev]):
            rec = iev + 1 + ev * EVENT_REC
            nnz, oi, ofw = CI[rec + 1], CI[rec + 2], CI[rec + 3]
            if CI[rec] == EVENT_LINEAR:
                g = 0.0
                for c in range(nnz):
                    g += CF[ofw + c] * R[oy + CI[oi + c]]
                g = g - CF[ofw + nnz]
            elif CI[rec] == EVENT_TIP_RATIO:  # SmallDeflection, Divergence (the kernel's witness)
                g = _tip_ratio_witness(R, oy, CI, CF, oi, nnz, ofw)
            else:  # EVENT_CONDITION (the driver admits no other kind)
                g = CF[ofw] - _math.log(_rd_kappa(W, CI))
            if (g > 0.0) != (W[osg + ev] != 0.0):
                attention = True
        if attention:
            return ADV_ATTENTION
        filled = RI[RDI_FILLED]
        hd = t_new - t
        while filled < ngrid and grid[filled] <= t_new + 1e-12 * max(1.0, t_new):
            x = (min(grid[filled], t_new) - t) / hd
            for i in range(nx):
                S[filled * nx + i] = R[oyo + i] + x * (R[oQ + i] + x * (R[oQ + nx + i] + x * R[oQ + 2 * nx + i]))
            filled += 1
        RI[RDI_FILLED] = filled
        if t_new >= t_bound:
            return ADV_FINISHED
        if t_new >= t_stop:
            return ADV_CHUNK
    return ADV_BUDGET


@_small
def _rd_factor(h_abs, h_abs_old, error_norm, error_norm_old):
    """scipy.integrate._ivp.radau.predict_factor (a negative old value: none)."""
    if error_norm_old < 0.0 or h_abs_old < 0.0 or error_norm == 0.0:
        multiplier = 1.0
    else:
        multiplier = h_abs / h_abs_old * (error_norm_old / error_norm) ** 0.25
    if error_norm == 0.0:
        return _math.inf
    return min(1.0, multiplier) * error_norm ** -0.25


@_small
def _rd_kappa(W, CI):
    """kappa_1 of the free block from the last evaluation's M and Cholesky factor L (flexarm.plant.condition_number:
    ||M_FF||_1 ||L^-T L^-1||_1, the drives' positive added inertias on the diagonal); 1e300 if not finite.  A copy of the
    kernel's EVENT_CONDITION code, which sits inline in _kernel_body: one shared helper would change the kernel's
    own code, whose results are pinned bit for bit (benchmarks/result_identity.py)."""
    kappa = 1.0
    nf = CI[CI_NFREE]
    if nf > 0:
        om, oL, oLi, ofree, oad = CI[CI_W_M], CI[CI_W_L], CI[CI_W_LINV], CI[CI_I_FREE], CI[CI_W_ADDED]
        dof = CI[CI_DOF]  # read at run time: the Radau part is shared by every model
        n1 = 0.0
        for j in range(nf):
            col = 0.0
            fj = CI[ofree + j]
            for i in range(nf):
                mij = W[om + CI[ofree + i] * dof + fj]
                if i == j and W[oad + fj] > 0.0:
                    mij += W[oad + fj]
                col += abs(mij)
            n1 = max(n1, col)
        for c in range(nf):
            for i in range(nf):
                if i < c:
                    W[oLi + i * nf + c] = 0.0
                    continue
                sm = 1.0 if i == c else 0.0
                for kk in range(c, i):
                    sm -= W[oL + i * nf + kk] * W[oLi + kk * nf + c]
                W[oLi + i * nf + c] = sm / W[oL + i * nf + i]
        n_inv = 0.0
        for j in range(nf):
            col = 0.0
            for i in range(nf):
                v = 0.0
                for kk in range(max(i, j), nf):
                    v += W[oLi + kk * nf + i] * W[oLi + kk * nf + j]
                col += abs(v)
            n_inv = max(n_inv, col)
        kappa = n1 * n_inv
    return kappa if _math.isfinite(kappa) else 1e300


FUNCTIONS["radau_advance"] = (_radau_body, RADAU_SIGNATURE)
PARTS = tuple(name for name in FUNCTIONS if name not in ("rhs", "energies", "kernel"))
