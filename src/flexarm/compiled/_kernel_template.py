# Template of the compiled closed loop (numba); NOT imported on its own.
#
# flexarm.compiled.build writes a header followed by this text into the artefact cache, imports it once to compile
# it (compile_objects) and stores the machine code beside it; later processes load that code with llvmlite and
# never import this module or numba.  Two modules are assembled from it:
#   a model's    header EOM_SOURCE (the text of the generated equations module, verbatim), DOF, ELASTIC_ROW:
#                compiles the callbacks that hold the equations (rhs, energies, the element parts such as
#                modal_damping), DOF a compile-time constant there (the Cholesky solve and every loop whose order
#                matters stay in them, unrolled);
#   the kernel   header EOM_SOURCE = None (no DOF), this text + _radau_template.py: compiles kernel, batch_advance
#                and radau_advance, ONE artefact per template text (with its feature groups), toolchain and CPU,
#                shared by every model: they read the model's size from CI[CI_DOF] (only to index; the one sum
#                over dof, a friction witness's, adds in ascending order either way) and call the model's
#                callbacks through their addresses (rhs_address; CI[CI_ENERGIES] for the energies).
# The equations enter as in-place LLVM IR emitted from EOM_SOURCE by flexarm.compiled._intrinsics (one source
# of truth: the derivation's generated code).
#
# ONE generic closed loop: plant (generated equations + axis drives) + LinearController (reference PPolys and
# sensors on a signal bus, one linear block, saturation) + DOP853, as C callbacks on the flat arrays that
# flexarm.compiled.loop builds (layout: flexarm.compiled._layout): CF (float configuration), CI (int
# configuration and the offsets of every table), W (float work: integrator state, stages, scratch), IW (int
# counters), S (samples), grid (sample times) and ``out`` (results of the Python-called modes).
#   _rhs_body    the closed-loop right-hand side (controller, drives, equations, Cholesky solve, ż) (the model's);
#   _energies_body  the energy terms of MODE_DERIVED's columns (the model's);
#   parts        force elements compiled on first use, called by _rhs_body through their address (PARTS; the
#                model's), and the batched advance and Radau (the kernel's);
#   _kernel_body a state machine with ONE call of _rhs_body: the integration loop (MODE_ADVANCE: first
#                derivative, Euler step of the initial-step rule, the 12 stages of a step, the 3 of the
#                interpolant), a Python-called evaluation (MODE_RHS), the result columns (MODE_DERIVED: the
#                controller part of the same code, the energies, the tip), the dense output (MODE_DENSE) and the
#                sampling after an event (MODE_SAMPLE).
# Why so few functions: numba compiles every jitted callee on its own and again inside each caller
# (optimisation and machine code), at ~0.2-0.5 s CPU per function even for small ones, and a call that is not
# inlined costs atomic reference counting of each array argument; inlining at numba's IR level
# (inline='always') copies the IR and costs far more for anything but tiny helpers; one function for everything
# made numba's analyses quadratic.  Two functions, the second calling the first through its address, compile
# each piece once; the address also lets one kernel serve every model.
#
# Semantics mirror flexarm.simulator.ClosedLoop.derivative, flexarm.plant.FlexibleArm.state_derivative,
# flexarm.controllers.linear.LinearController and scipy.integrate.DOP853; every floating-point operation of the
# equations, the drive logic, the Cholesky solve, the controller and the DOP853 step is the one of the
# reference, in its order (see docs/performance.md).  No fastmath: with it, freshly compiled and cache-loaded
# machine code rounded differently (numba 0.68), for ~5 %.
#
# HOW TO EXTEND
# - A sensor kind: a small function ``_sensor_<name>(c, ip, fp, xo, W, CF, CI)`` returning its channel c from
#   the state at W[xo:] (dof = DOF), its int parameters at CI[ip:] and float parameters at CF[fp:],
#   decorated @_small (inlined: it adds nothing to compile time); a code SENSOR_<NAME> in _layout.py; one branch
#   in the "sensors" block of ``_rhs_body``; and in flexarm/compiled/loop.py one entry of SENSOR_PACKERS (sensor
#   class -> packer returning (code, int parameters, float parameters)).  The Python reference path keeps using
#   the sensor's own ``measure``; a test should compare the two RHS (tests/test_compiled_kernel.py does for
#   CoordinateSensor, tests/test_compiled_sensors.py for RootStrainGauges).
# - A reference profile needs nothing here: the kernel evaluates ReferenceSignal.to_ppoly().
# - A plant variant with the same generated function names, signatures and constants (DOF, COORDINATES,
#   PARAMETERS, FORCE_TERMS, ENERGY_TERMS) needs nothing here: flexarm/compiled/loop.py reads the axis drives,
#   free/driven coordinates, force weights and tip rows from the plant (``_plant_tables``).
# - A force element (FlexibleArm.force_elements, flexarm.elements): a code ELEMENT_<NAME> in _layout.py, one branch
#   in the force-element block of ``_rhs_body`` that adds its generalized force to W[CI_W_APPLIED:] (the block then
#   adds the sum to f and moves a driven leadscrew axis by its mobility, as FlexibleArm.solve), and one entry of
#   packing.ELEMENT_PACKERS (element class -> packer returning (code, int parameters, float parameters, W scratch
#   size), read from the element object).  A test compares the two RHS (tests/test_compiled_force_elements.py).
#   An element with much code that few runs use (modal damping) is instead a PART: a function with
#   ELEMENT_SIGNATURE, listed in FUNCTIONS, its kind in _layout.ELEMENT_PARTS and an optimisation level in
#   build.OPTIMISATION_LEVEL; _rhs_body calls it through the address in its element record, and it is compiled
#   only when a run first uses it (a few seconds that every other run's first build does not pay).
# - A drive kind (flexarm.drives): a code DRIVE_<NAME> in _layout.py, one branch in the drives block of
#   ``_rhs_body`` (driven: set q̈ and the rate; free: add its force to f), one entry in packing.drive_kinds.
# - An event witness (a function of the state whose sign change is an event): a LinearEvent (flexarm.events) needs
#   nothing here (EVENT_LINEAR rows of the event table); another kind is a code EVENT_<NAME> in _layout.py, one
#   branch where ``attention`` is computed after an accepted step (MODE_ADVANCE, in _kernel_body; EVENT_CONDITION
#   and EVENT_TIP_RATIO are examples), one packer in flexarm.compiled.packing (event_packers), and, if the
#   compiled Radau watches it too, one branch in _radau_template.py and its code in _radau._PART_EVENTS.  A sign
#   change returns ADV_ATTENTION; Python (flexarm.integration.HybridIntegration) locates and handles the crossing
#   on the dense output (MODE_DENSE).  Returns happen only at step boundaries, so the steps do not change.
# - A new mode or scalar: a MODE_* / CI_* / CF_* / W_* / IW_* name in _layout.py (pure Python, shared with loop.py).
# - Code that only some runs execute (a new event kind, drive kind, element, a sampled controller's path) goes
#   inside a feature group, ``# <extended>`` ... ``# </extended>`` (lines of their own, any indentation; a line
#   ``#| code`` in the group is the code of a kernel without it, e.g. the ``if`` that opens a chain whose first
#   branches are left out), and flexarm.compiled.loop.required_features says which runs need the group: a kernel
#   without it (the base run's) does not compile that code (flexarm.compiled.build.select_features; FEATURES in
#   the assembled header, so in the digest).  The raw template stays valid Python with every group (the FMU's C
#   translator reads it); tests/test_compiled_features.py checks both texts and that each group is needed.
# (EOM_SOURCE, DOF and ELASTIC_ROW are defined by the header flexarm.compiled.build writes before this text; the
# kernel's header has EOM_SOURCE = None and no DOF: code compiled into the kernel must not read DOF, and numba
# refuses to compile it if it does.)
import math as _math

import numba as _numba
import numpy as _np

from flexarm.compiled._intrinsics import address_intrinsic as _address_intrinsic
from flexarm.compiled._intrinsics import call_intrinsic as _call_intrinsic
from flexarm.compiled._intrinsics import equation_intrinsic as _equation_intrinsic
from flexarm.compiled._layout import *  # the layout constants, compile-time constants for numba

# The two compiled functions are C callbacks (numba.cfunc) on raw pointers: plain loads and stores (no
# negative-index wrap-around test, no reference counting), a stable C ABI, and machine code that
# flexarm.compiled.build stores and loads itself with llvmlite (a warm start imports neither numba nor SciPy).
# The kernel calls the right-hand side through its address: numba would otherwise compile a jitted callee
# twice, on its own and again inside its caller.
_i64, _f64 = _numba.types.int64, _numba.types.float64
_pf, _pi = _numba.types.CPointer(_f64), _numba.types.CPointer(_i64)
RHS_SIGNATURE = _i64(_i64, _f64, _i64, _i64, _pf, _pf, _pi)
#: kernel(mode, W, IW, CF, CI, S, grid, ngrid, out, t_arg, n_arg, rhs_address) -> code
KERNEL_SIGNATURE = _i64(_i64, _pf, _pi, _pf, _pi, _pf, _pf, _i64, _pf, _f64, _i64, _i64)
# no_rewrites: numba's IR rewrites (constant getitem, array expressions, ...) do nothing for this code
_OPTIONS = {"error_model": "numpy", "no_rewrites": True}
# Tiny helpers (a few statements) inlined at numba's IR level: cheap for functions this small.
_small = _numba.njit(error_model="numpy", nogil=True, inline="always")

# The generated equations, emitted in place: f(x, x_offset, p, p_offset, out, (out_offset, ...)).
# M, then f = h + the weighted force rows (FORCE_TERMS; rows of weight 0 skipped), without storing the rows.
_equations = _equation_intrinsic(EOM_SOURCE, ("mass_matrix", "inertial_forces", "generalized_forces"),
                                 weighted_rows="generalized_forces")
_energies = _equation_intrinsic(EOM_SOURCE, ("energies",))
# (The shared kernel's module has no equations, EOM_SOURCE = None: the intrinsics parse their source only when a
# function that uses them is compiled, and only the model's functions (rhs, energies, its element parts) do.)

# ================================================================ small helpers (inlined)
@_small
def _dense_output(t, W, oF, oyo, nx, out, oo):
    """DOP853 dense output of the last accepted step at t into out[oo:oo+nx] (SciPy's Dop853DenseOutput)."""
    x = (t - W[W_T_OLD]) / W[W_H_STEP]
    for i in range(nx):
        out[oo + i] = 0.0
    for m in range(7):
        r = 6 - m
        for i in range(nx):
            out[oo + i] += W[oF + r * nx + i]
        if m % 2 == 0:
            for i in range(nx):
                out[oo + i] *= x
        else:
            for i in range(nx):
                out[oo + i] *= 1.0 - x
    for i in range(nx):
        out[oo + i] += W[oyo + i]


