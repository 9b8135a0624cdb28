"""Layout of the compiled closed loop's flat arrays and its codes, shared by the kernel and its Python side.

The kernel (``_kernel_template.py``, numba) reads these names as compile-time constants; flexarm.compiled.loop
builds the arrays with them.  Pure Python: loading a cached kernel imports neither numba nor SciPy.

Arrays: CF (float configuration), CI (int configuration: sizes, then the offsets of every table in CI, CF and
W), W (float work: integrator state, stages, scratch), IW (int counters), S (samples, row-major), grid (sample
times), out (results of the Python-called modes).
"""

# Right-hand-side status codes (see flexarm.compiled.loop.simulate).
RHS_OK = 0
RHS_NONFINITE_STATE = 1
RHS_NO_BEAM = 2
RHS_SINGULAR = 3
RHS_NONFINITE_DERIVATIVE = 4
RHS_NONFINITE_INPUTS = 5  # the controller's inputs sat(u)
RHS_NONFINITE_MASS = 6  # the mass matrix M(q)
RHS_NONFINITE_FORCES = 7  # the generalized forces f (with the inputs)
# advance() return codes
ADV_CHUNK = 10  # reached t_stop (progress report), continue
ADV_FINISHED = 11  # reached t_end
ADV_ATTENTION = 12  # a witness of the event table changed sign in the accepted step: the caller handles it
ADV_NONFINITE_STEP = 13  # accepted step produced a non-finite state
ADV_TOO_SMALL_STEP = 14  # step size fell below the spacing of floating-point numbers
ADV_BUDGET = 15  # used its budget of evaluations: return to Python (Ctrl-C, time limits), then continue
ADV_COLLAPSE = 16  # STEP_COLLAPSE_STEPS consecutive accepted steps shorter than CF_MIN_STEP (step_collapse)
ADV_JUMP = 17  # a sampled controller's update in the kernel (CI_UPDATES) left a jump-sensitive witness (EVENT_REC
#                flags) at or below 0: the caller runs the events' after_jump at that instant, then continues

# Event witnesses the kernel evaluates after every accepted step (flexarm.events.linear_form, flexarm.validity).
EVENT_LINEAR = 0  # g = sum_i w_i x[i] - offset (LinearEvent: r_min, geometry, a plant's or controller's)
EVENT_CONDITION = 1  # g = log(max_condition) - log(kappa_1(M_FF)) (flexarm.validity.ConditionLimit)
EVENT_SCREW_STOP = 2  # ints (axis record, state index of its rate): turning: g = direction x rate; else 1
#                       (flexarm.drives.lock_events.ScrewStops)
EVENT_SCREW_BREAKAWAY = 3  # ints (axis record, input index): locked: g = breakaway - |sat(u)|; else 1
#                            (flexarm.drives.lock_events.ScrewBreaksAway)
EVENT_AFFINE = 4  # ints (number of x indices, x indices..., xdot indices...); floats (active, value when inactive,
#                  the weights of x, of xdot, the constant): active: g = sum w_i x[i] + sum v_j xdot[j] - constant,
#                  with xdot = F(t, x) (the step's last derivative); else the constant of the inactive side
#                  (the elastic stops' contact, force-peak and release, a friction screw's stop)
EVENT_IMPACT = 5  # ints (index of r, of its rate); floats (active, side n = +1/-1, stop position): active: the gap
#                   (r - r_max or r_min - r), kept at or below -1e-15 while r moves away from the stop; else -1
#                   (flexarm.elements.contact._Impact: a rigid stop not resting on this side)
EVENT_FREE_ACCELERATION = 6  # ints (axis record, index of the axis' acceleration in xdot); floats (active, n):
#                              active: n x the axis' acceleration with its stop's hold taken off (one more
#                              evaluation); else 1 (flexarm.elements.contact._Rest)
EVENT_FRICTION_BRANCH = 7  # ints (axis record); floats (active, direction x s, g_s of the branch): active: the nut
#                            force (clip(u) - m_s acceleration) / g_s times direction x s; else 1 (BranchReverses)
EVENT_FRICTION_BREAKAWAY = 8  # ints (axis record, side: 0 low, 1 high); floats (active): active: u - low or high
#                               - u of the friction cone of the holding force (M qdd - f)_k, 0 read as 5e-324;
#                               else 1 (flexarm.drives.friction_events.Breakaway)
EVENT_TIP_RATIO = 9  # ints (number nV of V terms, the coordinates of V's terms, of W's); floats (V's coefficients,
#                      W's, the limit): g = limit - hypot(V, W)/r with V, W the tip deflections (a plant whose tip
#                      is linear in q: the rows of its tip_deflection_matrix) and r = x[0]; -1 if not finite
#                      (flexarm.validity.SmallDeflection, Divergence)
EVENT_REC = 5  # kind, nonzero weights, CI offset of their state indices, CF offset of [weights..., constant],
#                flags (EVENT_JUMP_SENSITIVE)
EVENT_JUMP_SENSITIVE = 1  # flag: the event acts after a sampled controller's update where its witness is <= 0
#                           (ScrewBreaksAway.after_jump): an update in the kernel returns ADV_JUMP then
STEP_COLLAPSE_STEPS = 100  # flexarm.integration.STEP_COLLAPSE_STEPS (checked equal by flexarm.compiled.hybrid)

