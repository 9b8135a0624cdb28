"""A controller made of one linear state-space block between a signal bus and the actuators.

This is the form every controller of a flexible arm that flexarm ships takes — the report's servo, a shaped
reference, strain-rate feedback, LQR, LQG — and the form the compiled path runs (no kernel per controller)::

    signal bus s(t):  reference channels  ref_<axis>, ref_<axis>_dot, ref_<axis>_ddot   (references.ReferenceSignal)
                      feed-forward        ff_<input>, efforts against time, if given     (references.efforts)
                      measured channels   the sensors' channels, e.g. r, theta, phi, r_dot, … (sensors.Sensor)
    block inputs      w_j = s[a_j] − σ_j,  σ_j a channel s[b_j] or a constant c_j     (errors about setpoints)
    continuous        ż = A z + B w + K_aw (sat(u) − u),    u = C z + D w
    actuators         sat(u) = clip(u, −u_max, u_max) per input (u_max = inf: no limit)

Sampled (``sample_time`` = T): (A, B, C, D, K_aw) are the discrete block's matrices; at each t_k = k T the
sensors are read (quantized, with seeded noise), the block steps x_c ← A x_c + B w + K_aw (sat(u) − u) and
the new sat(u) is held until t_{k+1} (``delay = 1``: until t_{k+2}, a one-sample computation delay).  The
controller state z is then [x_c, u_held] (and [u_pending] with a delay): constant between samples.

Order of evaluation (the compiled path uses the same, so the report's servo is reproduced to the last bit):
u_k = Σ_j D[k, j] w_j, then + Σ_m C[k, m] z_m; ż_m = Σ_m' A[m, m'] z_m', then + Σ_j B[m, j] w_j, then
+ Σ_k K_aw[m, k] (sat(u)_k − u_k).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import ParameterError
from ..references import ReferenceSignal
from ..sensors import Sensor, sensor_jacobian
from .base import Controller, ControllerJacobians

__all__ = ["LinearController", "REFERENCE_CHANNEL_SUFFIXES", "linear_controller_bus", "lti_block"]

#: Reference channels on the bus, per axis: position, velocity, acceleration (``ref_r``, ``ref_r_dot``, …).
REFERENCE_CHANNEL_SUFFIXES = ("", "_dot", "_ddot")


def _is_lti(obj) -> bool:
    """Whether ``obj`` is a python-control system, without importing python-control (~1 s) for arrays."""
    if not type(obj).__module__.split(".")[0] == "control":
        return False
    import control

    return isinstance(obj, control.LTI)


def lti_block(A, B=None, C=None, D=None):
    """``(A, B, C, D, dt)`` of a python-control LTI system given as ``A`` (None when ``A`` is not one).

    Any system python-control can realize in state space is accepted (``StateSpace``, ``TransferFunction``,
    ``FrequencyResponseData`` is not); ``dt`` is None for a continuous system and the sample time T in s for a
    discrete one.

    Raises
    ------
    flexarm.errors.ParameterError
        If B, C or D are given beside a system, or the system is discrete with an unspecified sample time
        (python-control's ``dt=True``), or python-control cannot realize it (an improper transfer function).
    """
    if any(_is_lti(M) for M in (B, C, D)):
        raise ParameterError("a python-control system is the whole controller block: pass it as A alone (B, C and D "
                             "come from it)")
    if not _is_lti(A):
        return None
    if not (B is None and C is None and D is None):
        raise ParameterError("controller: give a python-control system or the matrices A, B, C, D, not both")
    import control

    try:
        ss = control.ss(A)
    except (ValueError, TypeError, NotImplementedError) as exc:
        raise ParameterError(f"controller system {type(A).__name__}: python-control cannot realize it in state "
                             f"space: {exc}") from None
    dt = ss.dt
    if dt is True:
        raise ParameterError("controller system is discrete with an unspecified sample time (dt=True): give it "
                             "one, e.g. control.ss(A, B, C, D, dt=0.01) or control.sample_system(sys, 0.01)")
    dt = None if dt is None or dt == 0 else float(dt)
    return (np.array(ss.A, dtype=float), np.array(ss.B, dtype=float), np.array(ss.C, dtype=float),
            np.array(ss.D, dtype=float), dt)


class LinearController(Controller):
    """u = sat(C z + D w), ż = A z + B w + K_aw (sat(u) − u), w from a bus of reference and sensor channels.

    Parameters
    ----------
    reference : flexarm.references.ReferenceSignal
        The reference of the rigid axes (r m, θ rad, φ rad); its positions, velocities and accelerations are
        the bus channels ``ref_<axis>``, ``ref_<axis>_dot``, ``ref_<axis>_ddot``.
    sensors : sequence of flexarm.sensors.Sensor
        What the controller measures; their channels follow the reference channels on the bus.
    inputs : sequence of (str, str or float)
        The block inputs w_j = channel − setpoint: a channel name, and a channel name or a constant (in the
        channel's unit) to subtract (0.0: the channel itself).
    A, B, C, D : array_like
        The block: A (nz, nz), B (nz, nw), C (nu, nz), D (nu, nw); continuous-time unless ``sample_time``.
        Or, as ``A`` alone, a python-control LTI system (``control.StateSpace``, ``TransferFunction``, …, with
        nw inputs in the order of ``inputs`` and nu outputs in the order of ``input_names``): its state-space
        realization is the block (:func:`lti_block`), and a discrete system (``dt = T``) is sampled at T.
    u_max : sequence of float, optional
        Actuator limit of each input (N, N·m, N·m), > 0; inf (default) for none.
    K_aw : array_like, optional
        Anti-windup gain (nz, nu) on sat(u) − u (back-calculation); zeros by default.
    sample_time : float, optional
        T > 0 s for a sampled controller (the matrices are then discrete); None (default) continuous.
    delay : {0, 1}
        Sampled only: samples between reading the sensors and applying the inputs.
    state_names, state_units : sequence of str
        Names (result columns) and units of the block's states x_c.
    axes : sequence of str
        Names of the referenced axes (default r, theta, phi).
    input_names : sequence of str
        Names of the plant inputs u (default F_c, T_c_theta, T_c_phi).
    seed : int
        Seed of the measurement noise (sampled controllers; noise at sample k is a fixed function of the seed).
    feedforward : flexarm.references.ReferenceSignal, optional
        Efforts against time, one "axis" per input (N or N·m): the bus channels ``ff_<input>`` after the
        reference channels (:func:`flexarm.design.feedforward.with_feedforward` wires them into u).
    name : str
        What the controller is, for run.json and reports (e.g. ``"servo"``, ``"lqr"``).
    loop_frequency : float, optional
        The fastest closed-loop pole of the design, rad/s (:attr:`Controller.loop_frequency`; the servo's
        :meth:`~flexarm.controllers.IntegralStateFeedback.to_linear` gives its own); None: not stated.
    sampled_design : bool
        The matrices were designed in discrete time at ``sample_time`` (dlqr/dlqe), not discretised from a
        continuous design (:attr:`Controller.sampled_design`).
    """

    def __init__(self, reference: ReferenceSignal, sensors: Sequence[Sensor], inputs, A, B=None, C=None, D=None, *,
                 u_max=None, K_aw=None, sample_time: float | None = None, delay: int = 0,
                 state_names: Sequence[str] = (), state_units: Sequence[str] = (),
                 axes: Sequence[str] = ("r", "theta", "phi"),
                 input_names: Sequence[str] = ("F_c", "T_c_theta", "T_c_phi"), seed: int = 0,
                 name: str = "linear", description: dict | None = None, z0=None, feedforward=None,
                 loop_frequency: float | None = None, sampled_design: bool = False):
        self.reference = reference
        self.loop_frequency = None if loop_frequency is None else float(loop_frequency)
        self.sampled_design = bool(sampled_design)
        self.feedforward = feedforward
        self.sensors = list(sensors)
        self.axes = tuple(axes)
        self.input_names = tuple(input_names)
        self.name = name
        self._description = dict(description or {})
        self.channels = [f"ref_{a}{s}" for s in REFERENCE_CHANNEL_SUFFIXES for a in self.axes]
        self.channel_units = [""] * len(self.channels)
        if feedforward is not None:
            if feedforward.n_axes != len(self.input_names):
                raise ParameterError(f"feed-forward efforts have {feedforward.n_axes} channels for "
                                     f"{len(self.input_names)} inputs ({', '.join(self.input_names)})")
            self.channels += [f"ff_{u}" for u in self.input_names]
            self.channel_units += [_input_unit(u) for u in self.input_names]
        #: Bus channels before the sensors' (reference, then feed-forward).
        self.n_signal_channels = len(self.channels)
        for sensor in self.sensors:
            self.channels += list(sensor.channels)
            self.channel_units += list(sensor.units)
        if len(set(self.channels)) != len(self.channels):
            raise ParameterError(f"controller channels must be unique, got {self.channels}")
        index = {c: k for k, c in enumerate(self.channels)}
        self.input_channel = np.empty(len(inputs), dtype=int)
        self.setpoint_channel = np.full(len(inputs), -1, dtype=int)
        self.setpoint_value = np.zeros(len(inputs))
        for j, (channel, setpoint) in enumerate(inputs):
            if channel not in index:
                raise ParameterError(f"controller input {channel!r}: no such channel (have {', '.join(self.channels)})")
            self.input_channel[j] = index[channel]
            if isinstance(setpoint, str):
                if setpoint not in index:
                    raise ParameterError(f"controller setpoint {setpoint!r}: no such channel")
                self.setpoint_channel[j] = index[setpoint]
            else:
                self.setpoint_value[j] = float(setpoint)
        self.inputs = [tuple(i) for i in inputs]
        nw, nu = len(inputs), len(self.input_names)
        system = lti_block(A, B, C, D)
        if system is not None:
            A, B, C, D, dt = system
            if D.shape != (nu, nw):
                raise ParameterError(
                    f"the controller system has {D.shape[1]} input(s) and {D.shape[0]} output(s); this controller "
                    f"needs {nw} input(s), one per entry of `inputs` ({', '.join(c for c, _ in self.inputs)}), and "
                    f"{nu} output(s), the plant's inputs ({', '.join(self.input_names)})")
            if dt is not None:
                if sample_time is not None and not np.isclose(sample_time, dt, rtol=1e-12, atol=0.0):
                    raise ParameterError(f"controller.sample_time = {sample_time!r} s contradicts the discrete "
                                         f"system's dt = {dt!r} s; give one of them")
                sample_time = dt
        for label, M in (("A", A), ("B", B), ("C", C), ("D", D)):
            if M is None:
                raise ParameterError(f"controller matrix {label} is missing: give A, B, C and D, or a python-control "
                                     "system as A alone")
        try:
            self.A, self.B = np.atleast_2d(np.asarray(A, float)), np.atleast_2d(np.asarray(B, float))
            self.C, self.D = np.atleast_2d(np.asarray(C, float)), np.atleast_2d(np.asarray(D, float))
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"controller matrices A, B, C, D must be arrays of numbers (or A a python-control "
                                 f"system): {exc}") from None
        nz = self.A.shape[0]
        if nz == 0:
            self.A, self.B, self.C = np.zeros((0, 0)), np.zeros((0, nw)), np.zeros((nu, 0))
        for label, M, shape in (("A", self.A, (nz, nz)), ("B", self.B, (nz, nw)), ("C", self.C, (nu, nz)),
                                ("D", self.D, (nu, nw))):
            if M.shape != shape:
                raise ParameterError(f"controller matrix {label} has shape {M.shape}, expected {shape}")
        self.u_max = np.full(nu, np.inf) if u_max is None else np.asarray(u_max, dtype=float).reshape(nu)
        if np.any(~(self.u_max > 0)):
            raise ParameterError(f"actuator limits u_max = {self.u_max.tolist()}: each must be > 0 (inf: none)")
        self.K_aw = np.zeros((nz, nu)) if K_aw is None else np.asarray(K_aw, dtype=float).reshape(nz, nu)
        if sample_time is not None and not (np.isfinite(sample_time) and sample_time > 0):
            raise ParameterError(f"controller.sample_time = {sample_time!r}: must be > 0 s (or absent: continuous)")
        self.sample_time = None if sample_time is None else float(sample_time)
        if delay not in (0, 1) or (delay and self.sample_time is None):
            raise ParameterError(f"controller.delay = {delay!r}: must be 0 or 1 sample (1 only with a sample time)")
        self.delay = int(delay)
        self.n_block_states = nz
        self.seed = int(seed)
        block_names = tuple(state_names) or tuple(f"x_c{m + 1}" for m in range(nz))
        block_units = tuple(state_units) or ("",) * nz
        if len(block_names) != nz or len(block_units) != nz:
            raise ParameterError(f"controller has {nz} states but {len(block_names)} names / {len(block_units)} units")
        held: tuple[str, ...] = ()
        held_units: tuple[str, ...] = ()
        if self.sample_time is not None:
            held = tuple(f"u_held_{u}" for u in self.input_names)
            held_units = tuple(_input_unit(u) for u in self.input_names)
            if self.delay:
                held += tuple(f"u_pending_{u}" for u in self.input_names)
                held_units += held_units[: nu]
        else:
            for sensor in self.sensors:
                if sensor.needs_acceleration:
                    raise ParameterError(f"sensor {type(sensor).__name__} measures acceleration: only a sampled "
                                         "controller (controller.sample_time > 0) can use it (in continuous time "
                                         "the feedback would be an algebraic loop)")
                if np.any(sensor.resolution > 0) or np.any(sensor.noise_std > 0):
                    raise ParameterError(f"sensor {type(sensor).__name__}: quantization and noise act at the "
                                         "controller's sample instants; give controller.sample_time > 0")
        self.state_names = block_names + held
        self.state_units = block_units + held_units
        self._z0 = None if z0 is None else np.asarray(z0, dtype=float)
        self._resolution = np.concatenate([np.zeros(self.n_signal_channels)] + [s.resolution for s in self.sensors])
        self._noise_std = np.concatenate([np.zeros(self.n_signal_channels)] + [s.noise_std for s in self.sensors])

    # ------------------------------------------------------------------ the bus
    def signals(self, t: float, q, qd, qdd=None) -> np.ndarray:
        """The bus at (t, q, q̇[, q̈]): reference channels, feed-forward channels, then the sensors' ideal ones."""
        ref = self.reference
        parts = [ref.position(t), ref.velocity(t), ref.acceleration(t)]
        if self.feedforward is not None:
            parts.append(self.feedforward.position(t))
        parts += [s.measure(t, q, qd, qdd) for s in self.sensors]
        return np.concatenate([np.asarray(p, dtype=float).ravel() for p in parts])

    def measured(self, t: float, q, qd, qdd=None, sample: int | None = None) -> np.ndarray:
        """The bus as a digital controller reads it at sample ``sample``: quantized, with seeded noise."""
        s = self.signals(t, q, qd, qdd)
        if sample is not None:
            if np.any(self._noise_std > 0):
                s = s + self._noise_std * self.noise(sample)
            res = self._resolution
            if np.any(res > 0):
                s = np.where(res > 0, np.round(s / np.where(res > 0, res, 1.0)) * res, s)
        return s

    def noise(self, sample: int) -> np.ndarray:
        """Standard-normal noise of every bus channel at sample ``sample`` (a fixed function of seed, sample)."""
        rng = np.random.default_rng([self.seed, int(sample)])
        return rng.standard_normal(len(self.channels))

    def block_inputs(self, s: np.ndarray) -> np.ndarray:
        """w_j = s[a_j] − σ_j from a bus vector ``s``."""
        setpoint = np.where(self.setpoint_channel >= 0, s[np.maximum(self.setpoint_channel, 0)], self.setpoint_value)
        return s[self.input_channel] - setpoint

    def saturate(self, u: np.ndarray) -> np.ndarray:
        """sat(u) = clip(u, −u_max, u_max)."""
        return np.clip(u, -self.u_max, self.u_max)

    # ------------------------------------------------------------------ Controller interface
    def initial_state(self) -> np.ndarray:
        z = np.zeros(self.n_states)
        if self._z0 is not None:
            z[: self._z0.size] = self._z0
        return z

    def _block_output(self, x_c, w):
        return _sum_columns(_sum_columns(np.zeros(len(self.input_names)), self._columns("D"), w),
                            self._columns("C"), x_c)

    def linear_form(self):
        """Itself, unless a subclass computes u, ż or the sample update otherwise (then None)."""
        return self if self._keeps_dynamics_of(LinearController) else None

    def linear_jacobians(self, t, q, qd, z) -> ControllerJacobians:
        """The exact Jacobians of a continuous LinearController at (t, q, q̇): linear in its bus (the sensors' own
        Jacobians, :func:`flexarm.sensors.sensor_jacobian`; the reference inputs are the position channels
        ``ref_<axis>``), unsaturated: Kx = D W S, Kz = C, Kr = D W Sr, Zx = B W S, Zz = A, Zr = B W Sr
        (:func:`linear_controller_bus`).  Shapes as :meth:`Controller.linear_jacobians`; ``exact`` True.  A
        subclass that computes u or ż otherwise gets the central differences of its own (as :meth:`linear_form`
        gives it no block form).

        Raises
        ------
        ParameterError
            For a sampled controller (``sample_time`` set): its closed loop is hybrid.
        """
        if self.sample_time is not None:
            raise ParameterError("a sampled controller (controller.sample_time > 0) makes a hybrid closed loop: "
                                 "linearize its continuous design instead")
        if not self._keeps_dynamics_of(LinearController):
            return super().linear_jacobians(t, q, qd, z)
        W, S, Sr = linear_controller_bus(self, t, q, qd)
        nb = self.n_block_states
        Kx, Kr = self.D @ W @ S, self.D @ W @ Sr
        Zx, Zr = self.B @ W @ S, self.B @ W @ Sr
        return ControllerJacobians(Kx, self.C[:, :nb], Kr, Zx, self.A, Zr, True)

    @property
    def feedforward_channels(self) -> range:
        """The bus indices of the ``ff_<input>`` channels, one per input in :attr:`input_names`' order (after the
        reference's, before the sensors'); empty without feed-forward efforts."""
        n = self.n_signal_channels
        return range(n - len(self.input_names), n) if self.feedforward is not None else range(0)

    def held_zeros(self, inputs) -> list[float]:
        """Where a continuous controller's output on one of ``inputs`` is its feed-forward effort alone (no
        feedback: that row of C is zero and D's only nonzero entries take the input's own ``ff_<input>``
        channel, as :func:`flexarm.design.feedforward.with_feedforward` wires it; or no term at all, u = 0),
        the instants at which a stretch of identically zero pieces of the effort's PPoly begins (a
        zero-order-hold table's row of zeros after a nonzero one; 0 for one under way at t = 0).  An output
        with feedback, or one that reads the reference, gives none (:meth:`Controller.held_zeros`)."""
        if self.sample_time is not None or not self._keeps_dynamics_of(LinearController):
            return []
        nb = self.n_block_states
        pieces = None if self.feedforward is None else self.feedforward.pieces()
        starts: set[float] = set()
        for k in inputs:
            if self.C[k, :nb].any():
                continue
            terms = np.flatnonzero(self.D[k])
            if terms.size == 0:  # u_k = 0 throughout
                starts.add(0.0)
                continue
            if pieces is None:  # (no ff_<input> channel: a term reads the reference or a sensor)
                continue
            channel = self.feedforward_channels[k]
            if not all(self.input_channel[j] == channel and self.setpoint_channel[j] < 0
                       and self.setpoint_value[j] == 0.0 for j in terms):
                continue
            starts.update(_zero_starts(*pieces[k]))
        return sorted(starts)

    def holding_state(self, q, qd, u_hold):
        """The block states x_c at which the controller holds (q, q̇): output C x_c + D w = ``u_hold``
        (N, N·m) and, with the reference at rest at its goal, an equilibrium of its own dynamics.

        Continuous: A x_c + B w = 0; sampled: x_c = A x_c + B w (its held inputs stay zero, nothing held yet).
        The rows of the dynamics that no state enters (an integrator's ż = ref − y) cannot be zeroed by x_c:
        they are zero at the goal and are left to the pose.  The others and the output are solved together:
        x_c = x_u + N y with x_u the minimum-norm solution of the output rows and N their null space, y
        from the state-dependent dynamics rows.  An LQG's estimate x̂ so becomes the filter's steady estimate
        of the pose, (A − L C_y) x̂ + B u_hold + L δy = 0, and its integrators what then gives ``u_hold``.  Least
        squares is the fallback where C has fewer independent columns than inputs (the output's rows) or N
        leaves too few directions for the dynamics; a dynamics residual left that way is refused.  A subclass that
        computes ż otherwise (not A, B) gets the output rows alone.

        Parameters
        ----------
        q, qd : numpy.ndarray, shape (dof,)
            The plant's coordinates (m, rad) and rates (m/s, rad/s).
        u_hold : numpy.ndarray, shape (n_inputs,)
            The holding input (N, N·m).

        Returns
        -------
        numpy.ndarray, shape (n_states,)
            The controller state, in ``state_units``.

        Raises
        ------
        ParameterError
            Where no state that gives ``u_hold`` zeroes the state-dependent rates of the controller's dynamics.
        """
        z = np.zeros(self.n_states)
        nb = self.n_block_states
        if not nb:
            return z
        t_end = 1e9  # the reference at rest at its goal
        w = self.block_inputs(self.signals(t_end, np.asarray(q, dtype=float), np.asarray(qd, dtype=float)))
        C = self.C[:, :nb]
        x_c = np.linalg.lstsq(C, np.asarray(u_hold, dtype=float) - self.D @ w, rcond=None)[0]
        M = self.A if self.sample_time is None else self.A - np.eye(nb)  # the equilibrium's dynamics: M x_c + B w
        rows = np.flatnonzero(np.any(M != 0.0, axis=1)) if self._keeps_dynamics_of(LinearController) else []
        if len(rows):  # (none for a block of integrators alone: x_c as the output rows give it, unchanged)
            _, sv, Vt = np.linalg.svd(C)
            rank = int(np.sum(sv > max(C.shape) * np.finfo(float).eps * (sv[0] if sv.size else 0.0)))
            N = Vt[rank:].T  # the null space of the output rows
            Mr, b = M[rows], self.B[rows] @ w
            if N.shape[1]:
                x_c = x_c + N @ np.linalg.lstsq(Mr @ N, -(Mr @ x_c + b), rcond=None)[0]
            residual = Mr @ x_c + b
            scale = max(1.0, float(np.max(np.abs(Mr), initial=0.0) * np.max(np.abs(x_c), initial=0.0)),
                        float(np.max(np.abs(b), initial=0.0)))
            if not np.all(np.abs(residual) <= 1e-9 * scale):
                k = int(np.argmax(np.abs(residual)))
                raise ParameterError(
                    f"no state of the controller {self.name!r} that gives the holding input is an equilibrium of "
                    f"its dynamics (state {self.state_names[int(rows[k])]}: "
                    f"{residual[k]:.3g} {self.state_units[int(rows[k])]}"
                    f"{'/s' if self.sample_time is None else ' per sample'} left)")
        z[:nb] = x_c
        return z

    def output(self, t, q, qd, z):
        z = np.asarray(z, dtype=float)
        nz, nu = self.n_block_states, len(self.input_names)
        if self.sample_time is not None:
            return z[nz : nz + nu].copy()
        w = self.block_inputs(self.signals(t, q, qd))
        return self.saturate(self._block_output(z[:nz], w))

    def state_derivative(self, t, q, qd, z):
        z = np.asarray(z, dtype=float)
        if self.sample_time is not None:
            return np.zeros(self.n_states)
        nz = self.n_block_states
        w = self.block_inputs(self.signals(t, q, qd))
        u = self._block_output(z[:nz], w)
        return self._block_state_step(z[:nz], w, u)

    def _block_state_step(self, x_c, w, u):
        """A x_c + B w + K_aw (sat(u) − u), summed in the documented order."""
        acc = _sum_columns(_sum_columns(np.zeros(self.n_block_states), self._columns("A"), x_c),
                           self._columns("B"), w)
        return _sum_columns(acc, self._columns("K_aw"), self.saturate(u) - u)

    def _columns(self, name: str) -> list:
        """The non-zero columns (j, M[:, j]) of matrix ``name``, cached while the matrix object is unchanged
        (so :func:`_ordered_sum`'s order and skipping are kept without testing every column at every call)."""
        M = getattr(self, name)
        cache = self.__dict__.setdefault("_column_cache", {})
        hit = cache.get(name)
        if hit is None or hit[0] is not M:
            hit = (M, [(j, M[:, j].copy()) for j in range(M.shape[1]) if M[:, j].any()])
            cache[name] = hit
        return hit[1]

    def update(self, t, q, qd, z, qdd=None):
        if self.sample_time is None:
            return np.asarray(z, dtype=float)
        z = np.asarray(z, dtype=float)
        nz, nu = self.n_block_states, len(self.input_names)
        k = int(round(t / self.sample_time))
        w = self.block_inputs(self.measured(t, q, qd, qdd, sample=k))
        x_c = z[:nz]
        u = self._block_output(x_c, w)
        u_sat = self.saturate(u)
        out = z.copy()
        out[:nz] = self._block_state_step(x_c, w, u)
        if self.delay:
            out[nz : nz + nu] = z[nz + nu : nz + 2 * nu]
            out[nz + nu : nz + 2 * nu] = u_sat
        else:
            out[nz : nz + nu] = u_sat
        return out

    def describe(self) -> dict:
        return {
            "type": "LinearController", "name": self.name, **self._description,
            "reference": self.reference.describe(), "sensors": [s.describe() for s in self.sensors],
            "inputs": [[c, s] for c, s in self.inputs], "A": self.A.tolist(), "B": self.B.tolist(),
            "C": self.C.tolist(), "D": self.D.tolist(), "u_max": self.u_max.tolist(), "K_aw": self.K_aw.tolist(),
            "sample_time": self.sample_time, "delay": self.delay, "seed": self.seed,
            "feedforward": None if self.feedforward is None else self.feedforward.describe(),
        }


def _zero_starts(c, x) -> list[float]:
    """The times t >= 0 (s) at which a stretch of identically zero pieces of the PPoly (c, x) begins (0 for one
    under way at t = 0; its first piece extends to −inf, its last to +inf)."""
    zero = ~np.any(np.asarray(c) != 0.0, axis=0)
    edge = np.concatenate([[False], zero, [False]])
    first = np.flatnonzero(edge[1:-1] & ~edge[:-2])  # the stretches' first and last pieces
    last = np.flatnonzero(edge[1:-1] & ~edge[2:])
    x = np.concatenate([[-np.inf], np.asarray(x, dtype=float)[1:-1], [np.inf]])  # (the end pieces extrapolate)
    return [max(float(x[i]), 0.0) for i, j in zip(first, last) if x[j + 1] > 0.0]


def linear_controller_bus(controller: LinearController, t: float, q, qd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(W, S, Sr) of a LinearController at (t, q, q̇), the parts of its Jacobians.

    Its inputs w = W·bus, the bus's Jacobian S = ∂bus/∂(q, q̇) (the sensors' exact Jacobians,
    :func:`flexarm.sensors.sensor_jacobian`) and Sr = ∂bus/∂ref; the controller's Jacobians are D W S, B W S,
    D W Sr, … (so a design that changes only D or B, e.g. a gain search, reuses them).  Also importable from
    :mod:`flexarm.linear.linearize`, where it was first defined.

    Parameters
    ----------
    controller : LinearController
        The controller.
    t : float
        Time, s.
    q, qd : array_like, shape (dof,)
        The plant's coordinates (m, rad) and rates (m/s, rad/s).

    Returns
    -------
    W : ndarray, shape (n_block_inputs, n_channels)
        w = W·bus (+1 at a block input's channel, −1 at its setpoint's).
    S : ndarray, shape (n_channels, 2 dof)
        ∂bus/∂(q, q̇), zero in the reference's rows.
    Sr : ndarray, shape (n_channels, n_axes)
        ∂bus/∂ref: 1 at the ``ref_<axis>`` position channels.
    """
    dof = len(q)
    nch = len(controller.channels)
    S = np.zeros((nch, 2 * dof))
    row = 3 * len(controller.axes)
    for sensor in controller.sensors:
        Jq, Jqd = sensor_jacobian(sensor, t, q, qd)
        k = len(sensor.channels)
        S[row : row + k, :dof], S[row : row + k, dof:] = Jq, Jqd
        row += k
    Sr = np.zeros((nch, len(controller.axes)))
    Sr[np.arange(len(controller.axes)), np.arange(len(controller.axes))] = 1.0  # ref_<axis> positions come first
    W = np.zeros((len(controller.inputs), nch))
    for j, (a, b) in enumerate(zip(controller.input_channel, controller.setpoint_channel)):
        W[j, a] += 1.0
        if b >= 0:
            W[j, b] -= 1.0
    return W, S, Sr


def _ordered_sum(acc: np.ndarray, M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """acc + M v, adding the columns of M one after the other (j = 0, 1, …) and skipping zero columns: the
    order of the compiled path, so that both give the same bits (BLAS may reorder or fuse a plain ``M @ v``)."""
    for j in range(M.shape[1]):
        column = M[:, j]
        if column.any():
            acc = acc + column * v[j]
    return acc


def _sum_columns(acc: np.ndarray, columns: list, v: np.ndarray) -> np.ndarray:
    """acc + Σ_j column_j v[j] over the pre-selected non-zero columns, in order (same as :func:`_ordered_sum`)."""
    for j, column in columns:
        acc = acc + column * v[j]
    return acc


def _input_unit(name: str) -> str:
    return "N" if name in ("F_c", "F1", "F2") else "N*m"
