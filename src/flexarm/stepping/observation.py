"""What a stepped arm shows its caller: the configured sensors (with their resolution and seeded noise), the
state, the tip and the validity record.

The sensors are those of ``[sensors]`` (:mod:`flexarm.sensors`): joint encoders r, θ, φ (resolution, noise),
their rates (ideal), the root strain gauges ε_V, ε_W (resolution, noise) and their rates (ideal: differentiated
gauge signals), and the tip accelerometer (noise;
it reads q̈ at the observation time with the inputs held until then, as a sampled controller does).  Noise
at observation k (the number of steps taken since the reset) is a fixed function of (seed, k): observing
twice at the same step gives the same numbers, and a run is a deterministic function of its seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np

from ..compiled.build import numba_available
from ..compiled.modules import cached_module
from ..errors import ParameterError, choice_hint, format_value
from ..sensors import JointEncoders, RootStrainGauges, TipAccelerometer

__all__ = ["Observation", "SensorSuite"]

#: The observation noise's stream within a seed (a sampled controller's noise uses [seed, k]).
NOISE_STREAM = 1
#: Observations whose noise one generator draws (SensorSuite.noise).
NOISE_BLOCK = 256
#: The relative steps of TipAccelerometer's central differences (the same constants, the same bits).
_EPS = np.finfo(float).eps
_CBRT_EPS, _QRT_EPS = _EPS ** (1 / 3), _EPS ** (1 / 4)
_TEMPLATE = Path(__file__).with_name("_readout_template.py")
#: The readout's call table without a kernel (its q̈ given).
_NO_TABLE = np.zeros(9, dtype=np.int64)


@cache
def readout_function():
    """The compiled readout (``readout`` of ``_readout_template.py``: the channels with their noise and resolution,
    the tip and its deflections in one call, after an evaluation of the closed loop through the kernel's address
    when given a call table), loaded from flexarm's artefact cache (:func:`flexarm.compiled.modules.cached_module`;
    numba compiles it on its first call, ~6 s of CPU on a fresh cache, and keeps the code there; importing numba
    and loading it cost ~0.7 s of CPU once per process)."""
    return cached_module(_TEMPLATE.read_text(encoding="utf-8"), "readout").readout


@dataclass
class Observation:
    """One observation of a stepped arm (SI units).

    Attributes
    ----------
    t : float
        Time, s.
    sensors : ndarray
        The sensor channels (``channels``), quantized and with noise.
    channels, units : tuple of str
        Their names and units.
    q, qd : ndarray
        The generalized coordinates (m, rad) and their rates (m/s, rad/s), exact.
    z : ndarray
        The controller states (the held inputs included).
    tip : ndarray
        The payload's position (x, y, z) in the inertial frame at the pivot, m (:mod:`flexarm.tip`).
    tip_deflection : ndarray
        (V, W), the tip deflections along the arm's body axes j and k, m.
    inputs : ndarray
        The efforts u = (F_c N, T_c_theta N·m, T_c_phi N·m) acting now, after the actuator limits.
    status : str
        ``"running"``, or how the run stopped: ``"failed"``, ``"diverged"``.
    validity : dict
        The validity record: ``relative_deflection`` (|tip|/r now), ``max_relative_deflection`` (the largest
        seen at a step end) and ``at`` (when), ``events`` (the kinds recorded so far), ``warnings``, and
        ``stop`` (the stop's kind, time and message) once the run stopped.
    """

    t: float
    sensors: np.ndarray
    channels: tuple
    units: tuple
    q: np.ndarray
    qd: np.ndarray
    z: np.ndarray
    tip: np.ndarray
    tip_deflection: np.ndarray
    inputs: np.ndarray
    status: str
    validity: dict = field(default_factory=dict)

    def sensor(self, name: str) -> float:
        """One sensor channel's reading.

        Parameters
        ----------
        name : str
            A channel of :attr:`channels` (e.g. ``"strain_V"``).

        Returns
        -------
        float
            Its reading, in its unit (:attr:`units`).

        Raises
        ------
        flexarm.errors.ParameterError
            For a name that is not one of :attr:`channels` (with the closest one).
        """
        if name not in self.channels:  # (was "ValueError: tuple.index(x): x not in tuple", naming nothing)
            hint = choice_hint(name, self.channels)
            raise ParameterError(f"sensor(name): name = {format_value(name)} is not a channel of this "
                                 f"observation{hint} (its channels: {', '.join(self.channels)})")
        return float(self.sensors[self.channels.index(name)])


class TipKinematics:
    """The payload's position and deflections from q, in scalar arithmetic (one state at a time, a few µs).

    Case 2 (the tip is linear in the modal coordinates): V = Σ Φ_i(1) q1_i, W = Σ Φ_i(1) q2_i with Φ_i(1)
    evaluated once, and p = (L1 + r) i + V j + W k in the body frame of :func:`flexarm.kinematics.body_frame`
    (the same formulas as :meth:`flexarm.plant.FlexibleArm.tip_position`, to rounding; tests/test_stepping.py
    compares them).  Other models: the plant's own functions.
    """

    def __init__(self, plant):
        self.plant = plant
        self.arm = plant.arm
        self.n = int(plant.n)
        self.L1 = float(plant.arm.L1)
        model = plant.model  # an arm (plant_protocol.ArmPlant: flexarm.stepping.Arm observes nothing else)
        self.rows = np.asarray(model.tip_deflection_matrix(), dtype=float) if model.tip_is_linear else None

    def deflection(self, q) -> tuple[float, float]:
        """(V, W), m."""
        if self.rows is None:
            with np.errstate(all="ignore"):
                V, W = self.plant.tip_deflection(np.asarray(q, dtype=float))
            return float(V), float(W)
        V, W = (self.rows @ q).tolist()
        return V, W

    def position(self, q) -> np.ndarray:
        """(x, y, z) of the payload in the inertial frame, m."""
        if self.rows is None:
            return np.asarray(self.plant.tip_position(np.asarray(q, dtype=float)), dtype=float)
        V, W = (self.rows @ q).tolist()
        r, th, ph = float(q[0]), float(q[1]), float(q[2])
        ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
        x = self.L1 + r
        return np.array([x * (ct * cp) + V * (-st * cp) + W * sp, x * st + V * ct, x * (-ct * sp) + V * (st * sp) + W * cp])

    def point(self, q, V: float, W: float) -> tuple[float, float, float]:
        """:meth:`position` as three floats, from (V, W) already evaluated (case 2 only: ``rows`` not None)."""
        r, th, ph = q[:3].tolist()
        ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
        x = self.L1 + r
        return (x * (ct * cp) + V * (-st * cp) + W * sp, x * st + V * ct, x * (-ct * sp) + V * (st * sp) + W * cp)

    # the plant interface TipAccelerometer reads
    def tip_position(self, q) -> np.ndarray:
        return self.position(q)


class SensorSuite:
    """The configured sensors of ``plant`` as one vector of channels (see the module docstring).

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
    settings : flexarm.parameters.SensorSettings
        ``config.sensors``.

    The channels are the sensors' own ``measure`` (:mod:`flexarm.sensors`); the encoders' and gauges' are
    evaluated here in the same arithmetic without the per-sensor overhead, the accelerometer as
    :class:`~flexarm.sensors.TipAccelerometer` on :class:`TipKinematics`.  Where the tip is linear in q and numba is
    installed, one compiled call (:meth:`readout`, ``_readout_template.py``) evaluates the channels, their noise and
    resolution and the tip in the same operations on the same floats, so the same bits
    (tests/test_stepping_readout.py compares it with the sensors' ``measure`` and the Python arithmetic here).
    """

    def __init__(self, plant, settings):
        s = settings
        sensors = [JointEncoders(resolution=s.encoder_resolution(), noise_std=s.encoder_noise()),
                   JointEncoders(rates=True)]
        modes = plant.modes
        self.gauges = None
        if plant.n >= 1:
            self.gauges = RootStrainGauges(modes, s.strain_half_depth, resolution=s.strain_resolution,
                                           noise_std=s.strain_noise)
            sensors += [self.gauges, RootStrainGauges(modes, s.strain_half_depth, rates=True)]
        self.kinematics = TipKinematics(plant)
        self.accelerometer = None
        if plant.n >= 1:
            self.accelerometer = TipAccelerometer(plant, noise_std=s.accelerometer_noise)
            self.accelerometer.plant = self.kinematics  # its tip_position, in scalar arithmetic
            sensors.append(self.accelerometer)
        self.sensors = sensors
        self.dof = int(plant.dof)
        self.channels = tuple(c for sensor in sensors for c in sensor.channels)
        self.units = tuple(u for sensor in sensors for u in sensor.units)
        self.resolution = np.concatenate([sensor.resolution for sensor in sensors])
        self.noise_std = np.concatenate([sensor.noise_std for sensor in sensors])
        self.needs_acceleration = self.accelerometer is not None
        self.noisy = bool(np.any(self.noise_std > 0))
        self.quantized = bool(np.any(self.resolution > 0))
        self._quantized_channels = self.resolution > 0
        self._steps = np.where(self._quantized_channels, self.resolution, 1.0)
        self._noise_key, self._noise_block = None, None
        # the compiled readout's constants (readout_function(), loaded at the first readout: it imports numba)
        rows = self.kinematics.rows
        self.compiled = rows is not None and numba_available()
        self._readout = None
        if self.compiled:
            g = self.gauges
            n, (o1, o2) = (0, (0, 0)) if g is None else (g.n, g.first)
            grav = 0.0 if self.accelerometer is None else self.accelerometer.g
            gain = np.zeros(0) if g is None else np.asarray(g.gain, dtype=float)
            nch = len(self.channels)
            parts = [np.array([self.kinematics.L1, grav, _CBRT_EPS, _QRT_EPS]), np.asarray(rows, dtype=float).ravel(),
                     gain, self.noise_std, self.resolution, np.zeros(4), np.zeros(nch)]
            offsets = np.cumsum([0] + [len(p) for p in parts])[1:-1].tolist()
            #: the readout's constants and inputs (_readout_template.readout's C and I; I without the noise and
            #: resolution); C's last 4 + nch values are written at each call: the cos and sin, the noise row
            self._C = np.concatenate(parts)
            self._I = np.array([nch, self.dof, n, o1, o2, g is not None, self.accelerometer is not None, self.noisy,
                                self.quantized, *offsets], dtype=np.int64)
            self._I_ideal = self._I.copy()
            self._I_ideal[7:9] = 0
            self._cos, self._sin = self._C[offsets[-2] : offsets[-2] + 2], self._C[offsets[-2] + 2 : offsets[-1]]
            self._noise_row = self._C[offsets[-1] :]
            self._no_qdd = np.zeros(0)

    def linear_outputs(self) -> np.ndarray | None:
        """The matrix L (8 × 2·dof) with L @ [q, q̇] = (V, W, V̇, Ẇ, g_V, g_W, ġ_V, ġ_W): the tip's deflections
        (m) and their rates (m/s), the gauges' modal sums and their rates (strain × r², and its rate), all linear
        in the state; None when the tip or the gauges are not linear in q (then :meth:`ideal` applies).  One
        product gives what a step's observation and reward read (flexarm.envs)."""
        rows, g = self.kinematics.rows, self.gauges
        if rows is None or g is None:
            return None
        d = self.dof
        L = np.zeros((8, 2 * d))
        L[0:2, :d], L[2:4, d:] = rows, rows
        n, (o1, o2) = g.n, g.first
        L[4, o1 : o1 + n], L[5, o2 : o2 + n] = g.gain, g.gain
        L[6, d + o1 : d + o1 + n], L[7, d + o2 : d + o2 + n] = g.gain, g.gain
        return L

    def ideal(self, t, q, qd, qdd=None) -> np.ndarray:
        """The channels without quantization and noise (the accelerometer's NaN without ``qdd``)."""
        if self.compiled:
            state = np.concatenate((np.asarray(q, dtype=float), np.asarray(qd, dtype=float)))
            if qdd is not None:
                qdd = np.ascontiguousarray(qdd, dtype=float)
            return self._call(state, qdd, self._I_ideal)[: len(self.channels)]
        g = self.gauges
        if g is None:
            out = [q[0], q[1], q[2], qd[0], qd[1], qd[2]]
        else:
            n, (o1, o2) = g.n, g.first
            gain = g.gain
            r, th, ph = q[:3].tolist()
            rd, thd, phd = qd[:3].tolist()
            s1, s2 = float(gain @ q[o1 : o1 + n]), float(gain @ q[o2 : o2 + n])
            d1, d2 = float(gain @ qd[o1 : o1 + n]), float(gain @ qd[o2 : o2 + n])
            r2, r3 = r * r, r**3
            out = [r, th, ph, rd, thd, phd, s1 / r2, s2 / r2, d1 / r2 - 2 * s1 * rd / r3, d2 / r2 - 2 * s2 * rd / r3]
        if self.accelerometer is not None:
            if qdd is None:
                out += [math.nan, math.nan]
            else:
                out += list(self.accelerometer.measure(t, q, qd, qdd))
        return np.array(out, dtype=float)

    def readout(self, state, qdd, seed: int, k: int) -> np.ndarray | None:
        """:meth:`measure` and the tip in one compiled call: [channels, tip (x, y, z) m, (V, W) m], or None where
        it is not compiled (:attr:`compiled` False: a tip not linear in q, or no numba).

        Parameters
        ----------
        state : ndarray
            [q, q̇, ...]: the coordinates (m, rad) and rates (m/s, rad/s) first, C-contiguous float64.
        qdd : ndarray, shape (dof,), or None
            Accelerations (m/s², rad/s²), C-contiguous float64; None: the accelerometer reads NaN.
        seed, k : int
            The noise's seed and the observation's index (:meth:`noise`).
        """
        if not self.compiled:
            return None
        if self.noisy:
            self._noise_row[:] = self.noise(seed, k)
        return self._call(state, qdd, self._I)

    def observe(self, state, t: float, table, seed: int, k: int) -> np.ndarray:
        """The closed loop's right-hand side at (t, state) through a compiled loop's kernel, then :meth:`readout`
        with its q̈, in one compiled call (:attr:`compiled` only).

        Parameters
        ----------
        state : ndarray, shape (nx,)
            The closed loop's state [q, q̇, z], C-contiguous float64.
        t : float
            Its time, s.
        table : ndarray
            :meth:`flexarm.compiled.CompiledLoop.call_table` of the loop (its modes prepared:
            :meth:`~flexarm.compiled.CompiledLoop.prepare_evaluation`).
        seed, k : int
            As :meth:`readout`'s.

        Returns
        -------
        ndarray
            [channels, tip (x, y, z) m, (V, W) m, the state (nx), sat(u) (nu), the kernel's code (0: evaluated)];
            the channels and the tip are those of a successful evaluation only.
        """
        if self.noisy:
            self._noise_row[:] = self.noise(seed, k)
        self._angles(state)
        return self._function()(state, self._no_qdd, t, table, self._C, self._I)

    def _function(self):
        fn = self._readout
        if fn is None:
            fn = self._readout = readout_function()
        return fn

    def _angles(self, state) -> None:
        """NumPy's cos and sin of (θ, φ) into the readout's constants (as the sensor's body_frame evaluates them)."""
        angles = state[1:3]
        if math.isfinite(float(angles[0] + angles[1])):
            np.cos(angles, out=self._cos)
            np.sin(angles, out=self._sin)
        else:
            with np.errstate(all="ignore"):
                np.cos(angles, out=self._cos)
                np.sin(angles, out=self._sin)

    def _call(self, state, qdd, flags) -> np.ndarray:
        """The compiled readout (``flags``: :attr:`_I`, or :attr:`_I_ideal` without the noise and resolution)."""
        self._angles(state)
        out = self._function()(state, self._no_qdd if qdd is None else qdd, 0.0, _NO_TABLE, self._C, flags)
        return out[: len(self.channels) + 5]

    def noise(self, seed: int, k: int) -> np.ndarray:
        """Standard-normal noise of every channel at observation k (a fixed function of seed and k).

        Drawn in blocks of :data:`NOISE_BLOCK` observations (block k // NOISE_BLOCK seeds its own generator,
        row k % NOISE_BLOCK is observation k's), the last block kept: a generator's construction costs about
        as much as a step of the arm, a row of a kept block nothing.
        """
        block, row = divmod(int(k), NOISE_BLOCK)
        return self.noise_block(seed, block)[row]

    def noise_block(self, seed: int, block: int) -> np.ndarray:
        """Rows block · NOISE_BLOCK … of :meth:`noise` ((NOISE_BLOCK, channels), the last block kept: read only)."""
        key = (int(seed), int(block))
        if self._noise_key != key:
            self._noise_key = key
            rng = np.random.default_rng([key[0], NOISE_STREAM, key[1]])
            self._noise_block = rng.standard_normal((NOISE_BLOCK, len(self.channels)))
        return self._noise_block

    def measure(self, t, q, qd, qdd, seed: int, k: int) -> np.ndarray:
        """The channels as read at observation k: ideal + noise, then quantized to the resolution."""
        y = self.ideal(t, q, qd, qdd)
        return self.corrupt(y, seed, k)

    def corrupt(self, y, seed: int, k: int) -> np.ndarray:
        """Ideal channels ``y`` with the noise of observation k, then quantized."""
        if self.noisy:
            y = y + self.noise_std * self.noise(seed, k)
        if self.quantized:
            y = np.where(self._quantized_channels, np.round(y / self._steps) * self.resolution, y)
        return y