# Drive kinds, motion kinds (flexarm.motion), sensor kinds.
DRIVE_LEADSCREW, DRIVE_FREE, DRIVE_PRESCRIBED, DRIVE_FRICTION = 0, 1, 2, 3
#: DRIVE_FRICTION (flexarm.drives.leadscrew_friction): its floats at the axis record's parameter offset (the motion
#: parameters' slot): g_+ (1/forward efficiency), g_- (backward efficiency), screw inertia m_s, max force; its mode
#: in the lock-state slot: LOCK_LOCKED (stuck: driven, held) or SLIDE_FORWARD / SLIDE_BACKWARD (free, with the
#: force clip(u)/g_s and the added inertia m_s/g_s).
FRICTION_PARAMETERS = 4
MOTION_NONE, MOTION_RAMP, MOTION_SINE, MOTION_SPINUP, MOTION_POLYNOMIAL, MOTION_SMOOTHSTEP = 0, 1, 2, 3, 4, 5
SENSOR_COORDINATE = 0  # positions q[i] of listed coordinates (CoordinateSensor)
SENSOR_RATE = 1  # rates q̇[i] of listed coordinates (CoordinateSensor with rates=True)
SENSOR_STRAIN = 2  # root bending strains ε_V, ε_W (RootStrainGauges)
SENSOR_STRAIN_RATE = 3  # their rates ε̇_V, ε̇_W (RootStrainGauges with rates=True)
# Force-element kinds (flexarm.elements; packers: flexarm.compiled.packing.ELEMENT_PACKERS).
ELEMENT_END_STOP = 0  # elastic end stops on r (ElasticEndStops): ints (index of r), floats (r_min, r_max, k, c)
ELEMENT_MODAL_DAMPING = 1  # modal structural damping (ModalDamping): ints (index of r, groups, probed, [if probed:
#                            count and indices of the flexible coordinates], per group: size, its indices), floats
#                            (per group: the coefficients k_i of K_ii = k_i / r³ unless probed, ζ_i)
ELEMENT_REC = 4  # kind, CI offset of int parameters, CF offset of float parameters, address of its part (or 0)
#: Element kinds computed by a part of the kernel of their own, compiled on first use (the template's PARTS).
ELEMENT_PARTS = {ELEMENT_MODAL_DAMPING: "modal_damping"}
#: Parts that are not force elements: the batched advance of many closed loops (flexarm.compiled.batch).
OTHER_PARTS = ("batch_advance", "radau_advance")
#: The C callbacks of a model's own artefact (its equations); the kernel and OTHER_PARTS are one artefact shared by
#: every model, and ELEMENT_PARTS are the model's (they call its equations).
MODEL_FUNCTIONS = ("rhs", "energies")
# A record of the batched advance (one per closed loop, int64): its arrays' addresses, the kernel's and its
# right-hand side's addresses, the index of the first held input in y, the offsets of its saved start
# (t, h, y: FSAVE; IW: ISAVE) and of its result (t, y: YOUT), and whether it advances (ACTIVE).
BR_W, BR_IW, BR_CF, BR_CI, BR_S, BR_GRID, BR_NGRID, BR_OUT = 0, 1, 2, 3, 4, 5, 6, 7
BR_KERNEL, BR_RHS, BR_HELD, BR_FSAVE, BR_ISAVE, BR_YOUT, BR_ACTIVE = 8, 9, 10, 11, 12, 13, 14
BATCH_REC = 15

