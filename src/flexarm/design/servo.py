"""Plug-in ``servo``: the report's integral-plus-state-feedback servo, on any reference, limits and sampling.

With the report's step, no limits and a continuous implementation this is exactly
:class:`~flexarm.controllers.integral_state_feedback.IntegralStateFeedback` (the report's results, and the
compiled path).  Otherwise it is the same servo in its linear-block form
(:meth:`~flexarm.controllers.integral_state_feedback.IntegralStateFeedback.to_linear`) reading
:class:`~flexarm.sensors.JointEncoders` (positions and rates), with the reference of the configuration
(profiled, shaped), actuator limits with anti-windup on its three integrators (tracking time 1/ω per loop)
and, if asked, sampled (its integrators discretised by zero-order hold).  The gains come from the design arm
(``[design]``; the simulated arm when not given).
"""

from __future__ import annotations


from ..sensors import JointEncoders
from .implementation import implement, rebuild, sensor_options
from ..controllers.integral_state_feedback import IntegralStateFeedback
from .model import design_config

__all__ = ["build", "servo_block", "measured_encoders", "is_report_servo"]


def is_report_servo(config, reference) -> bool:
    """Whether ``config`` asks for nothing beyond the report: a step reference, continuous, unlimited, ideal
    sensors."""
    s = config.sensors
    ideal = not any(s.encoder_resolution()) and not any(s.encoder_noise())
    set_point = reference.set_point()
    return (set_point is not None and set_point[1] == 0.0 and config.controller.sample_time is None
            and not config.limits.limited and ideal)


def report_servo(config) -> IntegralStateFeedback:
    """The report's servo with the gains of ``config.servo`` on the design arm."""
    return IntegralStateFeedback.from_config(design_config(config))


def servo_block(config, reference):
    """(continuous LinearController of the servo on encoders, the servo) for ``reference``."""
    servo = report_servo(config)
    servo.reference = reference
    lin = servo.to_linear()
    return rebuild(lin, sensors=[JointEncoders(), JointEncoders(rates=True)]), servo


def measured_encoders(config) -> list:
    """The servo's encoders as implemented: positions with ``[sensors]`` resolution and noise, and rates."""
    opts = sensor_options(config)
    return [JointEncoders(resolution=opts["encoder_resolution"], noise_std=opts["encoder_noise"]).with_noise_keys(
        config.sensors.encoder_noise_keys()), JointEncoders(rates=True)]


def build(config, plant, reference):
    """The ``servo`` plug-in (see the module docstring)."""
    if is_report_servo(config, reference):
        servo = report_servo(config)
        servo.reference = reference
        return servo
    block, servo = servo_block(config, reference)
    return implement(block, config, integrators=[0, 1, 2], tracking_times=1.0 / servo.omega,
                     sensors=measured_encoders(config))