@_small
def _tip_ratio_witness(X, ox, CI, CF, oi, nnz, ofw):
    """The witness of an EVENT_TIP_RATIO record (flexarm.validity.SmallDeflection, Divergence) at the state X[ox:]:
    limit - hypot(V, W)/r (V, W the tip deflections in m, r = X[ox] in m), -1 if that ratio is not finite."""
    nv = CI[oi]
    v = 0.0
    w = 0.0
    for c in range(nnz - 1):
        term = CF[ofw + c] * X[ox + CI[oi + 1 + c]]
        if c < nv:
            v += term
        else:
            w += term
    ratio = _math.hypot(v, w) / X[ox]
    if not _math.isfinite(ratio):
        return -1.0
    return CF[ofw + nnz - 1] - ratio


@_small
def _tableau_sum(W, CI, CF, itab, row, oK, nx, od):
    """W[od:od+nx] = sum_j a_j K[j] over the nonzero entries of tableau row ``row`` (CI_I_TABLEAU), in the order
    of its columns, accumulated in place (one vectorisable pass over the state per coefficient)."""
    lr, fr = CI[itab + 2 * row], CI[itab + 2 * row + 1]
    for i in range(nx):
        W[od + i] = 0.0
    for c in range(CI[lr]):
        ok, a_c = oK + CI[lr + 1 + c] * nx, CF[fr + c]
        for i in range(nx):
            W[od + i] += W[ok + i] * a_c


@_small
def _screw_held(ua, rate, CF, fra):
    """Whether the leadscrew of the axis record at CF[fra:] holds its axis with input ua and rate
    (LeadscrewDrive.locked: its lock state, written from the drive's mode)."""
    state = CF[fra + 4]
    if state < 0.0:  # LOCK_LISTING
        return abs(ua) <= CF[fra]
    if state == LOCK_AT_REST_TEST:
        return rate == 0.0 and abs(ua) < CF[fra]
    return state == LOCK_LOCKED


@_small
def _sensor_coordinate(c, ip, fp, xo, W, CF, CI):
    """CoordinateSensor: channel c is q[i] of the c-th listed coordinate CI[ip + c]."""
    return W[xo + CI[ip + c]]


@_small
def _sensor_rate(c, ip, fp, xo, W, CF, CI):
    """CoordinateSensor(rates=True): channel c is q̇[i] of the c-th listed coordinate."""
    return W[xo + DOF + CI[ip + c]]


@_small
def _sensor_strain(c, ip, fp, xo, W, CF, CI):
    """RootStrainGauges: channel c (0: plane V, 1: plane W) is ε = Σ_i g_i q_i / (r r), g_i = (h/2) Φ_i''(0) at
    CF[fp:], CI[ip:] = (index of r, first index of q1_i, of q2_i, n).  The sum runs i = 0, 1, ... (numpy's dot in
    RootStrainGauges.measure may fuse the multiply-adds: equal to rounding)."""
    o = xo + CI[ip + 1 + c]
    r = W[xo + CI[ip]]
    s = 0.0
    for i in range(CI[ip + 3]):
        s += CF[fp + i] * W[o + i]
    return s / (r * r)


@_small
def _sensor_strain_rate(c, ip, fp, xo, W, CF, CI):
    """RootStrainGauges(rates=True): ε̇ = Σ_i g_i (q̇_i / r² − 2 q_i ṙ / r³), parameters as _sensor_strain."""
    o = xo + CI[ip + 1 + c]
    r = W[xo + CI[ip]]
    rd = W[xo + DOF + CI[ip]]
    r2 = r ** 2.0
    r3 = r ** 3.0
    s = 0.0
    for i in range(CI[ip + 3]):
        s += CF[fp + i] * (W[o + DOF + i] / r2 - 2.0 * W[o + i] * rd / r3)
    return s