# ---------------------------------------------------------------- layout of CI (int configuration)
# Sizes.
CI_DOF = 0
CI_NX = 1  # states: 2 dof + controller states
CI_NZ = 2  # controller states
CI_NU = 3  # plant inputs
CI_NW = 4  # block inputs w
CI_NCH = 5  # bus channels
CI_NAXES = 6  # rigid axes with a drive
CI_NFREE = 7
CI_NDRIVEN = 8
CI_NTERMS = 9  # rows of generalized_forces
CI_GEOM = 10  # index of the telescoping coordinate r checked > 0 (-1: no such check)
CI_NREF = 11  # referenced axes (PPolys)
CI_NSENSORS = 12
CI_NENERGY = 13  # entries of energies
CI_NTIP = 14  # tip-deflection columns
# Offsets of int tables in CI.
CI_I_FREE = 15  # nfree coordinate indices
CI_I_DRIVEN = 16  # ndriven coordinate indices
CI_I_AXES = 17  # naxes records of AXIS_REC ints
CI_I_INPUTS = 18  # nu coordinate indices the inputs act on
CI_I_SENSORS = 19  # nsensors records of SENSOR_REC ints
CI_I_WIN = 20  # nw pairs (channel, setpoint channel or -1)
CI_I_REFUSE = 21  # [count, (d, a) ...]: the reference channels ref_<axis a>(_dot, _ddot: derivative d) used
CI_I_PPOLY = 22  # nref records (breakpoints, order, CF offset of breakpoints, CF offset of coefficients)
CI_I_EVENTS = 23  # [count, count records of EVENT_REC ints]: the event witnesses
CI_I_TABLEAU = 24  # per row of DOP853 (0..15) and the Euler row 16: (CI offset of [count, columns...], CF offset
#                    of their coefficients); zero coefficients are left out (exact: every K is finite)
CI_I_TIP = 25  # ntip lists [count, coordinate indices...]
# Offsets of float tables in CF.
CI_F_P = 26  # the constant vector p of the generated code
CI_F_FW = 27  # force weights (nterms)
CI_F_AXES = 28  # naxes records of AXIS_FREC floats
CI_F_SETPOINT = 29  # nw constant setpoints
CI_F_D = 30  # 5 slots (D, C, A, B, K_aw): CF offsets of the values of the nonzero entries of each matrix, in the
#              order of the CI_I_COLS lists
CI_F_C = 31
CI_F_A = 32
CI_F_B = 33
CI_F_K = 34
CI_F_UMAX = 35  # u_max (nu)
CI_W_SIGNS = 36  # W offset of the witnesses' signs (1.0: g > 0) at the current state, one per event
CI_F_TAB_C = 37  # nodes c of the TAB_ROWS rows
CI_I_ELEMENTS = 38  # [count, count records of ELEMENT_REC ints]: the force elements
CI_W_APPLIED = 39  # dof: the force elements' generalized forces (FlexibleArm.solve's ``applied``)
CI_W_ELEMENT = 40  # scratch of the force elements (modal damping: 4 n² + 2 n for the largest group)
CI_F_TIP = 41  # tip coefficients aligned with the CI_I_TIP lists
# Offsets of the work arrays in W.
CI_W_Y = 42
CI_W_F = 43
CI_W_YOLD = 44
CI_W_K = 45  # 16 x nx stages
CI_W_DENSE = 46  # 7 x nx dense-output coefficients
CI_W_X = 47  # the state of the evaluation (nx)
CI_W_FAILX = 48  # the state at which the right-hand side failed (nx)
CI_W_OUT = 49  # derivative of a Python-called evaluation (nx)
CI_W_M = 50  # dof x dof
CI_W_H = 51  # dof: f = inertial forces + the weighted force rows, then + the inputs
CI_W_LINV = 52  # nfree x nfree inverse of the Cholesky factor (condition witness)
CI_W_L = 53  # nfree x nfree Cholesky factor
CI_W_B = 54  # nfree
CI_W_QDD = 55  # dof
CI_W_U = 56  # nu block output u
CI_W_USAT = 57  # nu sat(u)
CI_W_BUS = 58  # nch
CI_W_WIN = 59  # nw block inputs
CI_W_SCR = 60  # 2 nx scratch (error estimates)
CI_I_COLS = 61  # 5 slots (D, C, A, B, K_aw): CI offsets of [count, (column, row) ...], the nonzero entries in
#                column order
CI_DYNAMIC = 66  # 1: the partition into free and driven coordinates follows the drives' modes (a friction screw, a
#                  stop that holds its axis): _rhs_body rewrites CI_I_FREE/CI_I_DRIVEN (capacity dof) and their
#                  counts from the axis records at each evaluation; 0: fixed (the report's drives)
CI_W_ADDED = 67  # dof: the drives' added inertias of this evaluation (a sliding friction screw's m_s/g_s)
CI_W_LU = 68  # nfree x nfree + nfree: the LU factors of the free block with a negative added inertia, and its pivots
CI_W_PROBE = 69  # nx: the derivative of the free-acceleration witnesses' extra evaluation
CI_UPDATES = 70  # 1: a sampled controller's updates run in the kernel at its sample instants (CF_SAMPLE_TIME)
CI_NB = 71  # the controller's block states (z = [x_c (nb), u_held (nu), u_pending (nu, with a delay)])
CI_DELAY = 72  # the sampled controller's delay in samples (0 or 1)
CI_I_COLS_UPDATE = 73  # 5 slots as CI_I_COLS: the discrete block's D, C, A, B, K_aw of the update at t_k
CI_F_UPDATE = 78  # 5 slots as CI_F_D: their values
CI_SAMPLED = 83  # 1: the controller is sampled: between instants u is the held inputs (no bus, no w)
CI_PAIR = 84  # the explicit pair of MODE_ADVANCE: PAIR_DOP853, or PAIR_VERNER76 (a sampled controller's runs)
CI_ENERGIES = 85  # address of the model's energies callback (MODE_DERIVED; the shared kernel has no equations)
CI_HELD_STOPS = 86  # bit a set: axis record a's drive can stop its moving axis where a held input jumps to 0
#                    (Drive.can_stop_held): an update in the kernel that holds its input at exactly 0 while the
#                    axis moves returns ADV_JUMP (Python stops the axis: HybridIntegration._stop_held)
CI_SIZE = 87

