"""Direct collocation of a rest-to-rest move (Radau IIA), solved by IPOPT through CasADi.

The move of duration T is cut into N intervals h_i = σ_i T (uniform, σ_i = 1/N, or graded: shorter where the
arm's fastest flexible mode is faster, :func:`graded_mesh`).  In each, the state x = (q, q̇) is a polynomial of
degree d through its values at the interval's start and at the Radau IIA points τ_1 … τ_d = 1 (the last is the
next interval's start); the accelerations q̈ at those points are variables too, and the equations of motion are
imposed there in the implicit form R(q, q̇, q̈, u) = 0 of :class:`~flexarm.trajectory.model.PlanningModel`
(collocation: ẋ(τ_j) = h (q̇, q̈)_j).  Radau IIA is stiffly accurate: a bending mode too fast for the grid is
damped in the discretisation rather than amplified, and the simulator's verification of the plan measures what
such a mode does (:mod:`flexarm.optimize.verify`).

The efforts u are constant over each interval ("steps": a bang-bang control is then exact where its switches
fall on the grid), or linear between the grid points ("ramps", and with effort-rate limits or the jerk
objective: continuous, from the effort the arm rested with before the move to the holding effort after it, with
|Δu| ≤ rate · h).  Steps jump, and a jump rings every bending mode; a mode too fast for the grid rings on after
the move in the simulator while the discretisation damps it, so a plan for a flexible arm whose grid does not
resolve its fastest mode takes ramps.  Constraints:

- the initial state of the configuration; at T the controlled coordinates at their goal with zero rates;
- rest at T: every rate zero and the equations of motion met with q̈ = 0 (the flexible coordinates at their
  static equilibrium, the holding efforts u_hold that keep them there: zero for a leadscrew), or, with a
  residual bound B, the energy of the flexible coordinates' deviation from that equilibrium
  E = ½ δq̇ᵀ M δq̇ + ½ δqᵀ K δq ≤ B² / (2 λ_max(C K⁻¹ Cᵀ)), which bounds the tip's free vibration |C δq| ≤ B
  after the move (the linearized arm at the goal with its joints held);
- |u_k| ≤ u_max,k; optionally |u̇_k| ≤ rate_k and |q̇_k| ≤ v_max,k; r within its stroke and θ, φ within their
  bounds at every grid and collocation point.

Objectives: ``time`` minimises T (+ a small multiple of ∫ Σ (u/u_max)² dt, which picks the least effort where
the time-optimal control is not unique: the axes that are not the slowest), ``effort`` ∫ Σ (u/u_max)² dt and
``jerk`` ∫ Σ (u̇/u_max)² dt over a given T.  Variables and constraints are scaled to order one from the warm
start (:mod:`.warm_start`).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Setup", "Solution", "solve", "radau", "ACCEPTABLE_OBJECTIVE_CHANGE", "ACCEPTABLE_ITERATIONS"]

#: IPOPT's acceptable stop (``ipopt.acceptable_obj_change_tol``, ``ipopt.acceptable_iter``): the objective's relative
#: change per iteration under this for this many iterations in a row, with the (scaled) equations of motion met to
#: 1e-6.  It fixes the duration of a time-optimal plan to ~1e-4 relative, and only that: where on the near-optimal
#: set IPOPT stops follows the last bits of its inputs (NumPy's and SciPy's versions, the CPU), so the efforts' shape
#: along the flat directions, and the residual vibration under the bound with it, differ between machines.
ACCEPTABLE_OBJECTIVE_CHANGE = 1e-4
ACCEPTABLE_ITERATIONS = 10


def radau(d: int):
    """(τ with τ_0 = 0 prepended, C, B) of Radau IIA collocation of degree ``d``: C[j, r] = ℓ_j'(τ_r) (the
    derivative of the Lagrange polynomial through τ_j at τ_r), B[j] = ∫_0^1 ℓ_j dτ."""
    import casadi as ca

    tau = np.append(0.0, ca.collocation_points(int(d), "radau"))
    n = tau.size
    C = np.zeros((n, n))
    B = np.zeros(n)
    for j in range(n):
        p = np.poly1d([1.0])
        for r in range(n):
            if r != j:
                p *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        dp = np.polyder(p)
        C[j] = dp(tau)
        B[j] = np.polyint(p)(1.0)
    return tau, C, B


@dataclass
class Setup:
    """Everything the transcription needs, in SI units (built by :func:`flexarm.trajectory.plan.plan_motion`).

    ``u_max``, ``rate`` per actuated input; ``q_low``/``q_high`` per coordinate (±inf: none); ``v_max`` per
    coordinate (inf: none); ``goal`` per controlled coordinate; ``energy_bound`` (J) with the equilibrium ``q_rest``
    and the flexible block ``M_ff``, ``K_ff`` for a residual bound, or None for exact rest; ``guess`` the warm
    start (:class:`~flexarm.trajectory.warm_start.WarmStart`); ``scales`` the variable scales.
    """

    objective: str
    intervals: int
    degree: int
    q0: np.ndarray
    qd0: np.ndarray
    goal: np.ndarray
    u_max: np.ndarray
    rate: np.ndarray
    v_max: np.ndarray
    q_low: np.ndarray
    q_high: np.ndarray
    T_bounds: tuple
    regularization: float
    max_iterations: int
    guess: object
    scales: dict
    energy_bound: float | None = None
    q_rest: np.ndarray | None = None
    M_ff: np.ndarray | None = None
    K_ff: np.ndarray | None = None
    u_pre: np.ndarray | None = None
    verbose: bool = False
    options: dict = field(default_factory=dict)
    smoothing: float = 0.0
    ramps: bool = False
    mesh: np.ndarray | None = None  # the intervals' shares of T (sum 1); None: uniform

    @property
    def continuous_efforts(self) -> bool:
        """Efforts linear between grid points ('ramps', rate limits, the jerk objective) rather than constant
        per interval."""
        return self.ramps or self.objective == "jerk" or bool(np.any(np.isfinite(self.rate)))


@dataclass
class Solution:
    """The solved transcription (SI units).

    Attributes
    ----------
    T : float
        Duration of the move, s.
    t_nodes : ndarray (N + 1,)
        Grid times, s.
    t_points : ndarray
        Every grid and collocation time, ascending (the start, then each interval's τ_1 … τ_d), s.
    q, qd, qdd : ndarray (len(t_points), dof)
        Coordinates, rates and accelerations there (qdd at the start: the first interval's first point's).
    u : ndarray (N, na) or (N + 1, na)
        Efforts per interval (constant) or at the grid times (linear), N or N·m.
    u_hold : ndarray (na,)
        Efforts after the move, N or N·m.
    success : bool
    status : str
        IPOPT's return status.
    iterations : int
    cpu_time_s, wall_time_s : float
        Of the solve (building the problem included).
    objective : float
    violations : dict
        Largest scaled violation per constraint group at the returned point.
    active : dict
        Fraction of the intervals where each effort is at its limit (within 0.1 %).
    """

    T: float
    t_nodes: np.ndarray
    t_points: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    u: np.ndarray
    u_hold: np.ndarray
    continuous_efforts: bool
    success: bool
    status: str
    iterations: int
    cpu_time_s: float
    wall_time_s: float
    objective: float
    violations: dict = field(default_factory=dict)
    active: dict = field(default_factory=dict)
    energy: float | None = None
    stages: list = field(default_factory=list)


def solve(model, setup: Setup) -> Solution:
    """Transcribe and solve the move (see the module docstring)."""
    import casadi as ca

    cpu0, wall0 = _time.process_time(), _time.perf_counter()
    N, d = setup.intervals, setup.degree
    tau, C, B = radau(d)
    dof = model.dof
    nx = 2 * dof
    act = list(model.actuated)
    na, nu = len(act), len(model.inputs)
    ctrl, flex = list(model.controlled), list(model.flexible)
    continuous = setup.continuous_efforts
    nU = N + 1 if continuous else N
    sc = setup.scales
    s_x = np.concatenate([sc["q"], sc["qd"]])
    s_a = sc["qdd"]
    s_u = setup.u_max.copy()
    s_T = sc["T"]
    s_R = sc["residual"]
    S_u = np.zeros((nu, na))
    S_u[act, np.arange(na)] = 1.0

    # ---------------------------------------------------------------- the decision vector
    # one copy of T per interval, chained equal: each interval's equations then see only their own copy, which
    # keeps the KKT matrix banded (a single T couples every collocation equation; the sparse factorisation
    # then fills in)
    sizes = {"T": N, "Xn": nx * (N + 1), "Xi": nx * N * (d - 1), "A": dof * N * d, "U": na * nU, "Uh": na}
    offsets, total = {}, 0
    for name, size in sizes.items():
        offsets[name] = (total, total + size)
        total += size
    V = ca.MX.sym("V", total)

    def block(name, rows):
        lo, hi = offsets[name]
        return ca.reshape(V[lo:hi], rows, (hi - lo) // rows) if hi > lo else ca.MX(rows, 0)

    T_copies = V[offsets["T"][0] : offsets["T"][1]].T * s_T  # (1, N)
    T = T_copies[0]
    Xn = block("Xn", nx)  # scaled
    Xi = block("Xi", nx)
    A = block("A", dof)
    U = block("U", na)  # scaled by u_max
    Uh = V[offsets["Uh"][0] : offsets["Uh"][1]]
    sigma = np.full(N, 1.0 / N) if setup.mesh is None else np.asarray(setup.mesh, dtype=float)
    cum = np.concatenate([[0.0], np.cumsum(sigma)])
    cum[-1] = 1.0
    h = T_copies * ca.DM(sigma).T  # (1, N): the intervals' lengths

    # ---------------------------------------------------------------- one interval (SX), mapped over N
    P = ca.SX.sym("P", nx, d + 1)
    Aj = ca.SX.sym("A", dof, d)
    Uj = ca.SX.sym("U", na, d)
    hs = ca.SX.sym("h")
    coll, dyn = [], []
    effort = 0
    for r in range(1, d + 1):
        x = P[:, r] * s_x
        a = Aj[:, r - 1] * s_a
        u = ca.mtimes(S_u, Uj[:, r - 1] * s_u)
        slope = ca.mtimes(P, ca.DM(C[:, r]))
        coll.append(slope - hs * ca.vertcat(x[dof:], a) / s_x)
        dyn.append(model.residual(x[:dof], x[dof:], a, u) / s_R)
        effort = effort + B[r] * hs * ca.sumsqr(Uj[:, r - 1]) / max(na, 1)
    interval = ca.Function("interval", [P, Aj, Uj, hs], [ca.horzcat(*coll), ca.horzcat(*dyn), effort])
    mapped = interval.map(N)

    # the points of every interval: its start node, the d − 1 inner points, the next node
    columns = []
    for i in range(N):
        columns.append(Xn[:, i])
        for j in range(d - 1):
            columns.append(Xi[:, i * (d - 1) + j])
        columns.append(Xn[:, i + 1])
    P_all = ca.horzcat(*columns)
    if continuous:  # u(τ) = (1 − τ) U_i + τ U_{i+1}
        E = np.zeros((N + 1, N * d))
        for i in range(N):
            for r in range(1, d + 1):
                E[i, i * d + r - 1] = 1.0 - tau[r]
                E[i + 1, i * d + r - 1] = tau[r]
    else:
        E = np.kron(np.eye(N), np.ones((1, d)))
    U_points = ca.mtimes(U, ca.DM(E))
    coll_res, dyn_res, effort_i = mapped(P_all, A, U_points, h)

    groups = []  # (name, expression, lower, upper, what)

    def add(name, expr, lo, hi, what):
        expr = ca.vec(expr)
        n = expr.shape[0]
        groups.append((name, expr, np.broadcast_to(lo, (n,)).astype(float), np.broadcast_to(hi, (n,)).astype(float),
                       what))

    if N > 1:
        add("duration", (T_copies[1:] - T_copies[:-1]) / s_T, 0.0, 0.0, "one duration for every interval")
    add("collocation", coll_res, 0.0, 0.0, "the collocation equations (the discretised motion)")
    add("dynamics", dyn_res, 0.0, 0.0, "the equations of motion")
    # rest at the end: R(q_T, 0, 0, u_hold) = 0
    xT = Xn[:, N] * s_x
    u_hold = ca.mtimes(S_u, Uh * s_u)
    zeros = ca.MX.zeros(dof)
    rest = model.residual(xT[:dof], zeros, zeros, u_hold) / s_R
    if setup.energy_bound is None:
        add("rest", rest, 0.0, 0.0, "rest at the goal (the flexible coordinates at their static equilibrium)")
    else:
        # every controlled row at rest with the holding efforts: a driven axis' holding force, and a free joint's
        # torque that balances it at the goal (without it the torque after the move would be free, and the
        # joint would accelerate away once the move ends)
        add("rest", rest[ctrl], 0.0, 0.0, "the holding efforts at the goal")
        free_rows = [ctrl[k] for k in range(len(ctrl)) if not model.driven[k]]
        if free_rows:  # a free joint (φ) must not drift after the move: its momentum (M q̇)_k is zero at T
            u_zero = ca.MX.zeros(nu)
            momentum = model.residual(xT[:dof], zeros, xT[dof:], u_zero) - model.residual(xT[:dof], zeros, zeros,
                                                                                         u_zero)
            add("momentum", momentum[free_rows] / (s_R[free_rows] / s_a[free_rows] * s_x[[dof + i for i in free_rows]]),
                0.0, 0.0, "zero momentum of the free joints at the goal (no drift after the move)")
        dq = xT[flex] - ca.DM(setup.q_rest[flex])
        dv = xT[[dof + i for i in flex]]
        energy = 0.5 * ca.bilin(ca.DM(setup.M_ff), dv, dv) + 0.5 * ca.bilin(ca.DM(setup.K_ff), dq, dq)
        add("residual", energy / setup.energy_bound, -np.inf, 1.0,
            "the residual tip vibration bound (the vibration energy left at the end of the move)")
    if continuous:
        dU = (U[:, 1:] - U[:, :-1])  # in units of u_max
        finite = np.flatnonzero(np.isfinite(setup.rate))
        if finite.size:
            lim = ca.mtimes(ca.DM(setup.rate[finite] / setup.u_max[finite]), h)
            add("effort_rate", ca.vertcat(ca.vec(dU[finite, :] - lim), ca.vec(-dU[finite, :] - lim)), -np.inf, 0.0,
                "the effort rate limits")
        add("hold", U[:, N] - Uh, 0.0, 0.0, "the efforts after the move")

    g = ca.vertcat(*[grp[1] for grp in groups])
    lbg = np.concatenate([grp[2] for grp in groups])
    ubg = np.concatenate([grp[3] for grp in groups])

    # ---------------------------------------------------------------- objective
    effort_total = ca.sum2(effort_i)  # ∫ mean_k (u_k/u_max,k)² dt
    # effort changes from interval to interval (in units of u_max): smooth efforts do not ring the bending modes
    # the grid does not resolve, which the discretisation would not see (it damps them)
    changes = ca.sumsqr(U[:, 1:] - U[:, :-1]) / max(na, 1)
    if setup.objective == "time":
        J = T / s_T + setup.regularization * effort_total / s_T + setup.smoothing * changes
    elif setup.objective == "effort":
        J = effort_total / T + setup.smoothing * changes
    else:  # jerk: ∫ Σ (u̇/u_max)² dt, u linear between the grid points
        J = ca.sum2(ca.sum1((U[:, 1:] - U[:, :-1]) ** 2) / h) * T / max(na, 1)

    # ---------------------------------------------------------------- bounds and the warm start
    lbx = np.full(total, -np.inf)
    ubx = np.full(total, np.inf)
    x0 = np.zeros(total)

    def put(name, values, target):
        lo, hi = offsets[name]
        target[lo:hi] = np.asarray(values, dtype=float).reshape(-1, order="F")[: hi - lo]

    T_lo, T_hi = setup.T_bounds
    put("T", np.full(N, T_lo / s_T), lbx)
    put("T", np.full(N, T_hi / s_T), ubx)
    x_low = np.concatenate([setup.q_low, -setup.v_max]) / s_x
    x_high = np.concatenate([setup.q_high, setup.v_max]) / s_x
    node_lo = np.tile(x_low[:, None], (1, N + 1))
    node_hi = np.tile(x_high[:, None], (1, N + 1))
    start = np.concatenate([setup.q0, setup.qd0]) / s_x
    node_lo[:, 0] = node_hi[:, 0] = start
    for k, c in enumerate(ctrl):
        node_lo[c, N] = node_hi[c, N] = setup.goal[k] / s_x[c]
        node_lo[dof + c, N] = node_hi[dof + c, N] = 0.0
    if setup.energy_bound is None:
        for i in flex:
            node_lo[dof + i, N] = node_hi[dof + i, N] = 0.0
    put("Xn", node_lo, lbx)
    put("Xn", node_hi, ubx)
    if d > 1:
        put("Xi", np.tile(x_low[:, None], (1, N * (d - 1))), lbx)
        put("Xi", np.tile(x_high[:, None], (1, N * (d - 1))), ubx)
    put("U", -np.ones((na, nU)), lbx)
    put("U", np.ones((na, nU)), ubx)
    put("Uh", -np.ones(na), lbx)
    put("Uh", np.ones(na), ubx)
    if continuous and setup.u_pre is not None:  # the efforts start where the arm rested
        lo, _ = offsets["U"]
        lbx[lo : lo + na] = ubx[lo : lo + na] = setup.u_pre / setup.u_max

    guess = setup.guess
    T0 = float(np.clip(guess.T, T_lo, T_hi))
    t_nodes = T0 * cum
    t_inner = np.array([T0 * (cum[i] + tau[j] * sigma[i]) for i in range(N) for j in range(1, d)])
    t_points = np.array([T0 * (cum[i] + tau[r] * sigma[i]) for i in range(N) for r in range(1, d + 1)])
    put("T", np.full(N, T0 / s_T), x0)
    put("Xn", guess.state(t_nodes).T / s_x[:, None], x0)
    if d > 1:
        put("Xi", guess.state(t_inner).T / s_x[:, None], x0)
    put("A", guess.acceleration(t_points).T / s_a[:, None], x0)
    t_u = t_nodes if continuous else 0.5 * (t_nodes[:-1] + t_nodes[1:])
    put("U", np.clip(guess.efforts(t_u).T / setup.u_max[:, None], -1, 1), x0)
    x0 = np.clip(x0, lbx, ubx)

    # ---------------------------------------------------------------- IPOPT
    opts = {"ipopt.max_iter": int(setup.max_iterations), "ipopt.tol": 1e-8,
            # stop once the objective has settled to 1e-4 for 10 iterations with the (scaled) equations of motion
            # met to 1e-6: with one axis at its limit the others have a long, flat valley of equivalent efforts
            # that IPOPT otherwise crawls along for hundreds of iterations (its Hessian regularised at nearly every
            # one), improving T by ~1e-4 or less. Measured on docs/planning.md's plan (fast case, n = 1, 24
            # intervals): acceptable after 133 iterations, 5.4 s CPU; optimal after 678, 21.6 s; T 2.4e-5 (relative)
            # above the optimum's, the replayed residuals anywhere in 0.6-0.9 of the bound as the stop moves
            # (docs/planning.md says what a plan's numbers are determined to)
            "ipopt.acceptable_tol": 1e-5, "ipopt.acceptable_iter": ACCEPTABLE_ITERATIONS,
            "ipopt.acceptable_obj_change_tol": ACCEPTABLE_OBJECTIVE_CHANGE,
            "ipopt.acceptable_constr_viol_tol": 1e-6,
            "ipopt.print_level": 5 if setup.verbose else 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.mu_strategy": "adaptive",
            # the mapped interval functions expanded into one SX graph: ~6x faster evaluations of the
            # Jacobian and the Hessian of the Lagrangian than the MX graph (fast case, 40 intervals: 37 -> 6 s)
            "expand": True}
    opts.update(setup.options)
    solver = ca.nlpsol("plan", "ipopt", {"x": V, "f": J, "g": g}, opts)
    built = _time.process_time()
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    stats = solver.stats()
    if setup.verbose:
        print(f"build {built - cpu0:.2f} s CPU, solve {_time.process_time() - built:.2f} s CPU; "
              f"{ {k: v for k, v in stats.items() if k.startswith('t_proc')} }")
    v = np.asarray(sol["x"]).ravel()
    g_value = np.asarray(sol["g"]).ravel()

    # ---------------------------------------------------------------- back to SI
    def get(name, rows):
        lo, hi = offsets[name]
        return v[lo:hi].reshape(rows, -1, order="F")

    T_val = float(v[offsets["T"][0]] * s_T)
    xn = get("Xn", nx) * s_x[:, None]
    xi = get("Xi", nx) * s_x[:, None] if d > 1 else np.zeros((nx, 0))
    acc = get("A", dof) * s_a[:, None]
    u_val = (get("U", na) * setup.u_max[:, None]).T
    u_hold_val = v[offsets["Uh"][0] : offsets["Uh"][1]] * setup.u_max
    times, states, accels = [0.0], [xn[:, 0]], [acc[:, 0]]
    for i in range(N):
        for r in range(1, d + 1):
            times.append(T_val * (cum[i] + tau[r] * sigma[i]))
            states.append(xi[:, i * (d - 1) + r - 1] if r < d else xn[:, i + 1])
            accels.append(acc[:, i * d + r - 1])
    X = np.array(states)
    violations, k = {}, 0
    for name, expr, lo, hi, what in groups:
        n = lo.size
        gv = g_value[k : k + n]
        k += n
        excess = np.maximum(lo - gv, 0.0) + np.maximum(gv - hi, 0.0)
        violations[name] = {"largest": float(np.max(excess)) if n else 0.0, "what": what}
    active = {model.inputs[a]: float(np.mean(np.abs(u_val[:, j]) >= (1 - 1e-3) * setup.u_max[j]))
              for j, a in enumerate(act)}
    energy = None
    if setup.M_ff is not None:
        dq = xn[flex, N] - setup.q_rest[flex]
        dv = xn[[dof + i for i in flex], N]
        energy = float(0.5 * dv @ setup.M_ff @ dv + 0.5 * dq @ setup.K_ff @ dq)
    return Solution(
        T=T_val, t_nodes=T_val * cum, t_points=np.array(times), q=X[:, :dof], qd=X[:, dof:],
        qdd=np.array(accels), u=u_val, u_hold=u_hold_val, continuous_efforts=continuous,
        success=bool(stats.get("success", False)), status=str(stats.get("return_status", "unknown")),
        iterations=int(stats.get("iter_count", -1)), cpu_time_s=_time.process_time() - cpu0,
        wall_time_s=_time.perf_counter() - wall0, objective=float(sol["f"]), violations=violations, active=active,
        energy=energy)