# ================================================================ the right-hand side
def _rhs_body(controller_only, t_eval, oX, dest, W, CF, CI):
    """Closed-loop derivative of the state W[oX:oX+nx] at t_eval into W[dest:dest+nx]; returns an RHS_* code.

    The controller (LinearController.output order: the bus of reference PPolys and sensors, w, u = D w then
    + C z, sat(u) into W), then the order of ClosedLoop.derivative and FlexibleArm.state_derivative: finiteness
    and r > 0 checks, the drive logic per rigid axis, M, h and the weighted force rows, the inputs, the free
    block M_FF q̈_F = f_F − M_FC q̈_C by Cholesky (also the singularity test), then ż = A z then + B w then
    + K_aw (sat(u) − u).  ``controller_only``: 1 stops after sat(u) (the result columns); 2 is a sampled
    controller's update (the discrete block's matrices, CI_I_COLS_UPDATE: sat(u) into W, the new block state
    A z + B w + K_aw (sat(u) − u) into W[dest + 2 dof:]), without the plant.  A sampled controller between its
    instants (CI_SAMPLED, ``controller_only`` 0) has u = the held inputs: no bus, no w.  With CI_DYNAMIC the
    free and driven coordinates are first re-partitioned from the drives' modes (CI_I_FREE, CI_I_DRIVEN).
    W, CF, CI are data pointers (see ``kernel``).
    """
    dof = DOF  # a constant of the generated module: its loops unroll
    dynamic = CI[CI_DYNAMIC] != 0
    oad = CI[CI_W_ADDED]
    negative = False  # a drive adds a negative inertia (a back-driven self-locking screw): LU solve below
    # <extended>
    if dynamic:  # FlexibleArm._partition of the drives' equations now: free and driven coordinates, ascending
        ia, fa = CI[CI_I_AXES], CI[CI_F_AXES]
        ofree, odriven = CI[CI_I_FREE], CI[CI_I_DRIVEN]
        nf = 0
        nd = 0
        for i in range(dof):
            driven = False
            for a in range(CI[CI_NAXES]):
                ra = ia + a * AXIS_REC
                if CI[ra] == i:
                    fra = fa + a * AXIS_FREC
                    kind = CI[ra + 2]
                    driven = (kind == DRIVE_LEADSCREW or kind == DRIVE_PRESCRIBED or CF[fra + 6] != 0.0
                              or (kind == DRIVE_FRICTION and CF[fra + 4] == LOCK_LOCKED))
            if driven:
                CI[odriven + nd] = i
                nd += 1
            else:
                CI[ofree + nf] = i
                nf += 1
        CI[CI_NFREE] = nf
        CI[CI_NDRIVEN] = nd
    # </extended>
    nx, nz, nu, nw = CI[CI_NX], CI[CI_NZ], CI[CI_NU], CI[CI_NW]
    oqdd, om, oh, ob, oL = CI[CI_W_QDD], CI[CI_W_M], CI[CI_W_H], CI[CI_W_B], CI[CI_W_L]
    nf, nd, ofree, odriven = CI[CI_NFREE], CI[CI_NDRIVEN], CI[CI_I_FREE], CI[CI_I_DRIVEN]
    obus, owin, ou, ousat = CI[CI_W_BUS], CI[CI_W_WIN], CI[CI_W_U], CI[CI_W_USAT]
    geom = CI[CI_GEOM]
    nref = CI[CI_NREF]
    iuse, ipp = CI[CI_I_REFUSE], CI[CI_I_PPOLY]
    # a sampled controller between its instants outputs its held inputs (C selects them; D, A, B, K_aw are 0)
    bus = controller_only != 0 or CI[CI_SAMPLED] == 0
    for c_ in range(CI[iuse] if bus else 0):  # the reference channels the block uses: (derivative d, axis a)
        d = CI[iuse + 1 + 2 * c_]
        a = CI[iuse + 2 + 2 * c_]
        # derivative d of the reference PPoly of axis a at t_eval, as scipy's PPoly(t, nu=d):
        # find_interval_ascending (extrapolating) then evaluate_poly1
        rec = ipp + a * PPOLY_REC
        m, k, obr, oc = CI[rec], CI[rec + 1], CI[rec + 2], CI[rec + 3]
        xa = CF[obr]
        xb = CF[obr + m - 1]
        interval = 0
        if not (xa <= t_eval <= xb):
            if t_eval < xa:
                interval = 0
            elif t_eval > xb:
                interval = m - 2
            else:
                interval = -1
        elif t_eval == xb:
            interval = m - 2
        else:
            low = 0
            high = m - 2
            if t_eval < CF[obr + 1]:
                high = low
            while low < high:
                mid = (high + low) // 2
                if t_eval < CF[obr + mid]:
                    high = mid
                elif t_eval >= CF[obr + mid + 1]:
                    low = mid + 1
                else:
                    low = mid
                    break
            interval = low
        if interval < 0:
            W[obus + d * nref + a] = _np.nan
            continue
        sx = t_eval - CF[obr + interval]
        res = 0.0
        z = 1.0
        for kp in range(k):
            if d == 0:
                prefactor = 1.0
            elif kp < d:
                continue
            else:
                prefactor = 1.0
                for j in range(kp, kp - d, -1):
                    prefactor *= j
            res = res + CF[oc + (k - kp - 1) * (m - 1) + interval] * z * prefactor
            if kp < k - 1 and kp >= d:
                z *= sx
        W[obus + d * nref + a] = res
    # ---------------------------------------------------------------- controller: the sensors
    isens = CI[CI_I_SENSORS]
    for sn in range(CI[CI_NSENSORS] if bus else 0):
        rs = isens + sn * SENSOR_REC
        kind, channels, bo, ip, fp = CI[rs], CI[rs + 1], obus + CI[rs + 2], CI[rs + 3], CI[rs + 4]
        for c in range(channels):
            v = 0.0
            if kind == SENSOR_COORDINATE:
                v = _sensor_coordinate(c, ip, fp, oX, W, CF, CI)
            elif kind == SENSOR_RATE:
                v = _sensor_rate(c, ip, fp, oX, W, CF, CI)
            elif kind == SENSOR_STRAIN:
                v = _sensor_strain(c, ip, fp, oX, W, CF, CI)
            elif kind == SENSOR_STRAIN_RATE:
                v = _sensor_strain_rate(c, ip, fp, oX, W, CF, CI)
            W[bo + c] = v
    # ---------------------------------------------------------------- controller: w, u = D w + C z, sat(u)
    iwin, fset = CI[CI_I_WIN], CI[CI_F_SETPOINT]
    for j in range(nw if bus else 0):
        b = CI[iwin + 2 * j + 1]
        setpoint = W[obus + b] if b >= 0 else CF[fset + j]
        W[owin + j] = W[obus + CI[iwin + 2 * j]] - setpoint
    # The matrices D, C, A, B, K_aw as their nonzero entries in column order: CI[CI_I_COLS + m] is the CI offset of
    # [count, (column, row) ...] of matrix m, CF[CI[CI_F_D + m] + e] the value of entry e.  Adding them to the rows
    # in this order is LinearController's column order (a zero entry adds nothing to a finite sum).
    oz = oX + 2 * dof
    cols = CI_I_COLS_UPDATE if controller_only == 2 else CI_I_COLS  # (one name per line: the FMU's C translator)
    vals = CI_F_UPDATE if controller_only == 2 else CI_F_D
    for kk in range(nu):
        W[ou + kk] = 0.0
    for m_ in range(2):  # u = D w, then + C z
        le, fe = CI[cols + m_], CI[vals + m_]
        src = owin if m_ == 0 else oz
        for e in range(CI[le]):
            j, kk = CI[le + 1 + 2 * e], CI[le + 2 + 2 * e]
            W[ou + kk] = W[ou + kk] + CF[fe + e] * W[src + j]
    fmax = CI[CI_F_UMAX]
    for kk in range(nu):  # sat(u) = clip(u, -u_max, u_max); NaN stays NaN
        v = W[ou + kk]
        if v < -CF[fmax + kk]:  # noqa: PLR1730 (not max(): the comparison keeps a NaN, as np.clip does)
            v = -CF[fmax + kk]
        if v > CF[fmax + kk]:  # noqa: PLR1730
            v = CF[fmax + kk]
        W[ousat + kk] = v
    if controller_only == 1:
        return RHS_OK
    # ---------------------------------------------------------------- controller: ż (or the update's new state)
    ozd = dest + 2 * dof
    for m in range(nz):
        W[ozd + m] = 0.0
    for m_ in range(2, 5):  # ż = A z, then + B w, then + K_aw (sat(u) - u)
        le, fe = CI[cols + m_], CI[vals + m_]
        for e in range(CI[le]):
            j, m = CI[le + 1 + 2 * e], CI[le + 2 + 2 * e]
            if m_ == 2:
                v = W[oz + j]
            elif m_ == 3:
                v = W[owin + j]
            else:
                v = W[ousat + j] - W[ou + j]
            W[ozd + m] = W[ozd + m] + CF[fe + e] * v
    if controller_only == 2:
        return RHS_OK
    # ---------------------------------------------------------------- plant: checks, drives
    code = RHS_OK
    for i in range(nx):
        if not _math.isfinite(W[oX + i]):
            code = RHS_NONFINITE_STATE
            break
    if code == RHS_OK and geom >= 0 and not W[oX + geom] > 0.0:
        code = RHS_NO_BEAM
    if code == RHS_OK:
        for kk in range(nu):
            if not _math.isfinite(W[ousat + kk]):
                code = RHS_NONFINITE_INPUTS
                break
    if code == RHS_OK:
        for i in range(dof):
            W[oqdd + i] = 0.0
        for i in range(dof):
            W[dest + i] = W[oX + dof + i]
        ia, fa = CI[CI_I_AXES], CI[CI_F_AXES]
        for a in range(CI[CI_NAXES]):
            ra, fra = ia + a * AXIS_REC, fa + a * AXIS_FREC
            ca = CI[ra]
            kind = CI[ra + 2]
            # <extended>
            if dynamic and (CF[fra + 6] != 0.0 or (kind == DRIVE_FRICTION and CF[fra + 4] == LOCK_LOCKED)):
                # held at rest: by a rigid end stop (flexarm.elements.contact._HoldOnStop) or a stuck friction
                # screw (driven, q̈ = 0, rate 0)
                W[dest + ca] = 0.0
                W[oad + ca] = 0.0
            elif kind == DRIVE_FRICTION:  # sliding: a free axis with the added inertia m_s / g_s (the force below)
                po = CI[ra + 5]
                W[oad + ca] = CF[po + 2] / (CF[po] if CF[fra + 4] == SLIDE_FORWARD else CF[po + 1])
            elif kind == DRIVE_LEADSCREW:
            #| if kind == DRIVE_LEADSCREW:
            # </extended>
                ua = W[ousat + CI[ra + 1]]
                if _screw_held(ua, W[oX + dof + ca], CF, fra):
                    W[dest + ca] = 0.0  # self-locking: the screw does not turn without input
                else:
                    v = W[oX + CI[ra + 6]]
                    W[oqdd + ca] = ua / (CF[fra + 1] + CF[fra + 2] * v + CF[fra + 3] * v * v)
            # <extended>
            elif kind == DRIVE_PRESCRIBED:
                # acceleration (m/s^2 or rad/s^2) of the prescribed motion of flexarm.motion
                mk, mcount, mo = CI[ra + 3], CI[ra + 4], CI[ra + 5]
                acc = 0.0
                if mk == MOTION_SINE:  # (offset, amplitude, frequency, phase)
                    acc = -CF[mo + 1] * CF[mo + 2] ** 2 * _math.sin(CF[mo + 2] * t_eval + CF[mo + 3])
                elif mk == MOTION_SPINUP:  # (final_rate, duration, offset)
                    w_s, T_s = CF[mo], CF[mo + 1]
                    if not (t_eval <= 0.0 or t_eval >= T_s):
                        acc = (w_s / T_s) * (1.0 - _math.cos(2.0 * _math.pi * t_eval / T_s))
                elif mk == MOTION_POLYNOMIAL:  # (c0, c1, ...)
                    for kk in range(mcount - 1, 1, -1):
                        acc = acc * t_eval + kk * (kk - 1) * CF[mo + kk]
                elif mk == MOTION_SMOOTHSTEP:  # (start, end, duration)
                    st, en, T_s = CF[mo], CF[mo + 1], CF[mo + 2]
                    if not (t_eval <= 0.0 or t_eval >= T_s):
                        sm = min(max(t_eval / T_s, 0.0), 1.0)
                        acc = (en - st) / T_s**2 * 60.0 * sm * (1.0 - sm) * (1.0 - 2.0 * sm)
                W[oqdd + ca] = acc
            # </extended>
        # ------------------------------------------------------------ plant: the equations
        op = CI[CI_F_P]
        _equations(W, oX, CF, op, W, (om, oh), CF, CI[CI_F_FW])  # M into W[om:], f = h + Σ w_j G_j into W[oh:]
        oin = CI[CI_I_INPUTS]
        for kk in range(nu):
            target = CI[oin + kk]
            # <extended>
            if target >= 0:
                W[oh + target] += W[ousat + kk]
            else:  # the axis record -1 - target is a friction screw's: sliding, the force clip(u) / g_s on its axis
                ra, fra = ia + (-1 - target) * AXIS_REC, fa + (-1 - target) * AXIS_FREC
                state = CF[fra + 4]
                if state != LOCK_LOCKED and CF[fra + 6] == 0.0:
                    po = CI[ra + 5]
                    uk = W[ousat + kk]
                    if -CF[po + 3] > uk:  # FrictionLeadscrewDrive.input_force: min(max(u, -F_max), F_max)
                        uk = -CF[po + 3]
                    if CF[po + 3] < uk:
                        uk = CF[po + 3]
                    W[oh + CI[ra]] += uk / (CF[po] if state == SLIDE_FORWARD else CF[po + 1])
            #| W[oh + target] += W[ousat + kk]
            # </extended>
        # the reference's order: M finite, then f finite, then the positive-definiteness test
        for i in range(dof * dof):
            if not _math.isfinite(W[om + i]):
                code = RHS_NONFINITE_MASS
                break
        # ------------------------------------------------------------ plant: the force elements
        # FlexibleArm.solve: applied = the sum of the elements' generalized forces (in their order), f += applied,
        # and a driven axis that is not held moves by its mobility x applied (the leadscrew: 1 / its inertia).
        # <extended>
        iel = CI[CI_I_ELEMENTS]
        if code == RHS_OK and CI[iel] > 0:  # after the M check, before the f check (as FlexibleArm.solve)
            oap, oes = CI[CI_W_APPLIED], CI[CI_W_ELEMENT]
            for i in range(dof):
                W[oap + i] = 0.0
            for el in range(CI[iel]):
                rec = iel + 1 + el * ELEMENT_REC
                e_kind, e_ip, e_fp = CI[rec], CI[rec + 1], CI[rec + 2]
                if e_kind == ELEMENT_END_STOP:
                    # ElasticEndStops.stop_force: F = -n max(0, k δ + c δ̇) while the penetration δ > 0
                    e_i = CI[e_ip]
                    e_r = W[oX + e_i]
                    e_rate = W[oX + dof + e_i]
                    e_up = e_r - CF[e_fp + 1]
                    e_low = CF[e_fp] - e_r
                    e_f = 0.0
                    if e_up > 0.0:
                        e_v = CF[e_fp + 2] * e_up + CF[e_fp + 3] * e_rate
                        e_f = -(e_v if e_v > 0.0 else 0.0)  # Python's max(0.0, v): 0.0 unless v > 0 (NaN too)
                    elif e_low > 0.0:
                        e_v = CF[e_fp + 2] * e_low - CF[e_fp + 3] * e_rate
                        e_f = e_v if e_v > 0.0 else 0.0
                    W[oap + e_i] += e_f
                elif CI[rec + 3] != 0:  # an element compiled as a part of its own (PARTS), at this address
                    e_code = _call_element(CI[rec + 3], e_ip, e_fp, oX, om, oap, oes, W, CF, CI)
                    if e_code != RHS_OK:
                        code = e_code
            for i in range(dof):
                W[oh + i] += W[oap + i]
            for a in range(CI[CI_NAXES]):
                ra, fra = ia + a * AXIS_REC, fa + a * AXIS_FREC
                ca = CI[ra]
                if CI[ra + 2] == DRIVE_LEADSCREW and CF[fra + 6] == 0.0 and not _screw_held(
                        W[ousat + CI[ra + 1]], W[oX + dof + ca], CF, fra):
                    v = W[oX + CI[ra + 6]]
                    W[oqdd + ca] += (1.0 / (CF[fra + 1] + CF[fra + 2] * v + CF[fra + 3] * v * v)) * W[oap + ca]
        # </extended>
        if code == RHS_OK:
            for i in range(dof):
                if not _math.isfinite(W[oh + i]):
                    code = RHS_NONFINITE_FORCES
                    break
        # ------------------------------------------------------------ plant: M_FF q̈_F = f_F − M_FC q̈_C
        for a in range(nf):
            i = CI[ofree + a]
            sm = W[oh + i]
            for c in range(nd):
                j = CI[odriven + c]
                sm -= W[om + i * dof + j] * W[oqdd + j]
            W[ob + a] = sm
        # Cholesky factor of the free block: the positive-definiteness test (the report's S flag, as in
        # FlexibleArm.state_derivative: not PD, or pivot ratio <= SINGULAR_PIVOT_RATIO) and the solve.  The
        # block's lower triangle is gathered into L first, then factored in place (the same numbers).
        for i in range(nf):
            fi = om + CI[ofree + i] * dof
            for j in range(i + 1):
                W[oL + i * nf + j] = W[fi + CI[ofree + j]]
        # <extended>
        if dynamic:  # the drives' added inertias on the diagonal (FlexibleArm.solve), positive ones in the test
            for i in range(nf):
                added = W[oad + CI[ofree + i]]
                if added < 0.0:
                    negative = True
            for i in range(nf if not negative else 0):
                W[oL + i * nf + i] += W[oad + CI[ofree + i]]
        # </extended>
        dmin = _np.inf
        dmax = 0.0
        for j in range(nf if code == RHS_OK else 0):
            oj = oL + j * nf
            sm = W[oj + j]
            for kk in range(j):
                sm -= W[oj + kk] * W[oj + kk]
            if not sm > 0.0:
                code = RHS_SINGULAR
                break
            dj = _math.sqrt(sm)
            W[oj + j] = dj
            dmin = min(dmin, dj)
            dmax = max(dmax, dj)
            for i in range(j + 1, nf):
                oi = oL + i * nf
                sm = W[oi + j]
                for kk in range(j):
                    sm -= W[oi + kk] * W[oj + kk]
                W[oi + j] = sm / dj
        if code == RHS_OK and nf > 0 and dmin <= CF[CF_PIVOT_RATIO] * dmax:
            code = RHS_SINGULAR
    # <extended>
    if code == RHS_OK and negative:
        # FlexibleArm.solve with a negative added inertia: the arm's own block passed the test above; the block
        # with the drive's equation is solved by Gaussian elimination with partial pivoting (LAPACK's dgesv)
        olu = CI[CI_W_LU]
        for i in range(nf):
            fi = om + CI[ofree + i] * dof
            for j in range(nf):
                W[olu + i * nf + j] = W[fi + CI[ofree + j]]
            W[olu + i * nf + i] += W[oad + CI[ofree + i]]
        for c in range(nf):
            p_ = c
            big = abs(W[olu + c * nf + c])
            for i in range(c + 1, nf):
                if abs(W[olu + i * nf + c]) > big:
                    big = abs(W[olu + i * nf + c])
                    p_ = i
            if p_ != c:
                for j in range(nf):
                    v = W[olu + c * nf + j]
                    W[olu + c * nf + j] = W[olu + p_ * nf + j]
                    W[olu + p_ * nf + j] = v
                v = W[ob + c]
                W[ob + c] = W[ob + p_]
                W[ob + p_] = v
            for i in range(c + 1, nf):
                lv = W[olu + i * nf + c] / W[olu + c * nf + c]
                for j in range(c + 1, nf):
                    W[olu + i * nf + j] -= lv * W[olu + c * nf + j]
                W[ob + i] -= lv * W[ob + c]
        for i in range(nf - 1, -1, -1):
            sm = W[ob + i]
            for j in range(i + 1, nf):
                sm -= W[olu + i * nf + j] * W[ob + j]
            W[ob + i] = sm / W[olu + i * nf + i]
    elif code == RHS_OK:
    #| if code == RHS_OK:
    # </extended>
        for i in range(nf):  # forward substitution L y = b
            sm = W[ob + i]
            for kk in range(i):
                sm -= W[oL + i * nf + kk] * W[ob + kk]
            W[ob + i] = sm / W[oL + i * nf + i]
        for i in range(nf - 1, -1, -1):  # back substitution L^T x = y
            sm = W[ob + i]
            for kk in range(i + 1, nf):
                sm -= W[oL + kk * nf + i] * W[ob + kk]
            W[ob + i] = sm / W[oL + i * nf + i]
    if code == RHS_OK:
        for a in range(nf):
            W[oqdd + CI[ofree + a]] = W[ob + a]
        for i in range(dof):
            W[dest + dof + i] = W[oqdd + i]
        for i in range(nx):
            if not _math.isfinite(W[dest + i]):
                code = RHS_NONFINITE_DERIVATIVE
                break
    return code