AXIS_REC = 7  # coordinate, input, drive kind, motion kind, motion parameter count, CF offset of the motion
#              parameters, inertia variable (coordinate index)
AXIS_FREC = 7  # lock threshold, inertia c0, c1, c2 (c0 + c1 v + c2 v^2 with v = q[inertia variable]), lock
#               state (LOCK_*, SLIDE_*), direction of the motion (+1/-1, while turning), held by a stop (1.0: a
#               rigid end stop holds the axis at rest, flexarm.elements.contact._HoldOnStop; else 0.0)
# Lock states of a leadscrew (flexarm.drives.leadscrew), written by flexarm.compiled.loop from the drive's mode:
LOCK_LISTING = -1.0  # lock_threshold 0: held iff |u| <= threshold (the listing's sgn|u|)
LOCK_TURNING = 0.0
LOCK_LOCKED = 1.0
LOCK_AT_REST_TEST = 2.0  # no mode yet (outside a run): held iff the rate is 0 and |u| < threshold
SLIDE_FORWARD = 3.0  # a friction screw sliding, power from the motor to the load (s = +1)
SLIDE_BACKWARD = 4.0  # sliding, the load driving the screw (s = -1)
SENSOR_REC = 5  # kind, channels, bus offset, CI offset of int parameters, CF offset of float parameters
PPOLY_REC = 4
TAB_ROWS = 23  # DOP853 rows 0..15 of A, the Euler row of the initial-step rule, E5, E3, the 4 rows of D
EULER_ROW = 16
E5_ROW, E3_ROW, DENSE_ROW = 17, 18, 19
# The pairs (CI_PAIR): DOP853 (the default); Verner's efficient 7(6) (flexarm.compiled._verner), 10 stages, in the
# same rows (0..9 its stages, 10 its weights b, 11..15 its interpolant's stages; E5_ROW its error b - b_hat, E3_ROW
# empty; DENSE_ROW its dense output in DOP853's form), the rows in a feature group of the template ("extended").
PAIR_DOP853, PAIR_VERNER76 = 0, 1

