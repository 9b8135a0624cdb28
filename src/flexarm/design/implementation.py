"""How a designed controller is implemented: actuator limits, anti-windup and sampling (zero-order hold).

Every plug-in designs a continuous :class:`~flexarm.controllers.linear.LinearController` (or, for LQR/LQG,
already discrete matrices) and hands it to :func:`implement`, which

- sets the actuator limits u_max of ``[limits]`` (sat(u) = clip(u, −u_max, u_max), so the effort columns
  never exceed them);
- gives every integrator back-calculation anti-windup, ż_I += K_aw (sat(u) − u) with
  K_aw = C_I⁺ diag(1/T_t): when an input saturates, its integrators are pulled back so that the unsaturated
  output approaches the limit with time constant T_t (``limits.tracking_time``; per servo loop 1/ω by
  default).  For the servo, C_I = diag(K^I) and K_aw = diag(1/(K^I T_t));
- for ``controller.sample_time`` = T, discretises the block exactly for inputs held over a sample
  (zero-order hold: [A_d, B_d] from the matrix exponential, python-control ``sample_system``); the anti-windup
  term is one more held input.  The sampled controller reads its sensors (quantized, noisy) at t_k = kT and
  holds its output until t_{k+1} (``controller.delay = 1``: t_{k+2}).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..controllers.linear import LinearController

__all__ = ["implement", "anti_windup_gain", "zoh_block", "sensor_options", "rebuild"]


def anti_windup_gain(C_int: np.ndarray, tracking_times) -> np.ndarray:
    """K_aw (n_int, n_u) = C_I⁺ diag(1/T_t) for the integrator block C_I (n_u, n_int) of u = … + C_I z_I."""
    T = np.broadcast_to(np.asarray(tracking_times, dtype=float), (C_int.shape[0],))
    return np.linalg.pinv(C_int) @ np.diag(1.0 / T)


#: The discretisations made in this process, keyed on (A, B, T) exactly: a sampled run's build repeats its
#: design, and python-control's ``sample_system`` (its state-space checks and the matrix exponential) cost
#: ~6 ms CPU, 4 % of the sampled base run (measured when sampled controllers moved into the compiled kernel).
_ZOH_CACHE: dict = {}
_ZOH_CACHE_SIZE = 64


def zoh_block(A, B, C, D, T: float):
    """(A_d, B_d) of ẋ = A x + B w with w held over each sample of T s (exact zero-order hold)."""
    A = np.atleast_2d(np.asarray(A, float))
    B = np.atleast_2d(np.asarray(B, float))
    if A.shape[0] == 0:
        return A, B
    key = (A.shape, B.shape, A.tobytes(), B.tobytes(), float(T))
    if key not in _ZOH_CACHE:
        import control  # python-control (~0.9 s to import, with matplotlib): only when a block is sampled

        sys = control.ss(A, B, np.zeros((1, A.shape[0])), np.zeros((1, B.shape[1])))
        d = control.sample_system(sys, T, method="zoh")
        if len(_ZOH_CACHE) >= _ZOH_CACHE_SIZE:
            _ZOH_CACHE.pop(next(iter(_ZOH_CACHE)))
        _ZOH_CACHE[key] = (np.asarray(d.A, dtype=float), np.asarray(d.B, dtype=float))
    Ad, Bd = _ZOH_CACHE[key]
    return Ad.copy(), Bd.copy()


def sensor_options(config) -> dict:
    """Resolution and noise of the encoders, gauges and accelerometer from ``[sensors]``."""
    s = config.sensors
    return {"encoder_resolution": s.encoder_resolution(), "encoder_noise": s.encoder_noise(),
            "strain_resolution": s.strain_resolution, "strain_noise": s.strain_noise,
            "accelerometer_noise": s.accelerometer_noise, "half_depth": s.strain_half_depth}


def rebuild(block: LinearController, **changes) -> LinearController:
    """A copy of ``block`` with some constructor arguments replaced."""
    kwargs = dict(reference=block.reference, sensors=block.sensors, inputs=block.inputs, A=block.A, B=block.B,
                  C=block.C, D=block.D, u_max=block.u_max, K_aw=block.K_aw, sample_time=block.sample_time,
                  delay=block.delay, state_names=block.state_names[: block.n_block_states],
                  state_units=block.state_units[: block.n_block_states], axes=block.axes,
                  input_names=block.input_names, seed=block.seed, name=block.name,
                  description=block._description, z0=block._z0, feedforward=block.feedforward,
                  loop_frequency=block.loop_frequency, sampled_design=block.sampled_design)
    kwargs.update(changes)
    return LinearController(kwargs.pop("reference"), kwargs.pop("sensors"), kwargs.pop("inputs"), kwargs.pop("A"),
                            kwargs.pop("B"), kwargs.pop("C"), kwargs.pop("D"), **kwargs)


def implement(block: LinearController, config, integrators=(), tracking_times=None, K_aw_extra=None,
              discrete=None, sensors=None) -> LinearController:
    """The implemented controller: ``block`` with limits, anti-windup and (if asked) sampling.

    Parameters
    ----------
    block : LinearController
        The continuous design (``sample_time`` None).
    config : RunConfig
        ``[limits]`` and ``[controller]`` (sample time, delay, seed).
    integrators : sequence of int
        Indices of the block states that are integrators (they get anti-windup).
    tracking_times : float or sequence, optional
        T_t per input, s (``limits.tracking_time`` overrides it).
    K_aw_extra : ndarray, optional
        (nz, nu) rows that always act (e.g. a Kalman filter's B, so that it sees the saturated input).
    discrete : tuple, optional
        (A_d, B_d, C_d, D_d, K_aw_d) already designed in discrete time (LQR/LQG by dlqr/dlqe); otherwise the
        block is discretised by zero-order hold.
    sensors : list, optional
        The sensors as implemented, with the ``[sensors]`` resolution and noise (default: the block's).  The
        design block uses ideal ones, so that it can be linearized in continuous time; a continuous controller
        with quantized or noisy sensors is refused (they act at sample instants).
    """
    measured = {} if sensors is None else {"sensors": list(sensors)}
    limits = config.limits
    nz, nu = block.n_block_states, len(block.input_names)
    u_max = np.asarray(limits.u_max(), dtype=float)[:nu]
    K_aw = np.zeros((nz, nu)) if K_aw_extra is None else np.array(K_aw_extra, dtype=float)
    integrators = list(integrators)
    windup = bool(limits.anti_windup and limits.limited and integrators)
    T_t = limits.tracking_time if limits.tracking_time is not None else tracking_times
    if windup and T_t is None:
        raise ParameterError("limits.tracking_time = 'auto' has no default for this controller: give it in s")
    if windup:
        K_aw[integrators] += anti_windup_gain(block.C[:, integrators], T_t)
    description = dict(block._description)
    description["limits"] = {"u_max": u_max.tolist(), "anti_windup": windup,
                             "K_aw": K_aw.tolist()}
    T = config.controller.sample_time
    if T is None:
        return rebuild(block, u_max=u_max, K_aw=K_aw, description=description, **measured)
    if discrete is not None:
        Ad, Bd, Cd, Dd, Kd = discrete
        Kd = np.array(Kd, dtype=float)
        if windup:
            Kd[integrators] += T * anti_windup_gain(Cd[:, integrators], T_t)
    else:
        Ad, Bfull = zoh_block(block.A, np.hstack([block.B, K_aw]), block.C, block.D, T)
        Bd, Kd = Bfull[:, : block.B.shape[1]], Bfull[:, block.B.shape[1]:]
        Cd, Dd = block.C, block.D
    description["sampling"] = {"sample_time_s": T, "delay_samples": config.controller.delay,
                               "method": "dlqr/dlqe" if discrete is not None else "zero-order hold (sample_system)"}
    return rebuild(block, A=Ad, B=Bd, C=Cd, D=Dd, u_max=u_max, K_aw=Kd, sample_time=T,
                   sampled_design=discrete is not None, delay=config.controller.delay, seed=config.controller.seed,
                   description=description, **measured)