# ================================================================ parts compiled on first use
# A force element whose code is large and which few runs use is a C callback of its own (ELEMENT_SIGNATURE),
# compiled (and cached) only when a run first uses it: its compilation does not weigh on everybody's first
# run.  ``_rhs_body`` calls it through the address in its element record (ELEMENT_REC), which
# flexarm.compiled.loop fills from ``Kernel.part`` (flexarm.compiled.build).
#: element(e_ip, e_fp, oX, om, oap, oes, W, CF, CI) -> RHS_* code: adds the element's generalized force at the
#: state W[oX:] (M at W[om:], scratch at W[oes:]) to W[oap:]; its int and float parameters at CI[e_ip:], CF[e_fp:].
ELEMENT_SIGNATURE = _i64(_i64, _i64, _i64, _i64, _i64, _i64, _pf, _pf, _pi)
_call_element = _call_intrinsic(ELEMENT_SIGNATURE)


# The generated elastic force alone (its row of generalized_forces), for the stiffness of a model that has no
# closed form of it (case 1): K = -dQ_el/dq_f, the force being linear in the flexible coordinates.
_elastic_force = (_equation_intrinsic(EOM_SOURCE, ("generalized_forces",),
                                      outputs=tuple(ELASTIC_ROW * DOF + i for i in range(DOF)))
                  if ELASTIC_ROW >= 0 else None)