# ---------------------------------------------------------------- CF scalars, W scalars, IW counters
CF_T_END = 0  # end of the segment being integrated (t_end, or the next restart: a sample instant)
CF_RTOL = 1
CF_ATOL = 2
CF_MAX_STEP = 3
CF_L2 = 4  # (informative: the geometry events are in the event table)
CF_PIVOT_RATIO = 5  # flexarm.plant.SINGULAR_PIVOT_RATIO
CF_SAFETY = 6  # step-size control: safety, min factor, max factor, PI beta (flexarm.compiled.loop.STEP_CONTROL)
CF_MIN_FACTOR = 7
CF_MAX_FACTOR = 8
CF_BETA = 9
CF_MIN_STEP = 10  # step-collapse threshold, s (solver.min_step_ratio x t_end; 0: off)
CF_SAMPLE_TIME = 11  # T of a sampled controller whose updates run in the kernel (CI_UPDATES), s
CF_T_FINAL = 12  # end of the run, s (CF_T_END is the end of the segment: a sample instant or this)
CF_SCALARS = 13

W_T = 0  # time of the current state y
W_H = 1  # next step size (absolute)
W_T_OLD = 2  # start of the last accepted step
W_H_STEP = 3  # its step size
W_FAIL_T = 4  # time of a failed evaluation
W_ERR_PREV = 5  # error norm of the last accepted step (PI control)
W_SCALARS = 6

IW_STEPS = 0
IW_NFEV = 1
IW_FILLED = 2  # samples written
IW_SMALL = 3  # consecutive accepted steps shorter than CF_MIN_STEP (not cut short by the segment's end)
IW_RHS_CODE = 4
IW_DENSE_READY = 5
IW_REJECTED = 6
IW_PHASE = 7  # PH_START before the first call, then PH_STEP between calls
IW_FAIL_TASK = 8  # what the failed evaluation was: 0 first derivative, 1 initial-step rule, 2 a stage, 3 interpolant
IW_K_NEXT = 9  # index k of the next sample instant t_k = k T (in-kernel updates; flexarm.integration's k_next)
IW_UPDATES = 10  # controller updates made in the kernel
IW_SIZE = 11

PH_START, PH_STEP = 0, 1

# kernel() modes
MODE_ADVANCE = 0  # integrate until t >= t_arg (t_stop), an event, or n_arg evaluations (the budget)
MODE_RHS = 1  # derivative at (t_arg, out[0:nx]) into out[nx:2 nx], n_arg times (benchmarks: n_arg > 1)
MODE_DERIVED = 2  # result columns of samples S[0:n_arg] at times grid[0:n_arg] into out (U, E, T blocks)
MODE_DENSE = 3  # dense output of the last accepted step at t_arg into out[0:nx]
MODE_SAMPLE = 4  # write the grid samples up to t_arg from the dense output of the last accepted step

# The Radau IIA part (flexarm.compiled._radau_template, driven by flexarm.compiled._radau): its float work R
# (scalars, then y, f, y_old, Z (3 nx), Q (3 nx), J, LU real (nx^2), LU complex ((2 nx)^2), scratch) and int
# work RI (counters, flags, then the pivots: nx, 2 nx).
RD_T, RD_H, RD_H_OLD, RD_ERR_OLD, RD_T_OLD, RD_RTOL, RD_ATOL, RD_MAX_STEP = 0, 1, 2, 3, 4, 5, 6, 7
RD_NEWTON_TOL, RD_T_BOUND, RD_H_STEP, RD_FAIL_T = 8, 9, 10, 11
RD_ARRAYS = 16
RDI_HAS_SOL, RDI_CURRENT_JAC, RDI_LU_VALID, RDI_JAC_STALE, RDI_FAIL_STAGE = 0, 1, 2, 3, 4
RDI_NFEV, RDI_NJEV, RDI_NLU, RDI_STEPS, RDI_REJECTED, RDI_FILLED = 5, 6, 7, 8, 9, 10
RDI_PIVOTS = 16


def radau_sizes(nx: int) -> tuple[int, int]:
    """Sizes of the Radau part's work arrays (R floats, RI ints) for nx states."""
    return RD_ARRAYS + 3 * nx + 6 * nx + 6 * nx * nx + 18 * nx, RDI_PIVOTS + 3 * nx