def _element_modal_damping(e_ip, e_fp, oX, om, oap, oes, W, CF, CI):
    """ModalDamping (ELEMENT_MODAL_DAMPING): its generalized force added to W[oap:]; RHS_SINGULAR when a
    direction's mass block is not positive definite (the force is then computed with a unit pivot).

    int parameters: index of r, number of directions, ``probed``; if probed, the count and indices of every
    flexible coordinate; then per direction its size and coordinates.  float parameters per direction: the
    coefficients k_i of K_ii = k_i / r³ (not probed) and the ratios ζ_i.
    """
    dof = DOF
    code = RHS_OK
    # ModalDamping: per direction g, Q_g = -C q̇_g with C = M_gg Φ diag(2 ζ_i ω_i) Φᵀ M_gg and
    # K φ = ω² M_gg φ, K = diag(k_i / r³) (case 2) or probed.  With M_gg = L Lᵀ (Cholesky) and L⁻¹ K L⁻ᵀ = V Λ Vᵀ
    # (cyclic Jacobi, ascending), Φ = L⁻ᵀ V and M_gg Φ = L V =: G: Q_g = -G diag(2 ζ_i √λ_i) Gᵀ q̇_g.
    e_r3 = W[oX + CI[e_ip]] ** 3.0
    probed = CI[e_ip + 2]
    e_ii = e_ip + 3
    e_ff = e_fp
    nfx = 0
    oD = oes
    if probed:
        # ModalDamping.stiffness of a model without a closed form: D[:, j] = Q_el(base) - Q_el(base + e_j) over
        # the flexible coordinates j, base = q with every flexible coordinate 0 and q̇ = 0; K = (D + Dᵀ) / 2
        nfx = CI[e_ip + 3]
        ifx = e_ip + 4
        e_ii = ifx + nfx
        oxp = oD + nfx * nfx
        of0, ofj = oxp + 2 * dof, oxp + 3 * dof
        oes = oxp + 4 * dof  # the directions' scratch after the probes'
        for i in range(dof):
            W[oxp + i] = W[oX + i]
            W[oxp + dof + i] = 0.0
        for c in range(nfx):
            W[oxp + CI[ifx + c]] = 0.0
        for pj in range(-1, nfx):  # one evaluation site: the elastic force's code is emitted once
            if pj >= 0:
                W[oxp + CI[ifx + pj]] = 1.0
            _elastic_force(W, oxp, CF, CI[CI_F_P], W, (ofj,))
            if pj < 0:
                for i in range(dof):
                    W[of0 + i] = W[ofj + i]
            else:
                W[oxp + CI[ifx + pj]] = 0.0
                for a in range(nfx):
                    W[oD + a * nfx + pj] = W[of0 + CI[ifx + a]] - W[ofj + CI[ifx + a]]
    e_pos = 0  # position of the direction's first coordinate among the flexible ones
    for e_g in range(CI[e_ip + 1]):
        e_n = CI[e_ii]
        e_ix = e_ii + 1
        nn = e_n * e_n
        oLg, oBg, oVg, oGg = oes, oes + nn, oes + 2 * nn, oes + 3 * nn
        olam, oyg = oes + 4 * nn, oes + 4 * nn + e_n
        for i in range(e_n):  # L: Cholesky factor of M_gg (lower, row-major)
            for j in range(i + 1):
                sm = W[om + CI[e_ix + i] * dof + CI[e_ix + j]]
                for kk in range(j):
                    sm -= W[oLg + i * e_n + kk] * W[oLg + j * e_n + kk]
                if i == j:
                    if not sm > 0.0:
                        code = RHS_SINGULAR
                        sm = 1.0
                    W[oLg + i * e_n + i] = _math.sqrt(sm)
                else:
                    W[oLg + i * e_n + j] = sm / W[oLg + j * e_n + j]
                    W[oLg + j * e_n + i] = 0.0
        for c in range(e_n):  # L⁻¹ into G, column by column (lower triangular)
            for i in range(e_n):
                sm = 1.0 if i == c else 0.0
                for kk in range(c, i):
                    sm -= W[oLg + i * e_n + kk] * W[oGg + kk * e_n + c]
                W[oGg + i * e_n + c] = sm / W[oLg + i * e_n + i] if i >= c else 0.0
        if probed:  # B = L⁻¹ K L⁻ᵀ with the probed K: T = L⁻¹ K (in V's place), B = T L⁻ᵀ, V = I
            for i in range(e_n):
                for j in range(e_n):
                    sm = 0.0
                    for kk in range(i + 1):
                        a, b = e_pos + kk, e_pos + j
                        sm += W[oGg + i * e_n + kk] * (0.5 * (W[oD + a * nfx + b] + W[oD + b * nfx + a]))
                    W[oVg + i * e_n + j] = sm
            for i in range(e_n):
                for j in range(e_n):
                    sm = 0.0
                    for kk in range(j + 1):
                        sm += W[oVg + i * e_n + kk] * W[oGg + j * e_n + kk]
                    W[oBg + i * e_n + j] = sm
            for i in range(e_n):
                for j in range(e_n):
                    W[oVg + i * e_n + j] = 1.0 if i == j else 0.0
        else:
            for i in range(e_n):  # B = L⁻¹ K L⁻ᵀ (symmetric), V = I
                for j in range(e_n):
                    sm = 0.0
                    for kk in range(min(i, j) + 1):
                        sm += W[oGg + i * e_n + kk] * (CF[e_ff + kk] / e_r3) * W[oGg + j * e_n + kk]
                    W[oBg + i * e_n + j] = sm
                    W[oVg + i * e_n + j] = 1.0 if i == j else 0.0
        for sweep in range(50):  # cyclic Jacobi: rotations zero B[p, q], accumulated in V
            off = 0.0
            for i in range(e_n):
                for j in range(i + 1, e_n):
                    off += W[oBg + i * e_n + j] ** 2
            if not off > 0.0:
                break
            for p_ in range(e_n):
                for q_ in range(p_ + 1, e_n):
                    apq = W[oBg + p_ * e_n + q_]
                    app, aqq = W[oBg + p_ * e_n + p_], W[oBg + q_ * e_n + q_]
                    if abs(apq) <= 1e-18 * _math.sqrt(abs(app * aqq)):
                        W[oBg + p_ * e_n + q_] = 0.0  # negligible: changes λ by ~1e-36 relative
                        W[oBg + q_ * e_n + p_] = 0.0
                        continue
                    th = (aqq - app) / (2.0 * apq)
                    tn = 1.0 / (abs(th) + _math.sqrt(th * th + 1.0))
                    if th < 0.0:
                        tn = -tn
                    cs = 1.0 / _math.sqrt(tn * tn + 1.0)
                    sn = tn * cs
                    for kk in range(e_n):  # B J (columns p, q)
                        bp, bq = W[oBg + kk * e_n + p_], W[oBg + kk * e_n + q_]
                        W[oBg + kk * e_n + p_] = cs * bp - sn * bq
                        W[oBg + kk * e_n + q_] = sn * bp + cs * bq
                    for kk in range(e_n):  # Jᵀ (B J) (rows p, q)
                        bp, bq = W[oBg + p_ * e_n + kk], W[oBg + q_ * e_n + kk]
                        W[oBg + p_ * e_n + kk] = cs * bp - sn * bq
                        W[oBg + q_ * e_n + kk] = sn * bp + cs * bq
                    for kk in range(e_n):  # V J
                        bp, bq = W[oVg + kk * e_n + p_], W[oVg + kk * e_n + q_]
                        W[oVg + kk * e_n + p_] = cs * bp - sn * bq
                        W[oVg + kk * e_n + q_] = sn * bp + cs * bq
                    W[oBg + p_ * e_n + q_] = 0.0  # zero by the choice of the rotation
                    W[oBg + q_ * e_n + p_] = 0.0
        for i in range(e_n):
            W[olam + i] = W[oBg + i * e_n + i]
        for i in range(e_n):  # ascending eigenvalues (scipy.linalg.eigh's order: ζ_i of mode i)
            best = i
            for j in range(i + 1, e_n):
                if W[olam + j] < W[olam + best]:
                    best = j
            if best != i:
                lv = W[olam + i]
                W[olam + i] = W[olam + best]
                W[olam + best] = lv
                for kk in range(e_n):
                    lv = W[oVg + kk * e_n + i]
                    W[oVg + kk * e_n + i] = W[oVg + kk * e_n + best]
                    W[oVg + kk * e_n + best] = lv
        for i in range(e_n):  # G = L V
            for j in range(e_n):
                sm = 0.0
                for kk in range(i + 1):
                    sm += W[oLg + i * e_n + kk] * W[oVg + kk * e_n + j]
                W[oGg + i * e_n + j] = sm
        ozeta = e_ff if probed else e_ff + e_n  # the ζ_i of the direction
        for j in range(e_n):  # y = diag(2 ζ_j ω_j) Gᵀ q̇_g, ω_j = √max(λ_j, 0)
            sm = 0.0
            for i in range(e_n):
                sm += W[oGg + i * e_n + j] * W[oX + dof + CI[e_ix + i]]
            lv = W[olam + j]
            W[oyg + j] = sm * (2.0 * CF[ozeta + j] * _math.sqrt(lv if lv > 0.0 else 0.0))
        for i in range(e_n):  # applied_g -= G y
            sm = 0.0
            for j in range(e_n):
                sm += W[oGg + i * e_n + j] * W[oyg + j]
            W[oap + CI[e_ix + i]] -= sm
        e_ii = e_ix + e_n
        e_ff += e_n if probed else 2 * e_n
        e_pos += e_n
    return code


_call_rhs = _call_intrinsic(RHS_SIGNATURE)
#: energies(W, x_offset, CF, p_offset, out, out_offset) -> 0: the model's energy terms (the generated ``energies``)
#: of the state W[x_offset:] into out[out_offset:]; the kernel calls it through its address in CI[CI_ENERGIES]
ENERGIES_SIGNATURE = _i64(_pf, _i64, _pf, _i64, _pf, _i64)
_call_energies = _call_intrinsic(ENERGIES_SIGNATURE)


def _energies_body(W, oX, CF, op, out, oo):
    """The energy terms of the model (MODE_DERIVED's columns), a C callback of the model's module beside the
    right-hand side: the same emitted code the kernel inlined before it was shared by every model."""
    _energies(W, oX, CF, op, out, (oo,))
    return 0


# ================================================================ the kernel
def _kernel_body(mode, W, IW, CF, CI, S, grid, ngrid, out, t_arg, n_arg, rhs_address):
    """The compiled closed loop; ``mode`` says what to do (MODE_*), see the modes above.

    MODE_ADVANCE integrates with DOP853 from the state in (W, IW) until t >= t_arg, an event, or n_arg
    evaluations, and returns an ADV_* code, or an RHS_* code when the right-hand side failed
    (W[CI_W_FAILX:] / W[W_FAIL_T] then hold the failing state and its time).  It returns only between steps, so
    the steps taken do not depend on t_arg or the budget.  On the first call (IW[IW_PHASE] == PH_START) it
    evaluates F(0, y) and, if W[W_H] <= 0, SciPy's initial step (Hairer, Norsett & Wanner II.4, error order 7).
    Step-size control: h_new = h safety err^-(1/8 - beta/5) err_previous^beta (Hairer's DOP853 with the PI
    stabilisation beta; beta = 0 with (0.9, 0.2, 10) is SciPy's rule).  An evaluation in the integration is row
    ``row`` of the tableau (CI_I_TABLEAU; DOP853's zero coefficients left out) from ``base`` at
    t_base + c h_eval, into stage ``dest``.  MODE_RHS returns the RHS_* code of its evaluation; the other modes 0.
    """
    nx, nu = CI[CI_NX], CI[CI_NU]
    dof = CI[CI_DOF]  # read at run time: one kernel serves every model (its loops over dof only index)
    oy, of, oyo, oK, oX = CI[CI_W_Y], CI[CI_W_F], CI[CI_W_YOLD], CI[CI_W_K], CI[CI_W_X]
    oF, ousat = CI[CI_W_DENSE], CI[CI_W_USAT]
    n_stages = 12
    # -------------------------------------------------------------------------- dense output, sampling
    if mode == MODE_DENSE or mode == MODE_SAMPLE:
        t_new = W[W_T]
        filled = IW[IW_FILLED] if mode == MODE_SAMPLE else 0
        while True:
            if mode == MODE_SAMPLE:
                if not (filled < ngrid and grid[filled] <= t_arg + 1e-12 * max(1.0, t_arg)):
                    break
                t = min(grid[filled], t_new)
            else:
                t = t_arg
            _dense_output(t, W, oF, oyo, nx, W, oX)  # at t into W[oX]
            if mode == MODE_DENSE:
                for i in range(nx):
                    out[i] = W[oX + i]
                return 0
            for i in range(nx):
                S[filled * nx + i] = W[oX + i]
            filled += 1
        IW[IW_FILLED] = filled
        return 0
    # -------------------------------------------------------------------------- the evaluations
    itab, fc = CI[CI_I_TABLEAU], CI[CI_F_TAB_C]
    t_end = CF[CF_T_END]
    rtol, atol, max_step = CF[CF_RTOL], CF[CF_ATOL], CF[CF_MAX_STEP]
    safety, min_factor, max_factor, beta = CF[CF_SAFETY], CF[CF_MIN_FACTOR], CF[CF_MAX_FACTOR], CF[CF_BETA]
    exponent = -(1.0 / 8.0 - 0.2 * beta)
    # <extended>
    # a sampled controller's pair: Verner's efficient 7(6), 10 stages in DOP853's rows (flexarm.compiled._verner;
    # its error row in E5_ROW, SciPy's RK norm), the rest of the step as DOP853's
    verner = CI[CI_PAIR] == PAIR_VERNER76
    if verner:
        n_stages = 10
        exponent = -(1.0 / 7.0 - 0.2 * beta)
    # </extended>
    min_step_collapse = CF[CF_MIN_STEP]
    iev = CI[CI_I_EVENTS]
    osg = CI[CI_W_SIGNS]
    updates = CI[CI_UPDATES] != 0  # a sampled controller's updates run here, at t_k = k CF_SAMPLE_TIME
    t_final = CF[CF_T_FINAL]
    nfev0 = IW[IW_NFEV]
    # the next evaluation (MODE_ADVANCE): task 0 first derivative, 1 Euler step of the initial-step rule, 2 a
    # stage of a step (row 0: a new attempt still to set up), 3 a stage of the interpolant; -1 at a step boundary
    task = -1
    row = 0
    dest = oK
    base = oy
    t_base = 0.0
    h_eval = 0.0
    t = W[W_T]
    h = 0.0
    h_abs = 0.0
    t_new = t
    min_step = 0.0
    rejected = False
    attention = False
    h0 = 0.0
    d1 = 0.0
    t_eval = t_arg
    sample = 0
    repeats = n_arg
    reread = False  # after an update at a sample instant: the witnesses' signs are read at the new state
    # A step that ends at a sample instant whose update follows here needs F(t_new, y_new) under the old inputs
    # (DOP853's last stage, K[12]) only for its dense output and for witnesses that read the last evaluation
    # (F, M, q̈: EVENT_CONDITION, EVENT_FRICTION_*, an EVENT_AFFINE with x-dot terms): its error estimate does not
    # use it (E5[12] = E3[12] = 0) and the segment after the update starts from F(t_k, y) under the new inputs.
    # Without such witnesses that stage is evaluated only when the dense output is asked for (task 4), one
    # evaluation of the 13 per sample interval less; the steps and states are the same bits.  The condition
    # limit's witness reads M and its Cholesky factor, which do not depend on the inputs: it is deferred to the
    # evaluation of F(t_k, y) after the update (the same M, the same bits); if it changed sign there, the update
    # is undone (z from y_old, the counters, samples and step size saved before it) and the step ends as it would
    # have, K[12] evaluated, its interpolant, ADV_ATTENTION.
    lazy_last = updates
    # <extended>
    for ev in range(CI[iev] if updates else 0):
        rec = iev + 1 + ev * EVENT_REC
        e_kind = CI[rec]
        if (e_kind == EVENT_FRICTION_BRANCH or e_kind == EVENT_FRICTION_BREAKAWAY
                or (e_kind == EVENT_AFFINE and CI[CI[rec + 2]] < CI[rec + 1])):
            lazy_last = False
    # </extended>
    pending_last = False  # the accepted step's K[12] (and so W[of]) is not evaluated yet
    skip = False
    deferred = False  # F(t_k) after an update of a pending step: the condition witnesses are still to be read
    deferred_pass = False  # the witness pass over the deferred (condition) witnesses
    # <extended>
    kappa_kept = -1.0  # the deferred pass's condition number, for the signs read next at the same state
    # </extended>
    saved_h = 0.0
    saved_err = 0.0
    saved_filled = 0
    controller_only = 1 if mode == MODE_DERIVED else 0
    if mode == MODE_ADVANCE and IW[IW_PHASE] == PH_START:
        IW[IW_PHASE] = PH_STEP
        task, row, dest, base, t_base, h_eval = 0, 0, oK, oy, t, 0.0
    if mode == MODE_RHS:
        for i in range(nx):
            W[oX + i] = out[i]
        dest = CI[CI_W_OUT]
    while True:
        # ====================================================================== choose the evaluation point
        if mode == MODE_DERIVED:
            if sample >= n_arg:
                return 0
            for i in range(nx):
                W[oX + i] = S[sample * nx + i]
            t_eval = grid[sample]
        elif mode == MODE_ADVANCE:
            if task >= 5:
                # ------------------------------------------------------------ no evaluation: decisions
                if task == 7:  # after F(t0, y0) of a segment: SciPy's select_initial_step unless a step is given
                    task = -1
                    if W[W_H] <= 0.0:
                        # h0 from the scales of y0 and f0, then F(t0 + h0, y0 + h0 f0)
                        interval = abs(t_end - t)
                        if interval == 0.0:
                            W[W_H] = 0.0
                            continue
                        d0 = 0.0
                        d1 = 0.0
                        for i in range(nx):
                            scale = atol + abs(W[oy + i]) * rtol
                            v = W[oy + i] / scale
                            d0 += v * v
                            v = W[of + i] / scale
                            d1 += v * v
                        d0 = _math.sqrt(d0 / nx)
                        d1 = _math.sqrt(d1 / nx)
                        if d0 < 1e-5 or d1 < 1e-5:
                            h0 = 1e-6
                        else:
                            h0 = 0.01 * d0 / d1
                        h0 = min(h0, interval)
                        task, row, dest, base, t_base, h_eval = 1, EULER_ROW, oK + nx, oy, t, h0
                    continue
                # the event witnesses at the state W[oy] (flexarm.events), with F of that state in W[of] and the
                # scratch of its evaluation (M, f, q̈, sat(u)): task 5 after an accepted step (a sign change
                # returns to Python, which locates and handles the crossing), task 6 after a sampled controller's
                # update (the signs are read; a jump is no crossing)
                attention = False
                jump = False
                kappa = -1.0  # not computed yet
                # <extended>
                if task == 6 and kappa_kept >= 0.0:  # right after the deferred pass: the same M and factor
                    kappa = kappa_kept
                kappa_kept = -1.0
                # </extended>
                for pass_ in range(2):  # the witnesses that need an evaluation of their own last
                    for ev in range(CI[iev]):
                        rec = iev + 1 + ev * EVENT_REC
                        e_kind = CI[rec]
                        if (e_kind == EVENT_FREE_ACCELERATION) != (pass_ == 1):
                            continue
                        if task == 5 and (e_kind == EVENT_CONDITION) != deferred_pass and (pending_last
                                                                                         or deferred_pass):
                            continue  # a pending step's condition witness: read after the update (deferred)
                        nnz, oi, ofw = CI[rec + 1], CI[rec + 2], CI[rec + 3]
                        g = 1.0
                        if e_kind == EVENT_LINEAR:  # LinearEvent.witness: sum of w_i x_i (from 0), minus the offset
                            g = 0.0
                            for c in range(nnz):
                                g += CF[ofw + c] * W[oy + CI[oi + c]]
                            g = g - CF[ofw + nnz]
                        elif e_kind == EVENT_TIP_RATIO:  # SmallDeflection, Divergence: limit - |tip|/r
                            g = _tip_ratio_witness(W, oy, CI, CF, oi, nnz, ofw)
                        # <extended>
                        elif e_kind == EVENT_AFFINE:  # sum w x + sum v xdot - constant while active
                            if CF[ofw] != 0.0:
                                nxw = CI[oi]
                                g = 0.0
                                for c in range(nnz):
                                    src = oy if c < nxw else of
                                    g += CF[ofw + 2 + c] * W[src + CI[oi + 1 + c]]
                                g = g - CF[ofw + 2 + nnz]
                            else:
                                g = CF[ofw + 1]
                        elif e_kind == EVENT_SCREW_STOP:  # ScrewStops.witness: direction x rate while turning
                            fra = CI[CI_F_AXES] + CI[oi] * AXIS_FREC
                            g = CF[fra + 5] * W[oy + CI[oi + 1]] if CF[fra + 4] == LOCK_TURNING else 1.0
                        elif e_kind == EVENT_SCREW_BREAKAWAY:  # ScrewBreaksAway.witness: F_b - |u| while locked,
                            # u of the state's evaluation
                            fra = CI[CI_F_AXES] + CI[oi] * AXIS_FREC
                            g = CF[fra] - abs(W[ousat + CI[oi + 1]]) if CF[fra + 4] == LOCK_LOCKED else 1.0
                        elif e_kind == EVENT_IMPACT:  # _Impact.witness: the gap, off the surface moving away
                            if CF[ofw] != 0.0:
                                r_, n_ = W[oy + CI[oi]], CF[ofw + 1]
                                g = r_ - CF[ofw + 2] if n_ > 0.0 else CF[ofw + 2] - r_
                                if n_ * W[oy + CI[oi + 1]] <= 0.0 and -1e-15 < g:
                                    g = -1e-15
                            else:
                                g = -1.0
                        elif e_kind == EVENT_FREE_ACCELERATION:  # _Rest.witness: n x the axis' acceleration with
                            # the stop's hold taken off (ImpactEndStops.free_acceleration)
                            if CF[ofw] != 0.0:
                                fra = CI[CI_F_AXES] + CI[oi] * AXIS_FREC
                                held = CF[fra + 6]
                                CF[fra + 6] = 0.0
                                _call_rhs(rhs_address, 0, W[W_T], oy, CI[CI_W_PROBE], W, CF, CI)
                                CF[fra + 6] = held
                                g = CF[ofw + 1] * W[CI[CI_W_PROBE] + CI[oi + 1]]
                        elif e_kind == EVENT_FRICTION_BRANCH:  # BranchReverses.witness: the nut force x d x s
                            if CF[ofw] != 0.0:
                                ra = CI[CI_I_AXES] + CI[oi] * AXIS_REC
                                po = CI[ra + 5]
                                uk = W[ousat + CI[ra + 1]]
                                if -CF[po + 3] > uk:
                                    uk = -CF[po + 3]
                                if CF[po + 3] < uk:
                                    uk = CF[po + 3]
                                nut = (uk - CF[po + 2] * W[of + dof + CI[ra]]) / CF[ofw + 3]
                                g = nut * CF[ofw + 1] * CF[ofw + 2]
                        elif e_kind == EVENT_FRICTION_BREAKAWAY:  # Breakaway.witness: u inside the friction cone
                            # of the holding force F_h = (M q̈ - f)_k of the stuck axis
                            if CF[ofw] != 0.0:
                                ra = CI[CI_I_AXES] + CI[oi] * AXIS_REC
                                po, ca = CI[ra + 5], CI[ra]
                                om, oh, oqdd = CI[CI_W_M], CI[CI_W_H], CI[CI_W_QDD]
                                hold = 0.0
                                for j in range(dof):  # in ascending j, as with a compile-time DOF
                                    hold += W[om + ca * dof + j] * W[oqdd + j]
                                hold = hold - W[oh + ca]
                                lo = CF[po + 1] * hold
                                hi = CF[po] * hold
                                if not lo <= hi:
                                    lo, hi = hi, lo
                                uk = W[ousat + CI[ra + 1]]
                                if -CF[po + 3] > uk:
                                    uk = -CF[po + 3]
                                if CF[po + 3] < uk:
                                    uk = CF[po + 3]
                                g = uk - lo if CI[oi + 1] == 0 else hi - uk
                                if g == 0.0:
                                    g = 5e-324  # the edge belongs to the closed cone (friction_events.ON_EDGE)
                        # </extended>
                        else:  # EVENT_CONDITION: kappa_1 of the free block at the state, from its evaluation:
                            # M in W[om:], its Cholesky factor L in W[oL:], as flexarm.plant.condition_number
                            # (||M_FF||_1 ||L^-T L^-1||_1; the drives' positive added inertias on the diagonal)
                            if kappa < 0.0:
                                kappa = 1.0
                                nf = CI[CI_NFREE]
                                if nf > 0:
                                    om, oL, oLi, ofree = CI[CI_W_M], CI[CI_W_L], CI[CI_W_LINV], CI[CI_I_FREE]
                                    oad = CI[CI_W_ADDED]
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
                                    for c in range(nf):  # X = L^-1, column by column (lower triangular)
                                        for i in range(nf):
                                            if i < c:
                                                W[oLi + i * nf + c] = 0.0
                                                continue
                                            sm = 1.0 if i == c else 0.0
                                            for kk in range(c, i):
                                                sm -= W[oL + i * nf + kk] * W[oLi + kk * nf + c]
                                            W[oLi + i * nf + c] = sm / W[oL + i * nf + i]
                                    n_inv = 0.0
                                    for j in range(nf):  # ||X^T X||_1
                                        col = 0.0
                                        for i in range(nf):
                                            v = 0.0
                                            for kk in range(max(i, j), nf):
                                                v += W[oLi + kk * nf + i] * W[oLi + kk * nf + j]
                                            col += abs(v)
                                        n_inv = max(n_inv, col)
                                    kappa = n1 * n_inv
                            g = CF[ofw] - _math.log(kappa if _math.isfinite(kappa) else 1e300)
                        if task == 6:
                            W[osg + ev] = 1.0 if g > 0.0 else 0.0
                            if (CI[rec + 4] & EVENT_JUMP_SENSITIVE) != 0 and not g > 0.0:
                                jump = True
                        elif (g > 0.0) != (W[osg + ev] != 0.0):
                            attention = True
                if task == 6:
                    # <extended>
                    # the update holds exactly 0 on a moving axis whose drive can stop held (CI_HELD_STOPS): the
                    # screw locks there (HybridIntegration._stop_held decides and stops the axis): Python's
                    stops = CI[CI_HELD_STOPS]
                    if stops != 0 and not jump:
                        oh = oy + 2 * dof + CI[CI_NB]  # the held inputs
                        for a in range(CI[CI_NAXES]):
                            if (stops >> a) & 1:
                                ra = CI[CI_I_AXES] + a * AXIS_REC
                                if W[oy + dof + CI[ra]] != 0.0 and W[oh + CI[ra + 1]] == 0.0:
                                    jump = True
                    # </extended>
                    if jump:  # an event acts on the jump (ScrewBreaksAway.after_jump), or a held stop: Python's,
                        # at this instant
                        return ADV_JUMP
                    task = 7
                    continue
                # <extended>
                if deferred_pass:
                    deferred_pass = False
                    oprobe = CI[CI_W_PROBE]
                    if not attention:  # F(t_k, y) under the new inputs is the segment's first derivative
                        kappa_kept = kappa
                        for i in range(nx):
                            W[of + i] = W[oprobe + i]
                        task = 6
                        continue
                    # the condition limit was passed in the step before the update: undo the update, then end
                    # that step as it would have ended (K[12], the interpolant, ADV_ATTENTION)
                    IW[IW_UPDATES] -= 1
                    IW[IW_K_NEXT] -= 1
                    t_end = W[W_T]
                    CF[CF_T_END] = t_end
                    W[W_H] = saved_h
                    W[W_ERR_PREV] = saved_err
                    IW[IW_FILLED] = saved_filled
                    reread = False
                    t = W[W_T_OLD]
                    h = W[W_H_STEP]
                    t_new = W[W_T]
                    task, row, dest, base, t_base, h_eval = 4, n_stages, oK + n_stages * nx, oyo, t, h
                    continue
                # </extended>
                if not attention and t_new < t_end:  # a step cut short by the segment's end does not count
                    IW[IW_SMALL] = IW[IW_SMALL] + 1 if h < min_step_collapse else 0
                filled = IW[IW_FILLED]
                # the step's grid samples: up to t_new; before it when the step ends at a sample instant of an
                # update in the kernel (the sample there shows the updated z: written after the update)
                tol = 1e-12 * max(1.0, t_new)
                exclusive = updates and t_new >= t_end and t_end < t_final
                if attention or (filled < ngrid and (grid[filled] < t_new - tol if exclusive
                                                     else grid[filled] <= t_new + tol)):
                    if pending_last:  # K[12] first: row 12 from y_old again (X = y_new, the same bits)
                        task, row, dest, base, t_base, h_eval = 4, n_stages, oK + n_stages * nx, oyo, t, h
                        continue
                    # the interpolant: three more stages from y_old (K[12] = f_new is already in place)
                    task, row, dest, base, t_base, h_eval = 3, n_stages + 1, oK + (n_stages + 1) * nx, oyo, t, h
                    continue
                task = -1
                continue
            if task < 0:
                # at a step boundary: stop here, or begin a step
                t = W[W_T]
                if IW[IW_SMALL] >= STEP_COLLAPSE_STEPS:
                    return ADV_COLLAPSE
                if t >= t_end and not (updates and t_end < t_final):
                    return ADV_FINISHED
                # <extended>
                if t >= t_end:
                    # ---------------------------------------------------- a sampled controller's update at t_k
                    # flexarm.integration.HybridIntegration._update_controller: z <- update(t_k, q, q̇, z, q̈)
                    # with q̈ = F(t_k, x)[dof:2 dof] under the held inputs (the step's last derivative, in W[of]),
                    # then the next segment from t_k with the step size reached (the restart of the reference)
                    oz, nb, oprobe = oy + 2 * dof, CI[CI_NB], CI[CI_W_PROBE]
                    deferred = pending_last  # (lazy_last: only the condition witnesses can be deferred)
                    saved_h, saved_err, saved_filled = W[W_H], W[W_ERR_PREV], IW[IW_FILLED]
                    _call_rhs(rhs_address, 2, t, oy, oprobe, W, CF, CI)
                    for m in range(nb):
                        W[oz + m] = W[oprobe + 2 * dof + m]
                    for kk in range(nu):
                        if CI[CI_DELAY] != 0:  # u_held <- u_pending, u_pending <- sat(u)
                            W[oz + nb + kk] = W[oz + nb + nu + kk]
                            W[oz + nb + nu + kk] = W[ousat + kk]
                        else:
                            W[oz + nb + kk] = W[ousat + kk]
                    IW[IW_UPDATES] += 1
                    IW[IW_K_NEXT] += 1
                    t_k = IW[IW_K_NEXT] * CF[CF_SAMPLE_TIME]
                    t_end = t_k if t_k < t_final * (1 - 1e-15) else t_final
                    CF[CF_T_END] = t_end
                    # the grid samples at t_k from the updated state (HybridIntegration._sample_state)
                    filled = IW[IW_FILLED]
                    tol = 1e-12 * max(1.0, t)
                    while filled < ngrid and grid[filled] <= t + tol:
                        for i in range(nx):
                            S[filled * nx + i] = W[oy + i]
                        filled += 1
                    IW[IW_FILLED] = filled
                    first = min(W[W_H], t_end - t)
                    W[W_H] = first if first > 0.0 else 0.0
                    W[W_ERR_PREV] = 1e-4
                    # (deferred: F(t_k, y) into the probe, K[0..12] of the step kept until the witnesses are read)
                    task, row, dest, base, t_base, h_eval = 0, 0, oprobe if deferred else oK, oy, t, 0.0
                    reread = True
                    continue
                # </extended>
                if t >= t_arg:
                    return ADV_CHUNK
                if IW[IW_NFEV] - nfev0 >= n_arg:
                    return ADV_BUDGET
                min_step = 10.0 * abs(_np.nextafter(t, _np.inf) - t)
                h_abs = W[W_H]
                if h_abs > max_step:
                    h_abs = max_step
                elif h_abs < min_step:
                    h_abs = min_step
                rejected = False
                task = 2
                row = 0
            if task == 2 and row == 0:
                # a new attempt with step size h_abs
                if h_abs < min_step:
                    return ADV_TOO_SMALL_STEP
                h = h_abs
                t_new = t + h
                if t_new - t_end > 0:
                    t_new = t_end
                h = t_new - t
                h_abs = abs(h)
                for i in range(nx):
                    W[oK + i] = W[of + i]
                row, dest, base, t_base, h_eval = 1, oK + nx, oy, t, h
            # X = base + (sum_j a_j K[j]) h_eval, the sum in the order of the tableau's columns
            _tableau_sum(W, CI, CF, itab, row, oK, nx, oX)
            for i in range(nx):
                W[oX + i] = W[base + i] + W[oX + i] * h_eval
            t_eval = t_base + CF[fc + row] * h_eval
            skip = lazy_last and task == 2 and row == n_stages and t_new >= t_end and t_end < t_final
            if not skip:
                IW[IW_NFEV] += 1
        if mode == MODE_DERIVED:
            _call_rhs(rhs_address, controller_only, t_eval, oX, dest, W, CF, CI)
            # result columns of sample ``sample``: sat(u), the raw energy terms, the tip deflections
            ne, nt = CI[CI_NENERGY], CI[CI_NTIP]
            for kk in range(nu):
                out[sample * nu + kk] = W[ousat + kk]
            _call_energies(CI[CI_ENERGIES], W, oX, CF, CI[CI_F_P], out, n_arg * nu + sample * ne)
            it, ft = CI[CI_I_TIP], CI[CI_F_TIP]
            for c in range(nt):
                v = 0.0
                count = CI[it]
                for kk in range(count):
                    v += CF[ft + kk] * W[oX + CI[it + 1 + kk]]
                out[n_arg * (nu + ne) + sample * nt + c] = v
                it += 1 + count
                ft += count
            sample += 1
            continue
        code = RHS_OK if skip else _call_rhs(rhs_address, controller_only, t_eval, oX, dest, W, CF, CI)
        pending_last = skip
        skip = False
        # ====================================================================== after the evaluation
        if mode == MODE_RHS:
            repeats -= 1
            if repeats > 0:
                continue
            oo = CI[CI_W_OUT]
            for i in range(nx):
                out[nx + i] = W[oo + i]
            return code
        if code != RHS_OK:
            W[W_FAIL_T] = t_eval
            ofx = CI[CI_W_FAILX]
            for i in range(nx):
                W[ofx + i] = W[oX + i]
            IW[IW_RHS_CODE] = code
            IW[IW_FAIL_TASK] = task
            return code
        if task == 0:  # F(t0, y0) is in K[0]
            # <extended>
            if deferred:  # (in the probe) the condition witnesses of the step before the update first
                deferred = False
                deferred_pass = True
                attention = False
                task = 5
                continue
            # </extended>
            for i in range(nx):
                W[of + i] = W[oK + i]
            task = 6 if reread else 7  # (the signs after an update), then the initial step
            reread = False
            continue
        if task == 1:  # F(t0 + h0, y0 + h0 f0) is in K[1]
            d2 = 0.0
            for i in range(nx):
                scale = atol + abs(W[oy + i]) * rtol
                v = (W[oK + nx + i] - W[of + i]) / scale
                d2 += v * v
            d2 = _math.sqrt(d2 / nx) / h0
            if d1 <= 1e-15 and d2 <= 1e-15:
                h1 = max(1e-6, h0 * 1e-3)
            else:
                h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
                # <extended>
                if verner:  # SciPy's rule with the estimate's order 6
                    h1 = (0.01 / max(d1, d2)) ** (1.0 / 7.0)
                # </extended>
            W[W_H] = min(100 * h0, h1, abs(t_end - t), max_step)
            task = -1
            continue
        if task == 4:  # the accepted step's K[12], asked for by its dense output: then the interpolant
            pending_last = False
            for i in range(nx):
                W[of + i] = W[oK + n_stages * nx + i]
                W[oy + i] = W[oX + i]  # y_new (the same bits; after an undone update, z before it)
            task, row, dest, base, t_base, h_eval = 3, n_stages + 1, oK + (n_stages + 1) * nx, oyo, t, h
            continue
        if task == 2:
            if row < n_stages:
                row += 1
                dest = oK + row * nx
                continue
            # X is now y_new (row 12 of A is B) and K[12] = F(t + h, y_new): the error estimate
            # the two error estimates sum_j K[j] E5[j] and sum_j K[j] E3[j] per state (into the scratch)
            osc = CI[CI_W_SCR]
            # <extended>
            n_estimates = 2
            if verner:
                n_estimates = 1
            for e in range(n_estimates):
            #| for e in range(2):
            # </extended>
                _tableau_sum(W, CI, CF, itab, E5_ROW + e, oK, nx, osc + e * nx)
            n5 = 0.0
            n3 = 0.0
            for i in range(nx):
                sc = atol + max(abs(W[oy + i]), abs(W[oX + i])) * rtol
                a5 = W[osc + i] / sc
                a3 = W[osc + nx + i] / sc
                n5 += a5 * a5
                n3 += a3 * a3
            # <extended>
            if verner:  # SciPy's RK norm: |h| rms(sum_j E_j K_j / scale)
                error_norm = abs(h) * _math.sqrt(n5 / nx)
            elif n5 == 0.0 and n3 == 0.0:
            #| if n5 == 0.0 and n3 == 0.0:
            # </extended>
                error_norm = 0.0
            else:
                error_norm = abs(h) * n5 / _math.sqrt((n5 + 0.01 * n3) * nx)
            if error_norm >= 1.0:  # rejected: a new attempt with a smaller step
                h_abs *= max(min_factor, safety * error_norm**exponent)
                rejected = True
                IW[IW_REJECTED] += 1
                row = 0
                continue
            if error_norm == 0.0:
                factor = max_factor
            else:
                factor = min(max_factor, safety * error_norm**exponent * W[W_ERR_PREV] ** beta)
            if rejected:
                factor = min(1.0, factor)
            h_abs *= factor
            W[W_ERR_PREV] = max(error_norm, 1e-4)
            # accepted
            W[W_T_OLD] = t
            W[W_H_STEP] = h
            W[W_T] = t_new
            W[W_H] = h_abs
            for i in range(nx):
                W[oyo + i] = W[oy + i]
                W[oy + i] = W[oX + i]
            if not pending_last:  # (pending: W[of] is set by task 4 or the F(t_k) after the update)
                for i in range(nx):
                    W[of + i] = W[oK + n_stages * nx + i]
            IW[IW_STEPS] += 1
            IW[IW_DENSE_READY] = 0
            for i in range(nx):
                if not _math.isfinite(W[oy + i]):
                    return ADV_NONFINITE_STEP
            task = 5  # the witnesses, then the step's samples
            continue
        # task == 3: a stage of the interpolant
        if row < 15:
            row += 1
            dest = oK + row * nx
            continue
        for i in range(nx):
            delta = W[oy + i] - W[oyo + i]
            W[oF + i] = delta
            W[oF + nx + i] = h * W[oK + i] - delta
            W[oF + 2 * nx + i] = 2.0 * delta - h * (W[oK + n_stages * nx + i] + W[oK + i])
        for rr in range(4):  # F[3 + rr] = h sum_j D[rr, j] K[j]
            od = oF + (3 + rr) * nx
            _tableau_sum(W, CI, CF, itab, DENSE_ROW + rr, oK, nx, od)
            for i in range(nx):
                W[od + i] = h * W[od + i]
        IW[IW_DENSE_READY] = 1
        task = -1
        if attention:
            return ADV_ATTENTION
        # the grid samples in this step from its dense output
        filled = IW[IW_FILLED]
        tol = 1e-12 * max(1.0, t_new)
        exclusive = updates and t_new >= t_end and t_end < t_final
        while filled < ngrid and (grid[filled] < t_new - tol if exclusive else grid[filled] <= t_new + tol):
            _dense_output(min(grid[filled], t_new), W, oF, oyo, nx, S, filled * nx)
            filled += 1
        IW[IW_FILLED] = filled


# ================================================================ the batched advance (a part)
#: batch(n, records, values, nheld, t_ends, codes, fsave, isave, yout, budget) -> 0
BATCH_SIGNATURE = _i64(_i64, _pi, _pf, _i64, _pf, _pi, _pf, _pi, _pf, _i64)
_call_kernel = _call_intrinsic(KERNEL_SIGNATURE)
_as_pf = _address_intrinsic(_pf)
_as_pi = _address_intrinsic(_pi)


def _batch_body(n, records, values, nheld, t_ends, codes, fsave, isave, yout, budget):
    """Advance n closed loops, loop i to t_ends[i], each from where its last segment finished (flexarm.compiled.resume), after
    writing its held inputs values[i nheld : (i + 1) nheld] into its y at records' BR_HELD; the loops' arrays are at
    the addresses of their BATCH_REC records.  Per loop: its start (t, h, y) into fsave and its IW into isave (so the
    caller can take a step that did not finish again through Python), the kernel's code into codes[i] (-1: not
    active), its end (t, y) into yout.  The kernel is called until it returns anything but ADV_BUDGET."""
    for i in range(n):
        rec = i * BATCH_REC
        if records[rec + BR_ACTIVE] == 0:
            codes[i] = -1
            continue
        W = _as_pf(records[rec + BR_W])
        IW = _as_pi(records[rec + BR_IW])
        CF = _as_pf(records[rec + BR_CF])
        CI = _as_pi(records[rec + BR_CI])
        nx, oy = CI[CI_NX], CI[CI_W_Y]
        fo, io, yo = records[rec + BR_FSAVE], records[rec + BR_ISAVE], records[rec + BR_YOUT]
        fsave[fo] = W[W_T]
        fsave[fo + 1] = W[W_H]
        for j in range(nx):
            fsave[fo + 2 + j] = W[oy + j]
        for j in range(IW_SIZE):
            isave[io + j] = IW[j]
        ho = oy + records[rec + BR_HELD]
        for j in range(nheld):
            W[ho + j] = values[i * nheld + j]
        t_end = t_ends[i]
        first = min(W[W_H], t_end - W[W_T])
        W[W_H] = first if first > 0.0 else 0.0
        W[W_ERR_PREV] = 1e-4
        CF[CF_T_END] = t_end
        IW[IW_PHASE] = PH_START
        code = ADV_BUDGET
        while code == ADV_BUDGET:
            code = _call_kernel(records[rec + BR_KERNEL], MODE_ADVANCE, W, IW, CF, CI, _as_pf(records[rec + BR_S]),
                                _as_pf(records[rec + BR_GRID]), records[rec + BR_NGRID], _as_pf(records[rec + BR_OUT]),
                                _math.inf, budget, records[rec + BR_RHS])
        codes[i] = code
        yout[yo] = W[W_T]
        for j in range(nx):
            yout[yo + 1 + j] = W[oy + j]
    return 0


#: CPU seconds of each function's compilation in this process (numba's front end, LLVM and machine code).
BUILD_CPU_S = {}
#: The C callbacks: name -> (function, signature).  "rhs", "energies" (a model's module) and "kernel" (the module
#: every model shares) are every run's; the others are PARTS, built when a run first needs one
#: (flexarm.compiled.build.Kernel.part).
FUNCTIONS = {"rhs": (_rhs_body, RHS_SIGNATURE), "energies": (_energies_body, ENERGIES_SIGNATURE),
             "kernel": (_kernel_body, KERNEL_SIGNATURE),
             "modal_damping": (_element_modal_damping, ELEMENT_SIGNATURE),
             "batch_advance": (_batch_body, BATCH_SIGNATURE)}
PARTS = tuple(name for name in FUNCTIONS if name not in ("rhs", "energies", "kernel"))


def _pipeline():
    """numba's nopython pipeline without the pass that inlines locally defined closures: this code defines none,
    and the pass costs ~0.4 s CPU of a build (the object code is byte for byte the same without it)."""
    from numba.core import compiler, untyped_passes

    class Pipeline(compiler.CompilerBase):
        def define_pipelines(self):
            pm = compiler.DefaultPassBuilder.define_nopython_pipeline(self.state)
            pm.passes = [(p, d) for p, d in pm.passes if p is not untyped_passes.InlineClosureLikes]
            pm._finalized = False
            pm.finalize()
            return [pm]

    return Pipeline


def compile_objects(optimisation, names=("rhs", "energies")):
    """Compile the C callbacks ``names`` (of FUNCTIONS): ({name: (object code, C symbol)}, the external symbols
    they declare); flexarm.compiled.build stores them in the artefact cache and loads them with llvmlite.
    ``optimisation(name)`` is the context (LLVM optimisation level) in which function ``name`` is compiled."""
    import time

    out, undefined = {}, set()
    pipeline = _pipeline()
    for name in names:
        body, signature = FUNCTIONS[name]
        c0 = time.process_time()
        with optimisation(name):
            compiled = _numba.cfunc(signature, pipeline_class=pipeline, **_OPTIONS)(body)
        BUILD_CPU_S[name] = time.process_time() - c0
        library = compiled._library
        out[name] = (bytes(library._get_compiled_object()), compiled.native_name)
        module = library._final_module
        undefined.update(f.name for f in module.functions if f.is_declaration and not f.name.startswith("llvm."))
        undefined.update(g.name for g in module.global_variables if g.is_declaration)
    return out, sorted(undefined)
